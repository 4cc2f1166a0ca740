"""Every block scheme of the three documents, one builder per figure.

A builder takes typed arguments (plant or perturbation, gains, trajectory, periods), never an
experiment's parameter dict, and returns a :class:`Scheme`; :func:`simulate_scheme` runs any
scheme and returns its scopes as :class:`Logs`.  Closed loops are named ``*_loop``, a
controller drawn as its blocks ``*_blocks``.  :data:`~drake_robctl.schemes.catalog.CATALOG`
lists every figure with its builder (the source of ``robctl diagrams``).

Document 001 (Puma 560)
    :mod:`~drake_robctl.schemes.joint_space` (Figs. 2.2-2.3, 3.1, 4.1: the trajectory →
    controller → Puma loop, once), :mod:`~drake_robctl.schemes.controller_insides`
    (Figs. 3.2, 4.2), :mod:`~drake_robctl.schemes.workspace` (ch. 5, Fig. 5.1),
    :mod:`~drake_robctl.schemes.joint_via_ik` (ch. 5.1), :mod:`~drake_robctl.schemes.uv_scan`
    (ch. 6).
Document 002 (Stewart platform)
    :mod:`~drake_robctl.schemes.stewart` (Fig. 5).
Document 003 (disturbance observers)
    :mod:`~drake_robctl.schemes.servo_disturbance_observer` (Figs. 1-3),
    :mod:`~drake_robctl.schemes.puma_disturbance_observer` (Figs. 7-8).
"""

from .scheme import Logs, Scheme, SchemeAssembly, simulate_scheme

__all__ = ["Logs", "Scheme", "SchemeAssembly", "simulate_scheme"]
