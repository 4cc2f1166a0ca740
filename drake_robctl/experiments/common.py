"""Helpers shared by the experiment modules: figures in the report's style, Puma animations."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["joint_figure", "save_puma_animation", "JOINT_LABELS", "duration_samples"]

JOINT_LABELS = tuple(f"q{i}" for i in range(1, 7))


def joint_figure(t, series: Sequence[np.ndarray], *, labels: Sequence[str] | None = None,
                 ylabel: str = "rad", title: str = "", styles: Sequence[str] | None = None,
                 legend: Sequence[str] | None = None):
    """One figure with a curve per joint (columns of each array in ``series``).

    Several arrays (e.g. desired and actual) are drawn with the styles given (default solid,
    dashed, dotted); the same colour is used for the same joint.
    """
    import matplotlib.pyplot as plt

    styles = list(styles or ["-", "--", ":", "-."])
    fig, ax = plt.subplots(figsize=(7.0, 3.8))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for s, y in enumerate(series):
        y = np.atleast_2d(np.asarray(y))
        if y.shape[0] != len(t):
            y = y.T
        for j in range(y.shape[1]):
            name = (labels or JOINT_LABELS)[j] if j < len(labels or JOINT_LABELS) else f"{j + 1}"
            lab = name if s == 0 else None
            ax.plot(t, y[:, j], styles[s % len(styles)], color=colors[j % len(colors)], label=lab,
                    lw=1.3)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    if title:
        ax.set_title(title)
    handles, names = ax.get_legend_handles_labels()
    if legend:
        names = [f"{n}" for n in names]
        ax.text(0.01, 0.01, "   ".join(f"{st} {lg}" for st, lg in zip(styles, legend)),
                transform=ax.transAxes, fontsize=8, va="bottom")
    ax.legend(handles, names, ncol=min(6, len(names)), fontsize=8, loc="best")
    fig.tight_layout()
    return fig


def save_puma_animation(ctx, t, q, *, perturbation=None, setup=None, on_frame=None,
                        name: str = "animation", fps: float = 25.0, max_frames: int = 1500):
    """Write a self-contained Meshcat HTML animation of the Puma moving along ``q(t)``.

    Does nothing when the run was asked not to animate (``ctx.animate`` is False).
    """
    if not ctx.animate:
        return None
    from ..plants.puma560 import add_puma560
    from ..visualization.animation import animation_html

    t = np.asarray(t, float)
    duration = float(t[-1] - t[0])
    fps = min(fps, max_frames / max(duration, 1e-9))
    html = animation_html(lambda b: add_puma560(b, perturbation=perturbation), t, q, fps=fps,
                          setup=setup, on_frame=on_frame)
    return ctx.save_html(name, html)


def duration_samples(duration: float, rate: float) -> np.ndarray:
    """Sample times ``0, 1/rate, ..., duration`` (the end point included)."""
    n = max(2, int(round(duration * rate)) + 1)
    return np.linspace(0.0, duration, n)
