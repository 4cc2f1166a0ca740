"""The SPBM of document 002 as a discrete (SAP) ``MultibodyPlant`` with its six closed chains.

Model
-----
Each actuator is a 6-UPS leg: a *cylinder* body (dc motor, ballscrew housing, LDT) hung on a
universal joint at the base attachment point :math:`B_i`, a *rod* body (the ballscrew nut
and rod) on a prismatic joint along the leg axis, with a :class:`~pydrake.multibody.tree.
JointActuator` producing the leg force, and the rod tip tied to the payload platform's
attachment point :math:`P_i` by a ball constraint (``AddBallConstraint``).  The payload
platform is a free body.  24 generalized velocities minus 18 constraint equations leave the
6 degrees of freedom of the platform.  Ball constraints are only honoured by the SAP
discrete solver (a continuous plant silently ignores them), so the plant is discrete with
``DiscreteContactApproximation.kSap``.

Frames
------
World W has :math:`z_W` up and gravity :math:`-9.81\\,z_W`.  The base frame {B} is the
fixed frame ``base_frame`` at height ``base_height`` above the world origin, rotated 180°
about :math:`x_W`: :math:`x_B = x_W`, :math:`y_B = -y_W`, :math:`z_B = -z_W`.  Hence gravity
acts along :math:`+z_B`, towards the payload, as in the paper (base overhead; "up" decreases
z).  The platform body frame is {P} of the paper (origin at the platform centroid).

Masses and inertias (not in the paper; chosen as plausible for hardware of this size)
-------------------------------------------------------------------------------------
* payload platform assembly (aluminium plate ~0.6 m across, the JR3 force/torque sensor and
  the end-effector base): 8.0 kg, a solid disk of radius 0.30 m, 25 mm thick;
* each leg: cylinder 1.5 kg (solid cylinder r = 35 mm, 0.30 m long from the universal
  joint), rod 0.4 kg (r = 12.5 mm, 0.35 m long, ending at the ball centre);
* each actuator: a dc motor driving a ballscrew of lead 0.2 in (5.08 mm); rotor plus screw
  inertia 2.0e-5 kg·m², which the ballscrew reflects to the leg as
  :math:`J (2\\pi/\\text{lead})^2 \\approx 30.6` kg (Drake's actuator rotor inertia and gear
  ratio); viscous losses 30 N·s/m along the leg (prismatic joint damping);
* the leg length is ``leg_length_offset`` (0.35 m, the fully retracted length) plus the
  prismatic translation; the LDT sensor adds the offset back.

The payload of document 002 §5 (a ~15 lb block on a string) is *not* part of the plant: it
is a diagram block, :class:`StringPayload` (lifted when the platform passes z = 17 in) or
:class:`TimedPayload` (supports removed at a given time), feeding the plant's
``applied_generalized_force`` input (or ``applied_spatial_force``).

The module is longer than most (~800 lines) because it is one plant: the builder, the
state utilities of :class:`StewartPlatform` (pose ↔ 25 positions, mass and gravity in pose
and leg coordinates, the PD rest pose) and the blocks that read the plant's state (LDTs,
true pose, payloads) share the plant's frames and indices; splitting them would spread one
model over several files.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from scipy.optimize import root
from pydrake.common.value import AbstractValue
from pydrake.geometry import Cylinder, SceneGraph, Sphere
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.math import SpatialForce, SpatialVelocity
from pydrake.multibody.plant import (AddMultibodyPlant, ExternallyAppliedSpatialForce,
                                     MultibodyPlant, MultibodyPlantConfig)
from pydrake.multibody.tree import (FixedOffsetFrame, PrismaticJoint, SpatialInertia,
                                    UniversalJoint)
from pydrake.systems.framework import BasicVector, Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import AffineSystem

from drake_robctl.kinematics.stewart import (
    INCH, SPBM_GEOMETRY, StewartGeometry, _euler_axes, angular_velocity, inverse_kinematics,
    leg_vectors, modified_jacobian, modified_jacobian_inverse, rotation_matrix)
from drake_robctl.robot_data.puma560 import GRAVITY
from drake_robctl.validation import as_gain_matrix, as_vector, check_positive

__all__ = [
    "StewartPlantParameters",
    "add_stewart_platform",
    "StewartPlatform",
    "LegLengthSensor",
    "PlatformPoseSensor",
    "StringPayload",
    "TimedPayload",
    "PAYLOAD_MASS",
    "POUND",
    "stewart_positions",
    "pose_to_transform",
    "transform_to_pose",
]

POUND = 0.45359237
"""One pound (mass) in kilograms."""

PAYLOAD_MASS = 15.0 * POUND
"""The ~15 lb cinder block of document 002 §5, in kg (6.80 kg)."""

_X_B_FLIP = RotationMatrix.MakeXRotation(np.pi)


@dataclass(frozen=True)
class StewartPlantParameters:
    """Inertial, actuator and placement parameters of the SPBM plant (SI units).

    The defaults are the plausible values listed in the module docstring (the paper gives no
    masses).  Every field must be > 0 except the dampings (>= 0).

    Attributes
    ----------
    platform_mass, platform_radius, platform_thickness : float
        Payload platform assembly [kg, m, m] (a solid disk about its centroid).
    cylinder_mass, cylinder_radius, cylinder_length : float
        Lower leg body, starting at the universal joint [kg, m, m].
    rod_mass, rod_radius, rod_length : float
        Upper leg body, ending at the ball constraint [kg, m, m].
    leg_length_offset : float
        Leg length at zero prismatic translation [m].
    rotor_inertia : float
        Motor rotor plus ballscrew inertia [kg·m²].
    screw_lead : float
        Ballscrew lead [m/rev]; the gear ratio is :math:`2\\pi/\\text{lead}` rad/m.
    leg_damping : float
        Viscous damping along each leg [N·s/m].
    universal_damping : float
        Viscous damping of each universal-joint axis [N·m·s/rad].
    base_height : float
        Height of the base frame origin above the world origin [m].
    reference_pose : tuple of 6 float
        Pose (eq. 19) at which each universal joint's zero angles point the leg along the
        joint frame's z axis (keeps the joints far from their gimbal singularity).
    """

    platform_mass: float = 8.0
    platform_radius: float = 0.30
    platform_thickness: float = 0.025
    cylinder_mass: float = 1.5
    cylinder_radius: float = 0.035
    cylinder_length: float = 0.30
    rod_mass: float = 0.4
    rod_radius: float = 0.0125
    rod_length: float = 0.35
    leg_length_offset: float = 0.35
    rotor_inertia: float = 2.0e-5
    screw_lead: float = 0.2 * INCH
    leg_damping: float = 30.0
    universal_damping: float = 0.0
    base_height: float = 1.0
    reference_pose: tuple = (0.0, 0.0, 17.0 * INCH, 0.0, 0.0, 0.0)

    def __post_init__(self):
        for name in ("platform_mass", "platform_radius", "platform_thickness", "cylinder_mass",
                     "cylinder_radius", "cylinder_length", "rod_mass", "rod_radius",
                     "rod_length", "leg_length_offset", "rotor_inertia", "screw_lead",
                     "base_height"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        for name in ("leg_damping", "universal_damping"):
            object.__setattr__(self, name,
                               check_positive(name, getattr(self, name), allow_zero=True))
        ref = as_vector("reference_pose", self.reference_pose, 6)
        if ref[2] <= 0.0:
            raise ValueError(f"reference_pose z must be > 0 (platform below the base), "
                             f"got {ref[2]!r}")
        object.__setattr__(self, "reference_pose", tuple(float(v) for v in ref))

    @property
    def gear_ratio(self) -> float:
        """Ballscrew ratio :math:`2\\pi/\\text{lead}` [rad/m]."""
        return 2.0 * np.pi / self.screw_lead

    @property
    def reflected_mass(self) -> float:
        """Rotor inertia reflected to the leg, :math:`J\\,\\rho^2` [kg]."""
        return self.rotor_inertia * self.gear_ratio**2


def pose_to_transform(pose) -> RigidTransform:
    """``X_BP`` of a pose (eq. 19 coordinates, eq. 17 orientation)."""
    a = as_vector("pose", pose, 6)
    return RigidTransform(RotationMatrix(rotation_matrix(a[3:])), a[:3])


def transform_to_pose(X_BP: RigidTransform) -> np.ndarray:
    """Inverse of :func:`pose_to_transform`: :math:`\\alpha = \\mathrm{atan2}(r_{21}, r_{11})`,
    :math:`\\beta = -\\mathrm{asin}(r_{31})`, :math:`\\gamma = \\mathrm{atan2}(r_{32}, r_{33})`."""
    R = X_BP.rotation().matrix()
    return np.concatenate([X_BP.translation(), _angles_from_matrix(R)])


def _angles_from_matrix(R):
    return np.array([np.arctan2(R[1, 0], R[0, 0]),
                     np.arctan2(-R[2, 0], np.hypot(R[2, 1], R[2, 2])),
                     np.arctan2(R[2, 1], R[2, 2])])


def _leg_names(i):
    n = i + 1
    return dict(frame=f"leg{n}_universal_frame", cylinder=f"leg{n}_cylinder",
                rod=f"leg{n}_rod", universal=f"leg{n}_universal",
                prismatic_frame=f"leg{n}_prismatic_frame", prismatic=f"leg{n}_prismatic",
                actuator=f"leg{n}_actuator")


def _universal_frame_rotation(geometry, params, i) -> RotationMatrix:
    q = leg_vectors(params.reference_pose, geometry)[i]
    return RotationMatrix.MakeFromOneVector(q / np.linalg.norm(q), 2)


def add_stewart_platform(builder: DiagramBuilder, geometry: StewartGeometry = SPBM_GEOMETRY, *,
                         time_step: float = 1e-3, parameters: StewartPlantParameters | None = None,
                         visual: bool = True) -> tuple[MultibodyPlant, SceneGraph]:
    """Add the SPBM as a discrete SAP ``MultibodyPlant`` (finalized) to ``builder``.

    Parameters
    ----------
    builder : DiagramBuilder
    geometry : StewartGeometry
        Attachment points (eqs. 1-4).
    time_step : float
        Discrete plant period [s], > 0 (ball constraints need the discrete SAP solver).
    parameters : StewartPlantParameters, optional
        Masses, inertias, actuator data; defaults documented in the module docstring.
    visual : bool
        Register illustration geometry (base plate, legs, platform) for Meshcat.  No collision
        geometry is registered: the mechanism is contact-free.

    Returns
    -------
    plant : MultibodyPlant
        Finalized; actuator i (``leg{i}_actuator``) drives leg i, in order.
    scene_graph : SceneGraph

    Notes
    -----
    Use :class:`StewartPlatform` to look up the bodies and joints and to set a state that
    satisfies the constraints from a pose.
    """
    if not isinstance(geometry, StewartGeometry):
        raise ValueError(f"geometry must be a StewartGeometry, got {type(geometry).__name__}")
    check_positive("time_step", time_step)
    p = StewartPlantParameters() if parameters is None else parameters
    if not isinstance(p, StewartPlantParameters):
        raise ValueError("parameters must be a StewartPlantParameters")
    config = MultibodyPlantConfig(time_step=float(time_step), discrete_contact_approximation="sap")
    plant, scene_graph = AddMultibodyPlant(config, builder)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -GRAVITY])

    X_WB = RigidTransform(_X_B_FLIP, [0.0, 0.0, p.base_height])
    base_frame = plant.AddFrame(FixedOffsetFrame("base_frame", plant.world_frame(), X_WB))
    platform = plant.AddRigidBody(
        "payload_platform",
        SpatialInertia.SolidCylinderWithMass(p.platform_mass, p.platform_radius,
                                             p.platform_thickness, [0.0, 0.0, 1.0]))
    cyl_inertia = SpatialInertia.SolidCylinderWithMassAboutEnd(
        p.cylinder_mass, p.cylinder_radius, p.cylinder_length, [0.0, 0.0, 1.0])
    rod_inertia = SpatialInertia.SolidCylinderWithMassAboutEnd(
        p.rod_mass, p.rod_radius, p.rod_length, [0.0, 0.0, -1.0])
    for i in range(6):
        nm = _leg_names(i)
        X_BU = RigidTransform(_universal_frame_rotation(geometry, p, i), geometry.base_points[i])
        U = plant.AddFrame(FixedOffsetFrame(nm["frame"], base_frame, X_BU))
        cyl = plant.AddRigidBody(nm["cylinder"], cyl_inertia)
        rod = plant.AddRigidBody(nm["rod"], rod_inertia)
        plant.AddJoint(UniversalJoint(nm["universal"], U, cyl.body_frame(),
                                      damping=p.universal_damping))
        F = plant.AddFrame(FixedOffsetFrame(nm["prismatic_frame"], cyl.body_frame(),
                                            RigidTransform([0.0, 0.0, p.leg_length_offset])))
        pris = plant.AddJoint(PrismaticJoint(nm["prismatic"], F, rod.body_frame(),
                                             [0.0, 0.0, 1.0], damping=p.leg_damping))
        act = plant.AddJointActuator(nm["actuator"], pris)
        act.set_default_rotor_inertia(p.rotor_inertia)
        act.set_default_gear_ratio(p.gear_ratio)
        plant.AddBallConstraint(rod, [0.0, 0.0, 0.0], platform, geometry.payload_points[i])
        if visual:
            plant.RegisterVisualGeometry(
                cyl, RigidTransform([0.0, 0.0, 0.5 * p.cylinder_length]),
                Cylinder(p.cylinder_radius, p.cylinder_length), nm["cylinder"],
                [0.25, 0.35, 0.6, 1.0])
            plant.RegisterVisualGeometry(
                rod, RigidTransform([0.0, 0.0, -0.5 * p.rod_length]),
                Cylinder(p.rod_radius, p.rod_length), nm["rod"], [0.75, 0.75, 0.75, 1.0])
            plant.RegisterVisualGeometry(rod, RigidTransform(), Sphere(1.6 * p.rod_radius),
                                         nm["rod"] + "_ball", [0.2, 0.2, 0.2, 1.0])
            plant.RegisterVisualGeometry(plant.world_body(), X_WB @ X_BU,
                                         Sphere(1.2 * p.cylinder_radius),
                                         nm["universal"] + "_housing", [0.2, 0.2, 0.2, 1.0])
    if visual:
        plant.RegisterVisualGeometry(
            plant.world_body(), X_WB @ RigidTransform([0.0, 0.0, -0.02]),
            Cylinder(geometry.base_radius + 0.05, 0.04), "base_platform", [0.45, 0.45, 0.5, 1.0])
        plant.RegisterVisualGeometry(platform, RigidTransform(),
                                     Cylinder(p.platform_radius, p.platform_thickness),
                                     "payload_platform", [0.8, 0.55, 0.2, 1.0])
    plant.Finalize()
    return plant, scene_graph


class StewartPlatform:
    """Handles and state utilities of a plant built by :func:`add_stewart_platform`.

    Looks the bodies and joints up by name, checks that the plant matches ``geometry`` and
    ``parameters``, and converts between the paper's pose coordinates
    :math:`a = (x, y, z, \\alpha, \\beta, \\gamma)` and the plant's 25 positions / 24
    velocities.

    Parameters
    ----------
    plant : MultibodyPlant
        Finalized plant from :func:`add_stewart_platform`.
    geometry : StewartGeometry
    parameters : StewartPlantParameters, optional

    Raises
    ------
    ValueError
        If a named element is missing or the universal-joint centres do not sit at the
        geometry's base points.
    """

    def __init__(self, plant: MultibodyPlant, geometry: StewartGeometry = SPBM_GEOMETRY,
                 parameters: StewartPlantParameters | None = None):
        if not plant.is_finalized():
            raise ValueError("plant must be finalized")
        self.plant = plant
        self.geometry = geometry
        self.parameters = StewartPlantParameters() if parameters is None else parameters
        try:
            self.base_frame = plant.GetFrameByName("base_frame")
            self.platform = plant.GetBodyByName("payload_platform")
            self.universal_joints = [plant.GetJointByName(_leg_names(i)["universal"])
                                     for i in range(6)]
            self.prismatic_joints = [plant.GetJointByName(_leg_names(i)["prismatic"])
                                     for i in range(6)]
            self.actuators = [plant.GetJointActuatorByName(_leg_names(i)["actuator"])
                              for i in range(6)]
            self.rods = [plant.GetBodyByName(_leg_names(i)["rod"]) for i in range(6)]
        except RuntimeError as err:
            raise ValueError(f"plant is not an SPBM plant from add_stewart_platform: {err}")
        scratch = plant.CreateDefaultContext()
        self._scratch = scratch
        self.X_WB = self.base_frame.CalcPoseInWorld(scratch)
        self._R_BU = []
        for i, uj in enumerate(self.universal_joints):
            X_BU = uj.frame_on_parent().CalcPose(scratch, self.base_frame)
            if np.linalg.norm(X_BU.translation() - geometry.base_points[i]) > 1e-9:
                raise ValueError(f"universal joint {i + 1} is not at base point {i + 1} of "
                                 "geometry (plant built with another geometry?)")
            self._R_BU.append(X_BU.rotation().matrix())
        offset = self.prismatic_joints[0].frame_on_parent().GetFixedPoseInBodyFrame()
        self.leg_length_offset = float(offset.translation()[2])
        if abs(self.leg_length_offset - self.parameters.leg_length_offset) > 1e-12:
            raise ValueError("parameters.leg_length_offset does not match the plant")
        nq = plant.num_positions()
        self.prismatic_position_indices = np.array([j.position_start() for j in
                                                    self.prismatic_joints])
        self.prismatic_velocity_indices = np.array([nq + j.velocity_start() for j in
                                                    self.prismatic_joints])
        self.platform_position_start = self.platform.floating_positions_start()
        self.platform_velocity_start = nq + self.platform.floating_velocities_start_in_v()
        act_idx = [a.input_start() for a in self.actuators]
        if act_idx != list(range(6)):
            raise ValueError("actuators must be the plant's actuation entries 0..5 in leg order")

    # ----------------------------------------------------------------------- state
    def set_pose(self, context, pose, pose_rate=None) -> None:
        """Set a plant state that satisfies all 18 constraints for a platform pose.

        Leg lengths come from the IK (eq. 16); the universal-joint angles
        :math:`\\theta_1 = \\mathrm{atan2}(-n_y, n_z)`, :math:`\\theta_2 = \\mathrm{asin}(n_x)`
        from the leg direction :math:`n` in the joint frame
        (:math:`R_x(\\theta_1)R_y(\\theta_2)e_z = n`); with ``pose_rate`` the velocities are
        the consistent ones (:math:`\\dot l = J_M^{-1}\\dot a`, joint rates from
        :math:`\\dot n`).

        Parameters
        ----------
        context : Context
            The plant's context.
        pose : array_like (6,)
        pose_rate : array_like (6,), optional
            :math:`\\dot a`; zero if omitted.
        """
        a = as_vector("pose", pose, 6)
        ad = np.zeros(6) if pose_rate is None else as_vector("pose_rate", pose_rate, 6)
        plant = self.plant
        X_BP = pose_to_transform(a)
        R_WB = self.X_WB.rotation()
        plant.SetFreeBodyPose(context, self.platform, self.X_WB @ X_BP)
        w_B = angular_velocity(a[3:], ad[3:])
        plant.SetFreeBodySpatialVelocity(context, self.platform,
                                         SpatialVelocity(R_WB @ w_B, R_WB @ ad[:3]))
        q = leg_vectors(a, self.geometry)
        Rp = X_BP.rotation().matrix() @ self.geometry.payload_points.T
        for i in range(6):
            qi = q[i]
            li = np.linalg.norm(qi)
            qdot = ad[:3] + np.cross(w_B, Rp[:, i])
            n = self._R_BU[i].T @ qi / li
            ndot = self._R_BU[i].T @ (qdot - qi * (qi @ qdot) / li**2) / li
            th1 = np.arctan2(-n[1], n[2])
            th2 = np.arcsin(np.clip(n[0], -1.0, 1.0))
            th1d = (n[1] * ndot[2] - n[2] * ndot[1]) / (n[1]**2 + n[2]**2)
            th2d = ndot[0] / np.cos(th2)
            self.universal_joints[i].set_angles(context, [th1, th2])
            self.universal_joints[i].set_angular_rates(context, [th1d, th2d])
            self.prismatic_joints[i].set_translation(context, li - self.leg_length_offset)
            self.prismatic_joints[i].set_translation_rate(context, qi @ qdot / li)

    def get_pose(self, context) -> tuple[np.ndarray, np.ndarray]:
        """Platform pose :math:`a` and pose rate :math:`\\dot a` (eq. 19) from a plant context."""
        X_BP = self.X_WB.inverse() @ self.plant.EvalBodyPoseInWorld(context, self.platform)
        a = transform_to_pose(X_BP)
        V = self.plant.EvalBodySpatialVelocityInWorld(context, self.platform)
        R_BW = self.X_WB.rotation().inverse()
        w_B = R_BW @ V.rotational()
        E = np.column_stack(_euler_axes(a[3:]))
        return a, np.concatenate([R_BW @ V.translational(), np.linalg.solve(E, w_B)])

    def leg_lengths(self, context) -> np.ndarray:
        """Actuator lengths (what the LDTs read) [m]."""
        return np.array([j.get_translation(context) for j in self.prismatic_joints]) \
            + self.leg_length_offset

    def constraint_gaps(self, context) -> np.ndarray:
        """Distance between each rod tip and its platform attachment point [m] (6,)."""
        X_WP = self.plant.EvalBodyPoseInWorld(context, self.platform)
        gaps = np.empty(6)
        for i, rod in enumerate(self.rods):
            tip = self.plant.EvalBodyPoseInWorld(context, rod).translation()
            gaps[i] = np.linalg.norm(tip - X_WP @ self.geometry.payload_points[i])
        return gaps

    # ----------------------------------------------------------------- projections
    def tree_velocity_map(self, pose) -> np.ndarray:
        """``(24, 6)`` matrix :math:`S` with :math:`v = S(a)\\,\\dot a` for constraint-consistent
        motions (plant velocities as a function of the pose rates)."""
        ctx = self._scratch
        S = np.empty((self.plant.num_velocities(), 6))
        for j in range(6):
            self.set_pose(ctx, pose, np.eye(6)[j])
            S[:, j] = self.plant.GetVelocities(ctx)
        return S

    def pose_space_mass_matrix(self, pose) -> np.ndarray:
        """Mass matrix in pose coordinates, :math:`M_a = S^T M S` (6, 6), with the actuators'
        reflected inertia included."""
        S = self.tree_velocity_map(pose)
        self.set_pose(self._scratch, pose)
        return S.T @ self.plant.CalcMassMatrix(self._scratch) @ S

    def leg_space_mass_matrix(self, pose) -> np.ndarray:
        """Mass matrix in leg-length coordinates, :math:`M_l = J_M^T M_a J_M` (6, 6)."""
        J = modified_jacobian(pose, self.geometry)
        return J.T @ self.pose_space_mass_matrix(pose) @ J

    def generalized_gravity(self, pose) -> np.ndarray:
        """Generalized gravity force on the pose coordinates, :math:`g_a = S^T \\tau_g` (6,),
        including the legs' weight."""
        S = self.tree_velocity_map(pose)
        self.set_pose(self._scratch, pose)
        return S.T @ self.plant.CalcGravityGeneralizedForces(self._scratch)

    def static_leg_forces(self, pose, external_generalized_force=None) -> np.ndarray:
        """Actuator forces holding ``pose`` at rest against gravity and an external load.

        .. math:: J_M^{-T}\\tau + g_a + w = 0 \\;\\Rightarrow\\;
                  \\tau = -J_M^{T}(g_a + w)
        """
        w = self.generalized_gravity(pose)
        if external_generalized_force is not None:
            w = w + as_vector("external_generalized_force", external_generalized_force, 6)
        K = modified_jacobian_inverse(pose, self.geometry)
        return -np.linalg.solve(K.T, w)

    def pd_equilibrium_pose(self, desired_pose, kp, external_generalized_force=None,
                            tol: float = 1e-12) -> np.ndarray:
        """Rest pose of the platform under the leg PD :math:`\\tau = K_p(l_d - l)`.

        Solves :math:`J_M^{-T}(a) K_p (l_d - l(a)) + g_a(a) + w = 0` for :math:`a`, starting
        from ``desired_pose`` (at rest the derivative term vanishes).

        Raises
        ------
        RuntimeError
            If the solver does not converge.
        """
        ad = as_vector("desired_pose", desired_pose, 6)
        K = as_gain_matrix("kp", kp, 6)
        ld = inverse_kinematics(ad, self.geometry)
        w = np.zeros(6) if external_generalized_force is None else \
            as_vector("external_generalized_force", external_generalized_force, 6)

        def residual(a):
            Ji = modified_jacobian_inverse(a, self.geometry)
            return Ji.T @ (K @ (ld - inverse_kinematics(a, self.geometry))) \
                + self.generalized_gravity(a) + w

        sol = root(residual, ad, method="hybr", tol=tol)
        if not sol.success:
            raise RuntimeError(f"PD equilibrium not found: {sol.message}")
        return sol.x


@functools.lru_cache(maxsize=2)
def _position_map(time_step: float):
    builder = DiagramBuilder()
    plant, _ = add_stewart_platform(builder, time_step=time_step, visual=False)
    return plant, StewartPlatform(plant), plant.CreateDefaultContext()


def stewart_positions(poses, time_step: float = 1e-3) -> np.ndarray:
    """Plant positions (N, 25) of the SPBM for platform poses (N, 6).

    Each row is the constraint-consistent state of :meth:`StewartPlatform.set_pose` (leg
    lengths from the IK, universal-joint angles from the leg directions): the plant state of
    a run, whose constraint gaps stay below 1e-7 m, up to those gaps.  For animations.
    """
    plant, platform, ctx = _position_map(float(time_step))
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    q = np.empty((poses.shape[0], plant.num_positions()))
    for k, a in enumerate(poses):
        platform.set_pose(ctx, a)
        q[k] = plant.GetPositions(ctx)
    return q


class LegLengthSensor(Diagram):
    """The six linear displacement transducers (LDTs): leg lengths and rates from the plant state.

    .. pydrake_system::

        name: LegLengthSensor
        input_ports:
        - plant_state
        output_ports:
        - leg_lengths
        - leg_velocities
        - leg_state

    .. math:: l_i = l_0 + s_i, \\qquad \\dot l_i = \\dot s_i

    with :math:`s_i` the prismatic translations and :math:`l_0` the leg length offset.
    ``leg_state`` is :math:`(l, \\dot l)` (12), the ``estimated_leg_state`` of the
    controllers.  The rates are exact (an ideal differentiator of the LDT signal).

    A diagram of three stateless Drake ``AffineSystem`` blocks, :math:`y = S x + y_0` with
    selection matrices S (one 1 per row), so evaluating the sensors costs no call into
    Python (they are read twice per plant step); the values are those of indexing the
    state and adding :math:`l_0`, exactly.

    Parameters
    ----------
    platform : StewartPlatform
    """

    def __init__(self, platform: StewartPlatform):
        super().__init__()
        if not isinstance(platform, StewartPlatform):
            raise ValueError("platform must be a StewartPlatform")
        nx = platform.plant.num_multibody_states()
        rows = np.arange(6)
        Sq = np.zeros((6, nx))
        Sq[rows, platform.prismatic_position_indices] = 1.0
        Sv = np.zeros((6, nx))
        Sv[rows, platform.prismatic_velocity_indices] = 1.0
        l0 = np.full(6, platform.leg_length_offset)
        builder = DiagramBuilder()
        blocks = {}
        for name, D, y0 in (("leg_lengths", Sq, l0), ("leg_velocities", Sv, np.zeros(6)),
                            ("leg_state", np.vstack([Sq, Sv]), np.r_[l0, np.zeros(6)])):
            n = D.shape[0]
            blocks[name] = builder.AddNamedSystem(name, AffineSystem(
                np.zeros((0, 0)), np.zeros((0, nx)), np.zeros(0), np.zeros((n, 0)), D, y0))
        first = True
        for name, block in blocks.items():
            if first:
                self._in_index = builder.ExportInput(block.get_input_port(), "plant_state")
                first = False
            else:
                builder.ConnectInput(self._in_index, block.get_input_port())
            builder.ExportOutput(block.get_output_port(), name)
        builder.BuildInto(self)
        self._in = self.get_input_port(self._in_index)
        self._lengths = self.GetOutputPort("leg_lengths")
        self._rates = self.GetOutputPort("leg_velocities")
        self._state = self.GetOutputPort("leg_state")

    def get_input_port_plant_state(self):
        return self._in

    def get_output_port_leg_lengths(self):
        return self._lengths

    def get_output_port_leg_velocities(self):
        return self._rates

    def get_output_port_leg_state(self):
        return self._state


def _quat_to_matrix(w, x, y, z):
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


class _PlatformStateReader(LeafSystem):
    """Common part: reads the platform's free-body state from ``plant_state``."""

    def __init__(self, platform: StewartPlatform):
        super().__init__()
        if not isinstance(platform, StewartPlatform):
            raise ValueError("platform must be a StewartPlatform")
        self._qs = platform.platform_position_start
        self._vs = platform.platform_velocity_start
        self._R_BW = platform.X_WB.rotation().inverse().matrix()
        self._p_WB = platform.X_WB.translation().copy()
        self._in = self.DeclareVectorInputPort("plant_state",
                                               platform.plant.num_multibody_states())

    def get_input_port_plant_state(self):
        return self._in

    def _platform_in_base(self, x):
        qs = self._qs
        q = x[qs:qs + 4] / np.linalg.norm(x[qs:qs + 4])
        R_BP = self._R_BW @ _quat_to_matrix(*q)
        p_BP = self._R_BW @ (x[qs + 4:qs + 7] - self._p_WB)
        return R_BP, p_BP


class PlatformPoseSensor(_PlatformStateReader):
    """Ground-truth platform pose (eq. 19 coordinates) and pose rate from the plant state.

    .. pydrake_system::

        name: PlatformPoseSensor
        input_ports:
        - plant_state
        output_ports:
        - pose
        - pose_rate

    Parameters
    ----------
    platform : StewartPlatform
    """

    def __init__(self, platform: StewartPlatform):
        super().__init__(platform)
        self._pose = self.DeclareVectorOutputPort("pose", 6, self._calc_pose)
        self._rate = self.DeclareVectorOutputPort("pose_rate", 6, self._calc_rate)

    def get_output_port_pose(self):
        return self._pose

    def get_output_port_pose_rate(self):
        return self._rate

    def _calc_pose(self, context, output: BasicVector):
        R, p = self._platform_in_base(self._in.Eval(context))
        out = output.get_mutable_value()
        out[:3] = p
        out[3:] = _angles_from_matrix(R)

    def _calc_rate(self, context, output: BasicVector):
        x = self._in.Eval(context)
        R, _ = self._platform_in_base(x)
        vs = self._vs
        w_B = self._R_BW @ x[vs:vs + 3]
        v_B = self._R_BW @ x[vs + 3:vs + 6]
        E = np.column_stack(_euler_axes(_angles_from_matrix(R)))
        out = output.get_mutable_value()
        out[:3] = v_B
        out[3:] = np.linalg.solve(E, w_B)


class _PayloadBase(_PlatformStateReader):
    def __init__(self, platform: StewartPlatform, mass: float, attachment_point):
        super().__init__(platform)
        self._mass = check_positive("mass", mass)
        self._p_PA = as_vector("attachment_point", attachment_point, 3)
        self._off_centre = bool(self._p_PA.any())
        self._weight = self._mass * GRAVITY
        self._e_zB_W = platform.X_WB.rotation().matrix()[:, 2].copy()   # +z_B in W (= -z_W)
        self._R_WB = platform.X_WB.rotation().matrix().copy()
        self._force = ExternallyAppliedSpatialForce()
        self._force.body_index = platform.platform.index()
        self._force.p_BoBq_B = self._p_PA
        self._zero3 = np.zeros(3)
        nv = platform.plant.num_velocities()
        self._v0 = platform.platform.floating_velocities_start_in_v()
        self._forces = self.DeclareAbstractOutputPort(
            "spatial_forces", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc_forces)
        self._generalized = self.DeclareVectorOutputPort("generalized_force", nv,
                                                         self._calc_generalized)
        self._tension = self.DeclareVectorOutputPort("tension", 1, self._calc_tension)

    @property
    def mass(self) -> float:
        return self._mass

    def get_output_port_spatial_forces(self):
        """``list[ExternallyAppliedSpatialForce]`` for the plant's ``applied_spatial_force``."""
        return self._forces

    def get_output_port_generalized_force(self):
        """The same load as generalized forces (nv) for ``applied_generalized_force``:
        :math:`(r_{PA}\\times F,\\ F)` on the platform's free-body velocities
        :math:`(\\omega_W, v_W)`, zero elsewhere.  Cheaper to evaluate than the abstract
        port; :func:`~drake_robctl.schemes.stewart.spbm_joint_space_loop` uses it."""
        return self._generalized

    def get_output_port_tension(self):
        """String tension [N] (1)."""
        return self._tension

    def _calc_tension(self, context, output: BasicVector):
        output.SetAtIndex(0, self.tension(context))

    def _calc_forces(self, context, output):
        f = self._force
        f.F_Bq_W = SpatialForce(self._zero3, self.tension(context) * self._e_zB_W)
        output.set_value([f])

    def _calc_generalized(self, context, output: BasicVector):
        F = self.tension(context) * self._e_zB_W
        out = output.get_mutable_value()
        out[:] = 0.0
        v0 = self._v0
        if self._off_centre:
            r = self._R_WB @ (self._platform_in_base(self._in.Eval(context))[0] @ self._p_PA)
            out[v0:v0 + 3] = np.cross(r, F)
        out[v0 + 3:v0 + 6] = F


class StringPayload(_PayloadBase):
    """The ~15 lb block of document 002 §5 lifted off a table by a string (vertical path).

    .. pydrake_system::

        name: StringPayload
        input_ports:
        - plant_state
        output_ports:
        - spatial_forces
        - generalized_force
        - tension

    The string, of stiffness :math:`k`, ties the block to the platform point A.  While the
    block rests on the table the string tension grows linearly with the string stretch; once
    it reaches the block's weight the block hangs from the platform (quasi-static: the
    block's own acceleration, below 0.1 % of g on the paper's paths, is neglected):

    .. math::

        T = m g\\, \\mathrm{clip}\\!\\left(\\frac{z_{lift} + \\delta - z_A}{\\delta}, 0, 1\\right),
        \\qquad \\delta = \\frac{m g}{k},

    applied at A along :math:`+z_B` (down).  :math:`z_A` is the attachment point's z in
    {B}; the block leaves the table at :math:`z_A = z_{lift}` going up and is set down there
    going down (no hysteresis).

    Parameters
    ----------
    platform : StewartPlatform
    mass : float
        Block mass [kg], > 0; default 15 lb.
    lift_height : float
        :math:`z_{lift}` [m], > 0; default 17 in.
    string_stiffness : float
        :math:`k` [N/m], > 0; default 2e4 N/m (about 1 m of 3 mm nylon cord), giving a
        3.3 mm take-up band for 15 lb.
    attachment_point : array_like (3,)
        :math:`{}^P r_A` [m]; default the platform centroid.
    """

    def __init__(self, platform: StewartPlatform, mass: float = PAYLOAD_MASS,
                 lift_height: float = 17.0 * INCH, string_stiffness: float = 2.0e4,
                 attachment_point=(0.0, 0.0, 0.0)):
        super().__init__(platform, mass, attachment_point)
        self._z_lift = check_positive("lift_height", lift_height)
        self._delta = self._weight / check_positive("string_stiffness", string_stiffness)

    @property
    def lift_height(self) -> float:
        return self._z_lift

    def tension(self, context) -> float:
        """String tension [N] for the platform state in ``context``."""
        R, p = self._platform_in_base(self._in.Eval(context))
        z_A = p[2] + R[2] @ self._p_PA
        s = (self._z_lift + self._delta - z_A) / self._delta
        return self._weight * min(1.0, max(0.0, s))


class TimedPayload(_PayloadBase):
    """The circle run's payload: the block's supports are removed at ``load_time``.

    .. pydrake_system::

        name: TimedPayload
        input_ports:
        - plant_state
        output_ports:
        - spatial_forces
        - generalized_force
        - tension

    .. math:: T(t) = m g\\, \\mathrm{clip}\\!\\left(\\frac{t - t_{load}}{t_r}, 0, 1\\right)
              \\quad (t_r = 0: \\text{a step at } t_{load}),

    applied at A along :math:`+z_B`.  The ``plant_state`` input is only read by
    :class:`StringPayload` and, for an off-centre attachment point, by the
    ``generalized_force`` output; otherwise it may be left unconnected.

    Parameters
    ----------
    platform : StewartPlatform
    mass : float
        [kg], > 0; default 15 lb.
    load_time : float
        [s], >= 0; default 10 s (document 002, circle case).
    rise_time : float
        [s], >= 0; default 0 (a step).
    attachment_point : array_like (3,)
    """

    def __init__(self, platform: StewartPlatform, mass: float = PAYLOAD_MASS,
                 load_time: float = 10.0, rise_time: float = 0.0,
                 attachment_point=(0.0, 0.0, 0.0)):
        super().__init__(platform, mass, attachment_point)
        self._t_load = check_positive("load_time", load_time, allow_zero=True)
        self._t_rise = check_positive("rise_time", rise_time, allow_zero=True)

    @property
    def load_time(self) -> float:
        return self._t_load

    def tension(self, context) -> float:
        """String tension [N] at the context's time."""
        t = context.get_time() - self._t_load
        if self._t_rise == 0.0:
            return self._weight if t >= 0.0 else 0.0
        return self._weight * min(1.0, max(0.0, t / self._t_rise))
