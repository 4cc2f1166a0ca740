"""Figures of document 003's experiments (Gorez & Galardini 1991): Figs. 5-6, 3 and 8-9.

* Sensitivity (``dob-sensitivity``): root loci of :math:`P_c` (Fig. 5), their envelopes
  (Fig. 6) and the Routh-Hurwitz stability region, drawn from
  :mod:`drake_robctl.analysis.dob_sensitivity`; the ``plot_*`` functions return headless
  figures usable in notebooks.
* The Fig. 3 servo (``dob-siso-step-load``): move then step load, with and without observer.
* The Puma rectangle (``dob-rect-*``): workspace errors in the style of Figs. 8-9, joint
  errors, torques and observer estimates, the path.

matplotlib is imported inside the functions only.
"""

from __future__ import annotations

import numpy as np

from drake_robctl.analysis import dob_sensitivity as ds
from drake_robctl.experiments.common import JOINT_LABELS, joint_figure
from drake_robctl.planners.rectangle import RECTANGLE_PLANES

__all__ = ["plot_root_loci", "plot_root_locus_envelopes", "plot_stability_region",
           "sensitivity_figures", "step_load_figures", "rectangle_figures"]


# ----------------------------------------------------------------------------------------------
# Sensitivity (Figs. 5-6)
# ----------------------------------------------------------------------------------------------

def _new_axes(ax, ncols=1, figsize=(6.0, 5.0)):
    """A new headless ``Figure`` (not registered with pyplot, so nothing leaks) or ``ax``."""
    from matplotlib.figure import Figure

    if ax is not None:
        return ax.figure, ax
    fig = Figure(figsize=figsize)
    axes = fig.subplots(1, ncols, squeeze=False)
    return fig, axes[0, 0] if ncols == 1 else axes[0]


def _colors(n):
    import matplotlib

    return matplotlib.colormaps["viridis"](np.linspace(0.0, 0.9, n))


def _damping_line(ax, zeta_line, height):
    """Draw the constant-damping rays Re(s) = −ζ|s| up to |Im(s)| = ``height``."""
    theta = np.arccos(zeta_line)
    r = np.array([0.0, height / np.sin(theta)])
    for sign in (1.0, -1.0):
        ax.plot(-r * np.cos(theta), sign * r * np.sin(theta), color="0.6", lw=0.8, ls="--")


def plot_root_loci(delta_values=None, bandwidth_ratios=None, *, zeta: float = ds.PAPER_ZETA,
                   beta: float = 0.0, gamma: float = ds.PAPER_GAMMA, n_lines: int = 6, ax=None):
    """Root loci of :math:`P_c` in :math:`s/\\omega_n` w.r.t. δ (full) and W (dotted), Fig. 5.

    Parameters
    ----------
    delta_values, bandwidth_ratios : array_like, optional
        Defaults: [−0.5, 1] and [0.5, 4] (101 points each).
    n_lines : int, optional
        Number of W values drawn as δ-loci and of δ values drawn as W-loci.
    ax : matplotlib.axes.Axes, optional
        Draw into this axes instead of a new figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    deltas = ds.grid_axis("delta_values", delta_values, ds.PAPER_DELTA_RANGE, 101)
    ws = ds.grid_axis("bandwidth_ratios", bandwidth_ratios, ds.PAPER_BANDWIDTH_RATIO_RANGE, 101)
    fig, ax = _new_axes(ax)
    w_lines = np.linspace(ws[0], ws[-1], n_lines)
    d_lines = np.linspace(deltas[0], deltas[-1], n_lines)
    colors = _colors(n_lines)
    loci_d = ds.root_loci(deltas, w_lines, zeta=zeta, beta=beta, gamma=gamma)
    for i, w in enumerate(w_lines):
        for b in range(3):
            ax.plot(loci_d[i, :, b].real, loci_d[i, :, b].imag, "-", color=colors[i],
                    lw=1.2, label=f"W = {w:.2f}" if b == 0 else None)
    loci_ws = ds.root_loci(d_lines, ws, zeta=zeta, beta=beta, gamma=gamma,
                           along="bandwidth_ratio")
    for j, loci_w in enumerate(loci_ws):
        for b in range(3):
            ax.plot(loci_w[:, b].real, loci_w[:, b].imag, ":", color="k", lw=0.8,
                    label="W-loci (δ fixed)" if (j == 0 and b == 0) else None)
    _damping_line(ax, 0.5, 1.3 * np.abs(loci_d.imag).max())
    ax.axvline(0.0, color="0.3", lw=0.8)
    ax.axhline(0.0, color="0.3", lw=0.8)
    ax.set_xlabel("Re(s)/ωn")
    ax.set_ylabel("Im(s)/ωn")
    ax.set_title(f"Root loci of Pc: δ ∈ [{deltas[0]:g}, {deltas[-1]:g}] (full), "
                 f"W (dotted); ζ={zeta:g}, β={beta:g}, γ={gamma:g}; dashed: ζ = 0.5", fontsize=9)
    ax.legend(fontsize=7, loc="best")
    return fig


def plot_root_locus_envelopes(grid: ds.SensitivityGrid | None = None, *, n_w_regions: int = 5):
    """Envelopes of the root loci (Fig. 6): region of the s-plane swept, damping, time constant.

    Three panels: (a) for a few W, the roots of :math:`P_c` over the whole (δ, β) grid with the
    ζ = 0.5 lines; (b) minimum damping ratio over roots and β versus δ, one curve per W;
    (c) largest time-constant ratio (``reference="nominal"``) versus δ.

    Parameters
    ----------
    grid : SensitivityGrid, optional
        Default: ``sensitivity_grid(beta_values=np.linspace(0, 1, 11), bandwidth_ratios=
        np.linspace(0.5, 4, 8))``.
    n_w_regions : int, optional
        Number of W values shown in panel (a).

    Returns
    -------
    matplotlib.figure.Figure
    """
    if grid is None:
        grid = ds.sensitivity_grid(bandwidth_ratios=np.linspace(0.5, 4.0, 8),
                                beta_values=np.linspace(*ds.PAPER_BETA_RANGE, 11))
    fig, axes = _new_axes(None, ncols=3, figsize=(15.0, 4.8))
    nw = grid.bandwidth_ratios.size
    colors = _colors(nw)
    shown = np.unique(np.linspace(0, nw - 1, min(n_w_regions, nw)).round().astype(int))
    for i in shown:
        r = grid.roots[i].ravel()
        axes[0].plot(r.real, r.imag, ".", ms=2, color=colors[i],
                     label=f"W = {grid.bandwidth_ratios[i]:.2f}")
    _damping_line(axes[0], 0.5, 1.3 * np.abs(grid.roots[shown].imag).max())
    axes[0].set_xlabel("Re(s)/ωn")
    axes[0].set_ylabel("Im(s)/ωn")
    axes[0].set_title("(a) region swept by the roots", fontsize=9)
    axes[0].legend(fontsize=7, markerscale=4)
    zmap = grid.min_damping_map
    tmap = grid.time_constant_ratio_map("nominal")
    for i in range(nw):
        lbl = f"W = {grid.bandwidth_ratios[i]:.2f}"
        axes[1].plot(grid.delta_values, zmap[i], color=colors[i], label=lbl)
        axes[2].plot(grid.delta_values, tmap[i], color=colors[i], label=lbl)
    axes[1].axhline(0.5, color="0.5", ls="--", lw=0.8)
    axes[1].set_xlabel("δ")
    axes[1].set_ylabel("min damping ratio")
    axes[1].set_title("(b) smallest damping ratio", fontsize=9)
    axes[2].axhline(2.0, color="0.5", ls="--", lw=0.8)
    axes[2].set_xlabel("δ")
    axes[2].set_ylabel("time constant / nominal")
    axes[2].set_title("(c) largest time constant ratio", fontsize=9)
    axes[2].legend(fontsize=7)
    fig.suptitle(f"Envelopes over β ∈ [{grid.beta_values.min():g}, {grid.beta_values.max():g}], "
                 f"ζ={grid.zeta:g}, γ={grid.gamma:g}", fontsize=10)
    fig.tight_layout()
    return fig


def plot_stability_region(*, zeta: float = ds.PAPER_ZETA, beta: float = 0.0,
                          gamma: float = ds.PAPER_GAMMA, bandwidth_ratios=None, ax=None):
    """Stable region in the (W, δ) plane from the Routh-Hurwitz bounds, with the paper's grid.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.patches import Rectangle

    ws = ds.grid_axis("bandwidth_ratios", bandwidth_ratios, (0.1, 6.0), 300)
    fig, ax = _new_axes(ax)
    bounds = [ds.stability_bounds(zeta, w, beta, gamma) for w in ws]
    # Where γ <= −1 − 2ζW no δ is stable: leave those W unshaded.
    upper = np.array([b.delta_max if gamma > b.gamma_min else np.nan for b in bounds])
    ax.fill_between(ws, -1.0, upper, where=np.isfinite(upper), color="tab:green", alpha=0.25,
                    label="stable")
    ax.plot(ws, upper, color="tab:green", label="δ max (Routh-Hurwitz)")
    ax.axhline(-1.0, color="tab:red", label="δ = −1")
    (d0, d1), (w0, w1) = ds.PAPER_DELTA_RANGE, ds.PAPER_BANDWIDTH_RATIO_RANGE
    ax.add_patch(Rectangle((w0, d0), w1 - w0, d1 - d0, fill=False, ls="--", color="k",
                           label="Figs. 5-6 range"))
    top = np.nanmax(upper) if np.any(np.isfinite(upper)) else 1.0
    ax.set_ylim(-1.5, min(float(top), 20.0) + 1.0)
    ax.set_xlabel("W = ωr/ωn")
    ax.set_ylabel("δ = (M − M̂)/M̂")
    ax.set_title(f"Routh-Hurwitz stability region, ζ={zeta:g}, β={beta:g}, γ={gamma:g}",
                 fontsize=9)
    ax.legend(fontsize=7)
    return fig


def sensitivity_figures(study, params: dict, ctx) -> None:
    """Figures of ``dob-sensitivity``: root loci (Fig. 5), envelopes (Fig. 6), stability region."""
    deltas = (params["delta_min"], params["delta_max"])
    ws = (params["w_min"], params["w_max"])
    ctx.save_figure(
        plot_root_loci(np.linspace(*deltas, 101), np.linspace(*ws, 101),
                       zeta=params["zeta"], gamma=params["gamma"]),
        "root_loci",
        f"Fig. 5: roots of Pc in s/ωn for δ ∈ [{deltas[0]:g}, {deltas[1]:g}] (full lines, one "
        f"per W) and W ∈ [{ws[0]:g}, {ws[1]:g}] (dotted, one per δ); ζ = {params['zeta']:g}, "
        f"γ = {params['gamma']:g}, β = 0.  Dashed: damping 0.5.")
    # The envelope figure draws one curve per W: a coarse W axis keeps it readable.
    g6 = study.grid_fig6
    g6_plot = ds.sensitivity_grid(g6.delta_values, np.linspace(*ws, 8), g6.beta_values,
                                  zeta=params["zeta"], gamma=params["gamma"])
    ctx.save_figure(
        plot_root_locus_envelopes(g6_plot),
        "root_locus_envelopes",
        f"Fig. 6: envelopes over δ and β ∈ [0, {params['beta_max']:g}] (our reading of the "
        f"scan's lost symbol): region swept by the roots, smallest damping ratio and largest "
        f"time-constant ratio against δ, one curve per W.")
    ctx.save_figure(
        plot_stability_region(zeta=params["zeta"], gamma=params["gamma"]),
        "stability_region",
        "Routh-Hurwitz stability region in (W, δ) for β = 0, with the range of Figs. 5-6.")


# ----------------------------------------------------------------------------------------------
# The Fig. 3 servo
# ----------------------------------------------------------------------------------------------

def step_load_figures(study, params: dict, ctx) -> None:
    """Figure of ``dob-siso-step-load``: position, error and torques with and without observer.

    ``study`` is a :class:`~drake_robctl.experiments.dob_siso.StepLoadStudy`.
    """
    import matplotlib.pyplot as plt

    r = study.signals
    t = r["t"]
    fig, axes = plt.subplots(3, 1, figsize=(7.5, 8.0), sharex=True)
    panels = (
        ("q (rad)", [("q_desired", "k:", 1.2, "desired q_d"),
                     ("q_with_observer", "-", 1.4, "P-D + observer"),
                     ("q_without_observer", "--", 1.4, "P-D alone")]),
        ("error q_d − q (rad)", [("error_with_observer", "-", 1.4, "P-D + observer"),
                                 ("error_without_observer", "--", 1.4, "P-D alone")]),
        ("torque (N·m)", [("torque_with_observer", "-", 1.4, "motor torque, P-D + observer"),
                          ("torque_without_observer", "--", 1.4, "motor torque, P-D alone"),
                          ("disturbance_estimate", "-.", 1.2, "observer estimate M̂ωr r")]),
    )
    for ax, (ylabel, curves) in zip(axes, panels):
        for key, style, width, label in curves:
            ax.plot(t, r[key], style, lw=width, label=label)
        if ylabel.startswith("error"):
            ax.axhline(study.predicted_error_without_observer * np.sign(params["load_torque"]),
                       color="0.5", ls=":", lw=1.0, label="τ_L/(M̂ωn² + K)")
        ax.axvline(params["load_time"], color="0.6", lw=0.8)
        ax.set_ylabel(ylabel)
        ax.legend(fontsize=8)
    axes[0].set_title(f"Fig. 3 servo: M = {params['inertia']:g} kg·m², M̂/M = "
                      f"{params['inertia_estimate_scale']:g}, ωn = {params['omega_n']:g} rad/s, "
                      f"ζ = {params['zeta']:g}, ωr = {params['omega_r']:g} 1/s; load "
                      f"{params['load_torque']:g} N·m at t = {params['load_time']:g} s",
                      fontsize=9)
    axes[2].set_xlabel("time (s)")
    for a in axes:
        a.grid(alpha=0.3)
    fig.tight_layout()
    ctx.save_figure(fig, "step_load_response",
                    "Rest-to-rest move then a step load: position, error and torques with and "
                    "without the disturbance observer (Fig. 3 scheme).")


# ----------------------------------------------------------------------------------------------
# The Puma rectangle (Figs. 8-9)
# ----------------------------------------------------------------------------------------------

def rectangle_figures(study, params: dict, ctx, *, label: str, pd_alone: bool) -> None:
    """Figures of a rectangle experiment: Cartesian errors (Figs. 8-9 style), joint errors,
    torques and observer estimates, the path.

    ``study`` is a :class:`~drake_robctl.experiments.dob_rectangle.RectangleStudy`; ``label``
    names its scheme, ``pd_alone`` says whether it is P-D alone (drawn ×1, not ×100).
    """
    import matplotlib.pyplot as plt

    t, path, e, ref = study.t, study.path, study.error, study.reference
    scale = 1.0 if pd_alone else 100.0
    diverged = study.diverged
    if diverged:
        scale = 1.0
    fig, axes = plt.subplots(3, 1, figsize=(8.0, 7.5), sharex=True)
    for j, (ax, name) in enumerate(zip(axes, "xyz")):
        if not pd_alone:
            ax.plot(ref["t"], ref["error"][:, j], ":", color="0.35", lw=1.2,
                    label="P-D alone (×1)")
        ax.plot(t, scale * e[:, j], "-", color="tab:blue", lw=1.2,
                label=f"{label} (×{scale:g})")
        for tc in path.corner_times:
            ax.axvline(tc, color="0.85", lw=0.8, zorder=0)
        ax.set_ylabel(f"{name} error (m)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="best")
    axes[-1].set_xlabel("time (s)")
    title = "Position errors in the x-y-z frame of the work space (Figs. 8-9 style)"
    if diverged:
        title += f"\nDIVERGED at t = {study.run.divergence_time:.3f} s"
    axes[0].set_title(title, fontsize=9)
    fig.tight_layout()
    ctx.save_figure(fig, "cartesian_errors",
                    f"Flange position error p(q) − p_d(t) in the base frame: {label}"
                    + ("" if pd_alone or diverged else " ×100") +
                    "; P-D alone with the same parameters ×1 (dotted), as the paper's Figs. 8-9. "
                    "Grey lines: corners (end effector at rest).")

    fig = joint_figure(t, [study.q_desired - study.q], ylabel="q_d − q (rad)",
                       title=f"Joint errors: {label}")
    ctx.save_figure(fig, "joint_errors", f"Joint position errors, {label}.")

    fig, axes = plt.subplots(2, 1, figsize=(8.0, 6.0), sharex=True)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for j in range(study.torque.shape[1]):
        axes[0].plot(t, study.torque[:, j], color=colors[j], lw=1.0, label=JOINT_LABELS[j])
        axes[1].plot(t, study.disturbance_estimate[:, j], color=colors[j], lw=1.0)
    axes[0].set_ylabel("motor torque τ_m (N·m)")
    axes[1].set_ylabel("observer estimate M̂Kr r (N·m)")
    axes[1].set_xlabel("time (s)")
    axes[0].legend(ncol=6, fontsize=8)
    axes[0].set_title(f"Torques: {label}", fontsize=9)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    ctx.save_figure(fig, "torques", "Held motor torques and observer disturbance estimates "
                                    "(zero without observer).")

    fig, axes = plt.subplots(1, 2, figsize=(10.0, 3.8))
    tt = np.linspace(0.0, path.duration, 1200)
    pp = path.position(tt)
    u, w = (int(np.flatnonzero(np.asarray(a))[0]) for a in RECTANGLE_PLANES[params["plane"]])
    axes[0].plot(pp[:, u], pp[:, w], "k-", lw=1.0)
    axes[0].plot(*path.corners[0, [u, w]], "o", color="tab:red", label="start corner")
    axes[0].set_xlabel(f"{'xyz'[u]} (m)")
    axes[0].set_ylabel(f"{'xyz'[w]} (m)")
    axes[0].set_aspect("equal")
    axes[0].legend(fontsize=8)
    axes[0].set_title(f"Rectangle {params['width']:g} m × {params['height']:g} m in the "
                      f"{params['plane']} plane", fontsize=9)
    axes[1].plot(tt, np.linalg.norm(path.velocity(tt), axis=1), "k-")
    axes[1].set_xlabel("time (s)")
    axes[1].set_ylabel("desired speed (m/s)")
    axes[1].set_title(f"{params['speed']:g} m/s, {params['ramp_time']:g} s ramps", fontsize=9)
    axes[1].grid(alpha=0.3)
    fig.tight_layout()
    ctx.save_figure(fig, "rectangle_path", "The desired path and its speed profile.")
