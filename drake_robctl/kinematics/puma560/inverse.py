"""Puma 560 inverse kinematics: all eight analytic solutions and Levenberg-Marquardt.

The configuration letters (l/r, u/d, n/f) are defined in the package docstring
(:mod:`drake_robctl.kinematics.puma560`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drake_robctl.robot_data.puma560 import JOINT_LIMITS
from drake_robctl.rotations import orientation_error_into

from .forward import (
    _A2, _A3, _BETA, _D1, _D3, _D4, _LIMIT_EPS, _L_FOREARM, _REACH, _REACH_EPS,
    _TWO_PI, _arm_measures, _as_q, _as_transform, _frames, _inv_transform, _jacob0,
    _link_transforms, wrap_to_pi,
)

__all__ = [
    "IKResult",
    "pose_error",
    "classify_configuration",
    "closest_solution",
    "ikine_analytic",
    "ikine_numeric",
]

# --------------------------------------------------------------------------- analytic IK

def _parse_config(config) -> tuple[str, str, str]:
    """Allowed letters for (arm, elbow, wrist); missing groups are free."""
    if config is None:
        return "lr", "ud", "nf"
    if not isinstance(config, str):
        raise ValueError("config must be a string of letters from 'lr', 'ud', 'nf', "
                         f"got {config!r}")
    cfg = config.lower()
    groups = []
    for letters in ("lr", "ud", "nf"):
        chosen = [c for c in cfg if c in letters]
        if len(chosen) > 1:
            raise ValueError(f"config {config!r} gives more than one of {letters!r}")
        groups.append(chosen[0] if chosen else letters)
    bad = [c for c in cfg if c not in "lrudnf"]
    if bad:
        raise ValueError(f"config {config!r} has invalid letters {bad}; valid letters are "
                         "l/r (arm), u/d (elbow), n/f (wrist)")
    return groups[0], groups[1], groups[2]


def _canonical(q: np.ndarray) -> np.ndarray:
    """Wrap to (-pi, pi], then move a joint by ±2π into its limits where that is possible."""
    q = wrap_to_pi(q)
    lo, hi = JOINT_LIMITS[:, 0] - _LIMIT_EPS, JOINT_LIMITS[:, 1] + _LIMIT_EPS
    for shift in (_TWO_PI, -_TWO_PI):
        moved = q + shift
        fix = ((q < lo) | (q > hi)) & (moved >= lo) & (moved <= hi)
        q = np.where(fix, moved, q)
    return q


def _within_limits(q: np.ndarray) -> bool:
    return bool(np.all(q >= JOINT_LIMITS[:, 0] - _LIMIT_EPS)
                and np.all(q <= JOINT_LIMITS[:, 1] + _LIMIT_EPS))


def _rz(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _ry(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _solve_wrist(R36: np.ndarray, flip: bool, q4: float | None) -> tuple[float, float, float]:
    """(q4, q5, q6) with R36 = Rz(q4) Ry(-q5) Rz(q6); q4 given at the singularity."""
    if q4 is None:
        if flip:        # q5 < 0
            q4 = math.atan2(R36[1, 2], R36[0, 2])
        else:           # q5 > 0
            q4 = math.atan2(-R36[1, 2], -R36[0, 2])
    M = _rz(q4).T @ R36                         # = Ry(-q5) Rz(q6), third column (-s5, 0, c5)
    q5 = math.atan2(-M[0, 2], M[2, 2])
    N = _ry(-q5).T @ M                          # = Rz(q6)
    q6 = math.atan2(N[1, 0], N[0, 0])
    return q4, q5, q6


def ikine_analytic(T, *, config: str | None = None, respect_limits: bool = False, tool=None,
                   q4_hint: float = 0.0, wrist_tol: float = 1e-10) -> np.ndarray:
    """All closed-form inverse-kinematics solutions of the Puma 560 (Paul & Zhang, ``ikine6s``).

    With :math:`p = (p_x, p_y, p_z)` the wrist centre of :math:`T T_{tool}^{-1}`,
    :math:`r = \\sqrt{p_x^2+p_y^2}`, :math:`\\phi = \\operatorname{atan2}(p_y, p_x)`:

    .. math::

        q_1 &= \\phi + \\arcsin(d_3/r) \\;(r), \\qquad
        q_1 = \\phi + \\pi - \\arcsin(d_3/r) \\;(l), \\qquad
        \\rho = c_1 p_x + s_1 p_y, \\\\
        q_3 &= -\\beta \\pm \\arccos\\frac{\\rho^2 + p_z^2 - a_2^2 - L^2}{2 a_2 L}, \\qquad
        q_2 = \\operatorname{atan2}(p_z, \\rho) - \\operatorname{atan2}(w, u), \\\\
        u &= a_2 + a_3 c_3 - d_4 s_3, \\quad w = a_3 s_3 + d_4 c_3, \\\\
        {}^3R_6 &= R_z(q_4) R_y(-q_5) R_z(q_6) = ({}^0R_3)^\\top R,

    with the sign of the arccos set by the elbow letter (module docstring) and the wrist
    from :math:`q_4 = \\operatorname{atan2}(\\mp R_{12}, \\mp R_{02})` of :math:`{}^3R_6`
    (``n``/``f``), then :math:`q_5, q_6` from the remaining rotation, so that
    :math:`FK(q) = T` to rounding even close to the wrist singularity.

    Angle representation: every angle is wrapped to :math:`(-\\pi, \\pi]`; a joint whose
    wrapped value is outside its limit but whose value ±2π is inside is moved there (this
    happens for q2 in (180°, 225°] and q3 in [-225°, -180°)).  q6 (limit ±266°) is always
    returned in :math:`(-\\pi, \\pi]`, which is inside its limits; use
    :func:`closest_solution` to pick the 2π-equivalent nearest a previous configuration.

    Wrist singularity: when, for one arm/elbow branch, :math:`\\sqrt{R_{02}^2 + R_{12}^2} \\le`
    ``wrist_tol`` in :math:`{}^3R_6` (so :math:`|\\sin q_5| \\le` ``wrist_tol``), only
    :math:`q_4 + q_6` is determined: q4 is set to ``q4_hint`` and the whole rotation goes into
    q6, q5 = 0 (or π).  That branch's ``n`` and ``f`` solutions then coincide and are
    returned once, and both letters select it.  The other arm/elbow branches put the forearm
    elsewhere and are generally not singular, so a pose reached with q5 = 0 has 7 solutions.
    Solutions that coincide at the elbow or shoulder boundary of the workspace are also
    returned once.

    Parameters
    ----------
    T : array_like, shape (4, 4)
        Desired pose of the tool (flange if ``tool`` is None) in the base frame.
    config : str, optional
        Letters from ``l``/``r``, ``u``/``d``, ``n``/``f`` (module docstring); a full
        3-letter string such as ``"run"`` selects one solution, missing letters are left
        free (e.g. ``"r"`` gives the righty solutions).  Unlike RTB no default is filled in.
    respect_limits : bool
        Drop solutions outside ``JOINT_LIMITS``.
    tool : array_like, shape (4, 4), optional
        Tool transform (default identity).
    q4_hint : float
        q4 used at the wrist singularity (rad).
    wrist_tol : float
        Threshold on :math:`|\\sin q_5|` below which the wrist is treated as singular.

    Returns
    -------
    ndarray, shape (k, 6)
        k ≤ 8 solutions, ordered as ``CONFIGURATIONS`` (``lun, luf, ldn, ldf, run, ...``);
        k = 0 when the wrist centre is out of reach (horizontal distance below :math:`d_3`,
        or shoulder–wrist distance outside :math:`[|a_2 - L|, a_2 + L]`) or, with
        ``respect_limits``, when no solution is inside the limits.

    Raises
    ------
    ValueError
        ``T``/``tool`` not homogeneous transforms, bad ``config`` letters, ``wrist_tol`` not
        positive or ``q4_hint`` not finite.
    """
    T = _as_transform("T", T)
    tool_T = _as_transform("tool", tool, allow_none=True)
    arms, elbows, wrists = _parse_config(config)
    if not (np.isfinite(wrist_tol) and wrist_tol > 0.0):
        raise ValueError(f"wrist_tol must be > 0, got {wrist_tol!r}")
    if not np.isfinite(q4_hint):
        raise ValueError(f"q4_hint must be finite, got {q4_hint!r}")

    T6 = T @ _inv_transform(tool_T)
    R06 = T6[:3, :3]
    px, py, pz = T6[0, 3], T6[1, 3], T6[2, 3] - _D1
    r = math.hypot(px, py)
    empty = np.zeros((0, 6))
    # shoulder: the wrist centre must be at least d3 from the z0 axis
    if r <= 0.0 or _D3 > r * (1.0 + _REACH_EPS):
        return empty
    phi = math.atan2(py, px)
    delta = math.asin(min(1.0, _D3 / r))

    solutions: list[np.ndarray] = []
    for arm in arms:
        q1 = phi + delta if arm == "r" else phi + math.pi - delta
        rho = math.cos(q1) * px + math.sin(q1) * py
        cos_g = (rho**2 + pz**2 - _A2**2 - _L_FOREARM**2) / (2.0 * _A2 * _L_FOREARM)
        if abs(cos_g) > 1.0 + _REACH_EPS:
            return empty        # both arms see the same shoulder-wrist distance
        gamma = math.acos(max(-1.0, min(1.0, cos_g)))
        for elbow in elbows:
            sign = -1.0 if (arm == "r") == (elbow == "u") else 1.0
            q3 = -_BETA + sign * gamma
            c3, s3 = math.cos(q3), math.sin(q3)
            u = _A2 + _A3 * c3 - _D4 * s3
            w = _A3 * s3 + _D4 * c3
            q2 = math.atan2(pz, rho) - math.atan2(w, u)
            q123 = np.array([q1, q2, q3, 0.0, 0.0, 0.0])
            A = _link_transforms(q123)
            R03 = A[0, :3, :3] @ A[1, :3, :3] @ A[2, :3, :3]
            R36 = R03.T @ R06
            singular = math.hypot(R36[0, 2], R36[1, 2]) <= wrist_tol
            for wrist in (wrists if not singular else wrists[:1]):
                q4, q5, q6 = _solve_wrist(R36, wrist == "f", q4_hint if singular else None)
                q = _canonical(np.array([q1, q2, q3, q4, q5, q6]))
                if respect_limits and not _within_limits(q):
                    continue
                if any(np.abs(wrap_to_pi(q - s)).max() < 1e-9 for s in solutions):
                    continue
                solutions.append(q)
    return np.array(solutions) if solutions else empty


def classify_configuration(q) -> str:
    """Configuration letters of ``q``: arm (l/r), elbow (u/d), wrist (n/f).

    ``r`` if :math:`\\rho = a_2 c_2 + a_3 c_{23} - d_4 s_{23} \\ge 0` else ``l``;
    ``u`` if :math:`\\sin(q_3 + \\beta) < 0` for ``r`` (:math:`> 0` for ``l``), else ``d``;
    ``n`` if :math:`q_5 \\ge 0` (wrapped to :math:`(-\\pi, \\pi]`) else ``f``.  See the
    module docstring for the geometric meaning.  For every solution ``q`` of
    :func:`ikine_analytic`, ``ikine_analytic(T, config=classify_configuration(q))`` returns
    ``q``.

    Raises
    ------
    ValueError
        If ``q`` is not 6 finite values.
    """
    q = _as_q("q", q)
    rho, s_elbow = _arm_measures(q)
    arm = "r" if rho >= 0.0 else "l"
    up = s_elbow < 0.0 if arm == "r" else s_elbow > 0.0
    wrist = "n" if wrap_to_pi(q[4]) >= 0.0 else "f"
    return arm + ("u" if up else "d") + wrist


def closest_solution(solutions, q_ref, *, weights=None, unwrap: bool = True) -> np.ndarray:
    """The solution nearest a reference configuration (for continuity along a path).

    .. math:: q^* = \\arg\\min_{q \\in S} \\sum_j w_j (q_j - q_{ref,j})^2

    Parameters
    ----------
    solutions : array_like, shape (k, 6), k ≥ 1
        Candidate configurations (e.g. from :func:`ikine_analytic`).
    q_ref : array_like, shape (6,)
        Reference (e.g. the previous point of a path).
    weights : array_like, shape (6,), optional
        Non-negative joint weights (default ones).
    unwrap : bool
        Before comparing, move each joint of each candidate by the multiple of 2π that brings
        it nearest ``q_ref``, where the moved value stays inside ``JOINT_LIMITS`` (so q6 can
        use its ±266° range and a path crossing ±π stays continuous).

    Returns
    -------
    ndarray, shape (6,)
        The chosen (possibly 2π-shifted) solution.

    Raises
    ------
    ValueError
        ``solutions`` empty or not (k, 6) finite, bad ``q_ref`` or ``weights``.
    """
    S = np.asarray(solutions, dtype=float)
    if S.ndim != 2 or S.shape[1] != 6:
        raise ValueError(f"solutions must have shape (k, 6), got shape {S.shape}")
    if S.shape[0] == 0:
        raise ValueError("solutions is empty: there is no solution to choose from")
    if not np.all(np.isfinite(S)):
        raise ValueError("solutions must be finite")
    q_ref = _as_q("q_ref", q_ref)
    if weights is None:
        wts = np.ones(6)
    else:
        wts = _as_q("weights", weights)
        if np.any(wts < 0.0):
            raise ValueError(f"weights must be >= 0, got {wts}")
    if unwrap:
        moved = S + _TWO_PI * np.round((q_ref - S) / _TWO_PI)
        inside = ((moved >= JOINT_LIMITS[:, 0] - _LIMIT_EPS)
                  & (moved <= JOINT_LIMITS[:, 1] + _LIMIT_EPS))
        S = np.where(inside, moved, S)
    cost = ((S - q_ref) ** 2 * wts).sum(axis=1)
    return S[int(np.argmin(cost))].copy()


# --------------------------------------------------------------------------- numerical IK

@dataclass(frozen=True, eq=False)
class IKResult:
    """Outcome of :func:`ikine_numeric`.

    Attributes
    ----------
    q : ndarray, shape (6,)
        Final joint angles (rad); a solution only if ``success``.
    success : bool
        True iff the pose error at ``q`` (recomputed by forward kinematics) is within ``tol``.
    iterations : int
        Levenberg–Marquardt iterations used.
    residual : float
        Norm of the (masked) pose error at ``q``: metres and radians combined.
    reason : str
        ``"converged"``, ``"out of reach"``, ``"singular"`` or ``"iteration limit"``.
    manipulability : float
        Yoshikawa manipulability :math:`\\sqrt{\\det J J^\\top}` at ``q``.
    min_singular_value : float
        :math:`\\sigma_{\\min}(J)` at ``q``.
    """

    q: np.ndarray
    success: bool
    iterations: int
    residual: float
    reason: str
    manipulability: float
    min_singular_value: float


def pose_error(T_goal: np.ndarray, T: np.ndarray) -> np.ndarray:
    r"""Pose error of ``T`` towards ``T_goal``, base frame, rows position then orientation.

    .. math::

        e = \begin{bmatrix} p_{goal} - p \\ \theta\,k \end{bmatrix}, \qquad
        R_{goal} R^T = \exp([\theta k]_\times)

    (:func:`~drake_robctl.rotations.orientation_error_into`, the error the numerical IK drives
    to zero).
    """
    e = np.empty(6)
    e[:3] = T_goal[:3, 3] - T[:3, 3]
    orientation_error_into(T_goal[:3, :3], T[:3, :3], e[3:])
    return e


def _wrist_centre_reachable(p: np.ndarray, margin: float = 1e-9) -> bool:
    px, py, pz = p[0], p[1], p[2] - _D1
    r2 = px * px + py * py
    if r2 < _D3**2 - margin:
        return False
    d2 = max(r2 - _D3**2, 0.0) + pz * pz          # rho^2 + pz^2
    d = math.sqrt(d2)
    return abs(_A2 - _L_FOREARM) - margin <= d <= _REACH + margin


def ikine_numeric(T, q0, *, tol: float = 1e-10, max_iter: int = 200, tool=None, mask=None,
                  singular_tol: float = 1e-4) -> IKResult:
    """Numerical inverse kinematics by Levenberg–Marquardt on the pose error.

    .. math::

        e(q) &= \\begin{bmatrix} p^* - p(q) \\\\ \\log(R^* R(q)^\\top)^\\vee \\end{bmatrix},
        \\qquad E = e^\\top W e, \\\\
        \\Delta q &= (J^\\top W J + \\lambda I)^{-1} J^\\top W e

    with :math:`W = \\operatorname{diag}(mask)` and J from :func:`jacob0`.  A step is kept
    when it lowers E (then :math:`\\lambda \\leftarrow \\max(\\lambda/3, 10^{-16} s)`),
    otherwise it is undone and :math:`\\lambda \\leftarrow 4\\lambda`, starting from
    :math:`\\lambda = 10^{-3} s` with :math:`s` the largest squared column norm of J at
    ``q0``; the iteration stops when :math:`\\sqrt{E} \\le` ``tol``, when λ exceeds
    :math:`10^{10} s` (stalled: no step lowers E) or after ``max_iter`` iterations.  Joint
    limits are not enforced (check the result against ``JOINT_LIMITS`` if needed).

    Failure is reported, never a wrong answer: ``success`` is True only if the error
    recomputed at the returned q is within ``tol``.  Otherwise ``reason`` is

    - ``"out of reach"``: the full pose is requested and the target wrist centre is outside
      the reachable set (closer than :math:`d_3` to :math:`z_0`, or its distance from the
      shoulder offset point outside :math:`[|a_2 - L|, a_2 + L]`), or the iteration ended
      with the arm stretched or folded (elbow measure < 1e-3);
    - ``"singular"``: it ended with :math:`\\sigma_{\\min}(J) <` ``singular_tol``;
    - ``"iteration limit"``: anything else.

    Parameters
    ----------
    T : array_like, shape (4, 4)
        Target tool pose in the base frame.
    q0 : array_like, shape (6,)
        Initial guess (rad).
    tol : float
        Convergence threshold on :math:`\\sqrt{E}` (m and rad).
    max_iter : int
        Maximum number of iterations (≥ 1).
    tool : array_like, shape (4, 4), optional
        Tool transform (default identity).
    mask : array_like, shape (6,), optional
        Non-negative weights of (x, y, z, rx, ry, rz) errors, not all zero (default ones);
        a zero drops that component, as RTB's ``ikine`` mask.
    singular_tol : float
        σ_min threshold for the ``"singular"`` reason.

    Returns
    -------
    IKResult

    Raises
    ------
    ValueError
        Bad ``T``, ``q0``, ``tool``, ``mask``, ``tol``, ``max_iter`` or ``singular_tol``.
    """
    T = _as_transform("T", T)
    q = _as_q("q0", q0).copy()
    tool_T = _as_transform("tool", tool, allow_none=True)
    if not (np.isfinite(tol) and tol > 0.0):
        raise ValueError(f"tol must be > 0, got {tol!r}")
    if int(max_iter) != max_iter or max_iter < 1:
        raise ValueError(f"max_iter must be an integer >= 1, got {max_iter!r}")
    if not (np.isfinite(singular_tol) and singular_tol > 0.0):
        raise ValueError(f"singular_tol must be > 0, got {singular_tol!r}")
    if mask is None:
        W = np.ones(6)
    else:
        W = _as_q("mask", mask)
        if np.any(W < 0.0) or not np.any(W > 0.0):
            raise ValueError(f"mask must be 6 weights >= 0, not all zero, got {W}")
    full_pose = bool(np.all(W > 0.0))

    def evaluate(qq):
        e = pose_error(T, _frames(qq)[6] @ tool_T)
        return e, float(e @ (W * e))

    e, E = evaluate(q)
    J = _jacob0(q, tool_T)
    scale = max(float(np.max((J * J).sum(axis=0))), 1e-12)
    lam, lam_min, lam_max = 1e-3 * scale, 1e-16 * scale, 1e10 * scale
    iterations = 0
    while math.sqrt(E) > tol and iterations < max_iter:
        iterations += 1
        JW = J.T * W                                    # J^T W
        A = JW @ J
        g = JW @ e
        accepted = False
        while lam <= lam_max:
            try:
                dq = np.linalg.solve(A + lam * np.eye(6), g)
            except np.linalg.LinAlgError:
                lam *= 4.0
                continue
            q_new = q + dq
            e_new, E_new = evaluate(q_new)
            if E_new < E:
                q, e, E = q_new, e_new, E_new
                lam = max(lam / 3.0, lam_min)
                accepted = True
                break
            lam *= 4.0
        if not accepted:          # stalled: no step lowers the error
            break
        J = _jacob0(q, tool_T)

    residual = math.sqrt(E)
    J = _jacob0(q, tool_T)
    s = np.linalg.svd(J, compute_uv=False)
    manip, smin = float(np.prod(s)), float(s[-1])
    q_out = q.copy()
    q_out.setflags(write=False)
    if residual <= tol:
        reason = "converged"
    else:
        target_wc = (T @ _inv_transform(tool_T))[:3, 3]
        _, s_elbow = _arm_measures(q)
        if (full_pose and not _wrist_centre_reachable(target_wc)) or abs(s_elbow) < 1e-3:
            reason = "out of reach"
        elif smin < singular_tol:
            reason = "singular"
        else:
            reason = "iteration limit"
    return IKResult(q=q_out, success=residual <= tol, iterations=iterations, residual=residual,
                    reason=reason, manipulability=manip, min_singular_value=smin)
