"""The experiment runner: registered data, parameter checks, atomic outputs, the CLI."""

from __future__ import annotations

import json

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from drake_robctl import cli  # noqa: E402
from drake_robctl.experiments import registry  # noqa: E402
from drake_robctl.experiments.registry import Experiment, Parameter  # noqa: E402
from drake_robctl.experiments.runner import run_experiment  # noqa: E402


def _decay(params, ctx):
    """A first-order decay x' = -x/tau, integrated in closed form: a real, checkable result."""
    t = np.linspace(0.0, params["duration"], 50)
    x = params["x0"] * np.exp(-t / params["tau"])
    if params["fail"]:
        raise RuntimeError("asked to fail")
    fig, ax = plt.subplots()
    ax.plot(t, x)
    ctx.save_figure(fig, "decay", "x(t)")
    ctx.save_signals("signals", t=t, x=x)
    return {"final": x[-1], "half_life": params["tau"] * np.log(2.0), "never": float("inf")}


@pytest.fixture
def dummy():
    exp = Experiment(
        id="test-decay", title="decay", source="test", description="closed-form decay",
        parameters=(Parameter("duration", 1.0, "s", low=0.0), Parameter("tau", 0.5, "s", low=1e-9),
                    Parameter("x0", 2.0), Parameter("fail", False)),
        run=_decay, metrics=("final", "half_life"))
    registry.register(exp)
    yield exp
    registry.EXPERIMENTS.remove(exp.id)


def test_run_writes_metrics_plots_and_signals(dummy, tmp_path):
    res = run_experiment("test-decay", {"tau": "0.25"}, tmp_path)
    folder = tmp_path / "test-decay"
    metrics = json.loads((folder / "metrics.json").read_text())
    assert metrics["final"] == pytest.approx(2.0 * np.exp(-4.0), rel=1e-12)
    assert metrics["half_life"] == pytest.approx(0.25 * np.log(2.0))
    assert metrics["never"] is None  # non-finite numbers become JSON null, never invalid JSON
    assert (folder / "decay.png").stat().st_size > 1000
    assert np.load(folder / "signals.npz")["x"].shape == (50,)
    assert json.loads((folder / "params.json").read_text())["params"]["tau"] == 0.25
    assert res.metrics == metrics


def test_unknown_parameter_lists_valid_names(dummy, tmp_path):
    with pytest.raises(registry.UnknownParameterError, match="duration, tau, x0, fail"):
        run_experiment("test-decay", {"taus": 1.0}, tmp_path)
    assert not (tmp_path / "test-decay").exists()


def test_unknown_experiment_lists_valid_ids(dummy):
    with pytest.raises(registry.UnknownExperimentError, match="test-decay"):
        registry.get_experiment("no-such-experiment")


def test_parameter_range_and_type_checked(dummy, tmp_path):
    with pytest.raises(ValueError, match="'duration' must be in"):
        run_experiment("test-decay", {"duration": -1}, tmp_path)
    with pytest.raises(ValueError, match="'tau' expects a float"):
        run_experiment("test-decay", {"tau": "fast"}, tmp_path)


def test_crash_leaves_previous_result_intact(dummy, tmp_path):
    run_experiment("test-decay", {}, tmp_path)
    before = (tmp_path / "test-decay" / "metrics.json").read_text()
    with pytest.raises(RuntimeError, match="asked to fail"):
        run_experiment("test-decay", {"fail": True, "tau": 9.0}, tmp_path)
    assert (tmp_path / "test-decay" / "metrics.json").read_text() == before
    assert [p.name for p in tmp_path.iterdir()] == ["test-decay"]  # no staging debris


def test_resume_skips_finished_run(dummy, tmp_path):
    first = run_experiment("test-decay", {}, tmp_path)
    again = run_experiment("test-decay", {}, tmp_path, resume=True)
    assert again.skipped and again.metrics == first.metrics
    changed = run_experiment("test-decay", {"tau": 1.0}, tmp_path, resume=True)
    assert not changed.skipped


def test_cli_run_show_and_errors(dummy, tmp_path, capsys):
    assert cli.main(["run", "test-decay", "--set", "x0=3", "--out", str(tmp_path)]) == 0
    assert json.loads((tmp_path / "test-decay" / "metrics.json").read_text())["final"] == \
        pytest.approx(3.0 * np.exp(-2.0))
    assert cli.main(["show", "test-decay"]) == 0
    assert "tau = 0.5 s" in capsys.readouterr().out
    assert cli.main(["run", "nope", "--out", str(tmp_path)]) == 2
    assert "valid ids" in capsys.readouterr().err
    assert cli.main(["run", "test-decay", "--set", "bogus=1", "--out", str(tmp_path)]) == 2
    assert "valid parameters" in capsys.readouterr().err
