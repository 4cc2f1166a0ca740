"""A rectangular end-effector path at constant speed, stopping at the corners (document 003).

Gorez & Galardini (1991), "Simulation results": the end effector of the PUMA "has to follow a
rectangular path. The displacement along any side of this path was performed at constant
velocity except for short acceleration and deceleration periods after and before the
end-corners."  Each side is therefore a straight :func:`~drake_robctl.planners.cartesian_line`
with a trapezoidal (lspb) speed profile that starts and ends at rest: constant acceleration
for ``ramp_time``, cruise at ``speed``, constant deceleration for ``ramp_time``.  The tool
orientation is constant.  The path can start and end with a stationary hold.

The joint-space trajectory is obtained side by side with
:func:`~drake_robctl.planners.to_joint_trajectory` (analytic inverse kinematics of the Puma 560
on one configuration branch, exact rates :math:`\\dot q = J^{-1}V`,
:math:`\\ddot q = J^{-1}(A - \\dot J\\dot q)`), and the sides are concatenated in time.

:class:`RectangleTask` holds the rectangle of the document's simulations with our choices
where the paper gives none, and :func:`puma_rectangle` plans it (cached per process: the
inverse kinematics of a few thousand samples takes seconds).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from drake_robctl.kinematics.puma560 import fkine
from drake_robctl.planners.cartesian import cartesian_line, to_joint_trajectory
from drake_robctl.planners.trajectory import CartesianTrajectory, JointTrajectory
from drake_robctl.robot_data.puma560 import NAMED_POSES
from drake_robctl.validation import as_vector, check_positive

__all__ = ["PAPER_RECORD_LENGTH", "PAPER_TIMED_SPEED", "RECTANGLE_CONFIG", "RECTANGLE_ORIENTATION",
           "RECTANGLE_PLANES", "RectanglePath", "RectangleTask", "rectangle_path", "rectangle_joint_trajectory", "puma_rectangle"]

#: In-plane axes (u, w) of the named planes, in the base frame: the first side runs along u,
#: the second along w.
RECTANGLE_PLANES: dict[str, tuple[tuple[float, float, float], tuple[float, float, float]]] = {
    "yz": ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),   # vertical plane facing the robot (x = const)
    "xy": ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),   # horizontal plane (z = const)
    "xz": ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),   # vertical plane through the base (y = const)
}

#: Constant flange orientation along the rectangle of document 003: that of the named pose
#: ``qn`` (tool pointing along the base x axis, towards the plane of the rectangle).
RECTANGLE_ORIENTATION = fkine(NAMED_POSES["qn"])[:3, :3].copy()
#: IK branch of the document 003 path: right arm, elbow up, no wrist flip (as ``qn``).
RECTANGLE_CONFIG = "run"


@dataclass(frozen=True, eq=False)
class RectanglePath:
    """A rectangle traversed side by side, at rest at every corner, constant orientation.

    Built by :func:`rectangle_path`; the sides are exact :class:`CartesianTrajectory`
    objects whose evaluator gives the pose, [v; ω] and [a; α] at any time.

    Attributes
    ----------
    corners : (5, 3) ndarray
        Corner positions (m), the last equal to the first.
    rotation : (3, 3) ndarray
        Constant flange orientation in the base frame.
    speed : float
        Cruise speed along each side (m/s).
    ramp_time : float
        Duration of each constant acceleration / deceleration (s).
    start_hold, end_hold : float
        Stationary time at the first corner before the motion and after it (s).
    sides : tuple of 4 CartesianTrajectory
        The sides, each on its own time axis starting at 0.
    side_start_times : (4,) ndarray
        Start time of each side on the path's time axis (s).
    """

    corners: np.ndarray
    rotation: np.ndarray
    speed: float
    ramp_time: float
    start_hold: float
    end_hold: float
    sides: tuple[CartesianTrajectory, ...]
    side_start_times: np.ndarray

    @property
    def motion_end_time(self) -> float:
        """Time at which the last side ends (s)."""
        return float(self.side_start_times[-1] + self.sides[-1].duration)

    @property
    def duration(self) -> float:
        """Total time, holds included (s)."""
        return self.motion_end_time + self.end_hold

    @property
    def corner_times(self) -> np.ndarray:
        """Times at which the end effector is at rest on a corner, between two sides (s)."""
        return np.append(self.side_start_times, self.motion_end_time)

    @property
    def perimeter(self) -> float:
        """Length of the rectangle (m)."""
        return float(np.linalg.norm(np.diff(self.corners, axis=0), axis=1).sum())

    def phases(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Masks of the sample times ``t``: motion, near a corner, cruise speed.

        Returns
        -------
        motion : bool ndarray
            ``t >= start_hold`` (the end effector has started).
        corners : bool ndarray
            In motion and within ``ramp_time`` of a corner time.
        cruise : bool ndarray
            On a side, after its acceleration and before its deceleration.
        """
        t = np.asarray(t, dtype=float)
        motion = t >= self.start_hold
        corners = np.zeros(t.shape, bool)
        for tc in self.corner_times:
            corners |= np.abs(t - tc) <= self.ramp_time
        cruise = np.zeros(t.shape, bool)
        for t0, side in zip(self.side_start_times, self.sides):
            cruise |= (t > t0 + self.ramp_time) & (t < t0 + side.duration - self.ramp_time)
        return motion, corners & motion, cruise

    def _side_index(self, t: float) -> int:
        return int(np.clip(np.searchsorted(self.side_start_times, t, side="right") - 1, 0, 3))

    def position(self, t) -> np.ndarray:
        """Desired flange position(s) (m) at time(s) ``t``: (3,) or (M, 3).

        The first corner before ``start_hold``, the end corner after the motion.
        """
        times = np.asarray(t, dtype=float)
        out = np.empty(times.shape + (3,))
        flat_t, flat_p = times.reshape(-1), out.reshape(-1, 3)
        for k, tk in enumerate(flat_t):
            if tk <= self.side_start_times[0]:
                flat_p[k] = self.corners[0]
            elif tk >= self.motion_end_time:
                flat_p[k] = self.corners[-1]
            else:
                i = self._side_index(tk)
                side = self.sides[i]
                flat_p[k] = side.evaluate(min(tk - self.side_start_times[i], side.end_time))[0]
        return out

    def velocity(self, t) -> np.ndarray:
        """Desired flange linear velocity (m/s) at time(s) ``t``: (3,) or (M, 3)."""
        times = np.asarray(t, dtype=float)
        out = np.zeros(times.shape + (3,))
        flat_t, flat_v = times.reshape(-1), out.reshape(-1, 3)
        for k, tk in enumerate(flat_t):
            if self.side_start_times[0] < tk < self.motion_end_time:
                i = self._side_index(tk)
                side = self.sides[i]
                flat_v[k] = side.evaluate(min(tk - self.side_start_times[i], side.end_time))[2][:3]
        return out


def rectangle_path(centre, width: float, height: float, rotation, *, plane: str = "yz",
                   speed: float = 0.25, ramp_time: float = 0.2, start_hold: float = 0.0,
                   end_hold: float = 0.0, rate: float = 1000.0) -> RectanglePath:
    r"""A rectangle of ``width`` × ``height`` centred on ``centre`` in a base-frame plane.

    With the plane's axes :math:`(\hat u, \hat w)` (:data:`RECTANGLE_PLANES`) the corners are

    .. math::

        p_0 = c - \tfrac{W}{2}\hat u - \tfrac{H}{2}\hat w,\quad p_1 = p_0 + W\hat u,\quad
        p_2 = p_1 + H\hat w,\quad p_3 = p_0 + H\hat w,\quad p_4 = p_0,

    and side :math:`i` of length :math:`L_i` lasts :math:`T_i = L_i/V + t_r`, its arc length
    following the lspb profile with cruise speed :math:`V` and blends :math:`t_r`
    (acceleration :math:`V/t_r`):

    .. math::

        \sigma(\tau) = \begin{cases} \tfrac{V}{2t_r}\tau^2 & \tau \le t_r \\
        V(\tau - \tfrac{t_r}{2}) & t_r < \tau < T_i - t_r \\
        L_i - \tfrac{V}{2t_r}(T_i - \tau)^2 & \tau \ge T_i - t_r \end{cases}

    Parameters
    ----------
    centre : (3,) array_like
        Centre of the rectangle in the base frame (m).
    width, height : float
        Side lengths along :math:`\hat u` and :math:`\hat w` (m), > 0.
    rotation : (3, 3) array_like
        Constant flange orientation.
    plane : {"yz", "xy", "xz"}
        Plane of the rectangle (see :data:`RECTANGLE_PLANES`).
    speed : float
        Cruise speed :math:`V` (m/s), > 0.
    ramp_time : float
        :math:`t_r` (s), in :math:`(0, \min(W, H)/V]` (the upper bound is a triangular profile).
    start_hold, end_hold : float
        Stationary times at the first corner before and after the motion (s), >= 0.
    rate : float
        Sampling rate of each side's :class:`CartesianTrajectory` (Hz), > 0; a side gets
        :math:`\lceil T_i \cdot rate\rceil + 1` samples.

    Raises
    ------
    ValueError
        Naming the parameter, if a value is out of range or ``plane`` is unknown.
    """
    centre = as_vector("centre", centre, 3)
    width = check_positive("width", width)
    height = check_positive("height", height)
    speed = check_positive("speed", speed)
    ramp_time = check_positive("ramp_time", ramp_time)
    start_hold = check_positive("start_hold", start_hold, allow_zero=True)
    end_hold = check_positive("end_hold", end_hold, allow_zero=True)
    rate = check_positive("rate", rate)
    if plane not in RECTANGLE_PLANES:
        raise ValueError(f"plane must be one of {', '.join(RECTANGLE_PLANES)}; got {plane!r}")
    if ramp_time > min(width, height) / speed:
        raise ValueError(f"ramp_time must be in (0, min(width, height)/speed = "
                         f"{min(width, height) / speed:g}] s, got {ramp_time!r}")
    rotation = np.asarray(rotation, dtype=float)
    u, w = (np.asarray(a) for a in RECTANGLE_PLANES[plane])
    p0 = centre - 0.5 * width * u - 0.5 * height * w
    corners = np.array([p0, p0 + width * u, p0 + width * u + height * w, p0 + height * w, p0])
    sides, starts, t0 = [], [], start_hold
    for a, b in zip(corners[:-1], corners[1:]):
        length = float(np.linalg.norm(b - a))
        T = length / speed + ramp_time
        n = int(np.ceil(T * rate - 1e-9)) + 1
        sides.append(cartesian_line(a, b, rotation, np.linspace(0.0, T, n), v=speed))
        starts.append(t0)
        t0 += T
    return RectanglePath(corners, rotation.copy(), speed, ramp_time, start_hold, end_hold,
                         tuple(sides), np.array(starts))


def _hold(q: np.ndarray, t0: float, t1: float) -> JointTrajectory:
    t = np.array([t0, t1])
    qq = np.vstack([q, q])
    return JointTrajectory(t, qq, np.zeros_like(qq), np.zeros_like(qq),
                           interpolant=PiecewisePolynomial.ZeroOrderHold(list(t), qq.T))


def rectangle_joint_trajectory(path: RectanglePath, *, q_start=None,
                               config: str | None = None) -> JointTrajectory:
    """Joint-space trajectory of the Puma 560 following ``path`` on one IK branch.

    Each side is converted by :func:`~drake_robctl.planners.to_joint_trajectory`
    (``velocity="jacobian"``, joint limits respected) starting from the previous side's last
    configuration, so the whole path stays on the branch of ``q_start`` (or ``config``).  The
    sides are joined with :meth:`JointTrajectory.concatenate` (the velocity is zero at every
    corner; the acceleration jumps there, as the paper's path does), preceded and followed by
    the holds.

    Parameters
    ----------
    path : RectanglePath
    q_start, config
        Branch selection, as :func:`~drake_robctl.planners.to_joint_trajectory`.

    Returns
    -------
    JointTrajectory
        On ``[0, path.duration]``; its samples reproduce the path poses to the IK's round-off.

    Raises
    ------
    UnreachablePathError
        If a side leaves the workspace, the branch or the joint limits, or passes a singularity.
    """
    if not isinstance(path, RectanglePath):
        raise ValueError(f"path must be a RectanglePath, got {type(path).__name__}")
    q_ref, joint = q_start, None
    for side in path.sides:
        jt = to_joint_trajectory(side, q_start=q_ref, config=config if q_ref is None else None)
        q_ref = jt.q[-1]
        joint = jt if joint is None else joint.concatenate(jt, position_tolerance=1e-8)
    if path.start_hold > 0.0:
        joint = _hold(joint.q[0], 0.0, path.start_hold).concatenate(joint, position_tolerance=0.0)
    if path.end_hold > 0.0:
        joint = joint.then_hold(path.end_hold)
    return joint


#: Length of the records plotted in document 003's Figs. 8-9 (s): their time axes run 0-8000 ms.
PAPER_RECORD_LENGTH = 8.0
#: Cruise speed (m/s) that makes the default rectangle (perimeter 1 m, four sides with 0.2 s
#: ramps at both ends, 0.5 s holds before and after) last :data:`PAPER_RECORD_LENGTH`:
#: :math:`V = 1.0 / (8 - 0.5 - 0.5 - 4 \cdot 0.2)`.
PAPER_TIMED_SPEED = 2.0 * (0.3 + 0.2) / (PAPER_RECORD_LENGTH - 0.5 - 0.5 - 4 * 0.2)


@dataclass(frozen=True)
class RectangleTask:
    """The rectangle of document 003's simulations, with our choices where the paper is silent.

    Gorez & Galardini give neither the size, the speed nor the plane of the rectangle; what
    they give is the length of the record: the time axes of their Figs. 8-9 run from 0 to
    8000 (ms at Ts = 1 ms), i.e. :data:`PAPER_RECORD_LENGTH` = 8 s.  The defaults are a
    0.3 m (along y) × 0.2 m (along z) rectangle in the vertical plane x = 0.55 m in front of
    the robot, centred at (0.55, 0, −0.2) m in the base frame (shoulder height is z = 0),
    0.2 s constant accelerations / decelerations at the corners, 0.5 s at rest on the first
    corner before the motion and 0.5 s after, and the cruise speed :data:`PAPER_TIMED_SPEED`
    = 1/6.2 ≈ 0.161 m/s that makes the whole run last those 8 s (0.5 + 1.0/V + 4 · 0.2 +
    0.5 = 8; acceleration 0.81 m/s² at the corners).  The earlier default,
    0.25 m/s (1.25 m/s² at the corners, 5.8 s in all), is ``speed=0.25``.

    Attributes
    ----------
    centre : tuple of 3 float
        Centre (m), base frame.
    width, height : float
        Side lengths (m) along the plane's first and second axes.
    plane : str
        One of :data:`RECTANGLE_PLANES`.
    speed : float
        Cruise speed (m/s).
    ramp_time : float
        Constant acceleration / deceleration time at each corner (s).
    start_hold, end_hold : float
        Rest on the first corner before the motion and after it (s).
    path_rate : float
        IK sampling rate of each side (Hz).

    Notes
    -----
    :data:`PAPER_TIMED_SPEED` is computed for the default size, ramps and holds; change any of
    them and the run no longer lasts 8 s unless ``speed`` is changed with them.
    """

    centre: tuple[float, float, float] = (0.55, 0.0, -0.2)
    width: float = 0.3
    height: float = 0.2
    plane: str = "yz"
    speed: float = PAPER_TIMED_SPEED
    ramp_time: float = 0.2
    start_hold: float = 0.5
    end_hold: float = 0.5
    path_rate: float = 200.0

    @property
    def duration(self) -> float:
        """Holds plus the four sides (s): :math:`t_0 + 2(W/V + t_r) + 2(H/V + t_r) + t_1`."""
        return (self.start_hold + 2.0 * (self.width / self.speed + self.ramp_time)
                + 2.0 * (self.height / self.speed + self.ramp_time) + self.end_hold)


def puma_rectangle(task: RectangleTask = RectangleTask()) -> tuple[RectanglePath, JointTrajectory]:
    """The rectangle of ``task`` and the Puma 560 joint trajectory that follows it.

    Tool orientation :data:`RECTANGLE_ORIENTATION`, IK branch :data:`RECTANGLE_CONFIG`.
    Cached per process and per task.

    Returns
    -------
    path : RectanglePath
    joint : JointTrajectory
        On ``[0, path.duration]``.

    Raises
    ------
    ValueError
        Naming the field, if a value of ``task`` is out of range.
    UnreachablePathError
        If the rectangle leaves the workspace or the branch.
    """
    if not isinstance(task, RectangleTask):
        raise ValueError(f"task must be a RectangleTask, got {type(task).__name__}")
    centre = tuple(float(c) for c in as_vector("centre", task.centre, 3))
    return _planned_rectangle(centre, float(task.width), float(task.height), str(task.plane),
                              float(task.speed), float(task.ramp_time), float(task.start_hold),
                              float(task.end_hold), float(task.path_rate))


@functools.lru_cache(maxsize=8)
def _planned_rectangle(centre, width, height, plane, speed, ramp_time, start_hold, end_hold,
                       path_rate):
    path = rectangle_path(centre, width, height, RECTANGLE_ORIENTATION, plane=plane, speed=speed,
                          ramp_time=ramp_time, start_hold=start_hold, end_hold=end_hold,
                          rate=path_rate)
    return path, rectangle_joint_trajectory(path, config=RECTANGLE_CONFIG)
