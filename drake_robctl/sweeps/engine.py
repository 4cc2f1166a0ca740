"""Running a sweep on Dask distributed, resumably.

:func:`run_sweep` plans every run (experiment x grid point x sample, for each arm of a
study), checks every value with the experiments' own parameter parsers, reads the finished
runs from the :class:`~drake_robctl.sweeps.store.ResultStore`, and submits only the missing
ones to a Dask cluster: a :class:`distributed.LocalCluster` of single-threaded worker processes,
or an existing scheduler.  Each run executes in a worker through :func:`execute_run`
(:func:`~drake_robctl.experiments.runner.run_experiment` into a temporary folder with
``plots=False, animate=False``) and comes back to the client, which writes its record
atomically as soon as it arrives, so an interruption at any point loses at most the runs in
flight.

A run that raises (a diverging simulation, a bad configuration) is recorded with
``status = "failed"`` and its error and does not stop the sweep; it is not run again on resume
unless ``retry_failed``.  A run lost to the infrastructure (a worker killed repeatedly, a worker
with another package version or one that cannot import the experiment) is reported failed in
the table but not stored, so a resume runs it again.
"""

from __future__ import annotations

import importlib
import os
import socket
import sys
import tempfile
import time
import traceback
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from .. import __version__
from ..atomic_io import atomic_write_json, check_output_dir, json_ready
from ..experiments.registry import Experiment, UnknownExperimentError, experiments, get_experiment
from ..experiments.runner import short_run
from ..validation import check_positive
from .cluster import (DEFAULT_SCHEDULER_TIMEOUT, SchedulerUnreachableError, check_workers,
                      dask_client, default_workers, import_modules, task_outcome)
from .spec import SweepSpec
from .store import ResultStore, RunRecord, canonical_json, run_key
from .studies import Arm, Study, studies
from .summary import write_summary

__all__ = ["PlannedRun", "SweepPlan", "plan_sweep", "execute_run", "run_sweep", "build_table",
           "default_workers", "import_modules", "SchedulerUnreachableError",
           "DEFAULT_SCHEDULER_TIMEOUT"]

#: Columns of the sweep table that are not parameters or metrics.
RESERVED_COLUMNS = ("arm", "experiment", "sample", "status", "error", "elapsed", "key")


@dataclass(frozen=True)
class PlannedRun:
    """One row of a sweep: its run key, experiment, resolved parameters and labels.

    ``labels`` holds ``arm`` (studies only), ``sample`` (with sampling) and the swept and
    fixed parameter columns.  Rows with equal keys (e.g. two arms that resolve to the same
    parameters) share one run.
    """

    key: str
    experiment: str
    params: dict
    labels: dict


@dataclass(frozen=True)
class SweepPlan:
    """Every row of a sweep and what the table and plots need to know about it."""

    id: str
    kind: str  # "experiment" or "study"
    arms: tuple[Arm, ...]  # an experiment sweep has one arm, named as the experiment
    spec: SweepSpec
    rows: tuple[PlannedRun, ...]
    param_columns: tuple[str, ...]
    group: str | None
    default_metrics: tuple[str, ...]
    declared_metrics: tuple[str, ...] | None
    short_run: bool

    @property
    def keys(self) -> list[str]:
        """The distinct run keys, in row order."""
        return list(dict.fromkeys(r.key for r in self.rows))

    def manifest(self) -> dict:
        """What was asked for (``sweep.json``)."""
        return {"id": self.id, "kind": self.kind,
                "arms": [{"label": a.label, "experiment": a.experiment,
                          "overrides": dict(a.overrides)} for a in self.arms],
                "grid": {k: list(v) for k, v in self.spec.grid.items()},
                "samples": {k: str(d) for k, d in self.spec.samples.items()},
                "n_samples": self.spec.n_samples, "seed": self.spec.seed,
                "overrides": self.spec.overrides, "version": __version__,
                "short_run": self.short_run, "rows": len(self.rows), "runs": len(self.keys)}


def _resolve_target(target: str | Study) -> tuple[str, Study | None]:
    if isinstance(target, Study):
        return target.id, target
    study_ids = {s.id: s for s in studies()}
    experiment_ids = [e.id for e in experiments()]
    if target in study_ids and target in experiment_ids:
        raise ValueError(f"{target!r} is both a study and an experiment id")
    if target in study_ids:
        return target, study_ids[target]
    if target in experiment_ids:
        return target, None
    raise UnknownExperimentError(
        f"unknown experiment or study id {target!r}; valid experiment ids: "
        f"{', '.join(experiment_ids) or '(none)'}; study ids: {', '.join(study_ids) or '(none)'}")


def _column_value(value: Any) -> Any:
    """Parameter values as table cells: tuples become JSON text (CSV and Parquet friendly)."""
    return canonical_json(value) if isinstance(value, (tuple, list)) else value


def plan_sweep(target: str | Study, *, grid: Mapping[str, Any] | None = None,
               samples: Mapping[str, Any] | None = None, n_samples: int | None = None,
               seed: int | None = None, overrides: Mapping[str, Any] | None = None,
               imports: Sequence[str] = ()) -> SweepPlan:
    """Plan a sweep: every row, with its parameters resolved and checked.

    The arguments are those of :func:`run_sweep`.  Nothing runs and nothing is written.

    Raises
    ------
    UnknownExperimentError
        For an id that is neither a registered experiment nor a study.
    ValueError
        For an unknown key (the message lists the valid parameter names), a malformed grid
        or distribution, or any value (grid, sample, fixed) that the parameter rejects.
    """
    import_modules(imports)
    sweep_id, study = _resolve_target(target)
    if study is not None:
        spec = study.spec(grid=grid, samples=samples, n_samples=n_samples, seed=seed,
                          overrides=overrides)
        arms = study.arms
    else:
        spec = SweepSpec.build(grid, samples, n_samples or 0, seed or 0, overrides)
        arms = (Arm(sweep_id, sweep_id, {}),)
    experiments_of = {a.experiment: get_experiment(a.experiment) for a in arms}
    for arm in arms:
        try:
            spec.check(experiments_of[arm.experiment], arm.overrides)
        except ValueError as err:
            raise ValueError(f"{err}" + (f" (study arm {arm.label!r})" if study else "")) from None
    param_columns = tuple(dict.fromkeys([*spec.keys, *spec.overrides,
                                         *(k for a in arms for k in a.overrides)]))
    points = spec.points()
    short = short_run()
    rows = []
    for arm in arms:
        experiment: Experiment = experiments_of[arm.experiment]
        for point in points:
            try:
                params = experiment.resolve({**spec.overrides, **arm.overrides, **point.values})
            except ValueError as err:
                where = f"sample {point.sample}" if point.sample is not None else "grid point"
                raise ValueError(f"{err} ({where} {json_ready(point.values)}"
                                 + (f", study arm {arm.label!r})" if study else ")")) from None
            labels = {**({"arm": arm.label} if study else {}),
                      **({"sample": point.sample} if point.sample is not None else {}),
                      **{k: _column_value(params.get(k)) for k in param_columns}}
            rows.append(PlannedRun(run_key(experiment.id, params, __version__, short),
                                   experiment.id, params, labels))
    declared = [m for e in experiments_of.values() for m in e.metrics]
    all_declared = all(e.metrics for e in experiments_of.values())
    return SweepPlan(sweep_id, "study" if study else "experiment", tuple(arms), spec,
                     tuple(rows), param_columns,
                     (study.group if study else None),
                     tuple(study.metrics) if study else (),
                     tuple(dict.fromkeys(declared)) if all_declared else None, short)


def execute_run(experiment_id: str, params: Mapping[str, Any], imports: Sequence[str] = (),
                short: bool = False) -> dict:
    """Run one experiment in this process and return its outcome (the Dask task).

    Imports ``imports`` first (modules registering test or user experiments), sets
    ``ROBCTL_SHORT_RUN`` as the client had it, and runs
    :func:`~drake_robctl.experiments.runner.run_experiment` into a temporary folder with
    ``plots=False, animate=False``.  Any exception is caught and returned: one of the run
    itself is its result (``status = "failed"``); one while importing ``imports`` or finding
    the experiment is a problem of this worker's environment (``setup_error`` True), which
    the client does not store.

    Returns
    -------
    dict
        ``status`` ("ok" or "failed"), ``metrics``, ``error`` ("Type: message"),
        ``traceback``, ``setup_error``, ``elapsed`` (s, of the run alone), ``version`` and
        ``worker`` (host:pid).
    """
    os.environ.setdefault("MPLBACKEND", "Agg")
    if short:
        os.environ["ROBCTL_SHORT_RUN"] = "1"
    else:
        os.environ.pop("ROBCTL_SHORT_RUN", None)
    outcome = {"status": "ok", "metrics": {}, "error": "", "traceback": "", "setup_error": False,
               "elapsed": 0.0, "version": __version__,
               "worker": f"{socket.gethostname()}:{os.getpid()}"}

    def failed(err: Exception, **extra) -> dict:
        outcome.update(status="failed", error=f"{type(err).__name__}: {err}",
                       traceback=traceback.format_exc(), **extra)
        return outcome

    try:
        from ..experiments.runner import run_experiment

        for name in imports:  # an ImportError here is this worker's, reported as it is
            importlib.import_module(name)
        get_experiment(experiment_id)  # the catalog's imports are not part of the run's time
    except Exception as err:  # noqa: BLE001
        return failed(err, setup_error=True)
    start = time.perf_counter()
    try:
        with tempfile.TemporaryDirectory(prefix="robctl-sweep-") as tmp:
            outcome["metrics"] = run_experiment(experiment_id, dict(params), tmp, animate=False,
                                                plots=False).metrics
    except Exception as err:  # noqa: BLE001  (every failure of a run is data)
        failed(err)
    outcome["elapsed"] = time.perf_counter() - start
    return outcome


_NOT_STORED = " (not stored: re-run on resume)"


def _outcome(future) -> tuple[dict | None, str]:
    """The task's outcome, or None and why there is none (a worker died, cancelled, ...)."""
    outcome, why = task_outcome(future)
    if outcome is None:
        return None, why + _NOT_STORED
    if outcome["version"] != __version__:
        return None, (f"VersionMismatch: worker {outcome['worker']} runs drake_robctl "
                      f"{outcome['version']}, this client {__version__}" + _NOT_STORED)
    if outcome["setup_error"]:
        return None, f"{outcome['error']} (in worker {outcome['worker']})" + _NOT_STORED
    return outcome, ""


def _execute(client, plan: SweepPlan, todo: list[str], store: ResultStore,
             records: dict[str, RunRecord], lost: dict[str, str], imports: Sequence[str],
             progress: bool) -> None:
    """Run the keys ``todo`` on ``client``; store and add each record to ``records`` as it
    arrives, and put the runs without an outcome into ``lost`` (key -> why)."""
    from distributed import as_completed
    from tqdm.auto import tqdm

    by_key = {r.key: r for r in plan.rows}
    # one graph for all the runs (one message to the scheduler, which then queues them)
    futures = dict(zip(client.map(execute_run, [by_key[k].experiment for k in todo],
                                  [by_key[k].params for k in todo], imports=tuple(imports),
                                  short=plan.short_run, key=[f"robctl-run-{k}" for k in todo],
                                  pure=False, retries=0), todo))
    ok = failed = 0
    bar = tqdm(total=len(todo), desc=f"sweep {plan.id}", unit="run", disable=not progress,
               file=sys.stderr, dynamic_ncols=True)
    try:
        for future in as_completed(futures, loop=client.loop):
            key = futures[future]
            outcome, why = _outcome(future)
            future.release()
            if outcome is None:
                lost[key] = why
            else:
                run = by_key[key]
                record = RunRecord(key, run.experiment, json_ready(run.params),
                                   outcome["metrics"], outcome["status"], outcome["error"],
                                   outcome["elapsed"], __version__, plan.short_run,
                                   outcome["traceback"], outcome["worker"])
                store.put(record)
                records[key] = record
            if outcome is not None and outcome["status"] == "ok":
                ok += 1
            else:
                failed += 1
            bar.set_postfix({"done": ok, "failed": failed, "remaining": len(todo) - ok - failed},
                            refresh=False)
            bar.update(1)
    except BaseException:
        client.cancel(list(futures), force=True)
        raise
    finally:
        bar.close()


def build_table(plan: SweepPlan, records: Mapping[str, RunRecord],
                lost: Mapping[str, str] | None = None) -> pd.DataFrame:
    """The sweep table: one row per planned run, in plan order.

    Columns: ``arm`` (studies), ``experiment``, ``sample`` (with sampling), the swept and
    fixed parameters, the metrics (a metric whose name is taken gets the prefix
    ``metric_``), ``status``, ``error``, ``elapsed`` and ``key``.  ``attrs`` holds
    ``metrics``, ``parameters``, ``grid`` and ``group``.
    """
    lost = dict(lost or {})
    taken = set(RESERVED_COLUMNS) | set(plan.param_columns)
    metric_names: dict[str, str] = {}
    for run in plan.rows:
        for name in (records[run.key].metrics if run.key in records else {}):
            metric_names.setdefault(name, f"metric_{name}" if name in taken else name)
    table = []
    for run in plan.rows:
        record = records.get(run.key)
        row = {**({"arm": run.labels["arm"]} if "arm" in run.labels else {}),
               "experiment": run.experiment,
               **{k: v for k, v in run.labels.items() if k != "arm"}}
        metrics = record.metrics if record else {}
        row.update({col: metrics.get(name) for name, col in metric_names.items()})
        if record is not None:
            row.update(status=record.status, error=record.error, elapsed=record.elapsed)
        else:
            row.update(status="failed", error=lost.get(run.key, "not run (sweep interrupted)"),
                       elapsed=float("nan"))
        row["key"] = run.key
        table.append(row)
    df = pd.DataFrame(table)
    for col in metric_names.values():
        df[col] = pd.to_numeric(df[col], errors="coerce")
    df.attrs.update(metrics=list(metric_names.values()), parameters=list(plan.param_columns),
                    grid=list(plan.spec.grid), group=plan.group)
    return df


def run_sweep(experiment_id_or_study: str | Study, *, grid: Mapping[str, Any] | None = None,
              samples: Mapping[str, Any] | None = None, n_samples: int | None = None,
              seed: int | None = None, overrides: Mapping[str, Any] | None = None,
              out: str | os.PathLike | None = None, workers: int | None = None,
              scheduler: str | None = None, progress: bool = True, imports: Sequence[str] = (),
              retry_failed: bool = False, plots: bool = True,
              metrics: Sequence[str] | None = None, group: str | None = None,
              timeout: float = DEFAULT_SCHEDULER_TIMEOUT) -> pd.DataFrame:
    """Run a parameter sweep or Monte-Carlo study on Dask, resuming from ``out``.

    Parameters
    ----------
    experiment_id_or_study : str or Study
        A registered experiment id, a registered study id, or a :class:`Study`.
    grid : mapping, optional
        ``key -> values`` (a sequence, or text ``"v1,v2"``, ``"linspace:a:b:n"``,
        ``"geomspace:a:b:n"``); several keys give the Cartesian product.
    samples : mapping, optional
        ``key -> distribution`` (``"uniform:a:b"``, ``"loguniform:a:b"``,
        ``"normal:mean:std"``, ``"truncnormal:mean:std:low:high"`` or a Distribution).
    n_samples : int, optional
        Number of random samples (each combined with every grid point); default 0, or the
        study's.
    seed : int, optional
        Seed of the samples; default 0, or the study's.  Equal seeds give equal samples, in
        every arm of a study.
    overrides : mapping, optional
        Fixed parameter values of every run (``--set``).
    out : path, optional
        Output folder (default ``sweeps/<id>``): ``runs/<key>.json`` (the store),
        ``sweep.json``, ``results.csv``, ``results.parquet``, ``summary.csv``, ``plots/``.
    workers : int, optional
        Worker processes of the local cluster (one thread each); default: the number of
        cores, at most the number of runs to do.
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:port``) to use instead; its
        workers must be able to import drake_robctl (same version) and ``imports``.
    progress : bool
        Show a progress bar (ok / failed / left) on stderr.
    imports : sequence of str
        Modules to import, here and in the workers, before running (they register
        experiments or studies that the catalog does not).
    retry_failed : bool
        Run failed runs of the store again.
    plots : bool
        Draw the distribution plots and heat maps (the tables are always written).
    metrics : sequence of str, optional
        Metrics to summarise and plot (default: the numeric metrics, capped).
    group : str, optional
        Column the plots group by (default: ``arm`` for a study, none otherwise).
    timeout : float
        Seconds to wait for the connection to an existing ``scheduler`` (> 0); the error then
        says it is unreachable.

    Returns
    -------
    pandas.DataFrame
        One row per run (see :func:`build_table`); ``attrs`` also holds ``total`` (rows),
        ``runs`` (distinct runs), ``ran`` (runs executed and stored now), ``skipped`` (found in
        the store), ``failed`` (failed rows), ``lost`` (runs lost to the cluster, not stored)
        and ``out``.

    Raises
    ------
    UnknownExperimentError, ValueError
        Before anything runs, for an unknown id, key, metric or a rejected value.
    OutputPathError
        Before anything runs, if ``out`` is a file or cannot be created or written.
    SchedulerUnreachableError
        If ``scheduler`` does not answer within ``timeout``.
    KeyboardInterrupt
        After cancelling the runs in flight and closing the cluster; finished runs are kept.
    """
    if workers is not None and scheduler:
        raise ValueError("give either workers (a local cluster) or scheduler, not both")
    workers = check_workers(workers)
    check_positive("timeout (--scheduler-timeout)", timeout)
    plan = plan_sweep(experiment_id_or_study, grid=grid, samples=samples, n_samples=n_samples,
                      seed=seed, overrides=overrides, imports=imports)
    metrics = list(metrics) if metrics is not None else (list(plan.default_metrics) or None)
    if metrics is not None and plan.declared_metrics is not None:
        unknown = [m for m in metrics if m not in plan.declared_metrics]
        if unknown:
            raise ValueError(f"unknown metric(s) {', '.join(unknown)}; the experiments' metrics: "
                             f"{', '.join(plan.declared_metrics)}")
    group = group if group is not None else plan.group
    groupable = (["arm"] if plan.kind == "study" else []) + ["experiment", *plan.param_columns]
    if group is not None and group not in groupable:
        raise ValueError(f"cannot group by {group!r}; valid: {', '.join(groupable)}")
    out = Path(out) if out is not None else Path("sweeps") / plan.id
    check_output_dir(out)
    store = ResultStore(out)
    atomic_write_json(out / "sweep.json", plan.manifest())
    keys = plan.keys
    records, todo = store.partition(keys, retry_failed=retry_failed)
    if progress:
        print(f"sweep {plan.id}: {len(plan.rows)} rows, {len(keys)} runs; "
              f"{len(keys) - len(todo)} already in {store.runs_dir}, {len(todo)} to run",
              file=sys.stderr)
    lost: dict[str, str] = {}
    if todo:
        with dask_client(workers, scheduler, len(todo), timeout) as client:
            _execute(client, plan, todo, store, records, lost, imports, progress)
    df = build_table(plan, records, lost)
    write_summary(df, out, metrics=metrics, group=group, grid=list(plan.spec.grid), plots=plots)
    df.attrs.update(total=len(df), runs=len(keys), ran=len(todo) - len(lost),
                    skipped=len(keys) - len(todo), failed=int((df["status"] != "ok").sum()),
                    lost=len(lost), out=str(out))
    return df
