"""Parameter checks shared by every system: each error names the parameter and the valid range."""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable

import numpy as np

__all__ = ["as_gain_matrix", "as_vector", "as_rotation_matrix", "as_transform_matrix",
           "check_positive", "check_finite", "check_in_range", "as_float_array",
           "check_whole", "parse_assignments"]


def as_float_array(name: str, value) -> np.ndarray:
    """``np.asarray(value, dtype=float)``, with a ``ValueError`` naming ``name`` when ``value``
    is not numeric (text, ``None``, ragged nesting) instead of numpy's anonymous message."""
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{name} must be a number or an array of numbers, got {value!r}") from err


def parse_assignments(items: Iterable[str] | None, option: str) -> dict[str, str]:
    """``["k=v", ...]`` (repeated command-line options) as a dict, rejecting repeated keys."""
    out: dict[str, str] = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ValueError(f"{option} expects key=value, got {item!r}")
        if key in out:
            raise ValueError(f"{option} gives {key!r} twice ({option} {key}={out[key]} and "
                             f"{option} {item}); give each key once")
        out[key] = value
    return out

#: Largest ``|R^T R - I|`` entry accepted for a rotation matrix.
ROTATION_TOLERANCE = 1e-9


def as_vector(name: str, value, size: int | None = None) -> np.ndarray:
    """Return ``value`` as a finite 1-D float array, checking its size.

    Raises
    ------
    ValueError
        If ``value`` is not 1-D, has the wrong size or holds NaN/inf; the message names ``name``.
    """
    arr = as_float_array(name, value)
    if arr.ndim == 0 and size is not None:
        arr = np.full(size, float(arr))
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a 1-D vector, got an array of shape {arr.shape}")
    if size is not None and arr.shape[0] != size:
        raise ValueError(f"{name} must have {size} elements, got {arr.shape[0]}")
    check_finite(name, arr)
    return arr


def as_gain_matrix(name: str, value, size: int, *, allow_semidefinite: bool = False) -> np.ndarray:
    """Return a gain as a symmetric positive definite ``(size, size)`` matrix.

    A scalar gives ``value·I``, a vector ``diag(value)``, a matrix is used as is.

    Raises
    ------
    ValueError
        If the gain has the wrong size, is not symmetric, or is not positive definite
        (positive semidefinite if ``allow_semidefinite``); the message names ``name``.
    """
    arr = as_float_array(name, value)
    if arr.ndim == 0:
        arr = float(arr) * np.eye(size)
    elif arr.ndim == 1:
        if arr.shape[0] != size:
            raise ValueError(f"{name} must have {size} diagonal entries, got {arr.shape[0]}")
        arr = np.diag(arr)
    elif arr.shape != (size, size):
        raise ValueError(f"{name} must be a scalar, a {size}-vector or a {size}x{size} matrix, "
                         f"got shape {arr.shape}")
    check_finite(name, arr)
    if not np.allclose(arr, arr.T, rtol=1e-10, atol=1e-12 * max(1.0, np.abs(arr).max())):
        raise ValueError(f"{name} must be symmetric")
    eig_min = float(np.linalg.eigvalsh(0.5 * (arr + arr.T)).min())
    if allow_semidefinite:
        if eig_min < -1e-12 * max(1.0, np.abs(arr).max()):
            raise ValueError(f"{name} must be positive semidefinite (eigenvalues >= 0), "
                             f"smallest eigenvalue is {eig_min:g}")
    elif eig_min <= 0.0:
        raise ValueError(f"{name} must be positive definite (eigenvalues > 0), "
                         f"smallest eigenvalue is {eig_min:g}")
    return 0.5 * (arr + arr.T)


def check_finite(name: str, value) -> None:
    """Raise ``ValueError`` naming ``name`` if ``value`` holds NaN or inf (or is not numeric)."""
    arr = as_float_array(name, value)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr!r}")


def _as_float(name: str, value) -> float:
    try:
        return float(value)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{name} must be a number, got {value!r}") from err


def check_positive(name: str, value, *, allow_zero: bool = False) -> float:
    """Return ``value`` as float, raising ``ValueError`` if it is not > 0 (>= 0 with ``allow_zero``)."""
    v = _as_float(name, value)
    if not np.isfinite(v) or (v < 0.0 if allow_zero else v <= 0.0):
        rng = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be {rng}, got {value!r}")
    return v


def check_whole(name: str, value, low: int = 0) -> int:
    """Return ``value`` as an int >= ``low``; text (from the command line) is parsed and a whole
    float is accepted.  Anything else raises a ``ValueError`` naming ``name`` and the range."""
    parsed = value
    if isinstance(parsed, str):
        try:
            parsed = float(parsed.strip())
        except ValueError:
            parsed = None
    if (isinstance(parsed, bool) or not isinstance(parsed, numbers.Real)
            or not math.isfinite(parsed) or parsed != int(parsed) or parsed < low):
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    return int(parsed)


def check_in_range(name: str, value, low: float, high: float) -> float:
    """Return ``value`` as float, raising ``ValueError`` if it is outside ``[low, high]``."""
    v = _as_float(name, value)
    if not (low <= v <= high):
        raise ValueError(f"{name} must be in [{low:g}, {high:g}], got {value!r}")
    return v


def as_rotation_matrix(name: str, R) -> np.ndarray:
    r"""Return a rotation as a proper ``(3, 3)`` rotation matrix.

    Parameters
    ----------
    name : str
        Parameter name used in the error message.
    R : RotationMatrix or (3, 3) array_like
        The rotation.

    Raises
    ------
    ValueError
        If ``R`` is not 3×3, holds NaN/inf, or is not a proper rotation
        (:math:`|R^T R - I| \le 10^{-9}` entrywise and :math:`\det R > 0`); the message
        names ``name``.
    """
    from pydrake.math import RotationMatrix   # here: this module is imported by light modules too

    if isinstance(R, RotationMatrix):
        return R.matrix()
    arr = as_float_array(name, R)
    if arr.shape != (3, 3):
        raise ValueError(f"{name} must be a 3x3 rotation matrix or a RotationMatrix, got shape {arr.shape}")
    check_finite(name, arr)
    if np.abs(arr.T @ arr - np.eye(3)).max() > ROTATION_TOLERANCE or np.linalg.det(arr) <= 0.0:
        raise ValueError(f"{name} must be a proper rotation matrix (R^T R = I, det R = +1)")
    return arr


def as_transform_matrix(name: str, T, *, allow_none: bool = False) -> np.ndarray:
    """Return a rigid transform as a ``(4, 4)`` homogeneous matrix (a new array).

    Parameters
    ----------
    name : str
        Parameter name used in the error message.
    T : RigidTransform, (4, 4) array_like, or None
        The transform; ``None`` is the identity when ``allow_none``.
    allow_none : bool
        Accept ``None`` as the identity.

    Raises
    ------
    ValueError
        If ``T`` is not 4×4, holds NaN/inf, its last row is not ``[0, 0, 0, 1]`` or its
        rotation block is not proper (:func:`as_rotation_matrix`); the message names ``name``.
    """
    from pydrake.math import RigidTransform

    if T is None and allow_none:
        return np.eye(4)
    if isinstance(T, RigidTransform):
        return T.GetAsMatrix4()
    arr = np.array(as_float_array(name, T))
    if arr.shape != (4, 4):
        raise ValueError(f"{name} must be a 4x4 homogeneous transform or a RigidTransform, "
                         f"got shape {arr.shape}")
    check_finite(name, arr)
    if np.abs(arr[3] - np.array([0.0, 0.0, 0.0, 1.0])).max() > 1e-12:
        raise ValueError(f"{name} must have last row [0, 0, 0, 1], got {arr[3]}")
    as_rotation_matrix(f"{name}[:3, :3]", arr[:3, :3])
    return arr
