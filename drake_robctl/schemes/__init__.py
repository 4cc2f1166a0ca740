"""Every block scheme of the three documents, one builder per figure.

A builder takes typed arguments (plant or perturbation, gains, trajectory, periods), never
an experiment's parameter dict, and returns a :class:`Scheme`; :func:`simulate_scheme`
runs any scheme and returns its scopes as :class:`Logs`.  :data:`CATALOG` lists every
figure with its builder (the source of ``robctl diagrams``).
"""

from .scheme import Logs, Scheme, SchemeAssembly, simulate_scheme

__all__ = ["Logs", "Scheme", "SchemeAssembly", "simulate_scheme"]
