"""One-joint servomechanism: a rotor on a vertical revolute joint, as a Drake ``MultibodyPlant``.

This is the controlled system of Gorez & Galardini (1991), Figs. 1-3 (document 003): a single
rotating inertia driven by a torque actuator, with optional viscous friction and an optional
restoring stiffness, i.e.

.. math::

    M \\ddot q + B \\dot q + K q = \\tau_m - \\tau_L ,

where ``M`` is ``inertia``, ``B`` is ``damping`` and ``K`` is ``stiffness`` (the paper's
``B`` and ``G``).  The joint axis is vertical (world ``z``) and the rotor's centre of mass lies on
the axis, so gravity produces no torque about the joint.  The load torque ``τ_L`` is applied
through the plant's ``applied_generalized_force`` input (with a minus sign).
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import RevoluteJoint, RevoluteSpring, SpatialInertia

from drake_robctl.validation import check_positive

__all__ = ["SERVO_JOINT_NAME", "SERVO_ACTUATOR_NAME", "SERVO_BODY_NAME", "make_servo_plant"]

SERVO_JOINT_NAME = "servo_joint"
SERVO_ACTUATOR_NAME = "servo_motor"
SERVO_BODY_NAME = "rotor"

# Geometry of the rotor used to build a physically valid spatial inertia: a solid cylinder of
# this mass whose radius is chosen so that its axial moment of inertia equals ``inertia``.
_ROTOR_MASS = 1.0  # kg
_ROTOR_LENGTH = 0.05  # m


def make_servo_plant(inertia: float, damping: float = 0.0, time_step: float = 0.0, *,
                     stiffness: float = 0.0) -> MultibodyPlant:
    """Build and finalize the one-joint servomechanism plant.

    The rotor is a solid cylinder (mass 1 kg, length 5 cm) whose radius
    :math:`R = \\sqrt{2 M / m}` gives the requested axial moment of inertia :math:`M`; it turns
    about the world ``z`` axis through its centre of mass, so gravity does no work on it.

    .. math::

        M \\ddot q + B \\dot q + K q = \\tau_m + \\tau_{applied}

    Parameters
    ----------
    inertia : float
        Moment of inertia ``M`` of the rotor about the joint axis [kg·m²], > 0.
    damping : float, optional
        Viscous friction ``B`` of the joint [N·m·s/rad], >= 0 (Drake ``RevoluteJoint`` damping).
    time_step : float, optional
        ``MultibodyPlant`` time step [s]; 0 (default) gives a continuous-time plant.
    stiffness : float, optional
        Restoring stiffness ``K`` [N·m/rad], >= 0, modelled by a Drake ``RevoluteSpring``
        with nominal angle 0 (the paper's restoring effort ``G q``).

    Returns
    -------
    MultibodyPlant
        A finalized plant with one revolute joint ``"servo_joint"`` (state ``[q, q̇]``), one
        actuator ``"servo_motor"`` (input port ``actuation``) and no geometry.  Add it to a
        diagram with ``builder.AddSystem(plant)``.

    Raises
    ------
    ValueError
        If ``inertia`` <= 0, ``damping`` < 0, ``stiffness`` < 0 or ``time_step`` < 0.
    """
    inertia = check_positive("inertia", inertia)
    damping = check_positive("damping", damping, allow_zero=True)
    stiffness = check_positive("stiffness", stiffness, allow_zero=True)
    time_step = check_positive("time_step", time_step, allow_zero=True)

    plant = MultibodyPlant(time_step=time_step)
    radius = float(np.sqrt(2.0 * inertia / _ROTOR_MASS))
    spatial_inertia = SpatialInertia.SolidCylinderWithMass(
        _ROTOR_MASS, radius, _ROTOR_LENGTH, np.array([0.0, 0.0, 1.0]))
    rotor = plant.AddRigidBody(SERVO_BODY_NAME, spatial_inertia)
    joint = plant.AddJoint(RevoluteJoint(
        SERVO_JOINT_NAME, plant.world_frame(), rotor.body_frame(),
        np.array([0.0, 0.0, 1.0]), damping))
    plant.AddJointActuator(SERVO_ACTUATOR_NAME, joint)
    if stiffness > 0.0:
        plant.AddForceElement(RevoluteSpring(joint, 0.0, stiffness))
    plant.Finalize()
    return plant
