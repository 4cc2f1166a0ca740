r"""The design rule of the SPBM's fixed leg gains: a second-order loop on the leg inertia.

Document 002 tunes the fixed :math:`K_p, K_d` of eq. (40) "by trial and error"; the library
replaces the trial and error by a grid of closed-loop designs on the nominal leg inertia
:math:`\hat m` (:func:`nominal_leg_mass`),

.. math:: K_p = \hat m\,\omega_n^2, \qquad K_d = 2\zeta\omega_n \hat m

(:func:`leg_pd_gains`), simulated by
:func:`~drake_robctl.experiments.spbm_tuning.tune_fixed_gains`.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from ..kinematics.stewart import SPBM_GEOMETRY, StewartGeometry
from ..planners.stewart_paths import VerticalPath
from ..plants.stewart import StewartPlantParameters, StewartPlatform, add_stewart_platform
from ..validation import check_positive

__all__ = ["nominal_leg_mass", "leg_pd_gains"]


def nominal_leg_mass(pose=None, geometry: StewartGeometry = SPBM_GEOMETRY,
                     parameters: StewartPlantParameters | None = None) -> float:
    """Mean diagonal of the leg-space mass matrix :math:`M_l = J_M^T S^T M S J_M` [kg].

    Evaluated at ``pose`` (default: the vertical path's start, z = 19.7 in); includes the
    reflected rotor inertia, the legs and the platform.
    """
    builder = DiagramBuilder()
    plant, _ = add_stewart_platform(builder, geometry, parameters=parameters, visual=False)
    platform = StewartPlatform(plant, geometry, parameters)
    a = VerticalPath().evaluate(0.0)[0] if pose is None else pose
    return float(np.mean(np.diag(platform.leg_space_mass_matrix(a))))


def leg_pd_gains(leg_mass: float, omega: float, zeta: float) -> tuple[float, float]:
    r"""Leg PD gains placing the poles of :math:`\hat m\ddot e + K_d\dot e + K_p e = 0`.

    .. math:: K_p = \hat m\,\omega_n^2, \qquad K_d = 2\zeta\omega_n \hat m

    Parameters
    ----------
    leg_mass : float
        :math:`\hat m` [kg], > 0.
    omega : float
        :math:`\omega_n` [rad/s], > 0.
    zeta : float
        :math:`\zeta`, > 0.

    Returns
    -------
    kp, kd : float
        [N/m], [N·s/m].
    """
    m = check_positive("leg_mass", leg_mass)
    w = check_positive("omega", omega)
    z = check_positive("zeta", zeta)
    return m * w**2, 2.0 * z * w * m
