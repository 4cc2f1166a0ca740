"""Parameter checks shared by every system: each error names the parameter and the valid range."""

from __future__ import annotations

import numpy as np

__all__ = ["as_gain_matrix", "as_vector", "check_positive", "check_finite", "check_in_range"]


def as_vector(name: str, value, size: int | None = None) -> np.ndarray:
    """Return ``value`` as a finite 1-D float array, checking its size.

    Raises
    ------
    ValueError
        If ``value`` is not 1-D, has the wrong size or holds NaN/inf; the message names ``name``.
    """
    arr = np.asarray(value, dtype=float)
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
    arr = np.asarray(value, dtype=float)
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
    """Raise ``ValueError`` naming ``name`` if ``value`` holds NaN or inf."""
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr!r}")


def check_positive(name: str, value, *, allow_zero: bool = False) -> float:
    """Return ``value`` as float, raising ``ValueError`` if it is not > 0 (>= 0 with ``allow_zero``)."""
    v = float(value)
    if not np.isfinite(v) or (v < 0.0 if allow_zero else v <= 0.0):
        rng = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be {rng}, got {value!r}")
    return v


def check_in_range(name: str, value, low: float, high: float) -> float:
    """Return ``value`` as float, raising ``ValueError`` if it is outside ``[low, high]``."""
    v = float(value)
    if not (low <= v <= high):
        raise ValueError(f"{name} must be in [{low:g}, {high:g}], got {value!r}")
    return v
