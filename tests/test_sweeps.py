"""Sweeps on Dask: spec parsing, the content-addressed store, resuming, failures, studies, CLI.

The runs are the closed-form Bernoulli decay of ``sweep_fixtures`` (``test-sweep-decay``), so
every stored metric is checked against its exact value.  A real Dask scheduler and two
workers run as separate processes on loopback for the whole module.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import sweep_fixtures as fx
from drake_robctl import __version__, atomic_io, cli
from drake_robctl.experiments.registry import UnknownExperimentError
from drake_robctl.sweeps import cli as sweep_cli
from drake_robctl.sweeps.engine import plan_sweep, run_sweep
from drake_robctl.sweeps.spec import Distribution, SweepSpec, grid_values
from drake_robctl.sweeps.store import ResultStore, RunRecord, run_key
from drake_robctl.sweeps.studies import Study, UnknownStudyError, get_study

TESTS = Path(__file__).resolve().parent
EXP = fx.EXPERIMENT_ID
IMPORTS = ["sweep_fixtures"]
SUBPROCESS_TIMEOUT = 90


# importing sweep_fixtures registers its experiment and study (as the workers need); in this
# process they are registered only while this module's tests run, not during the others'
fx.unregister()


@pytest.fixture(scope="module", autouse=True)
def fixture_registered():
    fx.register()
    yield
    fx.unregister()


def _env(**extra) -> dict:
    path = os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return {**os.environ, "PYTHONPATH": path, "MPLBACKEND": "Agg", **extra}


def _stop(proc: subprocess.Popen) -> None:
    """Terminate a process started in its own session, with its children; SIGKILL if needed."""
    if proc.poll() is not None:
        return
    try:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=10)
    except (ProcessLookupError, subprocess.TimeoutExpired):
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait(timeout=10)


@dataclass
class DaskCluster:
    address: str
    log: Path  # every execution of the fixture experiment appends a line here
    worker_pids: set


@pytest.fixture(scope="module")
def dask_cluster(tmp_path_factory):
    """A scheduler and two single-threaded workers, each a separate process on 127.0.0.1."""
    from distributed import Client

    folder = tmp_path_factory.mktemp("dask")
    log = folder / "executions.log"
    env = _env(**{fx.LOG_ENV: str(log)})
    scheduler_file = folder / "scheduler.json"
    procs = []
    out = open(folder / "cluster.log", "w")

    def start(*args):
        procs.append(subprocess.Popen([sys.executable, "-m", *args], env=env, stdout=out,
                                      stderr=subprocess.STDOUT, start_new_session=True))

    try:
        start("distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0",
              "--no-dashboard", "--dashboard-address", ":0", "--scheduler-file", str(scheduler_file), "--idle-timeout", "600")
        deadline = time.monotonic() + 60
        while not scheduler_file.exists():
            assert procs[0].poll() is None, (folder / "cluster.log").read_text()
            assert time.monotonic() < deadline, "the scheduler did not start"
            time.sleep(0.1)
        address = json.loads(scheduler_file.read_text())["address"]
        for i in range(2):
            start("distributed.cli.dask_worker", address, "--nthreads", "1", "--no-dashboard",
                  "--host", "127.0.0.1", "--name", f"worker-{i}", "--death-timeout", "60",
                  "--local-directory", str(folder))
        with Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
            pids = set(client.run(os.getpid).values())
        assert len(pids) == 2
        yield DaskCluster(address, log, pids)
    finally:
        for proc in reversed(procs):
            _stop(proc)
        out.close()


def _executions(log: Path) -> list[dict]:
    return [json.loads(line) for line in log.read_text().splitlines()] if log.exists() else []


def _ok_rows_match_closed_form(df: pd.DataFrame, duration: float = 1.0) -> None:
    ok = df[df["status"] == "ok"]
    assert len(ok)
    for _, row in ok.iterrows():
        x0 = row["x0"] if "x0" in row else 1.0
        exact = fx.solution(duration, x0, row["tau"], row["c"])
        assert row["final"] == pytest.approx(exact, rel=1e-8)
        assert row["integral"] == pytest.approx(fx.integral(duration, x0, row["tau"], row["c"]),
                                                rel=1e-8)


# --------------------------------------------------------------------------- spec parsing


def test_grid_is_the_cartesian_product_with_last_key_fastest():
    spec = SweepSpec.build(grid={"c": "0,0.5", "tau": [0.25, 0.5, 1.0]})
    points = spec.points()
    assert [p.values for p in points] == [{"c": c, "tau": t} for c in ("0", "0.5")
                                          for t in (0.25, 0.5, 1.0)]
    assert [p.grid_index for p in points] == list(range(6))
    assert all(p.sample is None for p in points)
    assert SweepSpec.build().points()[0].values == {}  # no grid, no samples: one run


def test_grid_ranges_and_tuple_values():
    assert grid_values("k", "linspace:0:1:5") == (0.0, 0.25, 0.5, 0.75, 1.0)
    assert grid_values("k", "geomspace:1:100:3") == pytest.approx((1.0, 10.0, 100.0))
    assert grid_values("q", "[1,2],[3,4]") == ("[1,2]", "[3,4]")
    with pytest.raises(ValueError, match="'k'.*positive integer"):
        grid_values("k", "linspace:0:1:2.5")
    with pytest.raises(ValueError, match="'k'.*positive end points"):
        grid_values("k", "geomspace:0:1:3")
    with pytest.raises(ValueError, match="'k': empty value"):
        grid_values("k", "1,,2")


def test_samples_reproducible_per_key_and_follow_their_distribution():
    n = 4000
    a = SweepSpec.build(samples={"x0": "uniform:0.5:1.5"}, n_samples=n, seed=3).sample_values()
    b = SweepSpec.build(samples={"x0": "uniform:0.5:1.5", "c": "normal:2:0.1"}, n_samples=n,
                        seed=3).sample_values()
    np.testing.assert_array_equal(a["x0"], b["x0"])  # adding a key leaves the others' draws
    other = SweepSpec.build(samples={"x0": "uniform:0.5:1.5"}, n_samples=n, seed=4).sample_values()
    assert not np.allclose(a["x0"], other["x0"])
    u = a["x0"]
    assert u.min() >= 0.5 and u.max() <= 1.5
    assert u.mean() == pytest.approx(1.0, abs=4 / math.sqrt(12 * n))
    g = b["c"]
    assert g.mean() == pytest.approx(2.0, abs=4 * 0.1 / math.sqrt(n))
    assert g.std(ddof=1) == pytest.approx(0.1, rel=0.05)
    t = Distribution.parse("truncnormal:0:1:-0.5:2", "k").draw(n, 0, "k")
    assert t.min() >= -0.5 and t.max() <= 2.0 and t.min() < -0.45
    lu = Distribution.parse("loguniform:1e-3:1e1", "k").draw(n, 0, "k")
    assert lu.min() >= 1e-3 and lu.max() <= 10.0
    assert np.log10(lu).mean() == pytest.approx(-1.0, abs=4 * 4 / math.sqrt(12 * n))


def test_grid_times_samples_repeats_the_same_samples_at_every_grid_point():
    spec = SweepSpec.build(grid={"c": "0,0.5,1"}, samples={"x0": "normal:1:0.1"}, n_samples=5,
                           seed=11)
    points = spec.points()
    assert len(points) == 15
    draws = spec.sample_values()["x0"]
    for g in range(3):
        block = points[5 * g:5 * g + 5]
        assert [p.sample for p in block] == list(range(5))
        assert [p.values["x0"] for p in block] == draws.tolist()


@pytest.mark.parametrize("kwargs, message", [
    (dict(samples={"x0": "gauss:1:2"}, n_samples=3), r"'x0': unknown distribution 'gauss'.*"
                                                     r"valid: uniform:low:high, loguniform"),
    (dict(samples={"x0": "uniform:2:1"}, n_samples=3), "'x0'.*low < high"),
    (dict(samples={"x0": "normal:1:0"}, n_samples=3), "'x0'.*std > 0"),
    (dict(samples={"x0": "normal:1"}, n_samples=3), r"'x0'.*needs 2 numbers \(mean:std\)"),
    (dict(samples={"x0": "uniform:0:x"}, n_samples=3), "'x0'.*not a number"),
    (dict(samples={"x0": "uniform:0:1"}), "x0 need a number of samples"),
    (dict(n_samples=3), "at least one sampled key"),
    (dict(grid={"c": "0,1"}, overrides={"c": 2}), "c given both as grid and fixed"),
    (dict(samples={"x0": "uniform:0:1"}, n_samples=-1), "integer >= 0"),
    (dict(seed=-2), "seed must be an integer >= 0"),
])
def test_bad_specs_raise_value_error_naming_the_problem(kwargs, message):
    with pytest.raises(ValueError, match=message):
        SweepSpec.build(**kwargs)


@pytest.mark.parametrize("kwargs, option", [
    (dict(grid={"taus": "1,2"}), "--grid 'taus'"),
    (dict(samples={"gain": "uniform:0:1"}, n_samples=2), "--sample 'gain'"),
    (dict(overrides={"x00": 1.0}), "--set 'x00'"),
])
def test_unknown_key_rejected_up_front_listing_valid_parameters(tmp_path, kwargs, option):
    with pytest.raises(ValueError, match=re.escape(option) + r".*valid parameters: x0, tau, c, "
                                         r"duration, bound, points, hold, crash"):
        run_sweep(EXP, out=tmp_path / "s", imports=IMPORTS, progress=False, **kwargs)
    assert not (tmp_path / "s").exists()  # nothing was written, nothing ran


def test_values_checked_by_the_parameter_before_anything_runs(tmp_path):
    with pytest.raises(ValueError, match=r"--grid 'tau': parameter 'tau' must be in \[1e-06, "):
        plan_sweep(EXP, grid={"tau": "0.5,-1"})
    with pytest.raises(ValueError, match="--grid 'points': parameter 'points' expects a int"):
        plan_sweep(EXP, grid={"points": "10,ten"})
    with pytest.raises(ValueError, match="--set 'crash': parameter 'crash' expects a bool"):
        plan_sweep(EXP, overrides={"crash": "maybe"})
    # a normal sample that crosses the bound tau >= 1e-6 is caught, naming the sample
    with pytest.raises(ValueError, match=r"'tau' must be in .*\(sample \d+ "):
        plan_sweep(EXP, samples={"tau": "normal:0.1:0.2"}, n_samples=50)
    with pytest.raises(ValueError, match="'points' is a int; only float parameters"):
        plan_sweep(EXP, samples={"points": "uniform:2:10"}, n_samples=3)
    with pytest.raises(UnknownExperimentError, match=f"valid experiment ids: .*{EXP}.*"
                                                     f"study ids: .*{fx.STUDY_ID}"):
        plan_sweep("no-such-sweep")
    with pytest.raises(UnknownStudyError, match=fx.STUDY_ID):
        get_study("no-such-study")


# --------------------------------------------------------------------------- store


def test_run_key_is_stable_across_processes_and_changes_with_version_and_params():
    params = fx.EXPERIMENT.resolve({"tau": 0.3, "c": 0.1})
    code = ("import json, sys; from drake_robctl.sweeps.store import run_key; "
            "print(run_key(sys.argv[1], json.loads(sys.argv[2])))")
    other = subprocess.run([sys.executable, "-c", code, EXP, json.dumps(dict(reversed(params.items())))],
                           env=_env(PYTHONHASHSEED="12345"), capture_output=True, text=True,
                           timeout=SUBPROCESS_TIMEOUT, check=True).stdout.strip()
    key = run_key(EXP, params)
    assert other == key and re.fullmatch(r"[0-9a-f]{64}", key)
    assert run_key(EXP, params, version=__version__ + ".post1") != key
    assert run_key(EXP, {**params, "tau": 0.3 + 1e-15}) != key
    assert run_key("other-experiment", params) != key
    assert run_key(EXP, params, short_run=True) != key
    assert run_key(EXP, {**params, "q": (1.0, 2.0)}) == run_key(EXP, {**params, "q": [1.0, 2.0]})


def _record(**changes) -> RunRecord:
    params = fx.EXPERIMENT.resolve(changes.pop("overrides", {}))
    base = RunRecord(run_key(EXP, params), EXP, atomic_io.json_ready(params), {"final": 0.5},
                     "ok", "", 0.01, __version__)
    return replace(base, **changes)


def test_store_writes_atomically_and_ignores_debris_and_tampered_records(tmp_path, monkeypatch):
    store = ResultStore(tmp_path)
    rec = _record()
    store.put(rec)
    assert store.get(rec.key) == rec
    # a write that fails before the rename leaves the previous record and no temporary file
    monkeypatch.setattr(atomic_io.os, "replace", lambda *a: (_ for _ in ()).throw(OSError("disk")))
    with pytest.raises(OSError, match="disk"):
        store.put(replace(rec, elapsed=99.0))
    monkeypatch.undo()
    assert store.get(rec.key).elapsed == 0.01
    assert sorted(os.listdir(store.runs_dir)) == [f"{rec.key}.json"]
    # debris of a killed write, a truncated file and a record edited by hand are not results
    (store.runs_dir / f".{rec.key}.json.abc.tmp").write_text("{")
    other = _record(overrides={"tau": 2.0})
    store.path(other.key).write_text(json.dumps(other.to_dict())[:40])
    forged = _record(overrides={"tau": 3.0})
    store.path(forged.key).write_text(json.dumps({**forged.to_dict(), "params": rec.params}))
    assert store.keys() == {rec.key, other.key, forged.key}
    assert set(store.load([rec.key, other.key, forged.key])) == {rec.key}


def test_pending_runs_missing_keys_and_failed_ones_only_when_retrying(tmp_path):
    store = ResultStore(tmp_path)
    ok, failed = _record(), _record(overrides={"c": 9.0}, status="failed", metrics={},
                                    error="SimulationDivergedError: ...")
    missing = _record(overrides={"tau": 0.7})
    store.put(ok)
    store.put(failed)
    keys = [missing.key, ok.key, failed.key, missing.key]
    assert store.pending(keys) == [missing.key]
    assert store.pending(iter(keys), retry_failed=True) == [missing.key, failed.key]


# --------------------------------------------------------------------------- on Dask


@pytest.mark.timeout(120)
def test_cli_sweep_on_an_external_cluster_gives_closed_form_metrics(dask_cluster, tmp_path):
    out = tmp_path / "grid"
    before = len(_executions(dask_cluster.log))
    proc = subprocess.run(
        [sys.executable, "-m", "drake_robctl.cli", "sweep", EXP, "--grid", "c=0,0.5",
         "--grid", "tau=0.25,0.5,1", "--set", "x0=1.5", "--scheduler", dask_cluster.address,
         "--import", "sweep_fixtures", "--out", str(out), "--no-progress"],
        env=_env(), capture_output=True, text=True, timeout=SUBPROCESS_TIMEOUT)
    assert proc.returncode == 0, proc.stderr
    assert "6 rows, 6 runs (ran 6, skipped 0, lost 0); 0 failed rows" in proc.stdout
    df = pd.read_csv(out / "results.csv", dtype={"error": str}).fillna({"error": ""})
    assert len(df) == 6 and (df["status"] == "ok").all()
    assert list(zip(df["c"], df["tau"])) == [(c, t) for c in (0.0, 0.5) for t in (0.25, 0.5, 1.0)]
    assert (df["x0"] == 1.5).all()
    _ok_rows_match_closed_form(df)
    pd.testing.assert_frame_equal(pd.read_parquet(out / "results.parquet"), df,
                                  check_dtype=False)
    # the runs happened in the external workers (not in the client process)
    workers = {int(json.loads(p.read_text())["worker"].rsplit(":", 1)[1])
               for p in (out / "runs").glob("*.json")}
    assert workers <= dask_cluster.worker_pids
    assert len(_executions(dask_cluster.log)) - before == 6
    for metric in ("final", "integral"):
        assert (out / "plots" / f"dist_{metric}.png").stat().st_size > 5000
        assert (out / "plots" / f"heatmap_{metric}.png").stat().st_size > 5000
    manifest = json.loads((out / "sweep.json").read_text())
    assert manifest["grid"] == {"c": ["0", "0.5"], "tau": ["0.25", "0.5", "1"]}
    assert manifest["overrides"] == {"x0": "1.5"} and manifest["runs"] == 6


@pytest.mark.timeout(120)
def test_diverging_run_is_recorded_with_its_error_and_the_sweep_goes_on(dask_cluster, tmp_path):
    # c x0 > 1/tau: x blows up in finite time; the fixture raises SimulationDivergedError
    grid = {"c": "0,0.5,8", "tau": "0.5"}
    df = run_sweep(EXP, grid=grid, out=tmp_path, scheduler=dask_cluster.address,
                   imports=IMPORTS, progress=False)
    assert df["status"].tolist() == ["ok", "ok", "failed"]
    _ok_rows_match_closed_form(df)
    bad = df.iloc[2]
    assert bad["error"].startswith("SimulationDivergedError: simulation diverged at t = ")
    assert math.isnan(bad["final"])
    t_div = float(re.search(r"t = ([0-9.e+-]+) s", bad["error"]).group(1))
    assert t_div == pytest.approx(fx.escape_time(1.0, 0.5, 8.0, 1e3), rel=1e-5)
    record = json.loads((tmp_path / "runs" / f"{bad['key']}.json").read_text())
    assert record["status"] == "failed" and "Traceback" in record["traceback"]
    assert record["params"]["c"] == 8.0 and record["metrics"] == {}
    summary = pd.read_csv(tmp_path / "summary.csv").set_index("metric")
    assert summary.loc["final", "n_ok"] == 2 and summary.loc["final", "n_failed"] == 1
    # resuming runs nothing; failed runs are re-run only when asked
    again = run_sweep(EXP, grid=grid, out=tmp_path, scheduler=dask_cluster.address,
                      imports=IMPORTS, progress=False)
    assert (again.attrs["ran"], again.attrs["skipped"]) == (0, 3)
    retried = run_sweep(EXP, grid=grid, out=tmp_path, scheduler=dask_cluster.address,
                        imports=IMPORTS, progress=False, retry_failed=True, plots=False)
    assert (retried.attrs["ran"], retried.attrs["skipped"]) == (1, 2)
    assert retried["status"].tolist() == ["ok", "ok", "failed"]


@pytest.mark.timeout(120)
def test_study_arms_see_identical_samples_and_are_grouped_by_arm(dask_cluster, tmp_path):
    df = run_sweep(fx.STUDY_ID, out=tmp_path, scheduler=dask_cluster.address, imports=IMPORTS,
                   progress=False, grid={"c": "0,0.5"})
    study = get_study(fx.STUDY_ID)
    assert len(df) == 2 * 2 * study.n_samples
    assert df.attrs["group"] == "arm" and (df["status"] == "ok").all()
    fast, slow = df[df["arm"] == "fast"], df[df["arm"] == "slow"]
    assert (fast["tau"] == 0.25).all() and (slow["tau"] == 1.0).all()
    np.testing.assert_array_equal(fast["x0"].to_numpy(), slow["x0"].to_numpy())
    draws = study.spec().sample_values()["x0"]
    np.testing.assert_array_equal(fast["x0"].to_numpy()[:study.n_samples], draws)
    _ok_rows_match_closed_form(df)
    summary = pd.read_csv(tmp_path / "summary.csv")
    assert set(summary["arm"]) == {"fast", "slow"}
    # the faster decay ends lower on every shared sample
    assert (fast["final"].to_numpy() < slow["final"].to_numpy()).all()
    assert (tmp_path / "plots" / "dist_final.png").exists()
    # a different seed gives other perturbations, still shared by both arms
    other = plan_sweep(fx.STUDY_ID, seed=8)
    x0 = {arm: [r.params["x0"] for r in other.rows if r.labels["arm"] == arm]
          for arm in ("fast", "slow")}
    assert x0["fast"] == x0["slow"] and x0["fast"] != draws.tolist()


def test_study_rejects_sweeping_an_arm_key_and_duplicate_labels():
    with pytest.raises(ValueError, match="tau: fixed by the study arm"):
        plan_sweep(fx.STUDY_ID, grid={"tau": "0.1,0.2"})
    with pytest.raises(ValueError, match="duplicate arm labels"):
        Study("dup", "", arms=[("a", EXP, {}), ("a", EXP, {"c": 1.0})])
    with pytest.raises(ValueError, match="unknown distribution"):
        Study("bad", "", arms=[("a", EXP, {})], samples={"x0": "cauchy:0:1"}, n_samples=2)


def _sweep_cmd(out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "drake_robctl.cli", "sweep", EXP, "--grid",
            "x0=0.5,1,1.5,2,2.5,3,3.5,4", "--grid", "c=0,0.5", "--set", "hold=0.15",
            "--import", "sweep_fixtures", "--out", str(out), "--no-progress", *extra]


def _wait_for_runs(store: ResultStore, proc: subprocess.Popen, n: int) -> None:
    deadline = time.monotonic() + SUBPROCESS_TIMEOUT
    while len(store.keys()) < n:
        assert proc.poll() is None, "the sweep ended before it could be interrupted"
        assert time.monotonic() < deadline, "the sweep made no progress"
        time.sleep(0.02)


def _comparable(df: pd.DataFrame) -> pd.DataFrame:
    return df.drop(columns=["elapsed"]).sort_values("key").reset_index(drop=True)


@pytest.mark.timeout(180)
def test_killed_sweep_resumes_only_the_missing_runs(dask_cluster, tmp_path):
    out, total = tmp_path / "killed", 16
    store = ResultStore(out)
    proc = subprocess.Popen(_sweep_cmd(out, "--workers", "2"),
                            env=_env(**{fx.LOG_ENV: str(dask_cluster.log)}),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)
    try:
        _wait_for_runs(store, proc, 3)
        os.killpg(proc.pid, signal.SIGKILL)  # the client, its cluster and workers, at once
        proc.wait(timeout=10)
    finally:
        _stop(proc)
    done = store.keys()
    assert 3 <= len(done) < total
    assert len(store.load(done)) == len(done)  # every file is a complete record
    before = len(_executions(dask_cluster.log))
    resumed = run_sweep(EXP, grid={"x0": "0.5,1,1.5,2,2.5,3,3.5,4", "c": "0,0.5"},
                        overrides={"hold": 0.15}, out=out, scheduler=dask_cluster.address,
                        imports=IMPORTS, progress=False, plots=False)
    assert (resumed.attrs["ran"], resumed.attrs["skipped"]) == (total - len(done), len(done))
    executed = _executions(dask_cluster.log)[before:]
    assert len(executed) == total - len(done)
    assert not {run_key(EXP, fx.EXPERIMENT.resolve({"x0": e["x0"], "c": e["c"], "hold": 0.15}))
                for e in executed} & done  # no finished run was executed again
    reference = run_sweep(EXP, grid={"x0": "0.5,1,1.5,2,2.5,3,3.5,4", "c": "0,0.5"},
                          overrides={"hold": 0.15}, out=tmp_path / "reference",
                          scheduler=dask_cluster.address, imports=IMPORTS, progress=False,
                          plots=False)
    pd.testing.assert_frame_equal(_comparable(resumed), _comparable(reference))
    pd.testing.assert_frame_equal(_comparable(pd.read_parquet(out / "results.parquet")),
                                  _comparable(pd.read_parquet(tmp_path / "reference" /
                                                              "results.parquet")))


@pytest.mark.timeout(180)
def test_ctrl_c_stops_the_sweep_and_keeps_a_consistent_store(tmp_path):
    out = tmp_path / "interrupted"
    store = ResultStore(out)
    proc = subprocess.Popen(_sweep_cmd(out, "--workers", "2"), env=_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        _wait_for_runs(store, proc, 2)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        _stop(proc)
    assert proc.returncode == 130, err
    assert "interrupted (finished runs are kept in the store)" in err
    done = store.keys()
    assert 2 <= len(done) < 16 and len(store.load(done)) == len(done)
    assert not [n for n in os.listdir(store.runs_dir) if n.startswith(".")]
    assert not (out / "results.csv").exists()


@pytest.mark.timeout(120)
def test_crashed_worker_run_is_failed_but_not_stored_so_resume_retries_it(tmp_path):
    import dask

    # one run that kills its worker process (only it: a healthy run whose result sat on the
    # dying worker would be recomputed by Dask, which is Dask's business, not this test's)
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):  # fail at 1st death
        df = run_sweep(EXP, overrides={"crash": True}, out=tmp_path, workers=2,
                       imports=IMPORTS, progress=False, plots=False)
    assert df["status"].tolist() == ["failed"]
    assert df["error"][0].startswith("KilledWorker: ")
    assert df["error"][0].endswith("(not stored: re-run on resume)")
    assert (df.attrs["ran"], df.attrs["lost"]) == (0, 1)
    store = ResultStore(tmp_path)
    assert store.keys() == set() and store.pending(df["key"]) == df["key"].tolist()
    assert (tmp_path / "results.csv").exists()


@pytest.mark.timeout(120)
def test_worker_that_cannot_import_a_module_loses_runs_without_storing_them(dask_cluster,
                                                                           tmp_path, monkeypatch):
    (tmp_path / "sweep_client_only.py").write_text('"""Importable by the test process only."""\n')
    monkeypatch.syspath_prepend(str(tmp_path))
    df = run_sweep(EXP, grid={"tau": "0.25,0.5"}, out=tmp_path / "s",
                   scheduler=dask_cluster.address, imports=[*IMPORTS, "sweep_client_only"],
                   progress=False, plots=False)
    assert (df["status"] == "failed").all() and df.attrs["lost"] == 2
    assert df["error"].str.startswith(
        "ModuleNotFoundError: No module named 'sweep_client_only' (in worker ").all()
    assert ResultStore(tmp_path / "s").keys() == set()  # a resume will run them


def test_cli_rejects_unknown_keys_and_add_sweep_command_builds_the_subcommand(tmp_path, capsys):
    assert cli.main(["sweep", EXP, "--grid", "taus=1,2", "--import", "sweep_fixtures",
                           "--out", str(tmp_path / "x"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "--grid 'taus'" in err and "valid parameters: x0, tau, c" in err
    assert not (tmp_path / "x").exists()
    assert cli.main(["sweep", EXP, "--import", "no_such_module_here", "--no-progress"]) == 2
    assert "--import 'no_such_module_here'" in capsys.readouterr().err
    assert cli.main(["sweep", "--list", "--import", "sweep_fixtures"]) == 0
    assert fx.STUDY_ID in capsys.readouterr().out
    parser = argparse.ArgumentParser(prog="robctl")
    add = parser.add_subparsers(dest="command", required=True)
    sweep_cli.add_sweep_command(add)
    args = parser.parse_args(["sweep", EXP, "--grid", "c=0,1", "--sample", "x0=uniform:0:1",
                              "--samples", "8", "--seed", "2", "--workers", "2",
                              "--metrics", "final,peak", "--retry-failed"])
    assert (args.command, args.id, args.grid, args.samples, args.seed, args.workers) == \
        ("sweep", EXP, ["c=0,1"], 8, 2, 2)
    assert args.func.__name__ == "_cmd_sweep" and args.retry_failed
    with pytest.raises(SystemExit):
        parser.parse_args(["sweep", EXP, "--workers", "2", "--scheduler", "tcp://x:1"])
