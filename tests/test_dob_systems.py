"""Disturbance-observer systems: servo plant, continuous observer, SISO diagram, discrete bank."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Linearize, VectorLogSink
from scipy import signal

from drake_robctl.analysis import dob_sensitivity as ds
from drake_robctl.controllers.decentralized_dob import DecentralizedDOBController
from drake_robctl.observers import (DisturbanceObserver, build_siso_dob_diagram,
                                    run_siso_step_load, simulate_siso_dob)
from drake_robctl.plants.servo import make_servo_plant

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


def test_siso_step_load_rejected_with_observer_and_not_without():
    r = run_siso_step_load(inertia=0.05, omega_n=20.0, zeta=1.0, omega_r=40.0, load_torque=1.0,
                           load_time=1.0, t_final=2.5)
    assert r["steady_state_error_with_observer"] < 1e-6
    # Without observer the P-D stiffness M̂·ωn² = 20 N·m/rad holds the 1 N·m load at 0.05 rad.
    assert r["steady_state_error_without_observer"] == pytest.approx(0.05, rel=1e-4)
    assert r["predicted_steady_state_error_without_observer"] == pytest.approx(0.05)
    assert r["disturbance_estimate_final"] == pytest.approx(1.0, rel=1e-6)
    assert r["peak_error_after_load_with_observer"] < 0.3 * r["peak_error_after_load_without_observer"]
    # Exact model, no load yet: the observer does not change the tracking response.
    assert r["tracking_difference_max"] < 1e-6
    assert np.abs(r["error_with_observer"][r["t"] < 1.0]).max() > 1e-3  # the move is tracked, not trivial


def test_siso_tracking_differs_with_observer_when_inertia_is_mismatched():
    r = run_siso_step_load(inertia=0.1, inertia_estimate=0.05, load_torque=0.0, t_final=1.5)
    assert r["tracking_difference_max"] > 1e-3
    assert r["steady_state_error_with_observer"] < 1e-6


def test_siso_diagram_linearization_has_the_roots_of_pc():
    inertia, inertia_estimate, damping, stiffness = 0.08, 0.05, 0.3, 4.0
    omega_n, zeta, omega_r = 20.0, 0.8, 30.0
    system = build_siso_dob_diagram(inertia, omega_n, zeta, omega_r, inertia_estimate,
                                    damping=damping, stiffness=stiffness)
    context = system.diagram.CreateDefaultContext()
    linear = Linearize(system.diagram, context)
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
    system = build_siso_dob_diagram(inertia, omega_n, zeta, omega_r, inertia_estimate,
                                    damping=damping, load_torque=load, load_time=t_load)
    logs = simulate_siso_dob(system, 1.2)
    c = ds.mismatch_coefficients(inertia, inertia_estimate, omega_n, damping)
    fr = ds.regulation_tf(omega_n, zeta, omega_r, c.delta, c.beta, c.gamma)
    after = logs["t"] >= t_load
    _, q_pred = signal.step(fr, T=logs["t"][after] - t_load)
    q_pred *= -load / inertia_estimate  # u_p = −τ_L/M̂
    np.testing.assert_allclose(logs["q"][after], q_pred, atol=1e-8 * 1e3 * np.abs(q_pred).max())
    assert np.abs(logs["q"][~after]).max() == 0.0
    assert np.abs(q_pred).max() > 1e-3


# ----------------------------------------------------------------------------------------------
# Discrete decentralized bank (eqs. 14-17)
# ----------------------------------------------------------------------------------------------

KP, KD, KR, MHAT, TS = np.array([100.0, 400.0]), np.array([20.0, 40.0]), np.array([1000.0, 143.0]), \
    np.array([0.5, 0.2]), 1e-3


def _controller_with_simulator(**kwargs):
    controller = DecentralizedDOBController(2, KP, KD, KR, MHAT, TS, **kwargs)
    context = controller.CreateDefaultContext()
    return controller, context, Simulator(controller, context)


def test_discrete_update_equals_hand_recursion_of_eqs_14_17():
    controller, context, simulator = _controller_with_simulator(torque_estimate=True)
    rng = np.random.default_rng(3)
    v = np.zeros(2)
    for k in range(6):
        x, xd = rng.normal(size=4), rng.normal(size=4)
        qdd_d, tau_hat = rng.normal(size=2), rng.normal(size=2)
        controller.get_input_port_estimated_state().FixValue(context, x)
        controller.get_input_port_desired_state().FixValue(context, xd)
        controller.get_input_port_desired_acceleration().FixValue(context, qdd_d)
        controller.get_input_port_torque_feedforward().FixValue(context, tau_hat)
        simulator.AdvanceTo((k + 0.5) * TS)  # processes the sample at t_k = k·Ts
        # Hand recursion.
        a = KP * (xd[:2] - x[:2]) + KD * (xd[2:] - x[2:]) + qdd_d
        r = v - x[2:]
        tau = MHAT * (a + KR * r) + tau_hat
        v = v + TS * a
        np.testing.assert_allclose(controller.get_output_port_actuation().Eval(context), tau,
                                   rtol=1e-12)
        np.testing.assert_allclose(controller.get_output_port_observer_velocity().Eval(context),
                                   v, rtol=1e-12)
        np.testing.assert_allclose(controller.get_output_port_disturbance_estimate().Eval(context),
                                   MHAT * KR * r, rtol=1e-12)


def test_discrete_controller_updates_once_per_period_and_holds_between_samples():
    controller, context, simulator = _controller_with_simulator()
    assert controller.GetUniquePeriodicDiscreteUpdateAttribute().period_sec() == TS
    x = np.array([0.0, 0.0, 0.0, 0.0])
    controller.get_input_port_estimated_state().FixValue(context, x)
    controller.get_input_port_desired_state().FixValue(context, [0.01, 0.02, 0.0, 0.0])
    controller.get_input_port_desired_acceleration().FixValue(context, [0.0, 0.0])
    a = KP * np.array([0.01, 0.02])
    simulator.AdvanceTo(0.5 * TS)  # sample at t = 0
    v_after_one = controller.get_output_port_observer_velocity().Eval(context).copy()
    np.testing.assert_allclose(v_after_one, TS * a, rtol=1e-12)
    tau_held = controller.get_output_port_actuation().Eval(context).copy()
    # A new measurement between samples does not reach the held torque ...
    controller.get_input_port_estimated_state().FixValue(context, [0.0, 0.0, 1.0, 1.0])
    simulator.AdvanceTo(0.9 * TS)
    np.testing.assert_array_equal(controller.get_output_port_actuation().Eval(context), tau_held)
    # ... and two more periods give exactly two more updates (samples at Ts and 2·Ts).
    controller.get_input_port_estimated_state().FixValue(context, x)
    simulator.AdvanceTo(2.5 * TS)
    np.testing.assert_allclose(controller.get_output_port_observer_velocity().Eval(context),
                               3 * TS * a, rtol=1e-12)
    assert not controller.HasDirectFeedthrough(
        controller.get_input_port_estimated_state().get_index(),
        controller.get_output_port_actuation().get_index())


def test_discrete_controller_with_zero_observer_gain_is_pd_plus_feedforward():
    controller = DecentralizedDOBController(2, KP, KD, 0.0, MHAT, TS, torque_estimate=True)
    assert not controller.has_observer
    context = controller.CreateDefaultContext()
    controller.set_observer_velocity(context, [5.0, -5.0])  # must not matter
    x, xd = np.array([0.1, -0.1, 0.3, 0.2]), np.array([0.2, 0.0, 0.0, 0.1])
    controller.get_input_port_estimated_state().FixValue(context, x)
    controller.get_input_port_desired_state().FixValue(context, xd)
    controller.get_input_port_desired_acceleration().FixValue(context, [1.0, 2.0])
    controller.get_input_port_torque_feedforward().FixValue(context, [3.0, 4.0])
    update = controller.EvalUniquePeriodicDiscreteUpdate(context)
    a = KP * (xd[:2] - x[:2]) + KD * (xd[2:] - x[2:]) + np.array([1.0, 2.0])
    np.testing.assert_allclose(update.get_vector(1).get_value(), MHAT * a + [3.0, 4.0], rtol=1e-12)
    np.testing.assert_array_equal(update.get_vector(2).get_value(), [0.0, 0.0])


def test_discrete_controller_validates_parameters():
    with pytest.raises(ValueError, match="period"):
        DecentralizedDOBController(2, KP, KD, KR, MHAT, 0.0)
    with pytest.raises(ValueError, match="kp"):
        DecentralizedDOBController(2, [1.0, 2.0, 3.0], KD, KR, MHAT, TS)
    with pytest.raises(ValueError, match="omega_r"):
        DecentralizedDOBController(2, KP, KD, -1.0, MHAT, TS)
    with pytest.raises(ValueError, match="inertia_estimate"):
        DecentralizedDOBController(2, KP, KD, KR, [0.5, 0.0], TS)
    with pytest.raises(RuntimeError, match="torque_feedforward"):
        DecentralizedDOBController(2, KP, KD, KR, MHAT, TS).get_input_port_torque_feedforward()


def _sampled_servo_error(omega_r, load_torque, period=1e-3, inertia=0.05, inertia_estimate=0.04):
    """Discrete bank (n = 1) on the continuous servo plant, regulation at 0 under a step load."""
    builder = DiagramBuilder()
    plant = builder.AddSystem(make_servo_plant(inertia))
    omega_n = 20.0
    controller = builder.AddSystem(DecentralizedDOBController(
        1, omega_n ** 2, 2 * omega_n, omega_r, inertia_estimate, period))
    builder.Connect(plant.get_state_output_port(), controller.get_input_port_estimated_state())
    builder.Connect(builder.AddSystem(ConstantVectorSource([0.0, 0.0])).get_output_port(),
                    controller.get_input_port_desired_state())
    builder.Connect(builder.AddSystem(ConstantVectorSource([0.0])).get_output_port(),
                    controller.get_input_port_desired_acceleration())
    builder.Connect(controller.get_output_port_actuation(), plant.get_actuation_input_port())
    builder.Connect(builder.AddSystem(ConstantVectorSource([-load_torque])).get_output_port(),
                    plant.get_applied_generalized_force_input_port())
    logger = builder.AddSystem(VectorLogSink(2, 1e-2))
    builder.Connect(plant.get_state_output_port(), logger.get_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(1.5)
    return logger.FindLog(simulator.get_context()).data()[0]


def test_sampled_observer_rejects_load_on_servo_and_pd_alone_does_not():
    q_dob = _sampled_servo_error(omega_r=200.0, load_torque=1.0)
    q_pd = _sampled_servo_error(omega_r=0.0, load_torque=1.0)
    assert abs(q_dob[-1]) < 1e-6
    # P-D alone: −τ_L/(M̂ Kp) = −1/(0.04·400) rad.
    assert q_pd[-1] == pytest.approx(-1.0 / (0.04 * 400.0), rel=1e-3)
