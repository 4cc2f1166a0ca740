"""The catalog of block schemes: every figure of the documents that the package draws.

One explicit list (:data:`CATALOG`), the single source of ``robctl diagrams``,
``diagrams/INDEX.md`` and the diagram tests.  Each entry names the document, the figure it
mirrors, a title and the builder that makes it with the document's default settings
(``build() -> Scheme``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from ..registry import Registry, UnknownIdError
from . import controller_insides, joint_space

__all__ = ["SchemeEntry", "CATALOG", "SCHEMES", "UnknownSchemeError"]


class UnknownSchemeError(UnknownIdError):
    """A block-scheme name that is not in the catalog; the message lists the valid ones."""


@dataclass(frozen=True)
class SchemeEntry:
    """One block scheme of a source document.

    Attributes
    ----------
    name : str
        File stem of the picture (``diagrams/<name>.svg``).
    document : str
        Source document (``"001"``, ``"002"``, ``"003"``).
    figure : str
        The figure it mirrors, e.g. ``"Fig. 3.1"``.
    title : str
        What the scheme is.
    build : callable
        ``build() -> Scheme`` with the document's default settings.
    max_depth : int
        Depth at which nested diagrams are expanded in the picture.
    """

    name: str
    document: str
    figure: str
    title: str
    build: Callable
    max_depth: int = 1


# The entries, in document order.  Each builder is called with the document's settings.
CATALOG: tuple[SchemeEntry, ...] = (
    # ---- document 001, chapters 2-4 (joint space) ----------------------------------------
    SchemeEntry("pd_gravity_linear", "001", "§2.2",
                "PD + gravity compensation tracking the straight segment "
                "(Simulink Scheme Linear trajectory)",
                joint_space.default_pd_gravity_linear),
    SchemeEntry("pd_gravity_circular", "001", "§2.3",
                "PD + gravity compensation tracking the circle (Simulink Scheme Circular trajectory)",
                joint_space.default_pd_gravity_circular),
    SchemeEntry("inverse_dynamics", "001", "Fig. 3.1",
                "inverse dynamics control of the (uncertain) Puma along a jtraj "
                "(Simulink inverse dynamic scheme)",
                joint_space.default_inverse_dynamics),
    SchemeEntry("inverse_dynamics_controller", "001", "Fig. 3.2",
                "inside the inverse dynamics controller: y = q̈d + Kp q̃ + Kd q̃̇, "
                "u = M̂(q) y + n̂(q, q̇) (Simulink controller inverse dynamic scheme)",
                controller_insides.default_inverse_dynamics_controller),
    SchemeEntry("sliding_mode", "001", "Fig. 4.1",
                "robust sliding-mode control of the uncertain Puma along a jtraj, with scopes of "
                "z and V (Simulink robust control scheme)",
                joint_space.default_sliding_mode),
    SchemeEntry("sliding_mode_compensation", "001", "Fig. 4.2",
                "inside the sliding-mode controller: z = DᵀQξ, robust compensation w(z), "
                "y = q̈d + Kp q̃ + Kd q̃̇ + w, u = M̂ y + n̂ (Simulink compensation control scheme)",
                controller_insides.default_sliding_mode_compensation),
    # ---- end 001 chapters 2-4 -------------------------------------------------------------
    # ---- document 001, chapters 5-6 (workspace, UV-lamp scanning) -------------------------
    # ---- end 001 chapters 5-6 -------------------------------------------------------------
    # ---- document 003 (disturbance observers) ---------------------------------------------
    # ---- end 003 --------------------------------------------------------------------------
    # ---- document 002 (Stewart platform) --------------------------------------------------
    # ---- end 002 --------------------------------------------------------------------------
)

SCHEMES: Registry[SchemeEntry] = Registry("block scheme", key=lambda e: e.name,
                                          unknown_error=UnknownSchemeError)
for _entry in CATALOG:
    SCHEMES.add(_entry)
