r"""Puma 560 kinematics in pure numpy, from the standard-DH table ``PUMA560_LINKS``.

Conventions follow Peter Corke's Robotics Toolbox (``mdl_puma560``, ``SerialLink.fkine``,
``jacob0``, ``ikine6s``): standard Denavit–Hartenberg link transforms

.. math::

    {}^{i-1}T_i(\theta_i) = R_z(\theta_i)\,T_z(d_i)\,T_x(a_i)\,R_x(\alpha_i),
    \qquad
    {}^{0}T_6(q) = \prod_{i=1}^{6} {}^{i-1}T_i(q_i),
    \qquad T(q) = {}^{0}T_6(q)\,T_{tool},

base height 0 (the base frame is the shoulder frame), an optional ``tool`` transform applied
after frame 6 (identity by default).  Frames 4, 5 and 6 share one origin, the **wrist
centre** :math:`p_w`, so that (with the identity tool) the flange position depends on
:math:`q_1, q_2, q_3` only:

.. math::

    \rho &= a_2 c_2 + a_3 c_{23} - d_4 s_{23}, \qquad
    p_{w,z} = a_2 s_2 + a_3 s_{23} + d_4 c_{23}, \\
    p_{w,x} &= c_1 \rho + s_1 d_3, \qquad p_{w,y} = s_1 \rho - c_1 d_3 ,

with :math:`d_3` = 0.15005 m (shoulder offset), :math:`a_2` = 0.4318 m, :math:`a_3` = 0.0203 m
(forearm offset) and :math:`d_4` = 0.4318 m.  :math:`\rho` is the signed horizontal reach of
the wrist centre in the arm plane, measured along :math:`(c_1, s_1, 0)`.  The wrist is
spherical: :math:`{}^3R_6 = R_z(q_4)\,R_y(-q_5)\,R_z(q_6)` (ZYZ Euler angles with the middle
angle negated, because :math:`\alpha_4 = +\pi/2`).

The determinant of the geometric Jacobian factorises into the three classical singularities
(checked in the tests),

.. math::

    \det J = a_2\, L\sin(q_3 + \beta)\; \rho \; \sin q_5 ,
    \qquad L = \sqrt{a_3^2 + d_4^2},\ \beta = \operatorname{atan2}(d_4, a_3)

(for any tool: moving the reference point does not change the determinant).
**Shoulder** (:math:`\rho = 0`: the wrist centre on the vertical line through the shoulder
offset, i.e. at horizontal distance :math:`d_3` from :math:`z_0`), **elbow**
(:math:`\sin(q_3+\beta) = 0`: elbow, shoulder and wrist centre collinear, arm stretched or
folded) and **wrist** (:math:`\sin q_5 = 0`: axes 4 and 6 aligned).

Configuration letters (``classify_configuration``, ``ikine_analytic(config=...)``), as in
Corke's MATLAB ``ikine6s`` (and the book *Robotics, Vision and Control*, where
``ikine6s(fkine(qn), 'ru')`` returns ``qn``):

``l`` / ``r``
    lefty / righty arm: ``r`` when :math:`\rho \ge 0` (the wrist centre is in front of the
    shoulder, the arm hangs on the shoulder offset's side, as ``qz``, ``qr``, ``qn``),
    ``l`` when :math:`\rho < 0` (joint 1 turned by about :math:`\pi` and the arm reaching
    back over the shoulder).  ``r`` is :math:`q_1 = \phi + \arcsin(d_3/r)`, ``l`` is
    :math:`q_1 = \phi + \pi - \arcsin(d_3/r)` with :math:`\phi = \operatorname{atan2}(p_y,p_x)`,
    :math:`r = \sqrt{p_x^2+p_y^2}`.
``u`` / ``d``
    elbow up / down: ``u`` when the elbow (origin of frame 2) lies above the straight line
    from the shoulder to the wrist centre, in the world's vertical sense.  For a righty arm
    that is :math:`\sin(q_3+\beta) < 0`, for a lefty arm :math:`\sin(q_3+\beta) > 0`.
    ``qn`` is ``u``; ``qz`` (upper arm horizontal, forearm vertical) is ``d``.
``n`` / ``f``
    wrist not flipped / flipped: ``n`` when :math:`q_5 \ge 0`, ``f`` when :math:`q_5 < 0`,
    with :math:`q_5` wrapped to :math:`(-\pi, \pi]`.  The two differ by
    :math:`(q_4, q_5, q_6) \to (q_4 + \pi, -q_5, q_6 + \pi)`.  This is MATLAB ``ikine6s``'s
    labelling.  (roboticstoolbox-python 1.5's ``Puma560.ikine_a`` swaps n and f: its ``n``
    returns :math:`q_5 \le 0`; its l/r and u/d agree with ours.)

``qn`` is ``run``, ``qz`` is ``rdn``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drake_robctl.plants.puma560_data import JOINT_LIMITS, PUMA560_LINKS
from drake_robctl.rotations import orientation_error_into

__all__ = [
    "CONFIGURATIONS",
    "IKResult",
    "MANIPULABILITY_METHODS",
    "SINGULARITY_KINDS",
    "classify_configuration",
    "closest_solution",
    "fkine",
    "fkine_all",
    "fkine_many",
    "ikine_analytic",
    "ikine_numeric",
    "jacob0",
    "jacob0_dot",
    "jacob_dot",
    "manipulability",
    "singularities",
    "singularity_measures",
    "wrap_to_pi",
    "wrist_centre",
]

# --------------------------------------------------------------------------- DH constants

_D = np.array([link.d for link in PUMA560_LINKS], dtype=float)
_A = np.array([link.a for link in PUMA560_LINKS], dtype=float)
_ALPHA = np.array([link.alpha for link in PUMA560_LINKS], dtype=float)
# cos(pi/2) is 6e-17 in floating point; the table means exactly 0.
_CA = np.where(np.abs(np.cos(_ALPHA)) < 1e-12, 0.0, np.cos(_ALPHA))
_SA = np.where(np.abs(np.sin(_ALPHA)) < 1e-12, 0.0, np.sin(_ALPHA))

_D1, _A2, _A3, _D3, _D4 = _D[0], _A[1], _A[2], _D[2], _D[3]
_L_FOREARM = math.hypot(_A3, _D4)          # elbow → wrist centre distance (m)
_BETA = math.atan2(_D4, _A3)                # forearm offset angle (rad)
_REACH = _A2 + _L_FOREARM                   # max shoulder → wrist-centre distance in the arm plane

if not (np.allclose(_A[[0, 3, 4, 5]], 0.0) and np.allclose(_D[[1, 4, 5]], 0.0)
        and np.allclose(_ALPHA, [np.pi / 2, 0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, 0.0])):
    raise ImportError("puma560 kinematics assumes the Puma 560 DH structure (spherical wrist, "
                      "alpha = [pi/2, 0, -pi/2, pi/2, -pi/2, 0]); PUMA560_LINKS does not match")

#: The eight configuration labels, in the order ``ikine_analytic`` returns solutions.
CONFIGURATIONS: tuple[str, ...] = tuple(a + e + w for a in "lr" for e in "ud" for w in "nf")
#: Valid ``method`` names of :func:`manipulability`.
MANIPULABILITY_METHODS: tuple[str, ...] = ("yoshikawa", "minsingular", "invcondition")
#: Names reported by :func:`singularities`, in reporting order.
SINGULARITY_KINDS: tuple[str, ...] = ("shoulder", "elbow", "wrist")
_AXES = {"all": slice(0, 6), "trans": slice(0, 3), "rot": slice(3, 6)}

_TWO_PI = 2.0 * np.pi
_LIMIT_EPS = 1e-12          # slack when testing joint limits (rad)
_REACH_EPS = 1e-12          # relative slack on the reach boundaries before declaring "no solution"


# --------------------------------------------------------------------------- input checks

def _as_q(name: str, q) -> np.ndarray:
    try:
        arr = np.asarray(q, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be 6 finite joint angles (rad), got {q!r}") from exc
    if arr.shape != (6,):
        raise ValueError(f"{name} must be 6 finite joint angles (rad), shape (6,), "
                         f"got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr!r}")
    return arr


def _as_transform(name: str, T, *, allow_none: bool = False) -> np.ndarray:
    if T is None and allow_none:
        return np.eye(4)
    try:
        arr = np.asarray(T, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a (4, 4) homogeneous transform, got {T!r}") from exc
    if arr.shape != (4, 4):
        raise ValueError(f"{name} must be a (4, 4) homogeneous transform, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    if not np.allclose(arr[3], [0.0, 0.0, 0.0, 1.0], atol=1e-9, rtol=0.0):
        raise ValueError(f"{name} must have bottom row [0, 0, 0, 1], got {arr[3]}")
    R = arr[:3, :3]
    orth = float(np.abs(R.T @ R - np.eye(3)).max())
    if orth > 1e-8 or np.linalg.det(R) <= 0.0:
        raise ValueError(f"{name} must have an orthonormal rotation with det +1 "
                         f"(max |R^T R - I| = {orth:.3g}, det = {np.linalg.det(R):.6g})")
    return arr


def _inv_transform(T: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = T[:3, :3].T
    out[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return out


def wrap_to_pi(angle):
    """Wrap angles to the interval :math:`(-\\pi, \\pi]` (array in, array out)."""
    return np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), _TWO_PI)


# --------------------------------------------------------------------------- forward kinematics

def _link_transforms(q: np.ndarray) -> np.ndarray:
    """DH link transforms for joint angles of shape (..., 6): returns (..., 6, 4, 4)."""
    ct, st = np.cos(q), np.sin(q)
    A = np.zeros(q.shape + (4, 4))
    A[..., 0, 0] = ct
    A[..., 0, 1] = -st * _CA
    A[..., 0, 2] = st * _SA
    A[..., 0, 3] = _A * ct
    A[..., 1, 0] = st
    A[..., 1, 1] = ct * _CA
    A[..., 1, 2] = -ct * _SA
    A[..., 1, 3] = _A * st
    A[..., 2, 1] = _SA
    A[..., 2, 2] = _CA
    A[..., 2, 3] = _D
    A[..., 3, 3] = 1.0
    return A


def _frames(q: np.ndarray) -> np.ndarray:
    A = _link_transforms(q)
    F = np.empty((7, 4, 4))
    F[0] = np.eye(4)
    for i in range(6):
        F[i + 1] = F[i] @ A[i]
    return F


def fkine_all(q) -> np.ndarray:
    """Poses of DH frames 0..6 in the base frame.

    Parameters
    ----------
    q : array_like, shape (6,)
        Joint angles (rad).

    Returns
    -------
    ndarray, shape (7, 4, 4)
        ``F[0]`` is the base (identity), ``F[i] = F[i-1] @ A_i(q_i)``; ``F[6]`` is the flange
        (no tool).  Useful to draw the arm: the link origins are ``F[:, :3, 3]``.

    Raises
    ------
    ValueError
        If ``q`` is not 6 finite values.
    """
    return _frames(_as_q("q", q))


def fkine(q, tool=None) -> np.ndarray:
    """Pose of the flange (times ``tool``) in the base frame.

    .. math:: T(q) = \\prod_{i=1}^{6} R_z(q_i) T_z(d_i) T_x(a_i) R_x(\\alpha_i) \\; T_{tool}

    Parameters
    ----------
    q : array_like, shape (6,)
        Joint angles (rad).
    tool : array_like, shape (4, 4), optional
        Tool transform applied after frame 6 (default identity).

    Returns
    -------
    ndarray, shape (4, 4)

    Raises
    ------
    ValueError
        If ``q`` is not 6 finite values or ``tool`` is not a homogeneous transform.
    """
    tool_T = _as_transform("tool", tool, allow_none=True)
    return _frames(_as_q("q", q))[6] @ tool_T


def fkine_many(Q, tool=None) -> np.ndarray:
    """Vectorised :func:`fkine` over the rows of ``Q``.

    Parameters
    ----------
    Q : array_like, shape (N, 6)
        Joint angles (rad), one configuration per row.
    tool : array_like, shape (4, 4), optional
        Tool transform (default identity).

    Returns
    -------
    ndarray, shape (N, 4, 4)

    Raises
    ------
    ValueError
        If ``Q`` is not an (N, 6) array of finite values.
    """
    arr = np.asarray(Q, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 6:
        raise ValueError(f"Q must have shape (N, 6), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("Q must be finite")
    tool_T = _as_transform("tool", tool, allow_none=True)
    A = _link_transforms(arr)                      # (N, 6, 4, 4)
    T = A[:, 0]
    for i in range(1, 6):
        T = T @ A[:, i]
    return T @ tool_T


def wrist_centre(T, tool=None) -> np.ndarray:
    """Wrist-centre position (common origin of frames 4, 5, 6) for an end-effector pose ``T``.

    .. math:: p_w = \\left(T\\,T_{tool}^{-1}\\right)_{1:3,4}

    Raises
    ------
    ValueError
        If ``T`` or ``tool`` is not a homogeneous transform.
    """
    T6 = _as_transform("T", T) @ _inv_transform(_as_transform("tool", tool, allow_none=True))
    return T6[:3, 3].copy()


# --------------------------------------------------------------------------- Jacobians

def _jacobian_parts(q: np.ndarray, tool_T: np.ndarray):
    F = _frames(q)
    z = F[:6, :3, 2]            # joint axes z_0..z_5, base frame
    o = F[:6, :3, 3]            # points on the axes (frame origins o_0..o_5)
    p = (F[6] @ tool_T)[:3, 3]
    return z, o, p


def _jacob0(q: np.ndarray, tool_T: np.ndarray) -> np.ndarray:
    z, o, p = _jacobian_parts(q, tool_T)
    J = np.empty((6, 6))
    J[:3] = np.cross(z, p - o).T
    J[3:] = z.T
    return J


def jacob0(q, tool=None) -> np.ndarray:
    """Geometric Jacobian of the flange (tool) origin in the base frame.

    .. math::

        \\begin{bmatrix} v \\\\ \\omega \\end{bmatrix} = J(q)\\,\\dot q, \\qquad
        J_{:,i} = \\begin{bmatrix} z_{i-1} \\times (p - o_{i-1}) \\\\ z_{i-1} \\end{bmatrix}

    with :math:`z_{i-1}, o_{i-1}` the axis and origin of frame :math:`i-1` and :math:`p` the
    tool origin: rows (vx, vy, vz, wx, wy, wz), as Robotics Toolbox's ``jacob0``.

    Parameters
    ----------
    q : array_like, shape (6,)
        Joint angles (rad).
    tool : array_like, shape (4, 4), optional
        Tool transform (default identity).

    Returns
    -------
    ndarray, shape (6, 6)

    Raises
    ------
    ValueError
        If ``q`` is not 6 finite values or ``tool`` is not a homogeneous transform.
    """
    return _jacob0(_as_q("q", q), _as_transform("tool", tool, allow_none=True))


def _jacob0_dot(q: np.ndarray, qd: np.ndarray, tool_T: np.ndarray) -> np.ndarray:
    z, o, p = _jacobian_parts(q, tool_T)
    w = z * qd[:, None]                                  # z_j qd_j
    omega_prev = np.cumsum(w, axis=0) - w                # angular velocity of frame i (joints < i)
    zdot = np.cross(omega_prev, z)
    pdot = np.cross(w, p - o).sum(axis=0)
    # velocity of origin o_i: sum over joints j < i of z_j qd_j x (o_i - o_j)
    odot = np.zeros((6, 3))
    for i in range(1, 6):
        odot[i] = np.cross(w[:i], o[i] - o[:i]).sum(axis=0)
    Jd = np.empty((6, 6))
    Jd[:3] = (np.cross(zdot, p - o) + np.cross(z, pdot - odot)).T
    Jd[3:] = zdot.T
    return Jd


def jacob0_dot(q, qd, tool=None) -> np.ndarray:
    """Time derivative of :func:`jacob0` along the motion :math:`\\dot q`.

    .. math::

        \\dot J_{:,i} = \\begin{bmatrix}
            \\dot z_{i-1} \\times (p - o_{i-1}) + z_{i-1} \\times (\\dot p - \\dot o_{i-1}) \\\\
            \\dot z_{i-1} \\end{bmatrix},
        \\qquad \\dot z_{i-1} = \\omega_{i-1} \\times z_{i-1},
        \\quad \\omega_{i-1} = \\sum_{j < i} z_{j-1} \\dot q_j

    Parameters
    ----------
    q, qd : array_like, shape (6,)
        Joint angles (rad) and velocities (rad/s).
    tool : array_like, shape (4, 4), optional
        Tool transform (default identity).

    Returns
    -------
    ndarray, shape (6, 6)

    Raises
    ------
    ValueError
        If ``q`` or ``qd`` is not 6 finite values, or ``tool`` is not a homogeneous transform.
    """
    qd_arr = _as_q("qd", qd)
    return _jacob0_dot(_as_q("q", q), qd_arr, _as_transform("tool", tool, allow_none=True))


def jacob_dot(q, qd, tool=None) -> np.ndarray:
    """Velocity-product term :math:`\\dot J(q, \\dot q)\\,\\dot q` (base frame, rows v then ω).

    The workspace acceleration is :math:`\\dot x = J\\ddot q + \\dot J \\dot q`; this is the
    second term (as Robotics Toolbox's ``jacob_dot``), needed by workspace inverse dynamics
    :math:`\\ddot q = J^{-1}(a - \\dot J \\dot q)`.  Computed analytically (see
    :func:`jacob0_dot`).

    Returns
    -------
    ndarray, shape (6,)

    Raises
    ------
    ValueError
        If ``q`` or ``qd`` is not 6 finite values, or ``tool`` is not a homogeneous transform.
    """
    qd_arr = _as_q("qd", qd)
    return _jacob0_dot(_as_q("q", q), qd_arr,
                       _as_transform("tool", tool, allow_none=True)) @ qd_arr


# --------------------------------------------------------------------------- measures

def manipulability(q, method: str = "yoshikawa", *, axes: str = "all", tool=None) -> float:
    """Manipulability of the Puma at ``q`` from the singular values :math:`\\sigma_i` of J.

    .. math::

        w_{Y} = \\sqrt{\\det(J J^\\top)} = \\prod_i \\sigma_i, \\qquad
        w_{\\min} = \\sigma_{\\min}(J), \\qquad
        w_{\\kappa} = \\sigma_{\\min}(J) / \\sigma_{\\max}(J)

    Parameters
    ----------
    q : array_like, shape (6,)
        Joint angles (rad).
    method : {"yoshikawa", "minsingular", "invcondition"}
        Which measure.
    axes : {"all", "trans", "rot"}
        Rows of :func:`jacob0` used: all six, the translational (3, 6) block or the
        rotational (3, 6) block.
    tool : array_like, shape (4, 4), optional
        Tool transform (default identity).

    Returns
    -------
    float
        Non-negative; 0 at a singularity (for the rows considered).

    Raises
    ------
    ValueError
        Unknown ``method`` or ``axes`` (the message lists the valid ones), bad ``q``/``tool``.
    """
    if method not in MANIPULABILITY_METHODS:
        raise ValueError(f"method must be one of {MANIPULABILITY_METHODS}, got {method!r}")
    if axes not in _AXES:
        raise ValueError(f"axes must be one of {tuple(_AXES)}, got {axes!r}")
    J = jacob0(q, tool)[_AXES[axes]]
    s = np.linalg.svd(J, compute_uv=False)
    if method == "yoshikawa":
        return float(np.prod(s))
    if method == "minsingular":
        return float(s[-1])
    return float(s[-1] / s[0]) if s[0] > 0.0 else 0.0


def _arm_measures(q: np.ndarray) -> tuple[float, float]:
    """Signed shoulder measure rho (m) and elbow measure sin(q3 + beta)."""
    c2 = math.cos(q[1])
    c23, s23 = math.cos(q[1] + q[2]), math.sin(q[1] + q[2])
    rho = _A2 * c2 + _A3 * c23 - _D4 * s23
    return rho, math.sin(q[2] + _BETA)


def singularity_measures(q) -> dict[str, float]:
    """Continuous distances from the three Puma singularities (dimensionless, ≥ 0).

    .. math::

        m_{shoulder} = \\frac{|\\rho|}{a_2 + L}, \\qquad
        m_{elbow} = |\\sin(q_3 + \\beta)|, \\qquad
        m_{wrist} = |\\sin q_5|

    where :math:`\\rho = a_2 c_2 + a_3 c_{23} - d_4 s_{23}` is the horizontal distance of the
    wrist centre from the vertical line through the shoulder offset (wrist centre at
    horizontal distance :math:`d_3` from :math:`z_0` when it vanishes),
    :math:`L = \\sqrt{a_3^2 + d_4^2}`, :math:`\\beta = \\operatorname{atan2}(d_4, a_3)`
    (elbow, shoulder and wrist centre collinear when :math:`\\sin(q_3+\\beta) = 0`).  The
    determinant of :func:`jacob0` is
    :math:`a_2 L \\sin(q_3+\\beta)\\,\\rho\\,\\sin q_5`, so J is rank deficient exactly when
    one measure is zero.

    Returns
    -------
    dict
        ``{"shoulder": ..., "elbow": ..., "wrist": ...}``.

    Raises
    ------
    ValueError
        If ``q`` is not 6 finite values.
    """
    q = _as_q("q", q)
    rho, s_elbow = _arm_measures(q)
    return {"shoulder": abs(rho) / _REACH, "elbow": abs(s_elbow), "wrist": abs(math.sin(q[4]))}


def singularities(q, tol: float = 1e-6) -> tuple[str, ...]:
    """Names of the singularities the arm is in at ``q`` (subset of ``SINGULARITY_KINDS``).

    A kind is reported when its :func:`singularity_measures` value is below ``tol``:
    ``"shoulder"`` (wrist centre on the vertical line through the shoulder offset),
    ``"elbow"`` (arm fully stretched or folded), ``"wrist"`` (:math:`q_5 = 0` or
    :math:`\\pm\\pi`, axes 4 and 6 aligned).

    Raises
    ------
    ValueError
        If ``q`` is not 6 finite values or ``tol`` is not positive.
    """
    if not (np.isfinite(tol) and tol > 0.0):
        raise ValueError(f"tol must be > 0, got {tol!r}")
    m = singularity_measures(q)
    return tuple(kind for kind in SINGULARITY_KINDS if m[kind] < tol)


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


def _pose_error(T_goal: np.ndarray, T: np.ndarray) -> np.ndarray:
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
        e = _pose_error(T, _frames(qq)[6] @ tool_T)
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
