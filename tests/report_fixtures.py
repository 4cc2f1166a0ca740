"""Cheap experiments for the parallel-report tests, registered on import.

The workers of a parallel report are other processes: they import this module
(``build_report(..., imports=["report_fixtures"])`` or ``robctl report --import
report_fixtures``, with ``tests/`` on the path) to know these experiments.

Each experiment sleeps ``hold`` seconds (``test-par-cheap``: ``pause``, so that ``--set
hold=60`` leaves it short) and returns the process id that ran it; when the
environment variable :data:`LOG_ENV` names a file, it appends ``{"id", "event", "t", "pid"}``
lines to it when it starts and ends, so a test can see the order the report started them.
Registration (report) order and costs:

=================  =====  ===============================================================
id                 cost   what else
=================  =====  ===============================================================
test-par-cheap     1      (first in report order, cheapest: started last)
test-par-slow      5
test-par-broken    2      raises ``RuntimeError("broken on purpose")``
test-par-warn      3      warns ``UserWarning: on the limit``
test-par-reader    10     reads the finished run of ``test-par-slow`` (``reads_runs``):
                          metric ``found`` is 1 if it was there when the reader started
=================  =====  ===============================================================
"""

from __future__ import annotations

import json
import os
import time
import warnings
from pathlib import Path

from drake_robctl.experiments import registry
from drake_robctl.experiments.registry import Claim, ClaimResult, Experiment, Parameter

LOG_ENV = "ROBCTL_REPORT_FIXTURE_LOG"
IDS = ("test-par-cheap", "test-par-slow", "test-par-broken", "test-par-warn", "test-par-reader")
CLAIM_ID = "test-par-claim"


def _log(exp_id: str, event: str) -> None:
    path = os.environ.get(LOG_ENV)
    if not path:
        return
    line = json.dumps({"id": exp_id, "event": event, "t": time.time(), "pid": os.getpid()})
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, (line + "\n").encode())  # one short O_APPEND write: atomic
    finally:
        os.close(fd)


def _runner(exp_id: str, *, fail: bool = False, warn: bool = False, reads: str | None = None):
    def run(params, ctx):
        _log(exp_id, "start")
        found = None
        if reads is not None:
            found = float((Path(ctx.out_dir).parent / reads / "metrics.json").is_file())
        if warn:
            warnings.warn("on the limit", UserWarning, stacklevel=1)
        time.sleep(params["hold"] if "hold" in params else params["pause"])
        _log(exp_id, "end")
        if fail:
            raise RuntimeError("broken on purpose")
        return {"pid": float(os.getpid()), **({"found": found} if found is not None else {})}

    return run


def _experiment(exp_id: str, cost: float, sleep: str = "hold", **kind) -> Experiment:
    return Experiment(exp_id, exp_id, "test", "a sleep (report fixture)",
                      (Parameter(sleep, 0.3, "s", "wall seconds of the run", low=0.0,
                                 high=120.0),),
                      _runner(exp_id, **kind), metrics=("pid",), cost=cost,
                      reads_runs=(kind["reads"],) if kind.get("reads") else ())


EXPERIMENTS = (_experiment("test-par-cheap", 1.0, sleep="pause"), _experiment("test-par-slow", 5.0),
               _experiment("test-par-broken", 2.0, fail=True),
               _experiment("test-par-warn", 3.0, warn=True),
               _experiment("test-par-reader", 10.0, reads="test-par-slow"))
CLAIM = Claim(CLAIM_ID, "test", "the reader found the slow run", "1", ("test-par-reader",),
              lambda m: ClaimResult(f"found = {m['test-par-reader']['found']:g}",
                                    m["test-par-reader"]["found"] == 1.0))


def register() -> None:
    """Register the experiments and the claim (idempotent)."""
    for exp in EXPERIMENTS:
        registry.register(exp)
    registry.register_claim(CLAIM)


def unregister() -> None:
    """Remove them again (so that other test modules do not see them)."""
    for exp in EXPERIMENTS:
        registry.EXPERIMENTS.remove(exp.id)
    registry.CLAIMS.remove(CLAIM_ID)


register()
