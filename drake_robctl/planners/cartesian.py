"""Workspace planners (``ctraj``, straight line, circle) and their conversion to joint space.

The planners return a :class:`~drake_robctl.planners.trajectory.CartesianTrajectory` whose
poses, spatial velocities [v; ω] and accelerations [a; α] are exact: each is a geometric path
:math:`X(\\sigma)` composed with a trapezoidal (lspb) time scaling :math:`\\sigma(t)`, so

.. math::

    v = p'(\\sigma)\\,\\dot\\sigma,\\quad a = p''(\\sigma)\\,\\dot\\sigma^2 + p'(\\sigma)\\,\\ddot\\sigma,
    \\quad \\omega = w(\\sigma)\\,\\dot\\sigma,\\quad \\dot\\omega = w'(\\sigma)\\,\\dot\\sigma^2 + w(\\sigma)\\,\\ddot\\sigma,

with :math:`w` the angular velocity per unit of path parameter.
:func:`to_joint_trajectory` maps such a trajectory to joint space through the Puma 560's
analytic inverse kinematics, keeping one configuration branch.
"""

from __future__ import annotations

import warnings

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RotationMatrix
from pydrake.trajectories import PiecewisePolynomial, PiecewiseQuaternionSlerp

from drake_robctl.planners.joint_space import lspb_polynomial
from drake_robctl.planners.trajectory import CartesianTrajectory, JointTrajectory, check_times
from drake_robctl.rotations import rotation_from_vector
from drake_robctl.validation import (as_rotation_matrix, as_transform_matrix, as_vector, check_finite,
                                     check_positive)

__all__ = [
    "ctraj", "ctraj_displaced", "cartesian_line", "cartesian_circle", "to_joint_trajectory",
    "UnreachablePathError", "SingularPathWarning", "ctraj_source",
]


# ====================================================================== inputs
def _as_pose(name: str, T) -> tuple[np.ndarray, np.ndarray]:
    """``(p, R)`` of a RigidTransform or a 4x4 homogeneous transform."""
    arr = as_transform_matrix(name, T)
    return arr[:3, 3].copy(), arr[:3, :3]


# ====================================================================== paths
class _SegmentGeometry:
    """Straight segment p0 -> p1 with slerp R0 -> R1, parameterised by sigma in [0, length]."""

    def __init__(self, p0, p1, R0, R1, length: float):
        self.p0 = p0
        self.length = length
        self.u = (p1 - p0) / length if length > 0.0 else np.zeros(3)
        self.R0 = R0
        if np.array_equal(R0, R1) or length == 0.0:
            self.slerp = None          # constant orientation, exactly
            self.w = np.zeros(3)
        else:
            # Drake slerp over the normalised parameter [0, 1]: shortest arc, fixed axis.
            self.slerp = PiecewiseQuaternionSlerp([0.0, 1.0], [RotationMatrix(R0), RotationMatrix(R1)])
            self.w = self.slerp.angular_velocity(0.5).ravel() / length

    def at(self, sigma: float):
        if self.slerp is None:
            R = self.R0
        else:
            R = self.slerp.orientation(min(max(sigma / self.length, 0.0), 1.0)).rotation()
        return self.p0 + sigma * self.u, self.u, np.zeros(3), R, self.w, np.zeros(3)


class _CircleGeometry:
    """Arc of a circle parameterised by arc length sigma in [0, radius·|sweep|]."""

    def __init__(self, centre, radius, u, w, normal, start_angle, sweep, R, follow: bool):
        self.c, self.r, self.u, self.wv, self.n = centre, radius, u, w, normal
        self.phi0, self.sign = start_angle, float(np.sign(sweep))
        self.R, self.follow = R, follow
        self.omega = (self.sign / radius) * normal if follow else np.zeros(3)

    def at(self, sigma: float):
        dphi = self.sign * sigma / self.r
        phi = self.phi0 + dphi
        radial = np.cos(phi) * self.u + np.sin(phi) * self.wv
        tangent = -np.sin(phi) * self.u + np.cos(phi) * self.wv
        p = self.c + self.r * radial
        dp = self.sign * tangent
        ddp = -radial / self.r
        if self.follow:
            R = RotationMatrix(AngleAxis(dphi, self.n)).matrix() @ self.R
        else:
            R = self.R
        return p, dp, ddp, R, self.omega, np.zeros(3)


class _TimeScaledPath:
    """Exact evaluator ``X(sigma(t))`` with ``sigma`` an lspb PiecewisePolynomial."""

    def __init__(self, sigma: PiecewisePolynomial, geometry):
        self.sigma = sigma
        self.sigma_d = sigma.derivative(1)
        self.sigma_dd = sigma.derivative(2)
        self.geometry = geometry

    def evaluate(self, t: float):
        s = self.sigma.value(t)[0, 0]
        sd = self.sigma_d.value(t)[0, 0]
        sdd = self.sigma_dd.value(t)[0, 0]
        p, dp, ddp, R, w, dw = self.geometry.at(s)
        V = np.concatenate([dp * sd, w * sd])
        A = np.concatenate([ddp * sd**2 + dp * sdd, dw * sd**2 + w * sdd])
        return p, R, V, A


def _sample_path(t: np.ndarray, path: _TimeScaledPath) -> CartesianTrajectory:
    N = t.shape[0]
    T = np.tile(np.eye(4), (N, 1, 1))
    V = np.empty((N, 6))
    A = np.empty((N, 6))
    for k, tk in enumerate(t):
        p, R, V[k], A[k] = path.evaluate(float(tk))
        T[k, :3, :3] = R
        T[k, :3, 3] = p
    return CartesianTrajectory(t, T, V, A, evaluator=path)


# ====================================================================== planners
def ctraj(T0, T1, t, *, v=None) -> CartesianTrajectory:
    r"""Cartesian trajectory between two poses (Robotics Toolbox ``ctraj``).

    A trapezoidal time scaling :math:`s(t)` from 0 to 1 (:func:`~drake_robctl.planners.lspb`)
    moves the position along the straight line and the orientation along the shortest-arc
    SLERP (Drake :class:`PiecewiseQuaternionSlerp`, i.e. a rotation about the fixed axis
    :math:`\hat k` of :math:`R_0^T R_1 = \mathrm{Rot}(\hat k, \theta)`):

    .. math::

        p(t) = p_0 + s(t)(p_1 - p_0),\quad R(t) = R_0\,\mathrm{Rot}(\hat k, s(t)\theta),\\
        v = \dot s\,(p_1 - p_0),\quad \omega = \dot s\,\theta\,R_0\hat k,\quad
        a = \ddot s\,(p_1 - p_0),\quad \dot\omega = \ddot s\,\theta\,R_0\hat k.

    Parameters
    ----------
    T0, T1 : (4, 4) array_like or RigidTransform
        Start and end poses.
    t : (N,) array_like
        Strictly increasing sample times.
    v : float, optional
        Cruise rate of the normalised path parameter :math:`\dot s` (1/s), in
        :math:`(1/T, 2/T]`; default :math:`1.5/T`.

    Returns
    -------
    CartesianTrajectory
        With exact velocities and accelerations.  ``T0 == T1`` gives a constant trajectory.
    """
    t = check_times("t", t)
    p0, R0 = _as_pose("T0", T0)
    p1, R1 = _as_pose("T1", T1)
    sigma = lspb_polynomial(0.0, 1.0, t[0], t[-1], v=v)
    return _sample_path(t, _TimeScaledPath(sigma, _SegmentGeometry(p0, p1, R0, R1, 1.0)))


def ctraj_displaced(T0, displacement, rotation, move_time: float, *,
                    sample_rate: float = 100.0) -> CartesianTrajectory:
    r""":func:`ctraj` from ``T0`` to the pose displaced by ``displacement`` and turned by ``rotation``.

    .. math::

        p_1 = p_0 + \Delta p, \qquad R_1 = \exp([r]_\times)\,R_0,

    with :math:`r` a rotation vector in the base frame
    (:func:`~drake_robctl.rotations.rotation_from_vector`), sampled at
    ``max(3, round(move_time · sample_rate) + 1)`` uniform times over ``[0, move_time]``.

    Parameters
    ----------
    T0 : (4, 4) array_like or RigidTransform
        Start pose.
    displacement : (3,) array_like
        :math:`\Delta p = p_1 - p_0` (m).
    rotation : (3,) array_like
        :math:`r` (rad).
    move_time : float
        Duration of the move (s), > 0.
    sample_rate : float
        Samples per second (Hz), > 0.

    Returns
    -------
    CartesianTrajectory
    """
    move_time = check_positive("move_time", move_time)
    sample_rate = check_positive("sample_rate", sample_rate)
    T0 = as_transform_matrix("T0", T0)
    T1 = T0.copy()
    T1[:3, 3] += as_vector("displacement", displacement, 3)
    T1[:3, :3] = rotation_from_vector(rotation) @ T0[:3, :3]
    return ctraj(T0, T1, np.linspace(0.0, move_time, max(3, int(round(move_time * sample_rate)) + 1)))


def cartesian_line(p0, p1, R, t, *, v=None) -> CartesianTrajectory:
    r"""Straight segment from ``p0`` to ``p1`` at constant orientation ``R``, lspb timing.

    .. math::

        p(t) = p_0 + \sigma(t)\,\hat u,\quad \hat u = \frac{p_1 - p_0}{L},\quad
        v = \dot\sigma \hat u,\quad a = \ddot\sigma \hat u,\quad \omega = \dot\omega = 0,

    with :math:`\sigma(t)` the lspb profile of the arc length from 0 to :math:`L = |p_1 - p_0|`.

    Parameters
    ----------
    p0, p1 : (3,) array_like
        End points (m).
    R : (3, 3) array_like or RotationMatrix
        Constant tool orientation.
    t : (N,) array_like
        Strictly increasing sample times.
    v : float, optional
        Cruise speed along the line (m/s), in :math:`(L/T, 2L/T]`; default :math:`1.5L/T`.

    Returns
    -------
    CartesianTrajectory
        ``p0 == p1`` gives a constant trajectory.
    """
    t = check_times("t", t)
    p0 = as_vector("p0", p0, 3)
    p1 = as_vector("p1", p1, 3)
    R = as_rotation_matrix("R", R)
    L = float(np.linalg.norm(p1 - p0))
    sigma = lspb_polynomial(0.0, L, t[0], t[-1], v=v)
    return _sample_path(t, _TimeScaledPath(sigma, _SegmentGeometry(p0, p1, R, R, L)))


_ORIENTATIONS = ("constant", "follow")


def _plane_basis(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """In-plane axes (u, w): u is base x projected on the plane (base y if x is normal)."""
    for axis in (np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])):
        u = axis - normal * (normal @ axis)
        if np.linalg.norm(u) > 1e-6:
            u /= np.linalg.norm(u)
            return u, np.cross(normal, u)
    raise AssertionError("unreachable: x and y cannot both be parallel to a unit normal")


def cartesian_circle(centre, radius: float, normal, R, t, *, start_angle: float = 0.0,
                     sweep: float = 2.0 * np.pi, orientation: str = "constant",
                     v=None) -> CartesianTrajectory:
    r"""Circle (or arc) in the plane through ``centre`` normal to ``normal``, lspb timing.

    With in-plane axes :math:`\hat u` (the base x axis projected on the plane, or base y if
    x is normal to it) and :math:`\hat w = \hat n \times \hat u`, and
    :math:`\varphi = \varphi_0 + \mathrm{sign}(\Phi)\,\sigma/r`:

    .. math::

        p = c + r(\cos\varphi\,\hat u + \sin\varphi\,\hat w),\quad
        v = \dot\sigma\,\mathrm{sign}(\Phi)(-\sin\varphi\,\hat u + \cos\varphi\,\hat w),\quad
        a = \ddot\sigma\,\frac{v}{\dot\sigma} - \frac{\dot\sigma^2}{r}(\cos\varphi\,\hat u + \sin\varphi\,\hat w),

    where :math:`\sigma(t)` is the lspb profile of the arc length from 0 to :math:`r|\Phi|`.

    Parameters
    ----------
    centre : (3,) array_like
        Centre (m).
    radius : float
        Radius r > 0 (m).
    normal : (3,) array_like
        Plane normal (normalised here); the circle turns positively about it.
    R : (3, 3) array_like or RotationMatrix
        Tool orientation at the start.
    t : (N,) array_like
        Strictly increasing sample times.
    start_angle : float
        :math:`\varphi_0` (rad), measured from :math:`\hat u` about :math:`\hat n`.
    sweep : float
        Swept angle :math:`\Phi` (rad), nonzero; negative turns clockwise.  Default a full turn.
    orientation : {"constant", "follow"}
        ``"constant"`` keeps ``R`` (ω = 0); ``"follow"`` turns the tool about the normal with
        the radius vector, :math:`R(\varphi) = \mathrm{Rot}(\hat n, \varphi - \varphi_0)R`,
        :math:`\omega = \dot\varphi\,\hat n`.
    v : float, optional
        Cruise tangential speed (m/s), in :math:`(r|\Phi|/T, 2r|\Phi|/T]`; default
        :math:`1.5\,r|\Phi|/T`.

    Returns
    -------
    CartesianTrajectory
    """
    t = check_times("t", t)
    centre = as_vector("centre", centre, 3)
    radius = check_positive("radius", radius)
    normal = as_vector("normal", normal, 3)
    if np.linalg.norm(normal) < 1e-12:
        raise ValueError("normal must be a nonzero vector")
    normal = normal / np.linalg.norm(normal)
    R = as_rotation_matrix("R", R)
    start_angle = float(start_angle)
    check_finite("start_angle", start_angle)
    sweep = float(sweep)
    if not np.isfinite(sweep) or sweep == 0.0:
        raise ValueError(f"sweep must be a finite nonzero angle (rad), got {sweep!r}")
    if orientation not in _ORIENTATIONS:
        raise ValueError(f"orientation must be one of {', '.join(_ORIENTATIONS)}; got {orientation!r}")
    u, w = _plane_basis(normal)
    sigma = lspb_polynomial(0.0, radius * abs(sweep), t[0], t[-1], v=v)
    geometry = _CircleGeometry(centre, radius, u, w, normal, start_angle, sweep, R,
                               orientation == "follow")
    return _sample_path(t, _TimeScaledPath(sigma, geometry))


def ctraj_source(T0, T1, t, *, v=None):
    """:func:`ctraj` as a Drake source system (a
    :class:`~drake_robctl.planners.sources.CartesianTrajectorySource`)."""
    return ctraj(T0, T1, t, v=v).to_source()


# ====================================================================== joint space
class UnreachablePathError(ValueError):
    """A workspace path that cannot be followed on one IK branch.

    Attributes
    ----------
    index : int
        First bad sample.
    time : float
        Its time (s).
    position : (3,) ndarray
        Its pose position (m).
    manipulability : float
        Yoshikawa manipulability at that sample's configuration, or, when the sample has no
        configuration (unreachable, branch or limits lost), at the previous sample's
        (``nan`` for the first sample).
    reason : str
        ``"unreachable"`` (no IK solution), ``"branch"`` (no solution on the kept branch),
        ``"limits"`` (the branch solution violates the joint limits), ``"discontinuity"``
        (the branch solution jumps by more than ``max_joint_step``), ``"singular"`` (the
        Jacobian is too ill-conditioned to give joint velocities).
    """

    def __init__(self, message: str, *, index: int, time: float, position, manipulability: float,
                 reason: str):
        super().__init__(message)
        self.index = int(index)
        self.time = float(time)
        self.position = np.asarray(position, dtype=float).copy()
        self.manipulability = float(manipulability)
        self.reason = reason


class SingularPathWarning(UserWarning):
    """A joint path (``velocity="spline"``) passes near a singularity; see the message."""


def _wrap(a):
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


def _reduced(q):
    """Joint coordinates fixed by the pose at a wrist singularity: q1, q2, q3, q5 and
    q4 + q6 (q5 = 0) or q4 - q6 (q5 = π)."""
    q = np.asarray(q)
    c5 = np.sign(np.cos(q[..., 4]))
    return np.concatenate([q[..., [0, 1, 2, 4]], (q[..., 3] + c5 * q[..., 5])[..., None]], axis=-1)


_VELOCITY_METHODS = ("jacobian", "spline")


def _check_config(config) -> str:
    if not isinstance(config, str) or len(config) != 3 or config[0] not in "lr" \
            or config[1] not in "ud" or config[2] not in "nf":
        raise ValueError(f"config must be a 3-letter string of (l|r)(u|d)(n|f), e.g. 'lun'; got {config!r}")
    return config


def to_joint_trajectory(cart: CartesianTrajectory, *, q_start=None, config: str | None = None,
                        respect_limits: bool = True, velocity: str = "jacobian",
                        min_inverse_condition: float = 1e-6, max_joint_step: float = np.pi / 4,
                        wrist_singular_tol: float = 1e-10) -> JointTrajectory:
    r"""Map a workspace trajectory of the Puma 560 flange to joint space on one IK branch.

    **Positions.**  At every sample all analytic IK solutions
    (:func:`drake_robctl.kinematics.puma560.ikine_analytic`) are computed, unwrapped to lie
    within π of the previous sample's joint angles, and the one of the kept branch closest
    to the previous sample is taken.  The branch is the configuration of ``q_start`` (or
    ``config``, default ``"lun"``: left, elbow up, no flip) as given by
    ``classify_configuration``.

    *Wrist singularity* (:math:`|\sin q_5| \le` ``wrist_singular_tol``, the IK's own
    threshold): flip and no-flip are the same pose there, so the wrist letter is not
    checked, and only :math:`q_4 + q_6` is determined, so the IK keeps :math:`q_4` at its
    previous value (``ikine_analytic(..., q4_hint=q4_prev)``).  When the path leaves such a
    stretch of samples, :math:`q_4` over the stretch is re-chosen to move linearly in time
    from its value before the stretch to the value the pose now requires (constant at that
    value if the path starts singular), with :math:`q_6` adjusted so that :math:`q_4 + q_6`
    (:math:`q_4 - q_6` at :math:`q_5 = \pi`) and the poses are unchanged.  The continuity check then catches a wrist flip (crossing
    :math:`q_5 = 0` on one branch needs :math:`q_4, q_6` to turn by π).

    **Velocities** (``velocity``):

    ``"jacobian"`` (default) — the exact rates of the branch,

    .. math::

        \dot q_k = J(q_k)^{-1} V_k, \qquad
        \ddot q_k = J(q_k)^{-1}\big(A_k - \dot J(q_k, \dot q_k)\,\dot q_k\big),

    with :math:`J` = ``jacob0`` (rows v, ω), :math:`V, A` the trajectory's [v; ω], [a; α]
    and :math:`\dot J\dot q` the analytic velocity-product term (``jacob_dot``).  This is
    correct arbitrarily close to a singularity (the rates there really are large) but
    undefined at it: a sample whose inverse condition number
    :math:`\sigma_{min}/\sigma_{max}(J)` is below ``min_inverse_condition`` raises
    :class:`UnreachablePathError` (reason ``"singular"``) instead of being regularised.
    The samples are interpolated by the quintic Hermite of :class:`JointTrajectory`.

    ``"spline"`` — the derivatives of Drake's C² cubic spline through the IK samples
    (``PiecewisePolynomial.CubicWithContinuousSecondDerivatives``, end slopes
    :math:`J^{+}V` at the two end samples, which is exactly zero for the planners here since
    they start and end at rest).  Finite at a singularity (where :math:`q_4, q_6` are chosen by
    continuity, see above) and consistent with the interpolated positions; near a
    singularity it is only as accurate as the sampling resolves the fast wrist motion.  If
    any sample has an inverse condition number below ``min_inverse_condition`` a
    :class:`SingularPathWarning` names the first one and the smallest manipulability.

    Parameters
    ----------
    cart : CartesianTrajectory
        Poses of the flange (no tool transform) in the base frame.
    q_start : (6,) array_like, optional
        Reference configuration: gives the branch and the angle representation of the first
        sample (need not reproduce the first pose exactly).
    config : str, optional
        Branch as a 3-letter string ``(l|r)(u|d)(n|f)``, used when ``q_start`` is not given;
        if both are given they must agree.
    respect_limits : bool
        Reject branch solutions outside ``JOINT_LIMITS`` (after unwrapping).
    velocity : {"jacobian", "spline"}
        How joint velocities and accelerations are obtained, see above.
    min_inverse_condition : float
        Conditioning threshold for the Jacobian (> 0).
    max_joint_step : float
        Largest allowed ``|Δq|`` of any joint between consecutive samples (rad, > 0); a bigger
        jump means the branch was lost (e.g. through a wrist singularity).
    wrist_singular_tol : float
        :math:`|\sin q_5|` at or below which the wrist is treated as singular (> 0); passed
        to ``ikine_analytic`` as ``wrist_tol``.

    Returns
    -------
    JointTrajectory
        FK of its samples reproduces ``cart.T`` to the IK's round-off.

    Raises
    ------
    UnreachablePathError
        At the first sample that is unreachable, off the branch, outside the limits, a jump
        bigger than ``max_joint_step`` or (``"jacobian"``) too ill-conditioned; the message
        names the sample index, its time, its position and the manipulability.
    ValueError
        On bad arguments (named in the message).
    """
    from drake_robctl.kinematics import puma560 as kin
    from drake_robctl.robot_data.puma560 import JOINT_LIMITS

    if not isinstance(cart, CartesianTrajectory):
        raise ValueError(f"cart must be a CartesianTrajectory, got {type(cart).__name__}")
    if velocity not in _VELOCITY_METHODS:
        raise ValueError(f"velocity must be one of {', '.join(_VELOCITY_METHODS)}; got {velocity!r}")
    min_inverse_condition = check_positive("min_inverse_condition", min_inverse_condition)
    max_joint_step = check_positive("max_joint_step", max_joint_step)
    wrist_singular_tol = check_positive("wrist_singular_tol", wrist_singular_tol)
    if velocity == "jacobian" and (cart.velocity is None or cart.acceleration is None):
        raise ValueError("cart must carry velocity and acceleration for velocity='jacobian' "
                         "(use velocity='spline' for pose samples only)")
    if q_start is not None:
        q_start = as_vector("q_start", q_start, 6)
        branch = kin.classify_configuration(q_start)
        if config is not None and _check_config(config) != branch:
            raise ValueError(f"config {config!r} disagrees with the configuration {branch!r} of q_start")
    else:
        branch = _check_config("lun" if config is None else config)
    shoulder_elbow = branch[:2]
    # wrist letter is fixed at the first non-singular sample if q_start itself is singular
    wrist = branch[2] if q_start is None or abs(np.sin(q_start[4])) > wrist_singular_tol else None
    lo, hi = JOINT_LIMITS[:, 0], JOINT_LIMITS[:, 1]

    t, Ts = cart.t, cart.T
    N = cart.num_samples
    q = np.empty((N, 6))
    prev = q_start
    run = None  # first index of the current run of wrist-singular samples

    def fail(k, reason, detail, q_at=None):
        q_m = q_at if q_at is not None else prev
        m = float(kin.manipulability(q_m)) if q_m is not None else float("nan")
        if q_at is not None:
            where = "there"
        else:
            where = "at the previous sample" if k > 0 else ("at q_start" if prev is not None else "n/a")
        pos = Ts[k, :3, 3]
        if leaving_singularity and reason in ("limits", "branch", "discontinuity"):
            detail += " (right after wrist-singular samples: the path crosses q5 = 0, where the wrist flips)"
        raise UnreachablePathError(
            f"path sample {k} at t = {t[k]:.6g} s, position [{pos[0]:.4f}, {pos[1]:.4f}, "
            f"{pos[2]:.4f}] m: {detail}; manipulability {m:.3g} ({where})",
            index=k, time=t[k], position=pos, manipulability=m, reason=reason)

    leaving_singularity = False
    for k in range(N):
        leaving_singularity = run is not None      # the previous sample was wrist-singular
        q4_hint = 0.0 if prev is None else float(prev[3])
        sols = np.atleast_2d(np.asarray(
            kin.ikine_analytic(Ts[k], q4_hint=q4_hint, wrist_tol=wrist_singular_tol), dtype=float))
        if sols.size == 0:
            fail(k, "unreachable", "no inverse-kinematics solution (outside the workspace)")
        cands, off_limits = [], False
        for sol in sols:
            sol = _wrap(sol) if prev is None else prev + _wrap(sol - prev)
            if k == 0 and respect_limits:  # first sample: the 2π representation inside the limits
                sol = np.where(sol < lo, sol + 2 * np.pi, np.where(sol > hi, sol - 2 * np.pi, sol))
            singular = abs(np.sin(sol[4])) <= wrist_singular_tol
            label = kin.classify_configuration(sol)
            if label[:2] != shoulder_elbow or (wrist is not None and not singular and label[2] != wrist):
                continue
            if respect_limits and (np.any(sol < lo - 1e-12) or np.any(sol > hi + 1e-12)):
                off_limits = True
                continue
            cands.append(sol)
        if not cands:
            if off_limits:
                fail(k, "limits", f"the {branch!r} solution is outside the joint limits")
            fail(k, "branch", f"no inverse-kinematics solution on the {branch!r} branch")
        cands = np.array(cands)
        if prev is None:
            best = cands[0]
        elif run is not None:
            # previous sample at the wrist singularity: its q4 was free, compare the rest
            best = cands[np.argmin(np.linalg.norm(_reduced(cands) - _reduced(prev), axis=1))]
        else:
            best = cands[np.argmin(np.linalg.norm(cands - prev, axis=1))]
        residual = float(np.abs(kin.fkine(best) - Ts[k]).max())
        if residual > 1e-8:
            fail(k, "unreachable", f"inverse kinematics residual {residual:.3g} (degenerate pose)", q_at=best)
        q[k] = best
        singular = abs(np.sin(best[4])) <= wrist_singular_tol
        if run is not None and not singular:
            # leaving a run of wrist-singular samples r..k-1: only q4 + q6 was fixed there, so
            # q4 is re-chosen to move from its entry value to its exit value linearly in time
            r = run
            if r > 0:
                t_in, q4_in = t[r - 1], q[r - 1, 3]
                frac = (t[r:k] - t_in) / (t[k] - t_in)
                q4_run = q4_in + frac * (best[3] - q4_in)
            else:
                q4_run = np.full(k - r, best[3])
            q[r:k, 5] += np.sign(np.cos(q[r:k, 4])) * (q[r:k, 3] - q4_run)
            q[r:k, 3] = q4_run
            if respect_limits:
                bad = np.any((q[r:k] < lo - 1e-12) | (q[r:k] > hi + 1e-12), axis=1)
                if np.any(bad):
                    j = r + int(np.argmax(bad))
                    fail(j, "limits", f"the {branch!r} solution through the wrist singularity "
                         "is outside the joint limits", q_at=q[j])
            first = max(r, 1)
        else:
            first = k
            if singular and run is None:
                run = k
        for j in range(max(first, 1), k + 1):
            step = float(np.max(np.abs(q[j] - q[j - 1])))
            if step > max_joint_step:
                fail(j, "discontinuity",
                     f"the {branch!r} branch jumps by {step:.3g} rad > max_joint_step = "
                     f"{max_joint_step:.3g} (branch lost, e.g. through a singularity)", q_at=q[j])
        if run is not None and not singular:
            run = None
        if wrist is None and not singular:
            wrist = kin.classify_configuration(best)[2]
        prev = best

    # ------------------------------------------------------------------ rates
    J = np.array([kin.jacob0(qk) for qk in q])
    sv = np.linalg.svd(J, compute_uv=False)
    inv_cond = sv[:, -1] / sv[:, 0]
    if velocity == "jacobian":
        qd = np.empty_like(q)
        qdd = np.empty_like(q)
        for k in range(N):
            if inv_cond[k] < min_inverse_condition:
                fail(k, "singular",
                     f"Jacobian inverse condition number {inv_cond[k]:.3g} < min_inverse_condition = "
                     f"{min_inverse_condition:.3g}: joint velocities J^-1 V are undefined here "
                     f"(use velocity='spline' to follow the IK samples)", q_at=q[k])
            qd[k] = np.linalg.solve(J[k], cart.velocity[k])
            qdd[k] = np.linalg.solve(J[k], cart.acceleration[k] - kin.jacob_dot(q[k], qd[k]))
        return JointTrajectory(t, q, qd, qdd)

    if np.any(inv_cond < min_inverse_condition):
        k = int(np.argmax(inv_cond < min_inverse_condition))
        m = np.array([kin.manipulability(qk) for qk in q])
        warnings.warn(
            f"joint path passes near a singularity: sample {k} at t = {t[k]:.6g} s has Jacobian "
            f"inverse condition number {inv_cond[k]:.3g} < {min_inverse_condition:.3g}; smallest "
            f"manipulability {m.min():.3g} at sample {int(np.argmin(m))}", SingularPathWarning,
            stacklevel=2)
    if cart.velocity is not None:
        ends = [np.linalg.lstsq(J[k], cart.velocity[k], rcond=None)[0] for k in (0, N - 1)]
        spline = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
            list(t), q.T, ends[0][:, None], ends[1][:, None])
    elif N >= 3:
        spline = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(list(t), q.T, False)
    else:
        spline = PiecewisePolynomial.FirstOrderHold(list(t), q.T)
    qd = spline.derivative(1).vector_values(list(t)).T
    qdd = spline.derivative(2).vector_values(list(t)).T
    return JointTrajectory(t, q, qd, qdd, interpolant=spline)
