r"""UV-lamp scanning of a known surface at a fixed distance (document 001, ch. 6).

"The robot is equipped at the wrist interface with an UV lamp able to spread light over a
pyramid with aperture of 30 degrees pointing out of the wrist center along the 6-th joint
z-axis. [...] design a robot trajectory able to scan a planar or (a portion of) cylindrical
surface [...] maintaining a fixed distance and orientation of the UV lamp and the surface,
ensuring that the whole surface is covered by the UV light."

The lamp
--------
The Puma's wrist centre is the flange origin (:math:`d_6 = 0`), so the **lamp frame is the
flange frame** (DH frame 6): apex at its origin, axis :math:`z_6`.  Its light is a square
pyramid of full aperture 30° whose faces are aligned with :math:`x_6, y_6`: a point with
lamp-frame coordinates :math:`(x, y, z)` is inside it iff

.. math::

    z > 0, \qquad |x| \le z\tan\alpha, \qquad |y| \le z\tan\alpha, \qquad
    \alpha = 15^\circ = \text{half aperture}.

A surface point is **lit** at a lamp pose if it is inside the pyramid and the surface faces
the lamp there (:math:`n \cdot (p_{lamp} - p) > 0`, :math:`n` the outward normal); it is
**covered** by a motion if it is lit at any sample of it (:func:`coverage`).  Lamp poses
are flange poses, so a scan plan converts to joint space directly with
:func:`~drake_robctl.planners.to_joint_trajectory` (:func:`scan_joint_trajectory`).

Footprints
----------
*Plane* at distance :math:`d`, lamp normal to it: the square of side
:math:`2d\tan\alpha` (:func:`plane_footprint_side`).

*Cylinder* of radius :math:`R`, lamp outside at distance :math:`d` from the surface,
axis through the cylinder axis, :math:`x_6` tangential, :math:`y_6` along the axis: a
surface point at angle :math:`\delta` from the lamp's foot and axial offset :math:`\eta`
has lamp coordinates :math:`(R\sin\delta,\ \eta,\ R + d - R\cos\delta)`, so the footprint
(the pyramid intersected with the cylinder, :func:`cylinder_footprint`) is

.. math::

    |R\sin\delta| \le \tan\alpha\,(R + d - R\cos\delta), \qquad
    |\eta| \le e(\delta) = \tan\alpha\,(R + d - R\cos\delta), \qquad
    \cos\delta > \frac{R}{R + d}\ \text{(facing)},

i.e. :math:`|\delta| \le \delta_{\max} = \min\big(\arcsin\frac{\tan\alpha\,(R+d)}{R\sqrt{1+\tan^2\alpha}} - \alpha,\ \arccos\frac{R}{R+d}\big)`
and an axial half-width growing from :math:`e(0) = d\tan\alpha` at the centre line to
:math:`e(\delta_{\max})` at the angular edges (a "bow tie", wider than the plane's square
at its sides).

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
from dataclasses import dataclass, field

import numpy as np

from drake_robctl.planners.cartesian import UnreachablePathError, to_joint_trajectory
from drake_robctl.planners.joint_space import lspb_polynomial
from drake_robctl.planners.trajectory import CartesianTrajectory, JointTrajectory
from drake_robctl.validation import as_vector, check_positive

__all__ = [
    "LAMP_HALF_ANGLE",
    "PlanarPatch",
    "CylindricalPatch",
    "SurfaceGrid",
    "Coverage",
    "CylinderFootprint",
    "UVScanPlan",
    "lamp_pyramid_contains",
    "lit_points",
    "coverage",
    "plane_footprint_side",
    "cylinder_footprint",
    "plan_plane_scan",
    "plan_cylinder_scan",
    "scan_joint_trajectory",
    "BRANCH_PREFERENCE",
    "lamp_surface_errors",
]

#: Half aperture of the UV lamp's square pyramid (rad): 15°, i.e. a 30° full aperture.
LAMP_HALF_ANGLE = math.radians(15.0)

#: Relative tolerance of the pyramid test, so that points exactly on a face in exact
#: arithmetic (e.g. the patch edge reached by a footprint edge) are not lost to round-off.
_FACE_TOL = 1e-9


def _unit(name: str, v) -> np.ndarray:
    v = as_vector(name, v, 3)
    n = float(np.linalg.norm(v))
    if n < 1e-12:
        raise ValueError(f"{name} must be a nonzero vector")
    return v / n


def _perpendicular_unit(name: str, v, axis: np.ndarray, axis_name: str) -> np.ndarray:
    """``v`` with its component along the unit ``axis`` removed, normalised."""
    v = as_vector(name, v, 3)
    v = v - axis * (axis @ v)
    if np.linalg.norm(v) < 1e-9:
        raise ValueError(f"{name} must not be parallel to the {axis_name}")
    return v / np.linalg.norm(v)


def _check_half_angle(half_angle) -> float:
    a = float(half_angle)
    if not (0.0 < a < 0.5 * math.pi):
        raise ValueError(f"half_angle must be in (0, π/2) rad, got {half_angle!r}")
    return a


# ============================================================================ surfaces
@dataclass(frozen=True)
class SurfaceGrid:
    """Sample points of a surface patch for coverage, on a regular grid of cell centres.

    Attributes
    ----------
    points, normals : (N, 3) ndarray
        Positions (m) and outward unit normals; ``N = n_u · n_v``, row-major over
        ``(v, u)`` so that ``reshape(shape)`` gives an image with ``v`` along the rows.
    shape : (int, int)
        ``(n_v, n_u)``.
    u, v : ndarray
        Grid coordinates along the two patch directions (m): the plane's ``u``/``w``
        offsets from its centre, or the cylinder's arc length and height.
    labels : (str, str)
        Names and units of ``u`` and ``v`` for plots.
    """

    points: np.ndarray
    normals: np.ndarray
    shape: tuple
    u: np.ndarray
    v: np.ndarray
    labels: tuple

    @property
    def num_points(self) -> int:
        return int(self.points.shape[0])


def _check_grid(n_u, n_v) -> tuple[int, int]:
    for name, value in (("n_u", n_u), ("n_v", n_v)):
        if int(value) != value or value < 2:
            raise ValueError(f"{name} must be an integer >= 2, got {value!r}")
    return int(n_u), int(n_v)


def _cell_centres(lo: float, hi: float, n: int) -> np.ndarray:
    step = (hi - lo) / n
    return lo + step * (np.arange(n) + 0.5)


@dataclass(frozen=True)
class PlanarPatch:
    r"""A rectangle in space: centre, outward normal, pass direction and size.

    Points :math:`p(a, b) = c + a\,\hat u + b\,\hat w`, :math:`|a| \le L/2`,
    :math:`|b| \le W/2`, with :math:`\hat w = \hat n \times \hat u`; the lit side is the
    one :math:`\hat n` points to.

    Parameters
    ----------
    centre : (3,) array_like
        Centre (m).
    normal : (3,) array_like
        Outward normal (normalised here); the lamp stays on this side.
    u_axis : (3,) array_like
        Direction of the length (and of the scan passes); its component along the normal
        is removed.
    length, width : float
        Side lengths along ``u`` and ``w`` (m, > 0).
    """

    centre: np.ndarray
    normal: np.ndarray
    u_axis: np.ndarray
    length: float
    width: float
    w_axis: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        c = as_vector("centre", self.centre, 3)
        n = _unit("normal", self.normal)
        u = _perpendicular_unit("u_axis", self.u_axis, n, "normal")
        object.__setattr__(self, "centre", c)
        object.__setattr__(self, "normal", n)
        object.__setattr__(self, "u_axis", u)
        object.__setattr__(self, "w_axis", np.cross(n, u))
        object.__setattr__(self, "length", check_positive("length", self.length))
        object.__setattr__(self, "width", check_positive("width", self.width))

    kind = "plane"

    @property
    def area(self) -> float:
        return self.length * self.width

    def point(self, a, b) -> np.ndarray:
        """Surface point(s) at offsets ``a`` along u and ``b`` along w (m)."""
        a, b = np.asarray(a, float), np.asarray(b, float)
        return self.centre + a[..., None] * self.u_axis + b[..., None] * self.w_axis

    def grid(self, n_u: int, n_v: int) -> SurfaceGrid:
        """``n_u × n_v`` cell-centre points (``n_u`` along the length)."""
        n_u, n_v = _check_grid(n_u, n_v)
        a = _cell_centres(-0.5 * self.length, 0.5 * self.length, n_u)
        b = _cell_centres(-0.5 * self.width, 0.5 * self.width, n_v)
        B, A = np.meshgrid(b, a, indexing="ij")
        pts = self.point(A.ravel(), B.ravel())
        return SurfaceGrid(pts, np.tile(self.normal, (pts.shape[0], 1)), (n_v, n_u), a, b,
                           ("u (m)", "w (m)"))

    def distance(self, p) -> np.ndarray:
        """Signed distance of point(s) ``p`` from the plane along the normal (m)."""
        return (np.asarray(p, float) - self.centre) @ self.normal

    def normal_at(self, p) -> np.ndarray:
        """Outward normal at the foot of point(s) ``p`` (the constant normal)."""
        p = np.asarray(p, float)
        return np.broadcast_to(self.normal, p.shape).copy()

    def lamp_rotation(self) -> np.ndarray:
        """Lamp orientation normal to the plane: columns :math:`[\\hat u, -\\hat w, -\\hat n]`."""
        return np.column_stack([self.u_axis, -self.w_axis, -self.normal])


@dataclass(frozen=True)
class CylindricalPatch:
    r"""A patch of the outer surface of a circular cylinder.

    Points :math:`p(\varphi, h) = c + h\,\hat a + R\,\hat r(\varphi)`,
    :math:`\hat r(\varphi) = \cos\varphi\,\hat e_1 + \sin\varphi\,\hat e_2`,
    :math:`\hat e_2 = \hat a \times \hat e_1`, for :math:`\varphi \in [\varphi_0, \varphi_1]`,
    :math:`h \in [0, H]`; the outward normal is :math:`\hat r(\varphi)` (the convex side is
    scanned, the lamp outside the cylinder).

    Parameters
    ----------
    axis_point : (3,) array_like
        Point of the axis at height 0 (m).
    axis : (3,) array_like
        Axis direction :math:`\hat a` (normalised here).
    reference : (3,) array_like
        Direction of :math:`\varphi = 0` (its component along the axis is removed).
    radius : float
        R > 0 (m).
    angle_start, angle_end : float
        :math:`\varphi_0 < \varphi_1` (rad), span at most 2π.
    height : float
        H > 0 (m).
    """

    axis_point: np.ndarray
    axis: np.ndarray
    reference: np.ndarray
    radius: float
    angle_start: float
    angle_end: float
    height: float
    e2: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        c = as_vector("axis_point", self.axis_point, 3)
        a = _unit("axis", self.axis)
        e1 = _perpendicular_unit("reference", self.reference, a, "axis")
        object.__setattr__(self, "axis_point", c)
        object.__setattr__(self, "axis", a)
        object.__setattr__(self, "reference", e1)
        object.__setattr__(self, "e2", np.cross(a, e1))
        object.__setattr__(self, "radius", check_positive("radius", self.radius))
        object.__setattr__(self, "height", check_positive("height", self.height))
        p0, p1 = float(self.angle_start), float(self.angle_end)
        if not (np.isfinite(p0) and np.isfinite(p1) and p0 < p1 <= p0 + 2.0 * math.pi):
            raise ValueError(f"angle_start < angle_end <= angle_start + 2π required, got "
                             f"{self.angle_start!r}, {self.angle_end!r}")
        object.__setattr__(self, "angle_start", p0)
        object.__setattr__(self, "angle_end", p1)

    kind = "cylinder"

    @property
    def arc(self) -> float:
        """Angular span :math:`\\varphi_1 - \\varphi_0` (rad)."""
        return self.angle_end - self.angle_start

    @property
    def area(self) -> float:
        return self.radius * self.arc * self.height

    def radial(self, phi) -> np.ndarray:
        """:math:`\\hat r(\\varphi)`, shape (..., 3)."""
        phi = np.asarray(phi, float)[..., None]
        return np.cos(phi) * self.reference + np.sin(phi) * self.e2

    def tangent(self, phi) -> np.ndarray:
        """:math:`\\hat t = \\hat a \\times \\hat r = d\\hat r/d\\varphi`, shape (..., 3)."""
        phi = np.asarray(phi, float)[..., None]
        return -np.sin(phi) * self.reference + np.cos(phi) * self.e2

    def point(self, phi, h, offset: float = 0.0) -> np.ndarray:
        """Point(s) at angle ``phi``, height ``h`` and ``offset`` outside the surface (m)."""
        h = np.asarray(h, float)[..., None]
        return self.axis_point + h * self.axis + (self.radius + offset) * self.radial(phi)

    def grid(self, n_u: int, n_v: int) -> SurfaceGrid:
        """``n_u`` cell centres along the arc times ``n_v`` along the height."""
        n_u, n_v = _check_grid(n_u, n_v)
        phi = _cell_centres(self.angle_start, self.angle_end, n_u)
        h = _cell_centres(0.0, self.height, n_v)
        H, P = np.meshgrid(h, phi, indexing="ij")
        return SurfaceGrid(self.point(P.ravel(), H.ravel()), self.radial(P.ravel()), (n_v, n_u),
                           self.radius * (phi - self.angle_start), h, ("arc length (m)", "height (m)"))

    def _radial_part(self, p) -> np.ndarray:
        d = np.asarray(p, float) - self.axis_point
        return d - (d @ self.axis)[..., None] * self.axis

    def distance(self, p) -> np.ndarray:
        """Distance of point(s) ``p`` from the cylindrical surface, along its normal (m)."""
        return np.linalg.norm(self._radial_part(p), axis=-1) - self.radius

    def normal_at(self, p) -> np.ndarray:
        """Outward normal at the foot of point(s) ``p`` on the cylinder."""
        r = self._radial_part(p)
        return r / np.linalg.norm(r, axis=-1, keepdims=True)

    def lamp_rotation(self, phi) -> np.ndarray:
        """Lamp orientation at angle ``phi``: columns :math:`[\\hat t, -\\hat a, -\\hat r]`."""
        return np.column_stack([self.tangent(phi), -self.axis, -self.radial(phi)])


# ============================================================================ lighting, coverage
def lamp_pyramid_contains(points_lamp, half_angle: float = LAMP_HALF_ANGLE) -> np.ndarray:
    r"""Whether lamp-frame points lie in the square pyramid :math:`z > 0,\ |x|, |y| \le z\tan\alpha`."""
    r = np.asarray(points_lamp, float)
    limit = math.tan(_check_half_angle(half_angle)) * r[..., 2] * (1.0 + _FACE_TOL)
    return (r[..., 2] > 0.0) & (np.abs(r[..., 0]) <= limit) & (np.abs(r[..., 1]) <= limit)


def lit_points(points, normals, T_lamp, half_angle: float = LAMP_HALF_ANGLE) -> np.ndarray:
    r"""Surface points lit by the lamp at pose ``T_lamp`` (4, 4): inside the pyramid and facing it.

    .. math::

        r = R_L^\mathsf{T}(p - p_L), \qquad
        \text{lit} \iff r_z > 0,\ |r_x| \le r_z\tan\alpha,\ |r_y| \le r_z\tan\alpha,\
        n\cdot(p_L - p) > 0 .

    Returns
    -------
    (N,) bool ndarray
    """
    T = np.asarray(T_lamp, float)
    d = np.asarray(points, float) - T[:3, 3]
    inside = lamp_pyramid_contains(d @ T[:3, :3], half_angle)
    return inside & (np.einsum("ij,ij->i", np.asarray(normals, float), d) < 0.0)


@dataclass(frozen=True)
class Coverage:
    """Result of :func:`coverage` on a :class:`SurfaceGrid`.

    Attributes
    ----------
    count : (N,) int ndarray
        Number of samples at which each point was lit.
    first_lit : (N,) ndarray
        Time of the first sample that lit each point (``inf`` if never).
    fraction : float
        Fraction of points lit at least once.
    """

    count: np.ndarray
    first_lit: np.ndarray
    fraction: float

    @property
    def covered(self) -> np.ndarray:
        return self.count > 0


def coverage(lamp_poses, times, grid: SurfaceGrid, half_angle: float = LAMP_HALF_ANGLE) -> Coverage:
    """Coverage of a surface grid by a lamp motion sampled at ``times``.

    A point is covered if it is lit (:func:`lit_points`) at any sample.  The continuous
    motion is approximated by its samples: sample it so finely that the lamp moves a small
    fraction of its footprint between samples (the experiments use 100 Hz, under 1 mm at
    their speeds, and include the segment end poses, where the footprints reach the edges).

    Parameters
    ----------
    lamp_poses : (M, 4, 4) array_like
        Lamp (flange) poses in the base frame.
    times : (M,) array_like
        Their times (s), for ``first_lit``.
    grid : SurfaceGrid
    """
    poses = np.asarray(lamp_poses, float)
    times = np.asarray(times, float)
    if poses.ndim != 3 or poses.shape[1:] != (4, 4):
        raise ValueError(f"lamp_poses must have shape (M, 4, 4), got {poses.shape}")
    if times.shape != (poses.shape[0],):
        raise ValueError(f"times must have shape ({poses.shape[0]},), got {times.shape}")
    N = grid.num_points
    count = np.zeros(N, dtype=np.int64)
    first = np.full(N, np.inf)
    for T, t in zip(poses, times):
        lit = lit_points(grid.points, grid.normals, T, half_angle)
        count += lit
        new = lit & np.isinf(first)
        first[new] = t
    return Coverage(count, first, float(np.count_nonzero(count) / N))


def plane_footprint_side(distance: float, half_angle: float = LAMP_HALF_ANGLE) -> float:
    """Side :math:`2d\\tan\\alpha` of the square lit on a plane at ``distance``, lamp normal to it (m)."""
    return 2.0 * check_positive("distance", distance) * math.tan(_check_half_angle(half_angle))


@dataclass(frozen=True)
class CylinderFootprint:
    r"""The lamp's footprint on a cylinder (see the module docstring).

    Attributes
    ----------
    radius, distance, half_angle : float
    angular_half_extent : float
        :math:`\delta_{\max}` (rad).
    axial_half_extent_centre : float
        :math:`e(0) = d\tan\alpha` (m).
    axial_half_extent_edge : float
        :math:`e(\delta_{\max})` (m), the widest axial half-extent.
    """

    radius: float
    distance: float
    half_angle: float
    angular_half_extent: float
    axial_half_extent_centre: float
    axial_half_extent_edge: float

    def axial_half_extent(self, delta) -> np.ndarray:
        """:math:`e(\\delta) = \\tan\\alpha\\,(R + d - R\\cos\\delta)` (m)."""
        R, d = self.radius, self.distance
        return math.tan(self.half_angle) * (R + d - R * np.cos(np.asarray(delta, float)))

    @property
    def arc_half_extent(self) -> float:
        """:math:`R\\,\\delta_{\\max}` (m, along the surface)."""
        return self.radius * self.angular_half_extent


def cylinder_footprint(radius: float, distance: float,
                       half_angle: float = LAMP_HALF_ANGLE) -> CylinderFootprint:
    r"""Footprint of the lamp on the outside of a cylinder, lamp at ``distance`` pointing at the axis.

    .. math::

        \delta_{\max} = \min\Big(\arcsin\frac{\tan\alpha\,(R + d)}{R\sqrt{1 + \tan^2\alpha}} - \alpha,\
        \arccos\frac{R}{R + d}\Big)

    solves :math:`R\sin\delta = \tan\alpha\,(R + d - R\cos\delta)` (the pyramid face meets the
    surface; :math:`R\sin\delta + R\tan\alpha\cos\delta = R\sqrt{1+\tan^2\alpha}\sin(\delta+\alpha)`);
    the arccos is the tangent line from the lamp (beyond it the surface faces away).
    """
    R = check_positive("radius", radius)
    d = check_positive("distance", distance)
    a = _check_half_angle(half_angle)
    t = math.tan(a)
    arg = t * (R + d) / (R * math.sqrt(1.0 + t * t))
    delta_face = math.acos(R / (R + d))
    delta = delta_face if arg >= 1.0 else min(math.asin(arg) - a, delta_face)
    return CylinderFootprint(R, d, a, delta, t * d, t * (R + d - R * math.cos(delta)))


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
    alpha = _check_half_angle(half_angle)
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
    alpha = _check_half_angle(half_angle)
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


def lamp_surface_errors(surface, lamp_poses, distance: float):
    """Distance error (m) and normal error (rad) of lamp poses with respect to the surface.

    The distance error is the lamp origin's distance from the surface along the normal minus
    ``distance``; the normal error is the angle between the lamp axis :math:`z_6` and the
    inward normal :math:`-n` at the foot of the lamp origin.

    Returns
    -------
    distance_error, normal_error : (M,) ndarrays
    """
    T = np.asarray(lamp_poses, float)
    p = T[:, :3, 3]
    n = surface.normal_at(p)
    z = T[:, :3, 2]
    cos = np.clip(-np.einsum("ij,ij->i", z, n), -1.0, 1.0)
    # arccos loses accuracy near 0; use atan2(|z × n|, -z·n)
    sin = np.linalg.norm(np.cross(z, n), axis=1)
    return surface.distance(p) - distance, np.arctan2(sin, cos)
