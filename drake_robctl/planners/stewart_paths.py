"""The two test paths of document 002 §5 as pose and leg-length trajectories.

* :class:`VerticalPath` (study case 1, eqs. 81-83): from :math:`z_0` = 19.7 in up to
  :math:`z_f` = 14.5 in at v = 0.4 in/s with parabolic blends, then back down.  We read the
  garbled eqs. (81)-(83) as blends of T/6 at each end:

  .. math::

      z(t) = \\begin{cases}
        z_0 + s\\,a t^2/2, & 0 \\le t \\le T/6 \\\\
        z_0 + s\\,(v t - vT/12), & T/6 \\le t \\le 5T/6 \\\\
        z_f - s\\,a (T - t)^2/2, & 5T/6 \\le t \\le T
      \\end{cases}, \\quad
      T = \\frac{6\\Delta z}{5 v}, \\; a = \\frac{6v}{T}, \\; s = \\mathrm{sign}(z_f - z_0).

  (z decreases going up: {B} points down.)
* :class:`CirclePath` (study case 2, eqs. 84-87): :math:`x = x_c + R\\cos\\phi`,
  :math:`y = y_c + R\\sin\\phi`, with :math:`\\phi` accelerating, cruising at
  :math:`\\omega` and decelerating:

  .. math::

      \\phi = \\begin{cases}
        \\beta t^2/2, & 0 \\le t \\le t_1 \\\\
        \\phi(t_1) + \\omega (t - t_1), & t_1 \\le t \\le t_2 \\\\
        2\\pi - \\beta (t_3 - t)^2/2, & t_2 \\le t \\le t_3
      \\end{cases}, \\quad
      \\omega = \\beta t_1, \\; \\beta = \\frac{2\\pi}{t_1 (t_3 - t_1)}, \\; t_3 = t_1 + t_2,

  so :math:`t_2 = 2\\pi/\\omega`.  The blend time :math:`t_1` is not printed; by default we
  take :math:`t_1 = \\omega t_q^2/\\pi` with :math:`t_q` = 10 s, so that the circle is a
  quarter done when the payload arrives at ~10 s, as the text reports (t1 ≈ 11.1 s).

Each path evaluates analytically (``evaluate(t)``), samples to arrays with the leg
lengths, rates and accelerations from the inverse kinematics (:func:`sample_path`), and
becomes a Drake ``TrajectorySource`` over a ``PiecewisePolynomial`` (:func:`make_pose_source`,
:func:`make_leg_source`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_robctl.kinematics.stewart import (INCH, SPBM_GEOMETRY, StewartGeometry,
                                             inverse_kinematics, leg_accelerations, leg_rates)
from drake_robctl.validation import as_vector, check_positive

__all__ = ["VerticalPath", "CirclePath", "HoldPath", "StewartPathSamples", "sample_path",
           "pose_trajectory", "leg_trajectory", "make_pose_source", "make_leg_source"]


def _blend_move(t, p0, p1, speed):
    """Parabolic-blend move of eqs. (81)-(83) from p0 to p1: position, rate, accel at t >= 0."""
    dist = abs(p1 - p0)
    s = np.sign(p1 - p0)
    T = 6.0 * dist / (5.0 * speed)
    a = 6.0 * speed / T
    t = np.clip(t, 0.0, T)
    pos = np.where(t <= T / 6.0, p0 + s * a * t**2 / 2.0,
                   np.where(t <= 5.0 * T / 6.0, p0 + s * (speed * t - speed * T / 12.0),
                            p1 - s * a * (T - t) ** 2 / 2.0))
    vel = np.where(t <= T / 6.0, s * a * t,
                   np.where(t <= 5.0 * T / 6.0, s * speed, s * a * (T - t)))
    acc = np.where(t < T / 6.0, s * a, np.where(t <= 5.0 * T / 6.0, 0.0, -s * a))
    return pos, vel, acc, T


@dataclass(frozen=True)
class VerticalPath:
    """Study case 1: vertical up-and-down motion with parabolic blends (eqs. 81-83).

    Parameters
    ----------
    z0, zf : float
        Start and turn-around heights in {B} [m]; defaults 19.7 in and 14.5 in.
    speed : float
        Cruise speed v [m/s], > 0; default 0.4 in/s.
    dwell : float
        Rest at :math:`z_f` before the way back [s], >= 0 (not in the paper; default 3 s).
    return_trip : bool
        Move back to :math:`z_0` after the dwell (the paper sets the payload back down).
    end_hold : float
        Rest at the end [s], >= 0 (default 2 s).
    xy : tuple of 2 float
        Constant x, y [m].
    """

    z0: float = 19.7 * INCH
    zf: float = 14.5 * INCH
    speed: float = 0.4 * INCH
    dwell: float = 3.0
    return_trip: bool = True
    end_hold: float = 2.0
    xy: tuple = (0.0, 0.0)

    def __post_init__(self):
        check_positive("z0", self.z0)
        check_positive("zf", self.zf)
        if self.z0 == self.zf:
            raise ValueError("zf must differ from z0")
        check_positive("speed", self.speed)
        check_positive("dwell", self.dwell, allow_zero=True)
        check_positive("end_hold", self.end_hold, allow_zero=True)
        object.__setattr__(self, "xy", tuple(as_vector("xy", self.xy, 2)))

    @property
    def travel_time(self) -> float:
        """T of one move, :math:`6\\Delta z/(5v)` [s]."""
        return 6.0 * abs(self.zf - self.z0) / (5.0 * self.speed)

    @property
    def acceleration(self) -> float:
        """Blend acceleration :math:`a = 6v/T` [m/s²]."""
        return 6.0 * self.speed / self.travel_time

    @property
    def duration(self) -> float:
        T = self.travel_time
        return (2.0 * T + self.dwell if self.return_trip else T) + self.end_hold

    @property
    def breakpoints(self) -> np.ndarray:
        """Times where the acceleration jumps (and the start and end)."""
        T = self.travel_time
        b = [0.0, T / 6.0, 5.0 * T / 6.0, T]
        if self.return_trip:
            t0 = T + self.dwell
            b += [t0, t0 + T / 6.0, t0 + 5.0 * T / 6.0, t0 + T]
        b.append(self.duration)
        return np.unique(np.array(b))

    def evaluate(self, t):
        """Pose, pose rate and pose acceleration at times ``t`` (scalar or (N,)).

        Returns
        -------
        pose, pose_rate, pose_accel : ndarray (N, 6) (or (6,) for scalar t)
        """
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        T = self.travel_time
        z, zd, zdd, _ = _blend_move(tt, self.z0, self.zf, self.speed)
        if self.return_trip:
            t_back = tt - (T + self.dwell)
            zb, zbd, zbdd, _ = _blend_move(t_back, self.zf, self.z0, self.speed)
            back = t_back > 0.0
            z = np.where(back, zb, z)
            zd = np.where(back, zbd, zd)
            zdd = np.where(back, zbdd, zdd)
        n = tt.shape[0]
        pose = np.zeros((n, 6))
        pose[:, 0], pose[:, 1], pose[:, 2] = self.xy[0], self.xy[1], z
        rate = np.zeros((n, 6))
        rate[:, 2] = zd
        acc = np.zeros((n, 6))
        acc[:, 2] = zdd
        if np.ndim(t) == 0:
            return pose[0], rate[0], acc[0]
        return pose, rate, acc


@dataclass(frozen=True)
class CirclePath:
    """Study case 2: a horizontal circle with accelerate / cruise / decelerate (eqs. 84-87).

    Parameters
    ----------
    radius : float
        R [m], > 0; default 3 in.
    angular_speed : float
        Cruise :math:`\\omega = \\beta t_1` [rad/s], > 0; default 0.350.
    accel_time : float, optional
        :math:`t_1` [s], in (0, 2π/ω]; default :math:`\\omega\\,(10\\,\\mathrm{s})^2/\\pi`
        (see the module docstring).
    z : float
        Height in {B} [m]; the paper does not print it, default 17 in.
    center : tuple of 2 float
        :math:`(x_c, y_c)` [m].
    end_hold : float
        Rest at the end [s], >= 0 (default 2 s).
    """

    radius: float = 3.0 * INCH
    angular_speed: float = 0.350
    accel_time: float | None = None
    z: float = 17.0 * INCH
    center: tuple = (0.0, 0.0)
    end_hold: float = 2.0

    def __post_init__(self):
        check_positive("radius", self.radius)
        w = check_positive("angular_speed", self.angular_speed)
        t1 = w * 10.0**2 / np.pi if self.accel_time is None else float(self.accel_time)
        if not (0.0 < t1 <= 2.0 * np.pi / w):
            raise ValueError(f"accel_time must be in (0, 2*pi/angular_speed] = "
                             f"(0, {2 * np.pi / w:.4g}] s, got {t1!r}")
        object.__setattr__(self, "accel_time", t1)
        check_positive("z", self.z)
        check_positive("end_hold", self.end_hold, allow_zero=True)
        object.__setattr__(self, "center", tuple(as_vector("center", self.center, 2)))

    @property
    def cruise_end(self) -> float:
        """:math:`t_2 = 2\\pi/\\omega` [s]."""
        return 2.0 * np.pi / self.angular_speed

    @property
    def motion_time(self) -> float:
        """:math:`t_3 = t_1 + t_2` [s]."""
        return self.accel_time + self.cruise_end

    @property
    def angular_acceleration(self) -> float:
        """:math:`\\beta = \\omega/t_1` [rad/s²]."""
        return self.angular_speed / self.accel_time

    @property
    def duration(self) -> float:
        return self.motion_time + self.end_hold

    @property
    def breakpoints(self) -> np.ndarray:
        return np.unique([0.0, self.accel_time, self.cruise_end, self.motion_time,
                          self.duration])

    def phase(self, t):
        """:math:`\\phi, \\dot\\phi, \\ddot\\phi` at times ``t``."""
        tt = np.clip(np.asarray(t, dtype=float), 0.0, self.motion_time)
        t1, t2, t3 = self.accel_time, self.cruise_end, self.motion_time
        w, b = self.angular_speed, self.angular_acceleration
        phi = np.where(tt <= t1, 0.5 * b * tt**2,
                       np.where(tt <= t2, 0.5 * b * t1**2 + w * (tt - t1),
                                2.0 * np.pi - 0.5 * b * (t3 - tt) ** 2))
        phid = np.where(tt <= t1, b * tt, np.where(tt <= t2, w, b * (t3 - tt)))
        phidd = np.where(tt < t1, b, np.where(tt <= t2, 0.0, -b))
        phidd = np.where(np.asarray(t) >= t3, 0.0, phidd)
        return phi, phid, phidd

    def evaluate(self, t):
        """Pose, pose rate and pose acceleration at times ``t`` (scalar or (N,))."""
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        phi, phid, phidd = self.phase(tt)
        c, s = np.cos(phi), np.sin(phi)
        R = self.radius
        n = tt.shape[0]
        pose = np.zeros((n, 6))
        pose[:, 0] = self.center[0] + R * c
        pose[:, 1] = self.center[1] + R * s
        pose[:, 2] = self.z
        rate = np.zeros((n, 6))
        rate[:, 0] = -R * s * phid
        rate[:, 1] = R * c * phid
        acc = np.zeros((n, 6))
        acc[:, 0] = -R * c * phid**2 - R * s * phidd
        acc[:, 1] = -R * s * phid**2 + R * c * phidd
        if np.ndim(t) == 0:
            return pose[0], rate[0], acc[0]
        return pose, rate, acc


@dataclass(frozen=True)
class HoldPath:
    """Hold a constant pose (regulation tests, payload-step studies at rest).

    Parameters
    ----------
    pose : array_like (6,)
        Held pose [m, rad]; default the circle's start pose (3 in, 0, 17 in).
    duration : float
        [s], > 0.
    """

    pose: tuple = (3.0 * INCH, 0.0, 17.0 * INCH, 0.0, 0.0, 0.0)
    duration: float = 5.0

    def __post_init__(self):
        object.__setattr__(self, "pose", tuple(as_vector("pose", self.pose, 6)))
        check_positive("duration", self.duration)

    @property
    def breakpoints(self) -> np.ndarray:
        return np.array([0.0, self.duration])

    def evaluate(self, t):
        """Pose, zero rate, zero acceleration at times ``t``."""
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        pose = np.tile(np.asarray(self.pose), (tt.shape[0], 1))
        zero = np.zeros_like(pose)
        if np.ndim(t) == 0:
            return pose[0], zero[0], zero[0]
        return pose, zero, zero.copy()


@dataclass(frozen=True)
class StewartPathSamples:
    """A sampled path: times, poses and leg-length trajectories (all arrays, SI).

    Attributes
    ----------
    t : (N,)
    pose, pose_dot, pose_ddot : (N, 6)
    lengths, lengths_dot, lengths_ddot : (N, 6)
    """

    t: np.ndarray
    pose: np.ndarray
    pose_dot: np.ndarray
    pose_ddot: np.ndarray
    lengths: np.ndarray
    lengths_dot: np.ndarray
    lengths_ddot: np.ndarray


def _sample_times(path, dt):
    dt = check_positive("dt", dt)
    n = int(np.ceil(path.duration / dt))
    return np.unique(np.concatenate([np.linspace(0.0, path.duration, n + 1), path.breakpoints]))


def sample_path(path, dt: float = 0.01,
                geometry: StewartGeometry = SPBM_GEOMETRY) -> StewartPathSamples:
    """Sample a path every ``dt`` (plus its breakpoints) and convert it to leg space.

    .. math:: l = \\mathrm{IK}(a), \\quad \\dot l = J_M^{-1}\\dot a, \\quad
              \\ddot l = \\tfrac{d}{dt}(J_M^{-1}\\dot a)

    Parameters
    ----------
    path : VerticalPath, CirclePath or HoldPath
    dt : float
        Sample spacing [s], > 0.
    geometry : StewartGeometry

    Returns
    -------
    StewartPathSamples
    """
    t = _sample_times(path, dt)
    pose, rate, acc = path.evaluate(t)
    return StewartPathSamples(t=t, pose=pose, pose_dot=rate, pose_ddot=acc,
                              lengths=inverse_kinematics(pose, geometry),
                              lengths_dot=leg_rates(pose, rate, geometry),
                              lengths_ddot=leg_accelerations(pose, rate, acc, geometry))


def pose_trajectory(path, dt: float = 0.01) -> PiecewisePolynomial:
    """Cubic-Hermite ``PiecewisePolynomial`` of the pose through exact samples and rates.

    Exact for the vertical path (piecewise quadratic, knots at its breakpoints); for the
    circle the interpolation error is :math:`O(R\\omega^4 dt^4)` (~1e-13 m at 10 ms).
    """
    t = _sample_times(path, dt)
    pose, rate, _ = path.evaluate(t)
    return PiecewisePolynomial.CubicHermite(t, pose.T, rate.T)


def leg_trajectory(path, dt: float = 0.01,
                   geometry: StewartGeometry = SPBM_GEOMETRY) -> PiecewisePolynomial:
    """Cubic-Hermite ``PiecewisePolynomial`` of the leg lengths (IK samples and exact rates)."""
    s = sample_path(path, dt, geometry)
    return PiecewisePolynomial.CubicHermite(s.t, s.lengths.T, s.lengths_dot.T)


def make_pose_source(path, dt: float = 0.01) -> TrajectorySource:
    """The Cartesian trajectory planner of Fig. 5: a ``TrajectorySource`` whose output is the
    desired pose state :math:`(a_d, \\dot a_d)` (12)."""
    return TrajectorySource(pose_trajectory(path, dt), output_derivative_order=1)


def make_leg_source(path, dt: float = 0.01,
                    geometry: StewartGeometry = SPBM_GEOMETRY) -> TrajectorySource:
    """Planner and inverse kinematics in one block: output :math:`(l_d, \\dot l_d)` (12)."""
    return TrajectorySource(leg_trajectory(path, dt, geometry), output_derivative_order=1)
