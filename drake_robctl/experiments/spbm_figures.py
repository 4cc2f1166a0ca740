"""Figures and the animation of the document 002 experiments (Figs. 6-19, Tables 1-2).

Plots of one run of the Fig. 5 scheme, read from the signals of
:func:`~drake_robctl.schemes.stewart.spbm_signals` (inches on the axes), the paper's tables
beside the measured errors, and the Meshcat animation of the platform with its payload.
matplotlib is imported inside the functions.
"""

from __future__ import annotations

import math

import numpy as np

from ..kinematics.stewart import INCH
from ..plants.stewart import POUND, add_stewart_platform, stewart_positions

__all__ = ["vertical_figures", "circle_figures", "common_figures", "paper_table_figure",
           "animate_case"]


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


def common_figures(ctx, res, label) -> None:
    """Payload tension, leg forces, adapted gains (if any) and the constraint gap."""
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


def vertical_figures(ctx, res, controller, label, steady_reference) -> None:
    """Study case 1: z and leg 1, desired and actual, and their errors (Figs. 6-13);
    ``steady_reference`` is the paper's loaded steady-state z error [in] drawn on the error."""
    t, ten = res["t"], res["tension"]
    n = "7" if controller == "adaptive" else "6"
    ctx.save_figure(_tracking_figure(t, res["desired_pose"][:, 2] / INCH,
                                     res["estimated_pose"][:, 2] / INCH, ten,
                                     "z (in)  [{B} points down: up = smaller z]",
                                     f"vertical position, {label}"),
                    "z_tracking", f"Desired and actual z(t) (paper Fig. {n})")
    ez = (res["desired_pose"][:, 2] - res["estimated_pose"][:, 2]) / INCH
    ctx.save_figure(_error_figure(t, ez, ten, "z error z_d − z (in)", f"z error, {label}",
                                  (steady_reference,
                                   f"paper's loaded steady state {steady_reference:+.3f} in")),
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


def circle_figures(ctx, res, path, label) -> None:
    """Study case 2: the x-y path, the errors and radial deviation, leg 6 (Figs. 14-19)."""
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


def paper_table_figure(table, measured: dict, *, title: str | None = None,
                       ratios: bool = False):
    """Matplotlib table: the paper's numbers beside the measured ones.

    Parameters
    ----------
    table : PaperTable
        :class:`~drake_robctl.experiments.spbm.PaperTable` (``name``, ``caption``, ``rows``,
        ``labels``, ``notes``).
    measured : dict
        Column label -> metrics dict (e.g. ``{"fixed": m_fixed, "adaptive": m_adaptive}``);
        each column shows ``metrics[row]``, and a ``"... (loaded)"`` column is added for every
        column whose metrics have the ``_loaded`` variants.
    ratios : bool
        Add a ``"<label> / paper"`` column (measured over the paper's value of the same
        controller) for the columns labelled ``"fixed"`` and ``"adaptive"``.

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
    if ratios:
        for j, lab in ((0, "fixed"), (1, "adaptive")):
            if lab in measured:
                cols.append(f"{lab}\nmeasured / paper")
                for k in table.rows:
                    v = measured[lab].get(k)
                    cells[k].append("—" if v is None or not math.isfinite(v) else
                                    f"{v / table.rows[k][j]:.2f}")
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


def animate_case(ctx, res: dict, path, params: dict, kind: str, X_WB) -> None:
    """Write the Meshcat animation of a run (``animation.html``) if ``ctx.animate``.

    The platform follows the logged true pose; the payload block sits on its table (vertical
    path) or its supports (circle) until the string carries it; the desired path is drawn.
    ``X_WB`` is the pose of the base frame {B} in the world.
    """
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
