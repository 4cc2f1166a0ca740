"""Rendering the catalog's block schemes: pictures (SVG, PNG) with an index, and the SVG of one.

Every picture is :meth:`Scheme.svg <drake_robctl.schemes.Scheme.svg>`'s block scheme of the
live diagram (:mod:`drake_robctl.visualization.block_scheme`), drawn at the catalog entry's
``max_depth`` and captioned with its document and figure.  ``robctl diagrams`` is
:func:`render_schemes`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from tqdm.auto import tqdm

from ..atomic_io import atomic_write_text
from ..visualization.block_scheme import (
    block_scheme_dot,
    block_scheme_svg,
    render_block_scheme,
)
from .catalog import CATALOG, SCHEMES, SchemeEntry
from .scheme import Scheme
from .titles import SIGNALS, scheme_titles

__all__ = ["render_schemes", "index_markdown", "scheme_dot", "scheme_svg", "caption",
           "picture_options"]

#: The formats written for every scheme (the first is the one the index shows).
FORMATS = ("svg", "png")


def caption(entry: SchemeEntry) -> str:
    """The picture's caption: document, figure and the scheme's name."""
    return f"Document {entry.document}, {entry.figure}: {entry.name}"


def picture_options(entry: SchemeEntry, scheme: Scheme) -> dict:
    """The options of :func:`~drake_robctl.visualization.block_scheme.block_scheme_dot` that
    draw ``scheme`` (built by ``entry``) as its picture."""
    return {"max_depth": entry.max_depth, "titles": scheme_titles(scheme.diagram),
            "signals": SIGNALS, "caption": caption(entry)}


def scheme_dot(name: str) -> str:
    """The DOT text of catalog scheme ``name`` as the pictures draw it.

    Raises
    ------
    UnknownSchemeError
        For a name not in the catalog (the message lists the valid ones).
    """
    return _draw(name, block_scheme_dot)


def scheme_svg(name: str) -> str:
    """The SVG text of catalog scheme ``name`` (what ``diagrams/<name>.svg`` holds), for a
    notebook (``IPython.display.SVG(scheme_svg("sliding_mode"))``) or a report page.

    Raises
    ------
    UnknownSchemeError
        For a name not in the catalog (the message lists the valid ones).
    """
    return _draw(name, block_scheme_svg)


def _draw(name: str, writer) -> str:
    """Build catalog scheme ``name`` with the document's settings and draw it with ``writer``
    (:func:`block_scheme_dot` or :func:`block_scheme_svg`) as the pictures do."""
    entry = SCHEMES.get(name)
    scheme = entry.build()
    return writer(scheme.diagram, **picture_options(entry, scheme))


def index_markdown(entries: Sequence[SchemeEntry] = CATALOG) -> str:
    """``INDEX.md``: per scheme, its document, figure and title, and the picture itself."""
    lines = ["# Block schemes", "",
             ("Rendered from the live Drake diagrams by `robctl diagrams` (do not edit by hand): "
              "blocks titled by their role (class name small), lines by their signal, scopes as "
              "small yellow blocks, feedback lines blue."), "",
             "| picture | document | mirrors | scheme |", "|---|---|---|---|"]
    for s in entries:
        files = " · ".join(f"[{fmt.upper()}]({s.name}.{fmt})" for fmt in FORMATS)
        lines.append(f"| [{s.name}](#{s.name}) ({files}) | {s.document} | "
                     f"{s.figure} | {s.title} |")
    for s in entries:
        lines += ["", f"## {s.name}", "", f"Document {s.document}, {s.figure}: {s.title}", "",
                  f"![{s.name}]({s.name}.svg)"]
    return "\n".join(lines) + "\n"


def render_schemes(out: str | Path = "diagrams", *, only: Sequence[str] | None = None,
                   entries: Sequence[SchemeEntry] = CATALOG, progress: bool = True) -> list[Path]:
    """Build every catalog scheme (or ``only`` these), render it to ``out/<name>.svg`` and
    ``out/<name>.png``, and write ``out/INDEX.md`` for all of ``entries``.

    Returns
    -------
    list of Path
        The SVG files written.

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
        options = picture_options(entry, scheme)
        written = [render_block_scheme(scheme.diagram, out / f"{entry.name}.{fmt}", **options)
                   for fmt in FORMATS]
        paths.append(written[0])
    atomic_write_text(out / "INDEX.md", index_markdown(entries))
    return paths
