"""Computation per control step: the wall time of one evaluation of a controller's law.

A control law is timed on recorded inputs, one sample at a time: the inputs of the
controller's own context are set (not timed), then one control step is evaluated and timed
with ``time.perf_counter_ns``.  A sampled law's step is its periodic discrete update
(``EvalUniquePeriodicDiscreteUpdate``: everything it computes in one control step), a
continuous law's step is one evaluation of its ``actuation`` output.  Several laws are timed
*interleaved*, sample by sample, so that a slower moment of the machine affects them alike
and their ratio does not depend on the machine's load.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import numpy as np

__all__ = ["step_evaluator", "interleaved_step_times"]


def step_evaluator(system, context) -> Callable[[], object]:
    """A callable evaluating one control step of ``system`` in its own ``context``.

    ``system.period`` not ``None`` (a sampled law): its unique periodic discrete update;
    otherwise one evaluation of ``get_output_port_actuation()``.
    """
    if getattr(system, "period", None) is not None:
        return lambda: system.EvalUniquePeriodicDiscreteUpdate(context)
    port = system.get_output_port_actuation()
    return lambda: port.Eval(context)


def interleaved_step_times(evaluators: Sequence[tuple[Callable[[int], None], Callable[[], object]]],
                           samples: Sequence[int], *, repeats: int = 3) -> list[np.ndarray]:
    """Per-sample wall times (µs) of each ``(prepare, evaluate)`` pair, interleaved.

    For every sample ``k`` the evaluators run one after the other; each is timed ``repeats``
    times, ``prepare(k)`` before each (so no cached result is reused, and setting the inputs
    is not timed), and the minimum is kept.

    Parameters
    ----------
    evaluators : sequence of (callable, callable)
        ``prepare(k)`` sets the inputs of sample ``k``; ``evaluate()`` is timed.
    samples : sequence of int
        The sample indices.
    repeats : int
        Timings per sample and evaluator (>= 1); the minimum is kept.

    Returns
    -------
    list of ndarray
        One ``(len(samples),)`` array per evaluator (µs).
    """
    if int(repeats) != repeats or repeats < 1:
        raise ValueError(f"repeats must be an integer >= 1, got {repeats!r}")
    out = [np.empty(len(samples)) for _ in evaluators]
    clock = time.perf_counter_ns
    for i, k in enumerate(samples):
        for j, (prepare, evaluate) in enumerate(evaluators):
            best = np.inf
            for _ in range(int(repeats)):
                prepare(k)
                start = clock()
                evaluate()
                best = min(best, clock() - start)
            out[j][i] = best * 1e-3
    return out
