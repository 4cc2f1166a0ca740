"""The modules that register experiments, claims and block schemes (imported on first use)."""

from __future__ import annotations

import importlib
import importlib.util

__all__ = ["MODULES", "load_all"]

#: Experiment modules, in report order.  A module of this list that is not present in the
#: installed package (a chapter not written yet) is passed over; an error *inside* a present
#: module is raised, never hidden.
MODULES: tuple[str, ...] = (
    "ch1_trajectories",
    "ch2_pd_gravity",
    "ch3_inverse_dynamics",
    "ch4_sliding_mode",
    "ch5_workspace",
    "ch6_uv_scanning",
    "dob_siso",
    "dob_rectangle",
    "spbm",
    "robustness_studies",
)

_loaded = False


def load_all() -> None:
    """Import every experiment module once (registering its experiments, claims, schemes)."""
    global _loaded
    if _loaded:
        return
    for name in MODULES:
        full = f"drake_robctl.experiments.{name}"
        if importlib.util.find_spec(full) is not None:
            importlib.import_module(full)
    _loaded = True
