"""``render_diagram``: a live Drake Diagram to a picture file, drawn as a block scheme.

Kept for the callers that predate :mod:`drake_robctl.visualization.block_scheme` (which it
calls; Drake's raw ``GetGraphvizString`` is no longer used).  Blocks get their names as
titles here; :meth:`drake_robctl.schemes.Scheme.svg` and
:func:`drake_robctl.schemes.render.scheme_svg` draw a scheme with its role titles.
"""

from __future__ import annotations

from pathlib import Path

from pydrake.systems.framework import Diagram

from .block_scheme import render_block_scheme

__all__ = ["render_diagram"]


def render_diagram(diagram: Diagram, path: str | Path, *, max_depth: int = 1) -> Path:
    """Render ``diagram`` as a block scheme to ``path`` (SVG, PNG or PDF by suffix).

    Raises
    ------
    ValueError
        If ``path`` does not end in ``.svg``, ``.png`` or ``.pdf``.
    RuntimeError
        If Graphviz's ``dot`` is not installed (Debian/Ubuntu: ``apt-get install graphviz``).
    """
    return render_block_scheme(diagram, path, max_depth=max_depth)
