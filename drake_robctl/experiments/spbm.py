r"""Document 002 §5: fixed-gain versus MRAC adaptive PD on the Stewart platform (Tables 1-2).

Both study cases run the Fig. 5 scheme
(:func:`~drake_robctl.plants.stewart_scheme.build_spbm_diagram`): Cartesian trajectory
planner → SPBM inverse kinematics → leg PD → SAP ``MultibodyPlant`` with its six closed
chains ← payload, and the LDTs feeding the PD and the forward-kinematics observer.  The leg
forces are eq. (40),

.. math::

    \tau = K_p(t)\, q_e + K_d(t)\, \dot q_e, \qquad q_e = q_d - q,

with constant :math:`K_p = k_p I_6, K_d = k_d I_6` (``*-fixed``) or the adaptation law of
eqs. (76)-(77) started from them (``*-adaptive``),

.. math::

    K_p(t) = K_p(0) + \alpha_1\!\int_0^t (P_2 q_e + P_3 \dot q_e)\, q_e^T dt, \qquad
    K_d(t) = K_d(0) + \alpha_2\!\int_0^t (P_2 q_e + P_3 \dot q_e)\, \dot q_e^T dt,

:math:`P_2, P_3` from the reference model :math:`\omega = 10` rad/s, :math:`\zeta = 0.7`,
:math:`Q = 2 I_{12}` (computed, eq. 80).

* **Study case 1, vertical motion** (``spbm-vertical-*``, Table 1, Figs. 6-13): z from
  19.7 in up to 14.5 in at 0.4 in/s and back (:class:`~drake_robctl.planners.stewart_paths.
  VerticalPath`); a 15 lb block on a string leaves the table when the platform passes
  z = 17 in going up and is set down there going down
  (:class:`~drake_robctl.plants.stewart.StringPayload`).
* **Study case 2, circle** (``spbm-circle-*``, Table 2, Figs. 14-19): R = 3 in at
  ω = 0.350 rad/s (:class:`~drake_robctl.planners.stewart_paths.CirclePath`); the block's
  supports are removed 10 s after the start (:class:`~drake_robctl.plants.stewart.
  TimedPayload`).

The errors are those of the tables: max and mean of :math:`|e|`, e = desired − actual, with
the actual pose the forward-kinematics estimate from the LDT lengths (what the paper
recorded) and the leg errors from the LDTs, in inches
(:func:`~drake_robctl.plants.stewart_scheme.spbm_metrics`); the ``_loaded`` variants cover
only the samples where the string carries load.  ``spbm-tables`` runs the four cases
(reusing finished runs of them with the same parameters in the same output folder) and
draws Tables 1 and 2 with the paper's numbers beside the measured ones.

Reading of the paper and choices (see also the library modules):

* The paper prints no masses, no adaptation rates and no blend time of the circle; the
  library's documented defaults are used (:data:`~drake_robctl.plants.stewart_scheme.
  FIXED_GAINS` from its tuning procedure, :func:`~drake_robctl.plants.stewart_scheme.
  default_adaptation_rates`, :math:`t_1` = 11.1 s so that the circle is a quarter done at
  the payload step).
* Both controllers start at rest in the equilibrium of the initial PD gains holding the
  path's start pose against gravity.  Eq. (40) has no gravity term, so the platform sags
  under its own weight there (z error −0.21 in at the start of the vertical path, −0.26 in
  on the circle, whose start is 3 in off-centre): the adaptive controller's largest error is
  that initial sag, which its growing gains then remove (the ``_loaded`` metrics and
  ``time_of_max_error_*_s`` show it).
* Table 2's fixed-gain leg 6 maximum reads 0.6020 in the scanned table and 0.6620 in the
  text; :data:`PAPER_TABLE2` keeps the text's value (both are far above the adaptive 0.1952).
"""

from __future__ import annotations

import csv
import functools
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..atomic_io import atomic_write_text
from ..kinematics.stewart import INCH
from ..planners.stewart_paths import CirclePath, VerticalPath
from ..plants.stewart import add_stewart_platform, StewartPlatform
from ..plants.stewart_scheme import (FIXED_GAINS, build_spbm_diagram, default_adaptation_rates,
                                     run_spbm, spbm_metrics)
from .registry import (Claim, ClaimResult, Experiment, Parameter, claim_metric, get_experiment,
                       register, register_claim)
from .runner import is_up_to_date, load_result
from .schemes import BlockScheme, register_scheme

__all__ = ["PaperTable", "PAPER_TABLE1", "PAPER_TABLE2", "PAPER_STEADY_ERROR_Z_IN",
           "POUND", "VERTICAL_METRICS", "CIRCLE_METRICS", "SPBM_EXPERIMENTS", "TABLE_CASES",
           "vertical_path", "circle_path", "spbm_study", "stewart_positions",
           "paper_table_figure"]

POUND = 0.45359237
"""One pound (mass) in kilograms."""


# ---------------------------------------------------------------------------- paper data
@dataclass(frozen=True)
class PaperTable:
    """A table of document 002 with its printed values.

    Attributes
    ----------
    name : str
        ``"Table 1"`` or ``"Table 2"``.
    source : str
        Where the numbers are printed.
    caption : str
        The table's caption.
    rows : dict
        Metric name (a key of :func:`~drake_robctl.plants.stewart_scheme.spbm_metrics`) ->
        ``(fixed, adaptive)`` [in].
    labels : dict
        Metric name -> row label as in the paper.
    notes : str
        Reading notes (scan ambiguities).
    """

    name: str
    source: str
    caption: str
    rows: dict
    labels: dict
    notes: str = ""


PAPER_TABLE1 = PaperTable(
    name="Table 1",
    source="document 002 §5, study case 1, Table 1 (and the text before it)",
    caption="Errors for tracking the vertical motion",
    rows={"max_error_z_in": (0.4990, 0.1880), "avg_error_z_in": (0.3859, 0.0950),
          "max_error_leg1_in": (0.3593, 0.1796), "avg_error_leg1_in": (0.2073, 0.0361)},
    labels={"max_error_z_in": "z max [in]", "avg_error_z_in": "z avg [in]",
            "max_error_leg1_in": "l1 max [in]", "avg_error_leg1_in": "l1 avg [in]"})
"""Table 1 of document 002 (inches): (fixed, adaptive) per error."""

PAPER_TABLE2 = PaperTable(
    name="Table 2",
    source="document 002 §5, study case 2, Table 2 (and the text before it)",
    caption="Errors for tracking the circular motion",
    rows={"max_error_z_in": (0.2710, 0.1500), "avg_error_z_in": (0.1261, 0.0744),
          "max_error_y_in": (0.3490, 0.2530), "avg_error_y_in": (0.1391, 0.1060),
          "max_error_x_in": (0.4370, 0.2930), "avg_error_x_in": (0.1724, 0.0941),
          "max_error_leg6_in": (0.6620, 0.1952), "avg_error_leg6_in": (0.1733, 0.0790)},
    labels={"max_error_z_in": "z max [in]", "avg_error_z_in": "z avg [in]",
            "max_error_y_in": "y max [in]", "avg_error_y_in": "y avg [in]",
            "max_error_x_in": "x max [in]", "avg_error_x_in": "x avg [in]",
            "max_error_leg6_in": "l6 max [in]", "avg_error_leg6_in": "l6 avg [in]"},
    notes="l6 fixed max: 0.6620 in the text, 0.6020 in the scanned table; the text's value "
          "is kept")
"""Table 2 of document 002 (inches): (fixed, adaptive) per error."""

PAPER_STEADY_ERROR_Z_IN = {"fixed": -0.475, "adaptive": -0.056}
"""Steady-state z error under full payload (document 002 §5, Figs. 8-9, text) [in]."""

#: Contractual metrics of the experiments (issue 6).
VERTICAL_METRICS = ("max_error_z_in", "avg_error_z_in", "max_error_leg1_in",
                    "avg_error_leg1_in")
CIRCLE_METRICS = ("max_error_x_in", "max_error_y_in", "max_error_z_in", "max_error_leg6_in",
                  "avg_error_x_in", "avg_error_y_in", "avg_error_z_in", "avg_error_leg6_in")

#: experiment id -> (path kind, controller, paper table)
SPBM_EXPERIMENTS = {
    "spbm-vertical-fixed": ("vertical", "fixed", PAPER_TABLE1),
    "spbm-vertical-adaptive": ("vertical", "adaptive", PAPER_TABLE1),
    "spbm-circle-fixed": ("circle", "fixed", PAPER_TABLE2),
    "spbm-circle-adaptive": ("circle", "adaptive", PAPER_TABLE2),
}
TABLE_CASES = tuple(SPBM_EXPERIMENTS)
"""The four study-case experiments ``spbm-tables`` runs."""

_V = VerticalPath()
_C = CirclePath()


# ---------------------------------------------------------------------------- study
def vertical_path(params: dict) -> VerticalPath:
    """The study case 1 path from experiment parameters (inches and seconds)."""
    return VerticalPath(z0=params["z0_in"] * INCH, zf=params["zf_in"] * INCH,
                        speed=params["speed_in_s"] * INCH, dwell=params["dwell"],
                        end_hold=params["end_hold"])


def circle_path(params: dict) -> CirclePath:
    """The study case 2 path from experiment parameters (inches, rad/s, seconds)."""
    return CirclePath(radius=params["radius_in"] * INCH, angular_speed=params["angular_speed"],
                      accel_time=params["accel_time"], z=params["z_in"] * INCH,
                      end_hold=params["end_hold"])


def _nan_loaded(metrics: dict, keys) -> None:
    for k in keys:
        for stat in ("max", "avg"):
            metrics.setdefault(f"{stat}_error_{k}_loaded_in", float("nan"))


def _extra_metrics(res: dict, path, kind: str) -> dict:
    """Metrics beyond :func:`spbm_metrics`: FK accuracy, payload timing, steady state, radial."""
    t = res["t"]
    m: dict = {}
    e_pose = (res["desired_pose"] - res["estimated_pose"]) / INCH
    fk_err = np.linalg.norm(res["estimated_pose"][:, :3] - res["pose"][:, :3], axis=1) / INCH
    m["max_fk_position_error_in"] = float(fk_err.max())
    m["max_fk_orientation_error_rad"] = float(
        np.abs(res["estimated_pose"][:, 3:] - res["pose"][:, 3:]).max())
    m["max_true_error_z_in"] = float(np.abs(res["desired_pose"][:, 2] - res["pose"][:, 2]).max()
                                     / INCH)
    loaded = res["tension"] > 0.0
    m["payload_on_time_s"] = float(t[loaded][0]) if loaded.any() else float("nan")
    m["payload_off_time_s"] = float(t[loaded][-1]) if loaded.any() else float("nan")
    m["max_tension_n"] = float(res["tension"].max())
    m["max_leg_force_n"] = float(np.abs(res["leg_forces"]).max())
    key = "z" if kind == "vertical" else "x"
    col = 2 if kind == "vertical" else 0
    m[f"time_of_max_error_{key}_s"] = float(t[np.argmax(np.abs(e_pose[:, col]))])
    if kind == "vertical":
        # steady state under full payload: second half of the dwell at z_f (Figs. 8-9)
        T = path.travel_time
        win = (t >= T + 0.5 * path.dwell) & (t <= T + path.dwell) & loaded
        m["steady_error_z_loaded_in"] = float(np.mean(e_pose[win, 2])) if win.any() \
            else float("nan")
    else:
        r = np.hypot(res["estimated_pose"][:, 0] - path.center[0],
                     res["estimated_pose"][:, 1] - path.center[1])
        dev = np.abs(r - path.radius) / INCH
        m["max_radial_error_in"] = float(dev.max())
        m["avg_radial_error_in"] = float(dev.mean())
        m["max_radial_error_loaded_in"] = float(dev[loaded].max()) if loaded.any() \
            else float("nan")
        m["max_error_xy_in"] = float(np.hypot(e_pose[:, 0], e_pose[:, 1]).max())
    if "kp_gains" in res:
        kp = np.diagonal(res["kp_gains"], axis1=1, axis2=2)
        kd = np.diagonal(res["kd_gains"], axis1=1, axis2=2)
        m["max_kp_diag"] = float(kp.max())
        m["min_kd_diag"] = float(kd.min())
        m["max_kd_diag"] = float(kd.max())
        m["final_kp_ratio"] = float(np.mean(kp[-1]) / np.mean(np.diag(res["kp0"])))
    return m


def spbm_study(kind: str, controller: str, params: dict) -> dict:
    """Run one study case with experiment parameters and compute its metrics.

    Parameters
    ----------
    kind : {"vertical", "circle"}
    controller : {"fixed", "adaptive"}
    params : dict
        Resolved parameters of the matching ``spbm-*`` experiment.

    Returns
    -------
    dict
        ``result`` (the arrays of :func:`~drake_robctl.plants.stewart_scheme.run_spbm`),
        ``path``, ``metrics`` and, if adaptive, ``alphas`` (α1, α2).
    """
    if kind not in ("vertical", "circle"):
        raise ValueError(f"kind must be 'vertical' or 'circle', got {kind!r}")
    path = vertical_path(params) if kind == "vertical" else circle_path(params)
    mass = params["payload_mass_lb"] * POUND
    kw = dict(kp=params["kp"], kd=params["kd"], time_step=params["time_step"],
              log_period=params["log_period"], payload=mass > 0.0)
    if mass > 0.0:
        kw["payload_mass"] = mass
    if kind == "vertical":
        kw.update(lift_height=params["lift_height_in"] * INCH,
                  string_stiffness=params["string_stiffness"])
    else:
        kw.update(load_time=params["load_time"])
    alphas = None
    if controller == "adaptive":
        a1, a2 = default_adaptation_rates(params["kp"], params["kd"])
        s = params["adaptation_rate_scale"]
        alphas = (s * a1, s * a2)
        kw.update(alpha1=alphas[0], alpha2=alphas[1])
    res = run_spbm(controller, path, params["duration"], start=params["start"], **kw)
    metrics = spbm_metrics(res)
    _nan_loaded(metrics, ("z", "leg1") if kind == "vertical" else ("x", "y", "z", "leg6"))
    metrics.update(_extra_metrics(res, path, kind))
    if alphas is not None:
        metrics["alpha1"], metrics["alpha2"] = alphas
    return {"result": res, "path": path, "metrics": metrics, "alphas": alphas}


# ---------------------------------------------------------------------------- animation
@functools.lru_cache(maxsize=2)
def _position_map(time_step: float):
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    plant, _ = add_stewart_platform(builder, time_step=time_step, visual=False)
    return plant, StewartPlatform(plant), plant.CreateDefaultContext()


def stewart_positions(poses, time_step: float = 1e-3) -> np.ndarray:
    """Plant positions (N, 25) of the SPBM for platform poses (N, 6).

    Each row is the constraint-consistent state of
    :meth:`~drake_robctl.plants.stewart.StewartPlatform.set_pose` (leg lengths from the IK,
    universal-joint angles from the leg directions): the plant state of a run, whose
    constraint gaps stay below 1e-7 m, up to those gaps.
    """
    plant, platform, ctx = _position_map(float(time_step))
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    q = np.empty((poses.shape[0], plant.num_positions()))
    for k, a in enumerate(poses):
        platform.set_pose(ctx, a)
        q[k] = plant.GetPositions(ctx)
    return q


def _animate(ctx, res: dict, path, params: dict, kind: str) -> None:
    if not ctx.animate:
        return
    from pydrake.geometry import Box, Rgba
    from pydrake.math import RigidTransform

    from ..visualization.animation import animation_html

    t = res["t"]
    fps = min(20.0, 600.0 / max(float(t[-1] - t[0]), 1e-9))
    step = max(1, int(round(1.0 / (fps * params["log_period"]))))
    idx = np.unique(np.r_[np.arange(0, len(t), step), len(t) - 1])
    tk, poses = t[idx], res["pose"][idx]
    q = stewart_positions(poses, params["time_step"])
    _, platform, _ = _position_map(float(params["time_step"]))
    X_WB = platform.X_WB
    tq = np.linspace(0.0, path.duration, 400)
    line_B = path.evaluate(tq)[0][:, :3]
    line_W = np.array([X_WB @ p for p in line_B]).T
    tension = res["tension"][idx]
    weight = max(float(res["tension"].max()), 1e-12)
    string = 0.25                                  # string length [m], illustration only
    z_table = (params["lift_height_in"] * INCH if kind == "vertical" else None)

    def setup(meshcat):
        meshcat.SetLine("spbm/desired_path", np.asfortranarray(line_W), 2.0,
                        Rgba(0.1, 0.4, 0.9, 1.0))
        if params["payload_mass_lb"] > 0.0:
            meshcat.SetObject("spbm/payload", Box(0.12, 0.12, 0.12), Rgba(0.55, 0.55, 0.55, 1.0))

    def on_frame(meshcat, tf, k):
        if params["payload_mass_lb"] <= 0.0:
            return
        j = min(int(np.searchsorted(tk - tk[0], tf)), len(tk) - 1)
        p = poses[j, :3].copy()
        if kind == "vertical":
            p[2] = min(p[2], z_table) + string       # on the table until the string is taut
        else:
            p[2] = p[2] + string + (0.0 if tension[j] >= weight else 0.02)   # on its supports
        meshcat.SetTransform("spbm/payload", RigidTransform(X_WB @ p), time_in_recording=tf)

    html = animation_html(lambda b: add_stewart_platform(b, time_step=params["time_step"]),
                          tk, q, fps=fps, setup=setup, on_frame=on_frame)
    ctx.save_html("animation", html)


# ---------------------------------------------------------------------------- figures
def _loaded_spans(ax, t, tension) -> None:
    on = tension > 0.0
    if not on.any():
        return
    edges = np.flatnonzero(np.diff(np.r_[0, on.astype(int), 0]))
    for a, b in zip(edges[::2], edges[1::2]):
        ax.axvspan(t[a], t[b - 1], color="tab:orange", alpha=0.12, lw=0)


def _tracking_figure(t, desired, actual, tension, ylabel, title):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.0, 3.6))
    _loaded_spans(ax, t, tension)
    ax.plot(t, desired, "--", color="k", lw=1.2, label="desired")
    ax.plot(t, actual, "-", color="tab:blue", lw=1.3, label="actual (FK from LDTs)")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8, title="shaded: payload on", title_fontsize=8)
    fig.tight_layout()
    return fig


def _error_figure(t, error, tension, ylabel, title, reference=None):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.0, 3.2))
    _loaded_spans(ax, t, tension)
    ax.plot(t, error, color="tab:red", lw=1.2)
    ax.axhline(0.0, color="k", lw=0.6)
    if reference is not None:
        ax.axhline(reference[0], color="0.3", ls=":", lw=1.0, label=reference[1])
        ax.legend(fontsize=8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def _common_figures(ctx, res, label) -> None:
    import matplotlib.pyplot as plt

    t = res["t"]
    fig, ax = plt.subplots(figsize=(7.0, 3.0))
    ax.plot(t, res["tension"], color="tab:orange")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("string tension (N)")
    sec = ax.secondary_yaxis("right", functions=(lambda f: f / (POUND * 9.81),
                                                 lambda lb: lb * POUND * 9.81))
    sec.set_ylabel("(lbf)")
    ax.set_title(f"payload, {label}")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    ctx.save_figure(fig, "payload", "String tension: the payload step seen by the platform")
    fig, ax = plt.subplots(figsize=(7.0, 3.4))
    _loaded_spans(ax, t, res["tension"])
    for i in range(6):
        ax.plot(t, res["leg_forces"][:, i], lw=1.0, label=f"leg {i + 1}")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("leg force τ (N)")
    ax.set_title(f"actuator forces, {label}")
    ax.grid(alpha=0.3)
    ax.legend(ncol=6, fontsize=7)
    fig.tight_layout()
    ctx.save_figure(fig, "leg_forces", "Leg forces of eq. (40)")
    if "kp_gains" in res:
        fig, axes = plt.subplots(2, 1, figsize=(7.0, 5.2), sharex=True)
        kp = np.diagonal(res["kp_gains"], axis1=1, axis2=2)
        kd = np.diagonal(res["kd_gains"], axis1=1, axis2=2)
        for ax, g, name in ((axes[0], kp, "Kp,ii (N/m)"), (axes[1], kd, "Kd,ii (N·s/m)")):
            _loaded_spans(ax, t, res["tension"])
            for i in range(6):
                ax.plot(t, g[:, i], lw=1.0, label=f"leg {i + 1}")
            ax.set_ylabel(name)
            ax.grid(alpha=0.3)
        axes[0].legend(ncol=6, fontsize=7)
        axes[0].set_title(f"adapted gains (diagonal of Kp, Kd; eqs. 76-77), {label}")
        axes[1].set_xlabel("time (s)")
        fig.tight_layout()
        ctx.save_figure(fig, "gains", "Diagonal of the adapted Kp(t) and Kd(t)")
    fig, ax = plt.subplots(figsize=(7.0, 3.0))
    ax.semilogy(res["gap_t"], np.maximum(res["gap"], 1e-16))
    ax.set_xlabel("time (s)")
    ax.set_ylabel("largest leg-tip gap (m)")
    ax.set_title("closed-chain constraint gap (SAP ball constraints)")
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    ctx.save_figure(fig, "constraint_gap", "Distance between each rod tip and its platform joint")


def _vertical_figures(ctx, res, path, controller, label) -> None:
    t, ten = res["t"], res["tension"]
    n = "7" if controller == "adaptive" else "6"
    ctx.save_figure(_tracking_figure(t, res["desired_pose"][:, 2] / INCH,
                                     res["estimated_pose"][:, 2] / INCH, ten,
                                     "z (in)  [{B} points down: up = smaller z]",
                                     f"vertical position, {label}"),
                    "z_tracking", f"Desired and actual z(t) (paper Fig. {n})")
    ez = (res["desired_pose"][:, 2] - res["estimated_pose"][:, 2]) / INCH
    ref = PAPER_STEADY_ERROR_Z_IN[controller]
    ctx.save_figure(_error_figure(t, ez, ten, "z error z_d − z (in)", f"z error, {label}",
                                  (ref, f"paper's loaded steady state {ref:+.3f} in")),
                    "z_error", f"z tracking error (paper Fig. {'9' if n == '7' else '8'})")
    ctx.save_figure(_tracking_figure(t, res["desired_leg_lengths"][:, 0] / INCH,
                                     res["leg_lengths"][:, 0] / INCH, ten, "l1 (in)",
                                     f"length of actuator 1, {label}"),
                    "leg1_tracking", "Desired and actual length of actuator 1 (paper Figs. "
                    + ("11)" if n == "7" else "10)"))
    el = (res["desired_leg_lengths"][:, 0] - res["leg_lengths"][:, 0]) / INCH
    ctx.save_figure(_error_figure(t, el, ten, "l1 error (in)", f"actuator 1 error, {label}"),
                    "leg1_error", "Actuator 1 length error (paper Figs. "
                    + ("13)" if n == "7" else "12)"))


def _circle_figures(ctx, res, path, label) -> None:
    import matplotlib.pyplot as plt

    t, ten = res["t"], res["tension"]
    d, a = res["desired_pose"] / INCH, res["estimated_pose"] / INCH
    fig, ax = plt.subplots(figsize=(5.2, 5.2))
    ax.plot(d[:, 0], d[:, 1], "--", color="k", lw=1.2, label="desired")
    ax.plot(a[:, 0], a[:, 1], "-", color="tab:blue", lw=1.2, label="actual (FK from LDTs)")
    on = np.flatnonzero(ten > 0.0)
    if on.size:
        ax.plot(a[on[0], 0], a[on[0], 1], "o", color="tab:orange", label="payload on")
    ax.plot(a[0, 0], a[0, 1], "s", color="tab:green", ms=5, label="start")
    ax.set_aspect("equal")
    ax.set_xlabel("x (in)")
    ax.set_ylabel("y (in)")
    ax.set_title(f"x-y path, {label}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    ctx.save_figure(fig, "xy_path", "Desired and actual motion in the x-y plane (paper Fig. 14)")
    fig, axes = plt.subplots(4, 1, figsize=(7.0, 8.0), sharex=True)
    e = d - a
    for ax, (j, name) in zip(axes, ((2, "z"), (1, "y"), (0, "x"))):
        _loaded_spans(ax, t, ten)
        ax.plot(t, e[:, j], color="tab:red", lw=1.1)
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_ylabel(f"{name} error (in)")
        ax.grid(alpha=0.3)
    r = np.hypot(a[:, 0] - path.center[0] / INCH, a[:, 1] - path.center[1] / INCH)
    _loaded_spans(axes[3], t, ten)
    axes[3].plot(t, r - path.radius / INCH, color="tab:purple", lw=1.1)
    axes[3].axhline(0.0, color="k", lw=0.6)
    axes[3].set_ylabel("radius − R (in)")
    axes[3].grid(alpha=0.3)
    axes[0].set_title(f"tracking errors (desired − actual), {label}")
    axes[3].set_xlabel("time (s)")
    fig.tight_layout()
    ctx.save_figure(fig, "errors_xyz", "Errors of z(t), y(t), x(t) (paper Figs. 15-17) and the "
                    "radial deviation from the circle")
    ctx.save_figure(_tracking_figure(t, res["desired_leg_lengths"][:, 5] / INCH,
                                     res["leg_lengths"][:, 5] / INCH, ten, "l6 (in)",
                                     f"length of actuator 6, {label}"),
                    "leg6_tracking", "Desired and actual length of actuator 6 (paper Fig. 18)")
    el = (res["desired_leg_lengths"][:, 5] - res["leg_lengths"][:, 5]) / INCH
    ctx.save_figure(_error_figure(t, el, ten, "l6 error (in)", f"actuator 6 error, {label}"),
                    "leg6_error", "Actuator 6 length error (paper Fig. 19)")


def _fmt(v) -> str:
    return "—" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.4f}"


def paper_table_figure(table: PaperTable, measured: dict, *, title: str | None = None):
    """Matplotlib table: the paper's numbers beside the measured ones.

    Parameters
    ----------
    table : PaperTable
    measured : dict
        Column label -> metrics dict (e.g. ``{"fixed": m_fixed, "adaptive": m_adaptive}``);
        each column shows ``metrics[row]``, and a ``"... (loaded)"`` column is added for every
        column whose metrics have the ``_loaded`` variants.

    Returns
    -------
    Figure
    """
    import matplotlib.pyplot as plt

    cols = ["paper fixed", "paper adaptive"]
    cells = {k: [_fmt(f), _fmt(a)] for k, (f, a) in table.rows.items()}
    for lab, m in measured.items():
        cols.append(f"measured {lab}")
        for k in table.rows:
            cells[k].append(_fmt(m.get(k)))
    for lab, m in measured.items():
        if any(k.replace("_in", "_loaded_in") in m for k in table.rows):
            cols.append(f"measured {lab}\n(payload on)")
            for k in table.rows:
                cells[k].append(_fmt(m.get(k.replace("_in", "_loaded_in"))))
    rows = list(table.rows)
    fig, ax = plt.subplots(figsize=(1.6 + 1.35 * len(cols), 0.9 + 0.36 * len(rows)))
    ax.axis("off")
    tab = ax.table(cellText=[cells[k] for k in rows], rowLabels=[table.labels[k] for k in rows],
                   colLabels=cols, loc="center", cellLoc="center")
    tab.auto_set_font_size(False)
    tab.set_fontsize(8.5)
    tab.scale(1.0, 1.5)
    for (r, c), cell in tab.get_celld().items():
        if r == 0:
            cell.set_height(cell.get_height() * 1.6)
            cell.set_facecolor("#e8e8e8")
        elif c in (0, 1):
            cell.set_facecolor("#f6f1e4")
    ax.set_title(title or f"{table.name}: {table.caption.lower()} (paper vs measured)",
                 fontsize=10)
    if table.notes:
        fig.text(0.01, 0.01, table.notes, fontsize=7, color="0.3")
    return fig


# ---------------------------------------------------------------------------- experiments
def _label(controller: str, params: dict) -> str:
    s = "fixed-gain PD" if controller == "fixed" else "adaptive PD (MRAC)"
    if controller == "adaptive" and params["adaptation_rate_scale"] != 1.0:
        s += f", α × {params['adaptation_rate_scale']:g}"
    if params["payload_mass_lb"] != 15.0:
        s += f", payload {params['payload_mass_lb']:g} lb"
    return s


def _case_run(exp_id: str):
    kind, controller, table = SPBM_EXPERIMENTS[exp_id]

    def run(params, ctx):
        study = spbm_study(kind, controller, params)
        res, path = study["result"], study["path"]
        sig = dict(t=res["t"], desired_pose=res["desired_pose"], pose=res["pose"],
                   estimated_pose=res["estimated_pose"],
                   desired_leg_lengths=res["desired_leg_lengths"],
                   leg_lengths=res["leg_lengths"], leg_rates=res["leg_rates"],
                   leg_forces=res["leg_forces"], tension=res["tension"],
                   fk_iterations=res["fk_iterations"], gap_t=res["gap_t"], gap=res["gap"])
        if "kp_gains" in res:
            sig.update(kp_diag=np.diagonal(res["kp_gains"], axis1=1, axis2=2),
                       kd_diag=np.diagonal(res["kd_gains"], axis1=1, axis2=2),
                       kp_final=res["kp_gains"][-1], kd_final=res["kd_gains"][-1])
        ctx.save_signals("signals", **sig)
        if ctx.plots:
            label = _label(controller, params)
            if kind == "vertical":
                _vertical_figures(ctx, res, path, controller, label)
            else:
                _circle_figures(ctx, res, path, label)
            _common_figures(ctx, res, label)
            fig = paper_table_figure(table, {controller: study["metrics"]},
                                     title=f"{table.name} ({kind}): paper vs this {controller} run")
            ctx.save_figure(fig, "table", f"{table.name}: the paper's values beside this run's")
        _animate(ctx, res, path, params, kind)
        return study["metrics"]

    return run


def _common_parameters(kind: str, controller: str) -> tuple[Parameter, ...]:
    full = round((_V if kind == "vertical" else _C).duration, 9)
    ps = [
        Parameter("duration", full, "s", f"simulated time (default: the whole path, {full:.2f} s)",
                  low=1e-3),
        Parameter("payload_mass_lb", 15.0, "lb", "payload block mass (0: no payload)", low=0.0,
                  high=100.0),
        Parameter("kp", float(FIXED_GAINS[0]), "N/m",
                  "proportional gain Kp = kp·I" + (" (Kp(0) of the adaptation)"
                                                    if controller == "adaptive" else ""),
                  low=1e-6),
        Parameter("kd", float(FIXED_GAINS[1]), "N·s/m",
                  "derivative gain Kd = kd·I" + (" (Kd(0))" if controller == "adaptive" else ""),
                  low=1e-6),
    ]
    if controller == "adaptive":
        ps.append(Parameter("adaptation_rate_scale", 1.0, "",
                            "α1, α2 = scale × the library's default rates (a sustained 1 mm "
                            "error adds Kp(0) per second)", low=1e-6, high=1e6))
    if kind == "vertical":
        ps += [
            Parameter("lift_height_in", 17.0, "in", "z where the string lifts the block", low=1.0),
            Parameter("string_stiffness", 2.0e4, "N/m", "string stiffness", low=1.0),
            Parameter("z0_in", round(_V.z0 / INCH, 9), "in", "start (and end) height z0 in {B}",
                      low=1.0),
            Parameter("zf_in", round(_V.zf / INCH, 9), "in", "turn-around height zf in {B}",
                      low=1.0),
            Parameter("speed_in_s", round(_V.speed / INCH, 9), "in/s", "cruise speed v", low=1e-3),
            Parameter("dwell", _V.dwell, "s", "rest at zf before the way back", low=0.0),
            Parameter("end_hold", _V.end_hold, "s", "rest at the end", low=0.0),
        ]
    else:
        ps += [
            Parameter("load_time", 10.0, "s", "time the block's supports are removed", low=0.0),
            Parameter("radius_in", round(_C.radius / INCH, 9), "in", "circle radius R", low=0.01),
            Parameter("angular_speed", _C.angular_speed, "rad/s", "cruise angular speed ω",
                      low=1e-3),
            Parameter("accel_time", round(_C.accel_time, 9), "s",
                      "acceleration time t1 (not printed; default: a quarter circle at 10 s)",
                      low=1e-3),
            Parameter("z_in", round(_C.z / INCH, 9), "in", "height of the circle in {B}", low=1.0),
            Parameter("end_hold", _C.end_hold, "s", "rest at the end", low=0.0),
        ]
    ps += [
        Parameter("start", "equilibrium", "",
                  "initial state: rest at the equilibrium of the initial PD gains, or at the "
                  "desired start pose", choices=("equilibrium", "desired")),
        Parameter("time_step", 1e-3, "s", "SAP plant step (also the FK and adaptation period)",
                  low=1e-4, high=5e-3),
        Parameter("log_period", 0.01, "s", "logger period", low=1e-3, high=0.1),
    ]
    return tuple(ps)


_TITLES = {
    "spbm-vertical-fixed": "SPBM vertical motion with a payload step, fixed-gain PD",
    "spbm-vertical-adaptive": "SPBM vertical motion with a payload step, MRAC adaptive PD",
    "spbm-circle-fixed": "SPBM circular motion with a payload step, fixed-gain PD",
    "spbm-circle-adaptive": "SPBM circular motion with a payload step, MRAC adaptive PD",
}

for _id, (_kind, _ctrl, _table) in SPBM_EXPERIMENTS.items():
    _figs = "Figs. 6-13" if _kind == "vertical" else "Figs. 14-19"
    register(Experiment(
        id=_id, title=_TITLES[_id], source=f"002 §5, {_table.name}, {_figs}",
        description=(
            ("Study case 1: z from 19.7 in up to 14.5 in at 0.4 in/s and back; a 15 lb block on a "
             "string is lifted off the table at z = 17 in and set down there. "
             if _kind == "vertical" else
             "Study case 2: a 3 in circle at 0.35 rad/s; the 15 lb block's supports are removed "
             "at 10 s. ")
            + ("Leg PD of eq. (40) with constant gains (FIXED_GAINS, tuned on the unloaded "
               "vertical path). " if _ctrl == "fixed" else
               "Leg PD of eq. (40) with the gains adapted by eqs. (76)-(77) from the fixed "
               "gains (reference model ω = 10 rad/s, ζ = 0.7, Q = 2 I12). ")
            + "Fig. 5 scheme on the SAP plant with its six closed chains; errors in inches of "
              "the FK estimate from the LDTs (max/avg of |e|, all samples and payload-on only)."),
        parameters=_common_parameters(_kind, _ctrl), run=_case_run(_id),
        metrics=VERTICAL_METRICS if _kind == "vertical" else CIRCLE_METRICS))


# ---------------------------------------------------------------------------- spbm-tables
def _case_overrides(exp_id: str, params: dict) -> dict:
    names = {p.name for p in get_experiment(exp_id).parameters}
    over = {k: params[k] for k in ("payload_mass_lb", "kp", "kd", "adaptation_rate_scale")
            if k in names}
    if params["duration"] > 0.0:
        over["duration"] = params["duration"]
    return over


def _tables_run(params, ctx):
    out = Path(ctx.out_dir).parent        # the runner stages each run inside its ``out`` folder
    measured, reused = {}, {}
    for exp_id in TABLE_CASES:
        kind, controller, _ = SPBM_EXPERIMENTS[exp_id]
        case = get_experiment(exp_id).resolve(_case_overrides(exp_id, params))
        if params["reuse_runs"] and is_up_to_date(exp_id, case, out):
            measured[exp_id] = load_result(exp_id, out).metrics
            reused[exp_id] = True
        else:
            measured[exp_id] = spbm_study(kind, controller, case)["metrics"]
            reused[exp_id] = False
    doc = {"units": "in", "paper_note": {"Table 2": PAPER_TABLE2.notes}, "tables": {},
           "reused_runs": reused}
    rows_csv = []
    metrics = {}
    for table, kind in ((PAPER_TABLE1, "vertical"), (PAPER_TABLE2, "circle")):
        mf, ma = measured[f"spbm-{kind}-fixed"], measured[f"spbm-{kind}-adaptive"]
        entry = {}
        for k, (pf, pa) in table.rows.items():
            kl = k.replace("_in", "_loaded_in")
            row = {"paper_fixed": pf, "paper_adaptive": pa,
                   "measured_fixed": mf.get(k), "measured_adaptive": ma.get(k),
                   "measured_fixed_loaded": mf.get(kl), "measured_adaptive_loaded": ma.get(kl)}
            entry[table.labels[k]] = row
            rows_csv.append({"table": table.name, "error": table.labels[k], **row})
            for c in ("fixed", "adaptive"):
                metrics[f"{kind}_{c}_{k}"] = row[f"measured_{c}"]
                metrics[f"{kind}_{c}_{kl}"] = row[f"measured_{c}_loaded"]
        doc["tables"][table.name] = entry
        if ctx.plots:
            ctx.save_figure(paper_table_figure(table, {"fixed": mf, "adaptive": ma}),
                            "table1" if table is PAPER_TABLE1 else "table2",
                            f"{table.name} ({table.caption.lower()}): the paper's numbers beside "
                            "the measured ones (inches)")
    ctx.save_json("tables", doc)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows_csv[0]))
    w.writeheader()
    for r in rows_csv:
        w.writerow({k: ("" if v is None else v) for k, v in r.items()})
    atomic_write_text(ctx.path("tables.csv"), buf.getvalue())
    ctx.files.append("tables.csv")
    metrics["reused_runs"] = float(sum(reused.values()))
    return metrics


_TABLE_METRICS = tuple(f"{kind}_{c}_{k}" for table, kind in ((PAPER_TABLE1, "vertical"),
                                                             (PAPER_TABLE2, "circle"))
                       for k in table.rows for c in ("fixed", "adaptive"))

register(Experiment(
    id="spbm-tables", title="SPBM Tables 1-2: paper vs measured, fixed and adaptive PD",
    source="002 §5, Tables 1-2",
    description=("Runs the four study cases (spbm-vertical-fixed/-adaptive, "
                 "spbm-circle-fixed/-adaptive) with their defaults and the parameters below — "
                 "reusing a finished run of a case with exactly these parameters in the same "
                 "output folder — and draws Tables 1 and 2 with the paper's fixed and adaptive "
                 "errors beside the measured ones (all samples and payload-on only); also "
                 "tables.json and tables.csv."),
    parameters=(
        Parameter("duration", 0.0, "s", "simulated time of every case (0: each case's whole "
                  "path, 36.2 s vertical and 31.1 s circle)", low=0.0),
        Parameter("payload_mass_lb", 15.0, "lb", "payload block mass (0: no payload)", low=0.0,
                  high=100.0),
        Parameter("kp", float(FIXED_GAINS[0]), "N/m", "fixed gain / Kp(0): Kp = kp·I", low=1e-6),
        Parameter("kd", float(FIXED_GAINS[1]), "N·s/m", "fixed gain / Kd(0): Kd = kd·I",
                  low=1e-6),
        Parameter("adaptation_rate_scale", 1.0, "", "α1, α2 = scale × the default rates",
                  low=1e-6, high=1e6),
        Parameter("reuse_runs", True, "", "reuse finished case runs with the same parameters "
                  "found in the output folder"),
    ),
    run=_tables_run, metrics=_TABLE_METRICS))


# ---------------------------------------------------------------------------- claims
def _judge_vertical(m) -> ClaimResult:
    f, a = m["spbm-vertical-fixed"], m["spbm-vertical-adaptive"]
    zf, za = claim_metric(f, "max_error_z_in"), claim_metric(a, "max_error_z_in")
    lf, la = claim_metric(f, "max_error_z_loaded_in"), claim_metric(a, "max_error_z_loaded_in")
    gf, ga = claim_metric(f, "avg_error_z_loaded_in"), claim_metric(a, "avg_error_z_loaded_in")
    ta = claim_metric(a, "time_of_max_error_z_s")
    holds = bool(math.isfinite(zf) and math.isfinite(za) and za <= 0.5 * zf)
    return ClaimResult(
        f"max |z error| {za:.3f} in (adaptive) vs {zf:.3f} in (fixed), ratio {za / zf:.2f} "
        f"(criterion ≤ 0.5; the adaptive maximum is at t = {ta:.2f} s); with the payload on: "
        f"max {la:.3f} vs {lf:.3f} in (ratio {la / lf:.2f}), mean {ga:.3f} vs {gf:.3f} in",
        holds)


register_claim(Claim(
    id="spbm-vertical-adaptive-beats-fixed", source="002 Tables 1-2",
    text="adaptive PD beats fixed PD under payload steps: vertical z max error 0.188 vs 0.499 in "
         "(judged: adaptive max |z error| ≤ half the fixed one, over the whole run)",
    paper_value="max |z error| 0.1880 in (adaptive) vs 0.4990 in (fixed), Table 1",
    experiments=("spbm-vertical-fixed", "spbm-vertical-adaptive"), evaluate=_judge_vertical))


def _judge_circle(m) -> ClaimResult:
    f, a = m["spbm-circle-fixed"], m["spbm-circle-adaptive"]
    xf, xa = claim_metric(f, "max_error_x_in"), claim_metric(a, "max_error_x_in")
    lf, la = claim_metric(f, "max_error_x_loaded_in"), claim_metric(a, "max_error_x_loaded_in")
    rf, ra = claim_metric(f, "max_radial_error_loaded_in"), claim_metric(a, "max_radial_error_loaded_in")
    return ClaimResult(
        f"max |x error| {xa:.3f} in (adaptive) vs {xf:.3f} in (fixed); payload on: "
        f"{la:.3f} vs {lf:.3f} in; largest radial deviation from the circle with the payload "
        f"on {ra:.3f} vs {rf:.3f} in",
        bool(math.isfinite(xf) and math.isfinite(xa) and xa < xf))


register_claim(Claim(
    id="spbm-circle-adaptive-stays-on-circle", source="002 Tables 1-2",
    text="circle: adaptive stays on the circle where the fixed one drifts (x 0.293 vs 0.437 in) "
         "(judged: adaptive max |x error| < fixed)",
    paper_value="max |x error| 0.2930 in (adaptive) vs 0.4370 in (fixed), Table 2",
    experiments=("spbm-circle-fixed", "spbm-circle-adaptive"), evaluate=_judge_circle))


def _judge_off_track(m) -> ClaimResult:
    f, a = m["spbm-circle-fixed"], m["spbm-circle-adaptive"]
    rf, ra = claim_metric(f, "max_radial_error_loaded_in"), claim_metric(a, "max_radial_error_loaded_in")
    return ClaimResult(
        f"largest radial deviation with the payload on: {rf:.3f} in (fixed) vs {ra:.3f} in "
        f"(adaptive), R = 3 in",
        bool(math.isfinite(rf) and math.isfinite(ra) and rf >= 0.5 and ra < rf))


register_claim(Claim(
    id="spbm-circle-fixed-off-track", source="002 §5 (Fig. 14)",
    text="after the payload step the fixed-gain controller degrades and gets totally off-track "
         "after half of the circle, while the adaptive one stays close to it (judged: fixed "
         "radial deviation ≥ 0.5 in with the payload on, adaptive smaller)",
    paper_value="fixed: 'totally off-track' after half the circle; adaptive: 'relatively small "
                "deviation'",
    experiments=("spbm-circle-fixed", "spbm-circle-adaptive"), evaluate=_judge_off_track))


def _judge_steady(m) -> ClaimResult:
    sf = claim_metric(m["spbm-vertical-fixed"], "steady_error_z_loaded_in")
    sa = claim_metric(m["spbm-vertical-adaptive"], "steady_error_z_loaded_in")
    if not (math.isfinite(sf) and math.isfinite(sa)):
        return ClaimResult("no loaded dwell at zf in these runs (too short): not judged", False)
    return ClaimResult(
        f"mean z error over the second half of the dwell at zf with the payload on: "
        f"{sf:+.3f} in (fixed) vs {sa:+.3f} in (adaptive)", bool(abs(sa) <= 0.25 * abs(sf)))


register_claim(Claim(
    id="spbm-vertical-steady-state", source="002 §5 (Figs. 8-9)",
    text="under full payload the fixed gains leave a steady-state z error; the adaptive gains "
         "reduce it to a small fraction (judged: |adaptive| ≤ ¼ |fixed|)",
    paper_value=f"{PAPER_STEADY_ERROR_Z_IN['fixed']:+.3f} in (fixed) vs "
                f"{PAPER_STEADY_ERROR_Z_IN['adaptive']:+.3f} in (adaptive)",
    experiments=("spbm-vertical-fixed", "spbm-vertical-adaptive"), evaluate=_judge_steady))


def _pair_judge(kind: str, key: str):
    def judge(m) -> ClaimResult:
        f, a = claim_metric(m[f"spbm-{kind}-fixed"], key), claim_metric(m[f"spbm-{kind}-adaptive"], key)
        kl = key.replace("_in", "_loaded_in")
        lf, la = claim_metric(m[f"spbm-{kind}-fixed"], kl), claim_metric(m[f"spbm-{kind}-adaptive"], kl)
        return ClaimResult(f"{a:.4f} in (adaptive) vs {f:.4f} in (fixed); payload on: "
                           f"{la:.4f} vs {lf:.4f} in",
                           bool(math.isfinite(f) and math.isfinite(a) and a < f))
    return judge


for _table, _kind in ((PAPER_TABLE1, "vertical"), (PAPER_TABLE2, "circle")):
    for _key, (_pf, _pa) in _table.rows.items():
        _lab = _table.labels[_key]
        register_claim(Claim(
            id=f"spbm-{_table.name.lower().replace(' ', '')}-{_key[:-3].replace('_', '-')}",
            source=f"002 {_table.name}",
            text=f"{_table.name} ({_kind}), {_lab}: the adaptive error is below the fixed one",
            paper_value=f"{_pa:.4f} in (adaptive) vs {_pf:.4f} in (fixed)",
            experiments=(f"spbm-{_kind}-fixed", f"spbm-{_kind}-adaptive"),
            evaluate=_pair_judge(_kind, _key)))


# ---------------------------------------------------------------------------- block schemes
def _scheme(controller: str):
    def build():
        return build_spbm_diagram(controller, "vertical", log=False)[0]
    return build


register_scheme(BlockScheme(
    "spbm_fig5_adaptive", "002 Fig. 5",
    "Joint-space adaptive control of the SPBM: Cartesian trajectory planner → inverse "
    "kinematics → adaptive PD (eqs. 40, 76-77) → SPBM (SAP plant, closed chains) ← payload; "
    "LDTs → PD and forward kinematics", _scheme("adaptive")))
register_scheme(BlockScheme(
    "spbm_fig5_fixed", "002 Fig. 5 (fixed gains)",
    "The same scheme with the fixed-gain leg PD (the paper's comparison controller)",
    _scheme("fixed")))
