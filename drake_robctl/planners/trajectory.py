"""Trajectory value objects: a joint-space trajectory and a workspace (Cartesian) trajectory.

Both hold their samples (what a planner returns, as Robotics Toolbox's ``Trajectory``) and a
Drake interpolant of them, so that a trajectory can be evaluated at any time and turned into
a Drake source system (:meth:`JointTrajectory.to_source`, :meth:`CartesianTrajectory.to_source`).

Conventions
-----------
- Joint trajectories: ``t (N,)``, ``q, qd, qdd (N, n)``.
- Cartesian trajectories: ``t (N,)``, poses ``T (N, 4, 4)`` of the end-effector frame in the
  base frame; spatial velocities and accelerations ``(N, 6)`` ordered **[v; ω]** (linear
  first, as the rows of Robotics Toolbox's ``jacob0``), both expressed in the base frame,
  ``v`` being the velocity of the frame origin.  (Drake's ``SpatialVelocity`` is [ω; v].)
- Outside ``[t[0], t[-1]]`` both hold the nearest end point with zero velocity and zero
  acceleration ("track the trajectory, then hold its end point").
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.polynomial import Polynomial
from pydrake.trajectories import PiecewisePolynomial, PiecewiseQuaternionSlerp

from drake_robctl.validation import check_finite, check_positive
from drake_robctl.planners.sources import CartesianTrajectorySource, JointTrajectorySource

__all__ = ["JointTrajectory", "CartesianTrajectory", "PoseEvaluator", "check_times", "quintic_hermite",
           "polynomial_from_coefficients"]

#: Relative tolerance used to compare break times and end points.
_TIME_TOL = 1e-12


def check_times(name: str, t) -> np.ndarray:
    """Return ``t`` as a finite, strictly increasing 1-D float array of at least 2 samples.

    Raises
    ------
    ValueError
        If ``t`` is not 1-D, has fewer than 2 samples, holds NaN/inf, spans zero duration or
        is not strictly increasing; the message names ``name``.
    """
    arr = np.asarray(t, dtype=float)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a 1-D array of times, got an array of shape {arr.shape}")
    if arr.shape[0] < 2:
        raise ValueError(f"{name} must hold at least 2 times, got {arr.shape[0]}")
    check_finite(name, arr)
    if arr[-1] == arr[0]:
        raise ValueError(f"{name} must span a positive duration, got t[0] == t[-1] == {arr[0]!r}")
    steps = np.diff(arr)
    if np.any(steps <= 0.0):
        k = int(np.argmax(steps <= 0.0))
        raise ValueError(f"{name} must be strictly increasing; {name}[{k + 1}] = {arr[k + 1]!r} "
                         f"<= {name}[{k}] = {arr[k]!r}")
    return arr


def _as_samples(name: str, value, shape: tuple[int, ...]) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    check_finite(name, arr)
    return arr


def _frozen(arr: np.ndarray) -> np.ndarray:
    arr = np.array(arr, dtype=float, copy=True)
    arr.setflags(write=False)
    return arr


def quintic_hermite(t: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> PiecewisePolynomial:
    r"""Piecewise quintic through positions, velocities and accelerations at every break.

    On each segment :math:`[t_k, t_{k+1}]` of length :math:`h` and local time
    :math:`\tau = t - t_k`, the polynomial :math:`\sum_{i=0}^5 c_i \tau^i` matches
    :math:`(q, \dot q, \ddot q)` at both ends:

    .. math::

        c_0 = q_k,\quad c_1 = \dot q_k,\quad c_2 = \tfrac12 \ddot q_k,\\
        c_3 = \frac{20\Delta - (8\dot q_{k+1} + 12\dot q_k)h - (3\ddot q_k - \ddot q_{k+1})h^2}{2h^3},\\
        c_4 = \frac{-30\Delta + (14\dot q_{k+1} + 16\dot q_k)h + (3\ddot q_k - 2\ddot q_{k+1})h^2}{2h^4},\\
        c_5 = \frac{12\Delta - 6(\dot q_{k+1} + \dot q_k)h + (\ddot q_{k+1} - \ddot q_k)h^2}{2h^5},

    with :math:`\Delta = q_{k+1} - q_k`.  The result is :math:`C^2` and reproduces every
    sample, velocity and acceleration exactly.

    Parameters
    ----------
    t : (N,) array
        Strictly increasing break times.
    q, qd, qdd : (N, n) arrays
        Samples and their first and second time derivatives.
    """
    h = np.diff(t)[:, None]
    q0, q1, v0, v1, a0, a1 = q[:-1], q[1:], qd[:-1], qd[1:], qdd[:-1], qdd[1:]
    dq = q1 - q0
    coeffs = np.stack([
        q0,
        v0,
        0.5 * a0,
        (20.0 * dq - (8.0 * v1 + 12.0 * v0) * h - (3.0 * a0 - a1) * h**2) / (2.0 * h**3),
        (-30.0 * dq + (14.0 * v1 + 16.0 * v0) * h + (3.0 * a0 - 2.0 * a1) * h**2) / (2.0 * h**4),
        (12.0 * dq - 6.0 * (v1 + v0) * h + (a1 - a0) * h**2) / (2.0 * h**5),
    ], axis=-1)  # (N-1, n, 6)
    return polynomial_from_coefficients(t, coeffs)


def polynomial_from_coefficients(breaks: np.ndarray, coeffs: np.ndarray) -> PiecewisePolynomial:
    """A column-vector :class:`PiecewisePolynomial` from local-time coefficients.

    Parameters
    ----------
    breaks : (S+1,) array
        Segment boundaries.
    coeffs : (S, n, d+1) array
        ``coeffs[k, j, i]`` multiplies :math:`(t - t_k)^i` for output ``j`` on segment ``k``.
    """
    mats = []
    for seg in coeffs:
        m = np.empty((seg.shape[0], 1), dtype=object)
        for j, c in enumerate(seg):
            m[j, 0] = Polynomial(np.ascontiguousarray(c))
        mats.append(m)
    return PiecewisePolynomial(mats, [float(b) for b in breaks])


@dataclass(frozen=True, eq=False)
class JointTrajectory:
    r"""A joint-space trajectory: samples ``t, q, qd, qdd`` and a Drake interpolant of them.

    Parameters
    ----------
    t : (N,) array_like
        Strictly increasing sample times (s), N >= 2.
    q, qd, qdd : (N, n) array_like
        Joint positions (rad), velocities (rad/s) and accelerations (rad/s²) at ``t``.
    interpolant : PiecewisePolynomial, optional
        The exact trajectory :math:`q(t)` on ``[t[0], t[-1]]`` when the planner knows it (an
        analytic planner such as :func:`~drake_robctl.planners.jtraj` passes its polynomial).
        When omitted, the piecewise quintic Hermite through ``(q, qd, qdd)``
        (:func:`quintic_hermite`) is used, which reproduces every sample exactly and is
        :math:`C^2`.  ``qd`` and ``qdd`` of :meth:`sample` are the first and second time
        derivatives of the interpolant.

    Notes
    -----
    The arrays are stored read-only.  Outside ``[t[0], t[-1]]`` :meth:`sample` (and the
    source system of :meth:`to_source`) hold the nearest end point with zero velocity and
    acceleration.

    Raises
    ------
    ValueError
        On a non-increasing or too short ``t``, mismatched shapes, NaN/inf, or an
        ``interpolant`` whose size or time span does not match the samples.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    interpolant: PiecewisePolynomial | None = field(default=None, repr=False)

    def __post_init__(self):
        t = check_times("t", self.t)
        q = np.asarray(self.q, dtype=float)
        if q.ndim != 2 or q.shape[0] != t.shape[0]:
            raise ValueError(f"q must have shape (N, n) = ({t.shape[0]}, n) to match t, got {q.shape}")
        if q.shape[1] < 1:
            raise ValueError("q must have at least one joint column")
        check_finite("q", q)
        qd = _as_samples("qd", self.qd, q.shape)
        qdd = _as_samples("qdd", self.qdd, q.shape)
        n = q.shape[1]
        pp = self.interpolant
        if pp is None:
            pp = quintic_hermite(t, q, qd, qdd)
        else:
            if not isinstance(pp, PiecewisePolynomial):
                raise ValueError(f"interpolant must be a PiecewisePolynomial, got {type(pp).__name__}")
            if pp.rows() != n or pp.cols() != 1:
                raise ValueError(f"interpolant must be a {n}x1 PiecewisePolynomial, "
                                 f"got {pp.rows()}x{pp.cols()}")
            tol = _TIME_TOL * max(1.0, abs(t[0]), abs(t[-1]))
            if abs(pp.start_time() - t[0]) > tol or abs(pp.end_time() - t[-1]) > tol:
                raise ValueError(f"interpolant must span [t[0], t[-1]] = [{t[0]}, {t[-1]}], "
                                 f"got [{pp.start_time()}, {pp.end_time()}]")
            pp = pp.Clone()
        for name, value in (("t", t), ("q", q), ("qd", qd), ("qdd", qdd)):
            object.__setattr__(self, name, _frozen(value))
        object.__setattr__(self, "interpolant", pp)
        object.__setattr__(self, "_pp_d", pp.derivative(1))
        object.__setattr__(self, "_pp_dd", pp.derivative(2))

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_piecewise_polynomial(cls, pp: PiecewisePolynomial, t) -> "JointTrajectory":
        """Sample an exact trajectory ``pp`` (n x 1) at ``t`` and keep ``pp`` as interpolant.

        ``t`` must start at ``pp.start_time()`` and end at ``pp.end_time()``.
        """
        t = check_times("t", t)
        d1, d2 = pp.derivative(1), pp.derivative(2)
        q = pp.vector_values(list(t)).T
        qd = d1.vector_values(list(t)).T
        qdd = d2.vector_values(list(t)).T
        return cls(t, q, qd, qdd, interpolant=pp)

    # ------------------------------------------------------------------ properties
    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.q.shape[1])

    @property
    def num_samples(self) -> int:
        """Number of samples N."""
        return int(self.t.shape[0])

    @property
    def start_time(self) -> float:
        return float(self.t[0])

    @property
    def end_time(self) -> float:
        return float(self.t[-1])

    @property
    def duration(self) -> float:
        """``t[-1] - t[0]`` (s)."""
        return float(self.t[-1] - self.t[0])

    # ------------------------------------------------------------------ evaluation
    def sample(self, t):
        """Evaluate ``(q, qd, qdd)`` of the interpolant at time(s) ``t``.

        Parameters
        ----------
        t : float or (M,) array_like
            Evaluation time(s); outside ``[t[0], t[-1]]`` the nearest end point is held
            with zero velocity and acceleration.

        Returns
        -------
        q, qd, qdd : (n,) arrays for a scalar ``t``, (M, n) arrays for an array ``t``.
        """
        times = np.asarray(t, dtype=float)
        scalar = times.ndim == 0
        times = np.atleast_1d(times)
        if times.ndim != 1:
            raise ValueError(f"t must be a scalar or a 1-D array, got shape {times.shape}")
        check_finite("t", times)
        clamped = np.clip(times, self.t[0], self.t[-1])
        pts = list(clamped)
        q = self.interpolant.vector_values(pts).T
        qd = self._pp_d.vector_values(pts).T
        qdd = self._pp_dd.vector_values(pts).T
        outside = (times < self.t[0]) | (times > self.t[-1])
        qd[outside] = 0.0
        qdd[outside] = 0.0
        if scalar:
            return q[0], qd[0], qdd[0]
        return q, qd, qdd

    def to_piecewise_polynomial(self) -> PiecewisePolynomial:
        """A copy of the interpolant :math:`q(t)` (n x 1) on ``[t[0], t[-1]]``."""
        return self.interpolant.Clone()

    # ------------------------------------------------------------------ composition
    def concatenate(self, other: "JointTrajectory", *, position_tolerance: float = 1e-9) -> "JointTrajectory":
        """This trajectory followed by ``other``, shifted in time to start at ``self.end_time``.

        ``other`` must start where this one ends (``|Δq| <= position_tolerance``); velocity
        and acceleration may jump at the junction.  The junction sample keeps this
        trajectory's end values.

        Raises
        ------
        ValueError
            If ``other`` has another number of joints or does not start at this end point.
        """
        if not isinstance(other, JointTrajectory):
            raise ValueError(f"other must be a JointTrajectory, got {type(other).__name__}")
        if other.n != self.n:
            raise ValueError(f"other must have {self.n} joints, got {other.n}")
        gap = float(np.max(np.abs(other.q[0] - self.q[-1])))
        if gap > position_tolerance:
            raise ValueError(f"other must start at this trajectory's end point "
                             f"(max |Δq| = {gap:g} > position_tolerance = {position_tolerance:g})")
        shift = self.end_time - other.start_time
        pp = self.interpolant.Clone()
        tail = other.interpolant.Clone()
        tail.shiftRight(shift)
        pp.ConcatenateInTime(tail)
        return JointTrajectory(
            np.concatenate([self.t, other.t[1:] + shift]),
            np.vstack([self.q, other.q[1:]]),
            np.vstack([self.qd, other.qd[1:]]),
            np.vstack([self.qdd, other.qdd[1:]]),
            interpolant=pp,
        )

    def then_hold(self, duration: float) -> "JointTrajectory":
        """This trajectory followed by a constant hold of its end point for ``duration`` s.

        Raises
        ------
        ValueError
            If ``duration`` is not > 0.
        """
        duration = check_positive("duration", duration)
        tf = self.end_time
        qe = self.q[-1]
        hold_t = np.array([tf, tf + duration])
        hold_q = np.vstack([qe, qe])
        hold = JointTrajectory(
            hold_t, hold_q, np.zeros_like(hold_q), np.zeros_like(hold_q),
            interpolant=PiecewisePolynomial.ZeroOrderHold(list(hold_t), hold_q.T),
        )
        return self.concatenate(hold, position_tolerance=0.0)

    def to_source(self):
        """A Drake source system of this trajectory, see
        :class:`~drake_robctl.planners.sources.JointTrajectorySource`."""

        return JointTrajectorySource(self)


# ====================================================================== Cartesian
class PoseEvaluator(Protocol):
    """What a :class:`CartesianTrajectory` evaluates: pose, [v; ω] and [a; α] at time ``t``.

    ``evaluate(t)`` is only called with ``t`` inside ``[t[0], t[-1]]``.
    """

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Return ``(p (3,), R (3, 3), V (6,), A (6,))``."""
        ...


class _SampledPose:
    """Interpolates pose samples: positions by Hermite / spline, orientations by Drake slerp.

    Positions: quintic Hermite when velocities and accelerations are known, cubic Hermite
    when only velocities are known, otherwise a C² cubic spline (not-a-knot; linear for
    two samples).  Orientations: :class:`PiecewiseQuaternionSlerp` through the sample
    rotations (shortest arc between consecutive samples), so the angular velocity is
    constant on each segment and the angular acceleration zero.
    """

    def __init__(self, t, T, velocity, acceleration):
        p = T[:, :3, 3]
        if velocity is not None and acceleration is not None:
            self._pos = quintic_hermite(t, p, velocity[:, :3], acceleration[:, :3])
        elif velocity is not None:
            self._pos = PiecewisePolynomial.CubicHermite(list(t), p.T, velocity[:, :3].T)
        elif t.shape[0] >= 3:
            self._pos = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(list(t), p.T, False)
        else:
            self._pos = PiecewisePolynomial.FirstOrderHold(list(t), p.T)
        self._vel = self._pos.derivative(1)
        self._acc = self._pos.derivative(2)
        self._rot = PiecewiseQuaternionSlerp(list(t), [RotationMatrix(R) for R in T[:, :3, :3]])

    def evaluate(self, t):
        p = self._pos.value(t)[:, 0]
        R = self._rot.orientation(t).rotation()
        V = np.concatenate([self._vel.value(t)[:, 0], self._rot.angular_velocity(t).ravel()])
        A = np.concatenate([self._acc.value(t)[:, 0], self._rot.angular_acceleration(t).ravel()])
        return p, R, V, A


def _check_poses(name: str, T, N: int) -> np.ndarray:
    arr = np.asarray(T, dtype=float)
    if arr.shape != (N, 4, 4):
        raise ValueError(f"{name} must have shape ({N}, 4, 4) to match t, got {arr.shape}")
    check_finite(name, arr)
    bottom = np.abs(arr[:, 3, :] - np.array([0.0, 0.0, 0.0, 1.0])).max(axis=1)
    R = arr[:, :3, :3]
    ortho = np.abs(np.einsum("kji,kjl->kil", R, R) - np.eye(3)).max(axis=(1, 2))
    det = np.linalg.det(R)
    bad = (bottom > 1e-12) | (ortho > 1e-9) | (det <= 0.0)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise ValueError(f"{name}[{k}] must be a homogeneous transform with a proper rotation "
                         f"(|R^T R - I| = {ortho[k]:.2g}, det R = {det[k]:.6g}, "
                         f"last row {arr[k, 3]})")
    return arr


@dataclass(frozen=True, eq=False)
class CartesianTrajectory:
    """A workspace trajectory of the end-effector frame: poses and, where known, their rates.

    Parameters
    ----------
    t : (N,) array_like
        Strictly increasing sample times (s), N >= 2.
    T : (N, 4, 4) array_like
        Homogeneous poses of the end-effector frame in the base frame.
    velocity : (N, 6) array_like, optional
        Spatial velocity [v; ω] (m/s, rad/s) in the base frame, where the planner knows it.
    acceleration : (N, 6) array_like, optional
        Its time derivative [a; α] (m/s², rad/s²); requires ``velocity``.
    evaluator : PoseEvaluator, optional
        The exact trajectory when the planner knows it in closed form (the planners of
        :mod:`~drake_robctl.planners.cartesian` pass one).  When omitted, the samples are
        interpolated: positions by a Hermite spline through the known derivatives,
        orientations by Drake's :class:`PiecewiseQuaternionSlerp`.

    Raises
    ------
    ValueError
        On bad times, shapes, NaN/inf, a pose that is not a proper rigid transform, or an
        ``acceleration`` without ``velocity``.
    """

    t: np.ndarray
    T: np.ndarray
    velocity: np.ndarray | None = None
    acceleration: np.ndarray | None = None
    evaluator: PoseEvaluator | None = field(default=None, repr=False)

    def __post_init__(self):
        t = check_times("t", self.t)
        N = t.shape[0]
        T = _check_poses("T", self.T, N)
        vel = None if self.velocity is None else _as_samples("velocity", self.velocity, (N, 6))
        acc = None if self.acceleration is None else _as_samples("acceleration", self.acceleration, (N, 6))
        if acc is not None and vel is None:
            raise ValueError("acceleration requires velocity")
        object.__setattr__(self, "t", _frozen(t))
        object.__setattr__(self, "T", _frozen(T))
        object.__setattr__(self, "velocity", None if vel is None else _frozen(vel))
        object.__setattr__(self, "acceleration", None if acc is None else _frozen(acc))
        if self.evaluator is None:
            object.__setattr__(self, "evaluator", _SampledPose(t, T, vel, acc))

    @property
    def num_samples(self) -> int:
        return int(self.t.shape[0])

    @property
    def start_time(self) -> float:
        return float(self.t[0])

    @property
    def end_time(self) -> float:
        return float(self.t[-1])

    @property
    def duration(self) -> float:
        """``t[-1] - t[0]`` (s)."""
        return float(self.t[-1] - self.t[0])

    @property
    def position(self) -> np.ndarray:
        """(N, 3) positions of the frame origin."""
        return self.T[:, :3, 3]

    @property
    def rotation(self) -> np.ndarray:
        """(N, 3, 3) orientations."""
        return self.T[:, :3, :3]

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(p (3,), R (3, 3), V (6,), A (6,))`` at one time ``t``; outside ``[t[0], t[-1]]``
        the nearest end pose is held with zero velocity and acceleration."""
        t = float(t)
        if t < self.t[0] or t > self.t[-1]:
            p, R, _, _ = self.evaluator.evaluate(float(np.clip(t, self.t[0], self.t[-1])))
            return p, R, np.zeros(6), np.zeros(6)
        return self.evaluator.evaluate(t)

    def sample(self, t):
        """Evaluate ``(T, V, A)`` at time(s) ``t``.

        Returns
        -------
        T : (4, 4) or (M, 4, 4) array
        V, A : (6,) or (M, 6) arrays, ordered [v; ω] and [a; α].
        """
        times = np.asarray(t, dtype=float)
        scalar = times.ndim == 0
        times = np.atleast_1d(times)
        if times.ndim != 1:
            raise ValueError(f"t must be a scalar or a 1-D array, got shape {times.shape}")
        check_finite("t", times)
        M = times.shape[0]
        T = np.tile(np.eye(4), (M, 1, 1))
        V = np.empty((M, 6))
        A = np.empty((M, 6))
        for k, tk in enumerate(times):
            p, R, V[k], A[k] = self.evaluate(tk)
            T[k, :3, :3] = R
            T[k, :3, 3] = p
        if scalar:
            return T[0], V[0], A[0]
        return T, V, A

    def pose(self, t: float) -> RigidTransform:
        """The pose at time ``t`` as a Drake :class:`RigidTransform`."""
        p, R, _, _ = self.evaluate(t)
        return RigidTransform(RotationMatrix(R), p)

    def to_source(self):
        """A Drake source system of this trajectory, see
        :class:`~drake_robctl.planners.sources.CartesianTrajectorySource`."""

        return CartesianTrajectorySource(self)
