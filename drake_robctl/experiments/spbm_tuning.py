r"""The fixed-gain tuning procedure of document 002 §5, as a grid of simulated designs.

Document 002 tunes :math:`K_p, K_d` "by trial and error ... until the payload motion can be
completed with the least tracking errors possible under no payload".
:func:`tune_fixed_gains` runs that procedure on the Fig. 5 scheme
(:func:`~drake_robctl.schemes.stewart.spbm_joint_space_loop`); its result with the
default grid is :data:`~drake_robctl.schemes.stewart.FIXED_GAINS`.
"""

from __future__ import annotations

import itertools

from ..analysis.stewart_gains import leg_pd_gains, nominal_leg_mass
from ..analysis.stewart_tables import spbm_metrics
from ..planners.stewart_paths import VerticalPath
from ..schemes.stewart import path_kind, simulate_spbm, spbm_joint_space_loop, spbm_signals
from ..validation import check_positive

__all__ = ["tune_fixed_gains"]


def tune_fixed_gains(omegas=(2.0, 4.0, 6.0, 8.0, 10.0), zetas=(0.5, 0.7, 1.0, 1.4, 2.0), *,
                     leg_mass: float | None = None, path=None,
                     criterion: str = "max_error_z_in", tie_tolerance: float = 0.01,
                     preferred_zeta: float = 0.7, duration: float | None = None,
                     **scheme_kwargs):
    r"""The fixed-gain tuning procedure: least tracking error on the unloaded vertical path.

    For every :math:`(\omega_n, \zeta)` of the grid the gains are
    :func:`~drake_robctl.analysis.stewart_gains.leg_pd_gains` on the nominal leg inertia
    :math:`\hat m` (``leg_mass``),

    .. math:: K_p = \hat m\,\omega_n^2, \qquad K_d = 2\zeta\omega_n \hat m;

    the unloaded vertical up-and-down motion is simulated with each, and the pair with the
    least ``criterion`` (max ``|z error|`` by default) is kept.  The grid stops at the reference
    model's :math:`\omega = 10` rad/s (eq. 79), the closed-loop behaviour the paper asks for:
    with ideal sensing and no actuator limits in the model the unloaded error (the sag under
    the platform's own weight — eq. 40 has no gravity term) keeps falling as :math:`K_p`
    grows, so without a bound the "best" gains would be arbitrarily stiff.  For the same
    reason the damping hardly matters (< 0.1 % on the default grid): rows within
    ``tie_tolerance`` (relative) of the least error count as ties, broken in favour of the
    damping closest to ``preferred_zeta`` (the reference model's 0.7), then the smaller
    :math:`K_d`.

    Parameters
    ----------
    omegas, zetas : sequence of float
        Grid of :math:`\omega_n` [rad/s] and :math:`\zeta`.
    leg_mass : float, optional
        :math:`\hat m` [kg], > 0; default
        :func:`~drake_robctl.analysis.stewart_gains.nominal_leg_mass` () (≈ 38.9 kg).
    path : VerticalPath, optional
        Default ``VerticalPath()``.
    criterion : str
        A key of :func:`~drake_robctl.analysis.stewart_tables.spbm_metrics` to minimise.
    tie_tolerance : float
        Relative tolerance for ties, >= 0.
    preferred_zeta : float
        Tie-break target damping, > 0.
    duration : float, optional
        Simulated time of each design [s]; default the path's duration.
    **scheme_kwargs
        Forwarded to :func:`~drake_robctl.schemes.stewart.spbm_joint_space_loop`
        (there is no payload).

    Returns
    -------
    kp, kd : float
        The best pair.
    table : list of dict
        One row per grid point: ``omega``, ``zeta``, ``kp``, ``kd`` and the metrics.
    """
    m_hat = nominal_leg_mass() if leg_mass is None else check_positive("leg_mass", leg_mass)
    the_path = VerticalPath() if path is None else path
    scheme_kwargs = dict(scheme_kwargs, payload=None)
    table = []
    for w, z in itertools.product(omegas, zetas):
        kp, kd = leg_pd_gains(m_hat, w, z)
        scheme = spbm_joint_space_loop("fixed", the_path, kp=kp, kd=kd, **scheme_kwargs)
        logs = simulate_spbm(scheme, duration, record_gaps=False)
        row = dict(omega=float(w), zeta=float(z), kp=float(kp), kd=float(kd))
        row.update(spbm_metrics(spbm_signals(logs), path_kind(the_path)))
        table.append(row)
    check_positive("tie_tolerance", tie_tolerance, allow_zero=True)
    check_positive("preferred_zeta", preferred_zeta)
    least = min(r[criterion] for r in table)
    ties = [r for r in table if r[criterion] <= least * (1.0 + tie_tolerance)]
    best = min(ties, key=lambda r: (abs(r["zeta"] - preferred_zeta), r["kd"]))
    for r in table:
        r["selected"] = r is best
    return best["kp"], best["kd"], table
