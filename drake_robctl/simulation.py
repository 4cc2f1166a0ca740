"""Running a diagram: a thin, guarded wrapper around Drake's :class:`Simulator`.

The wrapper advances in chunks and checks the state between them, so that a simulation
whose state becomes NaN or grows without bound stops with a
:class:`SimulationDivergedError` that says *when*, instead of hanging in ever-smaller
integrator steps.  A wall-clock budget can be given for the same reason.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import Context, Diagram

from .validation import check_positive

__all__ = ["SimulationDivergedError", "SimulationSettings", "simulate"]


class SimulationDivergedError(RuntimeError):
    """The simulated state became non-finite, left its bound, or the integrator gave up.

    Attributes
    ----------
    time : float
        Simulated time (s) of the last state that was checked.
    reason : str
        What was detected.
    """

    def __init__(self, time: float, reason: str):
        super().__init__(f"simulation diverged at t = {time:.6g} s: {reason}")
        self.time = float(time)
        self.reason = reason


@dataclass(frozen=True)
class SimulationSettings:
    """Integrator and guard settings.

    Attributes
    ----------
    integrator : str
        Drake integration scheme name (``SimulatorConfig.integration_scheme``), e.g.
        ``"runge_kutta3"``, ``"implicit_euler"``, ``"radau3"``.
    accuracy : float
        Target accuracy of error-controlled integrators.
    max_step : float
        Largest integrator step (s).
    state_bound : float
        Largest allowed absolute value of any state entry before the run is declared diverged.
    chunks : int
        The run is advanced in this many pieces; the state is checked after each.
    wall_timeout : float or None
        Wall-clock budget (s); exceeding it raises :class:`SimulationDivergedError`.
    """

    integrator: str = "runge_kutta3"
    accuracy: float = 1e-6
    max_step: float = 1e-2
    state_bound: float = 1e6
    chunks: int = 200
    wall_timeout: float | None = None


def _state_vector(context: Context) -> np.ndarray:
    parts = [context.get_continuous_state_vector().CopyToVector()]
    discrete = context.get_discrete_state()
    for i in range(discrete.num_groups()):
        parts.append(discrete.get_vector(i).CopyToVector())
    return np.concatenate(parts) if parts else np.zeros(0)


def simulate(diagram: Diagram, duration: float, *, context: Context | None = None,
             settings: SimulationSettings = SimulationSettings(), progress=None) -> Simulator:
    """Simulate ``diagram`` for ``duration`` seconds from ``context`` (default context if None).

    Parameters
    ----------
    diagram : Diagram
        The system to run.
    duration : float
        Simulated time (s), > 0.
    context : Context, optional
        Initial root context (modified in place); the diagram's default context if omitted.
    settings : SimulationSettings
        Integrator and divergence guards.
    progress : callable, optional
        Called as ``progress(t, duration)`` after each chunk.

    Returns
    -------
    Simulator
        The simulator after the run (its context holds the final state).

    Raises
    ------
    SimulationDivergedError
        If the state becomes non-finite or exceeds ``settings.state_bound``, if the integrator
        fails, or if ``settings.wall_timeout`` is exceeded.
    """
    check_positive("duration", duration)
    simulator = Simulator(diagram, context) if context is not None else Simulator(diagram)
    ApplySimulatorConfig(SimulatorConfig(integration_scheme=settings.integrator,
                                         max_step_size=settings.max_step,
                                         accuracy=settings.accuracy,
                                         use_error_control=settings.integrator not in (
                                             "explicit_euler", "semi_explicit_euler"),
                                         target_realtime_rate=0.0,
                                         publish_every_time_step=False), simulator)
    root = simulator.get_mutable_context()
    t0 = root.get_time()
    start = _time.monotonic()
    try:
        simulator.Initialize()
    except RuntimeError as err:  # an integrator or system error at t0
        raise SimulationDivergedError(t0, str(err)) from err
    for k in range(1, settings.chunks + 1):
        t_next = t0 + duration * k / settings.chunks
        try:
            simulator.AdvanceTo(t_next)
        except RuntimeError as err:
            raise SimulationDivergedError(root.get_time(), str(err)) from err
        x = _state_vector(root)
        if not np.all(np.isfinite(x)):
            raise SimulationDivergedError(root.get_time(), "the state is not finite (NaN or inf)")
        if x.size and np.abs(x).max() > settings.state_bound:
            raise SimulationDivergedError(
                root.get_time(), f"|state| = {np.abs(x).max():.3g} exceeds state_bound = "
                                 f"{settings.state_bound:g}")
        if settings.wall_timeout is not None and _time.monotonic() - start > settings.wall_timeout:
            raise SimulationDivergedError(
                root.get_time(), f"wall-clock budget of {settings.wall_timeout:g} s exceeded")
        if progress is not None:
            progress(root.get_time() - t0, duration)
    return simulator
