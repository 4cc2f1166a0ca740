"""The modules that register experiments, claims and block schemes (imported on first use)."""

from __future__ import annotations

import importlib

__all__ = ["MODULES", "load_all"]

#: Experiment modules, in report order.
MODULES: tuple[str, ...] = (
)

_loaded = False


def load_all() -> None:
    """Import every experiment module once (registering its experiments, claims, schemes)."""
    global _loaded
    if _loaded:
        return
    _loaded = True
    for name in MODULES:
        importlib.import_module(f"drake_robctl.experiments.{name}")
