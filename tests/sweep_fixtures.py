"""A cheap experiment and a study, registered on import, for the sweep tests.

Dask workers in other processes import this module (``--import sweep_fixtures``, with
``tests/`` on ``PYTHONPATH``) so that they know ``test-sweep-decay``.

The experiment integrates the scalar Bernoulli equation

.. math::

    \\dot x = -x / \\tau + c\\,x^2, \\qquad x(0) = x_0,

whose solution is known in closed form (:func:`solution`): with :math:`a = 1/\\tau`,

.. math::

    x(t) = \\frac{a x_0 e^{-a t}}{a - c x_0 (1 - e^{-a t})},

which blows up in finite time when :math:`c x_0 > a`.  The run uses SciPy's ``DOP853`` with
an event on :math:`|x| = ` ``bound`` and raises
:class:`~drake_robctl.simulation.SimulationDivergedError` when the event fires, so a sweep over
``c`` has real divergent runs.  ``hold`` adds wall time (a sleep) to make runs last long enough
to interrupt a sweep midway; ``crash`` kills the worker process.  When the environment
variable :data:`LOG_ENV` names a file, each execution appends one JSON line to it.
"""

from __future__ import annotations

import json
import math
import os
import time

import numpy as np
from scipy.integrate import solve_ivp

from drake_robctl.experiments import registry
from drake_robctl.experiments.registry import Experiment, Parameter
from drake_robctl.simulation import SimulationDivergedError
from drake_robctl.sweeps import studies as study_registry
from drake_robctl.sweeps.studies import Study

EXPERIMENT_ID = "test-sweep-decay"
STUDY_ID = "test-sweep-study"
LOG_ENV = "ROBCTL_SWEEP_FIXTURE_LOG"


def solution(t, x0, tau, c):
    """Closed-form :math:`x(t)` of the Bernoulli equation."""
    a = 1.0 / tau
    u = np.exp(-a * np.asarray(t, dtype=float))
    return a * x0 * u / (a - c * x0 * (1.0 - u))


def integral(T, x0, tau, c):
    """Closed-form :math:`\\int_0^T x\\,dt = -\\ln(1 - c x_0 (1 - e^{-aT})/a) / c` (``x0 (1 -
    e^{-aT}) / a`` for ``c = 0``)."""
    a = 1.0 / tau
    w = 1.0 - math.exp(-a * T)
    return x0 * w / a if c == 0 else -math.log1p(-c * x0 * w / a) / c


def escape_time(x0, tau, c, bound):
    """The time at which :math:`x(t)` reaches ``bound`` (> x0 > 0), or inf if it never does."""
    a = 1.0 / tau
    denom = x0 * (a - bound * c)
    u = bound * (a - c * x0) / denom if denom != 0 else -1.0
    return -math.log(u) / a if 0 < u < 1 else math.inf


def _log_execution(params):
    path = os.environ.get(LOG_ENV)
    if not path:
        return
    line = json.dumps({"x0": params["x0"], "tau": params["tau"], "c": params["c"],
                       "pid": os.getpid()}) + "\n"
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, line.encode())  # one short O_APPEND write: atomic between processes
    finally:
        os.close(fd)


def _run(params, ctx):
    _log_execution(params)
    if params["crash"]:
        os._exit(17)  # a hard crash of the worker process, as a segfault would be
    a, c, bound = 1.0 / params["tau"], params["c"], params["bound"]

    def rhs(t, y):
        return [-a * y[0] + c * y[0] ** 2, y[0]]

    def escape(t, y):
        return abs(y[0]) - bound

    escape.terminal = True
    sol = solve_ivp(rhs, (0.0, params["duration"]), [params["x0"], 0.0], method="DOP853",
                    rtol=1e-11, atol=1e-12, events=escape, dense_output=True)
    if sol.status == 1:
        raise SimulationDivergedError(sol.t_events[0][0], f"|x| reached bound = {bound:g}")
    if not sol.success:  # pragma: no cover (DOP853 on this smooth problem)
        raise SimulationDivergedError(sol.t[-1], sol.message)
    if params["hold"] > 0:
        time.sleep(params["hold"])
    xs = sol.sol(np.linspace(0.0, params["duration"], params["points"]))[0]
    return {"final": sol.y[0, -1], "integral": sol.y[1, -1], "peak": float(np.abs(xs).max()),
            "steps": float(sol.t.size)}


EXPERIMENT = Experiment(
    id=EXPERIMENT_ID, title="Bernoulli decay (sweep fixture)", source="test",
    description="x' = -x/tau + c x^2 integrated with DOP853; diverges when c x0 > 1/tau.",
    parameters=(Parameter("x0", 1.0, "", "initial state"),
                Parameter("tau", 0.5, "s", "time constant", low=1e-6),
                Parameter("c", 0.0, "1/s", "quadratic positive feedback"),
                Parameter("duration", 1.0, "s", "simulated time", low=1e-6),
                Parameter("bound", 1e3, "", "|x| declared diverged", low=1.0),
                Parameter("points", 50, "", "output samples for the peak", low=2),
                Parameter("hold", 0.0, "s", "extra wall time per run (a sleep)", low=0.0,
                          high=10.0),
                Parameter("crash", False, "", "kill the worker process")),
    run=_run, metrics=("final", "integral", "peak", "steps"))

STUDY = Study(
    id=STUDY_ID, description="fast vs slow decay on the same perturbed initial states",
    arms=(("fast", EXPERIMENT_ID, {"tau": 0.25}), ("slow", EXPERIMENT_ID, {"tau": 1.0})),
    samples={"x0": "normal:1.0:0.1"}, n_samples=4, seed=7)


def register() -> None:
    """Register the experiment and the study (idempotent)."""
    registry.register(EXPERIMENT)
    study_registry.register_study(STUDY)


def unregister() -> None:
    """Remove them again (so other test modules do not see them)."""
    registry.EXPERIMENTS.remove(EXPERIMENT_ID)
    study_registry.STUDIES.remove(STUDY_ID)


register()
