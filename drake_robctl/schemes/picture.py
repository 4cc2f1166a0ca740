"""The picture of a catalog block scheme, for a notebook cell or a report page.

:func:`scheme_picture` renders one entry of :data:`~drake_robctl.schemes.catalog.CATALOG`
through :func:`~drake_robctl.schemes.render.scheme_svg` (the same picture as
``diagrams/<name>.svg``) and returns an object that Jupyter displays as that SVG when it is the
last expression of a cell; :func:`write_scheme_pictures` puts the pictures of several schemes
into a folder, skipping those already there.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from ..atomic_io import atomic_write_text
from .catalog import SCHEMES
from .render import scheme_svg

__all__ = ["SchemePicture", "scheme_picture", "write_scheme_pictures"]


@dataclass(frozen=True)
class SchemePicture:
    """The SVG picture of the catalog scheme ``name`` (Jupyter shows it via ``_repr_svg_``)."""

    name: str
    figure: str
    title: str
    svg: str

    def _repr_svg_(self) -> str:
        return self.svg

    def __repr__(self) -> str:
        return f"<block scheme {self.name!r} ({self.figure}): {self.title}>"


def scheme_picture(name: str) -> SchemePicture:
    """Build the catalog scheme ``name`` with the document's settings and render its picture.

    Raises
    ------
    UnknownSchemeError
        For a name that is not in the catalog (the message lists the valid ones).
    """
    entry = SCHEMES.get(name)
    return SchemePicture(entry.name, entry.figure, entry.title, _render([name])[name])


def _render(names: list[str]) -> dict[str, str]:
    """``{name: svg text}`` of the catalog schemes ``names``."""
    return {name: scheme_svg(name) for name in names}


def write_scheme_pictures(out: str | Path, names: Iterable[str], *,
                          overwrite: bool = False) -> dict[str, Path]:
    """Render the catalog schemes ``names`` to ``out/<name>.svg``.

    Pictures already in ``out`` are kept unless ``overwrite``.  Returns ``{name: path}`` for
    every name asked for.

    Raises
    ------
    UnknownSchemeError
        For a name that is not in the catalog.
    """
    out = Path(out)
    names = list(dict.fromkeys(names))
    for name in names:
        SCHEMES.get(name)
    missing = [n for n in names if overwrite or not (out / f"{n}.svg").is_file()]
    for name, svg in (_render(missing) if missing else {}).items():
        atomic_write_text(out / f"{name}.svg", svg)
    return {n: out / f"{n}.svg" for n in names}
