r"""Block scheme of document 001, chapter 6: executing a UV-lamp scan in closed loop.

The scan is planned in the workspace (:mod:`drake_robctl.planners.uv_scan`: lamp at a fixed
distance, normal to the surface), converted to joint space on one analytic-IK branch, and
the joint trajectory is tracked on the simulated Puma 560 by a joint-space law
(:func:`uv_scan_loop`).  The chapter's surfaces and settings below are the defaults
of the experiments ``ch6-uv-scan-plane`` and ``ch6-uv-scan-cylinder`` and of the picture
(:func:`table_scan_joint_trajectory`).
"""

from __future__ import annotations

import math


from ..planners.trajectory import JointTrajectory
from ..planners.uv_lamp import CylindricalPatch, PlanarPatch
from ..planners.uv_scan import plan_plane_scan, scan_joint_trajectory
from ..plants.puma560 import PumaPerturbation, make_puma560_plant
from ..validation import check_positive
from .joint_via_ik import JOINT_LAWS, make_joint_controller
from .joint_space import joint_control_loop
from .scheme import Scheme

__all__ = ["TABLE", "TABLE_DISTANCE", "DRUM", "DRUM_DISTANCE", "MARGIN", "SAMPLE_RATE",
           "COVERAGE_RATE", "CONTROL_PERIOD", "OMEGA", "ZETA", "table_scan_joint_trajectory",
           "uv_scan_loop"]

# ---------------------------------------------------------------------- the chapter's settings
#: A table top seen from above (``ch6-uv-scan-plane``): passes along y, 0.40 × 0.30 m.
TABLE = PlanarPatch(centre=(0.55, 0.0, -0.35), normal=(0.0, 0.0, 1.0), u_axis=(0.0, 1.0, 0.0),
                    length=0.40, width=0.30)
TABLE_DISTANCE = 0.20
#: The outside of a vertical drum, an arc facing the robot (``ch6-uv-scan-cylinder``).
DRUM = CylindricalPatch(axis_point=(0.70, 0.0, -0.30), axis=(0.0, 0.0, 1.0),
                        reference=(1.0, 0.0, 0.0), radius=0.15, angle_start=2.0 * math.pi / 3.0,
                        angle_end=4.0 * math.pi / 3.0, height=0.30)
DRUM_DISTANCE = 0.15
#: Minimum overlap of adjacent footprints (m) and rate of the planned pose samples (Hz).
MARGIN, SAMPLE_RATE = 0.005, 50.0
#: Rate of the samples used for coverage: planned lamp poses and the state scope (Hz).
COVERAGE_RATE = 100.0
#: Joint controller: sample period (s), inverse-dynamics natural frequency (rad/s), damping.
CONTROL_PERIOD = 1e-3
OMEGA, ZETA = 20.0, 1.0


def table_scan_joint_trajectory(duration: float = 5.0) -> JointTrajectory:
    """The :data:`TABLE` scan of ``duration`` s in joint space (the picture's trajectory)."""
    plan = plan_plane_scan(TABLE, TABLE_DISTANCE, duration=duration, margin=MARGIN,
                           sample_rate=SAMPLE_RATE)
    return scan_joint_trajectory(plan)


def uv_scan_loop(joint_trajectory: JointTrajectory, *, joint_law: str = "inverse_dynamics",
                         kp=OMEGA ** 2, kd=2.0 * ZETA * OMEGA, period: float | None = CONTROL_PERIOD,
                         model_perturbation: PumaPerturbation | None = None,
                         log_period: float = 1.0 / COVERAGE_RATE) -> Scheme:
    r"""The UV scan in closed loop (document 001, ch. 6): joint trajectory → joint control → Puma 560.

    The planned lamp trajectory, converted to joint space on one IK branch, is played by a
    joint trajectory source and tracked by ``joint_law`` (sampled at ``period``):

    .. math::

        u = \hat M(q)\big(\ddot q_d + K_d(\dot q_d - \dot q) + K_p(q_d - q)\big) + \hat n(q, \dot q)
        \quad (\texttt{inverse\_dynamics}), \qquad
        u = \hat g(q) + K_p(q_d - q) + K_d(\dot q_d - \dot q) \quad (\texttt{pd\_gravity}).

    Parameters
    ----------
    joint_trajectory : JointTrajectory
        The scan in joint space (:func:`~drake_robctl.planners.uv_scan.scan_joint_trajectory`).
    joint_law : {"inverse_dynamics", "pd_gravity"}
        The joint-space law.
    kp, kd : float, array_like (6,) or (6, 6)
        Its gains (inverse dynamics: ω², 2ζω; PD + gravity: N·m/rad, N·m·s/rad).
    period : float or None
        Control sample period (s), or ``None`` for the continuous law.
    model_perturbation : PumaPerturbation, optional
        Perturbation of the controller's model (default: nominal, as the plant).
    log_period : float
        Period of the ``state`` scope (s).

    Returns
    -------
    Scheme
        The loop of :func:`~drake_robctl.schemes.joint_space.joint_control_loop`, named
        ``uv_scan_closed_loop``: blocks ``trajectory``, ``controller``, ``puma560``; scopes
        ``state``, ``desired_state``, ``actuation``; ``initialize`` puts the robot on the
        trajectory's start (position and velocity); ``info``: ``trajectory``, ``log_period``.

    Raises
    ------
    ValueError
        If ``joint_law`` is unknown, or on a bad gain, ``period`` or ``log_period``.
    """
    if joint_law not in JOINT_LAWS:
        raise ValueError(f"joint_law must be one of {JOINT_LAWS}, got {joint_law!r}")
    log_period = check_positive("log_period", log_period)
    model = make_puma560_plant(perturbation=model_perturbation)
    return joint_control_loop(joint_trajectory,
                              make_joint_controller(joint_law, model, kp, kd, period=period),
                              model_plant=model, log_period=log_period,
                              name="uv_scan_closed_loop", controller_name=joint_law)
