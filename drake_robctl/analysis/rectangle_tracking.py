"""Workspace tracking errors along the rectangle of document 003 (Figs. 8-9).

The paper plots the x-y-z position errors of the end effector in the work space; these are
the numbers the experiments ``dob-rect-*`` summarize them by, per phase of the path
(:meth:`~drake_robctl.planners.rectangle.RectanglePath.phases`).
"""

from __future__ import annotations

import numpy as np

from ..kinematics import puma560 as kin
from ..planners.rectangle import RectanglePath

__all__ = ["cartesian_errors", "rectangle_error_metrics"]


def cartesian_errors(path: RectanglePath, t, q) -> tuple[np.ndarray, np.ndarray]:
    """Flange position and its error against the rectangle, :math:`e = p(q) - p_d(t)`.

    Returns
    -------
    p, e : (N, 3) ndarrays (m), base-frame x, y, z.
    """
    p = kin.fkine_many(np.asarray(q))[:, :3, 3]
    return p, p - path.position(np.asarray(t))


def _masked_max(x, mask):
    return float(x[mask].max()) if np.any(mask) else float("nan")


def rectangle_error_metrics(path: RectanglePath, t, e, diverged: bool = False) -> dict:
    """Summary of the position error ``e`` (N, 3) along ``path`` at times ``t`` (N,).

    ``max_cartesian_error``, ``rms_cartesian_error``: max and RMS of :math:`|e|`;
    ``max_error_x/y/z``: max of each component's magnitude; ``..._motion``: after the start
    hold; ``max_error_at_corners`` within ``ramp_time`` of a corner in motion;
    ``max_error_cruise`` at cruise speed; ``start_transient_error`` during the start hold;
    ``final_cartesian_error`` at the last sample.  A diverged run has no finite summary:
    every entry is ``inf``.  A window without samples gives NaN.
    """
    norm = np.linalg.norm(e, axis=1)
    motion, corners, cruise = path.phases(t)
    if diverged:  # the error is unbounded: no finite summary
        inf = float("inf")
        return {k: inf for k in ("max_cartesian_error", "rms_cartesian_error", "max_error_x",
                                 "max_error_y", "max_error_z", "max_cartesian_error_motion",
                                 "rms_cartesian_error_motion", "max_error_at_corners",
                                 "max_error_cruise", "start_transient_error",
                                 "final_cartesian_error")}
    return {
        "max_cartesian_error": float(norm.max()),
        "rms_cartesian_error": float(np.sqrt(np.mean(norm ** 2))),
        "max_error_x": float(np.abs(e[:, 0]).max()),
        "max_error_y": float(np.abs(e[:, 1]).max()),
        "max_error_z": float(np.abs(e[:, 2]).max()),
        "max_cartesian_error_motion": _masked_max(norm, motion),
        "rms_cartesian_error_motion": (float(np.sqrt(np.mean(norm[motion] ** 2)))
                                       if motion.any() else float("nan")),
        "max_error_at_corners": _masked_max(norm, corners),
        "max_error_cruise": _masked_max(norm, cruise),
        "start_transient_error": _masked_max(norm, t < path.start_hold),
        "final_cartesian_error": float(norm[-1]),
    }
