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

from ..kinematics.stewart import (
    INCH,
    SPBM_GEOMETRY,
    StewartGeometry,
    generalized_force_from_wrench,
)
from ..planners.stewart_paths import VerticalPath
from ..plants.stewart import (
    GRAVITY,
    StewartPlantParameters,
    StewartPlatform,
    add_stewart_platform,
)
from ..validation import check_positive

__all__ = [
    "EQ78_UNIT_READINGS",
    "PAPER_EQ78_GAINS",
    "eq78_readings",
    "leg_loop_poles",
    "leg_pd_gains",
    "nominal_leg_mass",
    "static_sag_in",
]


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


def static_sag_in(kp: float, pose=None, payload_mass: float = 0.0,
                  geometry: StewartGeometry = SPBM_GEOMETRY,
                  parameters: StewartPlantParameters | None = None) -> float:
    r"""Static z error [in] of the leg PD :math:`\tau = k_p(l_d - l)` holding ``pose``.

    The rest pose of
    :meth:`~drake_robctl.plants.stewart.StewartPlatform.pd_equilibrium_pose` under gravity
    and, if ``payload_mass`` [kg] > 0, the block hanging from the centroid (along
    :math:`+z_B`); returned as desired − actual z (negative: below the desired pose).
    ``pose`` defaults to the vertical path's top, z = 14.5 in (the loaded dwell).
    """
    builder = DiagramBuilder()
    plant, _ = add_stewart_platform(builder, geometry, parameters=parameters, visual=False)
    platform = StewartPlatform(plant, geometry, parameters)
    a = np.array(VerticalPath().evaluate(VerticalPath().travel_time)[0] if pose is None
                 else pose, dtype=float)
    w = None
    if payload_mass > 0.0:
        w = generalized_force_from_wrench(a, [0.0, 0.0, payload_mass * GRAVITY])
    rest = platform.pd_equilibrium_pose(a, check_positive("kp", kp), w)
    return float((a[2] - rest[2]) / INCH)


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


#: Eq. (78) of document 002 as printed (units not printed): :math:`K_p = 2.68646\,I_6`,
#: :math:`K_d = 80.5\,I_6`.
PAPER_EQ78_GAINS = (2.68646, 80.5)

_LBF = 0.45359237 * 9.80665          # pound-force [N]
_IN = 0.0254                         # inch [m]

#: Readings of the units of eq. (78): name -> (factor to N/m for Kp, factor to N·s/m for Kd);
#: ``"per kg of leg mass"`` is resolved with :math:`\hat m` in :func:`eq78_readings`.
EQ78_UNIT_READINGS = {
    "N/m, N·s/m": (1.0, 1.0),
    "lbf/in, lbf·s/in": (_LBF / _IN, _LBF / _IN),
    "N/mm, N·s/mm (= kN/m)": (1.0e3, 1.0e3),
    "lbf/mil, lbf·s/mil": (_LBF / (1e-3 * _IN), _LBF / (1e-3 * _IN)),
    "per kg of leg mass (1/s², 1/s)": (None, None),
}


def leg_loop_poles(kp: float, kd: float, leg_mass: float) -> dict:
    r"""The leg loop :math:`\hat m\ddot e + K_d\dot e + K_p e = 0` of a gain pair.

    Returns
    -------
    dict
        ``omega_n`` [rad/s] :math:`=\sqrt{K_p/\hat m}`, ``zeta``
        :math:`= K_d/(2\sqrt{K_p\hat m})`, ``poles`` (2,) [1/s] and ``slow_time_constant``
        [s] (:math:`-1/\max\mathrm{Re}\,p`; :math:`\to K_d/K_p` for :math:`\zeta\gg 1`).
    """
    m = check_positive("leg_mass", leg_mass)
    kp = check_positive("kp", kp)
    kd = check_positive("kd", kd, allow_zero=True)
    poles = np.roots([m, kd, kp])
    return {"omega_n": float(np.sqrt(kp / m)), "zeta": float(kd / (2.0 * np.sqrt(kp * m))),
            "poles": poles, "slow_time_constant": float(-1.0 / np.max(poles.real))}


def eq78_readings(leg_mass: float | None = None, payload_mass: float | None = None) -> dict:
    r"""What eq. (78) means in each reading of its units (:data:`EQ78_UNIT_READINGS`).

    Any reading with one force and one length unit and seconds keeps
    :math:`K_d/K_p = 80.5/2.68646 = 29.97` s, so whatever the units the loop is
    overdamped (:math:`\zeta \gg 1` unless :math:`K_p < K_d^2/4\hat m`) with a slow pole at
    :math:`\approx -K_p/K_d = -0.0334` s⁻¹: a 30 s time constant of the response to a load
    step.  Only the stiffness :math:`K_p` (the static sag) depends on the reading.

    Parameters
    ----------
    leg_mass : float, optional
        :math:`\hat m` [kg]; default :func:`nominal_leg_mass` ().
    payload_mass : float, optional
        [kg]; if given, the static z errors at the top of the vertical path
        (:func:`static_sag_in`) without and with that payload are added as
        ``sag_unloaded_in``, ``sag_loaded_in`` (paper, fixed gains, full payload: −0.475 in).

    Returns
    -------
    dict
        reading -> ``kp`` [N/m], ``kd`` [N·s/m] and :func:`leg_loop_poles`.
    """
    m = nominal_leg_mass() if leg_mass is None else check_positive("leg_mass", leg_mass)
    kp78, kd78 = PAPER_EQ78_GAINS
    out = {}
    for name, (fp, fd) in EQ78_UNIT_READINGS.items():
        fp, fd = (m, m) if fp is None else (fp, fd)
        row = {"kp": kp78 * fp, "kd": kd78 * fd}
        row.update(leg_loop_poles(row["kp"], row["kd"], m))
        if payload_mass is not None:
            row["sag_unloaded_in"] = static_sag_in(row["kp"])
            row["sag_loaded_in"] = static_sag_in(row["kp"], payload_mass=payload_mass)
        out[name] = row
    return out
