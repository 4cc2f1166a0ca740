"""Sensitivity of a P-D servomechanism with a disturbance observer (Gorez & Galardini 1991).

Document 003, section "Control with disturbance observer" and "Sensitivity analysis"
(eqs. 5-12, Figs. 3, 5, 6).

The scheme (paper Fig. 3)
-------------------------
The servomechanism :math:`M\\ddot q + B\\dot q + Kq = \\tau - \\tau_L` is driven through a
final control element of gain :math:`\\hat M` (the inertia estimate).  The P-D controller computes
the *basic control variable* (an acceleration) :math:`a = C(s)(q_d - q)` with
:math:`C(s) = \\omega_n^2 + 2\\zeta\\omega_n s` (eq. 6); the disturbance observer is a plain
integrator model driven by :math:`a`, whose output :math:`v` is compared with the measured
velocity; the residual is amplified by :math:`S = \\omega_r` (eq. 6) and added to :math:`a`:

.. math::

    \\dot v = a, \\qquad r = v - \\dot q, \\qquad
    \\tau = \\hat M\\,(a + \\omega_r r) .

With :math:`G = G_s = 1/s` (eq. 5) the nominal tracking and regulation transfer functions are
(eqs. 7-8)

.. math::

    \\hat F_t(s) = \\frac{\\omega_n^2 + 2\\zeta\\omega_n s}{s^2 + 2\\zeta\\omega_n s + \\omega_n^2},
    \\qquad
    \\hat F_r(s) = \\frac{1}{s^2 + 2\\zeta\\omega_n s + \\omega_n^2}\\,\\frac{s}{s + \\omega_r},

where :math:`\\hat F_r` maps the *equivalent input disturbance* :math:`u_p` (an acceleration,
:math:`u_p = -\\tau_L/\\hat M`) to :math:`q`.

Model mismatch (eqs. 9-12)
--------------------------
Eliminating :math:`v` and :math:`r` from the equations above gives, for any
:math:`M, B, K`,

.. math::

    P_c(s)\\,q = (s + \\omega_r)\\,C(s)\\,q_d + s\\,u_p, \\qquad
    P_c(s) = (s + \\omega_r)(s^2 + 2\\zeta\\omega_n s + \\omega_n^2)
             + s\\,(\\delta s^2 + \\beta\\omega_n s + \\gamma\\omega_n^2),

with the adimensional mismatch coefficients (eqs. 11-12)

.. math::

    \\delta = \\frac{M - \\hat M}{\\hat M}, \\qquad
    \\beta = \\frac{B}{\\hat M\\,\\omega_n}, \\qquad
    \\gamma = \\frac{K}{\\hat M\\,\\omega_n^2} .

So :math:`F_t = F_c \\hat F_t` and :math:`F_r = F_c \\hat F_r` with the common factor
:math:`F_c = (s+\\omega_r)(s^2+2\\zeta\\omega_n s+\\omega_n^2)/P_c(s)` (eq. 9).  In the variable
:math:`s/\\omega_n` and with :math:`W = \\omega_r/\\omega_n` the polynomial is

.. math::

    (1+\\delta)\\,\\sigma^3 + (2\\zeta + W + \\beta)\\,\\sigma^2
    + (1 + 2\\zeta W + \\gamma)\\,\\sigma + W ,

and Routh-Hurwitz gives stability iff (paper, after eq. 12)

.. math::

    \\delta > -1,\\qquad \\gamma > -1 - 2\\zeta W,\\qquad
    \\delta < 2\\zeta W + 2\\zeta(2\\zeta+\\beta) + \\gamma + (1+\\gamma)(2\\zeta+\\beta)/W .

(The last one is :math:`a_2 a_1 > a_3 a_0`; :math:`a_2 > 0` then follows.)

Polynomials are numpy coefficient arrays in descending powers.  The transfer functions of
eqs. 7-9 are in :mod:`drake_robctl.analysis.dob_transfer_functions` (SciPy's signal module is
imported only there).

Metrics (experiment ``dob-sensitivity``)
----------------------------------------
*Damping ratio* of a root :math:`s_i = \\sigma_i + j\\omega_i`: :math:`-\\sigma_i/|s_i|` (1 for a
negative real root).  *Time constant* of a root: :math:`-1/\\sigma_i` (infinite when
:math:`\\sigma_i \\ge 0`); the time constant of a system is the largest over its roots.
:func:`min_damping` is the smallest damping ratio over all roots of :math:`P_c` over the grid;
:func:`max_time_constant_ratio` is the largest ratio, over the grid, of the perturbed system's
time constant to that of the nominal :math:`P_c` (:math:`\\delta=\\beta=\\gamma=0`) at the same
:math:`W` and :math:`\\zeta` (``reference="nominal"``), or to that of the nominal servo
polynomial :math:`s^2+2\\zeta\\omega_n s+\\omega_n^2` (``reference="servo"``, the response of
eq. 7).  Both Figs. 5-6 are for :math:`\\zeta = 1`, :math:`\\gamma = 0`; Fig. 5 varies
:math:`\\delta\\in[-0.5, 1]` (i.e. :math:`\\hat M/2 \\le M \\le 2\\hat M`) and
:math:`W\\in[0.5, 4]` with no friction (:math:`\\beta=0`); Fig. 6 ("envelopes of root-loci with
respect to δ in the same range and [a symbol lost in the scan] in the range (0, 1)") is read here
as also sweeping :math:`\\beta\\in[0, 1]`, the only coefficient left free.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import permutations

import numpy as np

from drake_robctl.validation import as_vector, check_finite, check_positive

__all__ = [
    "PAPER_DELTA_RANGE",
    "PAPER_BANDWIDTH_RATIO_RANGE",
    "PAPER_BETA_RANGE",
    "PAPER_ZETA",
    "PAPER_GAMMA",
    "MismatchCoefficients",
    "StabilityBounds",
    "SensitivityGrid",
    "mismatch_coefficients",
    "servo_polynomial",
    "characteristic_polynomial",
    "characteristic_roots",
    "routh_table",
    "routh_hurwitz_stable",
    "stability_bounds",
    "is_stable_by_bounds",
    "damping_ratios",
    "time_constants",
    "root_loci",
    "sensitivity_grid",
    "min_damping",
    "max_time_constant_ratio",
    "grid_axis",
]

#: Inertia mismatch range of Figs. 5-6: M̂/2 <= M <= 2 M̂.
PAPER_DELTA_RANGE = (-0.5, 1.0)
#: Observer bandwidth ratio W = ωr/ωn range of Fig. 5.
PAPER_BANDWIDTH_RATIO_RANGE = (0.5, 4.0)
#: Friction coefficient range swept by Fig. 6 (our reading of the scanned text).
PAPER_BETA_RANGE = (0.0, 1.0)
#: Nominal damping factor of Figs. 5-6.
PAPER_ZETA = 1.0
#: Stiffness mismatch of Figs. 5-6.
PAPER_GAMMA = 0.0

_REFERENCES = ("nominal", "servo")


# ----------------------------------------------------------------------------------------------
# Parameters and the characteristic polynomial
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class MismatchCoefficients:
    """Adimensional model-mismatch coefficients of eqs. 11-12.

    Attributes
    ----------
    delta : float
        Inertia error :math:`(M - \\hat M)/\\hat M`.
    beta : float
        Viscous friction :math:`B/(\\hat M\\omega_n)`.
    gamma : float
        Restoring stiffness :math:`K/(\\hat M\\omega_n^2)`.
    """

    delta: float
    beta: float
    gamma: float


def mismatch_coefficients(inertia: float, inertia_estimate: float, omega_n: float,
                          damping: float = 0.0, stiffness: float = 0.0) -> MismatchCoefficients:
    """Compute δ, β, γ (eqs. 11-12) from the physical parameters.

    .. math::

        \\delta = \\frac{M-\\hat M}{\\hat M},\\quad \\beta = \\frac{B}{\\hat M\\omega_n},\\quad
        \\gamma = \\frac{K}{\\hat M\\omega_n^2}

    Parameters
    ----------
    inertia : float
        True inertia ``M`` [kg·m²], > 0.
    inertia_estimate : float
        Inertia ``M̂`` used by the controller (gain of the final control element), > 0.
    omega_n : float
        Nominal closed-loop natural frequency [rad/s], > 0.
    damping : float, optional
        Viscous friction ``B`` [N·m·s/rad] (any sign accepted, finite).
    stiffness : float, optional
        Restoring stiffness ``K`` [N·m/rad] (any sign accepted, finite).

    Raises
    ------
    ValueError
        If ``inertia``, ``inertia_estimate`` or ``omega_n`` is not > 0, or a value is not finite.
    """
    inertia = check_positive("inertia", inertia)
    inertia_estimate = check_positive("inertia_estimate", inertia_estimate)
    omega_n = check_positive("omega_n", omega_n)
    check_finite("damping", damping)
    check_finite("stiffness", stiffness)
    return MismatchCoefficients(
        delta=(inertia - inertia_estimate) / inertia_estimate,
        beta=float(damping) / (inertia_estimate * omega_n),
        gamma=float(stiffness) / (inertia_estimate * omega_n ** 2),
    )


def servo_polynomial(omega_n: float, zeta: float) -> np.ndarray:
    """Coefficients of the nominal servo polynomial :math:`s^2 + 2\\zeta\\omega_n s + \\omega_n^2`."""
    return np.array([1.0, 2.0 * zeta * omega_n, omega_n ** 2])


def _check_servo(omega_n, zeta):
    """``omega_n`` and ``zeta``, each checked > 0."""
    return check_positive("omega_n", omega_n), check_positive("zeta", zeta)


def characteristic_polynomial(zeta: float, bandwidth_ratio: float, delta: float = 0.0,
                              beta: float = 0.0, gamma: float = 0.0, *,
                              omega_n: float = 1.0) -> np.ndarray:
    """Coefficients of :math:`P_c(s)` (eq. 10), descending powers of ``s``.

    .. math::

        P_c(s) = (s+\\omega_r)(s^2+2\\zeta\\omega_n s+\\omega_n^2)
                 + s(\\delta s^2 + \\beta\\omega_n s + \\gamma\\omega_n^2),
        \\qquad \\omega_r = W\\omega_n

    Parameters
    ----------
    zeta : float
        Nominal damping factor ζ, > 0.
    bandwidth_ratio : float
        :math:`W = \\omega_r/\\omega_n`, > 0.
    delta, beta, gamma : float
        Mismatch coefficients (eqs. 11-12), finite.
    omega_n : float, optional
        Natural frequency; the default 1 gives the polynomial in :math:`s/\\omega_n`.

    Returns
    -------
    numpy.ndarray
        ``[1 + δ, (2ζ + W + β)ωn, (1 + 2ζW + γ)ωn², W ωn³]``.

    Raises
    ------
    ValueError
        If ``zeta``, ``bandwidth_ratio`` or ``omega_n`` is not > 0 or a coefficient not finite.
    """
    omega_n, zeta = _check_servo(omega_n, zeta)
    w = check_positive("bandwidth_ratio", bandwidth_ratio)
    check_finite("delta", delta)
    check_finite("beta", beta)
    check_finite("gamma", gamma)
    return np.array([
        1.0 + delta,
        (2.0 * zeta + w + beta) * omega_n,
        (1.0 + 2.0 * zeta * w + gamma) * omega_n ** 2,
        w * omega_n ** 3,
    ])


def characteristic_roots(zeta: float, bandwidth_ratio: float, delta: float = 0.0,
                         beta: float = 0.0, gamma: float = 0.0, *,
                         omega_n: float = 1.0) -> np.ndarray:
    """Roots of :math:`P_c(s)` (see :func:`characteristic_polynomial`), complex array of 3."""
    return np.roots(characteristic_polynomial(zeta, bandwidth_ratio, delta, beta, gamma,
                                              omega_n=omega_n)).astype(complex)


# ----------------------------------------------------------------------------------------------
# Stability
# ----------------------------------------------------------------------------------------------

def routh_table(coefficients) -> np.ndarray:
    """Routh array of a real polynomial (descending coefficients).

    Row ``i`` holds the usual Routh entries; row ``i+2`` is built from rows ``i, i+1``

    .. math::

        r_{i+2,j} = \\frac{r_{i+1,0}\\,r_{i,j+1} - r_{i,0}\\,r_{i+1,j+1}}{r_{i+1,0}} .

    A zero pivot (first-column entry) cannot be continued: the remaining rows are NaN (the
    polynomial is then not strictly Hurwitz).

    Returns
    -------
    numpy.ndarray
        Shape ``(degree + 1, ceil((degree + 1)/2))``.

    Raises
    ------
    ValueError
        If the polynomial has degree < 1, a zero leading coefficient or non-finite entries.
    """
    c = as_vector("coefficients", coefficients)
    if c.size < 2 or c[0] == 0.0:
        raise ValueError("coefficients must describe a polynomial of degree >= 1 with a "
                         "non-zero leading coefficient")
    n_rows = c.size
    n_cols = (c.size + 1) // 2
    table = np.zeros((n_rows, n_cols))
    table[0, : c[0::2].size] = c[0::2]
    table[1, : c[1::2].size] = c[1::2]
    for i in range(2, n_rows):
        pivot = table[i - 1, 0]
        if pivot == 0.0 or not np.isfinite(pivot):
            table[i:, :] = np.nan
            break
        for j in range(n_cols - 1):
            table[i, j] = (pivot * table[i - 2, j + 1] - table[i - 2, 0] * table[i - 1, j + 1]) / pivot
    return table


def routh_hurwitz_stable(coefficients) -> bool:
    """True iff every first-column entry of the Routh table is non-zero with the same sign."""
    first = routh_table(coefficients)[:, 0]
    if not np.all(np.isfinite(first)) or np.any(first == 0.0):
        return False
    return bool(np.all(first > 0.0) or np.all(first < 0.0))


@dataclass(frozen=True)
class StabilityBounds:
    """Routh-Hurwitz bounds on the mismatch coefficients (paper, after eq. 12).

    Attributes
    ----------
    delta_min : float
        −1 (no inertia).
    delta_max : float
        :math:`2\\zeta W + 2\\zeta(2\\zeta+\\beta) + \\gamma + (1+\\gamma)(2\\zeta+\\beta)/W`.
    gamma_min : float
        :math:`-1 - 2\\zeta W` (negative stiffness cancelling the servo stiffness).
    """

    delta_min: float
    delta_max: float
    gamma_min: float


def stability_bounds(zeta: float, bandwidth_ratio: float, beta: float = 0.0,
                     gamma: float = 0.0) -> StabilityBounds:
    """Routh-Hurwitz bounds on δ and γ for given ζ, W, β, γ.

    .. math::

        -1 < \\delta < 2\\zeta W + 2\\zeta(2\\zeta+\\beta) + \\gamma + \\frac{(1+\\gamma)(2\\zeta+\\beta)}{W},
        \\qquad \\gamma > -1 - 2\\zeta W

    Raises
    ------
    ValueError
        If ``zeta`` or ``bandwidth_ratio`` is not > 0.
    """
    zeta = check_positive("zeta", zeta)
    w = check_positive("bandwidth_ratio", bandwidth_ratio)
    check_finite("beta", beta)
    check_finite("gamma", gamma)
    delta_max = (2.0 * zeta * w + 2.0 * zeta * (2.0 * zeta + beta) + gamma
                 + (1.0 + gamma) * (2.0 * zeta + beta) / w)
    return StabilityBounds(delta_min=-1.0, delta_max=delta_max, gamma_min=-1.0 - 2.0 * zeta * w)


def is_stable_by_bounds(zeta: float, bandwidth_ratio: float, delta: float = 0.0,
                        beta: float = 0.0, gamma: float = 0.0) -> bool:
    """True iff (δ, γ) satisfies the three Routh-Hurwitz bounds of :func:`stability_bounds`."""
    b = stability_bounds(zeta, bandwidth_ratio, beta, gamma)
    return bool(b.delta_min < delta < b.delta_max and gamma > b.gamma_min)


# ----------------------------------------------------------------------------------------------
# Damping, time constants, root loci
# ----------------------------------------------------------------------------------------------

def damping_ratios(roots) -> np.ndarray:
    """Damping ratio :math:`-\\mathrm{Re}(s)/|s|` of each root (1 for a negative real root).

    A root at the origin gets NaN.
    """
    r = np.asarray(roots, dtype=complex)
    mag = np.abs(r)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(mag > 0.0, -r.real / np.where(mag > 0.0, mag, 1.0), np.nan)


def time_constants(roots) -> np.ndarray:
    """Time constant :math:`-1/\\mathrm{Re}(s)` of each root; ``inf`` if :math:`\\mathrm{Re}(s) \\ge 0`."""
    r = np.asarray(roots, dtype=complex)
    with np.errstate(divide="ignore"):
        return np.where(r.real < 0.0, -1.0 / np.where(r.real < 0.0, r.real, -1.0), np.inf)


def _track(roots_sequence: np.ndarray) -> np.ndarray:
    """Reorder the roots along the last-but-one axis so each column is a continuous branch."""
    out = np.array(roots_sequence, dtype=complex)
    perms = [list(p) for p in permutations(range(out.shape[-1]))]
    for k in range(1, out.shape[0]):
        prev = out[k - 1]
        best = min(perms, key=lambda p: np.abs(out[k][p] - prev).sum())
        out[k] = out[k][best]
    return out


def root_loci(delta_values, bandwidth_ratios, *, zeta: float = PAPER_ZETA,
              beta: float = 0.0, gamma: float = PAPER_GAMMA, along: str = "delta") -> np.ndarray:
    """Roots of :math:`P_c` in :math:`s/\\omega_n` over a (W, δ) grid (paper Fig. 5).

    Parameters
    ----------
    delta_values, bandwidth_ratios : array_like
        The grid.
    zeta, beta, gamma : float
        Fixed coefficients.
    along : {"delta", "bandwidth_ratio"}
        The parameter each locus is drawn along: loci w.r.t. δ, one per W (Fig. 5's full
        lines), or w.r.t. W, one per δ (its dotted lines).

    Returns
    -------
    numpy.ndarray
        Complex array ``(len(bandwidth_ratios), len(delta_values), 3)`` for ``along="delta"``,
        ``(len(delta_values), len(bandwidth_ratios), 3)`` for ``along="bandwidth_ratio"``;
        along the locus axis the three roots are ordered as continuous branches
        (nearest-neighbour matching).

    Raises
    ------
    ValueError
        If ``along`` is not one of the two names.
    """
    deltas = as_vector("delta_values", delta_values)
    ws = as_vector("bandwidth_ratios", bandwidth_ratios)
    if along not in ("delta", "bandwidth_ratio"):
        raise ValueError(f"along must be 'delta' or 'bandwidth_ratio', got {along!r}")
    by_delta = along == "delta"
    lines, points = (ws, deltas) if by_delta else (deltas, ws)
    out = np.empty((lines.size, points.size, 3), dtype=complex)
    for i, line in enumerate(lines):
        out[i] = _track(np.array([
            characteristic_roots(zeta, *((line, x) if by_delta else (x, line)), beta, gamma)
            for x in points]))
    return out


@dataclass(frozen=True)
class SensitivityGrid:
    """Roots of :math:`P_c` (in :math:`s/\\omega_n`) over a (W, δ, β) grid, and their metrics.

    Attributes
    ----------
    delta_values, bandwidth_ratios, beta_values : numpy.ndarray
        The grid axes.
    zeta, gamma : float
        Fixed nominal damping factor and stiffness mismatch.
    roots : numpy.ndarray
        Complex, shape ``(nW, nδ, nβ, 3)``.
    nominal_roots : numpy.ndarray
        Roots of the nominal :math:`P_c` for each W, shape ``(nW, 3)``.
    """

    delta_values: np.ndarray
    bandwidth_ratios: np.ndarray
    beta_values: np.ndarray
    zeta: float
    gamma: float
    roots: np.ndarray
    nominal_roots: np.ndarray

    @property
    def stable(self) -> np.ndarray:
        """Boolean ``(nW, nδ, nβ)``: all roots in the open left half-plane."""
        return np.all(self.roots.real < 0.0, axis=-1)

    @property
    def min_damping_map(self) -> np.ndarray:
        """Smallest damping ratio over the roots and over β, shape ``(nW, nδ)``."""
        return damping_ratios(self.roots).min(axis=(-1, -2))

    def routh_hurwitz_margin(self) -> float:
        """Smallest :math:`\\delta_{max}(W, \\beta) - \\delta` over the grid (> 0: every point is stable).

        :math:`\\delta_{max}` is the Routh-Hurwitz bound of :func:`stability_bounds`.
        """
        bound = np.array([[stability_bounds(self.zeta, w, b, self.gamma).delta_max
                           for b in self.beta_values] for w in self.bandwidth_ratios])  # (nW, nβ)
        return float((bound[:, None, :] - self.delta_values[None, :, None]).min())

    def time_constant_ratio_map(self, reference: str = "nominal") -> np.ndarray:
        """Largest time-constant ratio over β, shape ``(nW, nδ)``.

        Parameters
        ----------
        reference : {"nominal", "servo"}
            Denominator: time constant of the nominal :math:`P_c` at the same W (``"nominal"``)
            or of :math:`s^2+2\\zeta s+1` (``"servo"``).

        Raises
        ------
        ValueError
            If ``reference`` is not one of the two names.
        """
        if reference not in _REFERENCES:
            raise ValueError(f"reference must be one of {_REFERENCES}, got {reference!r}")
        tau = time_constants(self.roots).max(axis=-1).max(axis=-1)  # (nW, nδ)
        if reference == "nominal":
            tau_ref = time_constants(self.nominal_roots).max(axis=-1)[:, None]
        else:
            tau_ref = time_constants(np.roots(servo_polynomial(1.0, self.zeta))).max()
        return tau / tau_ref


def grid_axis(name: str, values, default_range: tuple[float, float], n: int) -> np.ndarray:
    """A grid axis: ``values`` as a finite vector, or ``n`` points over ``default_range`` if None."""
    if values is None:
        return np.linspace(default_range[0], default_range[1], n)
    return as_vector(name, np.atleast_1d(np.asarray(values, dtype=float)))


def sensitivity_grid(delta_values=None, bandwidth_ratios=None, beta_values=None, *,
                     zeta: float = PAPER_ZETA, gamma: float = PAPER_GAMMA) -> SensitivityGrid:
    """Compute the roots of :math:`P_c` over a (W, δ, β) grid.

    Parameters
    ----------
    delta_values : array_like, optional
        Default: 151 points over ``PAPER_DELTA_RANGE`` = [−0.5, 1] (ends included).
    bandwidth_ratios : array_like, optional
        Default: 71 points over ``PAPER_BANDWIDTH_RATIO_RANGE`` = [0.5, 4] (includes W = 1).
    beta_values : array_like, optional
        Default ``[0]`` (paper Fig. 5); pass e.g. ``np.linspace(0, 1, 21)`` for Fig. 6.
    zeta : float, optional
        Nominal damping factor (paper: 1).
    gamma : float, optional
        Stiffness mismatch (paper: 0).

    Raises
    ------
    ValueError
        If ``zeta`` <= 0, a bandwidth ratio is <= 0 or a value is not finite.
    """
    deltas = grid_axis("delta_values", delta_values, PAPER_DELTA_RANGE, 151)
    ws = grid_axis("bandwidth_ratios", bandwidth_ratios, PAPER_BANDWIDTH_RATIO_RANGE, 71)
    betas = grid_axis("beta_values", beta_values, (0.0, 0.0), 1)
    zeta = check_positive("zeta", zeta)
    check_finite("gamma", gamma)
    if np.any(ws <= 0.0):
        raise ValueError("bandwidth_ratios must all be > 0")
    w, d, b = np.meshgrid(ws, deltas, betas, indexing="ij")
    coeffs = np.stack([1.0 + d, 2.0 * zeta + w + b, 1.0 + 2.0 * zeta * w + gamma, w], axis=-1)
    roots = _cubic_roots(coeffs)
    # Nominal roots in closed form (eq. 10 factors): at ζ = W = 1 the root is triple, where a
    # numerical root finder would lose ~eps**(1/3) of accuracy.
    servo_roots = np.roots(servo_polynomial(1.0, zeta)).astype(complex)
    nominal = np.array([np.append(servo_roots, -wi) for wi in ws])
    return SensitivityGrid(deltas, ws, betas, zeta, float(gamma), roots, nominal)


def _cubic_roots(coeffs: np.ndarray) -> np.ndarray:
    """Roots of many cubics at once (eigenvalues of their companion matrices), like ``np.roots``."""
    c = coeffs / coeffs[..., :1]
    companion = np.zeros(c.shape[:-1] + (3, 3))
    companion[..., 0, :] = -c[..., 1:]
    companion[..., 1, 0] = 1.0
    companion[..., 2, 1] = 1.0
    return np.linalg.eigvals(companion).astype(complex)


def min_damping(delta_values=None, bandwidth_ratios=None, beta_values=None, *,
                zeta: float = PAPER_ZETA, gamma: float = PAPER_GAMMA) -> float:
    """Smallest damping ratio of the roots of :math:`P_c` over the grid (claim of Figs. 5-6).

    Same arguments and defaults as :func:`sensitivity_grid` (ζ = 1, γ = 0, β = 0,
    δ ∈ [−0.5, 1], W ∈ [0.5, 4]).  The paper states it is always better than 0.5.
    """
    return float(sensitivity_grid(delta_values, bandwidth_ratios, beta_values,
                                  zeta=zeta, gamma=gamma).min_damping_map.min())


def max_time_constant_ratio(delta_values=None, bandwidth_ratios=None, beta_values=None, *,
                            zeta: float = PAPER_ZETA, gamma: float = PAPER_GAMMA,
                            reference: str = "nominal") -> float:
    """Largest ratio of perturbed to nominal time constant over the grid.

    .. math::

        \\max_{W,\\delta,\\beta}\\;
        \\frac{\\max_i -1/\\mathrm{Re}\\,s_i(W,\\delta,\\beta)}{\\max_i -1/\\mathrm{Re}\\,s_i^{ref}(W)}

    with :math:`s^{ref}` the roots of the nominal :math:`P_c` (``reference="nominal"``) or of
    :math:`s^2+2\\zeta\\omega_n s+\\omega_n^2` (``reference="servo"``).  The paper states the
    response time stays better than twice its nominal value.  Same grid arguments as
    :func:`sensitivity_grid`.
    """
    grid = sensitivity_grid(delta_values, bandwidth_ratios, beta_values, zeta=zeta, gamma=gamma)
    return float(grid.time_constant_ratio_map(reference).max())
