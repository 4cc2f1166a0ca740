"""The modules that register experiments and claims, in report order (imported on first use)."""

from __future__ import annotations

import importlib

__all__ = ["MODULES", "load_all"]

#: Experiment modules, in report order.  A module of this list that does not import is an
#: error that names it (a renamed chapter must not silently drop its experiments and claims).
MODULES: tuple[str, ...] = (
    "ch1_trajectories",
    "ch2_pd_gravity",
    "ch3_inverse_dynamics",
    "ch4_sliding_mode",
    "ch4_sample_period",
    "ch5_workspace",
    "ch6_uv_scanning",
    "dob_siso",
    "dob_rectangle",
    "spbm",
)

_loaded = False


def load_all() -> None:
    """Import every experiment module once (registering its experiments, claims, schemes)."""
    global _loaded
    if _loaded:
        return
    for name in MODULES:
        full = f"drake_robctl.experiments.{name}"
        try:
            importlib.import_module(full)
        except ModuleNotFoundError as err:
            if err.name == full:
                raise ImportError(f"experiment catalog: module {full!r} is listed in "
                                  f"drake_robctl.experiments.catalog.MODULES but does not exist") from err
            raise
    _loaded = True
