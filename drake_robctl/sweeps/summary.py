"""Tables and plots of a finished sweep.

* ``results.csv`` and ``results.parquet``: one row per run (written atomically);
* ``summary.csv``: per group and metric, the count of finished and failed runs and the
  mean, standard deviation, minimum, 5 %, 50 %, 95 % quantiles and maximum;
* ``plots/dist_<metric>.png``: histogram and box plot of each metric, per group (a study's
  arms);
* ``plots/heatmap_<metric>.png``: for a two-key grid, the mean of each metric over the grid
  (averaged over the random samples), one panel per group.

Failed runs have no metrics; they are counted, never drawn as zeros.
"""

from __future__ import annotations

import io
import os
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from ..atomic_io import atomic_write_bytes, atomic_write_text

__all__ = ["write_table", "numeric_metrics", "summary_table", "plot_distribution",
           "plot_heatmap", "write_summary", "MAX_PLOTTED_METRICS"]

#: Metrics plotted when none are chosen: the first this many numeric ones.
MAX_PLOTTED_METRICS = 12


def write_table(df: pd.DataFrame, out: str | os.PathLike) -> tuple[Path, Path]:
    """Write ``out/results.csv`` and ``out/results.parquet`` atomically."""
    out = Path(out)
    csv = atomic_write_text(out / "results.csv", df.to_csv(index=False))
    buf = io.BytesIO()
    df.to_parquet(buf, index=False)
    return csv, atomic_write_bytes(out / "results.parquet", buf.getvalue())


def numeric_metrics(df: pd.DataFrame, candidates: Sequence[str]) -> list[str]:
    """The ``candidates`` that are columns of ``df`` with at least one finite number."""
    out = []
    for name in candidates:
        if name in df.columns:
            values = pd.to_numeric(df[name], errors="coerce")
            if np.isfinite(values.to_numpy(dtype=float, na_value=np.nan)).any():
                out.append(name)
    return out


def _groups(df: pd.DataFrame, group: str | None) -> list[tuple[str, pd.DataFrame]]:
    if group is None:
        return [("all", df)]
    return [(str(g), part) for g, part in df.groupby(group, sort=False, dropna=False)]


def _ok_values(part: pd.DataFrame, metric: str) -> np.ndarray:
    values = pd.to_numeric(part.loc[part["status"] == "ok", metric], errors="coerce")
    values = values.to_numpy(dtype=float, na_value=np.nan)
    return values[np.isfinite(values)]


def summary_table(df: pd.DataFrame, metrics: Sequence[str], group: str | None = None) -> pd.DataFrame:
    """Statistics of each metric per group over the finished runs.

    Columns: the group (if any), ``metric``, ``n_ok`` (finite values), ``n_failed`` (failed
    runs of the group), ``mean``, ``std`` (sample, ``ddof = 1``), ``min``, ``p05``,
    ``median``, ``p95``, ``max``.
    """
    rows = []
    for label, part in _groups(df, group):
        failed = int((part["status"] != "ok").sum())
        for metric in metrics:
            v = _ok_values(part, metric)
            stats = dict(mean=np.nan, std=np.nan, min=np.nan, p05=np.nan, median=np.nan,
                         p95=np.nan, max=np.nan)
            if v.size:
                q = np.quantile(v, [0.05, 0.5, 0.95])
                stats = dict(mean=v.mean(), std=v.std(ddof=1) if v.size > 1 else np.nan,
                             min=v.min(), p05=q[0], median=q[1], p95=q[2], max=v.max())
            rows.append({**({group: label} if group else {}), "metric": metric,
                         "n_ok": int(v.size), "n_failed": failed, **stats})
    return pd.DataFrame(rows)


def plot_distribution(df: pd.DataFrame, metric: str, group: str | None = None):
    """Histogram (left) and box plot (right) of ``metric`` per group; a matplotlib Figure."""
    from matplotlib.figure import Figure

    parts = [(label, _ok_values(part, metric), int((part["status"] != "ok").sum()))
             for label, part in _groups(df, group)]
    fig = Figure(figsize=(11, 4.2), layout="constrained")
    ax_hist, ax_box = fig.subplots(1, 2, width_ratios=(3, 2))
    every = np.concatenate([v for _, v, _ in parts]) if parts else np.zeros(0)
    if every.size:
        edges = np.histogram_bin_edges(every, bins="auto")
        if len(edges) > 41:
            edges = np.histogram_bin_edges(every, bins=40)
        for label, v, failed in parts:
            if v.size:
                ax_hist.hist(v, bins=edges, alpha=0.55, histtype="stepfilled",
                             label=f"{label} (n = {v.size}" + (f", {failed} failed)" if failed else ")"))
        ax_hist.legend(fontsize="small")
    with_data = [(label, v) for label, v, _ in parts if v.size]
    if with_data:
        ax_box.boxplot([v for _, v in with_data], tick_labels=[label for label, _ in with_data],
                       showmeans=True)
        ax_box.tick_params(axis="x", labelrotation=30 if len(with_data) > 3 else 0)
    no_data = [label for label, v, _ in parts if not v.size]
    if no_data:
        ax_box.set_title(f"no finished runs: {', '.join(no_data)}", fontsize="small")
    ax_hist.set_xlabel(metric)
    ax_hist.set_ylabel("runs")
    ax_box.set_ylabel(metric)
    fig.suptitle(f"{metric}: distribution over {len(df)} runs"
                 + (f" per {group}" if group else ""))
    return fig


def _ordered_unique(series: pd.Series) -> list:
    return list(dict.fromkeys(series.tolist()))


def plot_heatmap(df: pd.DataFrame, metric: str, rows: str, cols: str, group: str | None = None):
    """Mean of ``metric`` over the grid ``rows`` x ``cols`` (one panel per group); a Figure.

    Cells are annotated with the mean and, where runs failed, their count; a cell whose
    runs all failed is blank.
    """
    from matplotlib.figure import Figure

    parts = _groups(df, group)
    row_vals, col_vals = _ordered_unique(df[rows]), _ordered_unique(df[cols])
    means = []
    for _, part in parts:
        mean = np.full((len(row_vals), len(col_vals)), np.nan)
        failed = np.zeros_like(mean, dtype=int)
        for (i, rv), (j, cv) in ((a, b) for a in enumerate(row_vals) for b in enumerate(col_vals)):
            cell = part[(part[rows] == rv) & (part[cols] == cv)]
            v = _ok_values(cell, metric)
            mean[i, j] = v.mean() if v.size else np.nan
            failed[i, j] = int((cell["status"] != "ok").sum())
        means.append((mean, failed))
    finite = np.concatenate([m[np.isfinite(m)] for m, _ in means])
    vmin, vmax = (finite.min(), finite.max()) if finite.size else (0.0, 1.0)
    fig = Figure(figsize=(1.2 + 0.9 * len(col_vals) * len(parts) + 1.5 * len(parts),
                          1.5 + 0.55 * len(row_vals)), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(parts), squeeze=False)[0])
    from matplotlib import colormaps

    cmap = colormaps["viridis"].with_extremes(bad="0.85")
    span = vmax - vmin if vmax > vmin else 1.0
    image = None
    for ax, (label, _), (mean, failed) in zip(axes, parts, means):
        image = ax.imshow(mean, origin="lower", aspect="auto", vmin=vmin, vmax=vmax, cmap=cmap)
        for i in range(mean.shape[0]):
            for j in range(mean.shape[1]):
                finite = np.isfinite(mean[i, j])
                text = f"{mean[i, j]:.3g}" if finite else "-"
                if failed[i, j]:
                    text += f"\n({failed[i, j]} failed)"
                light = finite and (mean[i, j] - vmin) / span < 0.6  # dark cell: white text
                ax.text(j, i, text, ha="center", va="center", fontsize="x-small",
                        color="w" if light else "k")
        ax.set_xticks(range(len(col_vals)), [f"{v:.3g}" if isinstance(v, float) else str(v)
                                             for v in col_vals])
        ax.set_yticks(range(len(row_vals)), [f"{v:.3g}" if isinstance(v, float) else str(v)
                                             for v in row_vals])
        ax.set_xlabel(cols)
        ax.set_ylabel(rows)
        if group:
            ax.set_title(label)
    fig.colorbar(image, ax=list(axes), label=f"mean {metric}")
    fig.suptitle(f"mean {metric} over the {rows} x {cols} grid")
    return fig


def _save(fig, path: Path) -> Path:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    return atomic_write_bytes(path, buf.getvalue())


def _file_name(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def write_summary(df: pd.DataFrame, out: str | os.PathLike, *, metrics: Sequence[str] | None = None,
                  group: str | None = None, grid: Sequence[str] = (), plots: bool = True,
                  max_metrics: int = MAX_PLOTTED_METRICS) -> list[Path]:
    """Write the tables and (if ``plots``) the figures of a sweep into ``out``.

    Parameters
    ----------
    df : DataFrame
        The sweep table (:func:`~drake_robctl.sweeps.engine.run_sweep`); its
        ``attrs["metrics"]`` lists the metric columns when ``metrics`` is None.
    out : path
    metrics : sequence of str, optional
        Metrics to summarise and plot; default: the numeric metric columns, at most
        ``max_metrics`` of them.
    group : str, optional
        Column to group by (a study's ``arm``).
    grid : sequence of str
        The grid keys; with exactly two, heat maps are drawn.
    plots : bool
        Draw the figures (the tables are always written).

    Returns
    -------
    list of Path
        Every file written.

    Raises
    ------
    ValueError
        For a requested metric that is not a column of ``df`` (the message lists them).
    """
    out = Path(out)
    available = list(df.attrs.get("metrics", ()))
    if metrics is None:
        chosen = numeric_metrics(df, available)[:max_metrics]
    else:
        unknown = [m for m in metrics if m not in df.columns]
        if unknown:
            raise ValueError(f"unknown metric(s) {', '.join(unknown)}; the sweep's metrics: "
                             f"{', '.join(available) or '(none: every run failed)'}")
        chosen = list(metrics)
    written = list(write_table(df, out))
    written.append(atomic_write_text(out / "summary.csv",
                                     summary_table(df, chosen, group).to_csv(index=False)))
    if not plots:
        return written
    for metric in numeric_metrics(df, chosen):
        written.append(_save(plot_distribution(df, metric, group),
                             out / "plots" / f"dist_{_file_name(metric)}.png"))
        if len(grid) == 2:
            written.append(_save(plot_heatmap(df, metric, grid[0], grid[1], group),
                                 out / "plots" / f"heatmap_{_file_name(metric)}.png"))
    return written
