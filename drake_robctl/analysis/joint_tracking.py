r"""Tracking metrics of the joint-space control runs (document 001, chapters 2-4).

:func:`tracking_metrics` reduces logged desired and actual joint positions and the torques to
the numbers every chapter 2-4 experiment reports (:data:`JOINT_METRICS`): final and largest
error, settling time (:func:`settling_time`), steady-state error per joint, largest torque
and the torque's total variation per second (:func:`torque_total_variation`, the chattering
measure of chapter 4).
"""

from __future__ import annotations

import numpy as np

from ..validation import check_positive

__all__ = ["JOINT_METRICS", "JOINT_METRIC_UNITS", "settling_time", "torque_total_variation", "tracking_metrics"]

#: The metrics :func:`tracking_metrics` returns (contractual names of issue 3).
JOINT_METRICS: tuple[str, ...] = (
    "final_error_norm", "max_error", "settling_time",
    *(f"steady_state_error_j{j}" for j in range(1, 7)),
    "max_torque", "torque_total_variation",
)

#: The unit of each of :data:`JOINT_METRICS`.
JOINT_METRIC_UNITS: dict[str, str] = {
    "final_error_norm": "rad", "max_error": "rad", "settling_time": "s",
    **{f"steady_state_error_j{j}": "rad" for j in range(1, 7)},
    "max_torque": "N·m", "torque_total_variation": "N·m/s",
}


def settling_time(t, error, threshold: float = 1e-3) -> float:
    r"""Last time the largest joint error exceeds ``threshold``.

    .. math::

        t_s = \max\{\, t_k : \lVert \tilde q(t_k) \rVert_\infty > \text{threshold} \,\}

    Returns ``t[0]`` if the error never exceeds the threshold and NaN if it still exceeds
    it at the last sample (the run has not settled).

    Parameters
    ----------
    t : (N,) array
        Sample times (s).
    error : (N, n) array
        Joint errors (rad).
    threshold : float
        Error bound (rad), > 0.
    """
    threshold = check_positive("threshold", threshold)
    outside = np.abs(np.asarray(error)).max(axis=1) > threshold
    if not outside.any():
        return float(t[0])
    if outside[-1]:
        return float("nan")
    return float(t[np.flatnonzero(outside)[-1]])


def torque_total_variation(t, actuation) -> float:
    r"""Mean total variation of the torque per second, the chattering measure.

    .. math::

        TV = \frac{1}{t_{N-1} - t_0} \sum_{k=0}^{N-2} \sum_{j} \lvert u_{j,k+1} - u_{j,k} \rvert
        \quad [\mathrm{N\,m/s}]

    ``t`` must be a uniform log (the scopes' period) so that runs compare.
    """
    u = np.asarray(actuation)
    return float(np.abs(np.diff(u, axis=0)).sum() / (t[-1] - t[0]))


def tracking_metrics(t, q_desired, q, actuation, *, threshold: float = 1e-3) -> dict[str, float]:
    """The joint-control metrics of chapters 2-4 (:data:`JOINT_METRICS`).

    Parameters
    ----------
    t : (N,) array
        Uniform sample times (s).
    q_desired, q : (N, 6) arrays
        Desired and actual joint positions (rad).
    actuation : (N, 6) array
        Joint torques (N·m).
    threshold : float
        Settling bound (rad) on the largest joint error.

    Returns
    -------
    dict
        ``final_error_norm`` ‖q̃(T)‖₂ (rad); ``max_error`` max over time and joints of ``|q̃|``
        (rad); ``settling_time`` (s, :func:`settling_time`, measured from t = 0, NaN if not
        settled); ``steady_state_error_j1`` .. ``_j6`` q̃_j(T) (rad, signed); ``max_torque``
        max ``|u|`` (N·m); ``torque_total_variation`` (N·m/s, :func:`torque_total_variation`).
    """
    error = np.asarray(q_desired) - np.asarray(q)
    metrics = {
        "final_error_norm": float(np.linalg.norm(error[-1])),
        "max_error": float(np.abs(error).max()),
        "settling_time": settling_time(t, error, threshold),
    }
    metrics |= {f"steady_state_error_j{j + 1}": float(e) for j, e in enumerate(error[-1])}
    metrics["max_torque"] = float(np.abs(actuation).max())
    metrics["torque_total_variation"] = torque_total_variation(t, actuation)
    return metrics
