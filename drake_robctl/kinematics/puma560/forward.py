"""Puma 560 forward kinematics, Jacobians and manipulability measures (standard DH, numpy).

The conventions, the wrist-centre formulas and the singularity factorisation are in the
package docstring (:mod:`drake_robctl.kinematics.puma560`).
"""

from __future__ import annotations

import math

import numpy as np

from drake_robctl.robot_data.puma560 import PUMA560_LINKS

__all__ = [
    "CONFIGURATIONS",
    "MANIPULABILITY_METHODS",
    "SINGULARITY_KINDS",
    "fkine",
    "fkine_all",
    "fkine_many",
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


