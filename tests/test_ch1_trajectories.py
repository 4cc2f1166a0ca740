"""Chapter 1: workspace paths in joint space, manipulability, where numerical IK fails."""

from __future__ import annotations

import json

import numpy as np
import pytest

from drake_robctl.experiments import ch1_trajectories as ch1
from drake_robctl.experiments.registry import get_experiment
from drake_robctl.report import build_report
from drake_robctl.experiments.runner import run_experiment
from drake_robctl.kinematics import puma560 as kin
from drake_robctl.planners import puma_report_paths as paths


def _params(exp_id, **over):
    return get_experiment(exp_id).resolve(over)


@pytest.mark.parametrize("kind", ["line", "circle"])
def test_joint_path_reproduces_workspace_path(kind):
    params = _params(f"ch1-{kind}-q5-pi4", samples=41)
    res = ch1.joint_path_study(kind, params)
    flange = np.array([kin.fkine(q)[:3, 3] for q in res["q"]])
    np.testing.assert_allclose(flange, res["positions"], atol=1e-9)
    assert len({kin.classify_configuration(q)[:2] for q in res["q"]}) == 1  # one branch
    assert np.abs(np.diff(res["q"], axis=0)).max() < 0.2  # continuous: no wrap or branch jump


def test_line_is_straight_and_circle_is_round():
    t = np.linspace(0, 1, 51)
    p = _params("ch1-line-q5-0")
    line = paths.workspace_path("line", t, start=p["start"], end=p["end"])
    d = line[-1] - line[0]
    off = np.cross(line - line[0], d) / np.linalg.norm(d)
    assert np.abs(off).max() < 1e-12
    p = _params("ch1-circle-q5-0")
    circle = paths.workspace_path("circle", t, centre=p["centre"], radius=p["radius"])
    np.testing.assert_allclose(np.linalg.norm(circle - np.array(p["centre"]), axis=1), p["radius"])


def test_manipulability_zero_at_q5_zero_and_positive_at_q5_pi4():
    sing, good = (ch1.joint_path_metrics(ch1.joint_path_study("line", _params(exp_id, samples=31)))
                  for exp_id in ("ch1-line-q5-0", "ch1-line-q5-pi4"))
    assert sing["max_manipulability"] < 1e-12
    assert good["min_manipulability"] > 0.03


def test_unreachable_path_names_first_bad_sample():
    with pytest.raises(ValueError, match=r"out of reach from sample \d+ .*position"):
        ch1.joint_path_study("line", _params("ch1-line-q5-pi4", end=(1.5, 0.0, 0.3), samples=21))


def test_numerical_ik_fails_out_of_reach_after_manipulability_drops(tmp_path):
    res = run_experiment("ch1-ik-convergence", {"samples": 41}, tmp_path, animate=False)
    m = res.metrics
    assert m["radial_out_of_reach_reports"] > 0
    assert m["radial_manipulability_before_failure"] < 0.25 * m["radial_manipulability_start"]
    assert m["wrist_mean_iterations_near_singularity"] > m["wrist_mean_iterations_away"]


def test_ch1_experiments_write_metrics_plots_animation_and_report(tmp_path):
    ids = ["ch1-line-q5-pi4", "ch1-line-q5-0", "ch1-circle-q5-pi4", "ch1-circle-q5-0"]
    rep = build_report(tmp_path, only=ids, overrides={"samples": 25}, progress=False)
    assert not rep.failures
    for exp_id in ids:
        folder = tmp_path / exp_id
        metrics = json.loads((folder / "metrics.json").read_text())
        for key in ("min_manipulability", "mean_manipulability", "max_manipulability",
                    "ik_failures", "max_joint_speed"):
            assert key in metrics
        assert (folder / "joints.png").exists() and (folder / "manipulability.png").exists()
        html = (folder / "animation.html").read_text()
        assert len(html) > 100_000 and "<script" in html
    rows = {r["id"]: r for r in rep.claims}
    assert rows["ch1-manipulability-line"]["holds"] is True
    assert rows["ch1-manipulability-circle"]["holds"] is True


def test_chapter1_trajectory_is_the_experiment_path_and_is_cached():
    """Chapters 2-4 and the pictures track the planner's path: the ch1 experiment's defaults."""
    params = _params("ch1-line-q5-pi4", samples=21)
    study = ch1.joint_path_study("line", params)
    traj = paths.chapter1_trajectory("line", samples=21)
    np.testing.assert_array_equal(traj.q, study["q"])
    assert paths.chapter1_trajectory("line", samples=21) is traj
    flange = kin.fkine(traj.q[-1])[:3, 3]
    np.testing.assert_allclose(flange, paths.CHAPTER1_LINE["end"], atol=1e-9)
    with pytest.raises(ValueError, match="kind"):
        paths.chapter1_trajectory("square")


def test_ik_convergence_study_is_public_and_measured_without_files():
    params = get_experiment("ch1-ik-convergence").resolve({"samples": 21})
    res = ch1.ik_convergence_study(params)
    m = ch1.ik_convergence_metrics(res, params)
    assert m["radial_failures"] == int((~res["radial_success"]).sum()) > 0
    assert m["radial_first_failure_distance"] <= params["radial_length"]
