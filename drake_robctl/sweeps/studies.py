"""Registered sweep studies: several arms compared on the same sweep.

A :class:`Study` is an id, a description, a list of *arms* (each a label, an experiment id
and the fixed overrides that make the arm, e.g. one controller variant) and the sweep they
share (a grid and/or random samples).  ``robctl sweep STUDY_ID`` runs every arm over the same
points: the samples depend only on the seed and the key, so all arms are compared on
identical perturbations.  The rows carry the arm's label in the column ``arm``.

Studies are registered with :func:`register_study` by the modules of :data:`STUDY_MODULES`
(:mod:`drake_robctl.sweeps.robustness_studies`).
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..registry import Registry, UnknownIdError
from .spec import SweepSpec

__all__ = ["Arm", "Study", "UnknownStudyError", "register_study", "get_study", "studies"]


class UnknownStudyError(UnknownIdError):
    """A study id that is not registered; the message lists the valid ids."""


@dataclass(frozen=True)
class Arm:
    """One arm of a study: ``experiment`` run with the fixed ``overrides``, shown as ``label``."""

    label: str
    experiment: str
    overrides: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Study:
    """A registered comparison of arms over a shared sweep.

    Attributes
    ----------
    id : str
        Identifier for ``robctl sweep``.
    description : str
    arms : sequence of Arm or (label, experiment_id, overrides) tuples
        Labels must be unique; an arm's fixed keys may not be swept.
    grid : mapping
        Grid of the sweep (as :meth:`SweepSpec.build`).
    samples : mapping
        Sampled keys and their distributions (``"normal:1:0.1"`` or Distribution).
    n_samples : int
        Number of random samples.
    seed : int
        Default seed (``--seed`` replaces it).
    group : str
        Column the distribution plots group by (``"arm"``, or a grid key).
    metrics : tuple of str
        Metrics plotted by default (empty: every numeric metric, capped).
    """

    id: str
    description: str
    arms: Sequence[Arm]
    grid: Mapping[str, Any] = field(default_factory=dict)
    samples: Mapping[str, Any] = field(default_factory=dict)
    n_samples: int = 0
    seed: int = 0
    group: str = "arm"
    metrics: tuple[str, ...] = ()

    def __post_init__(self):
        arms = tuple(a if isinstance(a, Arm) else Arm(*a) for a in self.arms)
        if not arms:
            raise ValueError(f"study {self.id!r} has no arms")
        labels = [a.label for a in arms]
        if len(set(labels)) != len(labels):
            raise ValueError(f"study {self.id!r} has duplicate arm labels: {labels}")
        object.__setattr__(self, "arms", arms)
        object.__setattr__(self, "metrics", tuple(self.metrics))
        self.spec()  # a malformed grid or distribution is an error at registration

    def spec(self, *, grid: Mapping[str, Any] | None = None,
             samples: Mapping[str, Any] | None = None, n_samples: int | None = None,
             seed: int | None = None, overrides: Mapping[str, Any] | None = None) -> SweepSpec:
        """The study's sweep, with grid/sample keys added or replaced and the count, seed and
        fixed overrides replaced where given."""
        return SweepSpec.build({**self.grid, **(grid or {})}, {**self.samples, **(samples or {})},
                               self.n_samples if n_samples is None else n_samples,
                               self.seed if seed is None else seed, overrides)


#: The modules that define the registered studies (imported on first look-up; one that does
#: not import is an error that names it).
STUDY_MODULES: tuple[str, ...] = ("drake_robctl.sweeps.robustness_studies",)


def _load() -> None:
    for name in STUDY_MODULES:
        importlib.import_module(name)


STUDIES: Registry[Study] = Registry("study", loader=_load, unknown_error=UnknownStudyError)


def register_study(study: Study) -> Study:
    """Add ``study`` to the registry (ids must be unique)."""
    return STUDIES.add(study)


def get_study(study_id: str) -> Study:
    """The registered study ``study_id``.

    Raises
    ------
    UnknownStudyError
        If no such id is registered; the message lists the valid ids.
    """
    return STUDIES.get(study_id)


def studies() -> list[Study]:
    """All registered studies, in registration order."""
    return STUDIES.items()
