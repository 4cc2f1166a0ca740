r"""UV-lamp scan paths over a known surface at a fixed distance (document 001, ch. 6).

The lamp, the surfaces and the coverage test are in :mod:`drake_robctl.planners.uv_lamp`.

Scan patterns
-------------
Boustrophedon (raster) passes at the fixed distance, the lamp normal to the surface, its
footprint kept inside the surface ("aligning the base of the pyramid with the planar
surface and scanning over it so that the base never exit the plane"):

* **plane** (:func:`plan_plane_scan`): straight passes along the patch's ``u`` axis, the
  lamp centre inset by the footprint half-side :math:`h = d\tan\alpha` from every edge,
  passes :math:`s \le 2h - \text{margin}` apart, so adjacent footprints overlap by at
  least the margin and the outer ones reach the edges exactly.
* **cylinder** (:func:`plan_cylinder_scan`): circumferential passes (arcs at constant
  height) with the lamp turning about the axis, its foot inset by :math:`\delta_{\max}` in
  angle and by :math:`e(\delta_{\max})` in height (the footprint's widest axial extent) so
  the footprint never leaves the patch.  Along an arc the sweep of the bow tie lights a
  band of axial half-width :math:`b = e(\min(\delta_{\max}, \ell/2))`, with :math:`\ell` the
  angle swept by the foot, for every point of the arc (each point sees the lamp at a
  relative angle :math:`|\delta| \ge \min(\delta_{\max}, \ell/2)`), so passes are
  :math:`s \le 2b - \text{margin}` apart; the outer passes reach the axial edges when
  :math:`b = e(\delta_{\max})`, i.e. when the arc spans at least :math:`4\delta_{\max}`
  (otherwise the plan is rejected).  Passes *along* the axis would not work: the narrow
  waist :math:`e(0)` of the bow tie, inset by :math:`e(\delta_{\max})`, leaves the ends of
  the centre lines dark.

Timing: every segment (pass or step between passes) is a trapezoidal (lspb) profile of its
arc length starting and ending at rest, with the same cruise speed for all segments.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drake_robctl.planners.cartesian import UnreachablePathError, to_joint_trajectory
from drake_robctl.planners.joint_space import lspb_polynomial
from drake_robctl.planners.trajectory import CartesianTrajectory, JointTrajectory
from drake_robctl.planners.uv_lamp import (LAMP_HALF_ANGLE, CylindricalPatch,
                                           PlanarPatch, check_lamp_half_angle,
                                           cylinder_footprint, plane_footprint_side)
from drake_robctl.validation import check_positive

__all__ = [
    "UVScanPlan",
    "plan_plane_scan",
    "plan_cylinder_scan",
    "scan_joint_trajectory",
    "BRANCH_PREFERENCE",
]


# ============================================================================ paths
class _Line:
    def __init__(self, p0, p1, R):
        self.p0 = np.asarray(p0, float)
        self.length = float(np.linalg.norm(np.asarray(p1, float) - self.p0))
        self.u = (np.asarray(p1, float) - self.p0) / self.length
        self.R = R

    def at(self, sigma):
        return self.p0 + sigma * self.u, self.u, np.zeros(3), self.R, np.zeros(3)


class _Arc:
    """Lamp arc about the cylinder axis at height h, foot angle phi_a → phi_b."""

    def __init__(self, patch: CylindricalPatch, distance: float, h: float, phi_a: float, phi_b: float):
        self.patch, self.d, self.h = patch, distance, h
        self.rho = patch.radius + distance
        self.phi_a, self.sign = phi_a, math.copysign(1.0, phi_b - phi_a)
        self.length = self.rho * abs(phi_b - phi_a)
        self.omega = self.sign / self.rho * patch.axis

    def at(self, sigma):
        phi = self.phi_a + self.sign * sigma / self.rho
        radial, tangent = self.patch.radial(phi), self.patch.tangent(phi)
        p = self.patch.point(phi, self.h, self.d)
        return p, self.sign * tangent, -radial / self.rho, self.patch.lamp_rotation(phi), self.omega


class _ScanPath:
    """Segments in sequence, each with an lspb profile of its arc length (exact evaluator)."""

    def __init__(self, segments, speed: float):
        self.segments = segments
        durations = [1.5 * s.length / speed for s in segments]  # cruise speed = speed
        self.breaks = np.concatenate([[0.0], np.cumsum(durations)])
        self.profiles = []
        for seg, t0, t1 in zip(segments, self.breaks[:-1], self.breaks[1:]):
            pp = lspb_polynomial(0.0, seg.length, t0, t1)
            self.profiles.append((pp, pp.derivative(1), pp.derivative(2)))

    def evaluate(self, t: float):
        k = int(np.clip(np.searchsorted(self.breaks, t, side="right") - 1, 0, len(self.segments) - 1))
        pp, dpp, ddpp = self.profiles[k]
        s, sd, sdd = pp.value(t)[0, 0], dpp.value(t)[0, 0], ddpp.value(t)[0, 0]
        p, dp, ddp, R, w = self.segments[k].at(s)
        V = np.concatenate([dp * sd, w * sd])
        A = np.concatenate([ddp * sd * sd + dp * sdd, w * sdd])
        return p, R, V, A

    def sample(self, sample_rate: float) -> CartesianTrajectory:
        times = [np.linspace(t0, t1, max(2, int(math.ceil((t1 - t0) * sample_rate)) + 1))
                 for t0, t1 in zip(self.breaks[:-1], self.breaks[1:])]
        t = np.concatenate([times[0]] + [tk[1:] for tk in times[1:]])
        T = np.tile(np.eye(4), (t.size, 1, 1))
        V = np.empty((t.size, 6))
        A = np.empty((t.size, 6))
        for k, tk in enumerate(t):
            p, R, V[k], A[k] = self.evaluate(float(tk))
            T[k, :3, :3] = R
            T[k, :3, 3] = p
        return CartesianTrajectory(t, T, V, A, evaluator=self)


@dataclass(frozen=True)
class UVScanPlan:
    """A planned UV scan: lamp (flange) trajectory and the pattern that produced it.

    Attributes
    ----------
    surface : PlanarPatch or CylindricalPatch
    distance : float
        Lamp-to-surface distance along the normal (m).
    half_angle : float
        Lamp half aperture (rad).
    trajectory : CartesianTrajectory
        Lamp (= flange) poses, spatial velocities and accelerations, exact evaluator.
    pass_offsets : (m,) ndarray
        Pass positions across the passes: ``w`` offsets (plane) or heights (cylinder) (m).
    pass_spacing : float
        Distance between adjacent passes (m; 0 for one pass).
    max_pass_spacing : float
        Largest spacing without a gap (footprint band minus the margin) (m).
    footprint : float or CylinderFootprint
        Plane: footprint side (m); cylinder: :class:`CylinderFootprint`.
    segment_times : (K + 1,) ndarray
        Start/end times of the segments (passes and steps), s.
    """

    surface: object
    distance: float
    half_angle: float
    trajectory: CartesianTrajectory
    pass_offsets: np.ndarray
    pass_spacing: float
    max_pass_spacing: float
    footprint: object
    segment_times: np.ndarray

    @property
    def num_passes(self) -> int:
        return int(self.pass_offsets.size)

    @property
    def scan_duration(self) -> float:
        """Duration of the whole scan (s)."""
        return float(self.segment_times[-1] - self.segment_times[0])

    def coverage_samples(self, rate: float):
        """Lamp poses (M, 4, 4) and times (M,) at ``rate`` Hz plus every segment end."""
        rate = check_positive("rate", rate)
        t = np.union1d(np.linspace(0.0, self.scan_duration,
                                   max(2, int(math.ceil(self.scan_duration * rate)) + 1)),
                       self.segment_times)
        return self.trajectory.sample(t)[0], t


def _speed_from(duration, speed, length: float) -> float:
    if (duration is None) == (speed is None):
        raise ValueError("give exactly one of duration (s) and speed (m/s)")
    if speed is not None:
        return check_positive("speed", speed)
    return 1.5 * length / check_positive("duration", duration)


def _pass_offsets(span: float, band: float, margin: float, passes, what: str, point_between):
    """Pass offsets over ``[0, span]`` (inset start at 0), spaced <= 2 band - margin."""
    max_spacing = 2.0 * band - margin
    if max_spacing <= 0.0:
        raise ValueError(f"margin = {margin:g} m must be smaller than the footprint width "
                         f"{2.0 * band:.4g} m across the passes")
    needed = 1 if span <= 1e-12 else int(math.ceil(span / max_spacing - 1e-12)) + 1
    if passes is None:
        m = needed
    else:
        if int(passes) != passes or passes < 1:
            raise ValueError(f"passes must be an integer >= 1, got {passes!r}")
        m = int(passes)
    spacing = span / (m - 1) if m > 1 else 0.0
    if m < needed:
        gap_at = point_between(0.5 * spacing if m > 1 else 0.5 * span)
        detail = (f"the pass spacing {spacing:.4g} m exceeds the footprint width across the passes "
                  f"minus the margin, {max_spacing:.4g} m" if m > 1 else
                  f"one pass lights a band {2.0 * band:.4g} m wide, the {what} needs {span + 2.0 * band:.4g} m")
        raise ValueError(
            f"{m} pass(es) leave a gap: {detail}; the first point left dark is near "
            f"[{gap_at[0]:.4f}, {gap_at[1]:.4f}, {gap_at[2]:.4f}] m (between pass 0 and pass 1); "
            f"use at least {needed} passes or a larger distance")
    return np.linspace(0.0, span, m) if m > 1 else np.zeros(1), spacing, max_spacing


def plan_plane_scan(patch: PlanarPatch, distance: float, *, passes: int | None = None,
                    duration: float | None = None, speed: float | None = None,
                    margin: float = 0.005, sample_rate: float = 50.0,
                    half_angle: float = LAMP_HALF_ANGLE) -> UVScanPlan:
    r"""Raster scan of a rectangle with the lamp normal to it at ``distance``.

    The lamp's centre moves over :math:`[-L/2 + h, L/2 - h] \times [-W/2 + h, W/2 - h]`,
    :math:`h = d\tan\alpha`, in passes along :math:`\hat u` alternating in direction, at
    :math:`m` offsets across with spacing :math:`s = (W - 2h)/(m-1) \le 2h - \text{margin}`;
    between passes it steps along :math:`\hat w`.  The lamp orientation is constant,
    :math:`[\hat u, -\hat w, -\hat n]` (its axis :math:`-\hat n`, the pyramid's faces parallel
    to the patch edges), so every footprint is a square of side :math:`2h` inside the patch.

    Parameters
    ----------
    patch : PlanarPatch
    distance : float
        Lamp distance from the plane, d > 0 (m).
    passes : int, optional
        Number of passes; default the fewest without a gap.
    duration, speed : float
        Exactly one: total scan time (s) or cruise speed (m/s) of every segment.
    margin : float
        Minimum overlap of adjacent footprints (m, >= 0).
    sample_rate : float
        Rate of the trajectory samples (Hz); the evaluator is exact in between.
    half_angle : float
        Lamp half aperture (rad).

    Raises
    ------
    ValueError
        The footprint does not fit in the patch (distance too large), the requested passes
        leave a gap (distance too small for them; the message names a dark point), or bad
        arguments.
    """
    if not isinstance(patch, PlanarPatch):
        raise ValueError(f"patch must be a PlanarPatch, got {type(patch).__name__}")
    d = check_positive("distance", distance)
    alpha = check_lamp_half_angle(half_angle)
    margin = check_positive("margin", margin, allow_zero=True)
    sample_rate = check_positive("sample_rate", sample_rate)
    side = plane_footprint_side(d, alpha)
    h = 0.5 * side
    for name, size in (("length", patch.length), ("width", patch.width)):
        if side > size + 1e-12:
            raise ValueError(f"the footprint (square of side 2 d tan α = {side:.4g} m at distance {d:g} m) "
                             f"is larger than the patch {name} {size:.4g} m: it cannot stay inside the "
                             "surface; reduce the distance")
    a0, a1 = -0.5 * patch.length + h, 0.5 * patch.length - h
    b0 = -0.5 * patch.width + h
    offsets, spacing, max_spacing = _pass_offsets(
        patch.width - side, h, margin, passes, "width",
        lambda x: patch.point(a0, b0 + x))
    offsets = b0 + offsets
    R = patch.lamp_rotation()
    lift = d * patch.normal
    waypoints = []
    for j, b in enumerate(offsets):
        ends = (a0, a1) if j % 2 == 0 else (a1, a0)
        waypoints += [patch.point(ends[0], b) + lift, patch.point(ends[1], b) + lift]
    segments = [_Line(p, q, R) for p, q in zip(waypoints[:-1], waypoints[1:])
                if np.linalg.norm(q - p) > 1e-12]
    if not segments:   # the footprint is exactly the patch: one pose
        raise ValueError("the footprint equals the patch: there is nothing to scan (one lamp pose "
                         "covers it); reduce the distance to get a motion")
    v = _speed_from(duration, speed, sum(s.length for s in segments))
    path = _ScanPath(segments, v)
    return UVScanPlan(patch, d, alpha, path.sample(sample_rate), offsets, spacing, max_spacing,
                      side, path.breaks.copy())


def plan_cylinder_scan(patch: CylindricalPatch, distance: float, *, passes: int | None = None,
                       duration: float | None = None, speed: float | None = None,
                       margin: float = 0.005, sample_rate: float = 50.0,
                       half_angle: float = LAMP_HALF_ANGLE) -> UVScanPlan:
    r"""Raster scan of a cylindrical patch: circumferential passes at fixed heights.

    The lamp stays at radius :math:`R + d`, pointing at the axis (:math:`z_6 = -\hat r`,
    :math:`x_6 = \hat t`, :math:`y_6 = -\hat a`); its foot sweeps
    :math:`\varphi \in [\varphi_0 + \delta_{\max}, \varphi_1 - \delta_{\max}]` along arcs at
    heights :math:`h_j \in [e(\delta_{\max}), H - e(\delta_{\max})]`, alternating in
    direction, spaced :math:`s \le 2b - \text{margin}` with the band half-width
    :math:`b = e(\min(\delta_{\max}, \ell/2))`, :math:`\ell` the swept angle (module
    docstring); between passes it steps along the axis.

    Parameters
    ----------
    patch : CylindricalPatch
    distance, passes, duration, speed, margin, sample_rate, half_angle
        As :func:`plan_plane_scan`.

    Raises
    ------
    ValueError
        The footprint does not fit in the patch, the arc is shorter than
        :math:`4\delta_{\max}` (the outer passes could not light the axial edges with the
        footprint inside), the requested passes leave a gap, or bad arguments.
    """
    if not isinstance(patch, CylindricalPatch):
        raise ValueError(f"patch must be a CylindricalPatch, got {type(patch).__name__}")
    d = check_positive("distance", distance)
    alpha = check_lamp_half_angle(half_angle)
    margin = check_positive("margin", margin, allow_zero=True)
    sample_rate = check_positive("sample_rate", sample_rate)
    fp = cylinder_footprint(patch.radius, d, alpha)
    dmax, e_edge = fp.angular_half_extent, fp.axial_half_extent_edge
    sweep = patch.arc - 2.0 * dmax
    if sweep < 2.0 * dmax - 1e-12:
        corner = patch.point(patch.angle_start + 0.5 * patch.arc, 0.0)
        raise ValueError(
            f"the arc {math.degrees(patch.arc):.4g}° is shorter than 4 δ_max = "
            f"{math.degrees(4 * dmax):.4g}° (footprint half-angle δ_max = {math.degrees(dmax):.4g}° at "
            f"distance {d:g} m): with the footprint inside the patch the passes nearest the axial "
            f"edges cannot light them, the first point left dark is near [{corner[0]:.4f}, "
            f"{corner[1]:.4f}, {corner[2]:.4f}] m; reduce the distance")
    if 2.0 * e_edge > patch.height + 1e-12:
        raise ValueError(f"the footprint (axial extent {2 * e_edge:.4g} m at distance {d:g} m) is "
                         f"taller than the patch height {patch.height:.4g} m; reduce the distance")
    band = float(fp.axial_half_extent(min(dmax, 0.5 * sweep)))
    phi_s, phi_e = patch.angle_start + dmax, patch.angle_end - dmax
    offsets, spacing, max_spacing = _pass_offsets(
        patch.height - 2.0 * e_edge, band, margin, passes, "height",
        lambda x: patch.point(0.5 * (phi_s + phi_e), e_edge + x))
    heights = e_edge + offsets
    segments = []
    for j, h in enumerate(heights):
        a, b = (phi_s, phi_e) if j % 2 == 0 else (phi_e, phi_s)
        if j > 0:
            R = patch.lamp_rotation(a)
            segments.append(_Line(patch.point(a, heights[j - 1], d), patch.point(a, h, d), R))
        segments.append(_Arc(patch, d, h, a, b))
    v = _speed_from(duration, speed, sum(s.length for s in segments))
    path = _ScanPath(segments, v)
    return UVScanPlan(patch, d, alpha, path.sample(sample_rate), heights, spacing, max_spacing,
                      fp, path.breaks.copy())


# ============================================================================ joint space, errors
#: Branch order tried by :func:`scan_joint_trajectory` with ``config="auto"``.
BRANCH_PREFERENCE: tuple[str, ...] = ("run", "ruf", "rdn", "rdf", "lun", "luf", "ldn", "ldf")


def scan_joint_trajectory(plan: UVScanPlan, *, q_start=None, config: str = "auto",
                          respect_limits: bool = True) -> JointTrajectory:
    """The plan in joint space on one analytic-IK branch (lamp frame = flange frame).

    :func:`~drake_robctl.planners.to_joint_trajectory` with exact Jacobian rates, on the
    branch of ``q_start``, or ``config``; ``config="auto"`` tries the branches of
    :data:`BRANCH_PREFERENCE` in turn and keeps the first one that follows the whole scan
    inside the joint limits.

    Raises
    ------
    UnreachablePathError
        (a ``ValueError``) at the first lamp pose that is unreachable, off the branch,
        outside the joint limits, a branch jump or too close to a singularity; the message
        names the surface, the sample index, time, lamp position and the manipulability.
        With ``"auto"``, the error of the branch that got furthest along the scan, after
        saying that every branch failed.
    """
    if not isinstance(plan, UVScanPlan):
        raise ValueError(f"plan must be a UVScanPlan, got {type(plan).__name__}")
    if q_start is not None:
        branches = (None,)
    elif config == "auto":
        branches = BRANCH_PREFERENCE
    else:
        branches = (config,)
    failures = []
    for branch in branches:
        try:
            return to_joint_trajectory(plan.trajectory, q_start=q_start, config=branch,
                                       respect_limits=respect_limits, velocity="jacobian")
        except UnreachablePathError as err:
            failures.append((branch, err))
    branch, err = max(failures, key=lambda f: f[1].index)
    which = (f"on any IK branch (tried {', '.join(branches)}); furthest on {branch!r}: "
             if len(branches) > 1 else "")
    raise UnreachablePathError(
        f"UV scan of the {plan.surface.kind} patch cannot be executed {which}lamp {err}",
        index=err.index, time=err.time, position=err.position,
        manipulability=err.manipulability, reason=err.reason) from err
