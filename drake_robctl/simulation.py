"""Running a diagram: a thin, guarded wrapper around Drake's :class:`Simulator`.

The wrapper advances in chunks and checks the state between them, so that a simulation
whose state becomes NaN or grows without bound stops with a
:class:`SimulationDivergedError` that says *when*, instead of hanging in ever-smaller
integrator steps.  A wall-clock budget can be given for the same reason.

Inside :func:`simulation_progress` (``robctl run`` uses it), a simulation that has taken more
than a few seconds of wall time shows a tqdm bar in *simulated* time on stderr.  It is updated
after the guard's checks between chunks (no extra chunks, at most two redraws a second), so it
costs nothing measurable.
"""

from __future__ import annotations

import os
import sys
import threading
import time as _time
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import Context, Diagram

from .validation import check_positive

__all__ = [
    "PROGRESS_AFTER_ENV",
    "SimulationDivergedError",
    "SimulationSettings",
    "simulator_config",
    "simulate",
    "simulation_progress",
]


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



def simulator_config(settings: SimulationSettings) -> SimulatorConfig:
    """Drake's ``SimulatorConfig`` for ``settings``: its integrator, accuracy and largest step,
    error control unless the scheme is a fixed-step Euler, no real-time pacing and no publish
    at every step (what :func:`simulate` and the benchmarks run with)."""
    return SimulatorConfig(integration_scheme=settings.integrator,
                           max_step_size=settings.max_step, accuracy=settings.accuracy,
                           use_error_control=settings.integrator not in (
                               "explicit_euler", "semi_explicit_euler"),
                           target_realtime_rate=0.0, publish_every_time_step=False)


#: Environment variable: wall seconds before a simulation shows its progress bar (default 3).
PROGRESS_AFTER_ENV = "ROBCTL_PROGRESS_AFTER"
_DEFAULT_PROGRESS_AFTER = 3.0
#: Wall seconds a simulation waits before showing its bar; None: no bar (outside the block).
_PROGRESS_AFTER: ContextVar[float | None] = ContextVar("robctl_progress_after", default=None)


def _progress_after_from_env() -> float:
    text = os.environ.get(PROGRESS_AFTER_ENV, "").strip()
    if not text:
        return _DEFAULT_PROGRESS_AFTER
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not value >= 0.0:  # also NaN
        raise ValueError(f"{PROGRESS_AFTER_ENV} must be a number of seconds >= 0, got {text!r}")
    return value


@contextmanager
def simulation_progress(enabled: bool = True, after: float | None = None):
    """Show a progress bar in simulated time for each long simulation run inside the block.

    Parameters
    ----------
    enabled : bool
        False: no bar (the block does nothing).
    after : float, optional
        Wall seconds a simulation runs before its bar appears (a short run never shows one);
        default ``$ROBCTL_PROGRESS_AFTER`` or 3.
    """
    if enabled:
        after = _progress_after_from_env() if after is None else check_positive(
            "after", after, allow_zero=True)
    token = _PROGRESS_AFTER.set(after if enabled else None)
    try:
        yield
    finally:
        _PROGRESS_AFTER.reset(token)


class _SimulationBar:
    """A tqdm bar over ``duration`` simulated seconds that appears after ``after`` wall seconds.

    The simulated time is set after each guard chunk (:meth:`update`); a daemon thread redraws
    the bar twice a second once it is shown, so that a run of a few long chunks (or one)
    still shows its wall time passing.  The thread only redraws: it never touches the
    simulator, and between redraws it sleeps.
    """

    REFRESH = 0.5  # s of wall time between redraws

    def __init__(self, duration: float, after: float):
        from tqdm.auto import tqdm

        self._after = after
        self._start = _time.monotonic()
        self._bar = tqdm(total=duration, desc="simulating", delay=after, mininterval=self.REFRESH,
                         leave=False, file=sys.stderr, dynamic_ncols=True,
                         bar_format="{desc}: {percentage:3.0f}%|{bar}| t = {n:.4g} of "
                                    "{total:.4g} s simulated [{elapsed}<{remaining}]")
        self._shown = False  # drawn by the redraw thread (tqdm's own close does not know it)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._redraw, name="robctl-progress", daemon=True)
        self._thread.start()

    def _redraw(self) -> None:
        while not self._stop.wait(self.REFRESH):
            if _time.monotonic() - self._start >= self._after:
                self._bar.refresh()
                self._shown = True

    def update(self, t: float) -> None:
        self._bar.update(t - self._bar.n)

    def close(self) -> None:
        self._stop.set()
        self._thread.join()
        bar = self._bar
        drawn_by_tqdm = bar.last_print_t >= bar.start_t + bar.delay
        bar.close()
        if self._shown and not drawn_by_tqdm:
            # tqdm clears only a bar it drew itself: end the line the redraws left, so that what
            # follows (a message, an error line) starts on a line of its own
            sys.stderr.write("\n")


def _progress_bar(duration: float) -> _SimulationBar | None:
    """The bar of a simulation, or None outside :func:`simulation_progress`."""
    after = _PROGRESS_AFTER.get()
    return None if after is None else _SimulationBar(duration, after)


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
    ApplySimulatorConfig(simulator_config(settings), simulator)
    root = simulator.get_mutable_context()
    t0 = root.get_time()
    start = _time.monotonic()
    try:
        simulator.Initialize()
    except RuntimeError as err:  # an integrator or system error at t0
        raise SimulationDivergedError(t0, str(err)) from err
    bar = _progress_bar(duration)
    try:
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
            if bar is not None:
                bar.update(root.get_time() - t0)
    finally:
        if bar is not None:
            bar.close()
    return simulator
