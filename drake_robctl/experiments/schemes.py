"""Block schemes: each report figure's scheme as a live Drake diagram, rendered to ``diagrams/``."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from tqdm.auto import tqdm

from ..atomic_io import atomic_write_text
from ..visualization.diagram_render import render_diagram

__all__ = ["BlockScheme", "register_scheme", "schemes", "render_schemes"]


@dataclass(frozen=True)
class BlockScheme:
    """A block scheme of a source document and the builder of its Drake diagram.

    Attributes
    ----------
    name : str
        File stem of the picture (``diagrams/<name>.svg``).
    figure : str
        The figure it mirrors, e.g. ``"001 Fig. 3.1"``.
    title : str
        What the scheme is.
    build : callable
        ``build() -> Diagram`` with default parameters.
    max_depth : int
        Depth at which nested diagrams are expanded in the picture.
    """

    name: str
    figure: str
    title: str
    build: Callable
    max_depth: int = 1


_SCHEMES: dict[str, BlockScheme] = {}


def register_scheme(scheme: BlockScheme) -> BlockScheme:
    if scheme.name in _SCHEMES and _SCHEMES[scheme.name] is not scheme:
        raise ValueError(f"block scheme {scheme.name!r} is already registered")
    _SCHEMES[scheme.name] = scheme
    return scheme


def schemes() -> list[BlockScheme]:
    from . import catalog

    catalog.load_all()
    return list(_SCHEMES.values())


def render_schemes(out: str | Path = "diagrams", *, only: list[str] | None = None) -> list[Path]:
    """Render every registered scheme to ``out/<name>.svg`` and write ``out/INDEX.md``."""
    out = Path(out)
    chosen = [s for s in schemes() if only is None or s.name in only]
    if only:
        unknown = sorted(set(only) - {s.name for s in chosen})
        if unknown:
            raise ValueError(f"unknown scheme(s) {unknown}; valid: {', '.join(s.name for s in schemes())}")
    paths = []
    for scheme in tqdm(chosen, desc="diagrams", unit="scheme"):
        paths.append(render_diagram(scheme.build(), out / f"{scheme.name}.svg",
                                    max_depth=scheme.max_depth))
    lines = ["# Block schemes", "",
             "Rendered from the live Drake diagrams by `robctl diagrams` (do not edit by hand).", "",
             "| picture | mirrors | scheme |", "|---|---|---|"]
    for s in schemes():
        lines.append(f"| [{s.name}.svg]({s.name}.svg) | {s.figure} | {s.title} |")
    atomic_write_text(out / "INDEX.md", "\n".join(lines) + "\n")
    return paths
