"""Kinematics of the NASA Goddard Stewart Platform-based Manipulator (SPBM), document 002 §3.

Frames and conventions (paper, Fig. 3):

* Frame {B} sits at the centroid of the base platform, frame {P} at the centroid of the
  payload platform.  The base is mounted overhead and the payload platform hangs below it;
  :math:`z_B` points from the base towards the payload, so gravity acts along :math:`+z_B`
  and "moving up" *decreases* z (the paper's vertical path goes from 19.7 in to 14.5 in).
* A pose is the 6-vector of eq. (19), :math:`a = (x, y, z, \\alpha, \\beta, \\gamma)`: the
  position of P in {B} and the paper's roll-pitch-yaw angles, with the orientation matrix
  of eq. (17)

  .. math::

      {}^B R_P = R_z(\\alpha)\\, R_y(\\beta)\\, R_x(\\gamma),

  i.e. first a rotation :math:`\\gamma` ("yaw" in the paper) about :math:`x_B`, then
  :math:`\\beta` ("pitch") about :math:`y_B`, then :math:`\\alpha` ("roll") about
  :math:`z_B`, all about the fixed base axes.  The paper's names are kept although they
  differ from the aerospace habit (there, roll is about x).
* Attachment points, eqs. (1)-(4): base angles :math:`\\Lambda_i = 60 i^\\circ -
  \\theta_B/2` (i odd), :math:`\\Lambda_i = \\Lambda_{i-1} + \\theta_B` (i even); payload
  angles :math:`\\lambda_i` likewise with :math:`\\theta_P`;
  :math:`{}^B b_i = r_B(\\cos\\Lambda_i, \\sin\\Lambda_i, 0)`,
  :math:`{}^P p_i = r_P(\\cos\\lambda_i, \\sin\\lambda_i, 0)`.  Leg i joins :math:`B_i` to
  :math:`P_i`.

All quantities are SI (m, rad) inside; :data:`INCH` and the ``*_in`` helpers convert.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.linalg.lapack import dgesv as _gesv

from drake_robctl.validation import as_vector, check_positive

__all__ = [
    "INCH",
    "StewartGeometry",
    "SPBM_GEOMETRY",
    "FKResult",
    "rotation_matrix",
    "angular_velocity",
    "angular_acceleration",
    "leg_vectors",
    "inverse_kinematics",
    "leg_rates",
    "leg_accelerations",
    "fk_residual_and_jacobian",
    "forward_kinematics",
    "modified_jacobian_inverse",
    "modified_jacobian",
    "generalized_force_from_wrench",
    "leg_forces_for_generalized_force",
    "pose_in_inches",
    "pose_from_inches",
]

INCH = 0.0254
"""One inch in metres."""


def pose_in_inches(pose) -> np.ndarray:
    """Return a pose (or an ``(N, 6)`` array of poses) with x, y, z in inches, angles in degrees."""
    p = np.array(pose, dtype=float)
    p[..., :3] /= INCH
    p[..., 3:] = np.rad2deg(p[..., 3:])
    return p


def pose_from_inches(pose_in) -> np.ndarray:
    """Inverse of :func:`pose_in_inches`: (in, in, in, deg, deg, deg) to SI (m, rad)."""
    p = np.array(pose_in, dtype=float)
    p[..., :3] *= INCH
    p[..., 3:] = np.deg2rad(p[..., 3:])
    return p


@dataclass(frozen=True)
class StewartGeometry:
    """Attachment-point geometry of a 6-6 Stewart platform, eqs. (1)-(4) of document 002.

    Parameters
    ----------
    payload_radius : float
        :math:`r_P`, radius of the circle through the payload attachment points [m].
        Default 10.441 in.
    base_radius : float
        :math:`r_B`, radius of the circle through the base attachment points [m].
        Default 13.838 in.
    payload_angle : float
        :math:`\\theta_P`, angle between :math:`P_1` and :math:`P_2` [rad], in (0, 2π/3).
        Default 99.2°.
    base_angle : float
        :math:`\\theta_B`, angle between :math:`B_1` and :math:`B_2` [rad], in (0, 2π/3).
        Default 16°.

    Raises
    ------
    ValueError
        If a radius is not positive or an angle is outside (0, 120°) (at 0 or 120° two
        attachment points coincide).
    """

    payload_radius: float = 10.441 * INCH
    base_radius: float = 13.838 * INCH
    payload_angle: float = np.deg2rad(99.2)
    base_angle: float = np.deg2rad(16.0)

    def __post_init__(self):
        for name in ("payload_radius", "base_radius"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        for name in ("payload_angle", "base_angle"):
            v = float(getattr(self, name))
            if not (0.0 < v < 2.0 * np.pi / 3.0):
                raise ValueError(f"{name} must be in (0, 2*pi/3) rad (0 to 120 deg, exclusive), "
                                 f"got {v!r}")
            object.__setattr__(self, name, v)

    @classmethod
    def from_inches(cls, payload_radius_in: float = 10.441, base_radius_in: float = 13.838,
                    payload_angle_deg: float = 99.2, base_angle_deg: float = 16.0
                    ) -> "StewartGeometry":
        """Build a geometry from the paper's units (inches, degrees)."""
        return cls(payload_radius=check_positive("payload_radius_in", payload_radius_in) * INCH,
                   base_radius=check_positive("base_radius_in", base_radius_in) * INCH,
                   payload_angle=np.deg2rad(payload_angle_deg),
                   base_angle=np.deg2rad(base_angle_deg))

    @property
    def payload_radius_in(self) -> float:
        """:math:`r_P` in inches."""
        return self.payload_radius / INCH

    @property
    def base_radius_in(self) -> float:
        """:math:`r_B` in inches."""
        return self.base_radius / INCH

    @staticmethod
    def _angles(theta: float) -> np.ndarray:
        # eq. (1) for i = 1, 3, 5 and eq. (2) for i = 2, 4, 6.
        out = np.empty(6)
        for i in range(1, 7, 2):
            out[i - 1] = np.deg2rad(60.0 * i) - 0.5 * theta
            out[i] = out[i - 1] + theta
        return out

    @cached_property
    def base_angles(self) -> np.ndarray:
        """:math:`\\Lambda_i`, i = 1..6 [rad], eqs. (1)-(2)."""
        a = self._angles(self.base_angle)
        a.setflags(write=False)
        return a

    @cached_property
    def payload_angles(self) -> np.ndarray:
        """:math:`\\lambda_i`, i = 1..6 [rad], eqs. (1)-(2)."""
        a = self._angles(self.payload_angle)
        a.setflags(write=False)
        return a

    @cached_property
    def base_points(self) -> np.ndarray:
        """``(6, 3)`` rows :math:`{}^B b_i` [m], eq. (4)."""
        L = self.base_angles
        b = self.base_radius * np.column_stack([np.cos(L), np.sin(L), np.zeros(6)])
        b.setflags(write=False)
        return b

    @cached_property
    def _fk_arrays(self):
        return (np.ascontiguousarray(self.payload_points[:, :2]),
                np.ascontiguousarray(self.base_points))

    @cached_property
    def _fk_features(self):
        # (10, 6): per leg the monomials (1, px, py, bx, by, px bx, px by, py bx, py by,
        # px²+py²+bx²+by²) of the attachment-point coordinates, in which q_i, the rows of
        # the Newton Jacobian and |q_i|² are linear (see _fk_eval); stored transposed so that
        # C^T @ F^T is (7, 6) with the Jacobian's transpose as its first six rows.
        P, B = self.payload_points, self.base_points
        px, py, bx, by = P[:, 0], P[:, 1], B[:, 0], B[:, 1]
        F = np.vstack([np.ones(6), px, py, bx, by, px * bx, px * by, py * bx, py * by,
                       px * px + py * py + bx * bx + by * by])
        F.setflags(write=False)
        return F

    @cached_property
    def payload_points(self) -> np.ndarray:
        """``(6, 3)`` rows :math:`{}^P p_i` [m], eq. (3)."""
        lam = self.payload_angles
        p = self.payload_radius * np.column_stack([np.cos(lam), np.sin(lam), np.zeros(6)])
        p.setflags(write=False)
        return p


SPBM_GEOMETRY = StewartGeometry()
"""The SPBM of document 002: rP = 10.441 in, rB = 13.838 in, θP = 99.2°, θB = 16°."""


def _pose_array(pose, name: str = "pose") -> np.ndarray:
    a = np.asarray(pose, dtype=float)
    if a.shape[-1:] != (6,) or a.ndim > 2:
        raise ValueError(f"{name} must have shape (6,) or (N, 6), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite")
    return a


def rotation_matrix(angles) -> np.ndarray:
    """Orientation matrix :math:`{}^B R_P` of eq. (17).

    .. math::

        R = \\begin{bmatrix}
        c_\\alpha c_\\beta & c_\\alpha s_\\beta s_\\gamma - s_\\alpha c_\\gamma &
        c_\\alpha s_\\beta c_\\gamma + s_\\alpha s_\\gamma \\\\
        s_\\alpha c_\\beta & s_\\alpha s_\\beta s_\\gamma + c_\\alpha c_\\gamma &
        s_\\alpha s_\\beta c_\\gamma - c_\\alpha s_\\gamma \\\\
        -s_\\beta & c_\\beta s_\\gamma & c_\\beta c_\\gamma \\end{bmatrix}
        = R_z(\\alpha) R_y(\\beta) R_x(\\gamma)

    Parameters
    ----------
    angles : array_like, shape (3,) or (N, 3)
        :math:`(\\alpha, \\beta, \\gamma)` [rad].

    Returns
    -------
    ndarray, shape (3, 3) or (N, 3, 3)
    """
    ang = np.asarray(angles, dtype=float)
    ca, sa = np.cos(ang[..., 0]), np.sin(ang[..., 0])
    cb, sb = np.cos(ang[..., 1]), np.sin(ang[..., 1])
    cg, sg = np.cos(ang[..., 2]), np.sin(ang[..., 2])
    R = np.empty(ang.shape[:-1] + (3, 3))
    R[..., 0, 0] = ca * cb
    R[..., 0, 1] = ca * sb * sg - sa * cg
    R[..., 0, 2] = ca * sb * cg + sa * sg
    R[..., 1, 0] = sa * cb
    R[..., 1, 1] = sa * sb * sg + ca * cg
    R[..., 1, 2] = sa * sb * cg - ca * sg
    R[..., 2, 0] = -sb
    R[..., 2, 1] = cb * sg
    R[..., 2, 2] = cb * cg
    return R


def _euler_axes(angles):
    """Unit axes (in {B}) about which the rates α̇, β̇, γ̇ rotate {P}: e_z, Rz(α)e_y, Rz(α)Ry(β)e_x."""
    ang = np.asarray(angles, dtype=float)
    ca, sa = np.cos(ang[..., 0]), np.sin(ang[..., 0])
    cb, sb = np.cos(ang[..., 1]), np.sin(ang[..., 1])
    zero = np.zeros_like(ca)
    ez = np.stack([zero, zero, zero + 1.0], axis=-1)
    u2 = np.stack([-sa, ca, zero], axis=-1)
    u3 = np.stack([ca * cb, sa * cb, -sb], axis=-1)
    return ez, u2, u3


def angular_velocity(angles, angle_rates) -> np.ndarray:
    """Angular velocity of {P} in {B} from the rates of eq. (17)'s angles.

    .. math:: {}^B\\omega = \\dot\\alpha\\, e_z + \\dot\\beta\\, R_z(\\alpha) e_y
              + \\dot\\gamma\\, R_z(\\alpha) R_y(\\beta) e_x
    """
    ez, u2, u3 = _euler_axes(angles)
    r = np.asarray(angle_rates, dtype=float)
    return r[..., 0:1] * ez + r[..., 1:2] * u2 + r[..., 2:3] * u3


def angular_acceleration(angles, angle_rates, angle_accels) -> np.ndarray:
    """Angular acceleration of {P} in {B}: the time derivative of :func:`angular_velocity`."""
    ez, u2, u3 = _euler_axes(angles)
    r = np.asarray(angle_rates, dtype=float)
    rr = np.asarray(angle_accels, dtype=float)
    w_a = r[..., 0:1] * ez                  # rotation rate of the axis u2
    w_ab = w_a + r[..., 1:2] * u2           # rotation rate of the axis u3
    return (rr[..., 0:1] * ez + rr[..., 1:2] * u2 + rr[..., 2:3] * u3
            + r[..., 1:2] * np.cross(w_a, u2) + r[..., 2:3] * np.cross(w_ab, u3))


def leg_vectors(pose, geometry: StewartGeometry = SPBM_GEOMETRY) -> np.ndarray:
    """Leg vectors :math:`{}^B q_i = {}^B d + {}^B R_P\\, {}^P p_i - {}^B b_i`, eqs. (5)-(9).

    Returns
    -------
    ndarray, shape (6, 3) or (N, 6, 3)
    """
    a = _pose_array(pose)
    R = rotation_matrix(a[..., 3:])
    Rp = np.einsum("...jk,ik->...ij", R, geometry.payload_points)
    return a[..., None, :3] + Rp - geometry.base_points


def inverse_kinematics(pose, geometry: StewartGeometry = SPBM_GEOMETRY) -> np.ndarray:
    """Actuator lengths for a pose, closed form of eq. (16).

    .. math::

        l_i^2 = x^2 + y^2 + z^2 + r_P^2 + r_B^2
                + 2(r_{11}p_{ix} + r_{12}p_{iy})(x - b_{ix})
                + 2(r_{21}p_{ix} + r_{22}p_{iy})(y - b_{iy})
                + 2(r_{31}p_{ix} + r_{32}p_{iy})\\,z - 2(x b_{ix} + y b_{iy})

    Parameters
    ----------
    pose : array_like, shape (6,) or (N, 6)
        :math:`(x, y, z, \\alpha, \\beta, \\gamma)` [m, rad].
    geometry : StewartGeometry

    Returns
    -------
    ndarray, shape (6,) or (N, 6)
        Leg lengths :math:`l_i` [m].
    """
    a = _pose_array(pose)
    x, y, z = a[..., 0:1], a[..., 1:2], a[..., 2:3]
    R = rotation_matrix(a[..., 3:])
    px, py = geometry.payload_points[:, 0], geometry.payload_points[:, 1]
    bx, by = geometry.base_points[:, 0], geometry.base_points[:, 1]
    u = R[..., 0, 0:1] * px + R[..., 0, 1:2] * py
    v = R[..., 1, 0:1] * px + R[..., 1, 1:2] * py
    w = R[..., 2, 0:1] * px + R[..., 2, 1:2] * py
    l2 = (x**2 + y**2 + z**2 + geometry.payload_radius**2 + geometry.base_radius**2
          + 2.0 * u * (x - bx) + 2.0 * v * (y - by) + 2.0 * w * z - 2.0 * (x * bx + y * by))
    return np.sqrt(l2)


def fk_residual_and_jacobian(pose, lengths, geometry: StewartGeometry = SPBM_GEOMETRY):
    """Newton-Raphson residual :math:`f_i(a)` of eq. (18) and its analytic Jacobian.

    .. math::

        f_i(a) = (\\bar x_i + u_i)^2 + (\\bar y_i + v_i)^2 + (\\bar z_i + w_i)^2 - l_i^2

    with :math:`\\bar x_i = x - b_{ix}`, :math:`\\bar y_i = y - b_{iy}`, :math:`\\bar z_i = z`
    (eq. 7) and :math:`(u_i, v_i, w_i) = R\\,p_i` (eq. 9).  The partials are eqs. (24)-(29):

    .. math::

        \\partial f_i/\\partial x = 2(\\bar x_i + u_i),\\quad
        \\partial f_i/\\partial y = 2(\\bar y_i + v_i),\\quad
        \\partial f_i/\\partial z = 2(\\bar z_i + w_i),

        \\partial f_i/\\partial\\alpha = 2(-\\bar x_i v_i + \\bar y_i u_i),\\quad
        \\partial f_i/\\partial\\beta = 2[w_i(\\bar x_i c_\\alpha + \\bar y_i s_\\alpha)
            - \\bar z_i (c_\\beta p_{ix} + s_\\beta s_\\gamma p_{iy})],

        \\partial f_i/\\partial\\gamma = 2 p_{iy}(\\bar x_i r_{13} + \\bar y_i r_{23}
            + \\bar z_i r_{33}).

    (Eq. 28 is garbled in the text; the form above follows from eqs. 20-23 with the
    orthogonality relations (14)-(15), and is checked against finite differences in the tests.)

    Returns
    -------
    f : ndarray, shape (6,)
    A : ndarray, shape (6, 6)
        :math:`A_{ij} = \\partial f_i / \\partial a_j`.
    """
    a = np.asarray(pose, dtype=float)
    al, be, ga = a[3:].tolist()
    ca, sa = math.cos(al), math.sin(al)
    cb, sb = math.cos(be), math.sin(be)
    cg, sg = math.cos(ga), math.sin(ga)
    R = np.array([[ca * cb, ca * sb * sg - sa * cg, ca * sb * cg + sa * sg],
                  [sa * cb, sa * sb * sg + ca * cg, sa * sb * cg - ca * sg],
                  [-sb, cb * sg, cb * cg]])
    P2, B = geometry._fk_arrays
    uvw = P2 @ R[:, :2].T                    # rows (u_i, v_i, w_i), eq. (9)
    xyz = a[:3] - B                          # rows (x̄_i, ȳ_i, z̄_i), eq. (7)
    q = xyz + uvw
    f = np.einsum("ij,ij->i", q, q) - np.asarray(lengths, dtype=float) ** 2
    A = np.empty((6, 6))
    A[:, :3] = 2.0 * q                                                    # (24)-(26)
    A[:, 3] = 2.0 * (xyz[:, 1] * uvw[:, 0] - xyz[:, 0] * uvw[:, 1])        # (27)
    A[:, 4] = 2.0 * (uvw[:, 2] * (xyz[:, 0] * ca + xyz[:, 1] * sa)          # (28)
                     - xyz[:, 2] * (P2 @ (cb, sb * sg)))
    A[:, 5] = 2.0 * P2[:, 1] * (xyz @ R[:, 2])                             # (29)
    return f, A


@dataclass(frozen=True)
class FKResult:
    """Outcome of :func:`forward_kinematics`.

    Attributes
    ----------
    pose : ndarray, shape (6,)
        The last Newton iterate.
    iterations : int
        Number of Newton updates applied (0 if the guess already met the residual tolerance).
    converged : bool
        True if :math:`\\sum_i |f_i| <` ``tol_residual`` or :math:`\\sum_j |\\delta a_j| <`
        ``tol_step`` was reached within ``max_iter`` updates (the two stops of the paper's
        steps 5 and 6) and the pose is finite.
    residual : float
        :math:`\\sum_i |f_i(a)|` at ``pose`` [m²].
    """

    pose: np.ndarray
    iterations: int
    converged: bool
    residual: float


def forward_kinematics(lengths, guess, geometry: StewartGeometry = SPBM_GEOMETRY, *,
                       tol_residual: float = 1e-12, tol_step: float = 1e-12,
                       max_iter: int = 50) -> FKResult:
    """Pose from leg lengths by the paper's Newton-Raphson algorithm (§3.2, steps 1-7).

    Each iteration evaluates :math:`f(a)` and :math:`A = \\partial f/\\partial a` (the
    quantities of :func:`fk_residual_and_jacobian`, computed as one small matrix product,
    see :func:`_newton_raphson`), stops if :math:`\\sum|f_i| <` ``tol_residual``, solves

    .. math:: A\\,\\delta a = -f(a)

    by LU decomposition with partial pivoting (LAPACK ``gesv`` through
    ``scipy.linalg.lapack``, the routine behind ``scipy.linalg.solve``, without its per-call
    checks), updates
    :math:`a \\leftarrow a + \\delta a` and stops if :math:`\\sum|\\delta a_j| <` ``tol_step``.

    Parameters
    ----------
    lengths : array_like, shape (6,)
        Measured actuator lengths [m].
    guess : array_like, shape (6,)
        Initial pose; in real-time use the previous estimate (warm start).
    geometry : StewartGeometry
    tol_residual : float
        Tolerance on :math:`\\sum|f_i|` [m²], > 0.
    tol_step : float
        Tolerance on :math:`\\sum|\\delta a_j|` [m and rad mixed, as in the paper], > 0.
    max_iter : int
        Maximum number of Newton updates, >= 1.

    Returns
    -------
    FKResult
    """
    if not (type(lengths) is np.ndarray and lengths.shape == (6,)
            and lengths.dtype == np.float64 and all(0.0 < v < math.inf for v in lengths.tolist())):
        # the general checks (and their messages) unless lengths is a finite positive
        # float (6,) array, the real-time case
        lengths = as_vector("lengths", lengths, 6)
        if np.any(lengths <= 0.0):
            raise ValueError(f"lengths must be > 0, got {lengths!r}")
    if (type(guess) is np.ndarray and guess.shape == (6,) and guess.dtype == np.float64
            and math.isfinite(sum(guess.tolist()))):
        a = guess.copy()
    else:
        a = as_vector("guess", guess, 6).copy()
    if not (type(tol_residual) is float and 0.0 < tol_residual < math.inf):
        check_positive("tol_residual", tol_residual)
    if not (type(tol_step) is float and 0.0 < tol_step < math.inf):
        check_positive("tol_step", tol_step)
    if int(max_iter) < 1:
        raise ValueError(f"max_iter must be >= 1, got {max_iter!r}")
    a, iterations, converged, residual = _newton_raphson(lengths, a, geometry, tol_residual,
                                                         tol_step, int(max_iter))
    a.setflags(write=False)
    return FKResult(pose=a, iterations=iterations, converged=converged, residual=residual)


def _fk_coefficients(a):
    r"""Pose-dependent coefficients of the FK residual and Jacobian in the leg monomials.

    With :math:`r_0, r_1` the first two columns of R (:math:`p_{iz} = 0`) and the rotation
    axes :math:`u_1 = e_z`, :math:`u_2 = R_z(\alpha)e_y`, :math:`u_3 = R_z(\alpha)R_y(\beta)e_x
    = r_0`,

    .. math::

        q_i = d + p_{ix} r_0 + p_{iy} r_1 - b_i, \qquad
        \partial f_i/\partial a_{3+k} = 2\,(R p_i \times (d - b_i))\cdot u_k,

        \lVert q_i\rVert^2 = \lVert d\rVert^2 + 2 p_{ix} r_0\cdot d + 2 p_{iy} r_1\cdot d
        - 2 b_{ix} x - 2 b_{iy} y - 2 p_{ix} b_{ix} r_{0x} - \dots
        + (p_{ix}^2 + p_{iy}^2 + b_{ix}^2 + b_{iy}^2)

    (eq. 16), all linear in the monomials of :attr:`StewartGeometry._fk_features`.  Returns
    the 7 rows (one per output column: the 6 Jacobian columns and :math:`\lVert q\rVert^2`) of
    10 coefficients each, as one flat list.  The partials are eqs. (24)-(29) written with
    the rotation axes (:math:`\partial(Rp)/\partial a_{3+k} = u_k\times Rp`).
    """
    x, y, z = a[0], a[1], a[2]
    ca, sa, (r0x, r0y, r0z), (r1x, r1y, r1z) = _rotation_columns(a)
    x2, y2, z2 = 2.0 * x, 2.0 * y, 2.0 * z
    # 2 r.(d x u_k) for u_1 = e_z (d x e_z = (y, -x, 0)), u_2 (d x u_2 = (-z ca, -z sa,
    # x ca + y sa)) and u_3 = r_0 (zero for r = r_0)
    xy2 = x2 * ca + y2 * sa
    g1 = (y2 * r0x - x2 * r0y, y2 * r1x - x2 * r1y)
    g2 = (r0z * xy2 - z2 * (r0x * ca + r0y * sa), r1z * xy2 - z2 * (r1x * ca + r1y * sa))
    g3 = 2.0 * (r1x * (y * r0z - z * r0y) + r1y * (z * r0x - x * r0z)
                + r1z * (x * r0y - y * r0x))
    return [
        # d f / d x, d f / d y, d f / d z: 2 q_i, eqs. (24)-(26)
        x2, 2.0 * r0x, 2.0 * r1x, -2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        y2, 2.0 * r0y, 2.0 * r1y, 0.0, -2.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        z2, 2.0 * r0z, 2.0 * r1z, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        # d f / d alpha, beta, gamma, eqs. (27)-(29)
        0.0, g1[0], g1[1], 0.0, 0.0, 2.0 * r0y, -2.0 * r0x, 2.0 * r1y, -2.0 * r1x, 0.0,
        0.0, g2[0], g2[1], 0.0, 0.0, -2.0 * r0z * ca, -2.0 * r0z * sa, -2.0 * r1z * ca,
        -2.0 * r1z * sa, 0.0,
        0.0, 0.0, g3, 0.0, 0.0, 0.0, 0.0, 2.0 * (r1y * r0z - r1z * r0y),
        2.0 * (r1z * r0x - r1x * r0z), 0.0,
        # |q_i|^2
        *_norm_row(x, y, z, r0x, r0y, r0z, r1x, r1y, r1z),
    ]


def _fk_norm_coefficients(a):
    """The last row of :func:`_fk_coefficients` alone (for f without the Jacobian)."""
    _, _, r0, r1 = _rotation_columns(a)
    return _norm_row(a[0], a[1], a[2], *r0, *r1)


def _rotation_columns(a):
    """cos α, sin α and the first two columns r_0, r_1 of R(α, β, γ) of a pose
    ``a = (x, y, z, α, β, γ)`` (the only parts of R the FK coefficients use)."""
    al, be, ga = a[3], a[4], a[5]
    ca, sa = math.cos(al), math.sin(al)
    cb, sb = math.cos(be), math.sin(be)
    cg, sg = math.cos(ga), math.sin(ga)
    return (ca, sa, (ca * cb, sa * cb, -sb),
            (ca * sb * sg - sa * cg, sa * sb * sg + ca * cg, cb * sg))


def _norm_row(x, y, z, r0x, r0y, r0z, r1x, r1y, r1z):
    r"""The 10 coefficients of :math:`\lVert q_i\rVert^2` in the leg monomials (eq. 16)."""
    return [x * x + y * y + z * z, 2.0 * (r0x * x + r0y * y + r0z * z),
            2.0 * (r1x * x + r1y * y + r1z * z), -2.0 * x, -2.0 * y, -2.0 * r0x, -2.0 * r0y,
            -2.0 * r1x, -2.0 * r1y, 1.0]


def _fk_eval(a, F):
    """(7, 6): the transposed Jacobian (rows 0-5) and |q_i|² (row 6) at the pose ``a``."""
    C = np.empty((7, 10))
    C.ravel()[:] = _fk_coefficients(a.tolist())
    return C @ F


def _newton_raphson(l, a, geometry, tol_residual, tol_step, max_iter):
    r"""The loop of :func:`forward_kinematics` without argument checks; updates ``a`` in place.

    One evaluation is a (7, 10) @ (10, 6) product of the pose coefficients
    (:func:`_fk_coefficients`) with the leg monomials: its first six rows are the transposed
    Jacobian :math:`A^T` of eqs. (24)-(29) (so ``[:6].T`` is the Fortran-ordered A LAPACK
    wants), the last :math:`\lVert q_i\rVert^2`, from which :math:`f = \lVert q\rVert^2 - l^2`
    (eq. 18).  The same stops as the paper's steps 5-6; after a step below ``tol_step``
    only f is evaluated (its Jacobian would not be used).

    Returns (a, iterations, converged, residual).
    """
    F = geometry._fk_features
    l2 = l * l
    iterations = 0
    converged = False
    W = _fk_eval(a, F)
    f = W[6] - l2
    residual = sum(map(abs, f.tolist()))
    while True:
        if residual < tol_residual:                    # step 5
            converged = True
            break
        if iterations >= max_iter or not math.isfinite(residual):
            break
        _, _, delta, info = _gesv(W[:6].T, -f, overwrite_a=1, overwrite_b=1)  # step 6: LU
        if info != 0:                                  # exactly singular Jacobian
            break
        step = sum(map(abs, delta.tolist()))
        if not math.isfinite(step):
            break
        a += delta                                     # step 7
        iterations += 1
        if step < tol_step:                            # only f: the loop stops here
            f = np.array(_fk_norm_coefficients(a.tolist())) @ F - l2
            residual = sum(map(abs, f.tolist()))
            converged = math.isfinite(residual)
            break
        W = _fk_eval(a, F)
        f = W[6] - l2
        residual = sum(map(abs, f.tolist()))
    return a, iterations, converged, residual


def modified_jacobian_inverse(pose, geometry: StewartGeometry = SPBM_GEOMETRY) -> np.ndarray:
    """Inverse of the modified Jacobian, eq. (38): :math:`\\dot l = J_M^{-1} \\dot a`.

    .. math:: k_{ij} = \\frac{\\partial l_i}{\\partial a_j}
              = \\frac{1}{2 l_i} \\frac{\\partial f_i}{\\partial a_j}

    with the partials of eqs. (24)-(29) (the Newton-Raphson Jacobian).

    Returns
    -------
    ndarray, shape (6, 6)
    """
    a = as_vector("pose", pose, 6)
    l = inverse_kinematics(a, geometry)
    _, A = fk_residual_and_jacobian(a, l, geometry)
    return A / (2.0 * l[:, None])


def modified_jacobian(pose, geometry: StewartGeometry = SPBM_GEOMETRY) -> np.ndarray:
    """Modified Jacobian :math:`J_M` of eq. (32): :math:`\\dot a = J_M \\dot l`."""
    return np.linalg.inv(modified_jacobian_inverse(pose, geometry))


def leg_rates(pose, pose_rate, geometry: StewartGeometry = SPBM_GEOMETRY) -> np.ndarray:
    """Leg-length rates :math:`\\dot l = J_M^{-1}(a)\\,\\dot a` (eq. 33), vectorised.

    Computed as :math:`\\dot l_i = q_i \\cdot \\dot q_i / l_i` with
    :math:`\\dot q_i = \\dot d + \\omega \\times R p_i`, identical to eq. (33).
    """
    a = _pose_array(pose)
    ad = _pose_array(pose_rate, "pose_rate")
    q = leg_vectors(a, geometry)
    R = rotation_matrix(a[..., 3:])
    Rp = np.einsum("...jk,ik->...ij", R, geometry.payload_points)
    w = angular_velocity(a[..., 3:], ad[..., 3:])
    qd = ad[..., None, :3] + np.cross(w[..., None, :], Rp)
    l = np.linalg.norm(q, axis=-1)
    return np.einsum("...ij,...ij->...i", q, qd) / l


def leg_accelerations(pose, pose_rate, pose_accel,
                      geometry: StewartGeometry = SPBM_GEOMETRY) -> np.ndarray:
    """Leg-length accelerations, the time derivative of :func:`leg_rates`.

    .. math:: \\ddot l_i = (\\dot q_i\\cdot\\dot q_i + q_i\\cdot\\ddot q_i - \\dot l_i^2) / l_i,
              \\quad \\ddot q_i = \\ddot d + \\dot\\omega\\times Rp_i
              + \\omega\\times(\\omega\\times Rp_i)
    """
    a = _pose_array(pose)
    ad = _pose_array(pose_rate, "pose_rate")
    add = _pose_array(pose_accel, "pose_accel")
    q = leg_vectors(a, geometry)
    R = rotation_matrix(a[..., 3:])
    Rp = np.einsum("...jk,ik->...ij", R, geometry.payload_points)
    w = angular_velocity(a[..., 3:], ad[..., 3:])[..., None, :]
    wd = angular_acceleration(a[..., 3:], ad[..., 3:], add[..., 3:])[..., None, :]
    qd = ad[..., None, :3] + np.cross(w, Rp)
    qdd = add[..., None, :3] + np.cross(wd, Rp) + np.cross(w, np.cross(w, Rp))
    l = np.linalg.norm(q, axis=-1)
    ld = np.einsum("...ij,...ij->...i", q, qd) / l
    return (np.einsum("...ij,...ij->...i", qd, qd) + np.einsum("...ij,...ij->...i", q, qdd)
            - ld**2) / l


def generalized_force_from_wrench(pose, force, point=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Generalized force conjugate to the pose coordinates of a force on the platform.

    A force :math:`F` (expressed in {B}) applied at the point :math:`{}^P r` of the payload
    platform does virtual work :math:`F\\cdot\\delta d + (Rr \\times F)\\cdot\\delta\\theta`, so

    .. math:: w = \\big(F,\\; e_z\\cdot m,\\; (R_z(\\alpha)e_y)\\cdot m,\\;
              (R_z(\\alpha)R_y(\\beta)e_x)\\cdot m\\big), \\quad m = R r\\times F.

    Returns
    -------
    ndarray, shape (6,)
    """
    a = as_vector("pose", pose, 6)
    F = as_vector("force", force, 3)
    r = as_vector("point", point, 3)
    m = np.cross(rotation_matrix(a[3:]) @ r, F)
    ez, u2, u3 = _euler_axes(a[3:])
    return np.concatenate([F, [ez @ m, u2 @ m, u3 @ m]])


def leg_forces_for_generalized_force(pose, generalized_force,
                                     geometry: StewartGeometry = SPBM_GEOMETRY) -> np.ndarray:
    """Actuator forces that balance an external generalized force in static equilibrium.

    The actuator forces :math:`\\tau` (positive extends a leg) do virtual work
    :math:`\\tau^T \\delta l = \\tau^T J_M^{-1}\\delta a`, so static equilibrium with an
    external generalized force :math:`w` (see :func:`generalized_force_from_wrench`) is

    .. math:: J_M^{-T}\\tau + w = 0 \\;\\Rightarrow\\; \\tau = -J_M^{T}\\, w .

    Returns
    -------
    ndarray, shape (6,)
    """
    w = as_vector("generalized_force", generalized_force, 6)
    K = modified_jacobian_inverse(pose, geometry)
    return -np.linalg.solve(K.T, w)
