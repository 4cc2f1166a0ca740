"""The report run in parallel: the same outputs as one after another, in less wall time.

Two real, cheap experiments (short durations) are reported serially (``workers=1``) and on
two worker processes, and every file that says what was measured is compared.  The
scheduling, the failures, the warnings, a resume and a SIGTERM are checked on the sleeping
experiments of ``report_fixtures``, which the workers import.
"""

from __future__ import annotations

import json
import logging
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

import report_fixtures as fx
from drake_robctl import cli
from drake_robctl.experiments import registry
from drake_robctl.experiments.registry import Experiment, Parameter
from drake_robctl.report import _schedule, build_report
from drake_robctl.sweeps import cluster

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent
ONLY = ["ch1-line-q5-0", "dob-siso-step-load"]  # the second has two claims
QUICK = {"duration": 1.5, "samples": 11}
#: The files of a run that hold what it measured (run.json holds its wall time, which differs).
SAME = ("metrics.json", "params.json", "figures.json")

# importing report_fixtures registers its experiments (as the workers need); in this process
# they are registered only while this module's tests run
fx.unregister()


@pytest.fixture(scope="module", autouse=True)
def fixtures_registered():
    fx.register()
    yield
    fx.unregister()


def _files(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def _no_cluster(*args, **kwargs):
    raise AssertionError("a Dask cluster was started")


@pytest.mark.timeout(240)
def test_parallel_report_writes_what_the_serial_one_writes_and_resumes(tmp_path, monkeypatch,
                                                                       capfd):
    serial, parallel = tmp_path / "serial", tmp_path / "parallel"
    a = build_report(serial, only=ONLY, overrides=QUICK, progress=False, workers=1)
    b = build_report(parallel, only=ONLY, overrides=QUICK, progress=False, workers=2)
    # the workers' stderr is this process's: nothing there, not even when they exit (a
    # Meshcat destroyed in another thread than its own aborted them with a C++ assertion)
    err = capfd.readouterr().err
    assert "Traceback" not in err and "terminate called" not in err, err
    assert not a.failures and not b.failures
    assert list(a.results) == list(b.results) == ONLY  # report order, not completion order
    # the experiments ran in the workers, not here
    assert all(not r.skipped for r in b.results.values())
    for name in ("claims.json", "failures.json", "index.html"):
        assert (serial / name).read_text() == (parallel / name).read_text(), name
    for exp_id in ONLY:
        assert _files(serial / exp_id) == _files(parallel / exp_id)
        for name in SAME:
            assert (serial / exp_id / name).read_text() == (parallel / exp_id / name).read_text()
    assert not list(parallel.glob(".*.tmp-*"))  # no staging folder left
    # a second report finds every run finished: nothing runs, no cluster is started
    monkeypatch.setattr(cluster, "dask_client", _no_cluster)
    again = build_report(parallel, only=ONLY, overrides=QUICK, progress=False, workers=2)
    assert all(r.skipped for r in again.results.values()) and list(again.results) == ONLY
    assert again.claims == b.claims


def _events(log: Path) -> list[dict]:
    return [json.loads(line) for line in log.read_text().splitlines()]


@pytest.mark.timeout(240)
def test_workers_start_the_costliest_first_report_failures_and_warnings(tmp_path, monkeypatch,
                                                                        capsys, caplog):
    caplog.set_level(logging.DEBUG, logger="drake_robctl.report")
    log = tmp_path / "events.jsonl"
    monkeypatch.setenv(fx.LOG_ENV, str(log))
    here = registry.register(Experiment(  # registered in this process only: runs here
        "test-par-here", "here", "test", "this process only", (Parameter("hold", 0.0, "s"),),
        lambda params, ctx: {"pid": float(os.getpid())}, metrics=("pid",), cost=100.0))
    try:
        rep = build_report(tmp_path / "rep", only=[*fx.IDS, here.id], workers=2,
                           imports=["report_fixtures"], animate=False, progress=False)
    finally:
        registry.EXPERIMENTS.remove(here.id)
    err = capsys.readouterr().err
    # results and failures in report order; the broken run's traceback, the others finished
    assert list(rep.results) == [i for i in [*fx.IDS, here.id] if i != "test-par-broken"]
    assert list(rep.failures) == ["test-par-broken"]
    assert "Traceback" in rep.failures["test-par-broken"]
    assert "RuntimeError: broken on purpose" in rep.failures["test-par-broken"]
    failures = json.loads((tmp_path / "rep" / "failures.json").read_text())
    assert failures == rep.failures
    # the warning of a run in a worker is one line naming the experiment
    assert "test-par-warn: UserWarning: on the limit\n" in err
    # the fixtures ran in two other processes; the experiment only this process knows, here
    pids = {i: int(r.metrics["pid"]) for i, r in rep.results.items()}
    assert pids.pop(here.id) == os.getpid()
    assert len(set(pids.values())) == 2 and os.getpid() not in pids.values()
    # the client submits the costliest ready one whenever a worker is free: test-par-here
    # (100) and test-par-slow (5) first, the reader (10) only once the run it reads is back,
    # and test-par-cheap (1, the first in report order) after the others that are ready
    steps = [r.getMessage() for r in caplog.records if r.name == "drake_robctl.report"]
    assert steps[:2] == [f"submitted {here.id}", "submitted test-par-slow"], steps
    assert steps.index("submitted test-par-reader") > steps.index("came back: test-par-slow")
    for costlier in ("test-par-warn", "test-par-broken"):
        assert steps.index(f"submitted {costlier}") < steps.index("submitted test-par-cheap")
    assert len(steps) == 2 * (len(fx.IDS) + 1)
    # and the workers really started the reader after the run it reads had ended
    when = {(e["id"], e["event"]): e["t"] for e in _events(log)}
    assert when[("test-par-reader", "start")] >= when[("test-par-slow", "end")]
    assert rep.results["test-par-reader"].metrics["found"] == 1.0
    assert next(c for c in rep.claims if c["id"] == fx.CLAIM_ID)["holds"] is True
    # resume: the finished runs are read back, only the failed one runs again (here, alone)
    log.unlink()
    again = build_report(tmp_path / "rep", only=list(fx.IDS), workers=2,
                         imports=["report_fixtures"], animate=False, progress=False)
    assert [e["id"] for e in _events(log) if e["event"] == "start"] == ["test-par-broken"]
    assert all(r.skipped for r in again.results.values())
    assert list(again.failures) == ["test-par-broken"]


def test_schedule_orders_by_cost_then_report_order_and_waits_only_for_earlier_reads():
    exps = {e.id: e for e in fx.EXPERIMENTS}
    order, waits = _schedule(list(fx.EXPERIMENTS))
    assert [e.id for e in order] == ["test-par-reader", "test-par-slow", "test-par-warn",
                                     "test-par-broken", "test-par-cheap"]
    assert waits["test-par-reader"] == {"test-par-slow"}
    # a read run that is not in this report (or comes after the reader) is not waited for
    _, waits = _schedule([exps["test-par-reader"], exps["test-par-slow"]])
    assert waits["test-par-reader"] == set()
    _, waits = _schedule([exps["test-par-reader"]])
    assert waits == {"test-par-reader": set()}


class _ClusterWanted(Exception):
    pass


def _wanted(workers, scheduler, n_tasks, *args, **kwargs):
    raise _ClusterWanted(workers, n_tasks)


def test_by_default_quick_experiments_run_here_and_costly_ones_on_one_worker_per_core(
        tmp_path, monkeypatch):
    monkeypatch.setattr(cluster, "dask_client", _wanted)
    # 1 + 3 expected seconds: starting workers would cost more than it saves
    rep = build_report(tmp_path, only=["test-par-cheap", "test-par-warn"], progress=False,
                       overrides={"hold": 0.0, "pause": 0.0})
    assert {int(r.metrics["pid"]) for r in rep.results.values()} == {os.getpid()}
    # 20 expected seconds (PARALLEL_MIN_COST): one worker per core, at most one per run
    only = ["test-par-slow", "test-par-broken", "test-par-warn", "test-par-reader"]
    for cores, workers in ((3, 3), (8, 4)):
        monkeypatch.setattr(cluster, "default_workers", lambda cores=cores: cores)
        with pytest.raises(_ClusterWanted) as wanted:
            build_report(tmp_path, only=only, progress=False)
        assert wanted.value.args == (workers, 4)


@pytest.mark.parametrize("value", ["0", "-2", "abc", "1.5", ""])
def test_a_bad_workers_value_is_one_line_naming_it_with_exit_code_2(value, tmp_path, capsys):
    code = cli.main(["report", "--only", "ch1-line-q5-0", "--out", str(tmp_path / "r"),
                     "--workers", value])
    err = capsys.readouterr().err
    assert code == 2
    assert err == f"robctl: error: --workers must be an integer >= 1, got {value!r}\n"
    assert not (tmp_path / "r").exists()  # refused before anything is written
    with pytest.raises(ValueError, match=r"workers \(--workers\) must be an integer >= 1"):
        build_report(tmp_path / "r", only=["ch1-line-q5-0"], workers=0)


def test_an_import_that_fails_is_one_line_with_exit_code_2(tmp_path, capsys):
    code = cli.main(["report", "--import", "no_such_module_here", "--out", str(tmp_path / "r")])
    assert code == 2
    assert capsys.readouterr().err == ("robctl: error: --import 'no_such_module_here': No module "
                                       "named 'no_such_module_here'\n")
    assert not (tmp_path / "r").exists()


def _live_in_group(pgid: int) -> list[psutil.Process]:
    live = []
    for proc in psutil.process_iter(["status"]):
        try:
            if os.getpgid(proc.pid) == pgid and proc.info["status"] != psutil.STATUS_ZOMBIE:
                live.append(proc)
        except (ProcessLookupError, psutil.Error):
            pass
    return live


@pytest.mark.timeout(180)
def test_sigterm_stops_the_workers_keeps_finished_runs_and_leaves_no_staging(tmp_path):
    out = tmp_path / "rep"
    env = {**os.environ, "MPLBACKEND": "Agg",
           "PYTHONPATH": os.pathsep.join([str(ROOT), str(TESTS), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.Popen(
        [sys.executable, "-m", "drake_robctl.cli", "report", "--import", "report_fixtures",
         "--only", "test-par-cheap", "test-par-slow", "--set", "hold=60", "--workers", "2",
         "--out", str(out)],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        # test-par-cheap has no hold (it pauses 0.3 s): wait until it has finished and
        # test-par-slow is in flight in the other worker
        while not ((out / "test-par-cheap" / "metrics.json").exists()
                   and list(out.glob(".test-par-slow.tmp-*"))):
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "the runs did not start"
            time.sleep(0.1)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
        deadline = time.monotonic() + 20
        while _live_in_group(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.2)
        left = _live_in_group(proc.pid)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "Traceback" not in err and "terminated by SIGTERM" in err
    assert not left, [p.cmdline() for p in left]  # no worker outlives the report
    assert not list(out.glob(".*.tmp-*"))  # the killed run's staging folder is gone
    assert not (out / "test-par-slow").exists()  # no folder of the killed run
    assert json.loads((out / "test-par-cheap" / "metrics.json").read_text())  # kept
