"""The SPBM MultibodyPlant (SAP, closed chains), its sensors and the payload blocks."""

import numpy as np
import pytest
from pydrake.multibody.plant import DiscreteContactApproximation
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_robctl.controllers.stewart_pd import LegPDController
from drake_robctl.kinematics.stewart import (INCH, generalized_force_from_wrench,
                                             inverse_kinematics, leg_forces_for_generalized_force,
                                             modified_jacobian_inverse, pose_from_inches)
from drake_robctl.robot_data.puma560 import GRAVITY
from drake_robctl.plants.stewart import (PAYLOAD_MASS, LegLengthSensor, PlatformPoseSensor,
                                         StewartPlantParameters, StewartPlatform, StringPayload,
                                         TimedPayload, add_stewart_platform)

POSE = pose_from_inches([0.4, -0.3, 17.5, 2.0, -1.5, 3.0])
RATE = np.array([0.01, -0.02, 0.015, 0.05, -0.04, 0.03])


def make_plant(**kwargs):
    builder = DiagramBuilder()
    plant, scene_graph = add_stewart_platform(builder, **kwargs)
    return builder, plant, StewartPlatform(plant)


@pytest.fixture(scope="module")
def spbm():
    builder, plant, platform = make_plant()
    return plant, platform


def total_mass(p=StewartPlantParameters()):
    return p.platform_mass + 6 * (p.cylinder_mass + p.rod_mass)


def test_plant_is_discrete_sap_with_six_closed_chains(spbm):
    plant, platform = spbm
    assert plant.time_step() == pytest.approx(1e-3)          # discrete plant
    assert plant.get_discrete_contact_approximation() == DiscreteContactApproximation.kSap
    assert plant.num_constraints() == 6                       # one ball constraint per leg
    assert plant.num_positions() == 25 and plant.num_velocities() == 24
    assert plant.num_actuators() == 6
    # 24 velocities - 18 ball-constraint equations = the platform's 6 DOF
    ctx = plant.CreateDefaultContext()
    platform.set_pose(ctx, POSE)
    M = plant.CalcMassMatrix(ctx)
    p = platform.parameters
    for iv in platform.prismatic_velocity_indices - plant.num_positions():
        # prismatic diagonal = rod mass + ballscrew-reflected rotor inertia J (2π/lead)²
        assert M[iv, iv] == pytest.approx(p.rod_mass + p.reflected_mass, rel=1e-12)
    assert p.reflected_mass == pytest.approx(2e-5 * (2 * np.pi / (0.2 * INCH)) ** 2)


def test_gravity_points_along_plus_z_base(spbm):
    plant, platform = spbm
    R_WB = platform.X_WB.rotation().matrix()
    np.testing.assert_allclose(R_WB[:, 2], [0, 0, -1], atol=1e-15)   # z_B = -z_W (down)
    g = platform.generalized_gravity(POSE)
    # the whole mechanism's weight, resolved on the pose coordinates: z gets most of it
    # (legs hang from the base, so part of their weight goes to the universal joints)
    platform_weight = platform.parameters.platform_mass * GRAVITY
    assert platform_weight < g[2] < total_mass() * GRAVITY
    assert abs(g[0]) < 0.02 * g[2] and abs(g[1]) < 0.02 * g[2]


def test_set_pose_satisfies_constraints_with_consistent_velocities(spbm):
    plant, platform = spbm
    ctx = plant.CreateDefaultContext()
    platform.set_pose(ctx, POSE, RATE)
    assert platform.constraint_gaps(ctx).max() < 1e-14
    a, ad = platform.get_pose(ctx)
    np.testing.assert_allclose(a, POSE, atol=1e-14)
    np.testing.assert_allclose(ad, RATE, atol=1e-14)
    np.testing.assert_allclose(platform.leg_lengths(ctx), inverse_kinematics(POSE), atol=1e-14)
    X_WP = plant.EvalBodyPoseInWorld(ctx, platform.platform)
    V_WP = plant.EvalBodySpatialVelocityInWorld(ctx, platform.platform)
    for i, rod in enumerate(platform.rods):
        v_tip = plant.EvalBodySpatialVelocityInWorld(ctx, rod).translational()
        r = X_WP.rotation() @ platform.geometry.payload_points[i]
        v_pt = V_WP.translational() + np.cross(V_WP.rotational(), r)
        np.testing.assert_allclose(v_tip, v_pt, atol=1e-14)
    rates = [j.get_translation_rate(ctx) for j in platform.prismatic_joints]
    np.testing.assert_allclose(rates, modified_jacobian_inverse(POSE) @ RATE, atol=1e-14)


def test_sensors_read_leg_state_and_true_pose(spbm):
    plant, platform = spbm
    ctx = plant.CreateDefaultContext()
    platform.set_pose(ctx, POSE, RATE)
    x = plant.GetPositionsAndVelocities(ctx)
    ldt, truth = LegLengthSensor(platform), PlatformPoseSensor(platform)
    lc, tc = ldt.CreateDefaultContext(), truth.CreateDefaultContext()
    ldt.get_input_port_plant_state().FixValue(lc, x)
    truth.get_input_port_plant_state().FixValue(tc, x)
    l = inverse_kinematics(POSE)
    ld = modified_jacobian_inverse(POSE) @ RATE
    np.testing.assert_allclose(ldt.get_output_port_leg_lengths().Eval(lc), l, atol=1e-14)
    np.testing.assert_allclose(ldt.get_output_port_leg_velocities().Eval(lc), ld, atol=1e-14)
    np.testing.assert_allclose(ldt.get_output_port_leg_state().Eval(lc), np.r_[l, ld],
                               atol=1e-14)
    np.testing.assert_allclose(truth.get_output_port_pose().Eval(tc), POSE, atol=1e-14)
    np.testing.assert_allclose(truth.get_output_port_pose_rate().Eval(tc), RATE, atol=1e-13)


def build_held_platform(kp, kd, pose, payload_mass=None, load_time=0.3):
    """SPBM under a fixed leg PD holding ``pose``; optional timed payload."""
    builder, plant, platform = make_plant()
    ldt = builder.AddSystem(LegLengthSensor(platform))
    builder.Connect(plant.get_state_output_port(), ldt.get_input_port_plant_state())
    pd = builder.AddSystem(LegPDController(kp, kd))
    ref = builder.AddSystem(ConstantVectorSource(np.r_[inverse_kinematics(pose), np.zeros(6)]))
    builder.Connect(ref.get_output_port(), pd.get_input_port_desired_leg_state())
    builder.Connect(ldt.get_output_port_leg_state(), pd.get_input_port_estimated_leg_state())
    builder.Connect(pd.get_output_port_leg_forces(), plant.get_actuation_input_port())
    if payload_mass is not None:
        pl = builder.AddSystem(TimedPayload(platform, payload_mass, load_time))
        builder.Connect(pl.get_output_port_spatial_forces(),
                        plant.get_applied_spatial_force_input_port())
    diagram = builder.Build()
    return diagram, plant, platform, pd


def test_leg_tips_stay_on_platform_joints_during_a_loaded_simulation():
    diagram, plant, platform, pd = build_held_platform(4000.0, 500.0, POSE, PAYLOAD_MASS,
                                                       load_time=0.2)
    ctx = diagram.CreateDefaultContext()
    pc = plant.GetMyMutableContextFromRoot(ctx)
    platform.set_pose(pc, POSE, RATE * 5)           # moving start, sagging under gravity
    sim = Simulator(diagram, ctx)
    worst = 0.0
    for t in np.arange(0.02, 1.0001, 0.02):
        sim.AdvanceTo(t)
        worst = max(worst, platform.constraint_gaps(pc).max())
    moved = np.abs(platform.get_pose(pc)[0] - POSE)[:3].max()
    print(f"max leg-tip gap over 1 s: {worst:.2e} m (platform moved {moved * 1e3:.1f} mm)")
    assert moved > 1e-3                              # it really moved
    assert worst < 1e-5


def test_constant_static_leg_forces_hold_the_platform_at_rest(spbm):
    """Leg forces from τ = -J_Mᵀ(g_a) keep the platform still in the SAP simulation: the
    modified Jacobian statics and the plant's dynamics agree."""
    _, platform0 = spbm
    tau = platform0.static_leg_forces(POSE)
    builder, plant, platform = make_plant()
    src = builder.AddSystem(ConstantVectorSource(tau))
    builder.Connect(src.get_output_port(), plant.get_actuation_input_port())
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    pc = plant.GetMyMutableContextFromRoot(ctx)
    platform.set_pose(pc, POSE)
    Simulator(diagram, ctx).AdvanceTo(0.3)
    drift = np.abs(platform.get_pose(pc)[0] - POSE).max()
    # for comparison: 10 % less force lets it fall
    assert drift < 2e-6
    src2_builder, plant2, platform2 = make_plant()
    src2 = src2_builder.AddSystem(ConstantVectorSource(0.9 * tau))
    src2_builder.Connect(src2.get_output_port(), plant2.get_actuation_input_port())
    d2 = src2_builder.Build()
    c2 = d2.CreateDefaultContext()
    pc2 = plant2.GetMyMutableContextFromRoot(c2)
    platform2.set_pose(pc2, POSE)
    Simulator(d2, c2).AdvanceTo(0.3)
    fall = platform2.get_pose(pc2)[0][2] - POSE[2]
    assert fall > 100 * drift and fall > 1e-4          # falls along +z_B (down)


def test_pd_equilibrium_pose_is_a_rest_state(spbm):
    _, platform0 = spbm
    kp = 4000.0
    a_eq = platform0.pd_equilibrium_pose(POSE, kp)
    sag = (a_eq - POSE)[2]
    assert sag > 0.0                                   # hangs below the desired pose
    diagram, plant, platform, pd = build_held_platform(kp, 500.0, POSE)
    ctx = diagram.CreateDefaultContext()
    pc = plant.GetMyMutableContextFromRoot(ctx)
    platform.set_pose(pc, a_eq)
    Simulator(diagram, ctx).AdvanceTo(0.3)
    assert np.abs(platform.get_pose(pc)[0] - a_eq).max() < 1e-3 * sag


def test_payload_step_changes_leg_forces_by_the_payload_weight():
    """Steady-state leg forces before and after the 15 lb load: the change equals the static
    forces f = -J_Mᵀ w of the payload weight w, and the forces' vertical resultant grows by
    m g."""
    kp, kd = 4.0e4, 2.5e3                        # stiff and well damped: settles in ~0.2 s
    diagram, plant, platform, pd = build_held_platform(kp, kd, POSE, PAYLOAD_MASS,
                                                       load_time=0.4)
    ctx = diagram.CreateDefaultContext()
    pc = plant.GetMyMutableContextFromRoot(ctx)
    platform.set_pose(pc, platform.pd_equilibrium_pose(POSE, kp))
    sim = Simulator(diagram, ctx)
    pd_ctx = pd.GetMyContextFromRoot(ctx)
    sim.AdvanceTo(0.39)
    f0 = pd.get_output_port_leg_forces().Eval(pd_ctx).copy()
    a0 = platform.get_pose(pc)[0]
    sim.AdvanceTo(1.4)
    f1 = pd.get_output_port_leg_forces().Eval(pd_ctx).copy()
    a1 = platform.get_pose(pc)[0]
    w = generalized_force_from_wrench(a1, [0.0, 0.0, PAYLOAD_MASS * GRAVITY])
    expected = platform.static_leg_forces(a1, w) - platform.static_leg_forces(a0)
    np.testing.assert_allclose(f1 - f0, expected, rtol=1e-4, atol=1e-3)
    # vertical resultant: sum of leg forces projected on z_B through the statics
    dz = modified_jacobian_inverse(a1)[:, 2]
    assert -(f1 @ dz) + (f0 @ modified_jacobian_inverse(a0)[:, 2]) == pytest.approx(
        PAYLOAD_MASS * GRAVITY, rel=2e-3)
    np.testing.assert_allclose(f1 - f0, leg_forces_for_generalized_force(a1, w), rtol=3e-3)


def test_string_payload_tension_is_linear_take_up_then_full_weight(spbm):
    _, platform = spbm
    k = 2.0e4
    pl = StringPayload(platform, PAYLOAD_MASS, lift_height=17.0 * INCH, string_stiffness=k)
    ctx = pl.CreateDefaultContext()
    plant = platform.plant
    pctx = plant.CreateDefaultContext()
    W = PAYLOAD_MASS * GRAVITY
    delta = W / k
    for z, expected in [(17.5 * INCH, 0.0), (17.0 * INCH + delta + 1e-4, 0.0),
                        (17.0 * INCH + 0.5 * delta, 0.5 * W), (17.0 * INCH, W),
                        (15.0 * INCH, W)]:
        platform.set_pose(pctx, [0, 0, z, 0, 0, 0])
        pl.get_input_port_plant_state().FixValue(ctx, plant.GetPositionsAndVelocities(pctx))
        assert pl.get_output_port_tension().Eval(ctx)[0] == pytest.approx(expected, abs=1e-9)
        f = pl.get_output_port_spatial_forces().Eval(ctx)[0]
        assert f.body_index == platform.platform.index()
        np.testing.assert_allclose(f.F_Bq_W.translational(), [0, 0, -expected], atol=1e-9)
        np.testing.assert_allclose(f.F_Bq_W.rotational(), 0.0)


def test_payload_generalized_force_equals_jacobian_transpose_of_the_string_force(spbm):
    from pydrake.multibody.tree import JacobianWrtVariable
    _, platform = spbm
    plant = platform.plant
    r_A = np.array([0.05, -0.03, 0.08])                   # off-centre attachment (frame P)
    pl = StringPayload(platform, PAYLOAD_MASS, lift_height=22.0 * INCH, attachment_point=r_A)
    ctx, pctx = pl.CreateDefaultContext(), plant.CreateDefaultContext()
    platform.set_pose(pctx, POSE)                 # A at z ≈ 20.7 in: above the lift height
    pl.get_input_port_plant_state().FixValue(ctx, plant.GetPositionsAndVelocities(pctx))
    tau = pl.get_output_port_generalized_force().Eval(ctx)
    J = plant.CalcJacobianTranslationalVelocity(
        pctx, JacobianWrtVariable.kV, platform.platform.body_frame(), r_A,
        plant.world_frame(), plant.world_frame())
    F_W = np.array([0.0, 0.0, -PAYLOAD_MASS * GRAVITY])   # +z_B is -z_W
    np.testing.assert_allclose(tau, J.T @ F_W, atol=1e-10)
    v0 = platform.platform.floating_velocities_start_in_v()
    assert np.abs(tau[v0:v0 + 3]).max() > 1.0           # the lever arm gives a torque


def test_timed_payload_is_a_step_at_load_time(spbm):
    _, platform = spbm
    pl = TimedPayload(platform, 5.0, load_time=10.0)
    ctx = pl.CreateDefaultContext()
    for t, T in [(9.999, 0.0), (10.0, 5.0 * GRAVITY), (20.0, 5.0 * GRAVITY)]:
        ctx.SetTime(t)
        assert pl.get_output_port_tension().Eval(ctx)[0] == pytest.approx(T)
    ramp = TimedPayload(platform, 5.0, load_time=1.0, rise_time=0.5)
    rc = ramp.CreateDefaultContext()
    rc.SetTime(1.25)
    assert ramp.get_output_port_tension().Eval(rc)[0] == pytest.approx(2.5 * GRAVITY)


def test_parameter_validation_names_the_parameter(spbm):
    _, platform = spbm
    with pytest.raises(ValueError, match="platform_mass"):
        StewartPlantParameters(platform_mass=-1.0)
    with pytest.raises(ValueError, match="leg_damping"):
        StewartPlantParameters(leg_damping=-1.0)
    with pytest.raises(ValueError, match="time_step"):
        add_stewart_platform(DiagramBuilder(), time_step=0.0)
    with pytest.raises(ValueError, match="mass"):
        StringPayload(platform, mass=0.0)
    with pytest.raises(ValueError, match="string_stiffness"):
        StringPayload(platform, string_stiffness=-5.0)
    with pytest.raises(ValueError, match="load_time"):
        TimedPayload(platform, load_time=-1.0)
    with pytest.raises(ValueError, match="platform"):
        LegLengthSensor("plant")
