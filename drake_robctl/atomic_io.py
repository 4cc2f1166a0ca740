"""Atomic file and directory writes: a crash never leaves a half-written result."""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import uuid
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["atomic_write_bytes", "atomic_write_text", "atomic_write_json", "json_ready",
           "replace_directory", "make_staging_dir", "current_umask", "OutputPathError",
           "check_output_dir"]


class OutputPathError(OSError):
    """An output folder that cannot be created or written; the message says which and why."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


def check_output_dir(path: str | os.PathLike, option: str = "--out") -> Path:
    """Create folder ``path`` (with its parents) and check that it can be written into.

    Called before any work starts, so that a bad ``--out`` is one line at once instead of a
    traceback after minutes of simulation.

    Raises
    ------
    OutputPathError
        Naming ``option``, the path and the reason (an existing file, a path under a file, a
        read-only or virtual file system such as ``/proc``, no permission).
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise OutputPathError(f"{option} {str(path)!r} is an existing file, not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".robctl-write-check-", dir=path)
        os.close(fd)
        os.unlink(probe)
    except OSError as err:
        reason = err.strerror or str(err)
        raise OutputPathError(f"{option} {str(path)!r} cannot be created or written: "
                              f"{reason}") from err
    return path


def current_umask() -> int:
    """The process's file-mode creation mask (read without changing it where Linux allows)."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)  # elsewhere: set and restore (not atomic across threads)
    os.umask(mask)
    return mask


def make_staging_dir(parent: str | os.PathLike, prefix: str) -> Path:
    """A new uniquely named folder in ``parent`` with the mode the umask gives (0755 under 022).

    :func:`tempfile.mkdtemp` creates 0700 folders (private to their owner whatever the umask);
    a result folder moved into place from it must be as readable as any folder the user makes.
    """
    path = Path(tempfile.mkdtemp(prefix=prefix, dir=parent))
    os.chmod(path, 0o777 & ~current_umask())
    return path


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder and ``os.replace``.

    The file gets the permissions the umask gives a new file (0644 under umask 022).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            # mkstemp creates 0600; the result gets the mode of any file the user writes (umask)
            os.fchmod(fh.fileno(), 0o666 & ~current_umask())
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Atomically write ``text`` (UTF-8) to ``path``."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def json_ready(value: Any) -> Any:
    """Convert numpy scalars/arrays and non-finite floats (to ``None``) for strict JSON."""
    if isinstance(value, Mapping):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_ready(value.tolist())
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if np.isfinite(v) else None
    return value


def atomic_write_json(path: str | os.PathLike, obj: Any) -> Path:
    """Atomically write ``obj`` as strict JSON (NaN/inf become ``null``)."""
    return atomic_write_text(path, json.dumps(json_ready(obj), indent=2, sort_keys=False,
                                              allow_nan=False) + "\n")


def replace_directory(staging: Path, target: Path) -> Path:
    """Move the finished ``staging`` folder to ``target``, replacing any previous one.

    The previous folder is renamed aside first and deleted only after the new one is in
    place, so at every instant ``target`` is either the complete old or the complete new result.
    """
    staging, target = Path(staging), Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    old = None
    if target.exists():
        old = target.with_name(f".{target.name}.old-{uuid.uuid4().hex[:8]}")
        os.replace(target, old)
    os.replace(staging, target)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
    return target
