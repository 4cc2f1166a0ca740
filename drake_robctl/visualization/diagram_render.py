"""Rendering a live Drake Diagram as a picture through Graphviz's ``dot``."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

from pydrake.systems.framework import Diagram

from ..atomic_io import atomic_write_bytes

__all__ = ["render_diagram"]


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
    source = diagram.GetGraphvizString(max_depth=max_depth)
    out = subprocess.run([dot, f"-T{fmt}"], input=source.encode(), capture_output=True,
                         check=True).stdout
    return atomic_write_bytes(path, out)
