"""Workspace control (document 001, ch. 5): the two workspace laws against closed forms, the
one base class and its first-sample rule, regulation of a pose, the damped inverse near a
singularity, the report's IK-at-a-lower-rate scheme, the chapter-5 block schemes' wiring,
and the chapter-5 experiments.  (The orientation error itself: tests/test_rotations.py.)"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource, ConstantVectorSource

import puma_reference as ref
from drake_robctl.controllers import (InverseDynamicsController, InverseKinematicsError, LinearJointInterpolator,
                                      ModelBasedController, PDGravityController, SampledInverseKinematics,
                                      SingularityDampingWarning, WorkspaceInverseDynamicsController,
                                      WorkspacePDGravityController, damped_least_squares_inverse)
from drake_robctl.experiments.runner import run_experiment
from drake_robctl.kinematics import puma560 as kin
from drake_robctl.planners import CartesianTrajectory
from drake_robctl.plants.puma560 import make_puma560_plant
from drake_robctl.robot_data.puma560 import PUMA560_LINKS
from drake_robctl.rotations import orientation_error
from drake_robctl.schemes import simulate_scheme
from drake_robctl.schemes.joint_via_ik import joint_via_ik_controller_blocks, joint_via_ik_loop
from drake_robctl.schemes.workspace import (workspace_inverse_dynamics_loop,
                                            workspace_pd_gravity_loop, chapter5_pose_trajectory)
from drake_robctl.simulation import simulate

Q0 = np.array([0.0, np.pi / 4, -np.pi, 0.0, np.pi / 4, 0.0])
TOOL = np.eye(4)
TOOL[:3, 3] = [0.02, -0.01, 0.1]
TOOL[:3, :3] = RotationMatrix.MakeZRotation(0.3).matrix()
# ---------------------------------------------------------------------- helpers
def fixed_context(controller, x, X_d, V_d=None, A_d=None):
    ctx = controller.CreateDefaultContext()
    controller.get_input_port_estimated_state().FixValue(ctx, x)
    controller.get_input_port_desired_pose().FixValue(ctx, RigidTransform(X_d))
    if V_d is not None:
        controller.get_input_port_desired_spatial_velocity().FixValue(ctx, V_d)
    if A_d is not None:
        controller.get_input_port_desired_spatial_acceleration().FixValue(ctx, A_d)
    return ctx


def pose_error_numpy(q, X_d):
    T = kin.fkine(q, TOOL)
    return np.concatenate([X_d[:3, 3] - T[:3, 3], orientation_error(X_d[:3, :3], T[:3, :3])])


KP = np.diag([3000.0, 2500.0, 2000.0, 120.0, 100.0, 80.0])
KD = np.diag([400.0, 350.0, 300.0, 10.0, 9.0, 8.0])


def random_case(seed):
    rng = np.random.default_rng(seed)
    q = Q0 + rng.uniform(-0.3, 0.3, 6)
    v = rng.uniform(-1.0, 1.0, 6)
    X_d = kin.fkine(Q0 + rng.uniform(-0.2, 0.2, 6), TOOL)
    return q, v, X_d, rng.normal(size=6), rng.normal(size=6)


# ---------------------------------------------------------------------- closed-form laws
@pytest.mark.parametrize("feedforward", [False, True])
def test_workspace_pd_gravity_output_matches_closed_form(feedforward):
    c = WorkspacePDGravityController(make_puma560_plant(), KP, KD, tool=TOOL,
                                     velocity_feedforward=feedforward)
    for seed in range(3):
        q, v, X_d, V_d, _ = random_case(seed)
        ctx = fixed_context(c, np.concatenate([q, v]), X_d, V_d if feedforward else None)
        J = kin.jacob0(q, TOOL)
        e = pose_error_numpy(q, X_d)
        damping = (V_d - J @ v) if feedforward else -(J @ v)
        expected = J.T @ (KP @ e + KD @ damping) + ref.gravity_load(PUMA560_LINKS, q)
        np.testing.assert_allclose(c.get_output_port_actuation().Eval(ctx), expected, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(c.get_output_port_pose_error().Eval(ctx), e, atol=1e-12)


def test_workspace_inverse_dynamics_output_matches_closed_form():
    kp, kd = np.diag([400.0, 300.0, 350.0, 200.0, 250.0, 300.0]), np.diag([40.0, 35.0, 37.0, 28.0, 31.0, 34.0])
    c = WorkspaceInverseDynamicsController(make_puma560_plant(), kp, kd, tool=TOOL)
    for seed in range(3):
        q, v, X_d, V_d, A_d = random_case(seed)
        ctx = fixed_context(c, np.concatenate([q, v]), X_d, V_d, A_d)
        J = kin.jacob0(q, TOOL)
        y = A_d + kd @ (V_d - J @ v) + kp @ pose_error_numpy(q, X_d) - kin.jacob_dot(q, v, TOOL)
        qdd = np.linalg.solve(J, y)
        expected = ref.rne(PUMA560_LINKS, q, v, qdd)       # M q̈ + C q̇ + g + Jm G² q̈ + B G² q̇
        np.testing.assert_allclose(c.get_output_port_actuation().Eval(ctx), expected, rtol=1e-8, atol=1e-8)
        assert c.get_output_port_singularity_damping().Eval(ctx)[0] == 0.0
        smin = np.linalg.svd(J, compute_uv=False)[-1]
        assert c.get_output_port_min_singular_value().Eval(ctx)[0] == pytest.approx(smin, rel=1e-9)


def test_sampled_workspace_law_equals_continuous_law():
    q, v, X_d, V_d, A_d = random_case(7)
    x = np.concatenate([q, v])
    for cls, kwargs in ((WorkspacePDGravityController, {}), (WorkspaceInverseDynamicsController, {})):
        cont = cls(make_puma560_plant(), KP, KD, tool=TOOL, **kwargs)
        samp = cls(make_puma560_plant(), KP, KD, tool=TOOL, period=2e-3, **kwargs)
        extra = (V_d, A_d) if cls is WorkspaceInverseDynamicsController else (None, None)
        u = cont.get_output_port_actuation().Eval(fixed_context(cont, x, X_d, *extra))
        ctx = fixed_context(samp, x, X_d, *extra)
        np.testing.assert_array_equal(samp.get_output_port_actuation().Eval(ctx), np.zeros(6))
        updated = samp.EvalUniquePeriodicDiscreteUpdate(ctx)
        np.testing.assert_allclose(updated.get_vector(0).CopyToVector(), u, rtol=1e-12, atol=1e-12)
        assert samp.period == 2e-3


def test_every_model_based_law_holds_its_value_at_the_initial_state_from_the_first_sample():
    """One base class, one rule: a sampled law (joint space or workspace) outputs its law's value
    from the simulator's initialization on, before its first periodic sample is processed."""
    q, v, X_d, V_d, A_d = random_case(3)
    x = np.concatenate([q, v])
    x_d = np.concatenate([q + 0.1, v])
    cases = (
        (WorkspacePDGravityController, lambda c: fixed_context(c, x, X_d)),
        (WorkspaceInverseDynamicsController, lambda c: fixed_context(c, x, X_d, V_d, A_d)),
        (PDGravityController, None),
        (InverseDynamicsController, None),
    )
    for cls, fix in cases:
        def make(period):
            c = cls(make_puma560_plant(), 100.0, 20.0, period=period)
            if fix is not None:
                return c, fix(c)
            ctx = c.CreateDefaultContext()
            c.get_input_port_estimated_state().FixValue(ctx, x)
            c.get_input_port_desired_state().FixValue(ctx, x_d)
            if c.HasInputPort("desired_acceleration"):
                c.get_input_port_desired_acceleration().FixValue(ctx, np.ones(6))
            return c, ctx
        continuous, cctx = make(None)
        sampled, sctx = make(1e-3)
        assert isinstance(sampled, ModelBasedController)
        u = continuous.get_output_port_actuation().Eval(cctx)
        assert np.linalg.norm(u) > 1.0
        np.testing.assert_array_equal(sampled.get_output_port_actuation().Eval(sctx), np.zeros(6))
        Simulator(sampled, sctx).Initialize()             # t = 0, no periodic sample yet
        assert sctx.get_time() == 0.0
        np.testing.assert_allclose(sampled.get_output_port_actuation().Eval(sctx), u, rtol=1e-12)


# ---------------------------------------------------------------------- regulation
def regulate(controller, x0, X_d, duration=3.0):
    builder = DiagramBuilder()
    plant = builder.AddSystem(make_puma560_plant())
    c = builder.AddSystem(controller)
    pose = builder.AddSystem(ConstantValueSource(AbstractValue.Make(RigidTransform(X_d))))
    builder.Connect(pose.get_output_port(), c.get_input_port_desired_pose())
    if isinstance(controller, WorkspaceInverseDynamicsController):
        zero = builder.AddSystem(ConstantVectorSource(np.zeros(6)))
        builder.Connect(zero.get_output_port(), c.get_input_port_desired_spatial_velocity())
        builder.Connect(zero.get_output_port(), c.get_input_port_desired_spatial_acceleration())
    builder.Connect(plant.get_state_output_port(), c.get_input_port_estimated_state())
    builder.Connect(c.get_output_port_actuation(), plant.get_actuation_input_port())
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    plant.SetPositionsAndVelocities(plant.GetMyMutableContextFromRoot(ctx), x0)
    simulate(diagram, duration, context=ctx)
    return plant.GetPositions(plant.GetMyContextFromRoot(ctx))


@pytest.mark.parametrize("kind", ["pd_gravity", "inverse_dynamics"])
def test_workspace_controller_reaches_constant_pose_from_offset_start(kind):
    X_d = kin.fkine(Q0 + np.array([0.15, -0.1, 0.12, 0.3, -0.25, 0.4]), TOOL)
    model = make_puma560_plant()
    if kind == "pd_gravity":
        c = WorkspacePDGravityController(model, KP, KD, tool=TOOL)
    else:
        c = WorkspaceInverseDynamicsController(model, 400.0, 40.0, tool=TOOL, period=1e-3)
    x0 = np.concatenate([Q0, np.zeros(6)])
    assert np.linalg.norm(pose_error_numpy(Q0, X_d)[:3]) > 0.05
    q = regulate(c, x0, X_d)
    e = pose_error_numpy(q, X_d)
    assert np.linalg.norm(e[:3]) < 1e-3
    assert np.linalg.norm(e[3:]) < 1e-3


# ---------------------------------------------------------------------- singularities
def test_damped_inverse_is_reported_near_the_wrist_singularity():
    c = WorkspaceInverseDynamicsController(make_puma560_plant(), 100.0, 20.0, tool=TOOL)
    q = Q0.copy()
    q[4] = 0.004                                  # q5 ≈ 0: axes 4 and 6 nearly aligned
    J = kin.jacob0(q, TOOL)
    smin = np.linalg.svd(J, compute_uv=False)[-1]
    assert smin < c.singular_value_threshold
    X_d = kin.fkine(q + 0.01, TOOL)
    v = np.full(6, 0.1)
    ctx = fixed_context(c, np.concatenate([q, v]), X_d, np.zeros(6), np.zeros(6))
    with pytest.warns(SingularityDampingWarning, match="σ_min"):
        u = c.get_output_port_actuation().Eval(ctx)
    lam2 = c.get_output_port_singularity_damping().Eval(ctx)[0]
    expected_lam2 = (1 - (smin / c.singular_value_threshold) ** 2) * c.max_damping ** 2
    assert lam2 == pytest.approx(expected_lam2, rel=1e-9) and lam2 > 0
    assert c.get_output_port_min_singular_value().Eval(ctx)[0] == pytest.approx(smin, rel=1e-9)
    # the law uses J^T (J J^T + λ² I)^-1
    y = 20.0 * (-(J @ v)) + 100.0 * pose_error_numpy(q, X_d) - kin.jacob_dot(q, v, TOOL)
    qdd = J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(6), y)
    np.testing.assert_allclose(u, ref.rne(PUMA560_LINKS, q, v, qdd), rtol=1e-8, atol=1e-8)
    # warned once per controller: a second damped evaluation is silent (but still reported)
    ctx2 = fixed_context(c, np.concatenate([q, 2 * v]), X_d, np.zeros(6), np.zeros(6))
    with warnings.catch_warnings():
        warnings.simplefilter("error", SingularityDampingWarning)
        c.get_output_port_actuation().Eval(ctx2)
    assert c.get_output_port_singularity_damping().Eval(ctx2)[0] > 0


def test_damped_least_squares_inverse_bounds_the_gain():
    J = np.diag([1.0, 0.5, 1e-9])
    J_inv, smin, lam2 = damped_least_squares_inverse(J, 0.04, 0.04)
    assert smin == pytest.approx(1e-9) and lam2 == pytest.approx(0.04**2, rel=1e-6)
    assert np.linalg.norm(J_inv, 2) <= 1 / (2 * 0.04) + 1e-9
    J_inv, _, lam2 = damped_least_squares_inverse(np.diag([1.0, 0.5, 0.2]))
    assert lam2 == 0.0
    np.testing.assert_allclose(J_inv, np.diag([1.0, 2.0, 5.0]))


def test_workspace_controllers_validate_parameters():
    model = make_puma560_plant()
    with pytest.raises(ValueError, match="kp"):
        WorkspacePDGravityController(model, -np.ones(6), 1.0)
    with pytest.raises(ValueError, match="kd"):
        WorkspacePDGravityController(model, 1.0, np.ones(5))
    with pytest.raises(ValueError, match="period"):
        WorkspaceInverseDynamicsController(model, 1.0, 1.0, period=0.0)
    with pytest.raises(ValueError, match="singular_value_threshold"):
        WorkspaceInverseDynamicsController(model, 1.0, 1.0, singular_value_threshold=-1)
    with pytest.raises(ValueError, match="frame"):
        WorkspacePDGravityController(model, 1.0, 1.0, frame=make_puma560_plant().world_frame())
    with pytest.raises(ValueError, match="tool"):
        WorkspacePDGravityController(model, 1.0, 1.0, tool=np.eye(3))
    c = WorkspacePDGravityController(model, 1.0, 1.0)
    with pytest.raises(RuntimeError, match="desired_spatial_velocity"):
        c.get_input_port_desired_spatial_velocity()


# ---------------------------------------------------------------------- IK at a lower rate
def test_linear_interpolation_of_sampled_ik_lags_by_one_ik_period():
    """For a motion linear in joint space, the interpolated IK reference is q(t - T_ik)."""
    T_ik = 0.02
    c = np.array([0.2, -0.15, 0.1, 0.3, -0.2, 0.25])   # rad/s
    t = np.arange(0.0, 0.5 + 1e-12, 0.01)               # contains every IK sample time
    poses = np.array([kin.fkine(Q0 + c * tk, TOOL) for tk in t])
    builder = DiagramBuilder()
    source = builder.AddSystem(CartesianTrajectory(t, poses).to_source())
    ik = builder.AddSystem(SampledInverseKinematics(T_ik, Q0, tool=TOOL))
    interp = builder.AddSystem(LinearJointInterpolator(T_ik))
    builder.Connect(source.get_output_port_desired_pose(), ik.get_input_port_desired_pose())
    builder.Connect(ik.get_output_port_ik_samples(), interp.get_input_port_ik_samples())
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    for time in (0.105, 0.2, 0.333, 0.41):
        sim.AdvanceTo(time)
        out = interp.get_output_port_desired_state().Eval(interp.GetMyContextFromRoot(ctx))
        np.testing.assert_allclose(out[:6], Q0 + c * (time - T_ik), atol=1e-9)
        np.testing.assert_allclose(out[6:], c, atol=1e-7)


def test_sampled_ik_reports_an_unreachable_pose():
    ik = SampledInverseKinematics(0.01, Q0)
    far = np.eye(4)
    far[:3, 3] = [2.0, 0.0, 0.0]
    with pytest.raises(InverseKinematicsError, match="no inverse-kinematics solution") as info:
        ik.solve(far, Q0, 0.37)
    assert info.value.time == pytest.approx(0.37) and info.value.reason == "unreachable"
    with pytest.raises(ValueError, match="period"):
        SampledInverseKinematics(0.0, Q0)
    with pytest.raises(ValueError, match="joint_controller"):
        joint_via_ik_controller_blocks(object(), ik_period=0.01, q_initial=Q0)
    with pytest.raises(ValueError, match="joint_controller"):            # a workspace law is not one
        joint_via_ik_controller_blocks(WorkspacePDGravityController(make_puma560_plant(), 1.0, 1.0),
                                      ik_period=0.01, q_initial=Q0)


# ---------------------------------------------------------------------- block schemes (wiring)
def wires(diagram) -> set[tuple[str, str, str, str]]:
    """The diagram's connections as (source block, output port, destination block, input port)."""
    return {(src.get_name(), src.get_output_port(out).get_name(), dst.get_name(),
             dst.get_input_port(inp).get_name())
            for (dst, inp), (src, out) in diagram.connection_map().items()}


def test_joint_via_ik_controller_feeds_the_interpolated_ik_to_the_joint_law():
    inside = joint_via_ik_controller_blocks(InverseDynamicsController(make_puma560_plant(), 100.0, 20.0),
                                           ik_period=0.02, q_initial=Q0)
    d = inside.diagram
    assert {d.get_input_port(i).get_name() for i in range(d.num_input_ports())} == \
        {"estimated_state", "desired_pose"}
    assert {d.get_output_port(i).get_name() for i in range(d.num_output_ports())} == \
        {"actuation", "joint_reference", "ik_samples"}
    assert wires(d) == {
        ("sampled_ik", "ik_samples", "linear_interpolation", "ik_samples"),
        ("linear_interpolation", "desired_state", "joint_controller", "desired_state"),
        ("linear_interpolation", "desired_acceleration", "joint_controller", "desired_acceleration"),
    }
    assert inside.blocks["inverse_kinematics"].period == 0.02
    pd = joint_via_ik_controller_blocks(PDGravityController(make_puma560_plant(), 100.0, 20.0),
                                       ik_period=0.01, q_initial=Q0)
    assert ("linear_interpolation", "desired_acceleration", "joint_controller",
            "desired_acceleration") not in wires(pd.diagram)                      # PD has no such input


def test_chapter5_schemes_close_the_loop_through_the_puma():
    traj = chapter5_pose_trajectory(move_time=0.5)
    loop = {("puma560", "state", "workspace_pd_gravity", "estimated_state"),
            ("workspace_pd_gravity", "actuation", "puma560", "actuation"),
            ("pose_trajectory", "desired_pose", "workspace_pd_gravity", "desired_pose"),
            ("puma560", "state", "state_log", "data"),
            ("workspace_pd_gravity", "actuation", "actuation_log", "data")}
    pd = workspace_pd_gravity_loop(traj)
    assert wires(pd.diagram) == loop
    idc = workspace_inverse_dynamics_loop(traj)
    w = {tuple(x.replace("workspace_pd_gravity", "workspace_inverse_dynamics") for x in c) for c in loop}
    w |= {("pose_trajectory", f"desired_spatial_{k}", "workspace_inverse_dynamics", f"desired_spatial_{k}")
          for k in ("velocity", "acceleration")}
    w |= {("workspace_inverse_dynamics", s, f"{s}_log", "data") for s in ("min_singular_value", "singularity_damping")}
    assert wires(idc.diagram) == w
    via = joint_via_ik_loop(traj)
    assert ("joint_via_ik", "actuation", "puma560", "actuation") in wires(via.diagram)
    assert ("pose_trajectory", "desired_pose", "joint_via_ik", "desired_pose") in wires(via.diagram)
    assert set(via.scopes) == {"state", "actuation", "joint_reference", "ik_samples"}
    assert {"inverse_kinematics", "interpolation", "joint_controller"} <= set(via.blocks)


def test_workspace_inverse_dynamics_scheme_tracks_the_move_on_the_exact_model():
    """Exact model, J invertible along the move: the tool follows the pose trajectory (< 1 mm)."""
    traj = chapter5_pose_trajectory(move_time=0.4)
    scheme = workspace_inverse_dynamics_loop(traj, period=None)
    logs = simulate_scheme(scheme, 0.5)
    T_des = traj.sample(logs.time("state"))[0]
    T = kin.fkine_many(logs.state[:, :6], scheme.blocks["controller"].tool.GetAsMatrix4())
    assert np.linalg.norm(T_des[-1, :3, 3] - T_des[0, :3, 3]) > 0.05          # it moved
    assert np.abs(T_des[:, :3, 3] - T[:, :3, 3]).max() < 1e-3
    assert np.all(logs.singularity_damping == 0.0)


# ---------------------------------------------------------------------- experiments
@pytest.mark.parametrize("exp_id", ["ch5-workspace-pd-gravity", "ch5-workspace-inverse-dynamics",
                                    "ch5-joint-via-ik"])
def test_chapter5_experiments_run(exp_id, tmp_path):
    res = run_experiment(exp_id, {"duration": 1.5}, tmp_path, animate=exp_id == "ch5-joint-via-ik")
    m, p = res.metrics, res.params
    for key in ("final_position_error", "final_orientation_error", "max_position_error",
                "max_orientation_error", "controller_time_per_step_us"):
        assert m[key] is not None and np.isfinite(m[key]) and m[key] >= 0
    assert m["controller_time_per_step_us"] > 0
    # the errors stay well below the motion itself and shrink during the hold of the goal pose
    assert m["max_position_error"] < 0.5 * np.linalg.norm(p["displacement"])
    assert m["max_orientation_error"] < 0.5 * np.linalg.norm(p["rotation"])
    assert m["final_position_error"] < 0.5 * m["max_position_error"]
    if exp_id == "ch5-workspace-inverse-dynamics":
        assert m["max_position_error"] < 1e-3       # exact model: the tracking is nearly exact
        assert m["damped_inverse_samples"] == 0
    assert (res.out_dir / "position_error.png").exists()
    assert (res.out_dir / "orientation_error.png").exists()
