"""SPBM control: MRAC design (eqs. 59-63, 80), fixed and adaptive leg PD, FK observer and
the Fig. 5 scheme."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_robctl.analysis.stewart_gains import (eq78_readings, leg_pd_gains, nominal_leg_mass,
                                                 static_sag_in)
from drake_robctl.analysis.stewart_tables import spbm_metrics
from drake_robctl.controllers.mrac_design import (mrac_weights, mrac_weights_closed_form,
                                               reference_model_matrix)
from drake_robctl.controllers.mrac import MRACLegController, adaptation_rates
from drake_robctl.controllers.stewart_pd import LegPDController
from drake_robctl.experiments.spbm_tuning import tune_fixed_gains
from drake_robctl.kinematics.stewart import (INCH, inverse_kinematics, leg_vectors,
                                             pose_from_inches)
from drake_robctl.observers.stewart_fk import ForwardKinematicsObserver
from drake_robctl.planners.stewart_paths import HoldPath, VerticalPath
from drake_robctl.plants.stewart import (PAYLOAD_MASS, StewartPlantParameters, StewartPlatform,
                                         add_stewart_platform)
from drake_robctl.schemes.stewart import (FIXED_GAINS, PayloadStep, simulate_spbm,
                                          spbm_joint_space_loop, spbm_signals)

RNG = np.random.default_rng(20)


# ------------------------------------------------------------------------ MRAC design
def test_lyapunov_solution_gives_the_papers_P2_P3():
    """ω = 10 rad/s, ζ = 0.7 (D1 = 100 I, D2 = 14 I), Q = 2 I12 → eq. (80)."""
    w = mrac_weights(10.0, 0.7, 2.0)
    D = reference_model_matrix(10.0, 0.7)
    np.testing.assert_allclose(D[6:, :6], -100.0 * np.eye(6))
    np.testing.assert_allclose(D[6:, 6:], -14.0 * np.eye(6))
    np.testing.assert_allclose(w.P @ D + D.T @ w.P, -2.0 * np.eye(12), atol=1e-12)   # eq. 59
    assert np.all(np.linalg.eigvalsh(w.P) > 0)
    # printed precision of eq. (80)
    np.testing.assert_array_equal(np.round(w.P2, 4), 0.01 * np.eye(6))
    np.testing.assert_array_equal(np.round(w.P3, 4), 0.0721 * np.eye(6))
    # and the paper's closed forms (61)-(63)
    P1, P2, P3 = mrac_weights_closed_form(10.0, 0.7)
    np.testing.assert_allclose(w.P1, P1, rtol=1e-12)
    np.testing.assert_allclose(w.P2, P2, rtol=1e-12)
    np.testing.assert_allclose(w.P3, P3, rtol=1e-12)
    assert P3[0, 0] == pytest.approx(1 / 14 + 1 / 1400)


def test_lyapunov_blocks_change_with_the_reference_model():
    w = mrac_weights(5.0, 1.0, 2.0)
    assert w.P2[0, 0] == pytest.approx(1 / 25)
    assert w.P3[0, 0] == pytest.approx(1 / 10 + 1 / 250)
    with pytest.raises(ValueError, match="zeta"):
        mrac_weights(10.0, -0.7)
    with pytest.raises(ValueError, match="Q"):
        mrac_weights(10.0, 0.7, Q=-2.0)


# ------------------------------------------------------------------------ controllers
def test_fixed_pd_law_eq40():
    kp, kd = np.diag(RNG.uniform(1e3, 5e3, 6)), 300.0
    pd = LegPDController(kp, kd)
    ctx = pd.CreateDefaultContext()
    est, des = RNG.normal(size=12), RNG.normal(size=12)
    pd.get_input_port_estimated_leg_state().FixValue(ctx, est)
    pd.get_input_port_desired_leg_state().FixValue(ctx, des)
    tau = pd.get_output_port_leg_forces().Eval(ctx)
    np.testing.assert_allclose(tau, kp @ (des[:6] - est[:6]) + kd * (des[6:] - est[6:]),
                               rtol=1e-14)
    with pytest.raises(ValueError, match="kp"):
        LegPDController(-1.0, 1.0)
    with pytest.raises(ValueError, match="kd"):
        LegPDController(1.0, np.ones(5))


def mrac_context(period=None):
    ctrl = MRACLegController(3000.0, 400.0, 2e11, 5e7, period=period)
    ctx = ctrl.CreateDefaultContext()
    est, des = RNG.normal(size=12) * 1e-3, RNG.normal(size=12) * 1e-3
    ctrl.get_input_port_estimated_leg_state().FixValue(ctx, est)
    ctrl.get_input_port_desired_leg_state().FixValue(ctx, des)
    return ctrl, ctx, des - est


def test_mrac_gain_rates_are_eqs_76_77_with_computed_P2_P3():
    ctrl, ctx, e = mrac_context()
    qe, qed = e[:6], e[6:]
    np.testing.assert_allclose(ctrl.P2, 0.01 * np.eye(6), rtol=1e-12)
    s = 0.01 * qe + (1 / 14 + 1 / 1400) * qed
    xdot = ctrl.EvalTimeDerivatives(ctx).CopyToVector()
    np.testing.assert_allclose(xdot[:36].reshape(6, 6), 2e11 * np.outer(s, qe), rtol=1e-12)
    np.testing.assert_allclose(xdot[36:].reshape(6, 6), 5e7 * np.outer(s, qed), rtol=1e-12)
    # forces from the current (initial) gains; gains logged on their ports
    np.testing.assert_allclose(ctrl.get_output_port_leg_forces().Eval(ctx),
                               3000.0 * qe + 400.0 * qed, rtol=1e-12)
    np.testing.assert_allclose(ctrl.get_output_port_kp_gains().Eval(ctx),
                               (3000.0 * np.eye(6)).ravel())
    kp, kd = np.eye(6) * 5000.0, np.full((6, 6), 10.0) + np.eye(6) * 300.0
    ctrl.set_gains(ctx, kp, kd)
    np.testing.assert_allclose(ctrl.get_output_port_leg_forces().Eval(ctx),
                               kp @ qe + kd @ qed, rtol=1e-12)


def test_sampled_mrac_updates_gains_by_forward_euler():
    ctrl, ctx, e = mrac_context(period=1e-3)
    qe, qed = e[:6], e[6:]
    s = ctrl.P2 @ qe + ctrl.P3 @ qed
    state = ctrl.EvalUniquePeriodicDiscreteUpdate(ctx)
    kp1 = state.get_vector(0).CopyToVector().reshape(6, 6)
    kd1 = state.get_vector(1).CopyToVector().reshape(6, 6)
    np.testing.assert_allclose(kp1, 3000.0 * np.eye(6) + 1e-3 * 2e11 * np.outer(s, qe),
                               rtol=1e-12)
    np.testing.assert_allclose(kd1, 400.0 * np.eye(6) + 1e-3 * 5e7 * np.outer(s, qed),
                               rtol=1e-12)
    assert ctrl.period == 1e-3
    with pytest.raises(ValueError, match="period"):
        MRACLegController(3000.0, 400.0, 1.0, 1.0, period=0.0)
    with pytest.raises(ValueError, match="alpha1"):
        MRACLegController(3000.0, 400.0, 0.0, 1.0)


def test_adaptation_rate_rule():
    a1, a2 = adaptation_rates(3000.0, 400.0, error_scale=1e-3, time_scale=1.0)
    # a 1 mm sustained error raises Kp by Kp(0) in one second
    assert a1 * 0.01 * 1e-6 * 1.0 == pytest.approx(3000.0)
    assert a2 * (1 / 14 + 1 / 1400) * (10 * 1e-3) ** 2 == pytest.approx(400.0)


# --------------------------------------------------------------------------- observer
def test_fk_observer_tracks_leg_lengths_warm_started():
    a0 = pose_from_inches([0.0, 0.0, 17.0, 0.0, 0.0, 0.0])
    a1 = pose_from_inches([0.3, -0.2, 17.2, 1.0, -0.5, 0.8])
    obs = ForwardKinematicsObserver(period=0.01, initial_pose=a0)
    ctx = obs.CreateDefaultContext()
    obs.get_input_port_leg_lengths().FixValue(ctx, inverse_kinematics(a1))
    np.testing.assert_allclose(obs.get_output_port_estimated_pose().Eval(ctx), a0)
    sim = Simulator(obs, ctx)
    sim.AdvanceTo(0.0)                                   # the first sample at t = 0
    np.testing.assert_allclose(obs.get_output_port_estimated_pose().Eval(ctx), a1, atol=1e-12)
    first = obs.get_output_port_iterations().Eval(ctx)[0]
    sim.AdvanceTo(0.015)                                 # next sample: already converged
    assert first >= 2 and obs.get_output_port_iterations().Eval(ctx)[0] == 0
    assert obs.get_output_port_converged().Eval(ctx)[0] == 1.0
    with pytest.raises(ValueError, match="period"):
        ForwardKinematicsObserver(period=-1.0)


def test_fk_observer_keeps_estimate_when_solve_fails():
    a0 = pose_from_inches([0.0, 0.0, 17.0, 0.0, 0.0, 0.0])
    obs = ForwardKinematicsObserver(period=0.01, initial_pose=a0, max_iter=1)
    ctx = obs.CreateDefaultContext()
    obs.get_input_port_leg_lengths().FixValue(
        ctx, inverse_kinematics(pose_from_inches([2.0, -2.0, 15.0, 5.0, 5.0, 5.0])))
    Simulator(obs, ctx).AdvanceTo(0.0)
    assert obs.get_output_port_converged().Eval(ctx)[0] == 0.0
    np.testing.assert_allclose(obs.get_output_port_estimated_pose().Eval(ctx), a0)


# ---------------------------------------------------------------------- closed loop
def run_spbm(controller, path, duration=None, *, record_gaps=True, **scheme_kwargs):
    scheme = spbm_joint_space_loop(controller, path, **scheme_kwargs)
    return spbm_signals(simulate_spbm(scheme, duration, record_gaps=record_gaps))


def _edges(diagram):
    """``(source, output port, destination, input port)`` of every connection, by name."""
    return {(src.get_name(), src.get_output_port(o).get_name(),
             dst.get_name(), dst.get_input_port(i).get_name())
            for (dst, i), (src, o) in diagram.connection_map().items()}


def test_spbm_scheme_is_wired_as_fig5():
    scheme = spbm_joint_space_loop("adaptive", "circle")
    edges = _edges(scheme.diagram)
    fig5 = {
        ("cartesian_trajectory_planner", "y0", "spbm_inverse_kinematics", "desired_pose_state"),
        ("spbm_inverse_kinematics", "desired_leg_state", "adaptive_pd", "desired_leg_state"),
        ("adaptive_pd", "leg_forces", "plant", "actuation"),
        ("payload", "generalized_force", "plant", "applied_generalized_force"),
        ("plant", "state", "payload", "plant_state"),
        ("plant", "state", "ldt_sensors", "plant_state"),
        ("ldt_sensors", "leg_state", "adaptive_pd", "estimated_leg_state"),
        ("ldt_sensors", "leg_lengths", "forward_kinematics", "leg_lengths"),
        ("plant", "state", "true_pose", "plant_state"),
    }
    assert fig5 <= edges
    # the feedback uses the LDTs only: nothing but the sensors reads the plant state into the
    # controller, and the FK estimate is a display (it feeds nothing but its scope)
    ctrl_inputs = {e[:2] for e in edges if e[2] == "adaptive_pd"}
    assert ctrl_inputs == {("spbm_inverse_kinematics", "desired_leg_state"),
                           ("ldt_sensors", "leg_state")}
    assert {e[2] for e in edges if e[0] == "forward_kinematics"} == {
        "estimated_pose_log", "fk_iterations_log", "fk_converged_log"}
    assert scheme.blocks["controller"].period == scheme.plant.time_step()
    assert {"kp_gains", "kd_gains", "leg_forces", "estimated_pose", "tension"} <= set(
        scheme.scopes)
    assert scheme.scopes["kp_gains"].get_name() == "kp_gains_log"
    bare = spbm_joint_space_loop("fixed", "vertical", payload=None, log_period=None)
    assert not bare.scopes and "payload" not in bare.blocks
    assert ("ldt_sensors", "leg_state", "fixed_gain_pd", "estimated_leg_state") in _edges(
        bare.diagram)
    with pytest.raises(ValueError, match="controller"):
        spbm_joint_space_loop("pid", "circle")
    with pytest.raises(ValueError, match="path"):
        spbm_joint_space_loop("fixed", "square")
    with pytest.raises(ValueError, match="start"):
        spbm_joint_space_loop("fixed", "circle", start="somewhere")


def test_adaptive_pd_removes_steady_state_error_the_fixed_pd_keeps():
    """Payload step (15 lb at 0.5 s) while holding the circle's start pose: the fixed PD
    sags by the payload's weight over its stiffness; MRAC raises its gains and the error
    falls."""
    hold = HoldPath(duration=4.0)
    common = dict(payload=PayloadStep(load_time=0.5), record_gaps=True)
    fixed = run_spbm("fixed", hold, **common)
    adapt = run_spbm("adaptive", hold, **common)
    late = fixed["t"] > 3.5
    ez_fixed = np.abs(fixed["desired_pose"][late, 2] - fixed["estimated_pose"][late, 2])
    ez_adapt = np.abs(adapt["desired_pose"][late, 2] - adapt["estimated_pose"][late, 2])
    kp_end = adapt["kp_gains"][-1]
    # stiffness along the (common) sag direction of the legs: the law (76) grows Kp by
    # outer products of the errors, i.e. mostly along that direction
    e_leg = (adapt["desired_leg_lengths"] - adapt["leg_lengths"])[-1]
    u = e_leg / np.linalg.norm(e_leg)
    k_dir = u @ kp_end @ u
    print(f"steady |z error| after the step: fixed {ez_fixed.mean() / INCH:.3f} in, "
          f"adaptive {ez_adapt.mean() / INCH:.3f} in; adapted Kp: mean diagonal "
          f"{np.diag(kp_end).mean():.0f}, along the error {k_dir:.0f} N/m")
    assert ez_adapt.mean() < 0.5 * ez_fixed.mean()
    assert k_dir > 2 * FIXED_GAINS[0]
    # the fixed PD's steady sag matches the statics: Kp Δl = τ (weight of platform + load)
    f_fixed = fixed["leg_forces"][-1]
    e_fixed = (fixed["desired_leg_lengths"] - fixed["leg_lengths"])[-1]
    np.testing.assert_allclose(FIXED_GAINS[0] * e_fixed, f_fixed, rtol=1e-6, atol=1e-6)
    assert max(fixed["gap"].max(), adapt["gap"].max()) < 1e-5


def test_continuous_and_sampled_adaptation_agree():
    hold = HoldPath(duration=1.5)
    kw = dict(payload=PayloadStep(load_time=0.3), record_gaps=False)
    a = run_spbm("adaptive", hold, **kw)
    c = run_spbm("adaptive", hold, continuous_adaptation=True, **kw)
    np.testing.assert_allclose(a["kp_gains"][-1], c["kp_gains"][-1], rtol=5e-3)
    np.testing.assert_allclose(a["estimated_pose"], c["estimated_pose"], atol=5e-6)


def test_spbm_metrics_in_inches():
    t = np.linspace(0, 1, 11)
    est = np.zeros((11, 6))
    des = np.zeros((11, 6))
    des[:, 2] = 0.01 * INCH * np.arange(11)                # z error grows to 0.1 in
    legs = np.zeros((11, 6))
    dlegs = np.zeros((11, 6))
    dlegs[:, 0] = -0.2 * INCH
    dlegs[:, 5] = 0.3 * INCH
    base = dict(t=t, desired_pose=des, estimated_pose=est, leg_lengths=legs,
                desired_leg_lengths=dlegs, fk_iterations=np.ones(11), fk_converged=np.ones(11))
    m = spbm_metrics(base, "vertical")
    assert m["max_error_z_in"] == pytest.approx(0.1)
    assert m["avg_error_z_in"] == pytest.approx(0.05)
    assert m["max_error_leg1_in"] == pytest.approx(0.2)
    assert "max_error_z_loaded_in" not in m                # no tension logged: never loaded
    tension = np.where(t >= 0.5, 66.7, 0.0)               # loaded for the last 6 samples
    mc = spbm_metrics(dict(base, tension=tension), "circle")
    assert mc["max_error_leg6_in"] == pytest.approx(0.3) and mc["avg_error_x_in"] == 0.0
    assert {"max_error_x_in", "max_error_y_in", "avg_error_y_in"} <= set(mc)
    assert mc["avg_error_z_loaded_in"] == pytest.approx(0.075)
    assert mc["max_error_z_loaded_in"] == pytest.approx(0.1)


def test_short_vertical_run_tracks_and_keeps_constraints():
    r = run_spbm("fixed", VerticalPath(), duration=1.0)
    m = spbm_metrics(r, "vertical")
    assert m["fk_all_converged"] and m["max_fk_iterations"] <= 4
    assert m["max_constraint_gap_m"] < 1e-5
    # FK estimate equals the true pose up to the SAP constraints' compliance (~1e-8 m)
    assert np.abs(r["estimated_pose"][1:] - r["pose"][1:]).max() < 1e-6
    # started at the PD rest pose: the unloaded sag is there from t = 0 and stays steady
    ez = (r["desired_pose"][:, 2] - r["estimated_pose"][:, 2]) / INCH
    assert ez[0] < 0 and np.ptp(ez) < 0.05 * abs(ez[0])


def test_nominal_leg_mass_is_twice_the_kinetic_energy_of_a_unit_leg_rate():
    """M_l,ii = 2 T when leg i extends at 1 m/s and the other legs stand still: the pose
    rate from the IK's Jacobian by central differences (eq. 16), T from Drake's kinetic
    energy of the plant, which counts the ballscrews' reflected rotor inertia J (2π/lead)²."""
    pose = VerticalPath().evaluate(0.0)[0]                 # z = 19.7 in, the default pose
    builder = DiagramBuilder()
    plant, _ = add_stewart_platform(builder, visual=False)
    platform = StewartPlatform(plant)
    ctx = plant.CreateDefaultContext()
    h = 1e-6
    dl_da = np.column_stack([(inverse_kinematics(pose + h * e) - inverse_kinematics(pose - h * e))
                             / (2 * h) for e in np.eye(6)])
    twice_T = []
    for i in range(6):
        platform.set_pose(ctx, pose, np.linalg.solve(dl_da, np.eye(6)[i]))
        v = plant.GetVelocities(ctx)[platform.prismatic_velocity_indices - plant.num_positions()]
        np.testing.assert_allclose(v, np.eye(6)[i], atol=1e-6)
        twice_T.append(2.0 * plant.CalcKineticEnergy(ctx))
    p = StewartPlantParameters()
    reflected = p.rotor_inertia * (2 * np.pi / p.screw_lead) ** 2          # 30.6 kg
    m_hat = nominal_leg_mass()
    assert m_hat == pytest.approx(np.mean(twice_T), rel=1e-6)
    assert m_hat > reflected + p.rod_mass        # the rotor and the rod move with the leg


def test_fixed_gain_tuning_picks_least_unloaded_error_and_default_gains_follow():
    """The grid search on a short unloaded vertical move: the error is the sag under the
    platform's weight, ∝ 1/Kp, so the stiffest design of the grid wins; damping ties are
    broken towards ζ = 0.7.  FIXED_GAINS are the design rule Kp = m̂ ω², Kd = 2ζω m̂ at the
    reference model's ω = 10 rad/s, ζ = 0.7 (the default grid's winner), rounded to 0.1."""
    short = VerticalPath(z0=17.2 * INCH, zf=16.8 * INCH, dwell=0.0, return_trip=False,
                         end_hold=0.0)
    m_hat = nominal_leg_mass()
    kp, kd, table = tune_fixed_gains(omegas=(6.0, 10.0), zetas=(0.5, 0.7, 1.0), path=short,
                                     leg_mass=m_hat, tie_tolerance=0.03)
    assert kp == pytest.approx(m_hat * 100.0) and kd == pytest.approx(m_hat * 14.0)
    err = {(r["omega"], r["zeta"]): r["max_error_z_in"] for r in table}
    assert 2.4 < err[(6.0, 0.7)] / err[(10.0, 0.7)] < 3.0          # ≈ (10/6)² = 2.78
    assert abs(err[(10.0, 0.5)] - err[(10.0, 1.0)]) < 0.03 * err[(10.0, 0.7)]
    assert sum(r["selected"] for r in table) == 1
    assert leg_pd_gains(m_hat, 10.0, 0.7) == pytest.approx((m_hat * 100.0, m_hat * 14.0))
    assert FIXED_GAINS[0] == pytest.approx(m_hat * 10.0**2, abs=0.05)
    assert FIXED_GAINS[1] == pytest.approx(2 * 0.7 * 10.0 * m_hat, abs=0.05)


def test_eq78_gains_are_a_30_s_overdamped_loop_in_any_consistent_units():
    """Eq. (78): Kd/Kp = 80.5/2.68646 = 30 s whatever the (consistent) units, so the slow
    pole is ≈ -Kp/Kd for every reading with ζ ≫ 1; only the stiffness (the sag) changes."""
    rows = eq78_readings(leg_mass=38.9)
    for name, r in rows.items():
        assert np.prod(r["poles"]).real == pytest.approx(r["kp"] / 38.9, rel=1e-9), name
        if r["zeta"] > 10:
            assert r["slow_time_constant"] == pytest.approx(80.5 / 2.68646, rel=1e-3), name
    assert rows["N/mm, N·s/mm (= kN/m)"]["kp"] == pytest.approx(2686.46)
    assert rows["lbf/in, lbf·s/in"]["kp"] == pytest.approx(2.68646 * 175.1268, rel=1e-6)


def test_static_payload_sag_matches_the_legs_axial_stiffness():
    """The 15 lb block adds a z sag W / (kp Σ c_i²), c_i the z component of leg i's unit
    vector (z decoupled from the other coordinates by the legs' mirror symmetry)."""
    kp, a = 3887.8, np.array([0.0, 0.0, 14.5 * INCH, 0.0, 0.0, 0.0])
    d = static_sag_in(kp, a, payload_mass=PAYLOAD_MASS) - static_sag_in(kp, a)
    q = leg_vectors(a)
    c = q[:, 2] / np.linalg.norm(q, axis=1)
    assert d == pytest.approx(-PAYLOAD_MASS * 9.81 / (kp * np.sum(c**2)) / INCH, rel=0.03)
