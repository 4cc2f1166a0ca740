"""Joint-space controllers (document 001, ch. 2-4): laws against closed forms, and the physics.

Two robots: a two-link arm in a vertical plane built here (its M, C, g in closed form make the
law checks independent of Drake's dynamics, and show the controllers are generic), and the
Puma 560 of ``drake_robctl.plants.puma560`` (nominal and uncertain).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    MultibodyForces,
    PrismaticJoint,
    RevoluteJoint,
    RotationalInertia,
    SpatialInertia,
)
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_robctl.controllers import (
    InverseDynamicsController,
    PDGravityController,
    SlidingModeController,
    suggest_rho,
    uncertainty_eta,
)
from drake_robctl.planners import jtraj
from drake_robctl.plants import puma560

G0 = 9.81
L1, LC = 0.4, 0.2          # link length, COM distance (both links)
DAMPING = 0.3              # joint viscous friction [N·m·s/rad]


# ---------------------------------------------------------------------- two-link arm
def make_two_link_arm(masses=(1.0, 2.0), damping=DAMPING, time_step=0.0, finalize=True):
    """Two revolute joints about +y, links along body x, gravity along -z."""
    plant = MultibodyPlant(time_step)
    parent = plant.world_frame()
    for i, m in enumerate(masses):
        body = plant.AddRigidBody(f"link{i + 1}", SpatialInertia.MakeFromCentralInertia(
            m, [LC, 0.0, 0.0], RotationalInertia(1e-3, m * L1**2 / 12, m * L1**2 / 12)))
        joint = plant.AddJoint(RevoluteJoint(f"joint{i + 1}", parent, body.body_frame(),
                                             [0.0, 1.0, 0.0], damping))
        plant.AddJointActuator(f"motor{i + 1}", joint)
        parent = plant.AddFrame(FixedOffsetFrame(f"tip{i + 1}", body.body_frame(),
                                                 RigidTransform([L1, 0.0, 0.0])))
    if finalize:
        plant.Finalize()
    return plant


def arm_dynamics(q, v, masses=(1.0, 2.0), damping=DAMPING):
    """Closed-form M(q), C(q, v) v, g(q) (torque that holds the arm), D v of the two-link arm.

    A rotation q about +y maps the link axis x to (cos q, 0, -sin q): positive q lowers it.
    """
    m1, m2 = masses
    I1, I2 = m1 * L1**2 / 12, m2 * L1**2 / 12
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    M = np.array([
        [m1 * LC**2 + I1 + m2 * (L1**2 + LC**2 + 2 * L1 * LC * c2) + I2, m2 * (LC**2 + L1 * LC * c2) + I2],
        [m2 * (LC**2 + L1 * LC * c2) + I2, m2 * LC**2 + I2]])
    h = m2 * L1 * LC * s2
    Cv = np.array([-h * (2 * v[0] * v[1] + v[1] ** 2), h * v[0] ** 2])
    # U = g0 (m1 z1 + m2 z2), z1 = -LC sin q1, z2 = -L1 sin q1 - LC sin(q1 + q2); g = dU/dq.
    g = -G0 * np.array([m1 * LC * np.cos(q[0]) + m2 * (L1 * np.cos(q[0]) + LC * np.cos(q[0] + q[1])),
                        m2 * LC * np.cos(q[0] + q[1])])
    return M, Cv, g, damping * np.asarray(v, dtype=float)


def fixed_context(controller, x, xd, a_d=None):
    context = controller.CreateDefaultContext()
    controller.get_input_port_estimated_state().FixValue(context, x)
    controller.get_input_port_desired_state().FixValue(context, xd)
    if a_d is not None:
        controller.get_input_port_desired_acceleration().FixValue(context, a_d)
    return context


def quintic(q0, qf, T):
    """Quintic q0 → qf in T with zero boundary velocity and acceleration, as a PiecewisePolynomial."""
    q0, qf = np.asarray(q0, float), np.asarray(qf, float)
    times = np.linspace(0.0, T, 6)
    s = times / T
    samples = [(q0 + (qf - q0) * (10 * si**3 - 15 * si**4 + 6 * si**5)).reshape(-1, 1) for si in s]
    return PiecewisePolynomial.LagrangeInterpolatingPolynomial(list(times), samples)


def closed_loop(plant_factory, controller_factory, x0, *, q_goal=None, traj=None, t_final,
                accuracy=1e-8, log_period=None):
    """plant ↔ controller; desired from a constant q_goal or a PiecewisePolynomial traj."""
    builder = DiagramBuilder()
    plant = builder.AddSystem(plant_factory())
    controller = builder.AddSystem(controller_factory())
    builder.Connect(plant.get_state_output_port(), controller.get_input_port_estimated_state())
    builder.Connect(controller.get_output_port_actuation(), plant.get_actuation_input_port())
    if traj is None:
        traj = PiecewisePolynomial(np.asarray(q_goal, float).reshape(-1, 1))
    desired = builder.AddSystem(TrajectorySource(traj, output_derivative_order=1))
    builder.Connect(desired.get_output_port(), controller.get_input_port_desired_state())
    if controller.HasInputPort("desired_acceleration"):
        acc = builder.AddSystem(TrajectorySource(traj.MakeDerivative(2)))
        builder.Connect(acc.get_output_port(), controller.get_input_port_desired_acceleration())
    state_log = LogVectorOutput(plant.get_state_output_port(), builder, publish_period=log_period or 0.0)
    u_log = LogVectorOutput(controller.get_output_port_actuation(), builder, publish_period=log_period or 0.0)
    extra = {}
    if isinstance(controller, SlidingModeController):
        extra["z"] = LogVectorOutput(controller.get_output_port_sliding_variable(), builder,
                                     publish_period=log_period or 0.0)
        extra["V"] = LogVectorOutput(controller.get_output_port_lyapunov_value(), builder,
                                     publish_period=log_period or 0.0)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.get_mutable_integrator().set_target_accuracy(accuracy)
    context = simulator.get_mutable_context()
    plant.SetPositionsAndVelocities(plant.GetMyMutableContextFromRoot(context), x0)
    simulator.AdvanceTo(t_final)
    logs = {"x": state_log.FindLog(context), "u": u_log.FindLog(context)}
    logs.update({k: v.FindLog(context) for k, v in extra.items()})
    out = {k: (log.sample_times().copy(), log.data().copy()) for k, log in logs.items()}
    out["traj"] = traj
    out["plant"] = plant
    out["controller"] = controller
    return out


X_TEST = np.array([0.3, -0.7, 0.8, -1.1])
XD_TEST = np.array([0.5, -0.2, 0.1, 0.4])
AD_TEST = np.array([1.5, -2.0])


# ---------------------------------------------------------------------- structure
@pytest.mark.parametrize("period", [None, 0.01])
def test_ports_and_sizes(period):
    arm = make_two_link_arm()
    pd = PDGravityController(arm, 10.0, 2.0, period=period)
    idc = InverseDynamicsController(arm, 10.0, 2.0, period=period)
    smc = SlidingModeController(arm, 10.0, 2.0, rho=1.0, period=period)
    for c in (pd, idc, smc):
        assert c.get_input_port_estimated_state().get_name() == "estimated_state"
        assert c.get_input_port_estimated_state().size() == 4
        assert c.get_input_port_desired_state().get_name() == "desired_state"
        assert c.get_input_port_desired_state().size() == 4
        assert c.get_output_port_actuation().get_name() == "actuation"
        assert c.get_output_port_actuation().size() == 2
        assert c.num_discrete_state_groups() == (0 if period is None else 1)
        assert c.num_continuous_states() == 0
        feedthrough = c.HasDirectFeedthrough(c.get_input_port_estimated_state().get_index(),
                                             c.get_output_port_actuation().get_index())
        assert feedthrough == (period is None)
    assert pd.num_input_ports() == 2
    with pytest.raises(RuntimeError, match="desired_acceleration"):
        pd.get_input_port_desired_acceleration()
    for c in (idc, smc):
        assert c.get_input_port_desired_acceleration().get_name() == "desired_acceleration"
        assert c.get_input_port_desired_acceleration().size() == 2
    assert smc.get_output_port_sliding_variable().size() == 2
    assert smc.get_output_port_lyapunov_value().size() == 1


# ---------------------------------------------------------------------- laws vs closed forms
def test_arm_closed_form_dynamics_matches_drake():
    """Sanity of the independent reference: closed-form M, Cv, g, Dv agree with Drake's arm."""
    arm = make_two_link_arm()
    ctx = arm.CreateDefaultContext()
    arm.SetPositionsAndVelocities(ctx, X_TEST)
    M, Cv, g, Dv = arm_dynamics(X_TEST[:2], X_TEST[2:])
    forces = MultibodyForces(arm)
    arm.CalcForceElementsContribution(ctx, forces)
    np.testing.assert_allclose(arm.CalcMassMatrix(ctx), M, atol=1e-12)
    np.testing.assert_allclose(arm.CalcBiasTerm(ctx), Cv, atol=1e-12)
    np.testing.assert_allclose(-arm.CalcGravityGeneralizedForces(ctx), g, atol=1e-12)
    np.testing.assert_allclose(-forces.generalized_forces(), Dv, atol=1e-12)


@pytest.mark.parametrize("gamma", [1.0, 0.9, 0.0])
def test_pd_gravity_output_is_gravity_plus_pd_law(gamma):
    arm = make_two_link_arm()
    kp = np.array([[30.0, 5.0], [5.0, 20.0]])
    kd = np.array([4.0, 3.0])
    c = PDGravityController(arm, kp, kd, gravity_compensation=gamma)
    _, _, g, _ = arm_dynamics(X_TEST[:2], X_TEST[2:])
    expected = gamma * g + kp @ (XD_TEST[:2] - X_TEST[:2]) - np.diag(kd) @ X_TEST[2:]
    u = c.get_output_port_actuation().Eval(fixed_context(c, X_TEST, XD_TEST))
    np.testing.assert_allclose(u, expected, rtol=1e-12, atol=1e-12)


def test_inverse_dynamics_output_is_computed_torque_law():
    arm = make_two_link_arm()
    kp, kd = np.array([400.0, 300.0]), np.array([[40.0, 2.0], [2.0, 30.0]])
    c = InverseDynamicsController(arm, kp, kd)
    M, Cv, g, Dv = arm_dynamics(X_TEST[:2], X_TEST[2:])
    y = AD_TEST + kd @ (XD_TEST[2:] - X_TEST[2:]) + np.diag(kp) @ (XD_TEST[:2] - X_TEST[:2])
    expected = M @ y + Cv + Dv + g
    u = c.get_output_port_actuation().Eval(fixed_context(c, X_TEST, XD_TEST, AD_TEST))
    np.testing.assert_allclose(u, expected, rtol=1e-11, atol=1e-11)


def _sliding_mode_reference(kp, kd, P, rho, eps, x, xd, a_d, masses=(1.0, 2.0)):
    n = len(a_d)
    H = np.block([[np.zeros((n, n)), np.eye(n)], [-kp, -kd]])
    Q = scipy.linalg.solve_continuous_lyapunov(H.T, -P)   # Hᵀ Q + Q H = -P
    xi = xd - x
    z = Q[n:, :] @ xi
    nz = np.linalg.norm(z)
    w = rho * z / nz if nz >= eps else rho * z / eps
    y = a_d + kd @ xi[n:] + kp @ xi[:n] + w
    M, Cv, g, Dv = arm_dynamics(x[:n], x[n:], masses)
    return M @ y + Cv + Dv + g, z, xi @ Q @ xi, Q


@pytest.mark.parametrize("eps", [0.0, 1e-3, 50.0])   # pure switching, outside and inside the layer
def test_sliding_mode_output_is_inverse_dynamics_plus_robust_term(eps):
    arm = make_two_link_arm()
    kp, kd = np.diag([100.0, 80.0]), np.diag([20.0, 18.0])
    P = np.diag([1.0, 2.0, 3.0, 4.0])
    rho = 7.0
    c = SlidingModeController(arm, kp, kd, rho=rho, P=P, boundary_layer=eps)
    u_ref, z_ref, V_ref, Q_ref = _sliding_mode_reference(kp, kd, P, rho, eps, X_TEST, XD_TEST, AD_TEST)
    if eps == 50.0:
        assert np.linalg.norm(z_ref) < eps   # the case really is inside the layer
    elif eps > 0:
        assert np.linalg.norm(z_ref) > eps
    ctx = fixed_context(c, X_TEST, XD_TEST, AD_TEST)
    np.testing.assert_allclose(c.Q, Q_ref, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(c.get_output_port_actuation().Eval(ctx), u_ref, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(c.get_output_port_sliding_variable().Eval(ctx), z_ref, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(c.get_output_port_lyapunov_value().Eval(ctx), [V_ref], rtol=1e-10)


def test_sliding_mode_pure_switching_is_zero_on_the_sliding_surface():
    """ε = 0 and ξ = 0 (so z = 0 exactly): w = 0 and the law is plain inverse dynamics."""
    arm = make_two_link_arm()
    smc = SlidingModeController(arm, 100.0, 20.0, rho=5.0, boundary_layer=0.0)
    idc = InverseDynamicsController(arm, 100.0, 20.0)
    u_smc = smc.get_output_port_actuation().Eval(fixed_context(smc, X_TEST, X_TEST, AD_TEST))
    u_id = idc.get_output_port_actuation().Eval(fixed_context(idc, X_TEST, X_TEST, AD_TEST))
    np.testing.assert_allclose(u_smc, u_id, rtol=1e-13, atol=1e-13)
    # Just off the surface the full robust term ρ z/‖z‖ switches on.
    np.testing.assert_array_equal(smc.robust_term(np.zeros(2)), np.zeros(2))
    np.testing.assert_allclose(np.linalg.norm(smc.robust_term([1e-12, -1e-12])), 5.0, rtol=1e-12)


def test_actuation_mapped_through_inverse_actuation_matrix():
    """Actuators declared in reverse joint order: B is a permutation, τ = B u."""
    plant = MultibodyPlant(0.0)
    parent = plant.world_frame()
    joints = []
    for i, m in enumerate((1.0, 2.0)):
        body = plant.AddRigidBody(f"link{i + 1}", SpatialInertia.MakeFromCentralInertia(
            m, [LC, 0.0, 0.0], RotationalInertia(1e-3, m * L1**2 / 12, m * L1**2 / 12)))
        joints.append(plant.AddJoint(RevoluteJoint(f"joint{i + 1}", parent, body.body_frame(),
                                                   [0.0, 1.0, 0.0], DAMPING)))
        parent = plant.AddFrame(FixedOffsetFrame(f"tip{i + 1}", body.body_frame(),
                                                 RigidTransform([L1, 0.0, 0.0])))
    plant.AddJointActuator("motor2", joints[1])
    plant.AddJointActuator("motor1", joints[0])
    plant.Finalize()
    B = plant.MakeActuationMatrix()
    assert not np.array_equal(B, np.eye(2))
    c = PDGravityController(plant, 30.0, 4.0)
    _, _, g, _ = arm_dynamics(X_TEST[:2], X_TEST[2:])
    tau = g + 30.0 * (XD_TEST[:2] - X_TEST[:2]) - 4.0 * X_TEST[2:]
    u = c.get_output_port_actuation().Eval(fixed_context(c, X_TEST, XD_TEST))
    np.testing.assert_allclose(B @ u, tau, atol=1e-12)


def test_one_controller_serves_several_contexts():
    """The model context lives in a cache entry of each context, not on the system."""
    arm = make_two_link_arm()
    c = InverseDynamicsController(arm, 100.0, 20.0)
    x2 = X_TEST + np.array([0.4, 0.1, -0.3, 0.2])
    ctx1 = fixed_context(c, X_TEST, XD_TEST, AD_TEST)
    ctx2 = fixed_context(c, x2, XD_TEST, AD_TEST)
    u1 = c.get_output_port_actuation().Eval(ctx1).copy()
    u2 = c.get_output_port_actuation().Eval(ctx2).copy()
    assert np.linalg.norm(u1 - u2) > 1e-3
    np.testing.assert_array_equal(c.get_output_port_actuation().Eval(ctx1), u1)   # not clobbered
    clone = ctx1.Clone()
    c.get_input_port_estimated_state().FixValue(clone, x2)
    np.testing.assert_allclose(c.get_output_port_actuation().Eval(clone), u2, rtol=1e-14)
    np.testing.assert_array_equal(c.get_output_port_actuation().Eval(ctx1), u1)


# ---------------------------------------------------------------------- sampled (zero-order hold)
@pytest.mark.parametrize("cls", [PDGravityController, InverseDynamicsController, SlidingModeController])
def test_law_is_evaluated_once_per_integrator_derivative_evaluation(cls):
    """One Python law evaluation per derivative evaluation (the actuation output's cache), and
    the per-context model storage leaks nothing between contexts: a clone taken at t = 0 and
    simulated after the original reaches exactly the original's final state."""
    kwargs = {"rho": 3.0, "boundary_layer": 0.1} if cls is SlidingModeController else {}
    builder = DiagramBuilder()
    plant = builder.AddSystem(make_two_link_arm())
    controller = builder.AddSystem(cls(make_two_link_arm(), 50.0, 10.0, **kwargs))
    builder.Connect(plant.get_state_output_port(), controller.get_input_port_estimated_state())
    builder.Connect(controller.get_output_port_actuation(), plant.get_actuation_input_port())
    desired = builder.AddSystem(TrajectorySource(PiecewisePolynomial(np.array([[0.5], [-0.4]])),
                                                 output_derivative_order=1))
    builder.Connect(desired.get_output_port(), controller.get_input_port_desired_state())
    if controller.HasInputPort("desired_acceleration"):
        zero = builder.AddSystem(TrajectorySource(PiecewisePolynomial(np.zeros((2, 1)))))
        builder.Connect(zero.get_output_port(), controller.get_input_port_desired_acceleration())
    diagram = builder.Build()
    calls = []
    law = controller._calc_generalized_force
    controller._calc_generalized_force = lambda context, ws: calls.append(1) or law(context, ws)

    simulator = Simulator(diagram)
    simulator.get_mutable_integrator().set_target_accuracy(1e-6)
    context = simulator.get_mutable_context()
    plant.SetPositionsAndVelocities(plant.GetMyMutableContextFromRoot(context), [0.1, -0.2, 0.0, 0.0])
    clone = context.Clone()
    simulator.AdvanceTo(0.3)
    evaluations = simulator.get_integrator().get_num_derivative_evaluations()
    assert evaluations > 50
    assert len(calls) == evaluations
    x_final = plant.GetPositionsAndVelocities(plant.GetMyContextFromRoot(context))
    assert np.abs(x_final[:2] - [0.1, -0.2]).max() > 0.05           # it really moved

    other = Simulator(diagram, clone)
    other.get_mutable_integrator().set_target_accuracy(1e-6)
    other.AdvanceTo(0.3)
    np.testing.assert_array_equal(plant.GetPositionsAndVelocities(plant.GetMyContextFromRoot(clone)),
                                  x_final)


@pytest.mark.parametrize("cls", [PDGravityController, InverseDynamicsController, SlidingModeController])
def test_sampled_controller_holds_actuation_between_samples(cls):
    arm = make_two_link_arm()
    Ts = 0.01
    kwargs = {"rho": 3.0, "boundary_layer": 0.1} if cls is SlidingModeController else {}
    c = cls(arm, 50.0, 10.0, period=Ts, **kwargs)
    continuous = cls(arm, 50.0, 10.0, **kwargs)
    assert c.period == Ts and continuous.period is None
    use_acc = c.HasInputPort("desired_acceleration")
    a_d = AD_TEST if use_acc else None
    simulator = Simulator(c)
    ctx = simulator.get_mutable_context()
    for port, value in ((c.get_input_port_estimated_state(), X_TEST),
                        (c.get_input_port_desired_state(), XD_TEST)):
        port.FixValue(ctx, value)
    if use_acc:
        c.get_input_port_desired_acceleration().FixValue(ctx, a_d)
    law = lambda x: continuous.get_output_port_actuation().Eval(fixed_context(continuous, x, XD_TEST, a_d))
    u0, x1 = law(X_TEST), X_TEST + np.array([0.2, -0.3, 0.5, 0.1])
    u1 = law(x1)
    assert np.linalg.norm(u1 - u0) > 1e-2
    simulator.AdvanceTo(0.3 * Ts)                      # the sample at t = 0 has been taken
    np.testing.assert_allclose(c.get_output_port_actuation().Eval(ctx), u0, rtol=1e-12)
    c.get_input_port_estimated_state().FixValue(ctx, x1)
    simulator.AdvanceTo(0.95 * Ts)                     # input changed, output held
    np.testing.assert_allclose(c.get_output_port_actuation().Eval(ctx), u0, rtol=1e-12)
    simulator.AdvanceTo(1.05 * Ts)                     # after the next sample
    np.testing.assert_allclose(c.get_output_port_actuation().Eval(ctx), u1, rtol=1e-12)


# ---------------------------------------------------------------------- physics on the arm
def test_inverse_dynamics_error_follows_linear_second_order_dynamics_on_exact_model():
    """Exact model: q̃̈ + Kd q̃̇ + Kp q̃ = 0, so q̃(t) = (e0 + (ė0 + ω e0) t) e^(-ω t) for Kd = 2ω."""
    omega = 20.0
    q0, qf, T = np.array([0.0, 0.1]), np.array([0.8, -0.6]), 1.0
    traj = quintic(q0, qf, T)
    e0 = np.array([0.05, -0.03])                       # initial error q̃(0) = q_d(0) - q(0)
    run = closed_loop(make_two_link_arm, lambda: InverseDynamicsController(
        make_two_link_arm(), omega**2, 2 * omega), np.concatenate([q0 - e0, [0.0, 0.0]]),
        traj=traj, t_final=0.6, log_period=0.01)
    t, x = run["x"]
    q_d = np.array([traj.value(ti).ravel() for ti in t])
    err = q_d - x[:2].T
    predicted = (e0[None, :] + omega * e0[None, :] * t[:, None]) * np.exp(-omega * t)[:, None]
    np.testing.assert_allclose(err, predicted, atol=2e-6)


def test_pd_gravity_arm_regulates_to_goal():
    q_goal = np.array([0.6, -0.9])
    run = closed_loop(make_two_link_arm, lambda: PDGravityController(make_two_link_arm(), 100.0, 4.0),
                      np.zeros(4), q_goal=q_goal, t_final=6.0)
    _, x = run["x"]
    np.testing.assert_allclose(x[:2, -1], q_goal, atol=1e-4)


# ---------------------------------------------------------------------- Puma 560

make_puma = puma560.make_puma560_plant
make_uncertain_puma = puma560.make_uncertain_puma560_plant
Q_INIT = np.array([0.0, 0.1, 0.0, 0.0, 0.1, 0.0])        # report, ch. 3
Q_FINAL = np.array([0.2, 0.3, 0.1, 0.4, 0.25, 0.35])
T_MOVE = 2.0
KP_ID, KD_ID = 400.0, 20.0                                # report, ch. 3


def puma_gravity_torque(plant, q):
    """Torque that holds the robot at q: g(q) = -τ_g(q)."""
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q)
    return -plant.CalcGravityGeneralizedForces(ctx)


def puma_move():
    traj = jtraj(Q_INIT, Q_FINAL, np.linspace(0.0, T_MOVE, 101))
    return traj, traj.to_piecewise_polynomial()


def tracking_error(run):
    t, x = run["x"]
    pp = run["traj"]
    q_d = np.array([pp.value(min(max(ti, pp.start_time()), pp.end_time())).ravel() for ti in t]).T
    return t, q_d - x[:6]          # (6, N)


def test_puma_pd_gravity_output_matches_model_gravity_and_pd_law():
    model = make_puma()
    x = np.r_[Q_FINAL, 0.3, -0.2, 0.1, 0.5, -0.4, 0.2]
    xd = np.r_[Q_INIT, np.ones(6)]                        # v_d is ignored by the law
    kp, kd = np.diag(np.arange(1.0, 7.0) * 50), np.diag(np.arange(1.0, 7.0) * 5)
    c = PDGravityController(model, kp, kd, gravity_compensation=0.9)
    expected = 0.9 * puma_gravity_torque(model, Q_FINAL) + kp @ (Q_INIT - Q_FINAL) - kd @ x[6:]
    np.testing.assert_allclose(c.get_output_port_actuation().Eval(fixed_context(c, x, xd)), expected,
                               rtol=1e-12, atol=1e-10)


def test_puma_inverse_dynamics_output_matches_M_y_plus_C_v_plus_D_v_plus_g():
    """n̂ assembled from CalcMassMatrix, CalcBiasTerm, gravity and the joints' damping."""
    model = make_puma()
    x = np.r_[Q_FINAL, 0.3, -0.2, 0.1, 0.5, -0.4, 0.2]
    xd = np.r_[Q_INIT, -0.1, 0.2, 0.0, 0.3, 0.1, -0.2]
    a_d = np.array([1.0, -2.0, 0.5, 3.0, -1.0, 2.0])
    c = InverseDynamicsController(model, KP_ID, KD_ID)
    ctx = model.CreateDefaultContext()
    model.SetPositionsAndVelocities(ctx, x)
    D = np.array([model.get_joint(j).default_damping() for j in model.GetJointIndices()
                  if model.get_joint(j).num_velocities() == 1])
    assert D.shape == (6,) and np.all(D > 0)              # viscous friction B G² is in the model
    y = a_d + KD_ID * (xd[6:] - x[6:]) + KP_ID * (xd[:6] - x[:6])
    expected = (model.CalcMassMatrix(ctx) @ y + model.CalcBiasTerm(ctx) + D * x[6:]
                - model.CalcGravityGeneralizedForces(ctx))
    np.testing.assert_allclose(c.get_output_port_actuation().Eval(fixed_context(c, x, xd, a_d)),
                               expected, rtol=1e-11, atol=1e-9)


def test_pd_gravity_zero_steady_state_error():
    """Exact gravity compensation, constant q_d: q → q_d (report ch. 2, Kp = 100 I, Kd = 40 I)."""
    run = closed_loop(make_puma, lambda: PDGravityController(make_puma(), 100.0, 40.0),
                      np.r_[Q_INIT, np.zeros(6)], q_goal=Q_FINAL, t_final=6.0, log_period=0.01)
    _, x = run["x"]
    assert np.abs(Q_FINAL - x[:6, -1]).max() < 1e-4
    assert np.abs(x[6:, -1]).max() < 1e-4


def test_pd_gravity_partial_compensation_steady_state_is_fixed_point():
    """90 % compensation: at rest Kp q̃ = 0.1 g(q_d - q̃), solved independently with fsolve."""
    kp = 100.0
    run = closed_loop(make_puma, lambda: PDGravityController(make_puma(), kp, 40.0, gravity_compensation=0.9),
                      np.r_[Q_INIT, np.zeros(6)], q_goal=Q_FINAL, t_final=6.0, log_period=0.01)
    _, x = run["x"]
    err = Q_FINAL - x[:6, -1]
    robot = make_puma()
    fixed_point = scipy.optimize.fsolve(
        lambda e: kp * e - 0.1 * puma_gravity_torque(robot, Q_FINAL - e), np.zeros(6), xtol=1e-13)
    assert np.linalg.norm(fixed_point) > 1e-2              # a real steady-state error (joint 2)
    assert np.linalg.norm(err - fixed_point) < 0.01 * np.linalg.norm(fixed_point)


def test_pd_gravity_lyapunov_function_never_increases():
    """V = ½ q̇ᵀM q̇ + ½ q̃ᵀKp q̃ has V̇ = -q̇ᵀ(D + Kd) q̇ ≤ 0 along the regulation run."""
    kp = 100.0
    run = closed_loop(make_puma, lambda: PDGravityController(make_puma(), kp, 40.0),
                      np.r_[Q_INIT, np.zeros(6)], q_goal=Q_FINAL, t_final=3.0, accuracy=1e-9,
                      log_period=1e-3)
    _, x = run["x"]
    robot, V = make_puma(), []
    ctx = robot.CreateDefaultContext()
    for xk in x.T:
        robot.SetPositionsAndVelocities(ctx, xk)
        e = Q_FINAL - xk[:6]
        V.append(0.5 * xk[6:] @ robot.CalcMassMatrix(ctx) @ xk[6:] + 0.5 * kp * e @ e)
    V = np.array(V)
    assert V[-1] < 1e-3 * V[0]
    assert np.diff(V).max() < 1e-6 * V[0]


def test_inverse_dynamics_tracks_jtraj_on_nominal_model():
    traj, pp = puma_move()
    run = closed_loop(make_puma, lambda: InverseDynamicsController(make_puma(), KP_ID, KD_ID),
                      np.r_[Q_INIT, np.zeros(6)], traj=pp, t_final=T_MOVE + 0.5, accuracy=1e-7,
                      log_period=0.005)
    _, err = tracking_error(run)
    assert np.abs(err).max() < 1e-3
    # JointTrajectorySource carries the same desired signals as the TrajectorySource used here.
    src = traj.to_source()
    ctx = src.CreateDefaultContext()
    ctx.SetTime(0.7)
    np.testing.assert_allclose(src.GetOutputPort("desired_state").Eval(ctx)[:6], pp.value(0.7).ravel())


def test_inverse_dynamics_uncertain_link2_leaves_residual_error_on_joints_1_to_3():
    """Report ch. 3: link 2 +20 % mass, +30 % inertia leaves an error (coupling: joints 1 and 3 too)."""
    _, pp = puma_move()
    run = closed_loop(make_uncertain_puma, lambda: InverseDynamicsController(make_puma(), KP_ID, KD_ID),
                      np.r_[Q_INIT, np.zeros(6)], traj=pp, t_final=T_MOVE + 1.0, accuracy=1e-7,
                      log_period=0.005)
    _, err = tracking_error(run)
    final = np.abs(err[:, -1])
    assert final[1] > 5e-4                                # joint 2: the gravity mismatch / Kp
    assert final[0] > 1e-5 and final[2] > 1e-4


def test_uncertainty_eta_is_the_acceleration_error_of_inverse_dynamics():
    """u = M̂ y + n̂ applied to the uncertain robot gives q̈ = y + η."""
    model, robot = make_puma(), make_uncertain_puma()
    q, v, y = Q_FINAL, np.array([0.3, -0.2, 0.1, 0.5, -0.4, 0.2]), np.array([1.0, -2.0, 0.5, 3.0, -1.0, 2.0])
    idc = InverseDynamicsController(model, 1.0, 1.0)
    x = np.r_[q, v]
    u = idc.get_output_port_actuation().Eval(fixed_context(idc, x, x, y))   # ξ = 0: y = q̈_d
    ctx = robot.CreateDefaultContext()
    robot.SetPositionsAndVelocities(ctx, x)
    robot.get_actuation_input_port().FixValue(ctx, u)
    vdot = robot.EvalTimeDerivatives(ctx).CopyToVector()[6:]
    eta = uncertainty_eta(model, robot, q, v, y)
    assert np.linalg.norm(eta) > 1e-2
    np.testing.assert_allclose(vdot, y + eta, rtol=1e-9, atol=1e-9)


def test_suggest_rho_bounds_eta_along_the_trajectory():
    traj, _ = puma_move()
    model, robot = make_puma(), make_uncertain_puma()
    rho = suggest_rho(model, robot, traj.q, traj.qd, traj.qdd, kp=KP_ID, kd=KD_ID, margin=1.0)
    # With the worst-case robust term |w| = ρ added to y, ‖η‖ ≤ ρ at every sample.
    worst = 0.0
    for k in range(0, traj.num_samples, 10):
        for sign in (1.0, -1.0):
            eta0 = uncertainty_eta(model, robot, traj.q[k], traj.qd[k], traj.qdd[k])
            w = sign * rho * eta0 / np.linalg.norm(eta0)
            worst = max(worst, np.linalg.norm(uncertainty_eta(model, robot, traj.q[k], traj.qd[k],
                                                              traj.qdd[k] + w)))
    assert 0.0 < worst <= rho
    assert suggest_rho(model, robot, traj.q, traj.qd, traj.qdd, kp=KP_ID, kd=KD_ID) == pytest.approx(1.2 * rho)


def test_suggest_rho_rejects_a_model_too_far_from_the_robot():
    heavy = make_puma(perturbation=puma560.PumaPerturbation(
        links={2: puma560.LinkPerturbation(mass_scale=5.0, inertia_scale=5.0)}))
    with pytest.raises(ValueError, match="model_plant is too far"):
        suggest_rho(heavy, make_puma(), [Q_INIT], [np.zeros(6)], [np.zeros(6)], kp=KP_ID, kd=KD_ID)


def test_sliding_mode_reduces_tracking_error_on_uncertain_model():
    """Report ch. 4: sampled (1 ms) pure switching on the uncertain Puma vs inverse dynamics."""
    traj, pp = puma_move()
    rho = suggest_rho(make_puma(), make_uncertain_puma(), traj.q, traj.qd, traj.qdd, kp=KP_ID, kd=KD_ID)
    common = dict(traj=pp, t_final=T_MOVE + 1.0, accuracy=1e-7, log_period=0.005)
    x0 = np.r_[Q_INIT, np.zeros(6)]
    idc = closed_loop(make_uncertain_puma, lambda: InverseDynamicsController(
        make_puma(), KP_ID, KD_ID, period=1e-3), x0, **common)
    smc = closed_loop(make_uncertain_puma, lambda: SlidingModeController(
        make_puma(), KP_ID, KD_ID, rho=rho, P=1.0, boundary_layer=0.0, period=1e-3), x0, **common)
    t, e_id = tracking_error(idc)
    _, e_smc = tracking_error(smc)
    late = t >= T_MOVE
    id_err, smc_err = np.abs(e_id[:3, late]).max(), np.abs(e_smc[:3, late]).max()
    assert smc_err < 0.75 * id_err


def test_sliding_mode_boundary_layer_smooths_chattering_torque():
    """Without boundary layer the sampled torque chatters; a boundary layer removes it."""
    traj, pp = puma_move()
    rho = suggest_rho(make_puma(), make_uncertain_puma(), traj.q, traj.qd, traj.qdd, kp=KP_ID, kd=KD_ID)
    variation = {}
    for eps in (0.0, 1e-5):
        run = closed_loop(make_uncertain_puma, lambda: SlidingModeController(
            make_puma(), KP_ID, KD_ID, rho=rho, P=1.0, boundary_layer=eps, period=1e-3),
            np.r_[Q_INIT, np.zeros(6)], traj=pp, t_final=T_MOVE + 0.5, accuracy=1e-7, log_period=1e-3)
        t, u = run["u"]
        hold = t > T_MOVE + 0.1                           # desired point held: no feed-forward change
        variation[eps] = np.abs(np.diff(u[:3, hold], axis=1)).sum(axis=1).max()
    assert variation[0.0] > 10.0 * variation[1e-5]


def test_sliding_mode_lyapunov_decreases_outside_boundary_layer():
    """V = ξᵀQξ: V̇ = -ξᵀPξ + 2zᵀ(η - w) < 0 for ‖z‖ ≥ ε when ρ ≥ ‖η‖ (ρ from suggest_rho)."""
    traj, pp = puma_move()
    e_v = 0.5                                             # initial velocity error q̃̇(0)
    rho = suggest_rho(make_puma(), make_uncertain_puma(), traj.q[::2], traj.qd[::2], traj.qdd[::2],
                      kp=KP_ID, kd=KD_ID, position_error=0.01, velocity_error=e_v,
                      num_error_samples=10)
    eps = 1e-3
    run = closed_loop(make_uncertain_puma, lambda: SlidingModeController(
        make_puma(), KP_ID, KD_ID, rho=rho, P=10.0, boundary_layer=eps),
        np.r_[Q_INIT, -e_v * np.ones(6)], traj=pp, t_final=1.0, accuracy=1e-8, log_period=2e-3)
    z_norm = np.linalg.norm(run["z"][1], axis=0)
    V = run["V"][1][0]
    outside = (z_norm[:-1] >= eps) & (z_norm[1:] >= eps)
    assert outside.sum() >= 20                            # the run starts well outside the layer
    assert np.diff(V)[outside].max() < 0.0
    assert V[np.argmin(outside)] < 1e-2 * V[0]            # V dropped 100× before entering the layer


# ---------------------------------------------------------------------- parameter validation
def _unactuated_plant():
    plant = MultibodyPlant(0.0)
    body = plant.AddRigidBody("slider", SpatialInertia.SolidBoxWithMass(1.0, 0.1, 0.1, 0.1))
    plant.AddJoint(PrismaticJoint("x", plant.world_frame(), body.body_frame(), [1.0, 0.0, 0.0]))
    plant.Finalize()
    return plant


@pytest.mark.parametrize("factory, name", [
    (lambda arm: PDGravityController(arm, [1.0, 2.0, 3.0], 1.0), "kp"),
    (lambda arm: PDGravityController(arm, -1.0, 1.0), "kp"),
    (lambda arm: PDGravityController(arm, [[1.0, 2.0], [0.0, 1.0]], 1.0), "kp"),
    (lambda arm: PDGravityController(arm, 1.0, 0.0), "kd"),
    (lambda arm: PDGravityController(arm, 1.0, 1.0, gravity_compensation=2.5), "gravity_compensation"),
    (lambda arm: PDGravityController(arm, 1.0, 1.0, period=0.0), "period"),
    (lambda arm: InverseDynamicsController(arm, 1.0, [1.0, np.nan]), "kd"),
    (lambda arm: InverseDynamicsController(arm, 1.0, 1.0, period=-1e-3), "period"),
    (lambda arm: SlidingModeController(arm, 1.0, 1.0, rho=0.0), "rho"),
    (lambda arm: SlidingModeController(arm, 1.0, 1.0, rho=1.0, P=np.eye(2)), "P"),
    (lambda arm: SlidingModeController(arm, 1.0, 1.0, rho=1.0, P=-1.0), "P"),
    (lambda arm: SlidingModeController(arm, 1.0, 1.0, rho=1.0, boundary_layer=-0.1), "boundary_layer"),
    (lambda arm: PDGravityController(make_two_link_arm(finalize=False), 1.0, 1.0), "model_plant"),
    (lambda arm: InverseDynamicsController(_unactuated_plant(), 1.0, 1.0), "model_plant"),
    (lambda arm: SlidingModeController("not a plant", 1.0, 1.0, rho=1.0), "model_plant"),
])
def test_bad_parameters_raise_value_error_naming_them(factory, name):
    with pytest.raises(ValueError, match=name):
        factory(make_two_link_arm())
