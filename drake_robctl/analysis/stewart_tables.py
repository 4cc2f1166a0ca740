r"""The tracking errors of document 002, Tables 1-2, and the other measures of an SPBM run.

Every function reads the signals of one run of the Fig. 5 scheme as a mapping of arrays
(the keys of :func:`~drake_robctl.schemes.stewart.spbm_signals`): ``t``, ``desired_pose``,
``pose`` (true), ``estimated_pose`` (forward kinematics from the LDTs),
``desired_leg_lengths``, ``leg_lengths``, ``leg_forces``, ``tension``, ``fk_iterations``,
``fk_converged`` and, when present, ``gap`` (closed-chain constraint gap) and
``kp_gains``/``kd_gains`` (N, 6, 6).  The errors are those of the tables: max and mean of
:math:`|e|`, :math:`e = \text{desired} - \text{actual}`, in inches, with the actual pose the
forward-kinematics estimate (what the paper recorded) and the leg errors from the LDTs;
the ``_loaded`` variants cover only the samples where the string carries load.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..kinematics.stewart import INCH

__all__ = ["PATH_ERROR_COLUMNS", "spbm_metrics", "run_metrics", "case_metrics"]

#: path kind -> the error columns of its table (name, pose column or ("leg", index))
PATH_ERROR_COLUMNS = {"vertical": ("z", "leg1"), "circle": ("x", "y", "z", "leg6"),
                      "hold": ("x", "y", "z")}


def _error_columns(signals: Mapping, path_kind: str) -> dict:
    if path_kind not in PATH_ERROR_COLUMNS:
        raise ValueError(f"path_kind must be one of {', '.join(PATH_ERROR_COLUMNS)}, "
                         f"got {path_kind!r}")
    e_pose = (signals["desired_pose"] - signals["estimated_pose"]) / INCH
    e_leg = (signals["desired_leg_lengths"] - signals["leg_lengths"]) / INCH
    cols = {}
    for k in PATH_ERROR_COLUMNS[path_kind]:
        cols[k] = e_leg[:, int(k[3:]) - 1] if k.startswith("leg") else e_pose[:, "xyz".index(k)]
    return cols


def spbm_metrics(signals: Mapping, path_kind: str) -> dict:
    """Tracking errors of Tables 1-2 in inches, and the run's health.

    Parameters
    ----------
    signals : mapping
        Arrays of one run (module docstring); ``tension``, ``gap``, ``kp_gains``,
        ``kd_gains`` are optional.
    path_kind : {"vertical", "circle", "hold"}

    Returns
    -------
    dict
        vertical: ``max_error_z_in``, ``avg_error_z_in``, ``max_error_leg1_in``,
        ``avg_error_leg1_in``; circle: ``max_error_{x,y,z}_in``, ``max_error_leg6_in`` and the
        ``avg_`` of each; hold: x, y, z.  The same with ``_loaded`` (e.g.
        ``max_error_z_loaded_in``) over the samples where the string carries load.  All also
        give ``max_fk_iterations``, ``fk_all_converged``, ``max_constraint_gap_m`` (if
        recorded) and, for the adaptive runs, the final mean diagonal gains
        ``final_kp_diag_mean``, ``final_kd_diag_mean``.
    """
    cols = _error_columns(signals, path_kind)
    n = len(signals["desired_pose"])
    loaded = np.asarray(signals.get("tension", np.zeros(n))) > 0.0
    m = {}
    for k, e in cols.items():
        m[f"max_error_{k}_in"] = float(np.max(np.abs(e)))
        m[f"avg_error_{k}_in"] = float(np.mean(np.abs(e)))
    if np.any(loaded):
        for k, e in cols.items():
            m[f"max_error_{k}_loaded_in"] = float(np.max(np.abs(e[loaded])))
            m[f"avg_error_{k}_loaded_in"] = float(np.mean(np.abs(e[loaded])))
    m["max_fk_iterations"] = int(np.max(signals["fk_iterations"]))
    m["fk_all_converged"] = bool(np.all(signals["fk_converged"] > 0.5))
    if "gap" in signals and len(signals["gap"]):
        m["max_constraint_gap_m"] = float(np.max(signals["gap"]))
    if "kp_gains" in signals:
        m["final_kp_diag_mean"] = float(np.mean(np.diagonal(signals["kp_gains"][-1])))
        m["final_kd_diag_mean"] = float(np.mean(np.diagonal(signals["kd_gains"][-1])))
    return m


def run_metrics(signals: Mapping, path, path_kind: str, kp0) -> dict:
    r"""Measures beyond the tables: FK accuracy, payload timing, steady state, radial error.

    Parameters
    ----------
    signals : mapping
        Arrays of one run (module docstring), with ``t``, ``pose``, ``tension``,
        ``leg_forces``.
    path : VerticalPath or CirclePath
        The run's path (dwell and travel time, circle centre and radius).
    path_kind : {"vertical", "circle"}
    kp0 : array_like (6, 6)
        :math:`K_p(0)`, for the ratio of the final adapted gains.

    Returns
    -------
    dict
        ``max_fk_position_error_in``, ``max_fk_orientation_error_rad``,
        ``max_true_error_z_in``, ``payload_on_time_s``, ``payload_off_time_s``,
        ``max_tension_n``, ``max_leg_force_n``, ``time_of_max_error_{z|x}_s``; vertical:
        ``steady_error_z_loaded_in`` (mean z error over the second half of the dwell at
        :math:`z_f` with the payload on, Figs. 8-9); circle: ``max_radial_error_in``,
        ``avg_radial_error_in``, ``max_radial_error_loaded_in``, ``max_error_xy_in``;
        adaptive: ``max_kp_diag``, ``min_kd_diag``, ``max_kd_diag``, ``final_kp_ratio``
        (mean final diagonal of :math:`K_p` over that of :math:`K_p(0)`).  NaN where a
        window is empty.
    """
    if path_kind not in ("vertical", "circle"):
        raise ValueError(f"path_kind must be 'vertical' or 'circle', got {path_kind!r}")
    t = signals["t"]
    m: dict = {}
    e_pose = (signals["desired_pose"] - signals["estimated_pose"]) / INCH
    fk_err = np.linalg.norm(signals["estimated_pose"][:, :3] - signals["pose"][:, :3],
                            axis=1) / INCH
    m["max_fk_position_error_in"] = float(fk_err.max())
    m["max_fk_orientation_error_rad"] = float(
        np.abs(signals["estimated_pose"][:, 3:] - signals["pose"][:, 3:]).max())
    m["max_true_error_z_in"] = float(
        np.abs(signals["desired_pose"][:, 2] - signals["pose"][:, 2]).max() / INCH)
    tension = signals["tension"]
    loaded = tension > 0.0
    m["payload_on_time_s"] = float(t[loaded][0]) if loaded.any() else float("nan")
    m["payload_off_time_s"] = float(t[loaded][-1]) if loaded.any() else float("nan")
    m["max_tension_n"] = float(tension.max())
    m["max_leg_force_n"] = float(np.abs(signals["leg_forces"]).max())
    key, col = ("z", 2) if path_kind == "vertical" else ("x", 0)
    m[f"time_of_max_error_{key}_s"] = float(t[np.argmax(np.abs(e_pose[:, col]))])
    if path_kind == "vertical":
        T = path.travel_time
        win = (t >= T + 0.5 * path.dwell) & (t <= T + path.dwell) & loaded
        m["steady_error_z_loaded_in"] = float(np.mean(e_pose[win, 2])) if win.any() \
            else float("nan")
    else:
        r = np.hypot(signals["estimated_pose"][:, 0] - path.center[0],
                     signals["estimated_pose"][:, 1] - path.center[1])
        dev = np.abs(r - path.radius) / INCH
        m["max_radial_error_in"] = float(dev.max())
        m["avg_radial_error_in"] = float(dev.mean())
        m["max_radial_error_loaded_in"] = float(dev[loaded].max()) if loaded.any() \
            else float("nan")
        m["max_error_xy_in"] = float(np.hypot(e_pose[:, 0], e_pose[:, 1]).max())
    if "kp_gains" in signals:
        kp = np.diagonal(signals["kp_gains"], axis1=1, axis2=2)
        kd = np.diagonal(signals["kd_gains"], axis1=1, axis2=2)
        m["max_kp_diag"] = float(kp.max())
        m["min_kd_diag"] = float(kd.min())
        m["max_kd_diag"] = float(kd.max())
        m["final_kp_ratio"] = float(np.mean(kp[-1]) / np.mean(np.diag(kp0)))
    return m


def case_metrics(signals: Mapping, path, path_kind: str, kp0) -> dict:
    """:func:`spbm_metrics` with NaN for the ``_loaded`` errors of a run that never carried
    the payload, then :func:`run_metrics`: every metric of a study case."""
    m = spbm_metrics(signals, path_kind)
    for k in PATH_ERROR_COLUMNS[path_kind]:
        for stat in ("max", "avg"):
            m.setdefault(f"{stat}_error_{k}_loaded_in", float("nan"))
    m.update(run_metrics(signals, path, path_kind, kp0))
    return m
