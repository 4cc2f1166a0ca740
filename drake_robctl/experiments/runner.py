"""Running a registered experiment into an output folder, atomically.

A run stages everything (figures, signals, animation, ``params.json``, ``metrics.json``)
in a hidden temporary folder beside the target and moves it into place only when the
experiment has finished, so a crash or Ctrl-C never leaves half-written metrics.  The staging
folder is named ``.ID.tmp-PID@HOST-XXXX``; a process killed without a chance to clean up
(``kill -9``, a power cut) leaves it behind, and the next run of ``ID`` into the same folder
removes the ones whose process on this host is gone.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import socket
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..atomic_io import (atomic_write_json, atomic_write_text, json_ready, make_staging_dir,
                         replace_directory)
from .registry import Experiment, get_experiment

__all__ = ["RunContext", "RunResult", "run_experiment", "load_result", "short_run",
           "is_up_to_date", "remove_stale_staging"]


def short_run() -> bool:
    """True when ``ROBCTL_SHORT_RUN`` is set (tests and notebooks under test use short runs)."""
    return os.environ.get("ROBCTL_SHORT_RUN", "").strip().lower() not in ("", "0", "false", "no")


@dataclass
class RunContext:
    """Where an experiment writes what it produces.

    Attributes
    ----------
    out_dir : Path
        The (staging) folder of this run.
    params : dict
        The resolved parameters.
    animate : bool
        Whether the experiment should write its Meshcat HTML animation (check it before
        building one).
    plots : bool
        Whether figures are wanted (sweeps run thousands of runs without them); when False,
        :meth:`save_figure` discards the figure, and an experiment may skip plotting.
    figures : list of dict
        ``{"file": ..., "caption": ...}`` for each saved figure, in order.
    """

    out_dir: Path
    params: dict
    animate: bool = True
    plots: bool = True
    figures: list = field(default_factory=list)
    files: list = field(default_factory=list)

    def path(self, name: str) -> Path:
        return self.out_dir / name

    def save_figure(self, fig, name: str, caption: str = "") -> Path | None:
        """Save a matplotlib figure as ``name``.png and close it."""
        import matplotlib.pyplot as plt

        if not self.plots:
            plt.close(fig)
            return None
        fname = name if name.endswith(".png") else f"{name}.png"
        path = self.path(fname)
        fig.savefig(path, dpi=110, bbox_inches="tight")
        plt.close(fig)
        self.figures.append({"file": fname, "caption": caption})
        self.files.append(fname)
        return path

    def save_signals(self, name: str = "signals", **arrays) -> Path:
        """Save the run's logged signals (time series of the simulation) as ``signals.npz``.

        Every experiment's logged signals are in a file of that one name, so a script reading
        runs needs no per-experiment file names.  Arrays that are not logged signals (a
        computed map, a table) go to :meth:`save_arrays` under a name of their own.

        Raises
        ------
        ValueError
            If ``name`` is not ``"signals"`` (kept as an argument for the callers' clarity).
        """
        if name not in ("signals", "signals.npz"):
            raise ValueError(f"logged signals are always saved as signals.npz, not {name!r}; "
                             "use save_arrays() for arrays that are not logged signals")
        return self.save_arrays("signals", **arrays)

    def save_arrays(self, name: str, **arrays) -> Path:
        """Save named arrays as a compressed NPZ (``name``.npz)."""
        fname = name if name.endswith(".npz") else f"{name}.npz"
        np.savez_compressed(self.path(fname), **{k: np.asarray(v) for k, v in arrays.items()})
        self.files.append(fname)
        return self.path(fname)

    def save_html(self, name: str, html: str) -> Path:
        fname = name if name.endswith(".html") else f"{name}.html"
        atomic_write_text(self.path(fname), html)
        self.files.append(fname)
        return self.path(fname)

    def save_json(self, name: str, obj: Any) -> Path:
        fname = name if name.endswith(".json") else f"{name}.json"
        atomic_write_json(self.path(fname), obj)
        self.files.append(fname)
        return self.path(fname)


@dataclass(frozen=True)
class RunResult:
    """What a finished run produced."""

    experiment_id: str
    params: dict
    metrics: dict
    out_dir: Path
    figures: tuple
    elapsed: float
    skipped: bool = False


def _flat_metrics(experiment: Experiment, metrics: Mapping[str, Any]) -> dict[str, float | None]:
    if not isinstance(metrics, Mapping):
        raise TypeError(f"experiment {experiment.id!r} must return a mapping of metrics, "
                        f"got {type(metrics).__name__}")
    flat: dict[str, float | None] = {}
    for key, value in metrics.items():
        if isinstance(value, (bool, np.bool_)):
            flat[str(key)] = float(value)
        elif isinstance(value, (int, float, np.integer, np.floating)):
            v = float(value)
            flat[str(key)] = v if math.isfinite(v) else None
        elif value is None:
            flat[str(key)] = None
        else:
            raise TypeError(f"metric {key!r} of experiment {experiment.id!r} must be a number, "
                            f"got {type(value).__name__}")
    missing = [m for m in experiment.metrics if m not in flat]
    if missing:
        raise RuntimeError(f"experiment {experiment.id!r} did not produce metrics {missing}")
    return flat


def _params_record(experiment: Experiment, params: dict) -> dict:
    return {"experiment": experiment.id, "version": __version__, "params": json_ready(params)}


def is_up_to_date(experiment_id: str, params: dict, out: str | os.PathLike) -> bool:
    """True if ``out/experiment_id`` holds a finished run with these parameters and version."""
    folder = Path(out) / experiment_id
    try:
        record = json.loads((folder / "params.json").read_text())
        (folder / "metrics.json").stat()
    except (OSError, ValueError):
        return False
    return record == _params_record(get_experiment(experiment_id), params)


def load_result(experiment_id: str, out: str | os.PathLike) -> RunResult:
    """Read back a finished run from ``out/experiment_id``."""
    folder = Path(out) / experiment_id
    record = json.loads((folder / "params.json").read_text())
    metrics = json.loads((folder / "metrics.json").read_text())
    manifest = json.loads((folder / "figures.json").read_text())
    run = json.loads((folder / "run.json").read_text())
    return RunResult(experiment_id, record["params"], metrics, folder, tuple(manifest),
                     float(run["elapsed_s"]), skipped=True)


def _staging_prefix(experiment_id: str) -> str:
    return f".{experiment_id}.tmp-"


def _process_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    return True


def remove_stale_staging(experiment_id: str, out: str | os.PathLike) -> list[Path]:
    """Delete the staging folders of ``experiment_id`` in ``out`` left by dead processes.

    Only folders made on this host whose process no longer exists are removed (a run in
    progress in another process keeps its folder).  Returns the removed paths.
    """
    prefix = _staging_prefix(experiment_id)
    host = socket.gethostname()
    removed = []
    try:
        names = [n for n in os.listdir(out) if n.startswith(prefix)]
    except OSError:
        return removed
    for name in names:
        owner, _, _ = name[len(prefix):].rpartition("-")
        pid, _, owner_host = owner.partition("@")
        if owner_host != host or not pid.isdigit() or _process_alive(int(pid)):
            continue
        shutil.rmtree(Path(out) / name, ignore_errors=True)
        removed.append(Path(out) / name)
    return removed


def run_experiment(experiment_id: str, overrides: Mapping[str, Any] | None = None,
                   out: str | os.PathLike = "results", *, animate: bool = True,
                   plots: bool = True, resume: bool = False) -> RunResult:
    """Run a registered experiment and write its outputs to ``out/experiment_id``.

    Parameters
    ----------
    experiment_id : str
        A registered id (``robctl list``).
    overrides : mapping, optional
        Parameter values replacing the defaults (text values are parsed).
    out : path
        Parent folder; the run's files go to ``out/experiment_id``.
    animate : bool
        Write the Meshcat HTML animation where the experiment has one.
    plots : bool
        Write the figures (sweeps turn them off).
    resume : bool
        Skip the run if ``out/experiment_id`` already holds it (same parameters and version).

    Returns
    -------
    RunResult

    Raises
    ------
    UnknownExperimentError, UnknownParameterError, ValueError
        For bad ids, names or values (nothing is written).
    """
    experiment = get_experiment(experiment_id)
    params = experiment.resolve(overrides)
    out = Path(out)
    if resume and is_up_to_date(experiment_id, params, out):
        return load_result(experiment_id, out)
    out.mkdir(parents=True, exist_ok=True)
    remove_stale_staging(experiment_id, out)
    staging = make_staging_dir(out, f"{_staging_prefix(experiment_id)}{os.getpid()}@"
                                    f"{socket.gethostname()}-")
    ctx = RunContext(out_dir=staging, params=dict(params), animate=animate, plots=plots)
    start = time.perf_counter()
    try:
        metrics = _flat_metrics(experiment, experiment.run(dict(params), ctx))
        elapsed = time.perf_counter() - start
        atomic_write_json(staging / "figures.json", ctx.figures)
        atomic_write_json(staging / "params.json", _params_record(experiment, params))
        atomic_write_json(staging / "run.json", {"elapsed_s": elapsed, "files": ctx.files})
        atomic_write_json(staging / "metrics.json", metrics)
        target = replace_directory(staging, out / experiment_id)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return RunResult(experiment_id, params, metrics, target, tuple(ctx.figures), elapsed)
