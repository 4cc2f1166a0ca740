"""Experiments and claims as registered data.

An :class:`Experiment` is an id, a parameter set with defaults and units, a description,
the source it reproduces and a ``run`` function.  A :class:`Claim` is a statement of one of
the source documents together with the function that judges it from measured metrics.
Both live in module-level registries filled by the modules listed in
:mod:`drake_robctl.experiments.catalog`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from ..registry import Registry, UnknownIdError

__all__ = [
    "MAX_SIMULATED_TIME", "MAX_RATE", "MAX_SAMPLES", "MAX_GRID_POINTS",
    "Parameter", "Experiment", "Claim", "ClaimResult", "UnknownExperimentError",
    "UnknownParameterError", "register", "register_claim", "get_experiment",
    "experiments", "claims", "claim_metric", "EXPERIMENTS", "CLAIMS",
]


#: Upper bound of every simulated time (durations, holds, ramps; s): 10 simulated minutes,
#: 20-60 times the defaults; beyond it a run takes hours with no result a user wants.
MAX_SIMULATED_TIME = 600.0
#: Upper bound of sampling and logging rates (Hz): 10 kHz, 50-200 times the defaults.
MAX_RATE = 1.0e4
#: Upper bound of sample counts along a path or per random test (each one an IK or a solve).
MAX_SAMPLES = 10_000
#: Upper bound of points (or passes) along one axis of an evaluation grid.
MAX_GRID_POINTS = 1_000


class UnknownExperimentError(UnknownIdError):
    """An experiment id that is not registered; the message lists the valid ids."""


class UnknownParameterError(KeyError, ValueError):
    """A parameter name an experiment does not have; the message lists the valid names."""

    def __str__(self) -> str:
        return str(self.args[0])


@dataclass(frozen=True)
class Parameter:
    """One experiment parameter.

    Attributes
    ----------
    name : str
        Identifier used on the command line (``--set name=value``).
    default : bool, int, float, str or tuple of float
        Default value; its type decides how text values are parsed.
    unit : str
        Physical unit, ``""`` if dimensionless.
    description : str
        One line for ``robctl show``.
    low, high : float, optional
        Inclusive numeric bounds checked when the experiment is run.
    choices : tuple of str, optional
        Allowed values of a string parameter.
    """

    name: str
    default: Any
    unit: str = ""
    description: str = ""
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] | None = None

    def parse(self, value: Any) -> Any:
        """Convert ``value`` (text from the command line, or a Python value) to this type."""
        kind = type(self.default)
        try:
            if isinstance(value, str):
                text = value.strip()
                if kind is bool:
                    low = text.lower()
                    if low not in ("true", "false", "1", "0", "yes", "no"):
                        raise ValueError(text)
                    value = low in ("true", "1", "yes")
                elif kind is int:
                    value = int(float(text)) if float(text).is_integer() else int(text)
                elif kind is float:
                    value = float(text)
                elif kind is tuple:
                    value = tuple(float(v) for v in json.loads(text if text.startswith("[")
                                                               else f"[{text}]"))
                else:
                    value = text
            elif kind is tuple:
                value = tuple(float(v) for v in value)
            elif kind is float:
                value = float(value)
            elif kind is int:
                if float(value) != int(value):
                    raise ValueError(value)
                value = int(value)
            elif kind is bool:
                value = bool(value)
        except (TypeError, ValueError) as err:
            raise ValueError(f"parameter {self.name!r} expects a {kind.__name__}, got {value!r}") from err
        if kind is tuple and len(self.default) and len(value) != len(self.default):
            raise ValueError(f"parameter {self.name!r} expects {len(self.default)} values, "
                             f"got {len(value)}")
        if kind is tuple and (self.low is not None or self.high is not None):
            for entry in value:   # a bounded vector is bounded entry by entry
                if not (math.isfinite(entry) and (self.low is None or entry >= self.low)
                        and (self.high is None or entry <= self.high)):
                    raise ValueError(f"parameter {self.name!r} entries must be in "
                                     f"[{self.low if self.low is not None else '-inf'}, "
                                     f"{self.high if self.high is not None else 'inf'}], got "
                                     f"{entry!r}")
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            if not math.isfinite(value):
                raise ValueError(f"parameter {self.name!r} must be finite, got {value!r}")
            if (self.low is not None and value < self.low) or (self.high is not None and value > self.high):
                raise ValueError(f"parameter {self.name!r} must be in "
                                 f"[{self.low if self.low is not None else '-inf'}, "
                                 f"{self.high if self.high is not None else 'inf'}], got {value!r}")
        if self.choices is not None and value not in self.choices:
            raise ValueError(f"parameter {self.name!r} must be one of {', '.join(self.choices)}; "
                             f"got {value!r}")
        return value


@dataclass(frozen=True)
class Experiment:
    """A registered experiment: id, parameters, description and the function that runs it.

    ``run(params, ctx)`` receives the resolved parameters (a dict) and a
    :class:`~drake_robctl.experiments.runner.RunContext` to write figures, signals and
    animations into, and returns the metrics as a flat mapping of names to numbers.

    ``schemes`` names the entries of :data:`drake_robctl.schemes.catalog.CATALOG` whose
    diagram the experiment simulates (their pictures stand beside its figures in the report);
    ``metric_units`` gives the unit of a metric where it has one.

    Two hints for running many experiments at once (``robctl report --workers N``):
    ``cost`` is the rough wall time of a run with the defaults, in seconds (only the order
    of magnitude matters: a parallel report starts the costliest first, so that no long run is
    left alone at the end); ``reads_runs`` names the experiments whose finished runs in the
    same output folder this one reads, so a report starts it only once those of them it also
    runs have finished, as their earlier place in the report order gives a serial report.
    """

    id: str
    title: str
    source: str
    description: str
    parameters: tuple[Parameter, ...]
    run: Callable[[dict, Any], Mapping[str, float]]
    metrics: tuple[str, ...] = ()
    tags: tuple[str, ...] = field(default_factory=tuple)
    schemes: tuple[str, ...] = ()
    metric_units: Mapping[str, str] = field(default_factory=dict, hash=False)
    cost: float = 1.0
    reads_runs: tuple[str, ...] = ()

    def parameter(self, name: str) -> Parameter:
        for p in self.parameters:
            if p.name == name:
                return p
        raise UnknownParameterError(
            f"experiment {self.id!r} has no parameter {name!r}; valid parameters: "
            f"{', '.join(p.name for p in self.parameters)}")

    def defaults(self) -> dict[str, Any]:
        return {p.name: p.default for p in self.parameters}

    def resolve(self, overrides: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """Defaults updated with ``overrides``, each parsed and checked.

        Raises
        ------
        UnknownParameterError
            For a name the experiment does not have (the message lists the valid ones).
        ValueError
            For a value of the wrong type or outside its range.
        """
        params = self.defaults()
        for name, value in (overrides or {}).items():
            params[name] = self.parameter(name).parse(value)
        return params


@dataclass(frozen=True)
class ClaimResult:
    """A judged claim: what was measured (text) and whether the claim holds."""

    measured: str
    holds: bool


@dataclass(frozen=True)
class Claim:
    """A statement of a source document and how to judge it from metrics.

    ``evaluate(metrics_by_experiment)`` gets ``{experiment_id: metrics}`` for the
    experiments listed in ``experiments`` and returns a :class:`ClaimResult`.
    """

    id: str
    source: str
    text: str
    paper_value: str
    experiments: tuple[str, ...]
    evaluate: Callable[[Mapping[str, Mapping[str, float]]], ClaimResult]


def claim_metric(metrics: Mapping[str, Any], name: str) -> float:
    """A metric as a float for judging a claim: NaN when it is missing or null (not measured,
    or a diverged run)."""
    value = metrics.get(name)
    return float("nan") if value is None else float(value)


def _load() -> None:
    from . import catalog

    catalog.load_all()


EXPERIMENTS: Registry[Experiment] = Registry("experiment", loader=_load,
                                             unknown_error=UnknownExperimentError)
CLAIMS: Registry[Claim] = Registry("claim", loader=_load)


def register(experiment: Experiment) -> Experiment:
    """Add ``experiment`` to the registry (ids and its parameter names must be unique)."""
    names = [p.name for p in experiment.parameters]
    if len(set(names)) != len(names):
        raise ValueError(f"experiment {experiment.id!r} has duplicate parameter names")
    return EXPERIMENTS.add(experiment)


def register_claim(claim: Claim) -> Claim:
    """Add ``claim`` to the registry (ids must be unique)."""
    return CLAIMS.add(claim)


def get_experiment(experiment_id: str) -> Experiment:
    """The registered experiment ``experiment_id``.

    Raises
    ------
    UnknownExperimentError
        If no such id is registered; the message lists the valid ids.
    """
    return EXPERIMENTS.get(experiment_id)


def experiments() -> list[Experiment]:
    """All registered experiments, in registration order."""
    return EXPERIMENTS.items()


def claims() -> list[Claim]:
    """All registered claims, in registration order."""
    return CLAIMS.items()
