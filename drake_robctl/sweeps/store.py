"""The results store of a sweep: one JSON file per run, named by a content hash.

A run's key is the SHA-256 of the canonical JSON of its experiment id, its resolved
parameters and the package version (plus ``"short_run": true`` when
``ROBCTL_SHORT_RUN`` shortens the runs), so the same run has the same key in every process and
on every machine, and a new version or any changed parameter gives a new key.  Each run is
written atomically to ``out/runs/<key>.json``; a sweep that is interrupted at any point
finds every finished run there and runs only the missing ones.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from .. import __version__
from ..atomic_io import atomic_write_json, json_ready

__all__ = ["RunRecord", "ResultStore", "run_key", "canonical_json"]


def canonical_json(obj: Any) -> str:
    """Canonical JSON: sorted keys, no spaces, tuples as lists, non-finite floats rejected.

    Floats are written with :func:`repr` (the shortest text that reads back to the same
    double), so equal values give equal text in every process.
    """
    return json.dumps(json_ready(obj), sort_keys=True, separators=(",", ":"), allow_nan=False,
                      ensure_ascii=True)


def run_key(experiment_id: str, params: Mapping[str, Any], version: str = __version__,
            short_run: bool = False) -> str:
    """The store key of a run: hex SHA-256 of the canonical JSON of what determines it.

    Parameters
    ----------
    experiment_id : str
    params : mapping
        The *resolved* parameters (every parameter, parsed).
    version : str
        ``drake_robctl.__version__`` of the code that runs it.
    short_run : bool
        Whether ``ROBCTL_SHORT_RUN`` shortens the run (part of the key only when True).
    """
    content = {"experiment": experiment_id, "params": params, "version": version}
    if short_run:
        content["short_run"] = True
    return hashlib.sha256(canonical_json(content).encode("ascii")).hexdigest()


@dataclass(frozen=True)
class RunRecord:
    """One finished run, as stored in ``runs/<key>.json``.

    Attributes
    ----------
    key : str
        :func:`run_key` of ``experiment``, ``params``, ``version``, ``short_run``.
    experiment : str
    params : dict
        Resolved parameters (JSON form: tuples are lists).
    metrics : dict
        Flat metrics (``{}`` for a failed run); non-finite values are None.
    status : str
        ``"ok"`` or ``"failed"``.
    error : str
        ``"ExceptionType: message"`` of a failed run, ``""`` otherwise.
    elapsed : float
        Wall time of the run in the worker (s).
    version : str
        Package version that ran it.
    short_run : bool
    traceback : str
        Formatted traceback of a failed run.
    worker : str
        ``host:pid`` of the process that ran it.
    """

    key: str
    experiment: str
    params: dict
    metrics: dict
    status: str
    error: str
    elapsed: float
    version: str
    short_run: bool = False
    traceback: str = ""
    worker: str = ""

    def __post_init__(self):
        if self.status not in ("ok", "failed"):
            raise ValueError(f"status must be 'ok' or 'failed', got {self.status!r}")

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "RunRecord":
        fields = cls.__dataclass_fields__
        return cls(**{k: v for k, v in data.items() if k in fields})

    def to_dict(self) -> dict:
        return json_ready(asdict(self))

    def key_matches(self) -> bool:
        """True if :attr:`key` is the hash of this record's own content."""
        return self.key == run_key(self.experiment, self.params, self.version, self.short_run)


class ResultStore:
    """Run records under ``root/runs``, one atomically written JSON file per key.

    Parameters
    ----------
    root : path
        The sweep's output folder.
    """

    def __init__(self, root: str | os.PathLike):
        self.root = Path(root)
        self.runs_dir = self.root / "runs"

    def path(self, key: str) -> Path:
        return self.runs_dir / f"{key}.json"

    def put(self, record: RunRecord) -> Path:
        """Write ``record`` atomically (a crash leaves the old file or the new, never half)."""
        return atomic_write_json(self.path(record.key), record.to_dict())

    def get(self, key: str) -> RunRecord | None:
        """The record of ``key``, or None if absent, unreadable or not matching its key."""
        try:
            record = RunRecord.from_dict(json.loads(self.path(key).read_text()))
        except (OSError, ValueError, TypeError):
            return None
        return record if record.key == key and record.key_matches() else None

    def keys(self) -> set[str]:
        """Keys that have a file (temporary files of interrupted writes are not counted)."""
        try:
            names = os.listdir(self.runs_dir)
        except FileNotFoundError:
            return set()
        return {n[:-5] for n in names if n.endswith(".json") and not n.startswith(".")}

    def load(self, keys: Iterable[str]) -> dict[str, RunRecord]:
        """The valid records among ``keys`` (missing or invalid ones are left out)."""
        present = self.keys()
        out = {}
        for key in dict.fromkeys(keys):
            if key in present and (record := self.get(key)) is not None:
                out[key] = record
        return out

    def partition(self, keys: Iterable[str], retry_failed: bool = False
                  ) -> tuple[dict[str, RunRecord], list[str]]:
        """Split ``keys`` into the records to reuse and the keys still to run.

        Still to run: missing keys (or invalid records), and failed ones if ``retry_failed``.
        The keys keep their order, without duplicates.
        """
        keys = list(dict.fromkeys(keys))
        done = self.load(keys)
        if retry_failed:
            done = {k: r for k, r in done.items() if r.status != "failed"}
        return done, [k for k in keys if k not in done]

    def pending(self, keys: Iterable[str], retry_failed: bool = False) -> list[str]:
        """The keys among ``keys`` still to run (see :meth:`partition`)."""
        return self.partition(keys, retry_failed)[1]
