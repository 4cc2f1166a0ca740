"""Rendering a live Drake Diagram as a picture through Graphviz's ``dot``."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

from pydrake.systems.framework import Diagram

from ..atomic_io import atomic_write_bytes

__all__ = ["render_diagram", "graphviz_source"]

# Drake names every system in its Graphviz text by the system's process-wide id
# (``s12``, ``cluster12diagram``, ``_12_u0``), so the same scheme built twice reads differently.
_ID = re.compile(r"(?<![A-Za-z0-9])(clusters|cluster|s|_)(\d+)")


def graphviz_source(diagram: Diagram, *, max_depth: int = 1) -> str:
    """``diagram.GetGraphvizString(max_depth)`` made reproducible: the system ids renumbered
    1, 2, ... in order of appearance (the nodes come first, in the order the systems were
    added) and each run of edge lines sorted (Drake lists a diagram's connections in an order
    that changes from run to run), so that a picture depends only on the scheme."""
    numbers: dict[str, str] = {}

    def renumber(match: re.Match) -> str:
        ident = numbers.setdefault(match.group(2), str(len(numbers) + 1))
        return match.group(1) + ident

    lines = _ID.sub(renumber, diagram.GetGraphvizString(max_depth=max_depth)).split("\n")
    out, edges = [], []
    for line in lines + [""]:
        if " -> " in line:
            edges.append(line)
            continue
        out.extend(sorted(edges))
        edges = []
        out.append(line)
    return "\n".join(out[:-1])


def render_diagram(diagram: Diagram, path: str | Path, *, max_depth: int = 1) -> Path:
    """Render ``diagram`` (``Diagram.GetGraphvizString``) to ``path`` (SVG or PNG by suffix).

    Raises
    ------
    RuntimeError
        If Graphviz's ``dot`` is not installed (Debian/Ubuntu: ``apt-get install graphviz``).
    """
    path = Path(path)
    fmt = path.suffix.lstrip(".").lower() or "svg"
    if fmt not in ("svg", "png", "pdf"):
        raise ValueError(f"path must end in .svg, .png or .pdf, got {path.name!r}")
    dot = shutil.which("dot")
    if dot is None:
        raise RuntimeError("Graphviz 'dot' is needed to render diagrams; install it "
                           "(Debian/Ubuntu: apt-get install graphviz)")
    source = graphviz_source(diagram, max_depth=max_depth)
    out = subprocess.run([dot, f"-T{fmt}"], input=source.encode(), capture_output=True,
                         check=True).stdout
    return atomic_write_bytes(path, out)
