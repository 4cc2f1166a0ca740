r"""The UV lamp of document 001, ch. 6, and the surfaces it scans: patches, lit points, coverage.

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
:func:`~drake_robctl.planners.to_joint_trajectory` (:func:`~drake_robctl.planners.uv_scan.scan_joint_trajectory`).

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
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from drake_robctl.validation import as_vector, check_positive

__all__ = [
    "LAMP_HALF_ANGLE",
    "PlanarPatch",
    "CylindricalPatch",
    "SurfaceGrid",
    "Coverage",
    "CylinderFootprint",
    "lamp_pyramid_contains",
    "lit_points",
    "coverage",
    "plane_footprint_side",
    "cylinder_footprint",
    "lamp_surface_errors",
    "check_lamp_half_angle",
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


def check_lamp_half_angle(half_angle) -> float:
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
    limit = math.tan(check_lamp_half_angle(half_angle)) * r[..., 2] * (1.0 + _FACE_TOL)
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
    return 2.0 * check_positive("distance", distance) * math.tan(check_lamp_half_angle(half_angle))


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
    a = check_lamp_half_angle(half_angle)
    t = math.tan(a)
    arg = t * (R + d) / (R * math.sqrt(1.0 + t * t))
    delta_face = math.acos(R / (R + d))
    delta = delta_face if arg >= 1.0 else min(math.asin(arg) - a, delta_face)
    return CylinderFootprint(R, d, a, delta, t * d, t * (R + d - R * math.cos(delta)))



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
