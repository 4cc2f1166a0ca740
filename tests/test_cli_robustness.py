"""What a user of the command line meets: readable outputs, one-line errors, progress, bounds.

The CLI cases run ``robctl`` in a subprocess, as a user would, and check the exit code, that
stderr ends in one ``robctl: error: ...`` line and that no traceback is printed.  They use the
quickest experiments (``ch1-line-q5-0`` with few samples, ``ch2-pd-gravity-case1`` for a
fraction of a second).
"""

from __future__ import annotations

import json
import os
import signal
import socket
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Integrator

from drake_robctl import cli
from drake_robctl.atomic_io import (
    OutputPathError,
    atomic_write_text,
    check_output_dir,
    make_staging_dir,
)
from drake_robctl.controllers.pd_gravity import PDGravityController
from drake_robctl.controllers.workspace import damped_least_squares_inverse
from drake_robctl.experiments import registry
from drake_robctl.experiments.registry import Experiment, Parameter, experiments
from drake_robctl.experiments.runner import RunContext, run_experiment
from drake_robctl.plants.puma560 import make_puma560_plant
from drake_robctl.simulation import SimulationSettings, simulate, simulation_progress
from drake_robctl.validation import as_gain_matrix, check_positive

ROOT = Path(__file__).resolve().parents[1]
QUICK_RUN = ["run", "ch1-line-q5-0", "--set", "samples=11", "--no-animation"]
QUICK = {
    "run": QUICK_RUN,
    "sweep": ["sweep", "ch1-line-q5-0", "--grid", "samples=5,7", "--workers", "1", "--no-plots"],
    "report": ["report", "--only", "ch1-line-q5-0", "--set", "samples=11", "--no-animation"],
    "diagrams": ["diagrams", "--only", "dob_fig3_siso_pd_alone"],
}


def _env(**extra) -> dict:
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    env.pop("ROBCTL_PROGRESS_AFTER", None)
    env.update(extra)
    return env


def robctl(*args, cwd, timeout=240, umask=None, **env) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "drake_robctl.cli", *args], cwd=cwd, check=False,
                          env=_env(**env), capture_output=True, text=True, timeout=timeout,
                          preexec_fn=(lambda: os.umask(umask)) if umask is not None else None)


def assert_one_line_error(proc, code: int, *needles: str) -> str:
    assert proc.returncode == code, (proc.returncode, proc.stderr)
    assert "Traceback" not in proc.stderr + proc.stdout
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    last = lines[-1]
    assert last.startswith("robctl: error: "), proc.stderr
    assert sum(line.startswith("robctl:") for line in lines) == 1
    for needle in needles:
        assert needle in last, (needle, last)
    return last


def _modes(folder: Path) -> dict[str, int]:
    return {str(p.relative_to(folder)): stat.S_IMODE(p.stat().st_mode)
            for p in [folder, *folder.rglob("*")]}


def _decay(params, ctx):
    t = np.linspace(0.0, params["duration"], 20)
    x = np.exp(-t / params["tau"])
    ctx.save_signals("signals", t=t, x=x)
    ctx.save_json("extra", {"x_final": x[-1]})
    return {"final": x[-1]}


@pytest.fixture
def decay():
    exp = Experiment(id="test-cli-decay", title="decay", source="test", description="decay",
                     parameters=(Parameter("duration", 1.0, "s", low=0.0, high=10.0),
                                 Parameter("tau", 0.5, "s", low=1e-9)),
                     run=_decay, metrics=("final",))
    registry.register(exp)
    yield exp
    registry.EXPERIMENTS.remove(exp.id)


# ---------------------------------------------------------------------------- 1. permissions

@pytest.mark.parametrize("umask, file_mode, dir_mode", [(0o022, 0o644, 0o755),
                                                        (0o077, 0o600, 0o700)])
def test_atomic_writes_and_run_folders_get_the_umask_modes(decay, tmp_path, umask, file_mode,
                                                           dir_mode):
    old = os.umask(umask)
    try:
        atomic_write_text(tmp_path / "a.txt", "x")
        staging = make_staging_dir(tmp_path, ".s-")
        run_experiment("test-cli-decay", {}, tmp_path / "out")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "a.txt").stat().st_mode) == file_mode
    assert stat.S_IMODE(staging.stat().st_mode) == dir_mode
    modes = _modes(tmp_path / "out" / "test-cli-decay")
    assert {"metrics.json", "params.json", "signals.npz", "extra.json"} <= set(modes)
    assert modes.pop(".") == dir_mode
    assert set(modes.values()) == {file_mode}, modes


def test_cli_run_outputs_are_readable_by_others_under_umask_022_and_meshcat_is_quiet(tmp_path):
    # with the animation: animation.html is written through Meshcat, which must not announce
    # a server nobody needs
    proc = robctl("run", "ch1-line-q5-0", "--set", "samples=5", "--out", "res", cwd=tmp_path,
                  umask=0o022)
    assert proc.returncode == 0, proc.stderr
    assert "Meshcat listening" not in proc.stdout + proc.stderr
    modes = _modes(tmp_path / "res")
    assert {"ch1-line-q5-0/animation.html", "ch1-line-q5-0/metrics.json"} <= set(modes)
    for name, mode in modes.items():
        is_dir = (tmp_path / "res" / name).is_dir()
        assert mode == (0o755 if is_dir else 0o644), (name, oct(mode))


# ---------------------------------------------------------------------------- 2. bad paths

def _bad_out(kind: str, tmp_path: Path) -> str:
    a_file = tmp_path / "a_file"
    a_file.write_text("not a folder")
    return {"existing file": str(a_file), "under a file": str(a_file / "sub"),
            "/proc": "/proc/robctl-cannot-write-here"}[kind]


@pytest.mark.parametrize("command", list(QUICK))
@pytest.mark.parametrize("kind, reason", [("existing file", "is an existing file"),
                                          ("under a file", "Not a directory"),
                                          ("/proc", "cannot be created or written")])
def test_bad_out_is_one_line_with_exit_code_2(command, kind, reason, tmp_path):
    out = _bad_out(kind, tmp_path)
    proc = robctl(*QUICK[command], "--out", out, cwd=tmp_path)
    assert_one_line_error(proc, 2, "--out", out, reason)


def test_a_diverged_run_is_one_line_with_exit_code_1(tmp_path):
    # a discrete PD loop at 10 ms with Kp = 1e6 N·m/rad is far past its sampled stability limit
    proc = robctl("run", "ch2-pd-gravity-case1", "--set", "kp=1e6", "--set", "period=0.01",
                  "--set", "duration=1", "--set", "trajectory_time=0.5", "--no-animation",
                  "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert_one_line_error(proc, 1, "simulation diverged at t =")


def test_debug_shows_the_traceback(tmp_path):
    proc = robctl("--debug", *QUICK_RUN, "--out", _bad_out("under a file", tmp_path),
                  cwd=tmp_path)
    assert proc.returncode == 2
    assert "Traceback" in proc.stderr and "OutputPathError" in proc.stderr
    assert proc.stderr.rstrip().splitlines()[-1].startswith("robctl: error: --out")


def test_check_output_dir_accepts_a_new_nested_folder(tmp_path):
    assert check_output_dir(tmp_path / "a" / "b").is_dir()
    with pytest.raises(OutputPathError, match="--out"):
        check_output_dir("/proc/robctl-nope")


def test_unreachable_scheduler_fails_within_the_timeout_in_one_line(tmp_path):
    with socket.socket() as s:  # a port with nothing listening
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    start = time.monotonic()
    proc = robctl("sweep", "ch1-line-q5-0", "--grid", "samples=5", "--out", "sw",
                  "--scheduler", f"tcp://127.0.0.1:{port}", "--scheduler-timeout", "1",
                  cwd=tmp_path)
    elapsed = time.monotonic() - start
    assert_one_line_error(proc, 1, f"tcp://127.0.0.1:{port}", "within 1 s",
                          "--scheduler-timeout")
    assert elapsed < 60.0  # the 60 s connection timeout of before is gone (1 s + imports)


def test_scheduler_timeout_must_be_positive(tmp_path):
    proc = robctl("sweep", "ch1-line-q5-0", "--grid", "samples=5", "--out", "sw",
                  "--scheduler", "tcp://127.0.0.1:1", "--scheduler-timeout", "0", cwd=tmp_path)
    assert_one_line_error(proc, 2, "timeout")


# ---------------------------------------------------------------------------- 3. progress, bounds

def _integrator_diagram():
    builder = DiagramBuilder()
    source = builder.AddSystem(ConstantVectorSource([1.0]))
    integrator = builder.AddSystem(Integrator(1))
    builder.Connect(source.get_output_port(), integrator.get_input_port())
    return builder.Build()


def test_progress_bar_shows_simulated_time_without_changing_the_run(capsys):
    settings = SimulationSettings(chunks=7)
    calls = []
    plain = simulate(_integrator_diagram(), 2.0, settings=settings,
                     progress=lambda t, d: calls.append(t))
    assert "simulating" not in capsys.readouterr().err  # outside simulation_progress: no bar
    with simulation_progress(after=0.0):
        barred = simulate(_integrator_diagram(), 2.0, settings=settings,
                          progress=lambda t, d: calls.append(t))
    err = capsys.readouterr().err
    assert "simulating" in err and "of 2 s simulated" in err
    assert len(calls) == 2 * settings.chunks  # the bar adds no chunk
    x = [s.get_context().get_continuous_state_vector().CopyToVector() for s in (plain, barred)]
    np.testing.assert_array_equal(x[0], x[1])
    assert x[0][0] == pytest.approx(2.0, rel=1e-12)  # x' = 1 for 2 s
    with simulation_progress(after=60.0):  # a run shorter than the threshold shows nothing
        simulate(_integrator_diagram(), 2.0, settings=settings)
    assert "simulating" not in capsys.readouterr().err
    with simulation_progress(enabled=False):
        simulate(_integrator_diagram(), 2.0, settings=settings)
    assert "simulating" not in capsys.readouterr().err


def test_cli_run_shows_the_bar_past_the_threshold_only(tmp_path):
    args = ["run", "ch2-pd-gravity-case1", "--set", "duration=0.2", "--no-animation"]
    forced = robctl(*args, "--out", "a", cwd=tmp_path, ROBCTL_PROGRESS_AFTER="0")
    assert forced.returncode == 0, forced.stderr
    assert "simulating" in forced.stderr and "of 0.2 s simulated" in forced.stderr
    quiet = robctl(*args, "--out", "b", cwd=tmp_path)  # default threshold: 3 s of wall time
    assert quiet.returncode == 0, quiet.stderr
    assert "simulating" not in quiet.stderr
    off = robctl(*args, "--no-progress", "--out", "c", cwd=tmp_path, ROBCTL_PROGRESS_AFTER="0")
    assert off.returncode == 0 and "simulating" not in off.stderr
    metrics = [json.loads((tmp_path / d / "ch2-pd-gravity-case1" / "metrics.json").read_text())
               for d in "abc"]
    assert metrics[0] == metrics[1] == metrics[2]  # the bar changes nothing in the results


def _is_time_count_or_rate(p: Parameter) -> bool:
    if isinstance(p.default, bool) or p.name.endswith("period") or p.name == "time_step":
        return False  # periods and steps cost more as they shrink: they are bounded below
    return p.unit in ("s", "Hz") or isinstance(p.default, int)


def test_every_duration_count_and_rate_has_an_upper_bound_above_its_default():
    checked = 0
    for e in experiments():
        for p in e.parameters:
            if _is_time_count_or_rate(p):
                checked += 1
                assert p.high is not None, f"{e.id}: {p.name} has no upper bound"
                # a vector parameter (e.g. the sample periods of a convergence study) is
                # bounded entry by entry
                assert max(np.atleast_1d(p.default)) <= p.high, f"{e.id}: {p.name} default above its bound"
    assert checked > 100
    assert registry.MAX_SIMULATED_TIME == 600.0


@pytest.mark.parametrize("exp_id, setting, needle", [
    ("ch1-line-q5-0", "duration=1e7", "'duration' must be in [0.001, 600"),
    ("ch4-sliding-mode-sample-period", "periods=1e-3,1e-3,1e-3,1e-3,1e-3,1",
     "'periods' entries must be in [1e-06, 0.01]"),
    ("ch1-line-q5-0", "samples=1e9", "'samples' must be in [3, 10000]")])
def test_cli_rejects_values_above_the_bounds_at_once(exp_id, setting, needle, tmp_path, capsys):
    start = time.monotonic()
    assert cli.main(["run", exp_id, "--set", setting, "--out", str(tmp_path)]) == 2
    assert needle in capsys.readouterr().err
    assert time.monotonic() - start < 30.0
    assert not any(tmp_path.iterdir())  # nothing written


# ---------------------------------------------------------------------------- 7. smaller ones

@pytest.mark.parametrize("argv, needle", [
    (["sweep", "robust-link2", "--workers", "abc"], "argument --workers: must be an integer >= 1, got 'abc'"),
    (["sweep", "robust-link2", "--samples", "2.5"], "argument --samples: must be an integer >= 0, got '2.5'"),
    (["sweep", "robust-link2", "--seed", "-1"], "argument --seed: must be an integer >= 0, got '-1'"),
    (["sweep", "robust-link2", "--scheduler", "tcp://127.0.0.1:1", "--scheduler-timeout", "-2"],
     "argument --scheduler-timeout: must be > 0, got '-2'"),
    (["report", "--workers", "0"], "--workers must be an integer >= 1, got '0'"),
    (["run"], "the following arguments are required: id (see robctl run --help)"),
    (["run", "ch1-line-q5-0", "--bogus"], "unrecognized arguments: --bogus"),
    (["frob"], "invalid choice: 'frob'")])
def test_command_line_mistakes_are_one_line_with_exit_code_2(argv, needle, tmp_path, capsys):
    # argparse's own errors (usage text, then a second line) are one line like every other
    argv = [*argv, "--out", str(tmp_path / "out")] if argv[0] in ("sweep", "report") else argv
    try:
        code = cli.main(argv)
    except SystemExit as stop:
        code = stop.code
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("robctl: error: ") and err.count("\n") == 1, err
    assert needle in err
    assert not (tmp_path / "out").exists()  # nothing started


def test_duplicate_set_key_is_rejected(decay, tmp_path, capsys):
    code = cli.main(["run", "test-cli-decay", "--set", "tau=1", "--set", "tau=2",
                     "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2 and "'tau' twice" in err and "tau=1" in err and "tau=2" in err
    assert not (tmp_path / "test-cli-decay").exists()


def _staging_leftovers(folder: Path, experiment_id: str) -> list[Path]:
    return list(folder.glob(f".{experiment_id}.tmp-*")) if folder.exists() else []


def test_sigterm_during_a_run_leaves_no_staging_folder(tmp_path):
    exp = "ch2-pd-gravity-case1"
    proc = subprocess.Popen([sys.executable, "-m", "drake_robctl.cli", "run", exp, "--set",
                             "duration=30", "--no-animation", "--no-progress", "--out", "res"],
                            cwd=tmp_path, env=_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not _staging_leftovers(tmp_path / "res", exp):
            assert proc.poll() is None and time.monotonic() < deadline, proc.stderr
            time.sleep(0.1)
        time.sleep(0.5)  # well inside the simulation
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "Traceback" not in err and "terminated by SIGTERM" in err
    assert _staging_leftovers(tmp_path / "res", exp) == []
    assert not (tmp_path / "res" / exp).exists()


def test_next_run_removes_staging_folders_of_dead_processes_only(decay, tmp_path):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    host = socket.gethostname()
    stale = tmp_path / f".test-cli-decay.tmp-{dead.pid}@{host}-abc123"
    alive = tmp_path / f".test-cli-decay.tmp-{os.getpid()}@{host}-def456"
    other_host = tmp_path / f".test-cli-decay.tmp-{dead.pid}@not-{host}-ghi789"
    for folder in (stale, alive, other_host):
        folder.mkdir()
    run_experiment("test-cli-decay", {}, tmp_path)
    assert not stale.exists()
    assert alive.exists() and other_host.exists()  # a run in progress, another machine's
    assert sorted(_staging_leftovers(tmp_path, "test-cli-decay")) == sorted([alive, other_host])


def test_logged_signals_are_always_signals_npz(tmp_path):
    ctx = RunContext(out_dir=tmp_path, params={})
    with pytest.raises(ValueError, match="signals.npz"):
        ctx.save_signals("siso_step_load", t=[0.0])
    assert ctx.save_signals("signals", t=[0.0, 1.0]).name == "signals.npz"
    assert ctx.save_arrays("sensitivity_grid", roots=[1.0]).name == "sensitivity_grid.npz"


def test_non_numeric_gain_names_the_parameter():
    with pytest.raises(ValueError, match="kp must be a number"):
        as_gain_matrix("kp", "abc", 6)
    with pytest.raises(ValueError, match="period must be a number"):
        check_positive("period", "abc")
    with pytest.raises(ValueError, match="kp"):
        PDGravityController(make_puma560_plant(), kp="abc", kd=1.0)


def test_nan_jacobian_is_a_value_error_naming_j():
    J = np.eye(6)
    J[2, 3] = np.nan
    with pytest.raises(ValueError, match="J .*must be finite"):
        damped_least_squares_inverse(J)
    J_inv, sigma_min, damping = damped_least_squares_inverse(2.0 * np.eye(6))
    np.testing.assert_allclose(J_inv, 0.5 * np.eye(6))
    assert sigma_min == 2.0 and damping == 0.0


def test_a_bar_drawn_only_by_the_redraw_thread_ends_its_line_on_close(capsys):
    # no update after the delay: tqdm never drew it and would not clear it on close, so the
    # next message (an error line) would be glued to the bar
    from drake_robctl.simulation import _SimulationBar

    bar = _SimulationBar(1.0, after=0.1)
    time.sleep(0.5 + _SimulationBar.REFRESH)
    bar.close()
    err = capsys.readouterr().err
    assert "simulating" in err and err.endswith("\n")
