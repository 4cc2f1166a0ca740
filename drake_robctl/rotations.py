r"""Rotations and orientation errors: the one place the package turns rotation matrices into vectors.

* :func:`quaternion_wxyz`: the unit quaternion :math:`(w, \mathbf v)`, :math:`w \ge 0`, of a
  rotation matrix (Shepperd's method);
* :func:`rotation_vector` (the log map, :math:`\theta\hat k`) and :func:`rotation_from_vector`
  (the exp map);
* :func:`orientation_error`: the error of an orientation with respect to a desired one, as a
  rotation vector (axis-angle) or as twice the quaternion vector part, in the base frame;
  :func:`orientation_error_into` is the same without input checks, for control laws and
  solvers that evaluate it at every step on matrices they computed themselves.

Algorithm
---------
Every vector here comes from the quaternion of the rotation, computed by Shepperd's method:
the largest of :math:`1 + \operatorname{tr} R` and :math:`1 + 2R_{ii} - \operatorname{tr} R` is
the pivot, whose square root gives one quaternion component to full relative accuracy, and
the other three are differences or sums of off-diagonal entries divided by it.  Then
:math:`\theta = 2\operatorname{atan2}(\lVert\mathbf v\rVert, w)` and
:math:`\theta\hat k = \theta\,\mathbf v/\lVert\mathbf v\rVert` (:math:`\to 2\mathbf v/w` as
:math:`\theta \to 0`).  The rotation vector is thereby accurate to a few ulps at every angle,
with no special branch near 0 or near π (scipy's ``Rotation.from_matrix(...).as_rotvec()``
works the same way).  The trace formula, :math:`\theta = \operatorname{atan2}(\tfrac12
\lVert\operatorname{vee}(R - R^\mathsf{T})\rVert, \tfrac12(\operatorname{tr}R - 1))` with the
axis from the skew part, loses accuracy as :math:`1/\sin\theta` towards π (its axis error
reaches about :math:`10^{-12}` rad at :math:`\pi - 10^{-4}`, where it must switch to the
symmetric part of R), which is why the package keeps this one.
"""

from __future__ import annotations

import math

import numpy as np

from drake_robctl.validation import as_rotation_matrix, as_vector

__all__ = [
    "ORIENTATION_REPRESENTATIONS",
    "quaternion_wxyz",
    "rotation_vector",
    "rotation_from_vector",
    "orientation_error",
    "orientation_error_into",
]

#: Valid ``representation`` names of :func:`orientation_error`.
ORIENTATION_REPRESENTATIONS: tuple[str, ...] = ("axis_angle", "quaternion")


def _shepperd(m) -> tuple[float, float, float, float]:
    """Unit quaternion (w ≥ 0) of a rotation matrix given as 9 row-major floats."""
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = m
    tr = m00 + m11 + m22
    if tr >= max(m00, m11, m22):
        r = math.sqrt(max(1.0 + tr, 0.0))
        s = 0.5 / r
        w, x, y, z = 0.5 * r, (m21 - m12) * s, (m02 - m20) * s, (m10 - m01) * s
    elif m00 >= m11 and m00 >= m22:
        r = math.sqrt(max(1.0 + m00 - m11 - m22, 0.0))
        s = 0.5 / r
        w, x, y, z = (m21 - m12) * s, 0.5 * r, (m01 + m10) * s, (m02 + m20) * s
    elif m11 >= m22:
        r = math.sqrt(max(1.0 - m00 + m11 - m22, 0.0))
        s = 0.5 / r
        w, x, y, z = (m02 - m20) * s, (m01 + m10) * s, 0.5 * r, (m12 + m21) * s
    else:
        r = math.sqrt(max(1.0 - m00 - m11 + m22, 0.0))
        s = 0.5 / r
        w, x, y, z = (m10 - m01) * s, (m02 + m20) * s, (m12 + m21) * s, 0.5 * r
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    return w / norm, x / norm, y / norm, z / norm


def _vector_into(m, quaternion: bool, out: np.ndarray) -> None:
    """Write θ k̂ (or 2 v) of the rotation ``m`` (9 row-major floats) into ``out`` (3,)."""
    w, x, y, z = _shepperd(m)
    if quaternion:
        scale = 2.0
    else:
        s = math.sqrt(x * x + y * y + z * z)
        # θ = 2 atan2(|v|, w) ∈ [0, π]; θ k̂ = θ v / |v|, and θ/|v| → 2/w as θ → 0.
        scale = 2.0 * math.atan2(s, w) / s if s > 1e-12 else 2.0 / w
    out[0], out[1], out[2] = scale * x, scale * y, scale * z


def quaternion_wxyz(R) -> np.ndarray:
    r"""Unit quaternion :math:`(w, x, y, z)` of a rotation, with :math:`w \ge 0`.

    Parameters
    ----------
    R : (3, 3) array_like or RotationMatrix
        A proper rotation matrix.

    Returns
    -------
    ndarray, shape (4,)
        :math:`(\cos\tfrac\theta2,\ \sin\tfrac\theta2\,\hat k)` (scalar first, Drake's order).

    Raises
    ------
    ValueError
        If ``R`` is not a proper rotation matrix.
    """
    return np.array(_shepperd(as_rotation_matrix("R", R).ravel().tolist()))


def rotation_vector(R) -> np.ndarray:
    r"""Rotation vector :math:`\theta\hat k` of ``R`` (the log map), :math:`\theta \in [0, \pi]`.

    :math:`R = \exp([\theta\hat k]_\times)`; at :math:`\theta = \pi` either sign of the axis is
    the same rotation (the one returned is arbitrary, its size is π).  ``R`` is a (3, 3)
    array_like or a RotationMatrix; a ``ValueError`` names it if it is not a proper rotation.
    Returns the (3,) vector θ k̂ (rad).
    """
    out = np.empty(3)
    _vector_into(as_rotation_matrix("R", R).ravel().tolist(), False, out)
    return out


def rotation_from_vector(r) -> np.ndarray:
    r"""Rotation matrix :math:`\exp([r]_\times)` of a rotation vector ``r`` (the exp map).

    Parameters
    ----------
    r : (3,) array_like
        Rotation vector (rad): axis :math:`r/\lVert r\rVert`, angle :math:`\lVert r\rVert`.

    Returns
    -------
    ndarray, shape (3, 3)

    Raises
    ------
    ValueError
        If ``r`` is not 3 finite values.
    """
    # pydrake here, not at the top: the numpy kinematics import this module without pydrake
    from pydrake.common.eigen_geometry import AngleAxis
    from pydrake.math import RotationMatrix

    r = as_vector("r", r, 3)
    angle = float(np.linalg.norm(r))
    if angle == 0.0:
        return np.eye(3)
    return RotationMatrix(AngleAxis(angle, r / angle)).matrix()


def orientation_error_into(R_desired: np.ndarray, R: np.ndarray, out: np.ndarray, *,
                           quaternion: bool = False) -> np.ndarray:
    """:func:`orientation_error` of two (3, 3) float arrays written into ``out`` (3,); no checks.

    For control laws and solvers that evaluate it at every step on rotations they computed
    themselves (from a plant or the forward kinematics).  Returns ``out``.
    """
    _vector_into((R_desired @ R.T).ravel().tolist(), quaternion, out)
    return out


def orientation_error(R_desired, R, representation: str = "axis_angle") -> np.ndarray:
    r"""Orientation error of ``R`` with respect to ``R_desired``, in the base frame.

    With :math:`R_e = R_d R^\mathsf{T} = \operatorname{Rot}(\hat k, \theta)`,
    :math:`\theta \in [0, \pi]`, and its unit quaternion :math:`(w, \mathbf{v})`,
    :math:`w = \cos(\theta/2) \ge 0`, :math:`\mathbf{v} = \sin(\theta/2)\hat k`:

    .. math::

        e_O^{\text{axis-angle}} = \theta\,\hat k, \qquad
        e_O^{\text{quaternion}} = 2\,\mathbf{v} = 2\sin(\theta/2)\,\hat k .

    :math:`e_O` is the rotation, expressed in the base frame, that takes ``R`` to
    ``R_desired``: :math:`R_d = \exp([e_O]_\times) R` for the axis-angle form.  It is zero
    if and only if the orientations agree, and it depends only on the relative rotation, not
    on how the two orientations are parameterised, so it has no wrap-around flaw: two
    orientations a small angle apart have a small error even where Euler angles jump by 2π.
    At :math:`\theta = \pi` the axis sign is arbitrary (both are the same rotation) but the
    size is continuous (π, or 2 for the quaternion form).

    Small-angle behaviour: for :math:`R_d = \exp([\delta\phi]_\times) R`,
    :math:`e_O = \delta\phi` exactly (axis-angle, :math:`|\delta\phi| \le \pi`) and
    :math:`e_O = \delta\phi\,(1 - |\delta\phi|^2/24 + \dots)` (quaternion); both have the
    sign of the rotation still to be made, and, for a constant :math:`R_d` and
    :math:`\dot R = [\omega]_\times R`,
    :math:`\tfrac{d}{dt}\tfrac12\theta^2 = -e_O^{\text{axis-angle}\,\mathsf{T}}\omega` and
    :math:`\tfrac{d}{dt}\,4(1 - w) = -e_O^{\text{quaternion}\,\mathsf{T}}\omega` exactly (the
    Lyapunov terms behind :class:`~drake_robctl.controllers.WorkspacePDGravityController`).

    Parameters
    ----------
    R_desired, R : (3, 3) array_like or RotationMatrix
        Desired and actual orientation (proper rotation matrices).
    representation : {"axis_angle", "quaternion"}
        Which error vector.

    Returns
    -------
    ndarray, shape (3,)

    Raises
    ------
    ValueError
        If a rotation is not a proper 3×3 rotation matrix or ``representation`` is unknown.
    """
    if representation not in ORIENTATION_REPRESENTATIONS:
        raise ValueError(f"representation must be one of {ORIENTATION_REPRESENTATIONS}, "
                         f"got {representation!r}")
    return orientation_error_into(as_rotation_matrix("R_desired", R_desired),
                                  as_rotation_matrix("R", R), np.empty(3),
                                  quaternion=representation == "quaternion")
