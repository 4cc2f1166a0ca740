"""Rendering the catalog's block schemes into a folder of pictures with an index."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from tqdm.auto import tqdm

from ..atomic_io import atomic_write_text
from ..visualization.diagram_render import render_diagram
from .catalog import CATALOG, SchemeEntry

__all__ = ["render_schemes", "index_markdown"]


def index_markdown(entries: Sequence[SchemeEntry] = CATALOG) -> str:
    """``INDEX.md``: one row per scheme, the picture, the document and figure it mirrors."""
    lines = ["# Block schemes", "",
             "Rendered from the live Drake diagrams by `robctl diagrams` (do not edit by hand).", "",
             "| picture | document | mirrors | scheme |", "|---|---|---|---|"]
    for s in entries:
        lines.append(f"| [{s.name}.svg]({s.name}.svg) | {s.document} | {s.figure} | {s.title} |")
    return "\n".join(lines) + "\n"


def render_schemes(out: str | Path = "diagrams", *, only: Sequence[str] | None = None,
                   entries: Sequence[SchemeEntry] = CATALOG, progress: bool = True) -> list[Path]:
    """Build every catalog scheme (or ``only`` these) and render it to ``out/<name>.svg``;
    write ``out/INDEX.md`` for all of ``entries``.

    Raises
    ------
    ValueError
        For a name in ``only`` that is not in the catalog (the message lists the valid ones).
    """
    out = Path(out)
    names = [s.name for s in entries]
    if only:
        unknown = sorted(set(only) - set(names))
        if unknown:
            raise ValueError(f"unknown scheme(s) {unknown}; valid: {', '.join(names)}")
    chosen = [s for s in entries if not only or s.name in only]
    paths = []
    for entry in tqdm(chosen, desc="diagrams", unit="scheme", disable=not progress):
        scheme = entry.build()
        paths.append(render_diagram(scheme.diagram, out / f"{entry.name}.svg",
                                    max_depth=entry.max_depth))
    atomic_write_text(out / "INDEX.md", index_markdown(entries))
    return paths
