"""Experiments of document 003: sensitivity, SISO step load, Puma rectangle (short runs)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from drake_robctl.analysis import sampled_loop as sl
from drake_robctl.experiments import dob_rectangle as rect
from drake_robctl.experiments.registry import ClaimResult, claims, get_experiment
from drake_robctl.experiments.runner import run_experiment
from drake_robctl.kinematics import puma560 as kin
from drake_robctl.observers.discrete_disturbance_observer import (
    ObserverStabilityWarning,
)
from drake_robctl.planners.rectangle import (
    RECTANGLE_CONFIG,
    RECTANGLE_ORIENTATION,
    puma_rectangle,
    rectangle_joint_trajectory,
    rectangle_path,
)
from drake_robctl.plants.puma560 import make_puma560_plant
from drake_robctl.schemes.puma_disturbance_observer import (
    puma_pd_observer_bank_loop,
    start_inertia_estimate,
)

SHORT = 0.3  # s: inside the 0.5 s rest on the first corner (the observer's start transient)
#: A shorter step-load run: the move ends at 0.35 s, the load hits at 0.75 s.
STEP_LOAD = {"duration": 1.5, "load_time": 0.75, "move_start": 0.05, "move_duration": 0.3}
#: Time-constant ratio at W = 1, δ = −0.5, β = 1 (ζ = 1, γ = 0), from numpy.roots of eq. 10.
_BETA01_RATIO = -1.0 / np.roots([0.5, 4.0, 3.0, 1.0]).real.max()


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    return tmp_path_factory.mktemp("dob_runs")


@pytest.fixture(scope="module")
def short_rect_metrics(out):
    """Every rectangle experiment, SHORT seconds, no plots (the P-D reference is rerun too)."""
    return {eid: run_experiment(eid, {"duration": SHORT}, out, animate=False, plots=False).metrics
            for eid in rect.RECTANGLE_EXPERIMENTS}


# ---------------------------------------------------------------------------- the path

def test_rectangle_joint_path_stays_on_the_rectangle_at_constant_cruise_speed():
    path, joint = puma_rectangle()
    assert path.perimeter == pytest.approx(1.0)
    # The default speed makes the run last the paper's 8 s record (Figs. 8-9: 0-8000 ms).
    assert path.duration == pytest.approx(rect.DEFAULT_DURATION) == pytest.approx(8.0)
    assert path.speed == pytest.approx(1.0 / 6.2)
    # FK of the interpolated joint path, between the IK samples too, is on the rectangle.
    t = np.linspace(0.0, path.duration, 8001)
    q, qd, _ = joint.sample(t)
    p = kin.fkine_many(q)[:, :3, 3]
    assert np.abs(p - path.position(t)).max() < 1e-6
    # The tool orientation is constant.
    R = kin.fkine_many(q[::50])[:, :3, :3]
    assert np.abs(R - RECTANGLE_ORIENTATION).max() < 1e-6
    # Flange speed from the joint rates: 1/6.2 m/s on the straight parts, at rest on corners.
    J = np.array([kin.jacob0(x) for x in q])
    v = np.einsum("kij,kj->ki", J, qd)[:, :3]
    speed = np.linalg.norm(v, axis=1)
    _, corners, cruise = path.phases(t)
    assert np.abs(speed[cruise] - path.speed).max() < 1e-3
    for tc in path.corner_times:
        assert speed[np.argmin(np.abs(t - tc))] < 1e-3
    # During cruise the velocity is along one side: it is parallel to the side direction.
    k = np.flatnonzero(cruise)[len(np.flatnonzero(cruise)) // 2]
    assert abs(np.linalg.norm(np.cross(v[k], path.velocity(t[k])))) < 1e-3 * path.speed ** 2
    # At the IK samples the rates are exact.
    Jk = np.array([kin.jacob0(x) for x in joint.q[::20]])
    vk = np.einsum("kij,kj->ki", Jk, joint.qd[::20])[:, :3]
    assert np.abs(vk - path.velocity(joint.t[::20])).max() < 1e-8
    # One IK branch all along, far from singularities.
    assert {kin.classify_configuration(x) for x in joint.q[::10]} == {RECTANGLE_CONFIG}
    assert min(kin.manipulability(x) for x in joint.q[::25]) > 0.05


def test_rectangle_path_rejects_bad_parameters():
    R = RECTANGLE_ORIENTATION
    with pytest.raises(ValueError, match="ramp_time"):
        rectangle_path((0.55, 0.0, -0.2), 0.3, 0.2, R, speed=0.25, ramp_time=1.0)
    with pytest.raises(ValueError, match="plane"):
        rectangle_path((0.55, 0.0, -0.2), 0.3, 0.2, R, plane="yx")
    with pytest.raises(ValueError, match="width"):
        rectangle_path((0.55, 0.0, -0.2), -0.3, 0.2, R)
    with pytest.raises(ValueError, match="path"):
        rectangle_joint_trajectory("not a path")


# ---------------------------------------------------------------------------- sensitivity

def test_sensitivity_experiment_reports_the_paper_grid_bounds(out):
    m = run_experiment("dob-sensitivity", {}, out, animate=False, plots=False).metrics
    # ζ = 1, γ = 0: damping exactly 0.5 at the grid corner W = 1, δ = 1, never below.
    assert m["min_damping"] == pytest.approx(0.5, abs=1e-9)
    assert (m["min_damping_at_w"], m["min_damping_at_delta"]) == pytest.approx((1.0, 1.0))
    assert m["max_time_constant_ratio"] == pytest.approx(2.0, rel=1e-6)
    # Over β ∈ [0, 1] the largest is at W = 1, δ = −0.5, β = 1: the slowest root of eq. 10,
    # 0.5σ³ + 4σ² + 3σ + 1, against that of (σ + 1)³.
    assert m["max_time_constant_ratio_beta01"] == pytest.approx(_BETA01_RATIO, rel=1e-9)
    assert m["all_stable"] == 1.0 and m["min_routh_hurwitz_margin"] > 0.0
    # Overestimated inertia (δ <= 0) is the robust side.
    assert m["min_damping_overestimated"] > 0.75


def test_sensitivity_rejects_an_empty_range(out):
    with pytest.raises(ValueError, match="delta_max"):
        run_experiment("dob-sensitivity", {"delta_min": 0.5, "delta_max": 0.0}, out,
                       animate=False, plots=False)


# ---------------------------------------------------------------------------- SISO

def test_siso_step_load_rejected_only_with_observer_and_tracking_unchanged(out):
    m = run_experiment("dob-siso-step-load", STEP_LOAD, out, animate=False, plots=True).metrics
    assert m["tracking_difference_max"] < 1e-9 < m["tracking_error_max"]
    assert m["steady_state_error_with_observer"] < 1e-6
    # τ_L/(M̂ωn²) = 1/(0.05·400) = 0.05 rad without the observer.
    assert m["steady_state_error_without_observer"] == pytest.approx(0.05, rel=1e-3)
    assert m["disturbance_estimate_final"] == pytest.approx(1.0, rel=1e-4)
    assert (out / "dob-siso-step-load" / "step_load_response.png").exists()
    # the logged signals are in signals.npz, as in every experiment, and agree with the metric
    signals = np.load(out / "dob-siso-step-load" / "signals.npz")
    assert abs(signals["error_without_observer"][-1]) == pytest.approx(0.05, rel=1e-3)


def test_siso_step_load_with_mismatched_inertia_changes_tracking(out):
    m = run_experiment("dob-siso-step-load", {**STEP_LOAD, "inertia_estimate_scale": 0.8},
                       out / "mismatch", animate=False, plots=False).metrics
    assert m["tracking_difference_max"] > 1e-3
    assert m["steady_state_error_with_observer"] < 1e-6


# ---------------------------------------------------------------------------- rectangle runs

#: The 2 ms runs: the linearized sampled loop is unstable in each (see the test below).
_TWO_MS = ("dob-rect-dob-1000-2ms", "dob-rect-dob-1000-2ms-single-rate",
           "dob-rect-dob-2ms-inertia-minus20")


def test_every_rectangle_experiment_runs_short_with_finite_metrics(short_rect_metrics):
    for eid, m in short_rect_metrics.items():
        assert set(rect.RECTANGLE_METRICS) <= set(m)
        if eid in _TWO_MS:
            continue
        assert m["diverged"] == 0.0, eid
        for name in ("max_cartesian_error", "rms_cartesian_error", "max_error_x", "max_error_y",
                     "max_error_z", "error_ratio_to_pd", "sampled_loop_spectral_radius"):
            assert m[name] is not None and math.isfinite(m[name]), (eid, name)
        assert 0.0 <= m["rms_cartesian_error"] <= m["max_cartesian_error"]
        assert m["sampled_loop_spectral_radius"] < 1.0


def test_observer_is_over_fifty_times_better_than_pd_alone_at_start(short_rect_metrics):
    # Measured (0.3 s at rest on the first corner): ratio 0.0077 (P-D sags 15.5 mm).
    obs = short_rect_metrics["dob-rect-dob-1000-1ms"]
    pd = short_rect_metrics["dob-rect-pd"]
    assert pd["error_ratio_to_pd"] == 1.0
    assert obs["pd_max_cartesian_error"] == pytest.approx(pd["max_cartesian_error"], rel=1e-9)
    assert obs["error_ratio_to_pd"] < 0.02
    # A 7× smaller observer gain gives a larger start transient, still far below P-D alone.
    slow = short_rect_metrics["dob-rect-dob-143-1ms"]
    assert obs["max_cartesian_error"] < slow["max_cartesian_error"] < 0.1 * pd["max_cartesian_error"]


def test_exact_gravity_feedforward_holds_the_arm_at_rest(short_rect_metrics):
    m = short_rect_metrics["dob-rect-pd-gravity"]
    assert m["max_cartesian_error"] < 1e-9


def test_pd_alone_static_sag_is_gravity_over_servo_stiffness(out):
    # At rest P-D alone settles where M̂ωn²(q0 − q) = g(q) (diagonal M̂, Kp = ωn²).
    path, joint = puma_rectangle()
    q0 = joint.q[0]
    m_hat = start_inertia_estimate(q0)
    plant = make_puma560_plant()
    ctx = plant.CreateDefaultContext()
    q = q0.copy()
    for _ in range(50):
        plant.SetPositions(ctx, q)
        q = q0 - (-plant.CalcGravityGeneralizedForces(ctx)) / (m_hat * 20.0 ** 2)
    predicted = kin.fkine(q)[:3, 3] - kin.fkine(q0)[:3, 3]
    run_experiment("dob-rect-pd", {"duration": path.start_hold}, out / "sag", animate=False,
                   plots=False)
    e = np.load(out / "sag" / "dob-rect-pd" / "signals.npz")["error"][-1]
    assert np.linalg.norm(predicted) > 0.01
    np.testing.assert_allclose(e, predicted, atol=2e-3 * np.linalg.norm(predicted))


def test_ts_2ms_loops_are_unstable_and_the_runs_diverge(short_rect_metrics):
    m1 = short_rect_metrics["dob-rect-dob-1000-1ms"]
    two = short_rect_metrics["dob-rect-dob-1000-2ms"]          # observers 2 ms, P-D 1 ms
    single = short_rect_metrics["dob-rect-dob-1000-2ms-single-rate"]
    minus = short_rect_metrics["dob-rect-dob-2ms-inertia-minus20"]
    for m in (two, single):
        assert m["diverged"] == 1.0 and 0.0 < m["divergence_time"] < SHORT
        assert m["max_cartesian_error"] is None  # unbounded
    # Spectral radius per hyper-period (2 ms) of the lifted maps, from the blocks themselves.
    assert two["sampled_loop_spectral_radius"] > single["sampled_loop_spectral_radius"] > 1.0
    assert 1.0 < minus["sampled_loop_spectral_radius"] < two["sampled_loop_spectral_radius"]
    assert m1["sampled_loop_spectral_radius"] < 1.0
    # Linearized at the start, the coupled single-rate loop is stable up to 1.57 ms only
    # (Kr·Ts < 2 would allow 2 ms for decoupled joints with exact inertia).
    assert 1.0e-3 < m1["max_stable_period"] < 2.0e-3
    assert m1["max_stable_period"] == pytest.approx(single["max_stable_period"])
    # At two rates the observers' period is 2 × the P-D one: the limit on the P-D period is
    # below half the single-rate one... or near it: the observer is what goes unstable.
    assert two["max_stable_period"] < m1["max_stable_period"]


def test_sampled_velocity_loops_have_poles_one_minus_kr_ts_times_eig_minv_mhat():
    # Without P-D (ωn -> 0) and friction, the residual r = v - q̇ of the held-torque loop obeys
    # r_{k+1} = (I - Ts·Kr·M(q0)^-1 M̂) r_k: for decoupled joints with M̂ = M the pole is
    # 1 - Kr·Ts (the paper's limit Kr·Ts < 2); the coupling spreads eig(M^-1 M̂) to 0.84..1.26.
    joint = puma_rectangle()[1]
    q0 = joint.q[0]
    m_hat = start_inertia_estimate(q0)
    plant = make_puma560_plant()
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q0)
    mu = np.linalg.eigvals(np.linalg.solve(plant.CalcMassMatrix(ctx), np.diag(m_hat))).real
    assert mu.max() > 1.2 and mu.min() < 0.9
    for ts in (1e-3, 2e-3):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ObserverStabilityWarning)
            scheme = puma_pd_observer_bank_loop(joint, omega_r=1000.0, period=ts, omega_n=1e-6,
                                                viscous_friction=False)
        A = sl.lifted_loop_matrix(scheme, q0)
        assert A.shape == (30, 30)  # [q; q̇; a; v; r]
        ev = np.linalg.eigvals(A)
        for pole in 1.0 - ts * 1000.0 * mu:
            assert np.min(np.abs(ev - pole)) < 1e-4
    # So at Ts = 2 ms one pole is 1 - 2·1.26 = -1.52: unstable.
    assert (1.0 - 2e-3 * 1000.0 * mu).min() < -1.5
    # P-D alone: the loop is [q; q̇; a].
    scheme = puma_pd_observer_bank_loop(joint, omega_r=0.0, period=1e-3)
    assert sl.lifted_loop_matrix(scheme, q0).shape == (18, 18)


def test_rectangle_run_with_plots_and_animation_writes_fig8_files(out):
    res = run_experiment("dob-rect-dob-1000-1ms", {"duration": 0.2}, out / "anim", animate=True,
                         plots=True)
    folder = res.out_dir
    for name in ("cartesian_errors.png", "joint_errors.png", "torques.png", "rectangle_path.png",
                 "signals.npz", "animation.html"):
        assert (folder / name).exists(), name
    data = np.load(folder / "signals.npz")
    assert data["q"].shape[1] == 6 and data["error"].shape[1] == 3


def test_rectangle_parameters_are_sweepable():
    exp = get_experiment("dob-rect-dob-1000-1ms")
    params = exp.resolve({"inertia_estimate_scale": "0.9", "payload_mass": "5"})
    assert params["inertia_estimate_scale"] == 0.9 and params["payload_mass"] == 5.0
    assert exp.parameter("duration").default == pytest.approx(8.0)
    assert exp.parameter("viscous_friction").default is False  # the paper's assumption
    old = get_experiment("dob-rect-pd-gravity-viscous-fast")
    assert old.parameter("speed").default == 0.25 and old.parameter("viscous_friction").default
    assert old.parameter("duration").default == pytest.approx(5.8)
    with pytest.raises(ValueError, match="payload_mass"):
        exp.resolve({"payload_mass": -1})


# ---------------------------------------------------------------------------- claims, schemes

def test_dob_claims_evaluate_on_measured_metrics(out, short_rect_metrics):
    metrics = dict(short_rect_metrics)
    metrics["dob-sensitivity"] = run_experiment("dob-sensitivity", {}, out, animate=False,
                                                plots=False).metrics
    metrics["dob-siso-step-load"] = run_experiment(
        "dob-siso-step-load", STEP_LOAD, out / "claims", animate=False, plots=False).metrics
    mine = [c for c in claims() if c.id.startswith("003-")]
    assert len(mine) == 13
    results = {c.id: c.evaluate({e: metrics[e] for e in c.experiments}) for c in mine}
    for cid, r in results.items():
        assert isinstance(r, ClaimResult) and r.measured, cid
    assert results["003-fig5-6-damping"].holds
    assert results["003-fig5-6-response-time"].holds
    assert f"{_BETA01_RATIO:.3f}" in results["003-fig5-6-response-time"].measured
    assert results["003-eq3-tracking-unchanged"].holds
    assert results["003-eq4-load-rejection"].holds
    assert not results["003-fig9-ts-2ms"].holds
    assert "diverged" in results["003-fig9-ts-2ms"].measured


# ---------------------------------------------------------------------------- claim judges

def _judge(cid, metrics):
    claim = next(c for c in claims() if c.id == cid)
    return claim.evaluate({e: metrics.get(e, {}) for e in claim.experiments})


def _errors(run, motion=None, **extra):
    return {"max_cartesian_error": run, "max_cartesian_error_motion": run if motion is None
            else motion, "rms_cartesian_error_motion": 0.5 * run, **extra}


@pytest.mark.parametrize("obs, obs_motion, holds", [
    (0.8e-3, 0.8e-3, True),     # slightly smaller over the run and during the motion
    (1.3e-3, 0.8e-3, False),    # larger over the run (e.g. the observer's start transient)
    (0.1e-3, 0.1e-3, False),    # 10× smaller is not "slightly"
    (0.8e-3, 0.2e-3, False),    # 5× smaller during the motion
])
def test_observer_vs_gravity_is_judged_both_ways(obs, obs_motion, holds):
    m = {"dob-rect-dob-1000-1ms": _errors(obs, obs_motion),
         "dob-rect-pd-gravity": _errors(1e-3)}
    assert _judge("003-fig8-observer-vs-gravity", m).holds is holds


@pytest.mark.parametrize("ratio, holds", [(0.01, True), (0.05, False), (0.001, False)])
def test_hundredfold_is_judged_both_ways_and_shows_the_old_setting(ratio, holds):
    m = {"dob-rect-pd-gravity": _errors(ratio * 0.03, error_ratio_to_pd=ratio,
                                        pd_max_cartesian_error=0.03),
         "dob-rect-pd-gravity-viscous": {"error_ratio_to_pd": 1 / 20.0},
         "dob-rect-pd-gravity-viscous-fast": {"error_ratio_to_pd": 1 / 11.8}}
    r = _judge("003-fig8-gravity-100x", m)
    assert r.holds is holds
    assert "20× with Corke's viscous friction" in r.measured and "11.8×" in r.measured


@pytest.mark.parametrize("run, motion, holds", [(1.5, 1.5, True), (3.1, 1.5, False),
                                                (1.5, 4.6, False)])
def test_load_is_judged_against_the_unloaded_observer(run, motion, holds):
    m = {"dob-rect-dob-1000-1ms": _errors(1e-3),
         # 100× better than P-D alone with the same load: that alone does not make it hold
         "dob-rect-dob-load-10kg": _errors(run * 1e-3, motion * 1e-3, error_ratio_to_pd=0.01,
                                           pd_max_cartesian_error=0.1)}
    assert _judge("003-robust-load-10kg", m).holds is holds


def test_omega143_gives_the_eq8_prediction_beside_the_measurement():
    m = {"dob-rect-dob-1000-1ms": _errors(1e-3, start_transient_error=1e-3),
         "dob-rect-dob-143-1ms": _errors(5.2e-3, start_transient_error=5e-3,
                                         error_ratio_to_pd=0.05)}
    r = _judge("003-fig9-omega143", m)
    assert not r.holds and "6.99×" in r.measured and "5.2×" in r.measured
    m["dob-rect-dob-143-1ms"] = _errors(1.2e-3, start_transient_error=5e-3,
                                        error_ratio_to_pd=0.05)
    assert _judge("003-fig9-omega143", m).holds
