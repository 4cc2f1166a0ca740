r"""The Puma 560 as a Drake ``MultibodyPlant``: Corke's ``mdl_puma560``, exactly.

The plant reproduces the rigid-body dynamics of Peter Corke's Robotics Toolbox model
(:data:`~drake_robctl.robot_data.puma560.PUMA560_LINKS`, standard DH, base height 0,
gravity 9.81 m/s² along −z of the base) including the drive model of Corke's ``rne``:

.. math::

    \tau = M(q)\,\ddot q + C(q,\dot q)\,\dot q + g(q)
           + \operatorname{diag}(J_m G^2)\,\ddot q + \operatorname{diag}(B G^2)\,\dot q
           \;[+\; |G|\,T_c^{\pm}\ \text{(Coulomb, optional)}]

The perturbations of the "uncertain Puma" (:class:`PumaPerturbation`, :data:`UNCERTAIN_PUMA`,
:func:`link2_perturbation`) are defined in :mod:`drake_robctl.plants.puma560_perturbation`
and importable from here, with the plant they perturb.

Structure
---------
* Positions and velocities are q1..q6 in DH order (state ``x = [q; v]``).
* One body per link, ``link1`` .. ``link6``; the **body frame of link i is DH frame i**
  (so ``link6`` is the flange frame of ``fkine``).  Revolute joints ``joint1`` ..
  ``joint6`` turn about :math:`z_{i-1}` with
  :math:`T_{i-1,i}(q_i) = R_z(q_i)\,T_z(d_i)\,T_x(a_i)\,R_x(\alpha_i)`; position limits from
  :data:`~drake_robctl.robot_data.puma560.JOINT_LIMITS` (Drake enforces them only on
  discrete plants).
* Actuators ``joint1_motor`` .. ``joint6_motor`` carry ``rotor_inertia = Jm`` and
  ``gear_ratio = G``; Drake adds the reflected inertia :math:`J_m G^2` to the diagonal of the
  mass matrix (and to inverse dynamics and kinetic energy).  The actuation input is the
  joint torque.
* Viscous friction :math:`B G^2` is the joint damping (``viscous_friction=True``), so it is a
  force element: :meth:`MultibodyPlant.CalcForceElementsContribution` returns it together with
  gravity.
* Coulomb friction :math:`T_c^{\pm}|G|` is not a joint feature of ``MultibodyPlant``; it is
  the separate system :class:`CoulombJointFriction`, which :func:`add_puma560` wires into the
  plant's ``applied_generalized_force`` port when ``coulomb_friction=True``.  A bare plant
  (:func:`make_puma560_plant`) cannot hold it and raises ``ValueError`` if asked to.

Physically invalid inertias of links 1 and 3
---------------------------------------------
Corke's central inertias of link 1, diag(0, 0.35, 0), and link 3,
diag(0.066, 0.086, 0.0125), violate the triangle inequality
(:math:`I_{yy} > I_{xx} + I_{zz}`).  Drake rejects them when the spatial inertia is made
(``SpatialInertia.MakeFromCentralInertia`` / the ``SpatialInertia`` constructor raise
``RuntimeError: Spatial inertia fails SpatialInertia::IsPhysicallyValid().``), and link 1
has zero mass, with which Drake cannot carry a rotational inertia at all (a zero-mass
``MakeFromCentralInertia`` with non-zero inertia aborts the process on ``mass > 0``).

The fix leaves every dynamic quantity unchanged.  For the unit axis :math:`a` of the joint
between two bodies, the pure rotational inertia

.. math::

    J = c\,(E - a a^\mathsf{T}), \qquad J a = 0,

is invariant under rotation about :math:`a`; the two bodies' angular velocities differ only
by :math:`\dot q\,a`, so :math:`\tfrac12\omega_{\rm child}^\mathsf{T} J \omega_{\rm child}
= \tfrac12\omega_{\rm parent}^\mathsf{T} J \omega_{\rm parent}`: moving :math:`J` from one
body to the other leaves the kinetic energy, hence :math:`M, C, g` and inverse dynamics,
exactly unchanged (mass and centre of mass are untouched, so the potential energy is too).

* **Link 1.**  Its parent is the world and joint 1's axis :math:`z_0 = +y_1`, so
  :math:`c_1\,\mathrm{diag}(1, 0, 1)` (frame 1) is added with nothing to subtract.  Any
  :math:`c_1 \ge I_{yy}/2 = 0.175` is valid; 0.175 is the degenerate boundary (a flat
  lamina), so we take :math:`c_1 = I_{yy} = 0.35` kg·m², which makes link 1 isotropic,
  diag(0.35, 0.35, 0.35).  Its zero mass becomes a point mass of :data:`LINK1_POINT_MASS`
  at the origin of frame 1, which is the base origin and never moves: no kinetic energy, no
  potential energy, no generalized force.
* **Link 3.**  Joint 3's axis :math:`z_2 = -y_3`; :math:`c_3\,\mathrm{diag}(1, 0, 1)`
  (frame 3 axes) is added to link 3's central inertia and :math:`c_3\,\mathrm{diag}(1, 1, 0)`
  (frame 2 axes) is subtracted from link 2's.  Link 3 becomes valid for
  :math:`c_3 \ge (I_{yy3} - I_{xx3} - I_{zz3})/2 = 0.00375` and link 2 stays valid for
  :math:`c_3 \le (I_{xx2} + I_{yy2} - I_{zz2})/2 = 0.0575` (both bounds checked against
  Drake).  We take the midpoint, :math:`c_3 = 0.030625` kg·m² for the nominal data, which
  gives both bodies the same triangle-inequality margin, 0.05375 kg·m².  For perturbed data
  the same rule is applied to the perturbed inertias (:func:`link_inertias_for_drake`).

Uncertain Puma
--------------
:class:`PumaPerturbation` scales any link's mass, inertia and centre of mass and adds a
payload welded to the flange; :data:`UNCERTAIN_PUMA` (+20 % mass, +30 % inertia of link 2) is
the report's "uncertain Puma" (document 001, chapters 3-4).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from pydrake.geometry import Box, Cylinder, SceneGraph, Sphere
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    Frame,
    JacobianWrtVariable,
    RevoluteJoint,
    RotationalInertia,
    SpatialInertia,
    WeldJoint,
)
from pydrake.systems.framework import BasicVector, Context, DiagramBuilder, LeafSystem

from drake_robctl.robot_data.puma560 import GRAVITY, JOINT_LIMITS, PUMA560_LINKS, DHLink
from drake_robctl.plants.puma560_perturbation import (UNCERTAIN_PUMA, LinkPerturbation,
                                                  PumaPerturbation, _as_perturbation,
                                                  link2_perturbation, perturbed_links)
from drake_robctl.validation import as_vector, check_positive

__all__ = [
    "PUMA560_JOINT_NAMES",
    "PUMA560_BODY_NAMES",
    "PUMA560_ACTUATOR_NAMES",
    "PUMA560_MODEL_NAME",
    "PAYLOAD_BODY_NAME",
    "LINK1_POINT_MASS",
    "num_joints",
    "LinkPerturbation",
    "PumaPerturbation",
    "UNCERTAIN_PUMA",
    "LinkInertia",
    "perturbed_links",
    "link_inertias_for_drake",
    "make_puma560_plant",
    "make_uncertain_puma560_plant",
    "add_puma560",
    "CoulombJointFriction",
    "flange_frame",
    "fkine_plant",
    "jacob0_plant",
    "link2_perturbation",
]

#: Number of joints (= positions = velocities = actuators).
num_joints = 6
#: Joint names in DH order (position/velocity index i-1 is joint i).
PUMA560_JOINT_NAMES: tuple[str, ...] = tuple(f"joint{i}" for i in range(1, 7))
#: Body names; the body frame of ``link{i}`` is DH frame i.
PUMA560_BODY_NAMES: tuple[str, ...] = tuple(f"link{i}" for i in range(1, 7))
#: Actuator names, one per joint.
PUMA560_ACTUATOR_NAMES: tuple[str, ...] = tuple(f"joint{i}_motor" for i in range(1, 7))
#: Name of the model instance holding the arm.
PUMA560_MODEL_NAME = "puma560"
#: Name of the body welded to ``link6`` when a perturbation carries a payload.
PAYLOAD_BODY_NAME = "payload"
#: Mass (kg) given to Corke's massless link 1, a point at the fixed base origin (see module doc).
LINK1_POINT_MASS = 1e-3

_JOINT_AXIS = np.array([0.0, 0.0, 1.0])


# --------------------------------------------------------------------------------------------
# Inertia repair (see module docstring)
# --------------------------------------------------------------------------------------------

class LinkInertia(NamedTuple):
    """Mass properties of one body as given to Drake, all in the link's DH frame."""

    mass: float
    """Mass (kg)."""
    com: np.ndarray
    """Centre of mass (3,) (m)."""
    inertia: np.ndarray
    """Rotational inertia about the COM (3, 3) (kg·m²)."""


def _axis_rotor_inertia(c: float, axis: np.ndarray) -> np.ndarray:
    """:math:`c (E - a a^T)`: a rotational inertia with no moment about the unit axis ``a``."""
    a = axis / np.linalg.norm(axis)
    return c * (np.eye(3) - np.outer(a, a))


def _parent_axis_in_child(alpha: float) -> np.ndarray:
    """Joint i's axis :math:`z_{i-1}` in DH frame i: :math:`R_x(\\alpha_i)^T e_z`."""
    return np.array([0.0, math.sin(alpha), math.cos(alpha)])


def link_inertias_for_drake(links: tuple[DHLink, ...] = PUMA560_LINKS) -> tuple[LinkInertia, ...]:
    r"""Physically valid mass properties with exactly Corke's dynamics (see module docstring).

    Link 1 gets :math:`c_1 (E - a_1 a_1^\mathsf{T})`, :math:`a_1 = z_0` in frame 1,
    :math:`c_1 = I_{yy1}`, and a point mass :data:`LINK1_POINT_MASS` at its origin if it is
    massless.  :math:`c_3 (E - a_3 a_3^\mathsf{T})` is moved from link 2 (:math:`a_3 = z_2`
    in frame 2) to link 3 (:math:`a_3 = z_2` in frame 3) with :math:`c_3` the midpoint of
    the interval that keeps both links valid,

    .. math::

        c_3 = \tfrac12\Big(\max\big(0, \tfrac{I_{yy3}-I_{xx3}-I_{zz3}}{2}\big)
              + \tfrac{I_{xx2}+I_{yy2}-I_{zz2}}{2}\Big),

    or 0 if link 3 is already valid.

    Parameters
    ----------
    links : tuple of 6 DHLink
        Puma-structured DH data (links 1 and 3 with :math:`\alpha = \pm\pi/2`), e.g.
        :func:`perturbed_links`.

    Returns
    -------
    tuple of 6 LinkInertia

    Raises
    ------
    ValueError
        If ``links`` does not have 6 entries or no :math:`c_3` can make links 2 and 3 valid
        (perturbed link-3 inertia far larger than link 2's).
    """
    if len(links) != num_joints:
        raise ValueError(f"links must hold {num_joints} DHLink entries, got {len(links)}")
    inertias = [np.diag(np.asarray(link.inertia, dtype=float)) for link in links]
    masses = [float(link.mass) for link in links]

    # Link 1: rotor inertia about z0 (= +-y1); the parent (world) needs no compensation.
    c1 = float(links[0].inertia[1])
    inertias[0] = inertias[0] + _axis_rotor_inertia(c1, _parent_axis_in_child(links[0].alpha))
    if masses[0] == 0.0:
        if np.any(np.asarray(links[0].com) != 0.0) or links[0].d != 0.0 or links[0].a != 0.0:
            raise ValueError("links[0]: a massless link 1 can only be repaired when frame 1's "
                             "origin is the fixed base origin (d1 = a1 = 0, com = 0)")
        masses[0] = LINK1_POINT_MASS

    # Links 2 -> 3: rotor inertia about z2 moved from link 2 to link 3.
    ixx2, iyy2, izz2 = links[1].inertia
    ixx3, iyy3, izz3 = links[2].inertia
    c3_min = 0.5 * (iyy3 - ixx3 - izz3)
    c3_max = 0.5 * (ixx2 + iyy2 - izz2)
    if c3_min > 0.0:
        if c3_min > c3_max:
            raise ValueError(
                "links: link 3's inertia needs a transfer c3 >= "
                f"{c3_min:g} kg m^2 from link 2, but link 2 stays valid only for c3 <= "
                f"{c3_max:g}; the perturbed inertias cannot be made physically valid")
        c3 = 0.5 * (c3_min + c3_max)
        inertias[2] = inertias[2] + _axis_rotor_inertia(c3, _parent_axis_in_child(links[2].alpha))
        inertias[1] = inertias[1] - _axis_rotor_inertia(c3, _JOINT_AXIS)
    return tuple(LinkInertia(m, np.asarray(link.com, dtype=float), I)
                 for m, link, I in zip(masses, links, inertias))


def _rotational_inertia(I: np.ndarray) -> RotationalInertia:
    return RotationalInertia(I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2])


# --------------------------------------------------------------------------------------------
# Plant construction (one function for both entry points)
# --------------------------------------------------------------------------------------------

def _dh_offset(link: DHLink) -> RigidTransform:
    """:math:`T_z(d)\\,T_x(a)\\,R_x(\\alpha)`: DH frame i in the joint-i child frame."""
    return RigidTransform(RotationMatrix.MakeXRotation(link.alpha), [link.a, 0.0, link.d])


def _build_puma560(plant: MultibodyPlant, *, viscous_friction: bool,
                   perturbation: PumaPerturbation, visual: bool) -> MultibodyPlant:
    """Add the arm to ``plant`` (bodies, joints, actuators, optional visuals) and finalize it."""
    links = perturbed_links(perturbation)
    mass_props = link_inertias_for_drake(links)
    instance = plant.AddModelInstance(PUMA560_MODEL_NAME)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -GRAVITY])

    parent_frame: Frame = plant.world_frame()
    bodies = []
    for i, (link, props) in enumerate(zip(links, mass_props), start=1):
        spatial_inertia = SpatialInertia.MakeFromCentralInertia(
            props.mass, props.com, _rotational_inertia(props.inertia))
        body = plant.AddRigidBody(PUMA560_BODY_NAMES[i - 1], instance, spatial_inertia)
        # Joint child frame M: X_{i-1,i}(q) = Rz(q) * X_M,i  with X_M,i = Tz(d) Tx(a) Rx(alpha).
        child_frame = plant.AddFrame(FixedOffsetFrame(
            f"joint{i}_child", body.body_frame(), _dh_offset(link).inverse(), instance))
        lower, upper = JOINT_LIMITS[i - 1]
        joint = plant.AddJoint(RevoluteJoint(
            PUMA560_JOINT_NAMES[i - 1], parent_frame, child_frame, _JOINT_AXIS,
            float(lower), float(upper),
            damping=link.joint_viscous_friction if viscous_friction else 0.0))
        actuator = plant.AddJointActuator(PUMA560_ACTUATOR_NAMES[i - 1], joint)
        actuator.set_default_rotor_inertia(link.Jm)
        actuator.set_default_gear_ratio(link.G)
        parent_frame = body.body_frame()
        bodies.append(body)

    payload_body = None
    if perturbation.has_payload:
        payload_body = plant.AddRigidBody(
            PAYLOAD_BODY_NAME, instance,
            SpatialInertia.MakeFromCentralInertia(
                perturbation.payload_mass, np.asarray(perturbation.payload_com),
                RotationalInertia(*perturbation.payload_inertia)))
        plant.AddJoint(WeldJoint("payload_weld", bodies[-1].body_frame(),
                                 payload_body.body_frame(), RigidTransform()))

    if visual and plant.geometry_source_is_registered():
        _register_visuals(plant, bodies, links, payload_body, perturbation)
    plant.Finalize()
    return plant


# Colours (RGBA).
_BASE_GREY = np.array([0.30, 0.30, 0.33, 1.0])
_CREAM = np.array([0.86, 0.83, 0.74, 1.0])
_HUB_GREY = np.array([0.55, 0.55, 0.58, 1.0])
_FLANGE = np.array([0.15, 0.15, 0.15, 1.0])
_MARKER_RED = np.array([0.85, 0.15, 0.10, 1.0])
_PAYLOAD_ORANGE = np.array([0.95, 0.55, 0.10, 1.0])

# Rotations taking a Cylinder's axis (geometry z) onto a body axis.
_ALONG_Y = RotationMatrix.MakeXRotation(-np.pi / 2)
_ALONG_Z = RotationMatrix()


def _register_visuals(plant: MultibodyPlant, bodies, links, payload_body, perturbation) -> None:
    """Simple shapes in the DH frames giving a recognisable Puma 560 (qz: upper arm forward,
    forearm up).  Shoulder height above the floor 0.672 m as in Corke's ``mdl_puma``."""
    a2, d3, d4 = links[1].a, links[2].d, links[3].d

    def add(body, name, shape, xyz, rotation=_ALONG_Z, color=_CREAM):
        plant.RegisterVisualGeometry(body, RigidTransform(rotation, xyz), shape, name, color)

    floor_z, pedestal_top = -0.672, -0.16
    world = plant.world_body()
    add(world, "puma_floor_plate", Box(0.5, 0.5, 0.02), [0, 0, floor_z + 0.01], color=_BASE_GREY)
    add(world, "puma_pedestal", Cylinder(0.11, pedestal_top - floor_z),
        [0, 0, 0.5 * (floor_z + pedestal_top)], color=_BASE_GREY)

    l1, l2, l3, l4, l5, l6 = bodies
    # Link 1 (frame 1: y1 = base z, z1 = shoulder axis): turret and shoulder housing.
    add(l1, "turret", Cylinder(0.10, -pedestal_top), [0, 0.5 * pedestal_top, 0], _ALONG_Y)
    add(l1, "shoulder_housing", Cylinder(0.09, 0.34), [0, 0, 0.12], color=_HUB_GREY)
    # Link 2 (frame 2 at the elbow, x2 back along the upper arm): upper arm beside the forearm.
    z_arm = d3 + 0.11
    add(l2, "upper_arm", Box(a2 + 0.12, 0.13, 0.09), [-0.5 * a2, 0, z_arm])
    add(l2, "shoulder_hub", Cylinder(0.10, 0.10), [-a2, 0, z_arm], color=_HUB_GREY)
    add(l2, "elbow_hub", Cylinder(0.075, 0.18), [0, 0, z_arm - 0.04], color=_HUB_GREY)
    # Link 3 (frame 3: z3 along the forearm to the wrist, y3 = -elbow axis): forearm.
    add(l3, "elbow_block", Cylinder(0.07, 0.12), [0, 0, 0], _ALONG_Y)
    add(l3, "forearm", Cylinder(0.05, d4 - 0.02), [0, 0, 0.5 * (d4 - 0.02) - 0.05])
    # Link 4 (frame 4 at the wrist centre, y4 = forearm axis, z4 = wrist pitch axis).
    add(l4, "wrist_roll", Cylinder(0.045, 0.06), [0, -0.06, 0], _ALONG_Y, color=_HUB_GREY)
    add(l4, "wrist_yoke", Cylinder(0.035, 0.10), [0, 0, 0], color=_HUB_GREY)
    # Link 5 (frame 5 at the wrist centre, z5 = joint 6 axis).
    add(l5, "wrist_ball", Sphere(0.04), [0, 0, 0])
    add(l5, "wrist_neck", Cylinder(0.03, 0.05), [0, 0, 0.025])
    # Link 6 (frame 6 = flange frame): flange disc and an x6 marker showing the roll angle.
    add(l6, "flange_disc", Cylinder(0.035, 0.01), [0, 0, 0.055], color=_FLANGE)
    add(l6, "flange_x_marker", Box(0.03, 0.008, 0.008), [0.02, 0, 0.064], color=_MARKER_RED)
    if payload_body is not None:
        size = float(np.clip(0.04 * np.cbrt(perturbation.payload_mass), 0.02, 0.12))
        add(payload_body, "payload_box", Box(size, size, size), list(perturbation.payload_com),
            color=_PAYLOAD_ORANGE)


def _check_time_step(time_step) -> float:
    return check_positive("time_step", time_step, allow_zero=True)


def make_puma560_plant(time_step: float = 0.0, *, viscous_friction: bool = True,
                       coulomb_friction: bool = False,
                       perturbation: PumaPerturbation | None = None) -> MultibodyPlant:
    """A finalized Puma 560 ``MultibodyPlant`` without SceneGraph (see the module docstring).

    Use it as a simulated plant in a diagram that needs no geometry, or as a controller's
    model (its "belief").

    Parameters
    ----------
    time_step : float, default 0
        0 for a continuous plant, > 0 for a discrete one (s).
    viscous_friction : bool, default True
        Joint damping :math:`B G^2`.
    coulomb_friction : bool, default False
        Must be False: Coulomb friction is a separate system, see :func:`add_puma560`.
    perturbation : PumaPerturbation or None
        Parameter perturbation and payload (``None``: nominal Corke model).

    Returns
    -------
    MultibodyPlant
        Finalized; positions/velocities q1..q6 in DH order.

    Raises
    ------
    ValueError
        If ``time_step < 0``, ``coulomb_friction`` is True, or ``perturbation`` is not a
        :class:`PumaPerturbation`.
    """
    time_step = _check_time_step(time_step)
    if coulomb_friction:
        raise ValueError(
            "coulomb_friction=True needs a CoulombJointFriction system wired into the plant's "
            "applied_generalized_force port, which a bare MultibodyPlant cannot hold: use "
            "add_puma560(builder, coulomb_friction=True) instead")
    return _build_puma560(MultibodyPlant(time_step), viscous_friction=viscous_friction,
                          perturbation=_as_perturbation(perturbation), visual=False)


def make_uncertain_puma560_plant(time_step: float = 0.0, *, viscous_friction: bool = True,
                                 coulomb_friction: bool = False) -> MultibodyPlant:
    """:func:`make_puma560_plant` with ``perturbation=UNCERTAIN_PUMA`` (report's uncertain Puma:
    link 2 mass +20 %, inertia +30 %)."""
    return make_puma560_plant(time_step, viscous_friction=viscous_friction,
                              coulomb_friction=coulomb_friction, perturbation=UNCERTAIN_PUMA)


def add_puma560(builder: DiagramBuilder, time_step: float = 0.0, *,
                viscous_friction: bool = True, coulomb_friction: bool = False,
                perturbation: PumaPerturbation | None = None, visual: bool = True,
                coulomb_velocity_scale: float = 0.01) -> tuple[MultibodyPlant, SceneGraph]:
    """Add the Puma 560 plant and a SceneGraph to ``builder`` (finalized, with visuals).

    Parameters
    ----------
    builder : DiagramBuilder
    time_step, viscous_friction, perturbation
        As :func:`make_puma560_plant`.
    coulomb_friction : bool, default False
        Add a :class:`CoulombJointFriction` (named ``puma560_coulomb_friction``) fed by the
        plant state and driving the plant's ``applied_generalized_force`` input (which is then
        taken).
    visual : bool, default True
        Register simple coloured shapes (pedestal, turret, upper arm, forearm, wrist, flange)
        for Meshcat.
    coulomb_velocity_scale : float, default 0.01
        Regularisation velocity of the Coulomb friction (rad/s), see
        :class:`CoulombJointFriction`.

    Returns
    -------
    plant : MultibodyPlant
        Named ``plant``; identical dynamics to :func:`make_puma560_plant`.
    scene_graph : SceneGraph
        Named ``scene_graph``.
    """
    time_step = _check_time_step(time_step)
    pert = _as_perturbation(perturbation)
    # Validate everything before anything is added to the builder.
    link_inertias_for_drake(perturbed_links(pert))
    if coulomb_friction:
        coulomb_velocity_scale = check_positive("coulomb_velocity_scale", coulomb_velocity_scale)
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step)
    _build_puma560(plant, viscous_friction=viscous_friction, perturbation=pert, visual=visual)
    if coulomb_friction:
        friction = builder.AddNamedSystem(
            "puma560_coulomb_friction",
            CoulombJointFriction.from_links(perturbed_links(pert), coulomb_velocity_scale))
        builder.Connect(plant.get_state_output_port(), friction.get_input_port_state())
        builder.Connect(friction.get_output_port_generalized_force(),
                        plant.get_applied_generalized_force_input_port())
    return plant, scene_graph


# --------------------------------------------------------------------------------------------
# Coulomb friction
# --------------------------------------------------------------------------------------------

class CoulombJointFriction(LeafSystem):
    r"""Asymmetric Coulomb joint friction, regularised with ``tanh``, as generalized forces.

    .. math::

        \tau_{f,i} = -T_i(\dot q_i)\,\tanh(\dot q_i / v_s), \qquad
        T_i = \begin{cases} T^{+}_{c,i}\,|G_i| & \tanh(\cdot) \ge 0 \\
                            -T^{-}_{c,i}\,|G_i| & \tanh(\cdot) < 0 \end{cases}

    so for :math:`|\dot q_i| \gg v_s` it is Corke's :math:`-|G|T_c^{+}` (moving forwards) or
    :math:`-|G|T_c^{-}` (backwards, :math:`T_c^{-} < 0`), and it is continuous through zero.

    .. pydrake_system::

        name: CoulombJointFriction
        input_ports:
        - state
        output_ports:
        - generalized_force

    Parameters
    ----------
    coulomb_positive : array (n,)
        Joint-side friction for positive velocity, :math:`T_c^{+}|G| \ge 0` (N·m).
    coulomb_negative : array (n,)
        Joint-side friction for negative velocity, :math:`T_c^{-}|G| \le 0` (N·m).
    velocity_scale : float, default 0.01
        :math:`v_s > 0` (rad/s).  The slope at zero velocity is :math:`T/v_s`; a discrete
        plant of step :math:`h` applies the force explicitly, which (linearised at rest) is
        stable for :math:`h < 2/\lambda_{\max}(M^{-1}\operatorname{diag}(T/v_s))`.  For the
        Puma with :math:`v_s = 0.01` rad/s, :math:`\lambda_{\max} \le 1.26\cdot10^3`
        s⁻¹ over the joint range, i.e. :math:`h \lesssim 1.6` ms.

    Notes
    -----
    Input ``state`` is the plant state :math:`[q; \dot q]` (size 2n); output
    ``generalized_force`` (size n) goes to ``applied_generalized_force``.  It has direct
    feedthrough, which is no algebraic loop because the plant's state output does not depend
    on its inputs.

    Raises
    ------
    ValueError
        Naming the parameter if sizes differ, signs are wrong, values are not finite or
        ``velocity_scale <= 0``.
    """

    def __init__(self, coulomb_positive, coulomb_negative, velocity_scale: float = 0.01):
        super().__init__()
        tc_pos = as_vector("coulomb_positive", coulomb_positive)
        tc_neg = as_vector("coulomb_negative", coulomb_negative, tc_pos.size)
        if np.any(tc_pos < 0.0):
            raise ValueError(f"coulomb_positive must be >= 0, got {tc_pos}")
        if np.any(tc_neg > 0.0):
            raise ValueError(f"coulomb_negative must be <= 0, got {tc_neg}")
        self._velocity_scale = check_positive("velocity_scale", velocity_scale)
        self._n = tc_pos.size
        self._magnitude_pos = tc_pos.copy()
        self._magnitude_neg = -tc_neg
        self._state_port = self.DeclareVectorInputPort("state", 2 * self._n)
        self._force_port = self.DeclareVectorOutputPort(
            "generalized_force", self._n, self._calc_generalized_force)

    @classmethod
    def from_links(cls, links: tuple[DHLink, ...] = PUMA560_LINKS,
                   velocity_scale: float = 0.01) -> "CoulombJointFriction":
        """Friction :math:`T_c^{\\pm}|G|` of each link's drive (``DHLink.joint_coulomb_friction``)."""
        tc = np.array([link.joint_coulomb_friction for link in links], dtype=float)
        return cls(tc[:, 0], tc[:, 1], velocity_scale)

    @property
    def velocity_scale(self) -> float:
        """Regularisation velocity :math:`v_s` (rad/s)."""
        return self._velocity_scale

    def get_input_port_state(self):
        """Input ``state`` :math:`[q; \\dot q]`."""
        return self._state_port

    def get_output_port_generalized_force(self):
        """Output ``generalized_force`` :math:`\\tau_f`."""
        return self._force_port

    def _calc_generalized_force(self, context: Context, output: BasicVector) -> None:
        v = self._state_port.Eval(context)[self._n:]
        w = np.tanh(v / self._velocity_scale)
        output.SetFromVector(-np.where(w >= 0.0, self._magnitude_pos, self._magnitude_neg) * w)


# --------------------------------------------------------------------------------------------
# Plant-side kinematics
# --------------------------------------------------------------------------------------------

def flange_frame(plant: MultibodyPlant) -> Frame:
    """The flange frame: body frame of ``link6`` (DH frame 6)."""
    return plant.GetBodyByName(PUMA560_BODY_NAMES[-1]).body_frame()


def _plant_context(plant: MultibodyPlant, context_or_q) -> Context:
    if isinstance(context_or_q, Context):
        try:
            plant.ValidateContext(context_or_q)
            return context_or_q
        except RuntimeError:
            return plant.GetMyContextFromRoot(context_or_q)
    q = as_vector("q", context_or_q, plant.num_positions())
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    return context


def fkine_plant(plant: MultibodyPlant, context_or_q) -> np.ndarray:
    """Pose of the flange frame in the base (world) frame from the Drake plant, (4, 4).

    Parameters
    ----------
    plant : MultibodyPlant
        A Puma 560 plant from this module.
    context_or_q : Context or array (6,)
        The plant's context (or a root context holding it), or joint angles (a context is
        created, so prefer a context inside loops).
    """
    context = _plant_context(plant, context_or_q)
    return plant.CalcRelativeTransform(context, plant.world_frame(),
                                       flange_frame(plant)).GetAsMatrix4()


def jacob0_plant(plant: MultibodyPlant, context_or_q) -> np.ndarray:
    r"""Geometric Jacobian of the flange origin in the world frame, rows (v, ω), (6, 6).

    .. math::

        \begin{bmatrix} v \\ \omega \end{bmatrix} = J_0(q)\,\dot q

    as Robotics Toolbox's ``jacob0`` (Drake's ``CalcJacobianSpatialVelocity`` gives rows
    (ω, v); they are reordered).

    Parameters
    ----------
    plant, context_or_q
        As :func:`fkine_plant`.
    """
    context = _plant_context(plant, context_or_q)
    world = plant.world_frame()
    J_wv = plant.CalcJacobianSpatialVelocity(context, JacobianWrtVariable.kV,
                                             flange_frame(plant), np.zeros(3), world, world)
    return np.vstack((J_wv[3:], J_wv[:3]))
