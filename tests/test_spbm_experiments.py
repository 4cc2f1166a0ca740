"""Experiments of document 002 §5 (Tables 1-2) on short runs: metrics, payload physics,
claims, the Tables figure, the Fig. 5 schemes and the Stewart animation."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from pydrake.systems.framework import Diagram, DiagramBuilder

from drake_robctl.analysis.stewart_gains import nominal_leg_mass, static_sag_in
from drake_robctl.experiments import spbm
from drake_robctl.experiments.registry import ClaimResult, claims
from drake_robctl.experiments.runner import run_experiment
from drake_robctl.kinematics.stewart import INCH, inverse_kinematics, pose_from_inches
from drake_robctl.plants.stewart import StewartPlatform, add_stewart_platform, stewart_positions
from drake_robctl.schemes import Scheme
from drake_robctl.schemes.catalog import SCHEMES

# Short study cases.  Circle: the payload step moved to 0.5 s, 2 s of motion.  Vertical: the
# block is lifted at z = 19.5 in instead of 17 in, so that the string goes taut ~2 s after
# the start of the upward motion (the platform, switched on at rest at z0 = 19.7 in, first
# sags ~0.25 in under its weight).
CIRCLE = {"duration": 2.0, "load_time": 0.5}
VERTICAL = {"duration": 3.5, "lift_height_in": 19.5}
CASE_OVERRIDES = {"spbm-circle-fixed": CIRCLE, "spbm-circle-adaptive": CIRCLE,
                  "spbm-vertical-fixed": VERTICAL, "spbm-vertical-adaptive": VERTICAL}


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    return tmp_path_factory.mktemp("spbm_runs")


@pytest.fixture(scope="module")
def runs(out):
    """The four study cases, short; figures only for the adaptive ones."""
    return {eid: run_experiment(eid, over, out, animate=False, plots=eid.endswith("adaptive"))
            for eid, over in CASE_OVERRIDES.items()}


def _signals(run):
    with np.load(run.out_dir / "signals.npz") as z:
        return {k: z[k] for k in z.files}


# ---------------------------------------------------------------------------- metrics
def test_every_case_writes_the_table_metrics_finite_in_inches(runs):
    for eid, run in runs.items():
        kind = spbm.SPBM_EXPERIMENTS[eid][0]
        names = spbm.VERTICAL_METRICS if kind == "vertical" else spbm.CIRCLE_METRICS
        for k in names:
            v = run.metrics[k]
            assert v is not None and math.isfinite(v), (eid, k)
            assert 0.0 <= v < 1.0, (eid, k, v)          # inches: a fraction of an inch
            assert run.metrics[k.replace("_in", "_loaded_in")] is not None, (eid, k)
        assert run.metrics["max_constraint_gap_m"] < 1e-5, eid      # closed chains hold
        assert run.metrics["fk_all_converged"] == 1.0
        assert run.metrics["max_fk_position_error_in"] < 1e-4       # FK of LDTs = true pose
        assert run.metrics["max_tension_n"] == pytest.approx(15.0 * spbm.POUND * 9.81, rel=1e-3)
        saved = json.loads((run.out_dir / "metrics.json").read_text())
        assert saved["max_error_z_in"] == pytest.approx(run.metrics["max_error_z_in"])


def test_switched_on_at_the_start_pose_the_platform_sags_to_the_pd_rest_pose(runs):
    """start=desired: both runs start at rest at z0 (zero error).  Eq. (40) has no gravity
    term, so the fixed gains then sag to their static rest pose (computed independently by
    :func:`static_sag_in` at the desired pose of that time); the adaptive gains, growing
    with the error, sag less."""
    sf, sa = _signals(runs["spbm-vertical-fixed"]), _signals(runs["spbm-vertical-adaptive"])
    ez_f = (sf["desired_pose"][:, 2] - sf["estimated_pose"][:, 2]) / INCH
    ez_a = (sa["desired_pose"][:, 2] - sa["estimated_pose"][:, 2]) / INCH
    assert ez_f[0] == pytest.approx(0.0, abs=1e-9) and ez_a[0] == pytest.approx(0.0, abs=1e-9)
    k = int(np.searchsorted(sf["t"], 1.0))                     # transient (ζ = 0.7) is over
    static = static_sag_in(runs["spbm-vertical-fixed"].params["kp"], sf["desired_pose"][k])
    assert -0.4 < static < -0.1
    assert ez_f[k] == pytest.approx(static, abs=0.01)
    assert static < ez_a[k] < 0.0


def test_string_goes_taut_when_the_platform_passes_the_lift_height(runs):
    for eid in ("spbm-vertical-fixed", "spbm-vertical-adaptive"):
        s = _signals(runs[eid])
        on = np.flatnonzero(s["tension"] > 0.0)
        assert on.size > 50, eid                       # > 0.5 s lifted
        # the string (2e4 N/m) takes up its stretch δ = mg/k = 3.34 mm (0.131 in) before the
        # block leaves the table at the lift height: slack below z_lift + δ (z points down)
        delta = 15.0 * spbm.POUND * 9.81 / 2.0e4 / INCH
        z_on = s["pose"][on[0], 2] / INCH
        assert 19.5 < z_on < 19.5 + delta, (eid, z_on)
        assert np.all(s["pose"][s["tension"] == 0.0, 2] / INCH >= 19.5 + delta - 1e-9)
        full = s["tension"] >= 15.0 * spbm.POUND * 9.81 * (1 - 1e-9)
        assert np.all(s["pose"][full, 2] / INCH <= 19.5 + 1e-9)


def test_payload_step_adds_sag_the_adaptive_gains_remove(runs):
    """Fixed gains: the 15 lb step adds a constant error; MRAC: Kp grows and the loaded
    error falls below the fixed one (circle, load at 0.5 s)."""
    f, a = runs["spbm-circle-fixed"].metrics, runs["spbm-circle-adaptive"].metrics
    s = _signals(runs["spbm-circle-fixed"])
    ez = (s["desired_pose"][:, 2] - s["estimated_pose"][:, 2]) / INCH
    t = s["t"]
    assert ez[t > 1.5].mean() < ez[t < 0.5].mean() - 0.1     # > 0.1 in more sag when loaded
    assert a["final_kp_ratio"] > 1.1
    sa = _signals(runs["spbm-circle-adaptive"])
    eza = (sa["desired_pose"][:, 2] - sa["estimated_pose"][:, 2]) / INCH
    assert abs(eza[-1]) < 0.75 * abs(ez[-1])
    assert a["avg_error_z_loaded_in"] < f["avg_error_z_loaded_in"]
    assert a["alpha1"] > 0 and a["alpha2"] > 0
    assert "alpha1" not in f


def test_adaptive_run_logs_the_gain_diagonals_and_its_figures(runs):
    run = runs["spbm-circle-adaptive"]
    s = _signals(run)
    assert s["kp_diag"].shape == (len(s["t"]), 6)
    # the adaptation starts from Kp(0) = kp·I, the fixed gain of the design rule
    # Kp = m̂ ω² at the reference model's ω = 10 rad/s (rounded to 0.1)
    np.testing.assert_allclose(s["kp_diag"][0], run.params["kp"], rtol=1e-12)
    assert run.params["kp"] == pytest.approx(nominal_leg_mass() * 10.0**2, abs=0.05)
    assert np.mean(s["kp_final"].diagonal()) == pytest.approx(run.metrics["final_kp_diag_mean"])
    files = {f["file"] for f in run.figures}
    assert {"xy_path.png", "errors_xyz.png", "leg6_tracking.png", "leg6_error.png",
            "gains.png", "payload.png", "table.png"} <= files
    files_v = {f["file"] for f in runs["spbm-vertical-adaptive"].figures}
    assert {"z_tracking.png", "z_error.png", "leg1_tracking.png", "leg1_error.png",
            "gains.png"} <= files_v
    assert all((run.out_dir / f).stat().st_size > 5000 for f in files)


def test_no_payload_means_no_load_and_null_loaded_metrics(out):
    r = run_experiment("spbm-circle-fixed", {"duration": 0.3, "payload_mass_lb": 0.0,
                                             "load_time": 0.0}, out / "nopayload",
                       animate=False, plots=False)
    assert r.metrics["max_tension_n"] == 0.0
    assert r.metrics["max_error_x_loaded_in"] is None
    assert r.metrics["max_error_x_in"] is not None


def test_bad_parameters_are_rejected_by_name(out):
    with pytest.raises(ValueError, match="payload_mass_lb"):
        run_experiment("spbm-vertical-fixed", {"payload_mass_lb": -1.0}, out / "bad")
    with pytest.raises(ValueError, match="accel_time"):
        run_experiment("spbm-circle-adaptive", {"duration": 0.1, "accel_time": 100.0},
                       out / "bad", animate=False, plots=False)
    with pytest.raises(ValueError, match="start"):
        run_experiment("spbm-circle-fixed", {"start": "somewhere"}, out / "bad")


# ---------------------------------------------------------------------------- tables
def test_tables_experiment_shows_paper_beside_measured_and_reuses_runs(runs, out):
    r = run_experiment("spbm-tables", {"duration": 1.0}, out, animate=False)
    files = {f["file"] for f in r.figures}
    assert files == {"table1.png", "table2.png"}
    doc = json.loads((r.out_dir / "tables.json").read_text())
    t1 = doc["tables"]["Table 1"]["z max [in]"]
    assert (t1["paper_fixed"], t1["paper_adaptive"]) == (0.4990, 0.1880)
    assert t1["ratio_fixed"] == pytest.approx(t1["measured_fixed"] / 0.4990)
    assert r.metrics["vertical_adaptive_max_error_z_ratio"] == pytest.approx(
        t1["measured_adaptive"] / 0.1880)
    t2 = doc["tables"]["Table 2"]["x max [in]"]
    assert (t2["paper_fixed"], t2["paper_adaptive"]) == (0.4370, 0.2930)
    # nothing with duration 1 s and the default lift height / load time exists: all four ran
    assert r.metrics["reused_runs"] == 0.0
    assert t2["measured_fixed_loaded"] is None            # the payload step is at 10 s
    csv_rows = (r.out_dir / "tables.csv").read_text().strip().splitlines()
    assert len(csv_rows) == 1 + 4 + 8
    # a finished case run with the same parameters is reused, with the same numbers
    run_experiment("spbm-circle-adaptive", {"duration": 1.0}, out, animate=False, plots=False)
    r2 = run_experiment("spbm-tables", {"duration": 1.0}, out, animate=False, plots=False)
    assert r2.metrics["reused_runs"] == 1.0
    for k, v in r.metrics.items():
        if k != "reused_runs" and v is not None:
            assert r2.metrics[k] == pytest.approx(v, rel=1e-9, abs=1e-12), k


def test_paper_tables_as_transcribed():
    for table, names in ((spbm.PAPER_TABLE1, spbm.VERTICAL_METRICS),
                         (spbm.PAPER_TABLE2, spbm.CIRCLE_METRICS)):
        assert set(table.rows) == set(names)
        for fixed, adaptive in table.rows.values():
            assert 0 < adaptive < fixed < 1        # the paper's adaptive errors are all smaller
    assert spbm.PAPER_TABLE1.rows["max_error_z_in"] == (0.4990, 0.1880)
    assert spbm.PAPER_TABLE2.rows["max_error_leg6_in"] == (0.6620, 0.1952)


# ---------------------------------------------------------------------------- claims
SPBM_CLAIMS = [c for c in claims() if c.source.startswith("002")]


def test_claims_evaluate_on_measured_metrics(runs):
    assert len(SPBM_CLAIMS) == 4 + 4 + 8
    metrics = {eid: r.metrics for eid, r in runs.items()}
    for claim in SPBM_CLAIMS:
        res = claim.evaluate({e: metrics[e] for e in claim.experiments})
        assert isinstance(res, ClaimResult) and isinstance(res.holds, bool), claim.id
        assert res.measured, claim.id
        if claim.id == "spbm-vertical-steady-state":       # needs the dwell at zf (t > 15.6 s)
            assert "not judged" in res.measured and not res.holds
        else:
            assert " in " in res.measured and "nan" not in res.measured, claim.id


def _claim(cid):
    return next(c for c in SPBM_CLAIMS if c.id == cid)


def test_vertical_claim_fails_both_ways_on_the_ratio():
    """Holds for adaptive/fixed in [0.19, 0.5] (Table 1: 0.38); fails above (not beaten by
    half) and below (beaten far more than Table 1 says), and on a missing run."""
    c = _claim("spbm-vertical-adaptive-beats-fixed")
    base = {"max_error_z_loaded_in": 0.3, "avg_error_z_loaded_in": 0.2,
            "time_of_max_error_z_s": 0.0}
    m = lambda f, a: {"spbm-vertical-fixed": dict(base, max_error_z_in=f),  # noqa: E731
                      "spbm-vertical-adaptive": dict(base, max_error_z_in=a)}
    assert c.evaluate(m(0.499, 0.188)).holds
    too_weak, too_strong = c.evaluate(m(0.408, 0.215)), c.evaluate(m(0.408, 0.033))
    assert not too_weak.holds and "above 0.5" in too_weak.measured
    assert not too_strong.holds and "below 0.19" in too_strong.measured
    assert not c.evaluate(m(0.408, None)).holds
    assert "0.215" in too_weak.measured


def test_off_track_claim_judges_table2_range_and_twice_the_adaptive():
    """Fixed radial deviation in 0.28-0.56 in (Table 2's bound √(0.437² + 0.349²)) and ≥ 2×
    the adaptive one; each way of failing is said."""
    c = _claim("spbm-circle-fixed-off-track")
    assert spbm.TABLE2_FIXED_RADIAL_BOUND == pytest.approx(0.5593, abs=1e-4)
    m = lambda f, a: {"spbm-circle-fixed": {"max_radial_error_loaded_in": f},
                      "spbm-circle-adaptive": {"max_radial_error_loaded_in": a}}
    assert c.evaluate(m(0.45, 0.2)).holds
    assert "above" in c.evaluate(m(1.5, 0.2)).measured and not c.evaluate(m(1.5, 0.2)).holds
    assert "below" in c.evaluate(m(0.2, 0.05)).measured and not c.evaluate(m(0.2, 0.05)).holds
    assert "< 2×" in c.evaluate(m(0.45, 0.3)).measured and not c.evaluate(m(0.45, 0.3)).holds
    assert not c.evaluate(m(None, 0.2)).holds


def test_table_pair_claims_judge_adaptive_below_fixed():
    c = _claim("spbm-table2-max-error-leg6")
    assert c.paper_value.startswith("0.1952")
    ok = c.evaluate({"spbm-circle-fixed": {"max_error_leg6_in": 0.5},
                     "spbm-circle-adaptive": {"max_error_leg6_in": 0.2}})
    bad = c.evaluate({"spbm-circle-fixed": {"max_error_leg6_in": 0.2},
                      "spbm-circle-adaptive": {"max_error_leg6_in": 0.5}})
    assert ok.holds and not bad.holds


# ---------------------------------------------------------------------------- schemes, animation
def test_fig5_schemes_are_in_the_catalog_and_build_the_bare_scheme():
    for name, ctrl in (("spbm_fig5_adaptive", "adaptive_pd"), ("spbm_fig5_fixed", "fixed_gain_pd")):
        entry = SCHEMES.get(name)
        assert entry.document == "002" and entry.figure.startswith("Fig. 5")
        scheme = entry.build()
        assert isinstance(scheme, Scheme) and isinstance(scheme.diagram, Diagram)
        names = {s.get_name() for s in scheme.diagram.GetSystems()}
        assert {"cartesian_trajectory_planner", "spbm_inverse_kinematics", ctrl, "payload",
                "ldt_sensors", "forward_kinematics"} <= names
        assert not scheme.scopes and not any(n.endswith("_log") for n in names)


def test_animation_positions_satisfy_the_closed_chains_and_the_html_is_written(out):
    poses = pose_from_inches([[0.0, 0.0, 19.7, 0.0, 0.0, 0.0], [3.0, -1.0, 17.0, 2.0, -3.0, 5.0]])
    q = stewart_positions(poses)
    builder = DiagramBuilder()
    plant, _ = add_stewart_platform(builder, visual=False)
    platform = StewartPlatform(plant)
    ctx = plant.CreateDefaultContext()
    for a, qk in zip(poses, q):
        plant.SetPositions(ctx, qk)
        assert platform.constraint_gaps(ctx).max() < 1e-12
        np.testing.assert_allclose(platform.leg_lengths(ctx), inverse_kinematics(a), atol=1e-12)
        np.testing.assert_allclose(platform.get_pose(ctx)[0], a, atol=1e-12)
    r = run_experiment("spbm-circle-adaptive", {"duration": 0.6, "load_time": 0.2},
                       out / "anim", animate=True, plots=False)
    html = (r.out_dir / "animation.html").read_text()
    assert len(html) > 10000 and "meshcat" in html.lower()
