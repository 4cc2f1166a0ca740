"""What a sweep varies: a parameter grid, random samples, fixed overrides.

A sweep is the Cartesian product of its grid points with its ``N`` random samples (either may
be absent).  Grid values are text as typed on the command line (``--grid tau=0.1,0.2`` or
``--grid tau=linspace:0.1:1:10``) or Python sequences; random parameters are drawn from a
:class:`Distribution` with a seed.  Every value is parsed and range-checked by the
experiment's own :meth:`~drake_robctl.experiments.registry.Parameter.parse` before anything
runs.

Sampling is reproducible *per key*: the values of ``key`` come from their own generator,
seeded by ``(seed, crc32(key))``, so the draws of one parameter do not change when another
sampled parameter is added, and every arm of a study sees the same perturbations.
"""

from __future__ import annotations

import itertools
import math
import zlib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..validation import parse_assignments

__all__ = ["DISTRIBUTIONS", "Distribution", "Point", "SweepSpec", "parse_assignments",
           "grid_values", "check_keys"]

#: Distribution kinds and their argument names (``kind:arg1:arg2...``).
DISTRIBUTIONS: dict[str, tuple[str, ...]] = {
    "uniform": ("low", "high"),
    "loguniform": ("low", "high"),
    "normal": ("mean", "std"),
    "truncnormal": ("mean", "std", "low", "high"),
}


def _split_top_level(text: str) -> list[str]:
    """Split on commas that are not inside brackets (so tuple values ``[1,2],[3,4]`` survive)."""
    parts, depth, start = [], 0, 0
    for i, ch in enumerate(text):
        if ch in "[(":
            depth += 1
        elif ch in "])":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append(text[start:i])
            start = i + 1
    parts.append(text[start:])
    return [p.strip() for p in parts]


def _floats(key: str, text: str, args: Sequence[str], names: Sequence[str]) -> list[float]:
    if len(args) != len(names):
        raise ValueError(f"{key!r}: {text!r} needs {len(names)} numbers ({':'.join(names)})")
    try:
        values = [float(a) for a in args]
    except ValueError:
        raise ValueError(f"{key!r}: {text!r} has a value that is not a number") from None
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"{key!r}: {text!r} has a non-finite value")
    return values


def grid_values(key: str, value: Any) -> tuple:
    """The grid values of ``key``: a sequence as is, or text expanded.

    Text is ``v1,v2,...`` (commas inside ``[...]`` belong to a tuple value),
    ``linspace:a:b:n`` (``n`` evenly spaced values from ``a`` to ``b``) or ``geomspace:a:b:n``
    (``n`` values evenly spaced in log scale, ``0 < a, b``).  The values are not parsed here
    (that needs the experiment's parameter): see :meth:`SweepSpec.check`.

    Raises
    ------
    ValueError
        For an empty grid or a malformed range, naming ``key``.
    """
    if isinstance(value, str):
        text = value.strip()
        head, _, rest = text.partition(":")
        if head in ("linspace", "geomspace"):
            a, b, n = _floats(key, text, rest.split(":"), ("start", "stop", "count"))
            if not n.is_integer() or n < 1:
                raise ValueError(f"{key!r}: the count of {text!r} must be a positive integer")
            if head == "geomspace" and (a <= 0 or b <= 0):
                raise ValueError(f"{key!r}: geomspace needs positive end points, got {text!r}")
            space = np.linspace if head == "linspace" else np.geomspace
            values = tuple(float(v) for v in space(a, b, int(n)))
        else:
            values = tuple(_split_top_level(text)) if text else ()
            if any(v == "" for v in values):
                raise ValueError(f"{key!r}: empty value in grid {text!r}")
    elif isinstance(value, Iterable):
        values = tuple(value)
    else:
        values = (value,)
    if not values:
        raise ValueError(f"grid of {key!r} is empty")
    return values


@dataclass(frozen=True)
class Distribution:
    """A random distribution of one float parameter.

    Attributes
    ----------
    kind : str
        ``uniform`` (on ``[low, high]``), ``loguniform`` (log-uniform on ``[low, high]``,
        ``0 < low < high``), ``normal`` (``mean``, ``std``) or ``truncnormal`` (a normal
        restricted to ``[low, high]``).
    args : tuple of float
        The arguments, in the order of :data:`DISTRIBUTIONS`.
    """

    kind: str
    args: tuple[float, ...]

    @classmethod
    def parse(cls, text: str, key: str = "?") -> "Distribution":
        """``kind:arg1:arg2...`` (e.g. ``uniform:0.8:1.2``, ``normal:1:0.05``).

        Raises
        ------
        ValueError
            For an unknown kind (the message lists the valid ones), a wrong number of
            arguments or inconsistent ones (``low >= high``, ``std <= 0``), naming ``key``.
        """
        kind, *args = str(text).strip().split(":")
        if kind not in DISTRIBUTIONS:
            raise ValueError(f"{key!r}: unknown distribution {kind!r} in {text!r}; valid: "
                             + ", ".join(f"{k}:{':'.join(v)}" for k, v in DISTRIBUTIONS.items()))
        return cls(kind, tuple(_floats(key, text, args, DISTRIBUTIONS[kind])))._checked(key)

    def _checked(self, key: str) -> "Distribution":
        if self.kind not in DISTRIBUTIONS:
            raise ValueError(f"{key!r}: unknown distribution {self.kind!r}; valid: "
                             f"{', '.join(DISTRIBUTIONS)}")
        names = DISTRIBUTIONS[self.kind]
        a = dict(zip(names, self.args))
        if len(self.args) != len(names):
            raise ValueError(f"{key!r}: {self.kind} needs {len(names)} arguments")
        if "std" in a and a["std"] <= 0:
            raise ValueError(f"{key!r}: {self} needs std > 0")
        if "low" in a and a["low"] >= a["high"]:
            raise ValueError(f"{key!r}: {self} needs low < high")
        if self.kind == "loguniform" and a["low"] <= 0:
            raise ValueError(f"{key!r}: {self} needs low > 0")
        return self

    def __str__(self) -> str:
        return ":".join([self.kind, *(repr(float(a)) for a in self.args)])

    def draw(self, n: int, seed: int, key: str) -> np.ndarray:
        """``n`` reproducible draws for ``key``: the generator is seeded by ``(seed, crc32(key))``."""
        rng = np.random.default_rng(np.random.SeedSequence([int(seed), zlib.crc32(key.encode())]))
        if self.kind == "uniform":
            return rng.uniform(self.args[0], self.args[1], n)
        if self.kind == "loguniform":
            return np.exp(rng.uniform(math.log(self.args[0]), math.log(self.args[1]), n))
        mean, std = self.args[:2]
        if self.kind == "normal":
            return rng.normal(mean, std, n)
        from scipy.stats import truncnorm

        low, high = self.args[2:]
        return truncnorm.rvs((low - mean) / std, (high - mean) / std, loc=mean, scale=std,
                             size=n, random_state=rng)


@dataclass(frozen=True)
class Point:
    """One set of swept values: ``values`` (grid values and samples), the grid point's index
    and the sample's index (None without sampling)."""

    values: dict
    grid_index: int
    sample: int | None


def check_keys(experiment, keys: Iterable[str], option: str) -> None:
    """Raise ``ValueError`` naming the first of ``keys`` that ``experiment`` lacks, with the
    list of its valid parameter names."""
    valid = [p.name for p in experiment.parameters]
    for key in keys:
        if key not in valid:
            raise ValueError(f"{option} {key!r}: experiment {experiment.id!r} has no parameter "
                             f"{key!r}; valid parameters: {', '.join(valid)}")


@dataclass(frozen=True)
class SweepSpec:
    """A grid and/or random samples, with fixed overrides.

    Build it with :meth:`build`, which normalises and checks it.

    Attributes
    ----------
    grid : dict of str to tuple
        Values of each grid key; the grid is their Cartesian product (last key fastest).
    samples : dict of str to Distribution
        Distribution of each sampled key.
    n_samples : int
        Number of random samples (``0`` without sampling).
    seed : int
        Seed of the samples (non-negative).
    overrides : dict
        Fixed parameter values of every run.
    """

    grid: dict = field(default_factory=dict)
    samples: dict = field(default_factory=dict)
    n_samples: int = 0
    seed: int = 0
    overrides: dict = field(default_factory=dict)

    @classmethod
    def build(cls, grid: Mapping[str, Any] | None = None,
              samples: Mapping[str, Any] | None = None, n_samples: int = 0, seed: int = 0,
              overrides: Mapping[str, Any] | None = None) -> "SweepSpec":
        """Normalise text or Python values into a checked spec.

        Parameters
        ----------
        grid : mapping, optional
            ``key -> values``: a sequence, or text as for :func:`grid_values`.
        samples : mapping, optional
            ``key -> distribution``: a :class:`Distribution` or its text (``uniform:a:b``).
        n_samples : int
            Number of random samples; needs at least one sampled key, and vice versa.
        seed : int
            Non-negative seed.
        overrides : mapping, optional
            Fixed values.

        Raises
        ------
        ValueError
            For a malformed grid or distribution, a key given twice (grid, sample and fixed
            keys must be distinct), samples without sampled keys or the reverse.
        """
        grid = {str(k): grid_values(str(k), v) for k, v in (grid or {}).items()}
        samples = {str(k): v._checked(str(k)) if isinstance(v, Distribution)
                   else Distribution.parse(v, str(k)) for k, v in (samples or {}).items()}
        overrides = dict(overrides or {})
        if isinstance(n_samples, bool) or int(n_samples) != n_samples or n_samples < 0:
            raise ValueError(f"the number of samples must be an integer >= 0, got {n_samples!r}")
        if isinstance(seed, bool) or int(seed) != seed or seed < 0:
            raise ValueError(f"the seed must be an integer >= 0, got {seed!r}")
        if samples and not n_samples:
            raise ValueError(f"sampled keys {', '.join(samples)} need a number of samples > 0 "
                             "(--samples N)")
        if n_samples and not samples:
            raise ValueError("--samples N needs at least one sampled key (--sample key=dist)")
        named = {"grid": grid, "sample": samples, "fixed": overrides}
        for a, b in itertools.combinations(named, 2):
            both = set(named[a]) & set(named[b])
            if both:
                raise ValueError(f"{', '.join(sorted(both))} given both as {a} and {b} key")
        return cls(grid, samples, int(n_samples), int(seed), overrides)

    @property
    def keys(self) -> tuple[str, ...]:
        """The swept keys: grid keys, then sampled keys."""
        return tuple(self.grid) + tuple(self.samples)

    def sample_values(self) -> dict[str, np.ndarray]:
        """The ``n_samples`` draws of each sampled key (reproducible with :attr:`seed`)."""
        return {k: d.draw(self.n_samples, self.seed, k) for k, d in self.samples.items()}

    def points(self) -> list[Point]:
        """Every grid point combined with every sample (one point when neither is given)."""
        combos = list(itertools.product(*self.grid.values()))
        drawn = self.sample_values()
        out = []
        for g, combo in enumerate(combos):
            values = dict(zip(self.grid, combo))
            if not self.n_samples:
                out.append(Point(values, g, None))
                continue
            for s in range(self.n_samples):
                out.append(Point({**values, **{k: float(v[s]) for k, v in drawn.items()}}, g, s))
        return out

    def check(self, experiment, fixed: Mapping[str, Any] | None = None) -> None:
        """Check that ``experiment`` has every key and accepts every grid and fixed value.

        ``fixed`` are further fixed values (a study arm's); they must not repeat a swept key.
        Sampled keys must be float parameters.

        Raises
        ------
        ValueError
            Naming the key (and listing the valid parameter names for an unknown one).
        """
        fixed = dict(fixed or {})
        check_keys(experiment, self.grid, "--grid")
        check_keys(experiment, self.samples, "--sample")
        check_keys(experiment, self.overrides, "--set")
        check_keys(experiment, fixed, "fixed override")
        clash = set(fixed) & (set(self.keys) | set(self.overrides))
        if clash:
            raise ValueError(f"{', '.join(sorted(clash))}: fixed by the study arm, cannot also "
                             "be swept or set")
        for key, values in self.grid.items():
            param = experiment.parameter(key)
            for v in values:
                try:
                    param.parse(v)
                except ValueError as err:
                    raise ValueError(f"--grid {key!r}: {err}") from None
        for key in self.samples:
            param = experiment.parameter(key)
            if type(param.default) is not float:
                raise ValueError(f"--sample {key!r}: parameter {key!r} is a "
                                 f"{type(param.default).__name__}; only float parameters can "
                                 "be sampled (use --grid)")
        for key, v in {**self.overrides, **fixed}.items():
            try:
                experiment.parameter(key).parse(v)
            except ValueError as err:
                raise ValueError(f"{'--set' if key in self.overrides else 'fixed override'} "
                                 f"{key!r}: {err}") from None
