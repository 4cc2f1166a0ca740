"""Disturbance-observer systems: servo plant, continuous observer, the Fig. 3 scheme, the
discrete bank of Fig. 7 and the linear analysis of its sampled loop."""

import warnings

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.primitives import FirstOrderTaylorApproximation, Linearize
from scipy import signal

from drake_robctl.analysis import dob_sensitivity as ds
from drake_robctl.analysis import dob_transfer_functions as tf
from drake_robctl.analysis import sampled_loop as sl
from drake_robctl.controllers.discrete_pd_bank import DiscretePDBank
from drake_robctl.observers import DiscreteDisturbanceObserver, DisturbanceObserver
from drake_robctl.observers.discrete_disturbance_observer import (
    ObserverStabilityWarning,
)
from drake_robctl.planners.rest_to_rest import rest_to_rest_trajectory
from drake_robctl.plants.servo import make_servo_plant
from drake_robctl.schemes import Scheme, simulate_scheme
from drake_robctl.schemes.catalog import SCHEMES
from drake_robctl.schemes.servo_disturbance_observer import (
    fig3_servo_pd_observer,
    servo_pd_observer_loop,
)
from drake_robctl.simulation import SimulationSettings

ACCURATE = SimulationSettings(accuracy=1e-10, max_step=0.1, chunks=1)
BRIEF = SimulationSettings(accuracy=1e-8, max_step=0.1, chunks=1)

# ----------------------------------------------------------------------------------------------
# Plant
# ----------------------------------------------------------------------------------------------


def test_servo_plant_is_inertia_with_friction_and_spring_and_no_gravity():
    plant = make_servo_plant(0.05, damping=0.02, stiffness=3.0)
    context = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(context, [0.4, -1.5])
    plant.get_actuation_input_port().FixValue(context, [0.7])
    np.testing.assert_allclose(plant.CalcMassMatrix(context), [[0.05]], rtol=1e-12)
    assert plant.CalcGravityGeneralizedForces(context)[0] == pytest.approx(0.0, abs=1e-14)
    qddot = plant.EvalTimeDerivatives(context).CopyToVector()[1]
    assert qddot == pytest.approx((0.7 - 0.02 * -1.5 - 3.0 * 0.4) / 0.05, rel=1e-12)
    with pytest.raises(ValueError, match="inertia"):
        make_servo_plant(0.0)


# ----------------------------------------------------------------------------------------------
# Continuous observer
# ----------------------------------------------------------------------------------------------


def test_continuous_observer_integrates_command_and_outputs_scaled_residual():
    observer = DisturbanceObserver(inertia_estimate=[0.2, 0.5], omega_r=[30.0, 100.0],
                                   num_joints=2)
    context = observer.CreateDefaultContext()
    observer.set_observer_velocity(context, [1.0, -2.0])
    observer.get_input_port_commanded_acceleration().FixValue(context, [3.0, 4.0])
    observer.get_input_port_estimated_state().FixValue(context, [0.1, 0.2, 0.5, -1.0])
    np.testing.assert_allclose(observer.EvalTimeDerivatives(context).CopyToVector(), [3.0, 4.0])
    np.testing.assert_allclose(observer.get_output_port_residual().Eval(context), [0.5, -1.0])
    np.testing.assert_allclose(observer.get_output_port_disturbance_estimate().Eval(context),
                               [0.2 * 30.0 * 0.5, 0.5 * 100.0 * -1.0])
    np.testing.assert_allclose(observer.get_output_port_observer_velocity().Eval(context),
                               [1.0, -2.0])
    with pytest.raises(ValueError, match="omega_r"):
        DisturbanceObserver(0.2, 0.0)


# ----------------------------------------------------------------------------------------------
# SISO diagram (Fig. 3)
# ----------------------------------------------------------------------------------------------


def _connections(diagram):
    """``(destination block, input port) -> (source block, output port)`` names, from the
    diagram's own connection map."""
    return {(dst.get_name(), dst.get_input_port(i).get_name()):
            (src.get_name(), src.get_output_port(j).get_name())
            for (dst, i), (src, j) in diagram.connection_map().items()}


def test_fig3_scheme_is_wired_as_the_figure():
    c = _connections(fig3_servo_pd_observer().diagram)
    control = ("pd_controller", "control")
    # The observer's model is driven by the basic control variable and reads the measured state.
    assert c[("disturbance_observer", "commanded_acceleration")] == control
    assert c[("disturbance_observer", "estimated_state")] == ("servo", "state")
    # τ = M̂ a + M̂ωr r: final control element and observer estimate summed at the plant input.
    assert c[("final_control_element", "u0")] == control
    assert {c[("actuation_sum", "u0")], c[("actuation_sum", "u1")]} == {
        ("final_control_element", "y0"), ("disturbance_observer", "disturbance_estimate")}
    assert c[("servo", "actuation")] == ("actuation_sum", "sum")
    assert c[("servo", "applied_generalized_force")] == ("load_torque", "y0")
    assert c[("pd_controller", "estimated_state")] == ("servo", "state")
    assert c[("pd_controller", "desired_state")] == ("desired_trajectory", "y0")
    alone = _connections(servo_pd_observer_loop(0.05, 20.0, 1.0, 40.0,
                                                  with_observer=False).diagram)
    assert alone[("servo", "actuation")] == ("final_control_element", "y0")
    assert not any(dst == "disturbance_observer" for dst, _ in alone)


def _step_load_runs(t_final, **kw):
    """The servo with and without the observer, same move and load: final errors and logs."""
    runs = {}
    for with_observer in (True, False):
        scheme = servo_pd_observer_loop(with_observer=with_observer, **kw)
        runs[with_observer] = simulate_scheme(scheme, t_final, settings=BRIEF)
    return runs[True], runs[False]


def test_siso_step_load_rejected_with_observer_and_not_without():
    move = rest_to_rest_trajectory(0.0, 1.0, 0.05, 0.3, 1.5)
    w, wo = _step_load_runs(1.5, inertia=0.05, omega_n=20.0, zeta=1.0, omega_r=40.0,
                            load_torque=1.0, load_time=0.75, desired_trajectory=move)
    error_w = w["desired_state"][:, 0] - w["state"][:, 0]
    error_wo = wo["desired_state"][:, 0] - wo["state"][:, 0]
    assert abs(error_w[-1]) < 1e-6
    # Without observer the P-D stiffness M̂·ωn² = 20 N·m/rad holds the 1 N·m load at 0.05 rad.
    assert error_wo[-1] == pytest.approx(0.05, rel=1e-4)
    assert w["disturbance_estimate"][-1, 0] == pytest.approx(1.0, rel=1e-6)
    after = w.time("state") >= 0.75
    assert np.abs(error_w[after]).max() < 0.3 * np.abs(error_wo[after]).max()
    # Exact model, no load yet: the observer does not change the tracking response (eq. 3).
    before = ~after
    assert np.abs(w["state"][before, 0] - wo["state"][before, 0]).max() < 1e-6
    assert np.abs(error_w[before]).max() > 1e-3  # the move is tracked, not trivial


def test_siso_tracking_differs_with_observer_when_inertia_is_mismatched():
    move = rest_to_rest_trajectory(0.0, 1.0, 0.05, 0.3, 1.3)
    w, wo = _step_load_runs(1.3, inertia=0.1, omega_n=20.0, zeta=1.0, omega_r=40.0,
                            inertia_estimate=0.05, desired_trajectory=move)
    assert np.abs(w["state"][:, 0] - wo["state"][:, 0]).max() > 1e-3
    assert abs(w["desired_state"][-1, 0] - w["state"][-1, 0]) < 1e-6


def test_siso_diagram_linearization_has_the_roots_of_pc():
    inertia, inertia_estimate, damping, stiffness = 0.08, 0.05, 0.3, 4.0
    omega_n, zeta, omega_r = 20.0, 0.8, 30.0
    scheme = servo_pd_observer_loop(inertia, omega_n, zeta, omega_r, inertia_estimate,
                                      damping=damping, stiffness=stiffness)
    context = scheme.create_context()
    linear = Linearize(scheme.diagram, context)
    eig = np.linalg.eigvals(linear.A())
    # The PidController's (unused, ki = 0) integral state adds one eigenvalue at 0.
    assert np.sum(np.abs(eig) < 1e-9) == 1
    eig = np.sort_complex(eig[np.abs(eig) >= 1e-9])
    c = ds.mismatch_coefficients(inertia, inertia_estimate, omega_n, damping, stiffness)
    roots = np.sort_complex(ds.characteristic_roots(zeta, omega_r / omega_n, c.delta, c.beta,
                                                    c.gamma, omega_n=omega_n))
    np.testing.assert_allclose(eig, roots, rtol=1e-8)


def test_siso_load_response_matches_regulation_transfer_function():
    inertia, inertia_estimate, damping = 0.075, 0.05, 0.2
    omega_n, zeta, omega_r, load, t_load = 15.0, 1.0, 30.0, 0.5, 0.2
    scheme = servo_pd_observer_loop(inertia, omega_n, zeta, omega_r, inertia_estimate,
                                      damping=damping, load_torque=load, load_time=t_load)
    logs = simulate_scheme(scheme, 1.2, settings=ACCURATE)
    c = ds.mismatch_coefficients(inertia, inertia_estimate, omega_n, damping)
    fr = tf.regulation_tf(omega_n, zeta, omega_r, c.delta, c.beta, c.gamma)
    t, q = logs.time("state"), logs["state"][:, 0]
    after = t >= t_load
    _, q_pred = signal.step(fr, T=t[after] - t_load)
    q_pred *= -load / inertia_estimate  # u_p = −τ_L/M̂
    np.testing.assert_allclose(q[after], q_pred, atol=1e-8 * 1e3 * np.abs(q_pred).max())
    assert np.abs(q[~after]).max() == 0.0
    assert np.abs(q_pred).max() > 1e-3


# ----------------------------------------------------------------------------------------------
# Discrete P-D bank and discrete observer bank (eqs. 14-17)
# ----------------------------------------------------------------------------------------------

KP, KD, KR, MHAT, TS = np.array([100.0, 400.0]), np.array([20.0, 40.0]), np.array([1000.0, 143.0]), \
    np.array([0.5, 0.2]), 1e-3


def test_discrete_blocks_equal_the_hand_recursion_of_eqs_14_17():
    pd = DiscretePDBank(2, KP, KD, TS)
    observer = DiscreteDisturbanceObserver(MHAT, KR, TS, num_joints=2)
    pd_context, obs_context = pd.CreateDefaultContext(), observer.CreateDefaultContext()
    pd_sim, obs_sim = Simulator(pd, pd_context), Simulator(observer, obs_context)
    rng = np.random.default_rng(3)
    v, a_held = np.zeros(2), np.zeros(2)
    for k in range(6):
        x, xd, qdd_d = rng.normal(size=4), rng.normal(size=4), rng.normal(size=2)
        pd.get_input_port_estimated_state().FixValue(pd_context, x)
        pd.get_input_port_desired_state().FixValue(pd_context, xd)
        pd.get_input_port_desired_acceleration().FixValue(pd_context, qdd_d)
        # The observer sees what the P-D bank holds before its own update at t_k.
        observer.get_input_port_commanded_acceleration().FixValue(obs_context, a_held)
        observer.get_input_port_estimated_state().FixValue(obs_context, x)
        pd_sim.AdvanceTo((k + 0.5) * TS)  # processes the sample at t_k = k·Ts
        obs_sim.AdvanceTo((k + 0.5) * TS)
        # Hand recursion (eqs. 15-17): v_k = v_{k-1} + Ts·a_{k-1}, r_k = v_k − q̇_k.
        a = KP * (xd[:2] - x[:2]) + KD * (xd[2:] - x[2:]) + qdd_d
        v = v + TS * a_held
        r = v - x[2:]
        np.testing.assert_allclose(pd.get_output_port_commanded_acceleration().Eval(pd_context),
                                   a, rtol=1e-12)
        np.testing.assert_allclose(observer.get_output_port_observer_velocity().Eval(obs_context),
                                   v, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(observer.get_output_port_residual().Eval(obs_context), r,
                                   rtol=1e-12)
        np.testing.assert_allclose(
            observer.get_output_port_disturbance_estimate().Eval(obs_context), MHAT * KR * r,
            rtol=1e-12)
        a_held = a


def test_pd_bank_updates_once_per_period_and_holds_between_samples():
    pd = DiscretePDBank(2, KP, KD, TS)
    context = pd.CreateDefaultContext()
    simulator = Simulator(pd, context)
    assert pd.GetUniquePeriodicDiscreteUpdateAttribute().period_sec() == TS
    pd.get_input_port_estimated_state().FixValue(context, np.zeros(4))
    pd.get_input_port_desired_state().FixValue(context, [0.01, 0.02, 0.0, 0.0])
    pd.get_input_port_desired_acceleration().FixValue(context, [0.0, 0.0])
    simulator.AdvanceTo(0.5 * TS)  # sample at t = 0
    held = pd.get_output_port_commanded_acceleration().Eval(context).copy()
    np.testing.assert_allclose(held, KP * np.array([0.01, 0.02]), rtol=1e-12)
    # A new measurement between samples does not reach the held acceleration ...
    pd.get_input_port_estimated_state().FixValue(context, [0.0, 0.0, 1.0, 1.0])
    simulator.AdvanceTo(0.9 * TS)
    np.testing.assert_array_equal(pd.get_output_port_commanded_acceleration().Eval(context), held)
    # ... the next sample does.
    simulator.AdvanceTo(1.5 * TS)
    np.testing.assert_allclose(pd.get_output_port_commanded_acceleration().Eval(context),
                               held - KD, rtol=1e-12)
    assert not pd.HasDirectFeedthrough(pd.get_input_port_estimated_state().get_index(),
                                       pd.get_output_port_commanded_acceleration().get_index())
    assert pd.with_period(2e-3).period == 2e-3


def test_pd_bank_validates_parameters():
    with pytest.raises(ValueError, match="period"):
        DiscretePDBank(2, KP, KD, 0.0)
    with pytest.raises(ValueError, match="kp"):
        DiscretePDBank(2, [1.0, 2.0, 3.0], KD, TS)
    with pytest.raises(ValueError, match="kd"):
        DiscretePDBank(2, KP, [1.0, -1.0], TS)
    with pytest.raises(ValueError, match="n must"):
        DiscretePDBank(0, KP, KD, TS)


def _sampled_servo_final_error(with_observer, load_torque=1.0):
    """Discrete P-D (+ observer) at 1 ms on the continuous servo, regulation at 0 under a load."""
    scheme = servo_pd_observer_loop(0.05, 20.0, 1.0, 200.0, 0.04, with_observer=with_observer,
                                    load_torque=load_torque, sample_period=1e-3, log_period=1e-2)
    return simulate_scheme(scheme, 1.5)["state"][-1, 0]


def test_sampled_observer_rejects_load_on_servo_and_pd_alone_does_not():
    assert abs(_sampled_servo_final_error(True)) < 1e-6
    # P-D alone: −τ_L/(M̂ Kp) = −1/(0.04·400) rad.
    assert _sampled_servo_final_error(False) == pytest.approx(-1.0 / (0.04 * 400.0), rel=1e-3)


# ----------------------------------------------------------------------------------------------
# Linear analysis of the sampled loop (from the systems themselves)
# ----------------------------------------------------------------------------------------------


def test_block_linearizations_are_the_recursions_of_eqs_14_17():
    # Drake's linearizations of the blocks equal the recursions written out by hand.
    I, Z = np.eye(2), np.zeros((2, 2))
    pd = DiscretePDBank(2, KP, KD, TS)
    ctx = pd.CreateDefaultContext()
    for i in range(3):
        pd.get_input_port(i).FixValue(ctx, np.zeros(pd.get_input_port(i).size()))
    lin = FirstOrderTaylorApproximation(pd, ctx, pd.get_input_port_estimated_state().get_index(),
                                        pd.get_output_port_commanded_acceleration().get_index())
    np.testing.assert_array_equal(lin.A(), Z)
    np.testing.assert_allclose(lin.B(), np.hstack([-np.diag(KP), -np.diag(KD)]), rtol=1e-14)
    np.testing.assert_array_equal(lin.C(), I)
    observer = DiscreteDisturbanceObserver(MHAT, KR, TS, num_joints=2)
    ctx = observer.CreateDefaultContext()
    for i in range(2):
        observer.get_input_port(i).FixValue(ctx, np.zeros(observer.get_input_port(i).size()))
    out = observer.get_output_port_disturbance_estimate().get_index()
    by_a = FirstOrderTaylorApproximation(
        observer, ctx, observer.get_input_port_commanded_acceleration().get_index(), out)
    by_x = FirstOrderTaylorApproximation(
        observer, ctx, observer.get_input_port_estimated_state().get_index(), out)
    # z = [v; r]: v+ = v + Ts·a, r+ = v + Ts·a − q̇; τ̃ = M̂Kr·r (no feedthrough).
    np.testing.assert_array_equal(by_a.A(), np.block([[I, Z], [I, Z]]))
    np.testing.assert_allclose(by_a.B(), np.vstack([TS * I, TS * I]), rtol=1e-14)
    np.testing.assert_allclose(by_x.B(), np.block([[Z, Z], [Z, -I]]), rtol=1e-14)
    np.testing.assert_allclose(by_x.C(), np.hstack([Z, np.diag(MHAT * KR)]), rtol=1e-14)
    np.testing.assert_array_equal(by_x.D(), np.zeros((2, 4)))


def _servo_loop(omega_r, period):
    scheme = servo_pd_observer_loop(0.05, 20.0, 1.0, omega_r, sample_period=period)
    return sl.lifted_loop_matrix(scheme, [0.0])


def test_observer_limit_of_the_sampled_servo_is_kr_ts_2():
    kr = 700.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ObserverStabilityWarning)
        limit = sl.max_stable_period(lambda t: sl.spectral_radius(_servo_loop(kr, t)))
    assert limit == pytest.approx(2.0 / kr, rel=2e-3)


def test_lifted_loop_rejects_a_continuous_controller():
    # The continuous Fig. 3 servo: its observer has continuous state, its P-D feeds through.
    with pytest.raises(ValueError, match="continuous state"):
        sl.lifted_loop_matrix(fig3_servo_pd_observer(), [0.0])


def test_dob_block_schemes_are_in_the_catalog_and_wired_as_figs_7_8():
    names = {"dob_fig3_siso_pd_observer", "dob_fig3_siso_pd_alone",
             "dob_fig3_siso_pd_observer_discrete",
             "dob_fig7_puma_pd_observer", "dob_fig8_puma_pd_gravity"}
    assert names <= set(SCHEMES.ids())
    assert {SCHEMES.get(n).document for n in names} == {"003"}
    gravity = SCHEMES.get("dob_fig8_puma_pd_gravity").build()
    assert isinstance(gravity, Scheme)
    c = _connections(gravity.diagram)
    # τ̂_d = g(q_d): the nominal model fed the desired state, added at the actuation sum.
    assert c[("gravity_feedforward", "estimated_state")] == ("rectangle_trajectory",
                                                             "desired_state")
    assert c[("pd_controller_bank", "desired_acceleration")] == ("rectangle_trajectory",
                                                                 "desired_acceleration")
    assert c[("final_control_element", "u0")] == ("pd_controller_bank", "commanded_acceleration")
    assert c[("actuation_sum", "u0")] == ("final_control_element", "y0")
    assert c[("actuation_sum", "u1")] == ("gravity_feedforward", "generalized_force")
    assert c[("puma560", "actuation")] == ("actuation_sum", "sum")
    assert c[("pd_controller_bank", "estimated_state")] == ("puma560", "state")
    assert not any(dst == "disturbance_observer_bank" for dst, _ in c)
    assert gravity.models  # the feed-forward's model plant is kept alive
    c = _connections(SCHEMES.get("dob_fig7_puma_pd_observer").build().diagram)
    # Fig. 7: a → final control element M̂ and → the observers' numerical integrators;
    # M̂a + M̂Kr·r → robot; the measured state back to both banks.
    assert c[("disturbance_observer_bank", "commanded_acceleration")] == (
        "pd_controller_bank", "commanded_acceleration")
    assert c[("disturbance_observer_bank", "estimated_state")] == ("puma560", "state")
    assert c[("actuation_sum", "u0")] == ("final_control_element", "y0")
    assert c[("actuation_sum", "u1")] == ("disturbance_observer_bank", "disturbance_estimate")
    assert c[("puma560", "actuation")] == ("actuation_sum", "sum")
    assert not any(dst == "gravity_feedforward" for dst, _ in c)
    c = _connections(SCHEMES.get("dob_fig3_siso_pd_observer_discrete").build().diagram)
    assert c[("disturbance_observer", "commanded_acceleration")] == (
        "pd_controller", "commanded_acceleration")
    assert c[("actuation_sum", "u1")] == ("disturbance_observer", "disturbance_estimate")
