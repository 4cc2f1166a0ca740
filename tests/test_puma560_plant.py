"""The Drake Puma 560 plant reproduces Corke's ``mdl_puma560`` dynamics and kinematics.

The reference is ``tests/puma_reference.py``: a numpy-only recursive Newton-Euler written from
the DH table, fed with Corke's *original* (physically invalid) inertias.  Agreement to round-off
therefore proves both that the plant is Corke's model and that the triangle-inequality repair
of links 1 and 3 changes no dynamics.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import MultibodyForces, RotationalInertia, SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

import puma_reference as ref
from drake_robctl.plants.puma560 import (
    LINK1_POINT_MASS,
    PAYLOAD_BODY_NAME,
    PUMA560_ACTUATOR_NAMES,
    PUMA560_BODY_NAMES,
    PUMA560_JOINT_NAMES,
    UNCERTAIN_PUMA,
    CoulombJointFriction,
    LinkPerturbation,
    PumaPerturbation,
    add_puma560,
    fkine_plant,
    flange_frame,
    jacob0_plant,
    link_inertias_for_drake,
    make_puma560_plant,
    make_uncertain_puma560_plant,
    num_joints,
    perturbed_links,
)
from drake_robctl.robot_data.puma560 import GRAVITY, JOINT_LIMITS, PUMA560_LINKS, qn, qr, qz

RTOL = 1e-9
N_SAMPLES = 25


def _samples(seed: int = 560):
    """Random (q, q̇, q̈) inside the joint limits, fixed seed."""
    rng = np.random.default_rng(seed)
    for _ in range(N_SAMPLES):
        q = rng.uniform(JOINT_LIMITS[:, 0], JOINT_LIMITS[:, 1])
        yield q, rng.uniform(-2.0, 2.0, 6), rng.uniform(-5.0, 5.0, 6)


def _assert_rel(actual, expected, rtol=RTOL, what=""):
    err = np.linalg.norm(np.asarray(actual) - expected)
    assert err <= rtol * max(np.linalg.norm(expected), 1e-12), f"{what}: error {err:g}"


def _set(plant, context, q, v=None):
    plant.SetPositions(context, q)
    plant.SetVelocities(context, np.zeros(6) if v is None else v)


def _check_dynamics_against_oracle(plant, links, payload=None, viscous=True):
    context = plant.CreateDefaultContext()
    forces = MultibodyForces(plant)
    for q, qd, qdd in _samples():
        _set(plant, context, q, qd)
        _assert_rel(plant.CalcMassMatrix(context),
                    ref.inertia_matrix(links, q, payload=payload), what="M(q)")
        _assert_rel(plant.CalcBiasTerm(context),
                    ref.coriolis_vector(links, q, qd, payload=payload), what="C(q,qd)qd")
        # Drake's tau_g sits on the force side: M vdot + C v = tau_g + tau, so g(q) = -tau_g.
        _assert_rel(-plant.CalcGravityGeneralizedForces(context),
                    ref.gravity_load(links, q, payload=payload), what="g(q)")
        # Force elements = gravity + joint damping, so this is the full rne with friction.
        plant.CalcForceElementsContribution(context, forces)
        _assert_rel(plant.CalcInverseDynamics(context, qdd, forces),
                    ref.rne(links, q, qd, qdd, payload=payload, viscous=viscous),
                    what="inverse dynamics")


@pytest.fixture(scope="module")
def nominal_plant() -> MultibodyPlant:
    return make_puma560_plant()


# ------------------------------------------------------------------ Corke's dynamics

def test_dynamics_equal_corke_rne_with_original_inertias_so_inertia_repair_is_invisible(
        nominal_plant):
    """M, Cq̇, g and inverse dynamics (with B·G² friction) equal Corke's rne on his original,
    physically invalid link 1/3 inertias, to 1e-9 relative at 25 random states."""
    _check_dynamics_against_oracle(nominal_plant, PUMA560_LINKS)


def test_dynamics_without_viscous_friction_equal_rne_without_friction():
    plant = make_puma560_plant(viscous_friction=False)
    _check_dynamics_against_oracle(plant, PUMA560_LINKS, viscous=False)
    for name in PUMA560_JOINT_NAMES:
        assert plant.GetJointByName(name).default_damping() == 0.0


def test_joint_damping_is_viscous_friction_times_gear_ratio_squared(nominal_plant):
    for name, link in zip(PUMA560_JOINT_NAMES, PUMA560_LINKS):
        assert nominal_plant.GetJointByName(name).default_damping() == pytest.approx(
            link.B * link.G**2, rel=1e-15)


def test_mass_matrix_holds_reflected_motor_inertia_on_its_diagonal(nominal_plant):
    context = nominal_plant.CreateDefaultContext()
    expected = np.diag([link.Jm * link.G**2 for link in PUMA560_LINKS])
    for q, _, _ in list(_samples())[:5]:
        _set(nominal_plant, context, q)
        rigid = ref.inertia_matrix(PUMA560_LINKS, q, motor_inertia=False)
        np.testing.assert_allclose(nominal_plant.CalcMassMatrix(context) - rigid, expected,
                                   rtol=0, atol=1e-12)
    assert expected[0, 0] == pytest.approx(200e-6 * 62.6111**2)  # 0.784 kg m^2 at joint 1


def test_mass_matrix_and_gravity_at_qz_match_corke_published_values(nominal_plant):
    """Corke's p560.inertia(qz) and p560.gravload(qz), printed to 4 decimals."""
    context = nominal_plant.CreateDefaultContext()
    _set(nominal_plant, context, qz)
    M = nominal_plant.CalcMassMatrix(context)
    np.testing.assert_allclose(np.diag(M), [3.9611, 4.4566, 0.9387, 0.1924, 0.1713, 0.1941],
                               atol=6e-5)
    np.testing.assert_allclose(M[0, 1:3], [-0.1627, -0.1389], atol=6e-5)
    np.testing.assert_allclose(-nominal_plant.CalcGravityGeneralizedForces(context),
                               [0.0, 37.4837, 0.2489, 0.0, 0.0, 0.0], atol=6e-5)


def test_forward_dynamics_with_actuation_satisfies_rne(nominal_plant):
    """The actuation input is the joint torque (gear ratio only reflects inertia):
    the plant's q̈ under torque u solves rne(q, q̇, q̈) = u."""
    context = nominal_plant.CreateDefaultContext()
    port = nominal_plant.get_actuation_input_port()
    rng = np.random.default_rng(8)
    for q, qd, _ in list(_samples(7))[:8]:
        u = rng.uniform(-20.0, 20.0, 6)
        _set(nominal_plant, context, q, qd)
        port.FixValue(context, u)
        qdd = nominal_plant.EvalTimeDerivatives(context).CopyToVector()[6:]
        _assert_rel(ref.rne(PUMA560_LINKS, q, qd, qdd), u, rtol=1e-8, what="rne(forward dyn)")


def test_discrete_plant_has_same_mass_matrix_and_gravity():
    plant = make_puma560_plant(time_step=1e-3)
    assert plant.time_step() == 1e-3
    context = plant.CreateDefaultContext()
    for q, _, _ in list(_samples())[:5]:
        _set(plant, context, q)
        _assert_rel(plant.CalcMassMatrix(context), ref.inertia_matrix(PUMA560_LINKS, q))
        _assert_rel(-plant.CalcGravityGeneralizedForces(context),
                    ref.gravity_load(PUMA560_LINKS, q))


# ------------------------------------------------------------------ inertia repair

def test_drake_rejects_corke_link3_and_link1_inertias():
    """Why the repair exists: Corke's link 3 (Iyy > Ixx + Izz) and link 1 fail Drake's check."""
    l1, l3 = PUMA560_LINKS[0], PUMA560_LINKS[2]
    with pytest.raises(RuntimeError, match="IsPhysicallyValid"):
        SpatialInertia.MakeFromCentralInertia(l3.mass, l3.com, RotationalInertia(*l3.inertia))
    # Link 1 is massless in Corke's table; even with a point mass its inertia is invalid.
    with pytest.raises(RuntimeError, match="IsPhysicallyValid"):
        SpatialInertia.MakeFromCentralInertia(LINK1_POINT_MASS, l1.com,
                                              RotationalInertia(*l1.inertia))


def test_repaired_inertias_are_valid_and_differ_from_corke_only_by_axis_rotor_terms():
    props = link_inertias_for_drake(PUMA560_LINKS)
    for p in props:  # raises if Drake considers any of them invalid
        SpatialInertia.MakeFromCentralInertia(p.mass, p.com, RotationalInertia(
            p.inertia[0, 0], p.inertia[1, 1], p.inertia[2, 2],
            p.inertia[0, 1], p.inertia[0, 2], p.inertia[1, 2]))
    delta = [p.inertia - np.diag(link.inertia) for p, link in zip(props, PUMA560_LINKS)]
    c1, c3 = 0.35, 0.5 * (0.00375 + 0.0575)
    np.testing.assert_allclose(delta[0], c1 * np.diag([1.0, 0.0, 1.0]), atol=1e-15)
    np.testing.assert_allclose(delta[1], -c3 * np.diag([1.0, 1.0, 0.0]), atol=1e-15)
    np.testing.assert_allclose(delta[2], c3 * np.diag([1.0, 0.0, 1.0]), atol=1e-15)
    for d in delta[3:]:
        assert not d.any()
    assert props[0].mass == LINK1_POINT_MASS and not props[0].com.any()
    assert [p.mass for p in props[1:]] == [link.mass for link in PUMA560_LINKS[1:]]


def _with_inertias(links, inertias):
    return [dataclasses.replace(link, inertia=I) for link, I in zip(links, inertias)]


@pytest.mark.parametrize("c3", [0.00375, 0.02, 0.030625, 0.0575])
def test_rotor_inertia_transfer_between_links_2_and_3_leaves_rne_unchanged(c3):
    """J = c (E - a aᵀ) about joint 3's axis moved from link 2 to link 3 (and any c1 on link 1):
    Corke's rne gives the same torques for every c (the oracle, with full 3x3 inertias)."""
    base = [np.diag(link.inertia) for link in PUMA560_LINKS]
    moved = list(base)
    moved[0] = base[0] + 0.35 * np.diag([1.0, 0.0, 1.0])
    moved[1] = base[1] - c3 * np.diag([1.0, 1.0, 0.0])
    moved[2] = base[2] + c3 * np.diag([1.0, 0.0, 1.0])
    links = _with_inertias(PUMA560_LINKS, moved)
    for q, qd, qdd in list(_samples(3))[:10]:
        _assert_rel(ref.rne(links, q, qd, qdd), ref.rne(PUMA560_LINKS, q, qd, qdd), rtol=1e-12)
    # Negative control: adding the term to link 3 alone (no compensation) changes the dynamics.
    one_sided = _with_inertias(PUMA560_LINKS, [base[0], base[1], moved[2], *base[3:]])
    q, qd, qdd = next(_samples(3))
    assert np.linalg.norm(ref.rne(one_sided, q, qd, qdd) - ref.rne(PUMA560_LINKS, q, qd, qdd)) \
        > 1e-3


# ------------------------------------------------------------------ structure, kinematics

def test_positions_velocities_and_actuators_are_in_dh_order(nominal_plant):
    assert nominal_plant.is_finalized() and num_joints == 6
    assert nominal_plant.num_positions() == nominal_plant.num_velocities() == 6
    assert nominal_plant.num_actuators() == 6
    for i, (jname, aname) in enumerate(zip(PUMA560_JOINT_NAMES, PUMA560_ACTUATOR_NAMES)):
        joint = nominal_plant.GetJointByName(jname)
        assert joint.position_start() == i and joint.velocity_start() == i
        assert joint.child_body().name() == PUMA560_BODY_NAMES[i]
        actuator = nominal_plant.GetJointActuatorByName(aname)
        assert actuator.joint().name() == jname and actuator.input_start() == i
        assert actuator.default_rotor_inertia() == PUMA560_LINKS[i].Jm
        assert actuator.default_gear_ratio() == PUMA560_LINKS[i].G
    np.testing.assert_array_equal(nominal_plant.MakeActuationMatrix(), np.eye(6))
    np.testing.assert_allclose(nominal_plant.gravity_field().gravity_vector(), [0, 0, -GRAVITY])


def test_joint_position_limits_are_corke_limits(nominal_plant):
    np.testing.assert_array_equal(nominal_plant.GetPositionLowerLimits(), JOINT_LIMITS[:, 0])
    np.testing.assert_array_equal(nominal_plant.GetPositionUpperLimits(), JOINT_LIMITS[:, 1])
    assert nominal_plant.GetPositionUpperLimits()[1] == pytest.approx(np.deg2rad(225.0))


def test_flange_pose_at_named_poses_matches_corke_fkine(nominal_plant):
    np.testing.assert_allclose(fkine_plant(nominal_plant, qz)[:3, 3], [0.4521, -0.15005, 0.4318],
                               atol=1e-12)
    np.testing.assert_allclose(fkine_plant(nominal_plant, qz)[:3, :3], np.eye(3), atol=1e-12)
    np.testing.assert_allclose(fkine_plant(nominal_plant, qr)[:3, 3], [0.0203, -0.15005, 0.8636],
                               atol=1e-12)
    assert flange_frame(nominal_plant).name() == "link6"


def test_plant_fk_and_jacobian_equal_dh_oracle(nominal_plant):
    context = nominal_plant.CreateDefaultContext()
    for q, _, _ in _samples(11):
        _set(nominal_plant, context, q)
        np.testing.assert_allclose(fkine_plant(nominal_plant, context),
                                   ref.fkine(PUMA560_LINKS, q), atol=1e-13)
        np.testing.assert_allclose(jacob0_plant(nominal_plant, context),
                                   ref.jacob0(PUMA560_LINKS, q), atol=1e-13)
    # Corke's p560.jacob0(qn), first column and row 5: rows are (v, w).
    J = jacob0_plant(nominal_plant, qn)
    np.testing.assert_allclose(J[:, 0], [0.15005, 0.5963, 0, 0, 0, 1], atol=6e-5)
    np.testing.assert_allclose(J[4], [0, -1, -1, 0, -1, 0], atol=1e-12)


def test_kinematics_accept_a_diagram_root_context():
    builder = DiagramBuilder()
    plant, _ = add_puma560(builder, visual=False)
    diagram = builder.Build()
    root = diagram.CreateDefaultContext()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(root), qn)
    np.testing.assert_allclose(fkine_plant(plant, root), ref.fkine(PUMA560_LINKS, qn), atol=1e-13)


# ------------------------------------------------------------------ perturbations

def test_uncertain_puma_is_link2_plus20pct_mass_plus30pct_inertia():
    links = perturbed_links(UNCERTAIN_PUMA)
    assert links[1].mass == pytest.approx(1.2 * 17.4)
    np.testing.assert_allclose(links[1].inertia, 1.3 * np.array(PUMA560_LINKS[1].inertia))
    assert links[1].com == PUMA560_LINKS[1].com
    assert links[0] == PUMA560_LINKS[0] and links[2:] == PUMA560_LINKS[2:]
    assert perturbed_links(None) == PUMA560_LINKS


def test_uncertain_plant_dynamics_follow_oracle_and_differ_from_nominal(nominal_plant):
    plant = make_uncertain_puma560_plant()
    links = perturbed_links(UNCERTAIN_PUMA)
    _check_dynamics_against_oracle(plant, links)
    c_unc, c_nom = plant.CreateDefaultContext(), nominal_plant.CreateDefaultContext()
    _set(plant, c_unc, qz)
    _set(nominal_plant, c_nom, qz)
    g_unc = -plant.CalcGravityGeneralizedForces(c_unc)
    g_nom = -nominal_plant.CalcGravityGeneralizedForces(c_nom)
    # Link 2's weight about joint 2 at qz: 0.2 * 17.4 kg * 9.81 * (0.4318 - 0.3638) m more.
    assert g_unc[1] - g_nom[1] == pytest.approx(0.2 * 17.4 * GRAVITY * (0.4318 - 0.3638), rel=1e-9)
    dM = plant.CalcMassMatrix(c_unc) - nominal_plant.CalcMassMatrix(c_nom)
    # About the shoulder axis: +30 % of Izz2 plus +20 % of m2 times the COM's squared distance.
    assert dM[1, 1] == pytest.approx(0.3 * 0.539 + 0.2 * 17.4 * (0.068**2 + 0.006**2), rel=1e-9)
    assert not dM[3:, 3:].any()  # wrist inertia unaffected


def test_general_perturbation_with_payload_follows_oracle():
    pert = PumaPerturbation(
        links={3: LinkPerturbation(mass_scale=0.8, inertia_scale=1.5, com_offset=(0.01, -0.02, 0.03)),
               6: LinkPerturbation(com_scale=2.0, mass_scale=1.5)},
        payload_mass=2.5, payload_com=(0.02, -0.01, 0.08), payload_inertia=(0.01, 0.012, 0.008))
    plant = make_puma560_plant(perturbation=pert)
    assert plant.HasBodyNamed(PAYLOAD_BODY_NAME) and plant.num_positions() == 6
    links = perturbed_links(pert)
    assert links[5].com == pytest.approx((0.0, 0.0, 0.064))
    _check_dynamics_against_oracle(
        plant, links, payload=(pert.payload_mass, pert.payload_com, pert.payload_inertia))


def test_payload_adds_its_weight_at_the_flange(nominal_plant):
    mp = 5.0
    plant = make_puma560_plant(perturbation=PumaPerturbation(payload_mass=mp,
                                                             payload_com=(0.0, 0.0, 0.1)))
    c_p, c_n = plant.CreateDefaultContext(), nominal_plant.CreateDefaultContext()
    assert plant.CalcTotalMass(c_p) - nominal_plant.CalcTotalMass(c_n) == pytest.approx(mp)
    _set(plant, c_p, qz)
    _set(nominal_plant, c_n, qz)
    dg = nominal_plant.CalcGravityGeneralizedForces(c_n) - plant.CalcGravityGeneralizedForces(c_p)
    # At qz the payload sits above the wrist, 0.4521 m in front of the shoulder axis and
    # 0.0203 m in front of the elbow axis.
    np.testing.assert_allclose(dg, mp * GRAVITY * np.array([0, 0.4521, 0.0203, 0, 0, 0]),
                               atol=1e-12)


@pytest.mark.parametrize("kwargs, name", [
    (dict(mass_scale=0.0), "mass_scale"),
    (dict(inertia_scale=-1.0), "inertia_scale"),
    (dict(com_scale=np.nan), "com_scale"),
    (dict(com_offset=(0.0, np.inf, 0.0)), "com_offset"),
    (dict(com_offset=(0.0, 0.0)), "com_offset"),
])
def test_bad_link_perturbation_raises_naming_parameter(kwargs, name):
    with pytest.raises(ValueError, match=name):
        LinkPerturbation(**kwargs)


@pytest.mark.parametrize("kwargs, name", [
    (dict(links={7: LinkPerturbation()}), "links"),
    (dict(links={0: LinkPerturbation()}), "links"),
    (dict(links={2: 1.2}), "links"),
    (dict(links=[LinkPerturbation()]), "links"),
    (dict(payload_mass=-1.0), "payload_mass"),
    (dict(payload_mass=1.0, payload_com=(0.0, np.nan, 0.0)), "payload_com"),
    (dict(payload_mass=1.0, payload_inertia=(1.0, 0.1, 0.1)), "payload_inertia"),
    (dict(payload_mass=1.0, payload_inertia=(-0.1, 0.1, 0.1)), "payload_inertia"),
    (dict(payload_mass=0.0, payload_inertia=(0.1, 0.1, 0.1)), "payload_inertia"),
])
def test_bad_puma_perturbation_raises_naming_parameter(kwargs, name):
    with pytest.raises(ValueError, match=name):
        PumaPerturbation(**kwargs)


def test_bad_plant_arguments_raise_naming_parameter():
    with pytest.raises(ValueError, match="time_step"):
        make_puma560_plant(-1e-3)
    with pytest.raises(ValueError, match="coulomb_friction"):
        make_puma560_plant(coulomb_friction=True)
    with pytest.raises(ValueError, match="perturbation"):
        make_puma560_plant(perturbation={2: LinkPerturbation()})
    with pytest.raises(ValueError, match="coulomb_velocity_scale"):
        add_puma560(DiagramBuilder(), coulomb_friction=True, coulomb_velocity_scale=0.0)
    impossible = PumaPerturbation(  # no c3 can make both links 2 and 3 valid
        links={3: LinkPerturbation(inertia_scale=20.0), 2: LinkPerturbation(inertia_scale=0.5)})
    with pytest.raises(ValueError, match="links"):
        make_puma560_plant(perturbation=impossible)
    builder = DiagramBuilder()
    with pytest.raises(ValueError, match="links"):
        add_puma560(builder, perturbation=impossible)
    assert builder.GetSystems() == []  # rejected before the builder was touched


def test_perturbation_is_immutable_and_hashable():
    with pytest.raises(dataclasses.FrozenInstanceError):
        UNCERTAIN_PUMA.payload_mass = 1.0
    with pytest.raises(TypeError):
        UNCERTAIN_PUMA.links[3] = LinkPerturbation()
    assert hash(UNCERTAIN_PUMA) == hash(PumaPerturbation(
        links={2: LinkPerturbation(mass_scale=1.2, inertia_scale=1.3)}))


# ------------------------------------------------------------------ builder, SceneGraph

def test_add_puma560_has_same_dynamics_and_visual_geometry_for_every_link(nominal_plant):
    builder = DiagramBuilder()
    plant, scene_graph = add_puma560(builder)
    diagram = builder.Build()
    assert plant.geometry_source_is_registered()
    assert diagram.GetSubsystemByName("scene_graph") is scene_graph
    _check_dynamics_against_oracle(plant, PUMA560_LINKS)
    for name in PUMA560_BODY_NAMES:
        assert len(plant.GetVisualGeometriesForBody(plant.GetBodyByName(name))) >= 1, name
    assert len(plant.GetVisualGeometriesForBody(plant.world_body())) >= 1  # pedestal
    n_visual = len(plant.GetVisualGeometriesForBody(plant.GetBodyByName("link2")))
    assert n_visual == 3  # upper arm, shoulder hub, elbow hub

    plain = DiagramBuilder()
    plant_no_visual, _ = add_puma560(plain, visual=False)
    assert not any(plant_no_visual.GetVisualGeometriesForBody(plant_no_visual.GetBodyByName(n))
                   for n in PUMA560_BODY_NAMES)


def test_coulomb_friction_system_is_corke_asymmetric_coulomb_far_from_zero_velocity():
    friction = CoulombJointFriction.from_links(PUMA560_LINKS, velocity_scale=0.01)
    context = friction.CreateDefaultContext()
    q = qn
    for qd in (np.array([0.5, -0.5, 0.3, -0.3, 1.0, -1.0]), -np.array([0.5, -0.5, 0.3, -0.3, 1.0, -1.0])):
        friction.get_input_port_state().FixValue(context, np.concatenate([q, qd]))
        tau_f = friction.get_output_port_generalized_force().Eval(context)
        expected = -(ref.rne(PUMA560_LINKS, q, qd, np.zeros(6), coulomb=True, viscous=False)
                     - ref.rne(PUMA560_LINKS, q, qd, np.zeros(6), viscous=False))
        np.testing.assert_allclose(tau_f, expected, rtol=1e-12)
    # Joint 1 backwards: +|G| * 0.435 = 27.2 N m; continuous (zero) at rest.
    assert tau_f[0] == pytest.approx(62.6111 * 0.435)
    friction.get_input_port_state().FixValue(context, np.zeros(12))
    assert not friction.get_output_port_generalized_force().Eval(context).any()
    with pytest.raises(ValueError, match="velocity_scale"):
        CoulombJointFriction.from_links(PUMA560_LINKS, velocity_scale=-1.0)
    with pytest.raises(ValueError, match="coulomb_negative"):
        CoulombJointFriction([1.0, 1.0], [0.5, -0.5])


def test_add_puma560_with_coulomb_friction_accelerates_as_rne_with_coulomb():
    """Zero torque, q̇ away from zero: the diagram's q̈ solves rne(q, q̇, q̈, Coulomb) = 0."""
    builder = DiagramBuilder()
    plant, _ = add_puma560(builder, coulomb_friction=True, visual=False)
    diagram = builder.Build()
    root = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(root)
    plant.get_actuation_input_port().FixValue(plant_context, np.zeros(6))
    q, qd = qn + 0.1, np.array([0.4, -0.6, 0.8, -1.0, 1.2, -1.4])
    _set(plant, plant_context, q, qd)
    qdd = diagram.EvalTimeDerivatives(root).CopyToVector()[6:]
    np.testing.assert_allclose(ref.rne(PUMA560_LINKS, q, qd, qdd, coulomb=True), 0.0, atol=1e-9)
    assert np.linalg.norm(ref.rne(PUMA560_LINKS, q, qd, qdd)) > 1.0  # friction matters


# ------------------------------------------------------------------ energy

def _energy_history(viscous_friction: bool, duration: float = 0.5, n: int = 50):
    plant = make_puma560_plant(viscous_friction=viscous_friction)
    simulator = Simulator(plant)
    context = simulator.get_mutable_context()
    plant.get_actuation_input_port().FixValue(context, np.zeros(6))
    _set(plant, context, qn + np.array([0.3, -0.2, 0.1, 0.4, -0.3, 0.2]),
         np.array([1.0, -0.8, 1.2, 2.0, -1.5, 2.5]))
    integrator = simulator.get_mutable_integrator()
    integrator.set_target_accuracy(1e-10)
    kinetic0 = plant.CalcKineticEnergy(context)
    energy = [plant.CalcKineticEnergy(context) + plant.CalcPotentialEnergy(context)]
    for t in np.linspace(0.0, duration, n + 1)[1:]:
        simulator.AdvanceTo(t)
        energy.append(plant.CalcKineticEnergy(context) + plant.CalcPotentialEnergy(context))
    return np.array(energy), kinetic0, plant, context


def test_unforced_frictionless_plant_conserves_total_energy():
    energy, kinetic0, plant, context = _energy_history(viscous_friction=False)
    assert kinetic0 > 1.0  # J: a real motion, not a plant at rest
    assert np.max(np.abs(energy - energy[0])) <= 1e-6 * kinetic0
    # kinetic energy includes the reflected rotor inertia: it is ½ vᵀ M v
    v = plant.GetVelocities(context)
    assert plant.CalcKineticEnergy(context) == pytest.approx(
        0.5 * v @ plant.CalcMassMatrix(context) @ v, rel=1e-12)


def test_unforced_plant_with_viscous_friction_loses_energy_monotonically():
    energy, kinetic0, _, _ = _energy_history(viscous_friction=True)
    assert np.all(np.diff(energy) < 1e-9 * kinetic0)
    assert energy[0] - energy[-1] > 0.5 * kinetic0  # the joints are heavily damped (B·G²)
