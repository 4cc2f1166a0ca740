"""Unimation Puma 560 as data: Corke's ``mdl_puma560`` (standard DH, base height 0).

Every number comes from Peter Corke's Robotics Toolbox model ``mdl_puma560`` (MATLAB) /
``models/DH/Puma560.py`` (Python), as tabulated in ``SPEC.md``.  SI units: metres,
radians, kilograms, kg·m².  ``Jm`` is the motor (rotor) inertia referred to the motor side,
``G`` the gear ratio (motor turns per joint turn, signed), ``B`` the viscous friction at the
motor, ``Tc`` the Coulomb friction (positive, negative direction) at the motor.  At the joint:
reflected rotor inertia ``Jm·G²``, viscous friction ``B·G²``, Coulomb friction ``Tc·|G|``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["DHLink", "PUMA560_LINKS", "NAMED_POSES", "JOINT_LIMITS", "GRAVITY", "qz", "qr", "qs", "qn"]


@dataclass(frozen=True)
class DHLink:
    """One link of a standard-DH serial chain with its rigid-body and drive data.

    Attributes
    ----------
    d, a, alpha : float
        DH parameters (m, m, rad); the joint variable is theta (revolute).
    mass : float
        Link mass (kg).
    com : tuple of 3 float
        Centre of mass in the link's DH frame (m).
    inertia : tuple of 3 float
        Principal moments (Ixx, Iyy, Izz) about the COM, axes parallel to the DH frame (kg·m²).
    Jm : float
        Rotor inertia at the motor (kg·m²).
    G : float
        Gear ratio (signed).
    B : float
        Viscous friction at the motor (N·m·s/rad).
    Tc : tuple of 2 float
        Coulomb friction at the motor for positive and negative motion (N·m).
    """

    d: float
    a: float
    alpha: float
    mass: float
    com: tuple[float, float, float]
    inertia: tuple[float, float, float]
    Jm: float
    G: float
    B: float
    Tc: tuple[float, float]

    @property
    def reflected_inertia(self) -> float:
        """Rotor inertia seen at the joint, ``Jm·G²`` (kg·m²)."""
        return self.Jm * self.G**2

    @property
    def joint_viscous_friction(self) -> float:
        """Viscous friction seen at the joint, ``B·G²`` (N·m·s/rad)."""
        return self.B * self.G**2

    @property
    def joint_coulomb_friction(self) -> tuple[float, float]:
        """Coulomb friction seen at the joint, ``Tc·|G|`` (N·m), for +/- motion."""
        return (self.Tc[0] * abs(self.G), self.Tc[1] * abs(self.G))


_PI_2 = np.pi / 2

PUMA560_LINKS: tuple[DHLink, ...] = (
    DHLink(0.0, 0.0, _PI_2, 0.0, (0.0, 0.0, 0.0), (0.0, 0.35, 0.0),
           200e-6, -62.6111, 1.48e-3, (0.395, -0.435)),
    DHLink(0.0, 0.4318, 0.0, 17.4, (-0.3638, 0.006, 0.2275), (0.13, 0.524, 0.539),
           200e-6, 107.815, 0.817e-3, (0.126, -0.071)),
    DHLink(0.15005, 0.0203, -_PI_2, 4.8, (-0.0203, -0.0141, 0.070), (0.066, 0.086, 0.0125),
           200e-6, -53.7063, 1.38e-3, (0.132, -0.105)),
    DHLink(0.4318, 0.0, _PI_2, 0.82, (0.0, 0.019, 0.0), (1.8e-3, 1.3e-3, 1.8e-3),
           33e-6, 76.0364, 71.2e-6, (11.2e-3, -16.9e-3)),
    DHLink(0.0, 0.0, -_PI_2, 0.34, (0.0, 0.0, 0.0), (0.3e-3, 0.4e-3, 0.3e-3),
           33e-6, 71.923, 82.6e-6, (9.26e-3, -14.5e-3)),
    DHLink(0.0, 0.0, 0.0, 0.09, (0.0, 0.0, 0.032), (0.15e-3, 0.15e-3, 0.04e-3),
           33e-6, 76.686, 36.7e-6, (3.96e-3, -10.5e-3)),
)

#: Gravity acceleration magnitude (m/s²), acting along -z of the base frame.
GRAVITY = 9.81

#: Named configurations (rad): zero angle, ready (arm up), stretch, nominal (dextrous).
qz = np.zeros(6)
qr = np.array([0.0, _PI_2, -_PI_2, 0.0, 0.0, 0.0])
qs = np.array([0.0, 0.0, -_PI_2, 0.0, 0.0, 0.0])
qn = np.array([0.0, np.pi / 4, np.pi, 0.0, np.pi / 4, 0.0])
NAMED_POSES: dict[str, np.ndarray] = {"qz": qz, "qr": qr, "qs": qs, "qn": qn}

#: Joint limits (rad), shape (6, 2): lower, upper.
JOINT_LIMITS = np.deg2rad(np.array([
    [-160.0, 160.0],
    [-45.0, 225.0],
    [-225.0, 45.0],
    [-110.0, 170.0],
    [-100.0, 100.0],
    [-266.0, 266.0],
]))
