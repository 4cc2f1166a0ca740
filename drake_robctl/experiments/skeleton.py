"""The one shape every experiment module follows.

An experiment is five parts, each a plain function, composed here into the registered
:class:`~drake_robctl.experiments.registry.Experiment`:

* **parameters**: a tuple of :class:`~drake_robctl.experiments.registry.Parameter`
  (names, defaults, units, ranges: the command line's interface);
* **study** ``study(params) -> result``: builds the block scheme through
  :mod:`drake_robctl.schemes`, simulates it and returns what was computed (logs, scheme,
  trajectory, ...), no files written (an experiment that collects other experiments' finished
  runs, such as ``spbm-tables``, names them in ``reads_runs`` and gets
  ``study(params, ctx)``, ``ctx`` telling where the runs are);
* **measure** ``measure(result, params) -> dict``: the metrics, a flat mapping of names to
  numbers;
* **figures** ``figures(result, params, ctx)``: the pictures (called only when the run wants
  plots);
* **record** ``record(result, params, ctx)``: logged signals and the animation (optional).

Claims are registered beside the experiments with
:func:`~drake_robctl.experiments.registry.register_claim`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from ..schemes.catalog import SCHEMES
from .registry import Experiment, Parameter, register

__all__ = ["define_experiment"]


def define_experiment(*, id: str, title: str, source: str, description: str,
                      parameters: tuple[Parameter, ...],
                      study: Callable[[dict], Any],
                      measure: Callable[[Any, dict], Mapping[str, float]],
                      figures: Callable[[Any, dict, Any], None] | None = None,
                      record: Callable[[Any, dict, Any], None] | None = None,
                      metrics: tuple[str, ...] = (), tags: tuple[str, ...] = (),
                      reads_runs: tuple[str, ...] = (), schemes: tuple[str, ...] = (),
                      metric_units: Mapping[str, str] | None = None,
                      cost: float = 1.0) -> Experiment:
    """Register an experiment made of a study, its metrics, figures and recorded signals.

    Parameters
    ----------
    id, title, source, description
        As :class:`~drake_robctl.experiments.registry.Experiment`.
    parameters : tuple of Parameter
    study : callable
        ``study(params) -> result`` (``study(params, ctx)`` when ``reads_runs`` is not empty).
    measure : callable
        ``measure(result, params) -> metrics``.
    figures : callable, optional
        ``figures(result, params, ctx)``; called only when ``ctx.plots``.
    record : callable, optional
        ``record(result, params, ctx)``: signals (``ctx.save_signals``) and animation.
    metrics : tuple of str
        The metric names the experiment guarantees.
    tags : tuple of str
    reads_runs : tuple of str
        Ids of the experiments whose finished runs the study reads beside this run's folder
        (``ctx.out_dir.parent``); when not empty the study is called as
        ``study(params, ctx)``, and a parallel report starts this experiment after those.
    schemes : tuple of str
        Names of the catalog block schemes (:data:`drake_robctl.schemes.catalog.CATALOG`)
        the study simulates; the report shows their pictures beside the figures.
    metric_units : mapping, optional
        ``{metric: unit}`` for the metrics that have a unit.
    cost : float
        Rough wall seconds of a run with the defaults; a parallel report starts the
        costliest experiments first.

    Returns
    -------
    Experiment
        The registered experiment.

    Raises
    ------
    UnknownSchemeError
        For a name in ``schemes`` that is not in the catalog.
    """
    for name in schemes:
        SCHEMES.get(name)

    def run(params: dict, ctx) -> Mapping[str, float]:
        result = study(params, ctx) if reads_runs else study(params)
        values = measure(result, params)
        if record is not None:
            record(result, params, ctx)
        if figures is not None and ctx.plots:
            figures(result, params, ctx)
        return values

    run.__doc__ = f"Run experiment {id!r}: study, measure, record, figures."
    return register(Experiment(id=id, title=title, source=source, description=description,
                               parameters=parameters, run=run, metrics=metrics, tags=tags,
                               schemes=tuple(schemes), metric_units=dict(metric_units or {}),
                               cost=float(cost), reads_runs=tuple(reads_runs)))
