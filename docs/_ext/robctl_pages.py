"""Pages generated from the package itself at every build (into ``docs/generated/``).

* ``schemes.rst``: every entry of :data:`drake_robctl.schemes.catalog.CATALOG`, with the
  document and figure it mirrors, its builder (the call the catalog makes) and its picture.
* ``gallery.rst``: the block-scheme pictures of ``diagrams/`` by catalog name (``<name>.svg``
  and/or ``<name>.png``, whichever the renderer wrote), with document, figure and title.
* ``systems.rst``: every Drake system the package defines, with its ports.
* ``notebooks/``: copies of ``notebooks/*.ipynb`` (rendered with their stored outputs).

Nothing here is hand-written, so a new scheme, system or notebook appears without editing the
documentation; a scheme whose picture is missing is a build warning (an error under ``-W``).
"""

from __future__ import annotations

import ast
import functools
import importlib
import inspect
import json
import pkgutil
import re
import shutil
import textwrap
from pathlib import Path

from sphinx.util import logging

logger = logging.getLogger(__name__)

ROOT = Path(__file__).resolve().parents[2]
PICTURE_SUFFIXES = (".svg", ".png")


def _heading(text: str, char: str) -> str:
    return f"{text}\n{char * len(text)}\n"


def _write_if_changed(path: Path, text: str) -> None:
    # Unchanged files keep their time stamp, so an incremental build re-reads only what changed.
    if not path.exists() or path.read_text() != text:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


def _copy_if_changed(source: Path, target: Path) -> None:
    if not target.exists() or target.read_bytes() != source.read_bytes():
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(source, target)


# ---- the catalog ---------------------------------------------------------------------------

def builder_call(entry, catalog_module) -> tuple[str, str | None]:
    """``(call, target)``: the catalog's build call as source text and the dotted name of the
    function it calls (None if that cannot be told)."""
    build = entry.build
    if isinstance(build, functools.partial):
        target = f"{build.func.__module__}.{build.func.__qualname__}"
        arguments = [repr(a) for a in build.args] + [f"{k}={v!r}"
                                                    for k, v in build.keywords.items()]
        return f"{target}({', '.join(arguments)})", target
    if getattr(build, "__name__", "<lambda>") != "<lambda>":
        target = f"{build.__module__}.{build.__qualname__}"
        return f"{target}()", target
    if not hasattr(build, "__code__"):
        return "", None
    # A lambda: find it in the catalog's source by its line and unparse its body.
    source = inspect.getsource(catalog_module)
    line = build.__code__.co_firstlineno
    lambdas = [n for n in ast.walk(ast.parse(source))
               if isinstance(n, ast.Lambda) and n.lineno == line]
    if len(lambdas) != 1 or not isinstance(lambdas[0].body, ast.Call):
        return "", None
    call = lambdas[0].body
    text = ast.unparse(call)
    func = call.func
    if isinstance(func, ast.Attribute) and isinstance(func.value, ast.Name):
        module = getattr(catalog_module, func.value.id, None)
        if inspect.ismodule(module):
            text = text.replace(func.value.id + ".", module.__name__ + ".", 1)
            return text, f"{module.__name__}.{func.attr}"
    return text, None


def _pictures(name: str, diagrams: Path) -> list[Path]:
    return [diagrams / f"{name}{s}" for s in PICTURE_SUFFIXES if (diagrams / f"{name}{s}").exists()]


def write_scheme_pages(out: Path) -> None:
    from drake_robctl.schemes import catalog

    diagrams = ROOT / "diagrams"
    schemes = [_heading("Block schemes and their builders", "="),
               ("Every block scheme of the source documents is built by one function of "
                ":mod:`drake_robctl.schemes`; :data:`~drake_robctl.schemes.catalog.CATALOG` "
                "lists them with the figure each mirrors.  This page is generated from the "
                "catalog; the pictures are in the :doc:`gallery`.\n")]
    gallery = [_heading("Block-scheme gallery", "="),
               ("Each picture is drawn from the live Drake ``Diagram`` that the builder "
                "returns (``robctl diagrams``), one per catalog entry.\n")]
    documents = {"001": "Document 001: Puma 560 course report",
                 "002": "Document 002: NASA Stewart-platform report",
                 "003": "Document 003: Gorez & Galardini, disturbance observers"}
    by_document: dict[str, list] = {}
    for entry in catalog.CATALOG:
        by_document.setdefault(entry.document, []).append(entry)
    for document in sorted(by_document):
        title = documents.get(document, f"Document {document}")
        schemes.append(_heading(title, "-"))
        gallery.append(_heading(title, "-"))
        for entry in by_document[document]:
            call, target = builder_call(entry, catalog)
            schemes.append(_heading(f"{entry.figure}: ``{entry.name}``", "~"))
            schemes.append(f"{entry.title}\n")
            if target:
                schemes.append(f"Builder: :func:`{target}`\n")
            if call and call != f"{target}()":  # the call with the document's settings
                schemes.append(".. code-block:: python\n\n" + textwrap.indent(call, "    ")
                               + "\n")
            schemes.append(f"Picture: :ref:`gallery-{entry.name}`\n")

            gallery.append(f".. _gallery-{entry.name}:\n")
            gallery.append(_heading(f"{entry.figure}: {entry.name}", "~"))
            gallery.append(f"Document {entry.document}, {entry.figure}: {entry.title}\n")
            pictures = _pictures(entry.name, diagrams)
            if not pictures:
                logger.warning("block scheme %r has no picture diagrams/%s.svg or .png "
                               "(run robctl diagrams --out diagrams)", entry.name, entry.name)
                continue
            picture = pictures[0]  # the SVG when there is one (it scales)
            _copy_if_changed(picture, out / "diagrams" / picture.name)
            alt = f"{entry.figure}: {entry.name}".replace("`", "")
            gallery.append(f".. figure:: diagrams/{picture.name}\n"
                           f"   :alt: {alt}\n"
                           f"   :target: ../_images/{picture.name}\n"
                           f"   :width: 100%\n\n"
                           f"   Built by {'``' + call + '``' if call else entry.name}.\n")
    _write_if_changed(out / "schemes.rst", "\n".join(schemes))
    _write_if_changed(out / "gallery.rst", "\n".join(gallery))


# ---- the systems ---------------------------------------------------------------------------

_PORTS = re.compile(r"^(?P<indent>[ \t]*)\.\. pydrake_system::[ \t]*\n"
                    r"(?P<body>(?:(?P=indent)[ \t]+\S.*\n|[ \t]*\n)+)", re.MULTILINE)


def public_modules(package: str = "drake_robctl") -> list[str]:
    """Every module of the package, private ones (``_name``) left out."""
    root = importlib.import_module(package)
    names = [package]
    for info in pkgutil.walk_packages(root.__path__, package + "."):
        if not any(part.startswith("_") for part in info.name.split(".")):
            names.append(info.name)
    return sorted(names)


def systems() -> list[tuple[str, type, str]]:
    """``(dotted name, class, ports block)`` of every documented Drake system, module order."""
    from pydrake.systems.framework import System_

    found = []
    for name in public_modules():
        module = importlib.import_module(name)
        for attr, value in vars(module).items():
            if attr.startswith("_") or "𝓣" in attr or not inspect.isclass(value):
                continue
            if value.__module__ != name:
                continue
            if not issubclass(value, System_[float]):
                continue
            doc = inspect.getdoc(value) or ""
            match = _PORTS.search(doc + "\n")
            found.append((f"{name}.{attr}", value, match.group(0) if match else ""))
    return found


def write_systems_page(out: Path) -> None:
    lines = [_heading("Systems and their ports", "="),
             ("Every Drake system of the package, with its ports as drawn in Drake's "
              "documentation (inputs on the left, outputs on the right).  The law each one "
              "computes is on its API page.\n")]
    for dotted, cls, ports in systems():
        module, _, attr = dotted.rpartition(".")
        lines.append(_heading(attr, "-"))
        summary = (inspect.getdoc(cls) or "").split("\n\n")[0].replace("\n", " ")
        lines.append(f":class:`{dotted}` (:mod:`{module}`): {summary}\n")
        if ports:
            lines.append(textwrap.dedent(ports))
        else:
            logger.warning("system %s documents no ports (add a '.. pydrake_system::' block "
                           "to its docstring)", dotted)
    _write_if_changed(out / "systems.rst", "\n".join(lines) + "\n")


# ---- the API reference ---------------------------------------------------------------------

#: Private modules whose objects the package re-exports (documented where they are defined).
PRIVATE_DOCUMENTED = ("drake_robctl.controllers._model",)


def api_pages() -> dict[str, list[str]]:
    """Page name -> the modules on it: one page per subpackage (with all its modules) and one
    per top-level module, so that the site has a few dozen pages, not one per module."""
    pages: dict[str, list[str]] = {}
    # the package first, then its public modules, then the private ones it re-exports from
    for name in sorted(public_modules()) + list(PRIVATE_DOCUMENTED):
        parts = name.split(".")
        page = ".".join(parts[:2])
        pages.setdefault(page, []).append(name)
    return pages


def write_api_pages(out: Path) -> None:
    pages = api_pages()
    wanted = set()
    for page, modules in pages.items():
        lines = [_heading(page, "=")]
        for module in modules:
            if module != page:
                lines.append(_heading(module, "-"))
            lines.append(f".. automodule:: {module}\n")
        wanted.add(f"{page}.rst")
        _write_if_changed(out / "api" / f"{page}.rst", "\n".join(lines))
    for stale in (out / "api").glob("*.rst"):
        if stale.name not in wanted:
            stale.unlink()
    toc = [".. toctree::", "   :maxdepth: 1", ""]
    toc += [f"   generated/api/{page}" for page in sorted(pages, key=lambda p: (p != "drake_robctl", p))]
    _write_if_changed(out / "api_toc.rst.inc", "\n".join(toc) + "\n")


# ---- the notebooks -------------------------------------------------------------------------

def copy_notebooks(out: Path) -> None:
    wanted = {p.name for p in (ROOT / "notebooks").glob("*.ipynb")}
    (out / "notebooks").mkdir(parents=True, exist_ok=True)
    for stale in (out / "notebooks").glob("*.ipynb"):
        if stale.name not in wanted:
            stale.unlink()
    for name in sorted(wanted):
        notebook = json.loads((ROOT / "notebooks" / name).read_text())
        # A notebook saved without running has no language_info: say it is Python, so its
        # cells are highlighted (the copy only; notebooks/ is left as it is).
        notebook.setdefault("metadata", {}).setdefault(
            "language_info", {"name": "python", "pygments_lexer": "ipython3"})
        target = out / "notebooks" / name
        text = json.dumps(notebook, indent=1, ensure_ascii=False) + "\n"
        _write_if_changed(target, text)


def generate(app) -> None:
    out = Path(app.srcdir) / "generated"
    write_scheme_pages(out)
    write_systems_page(out)
    write_api_pages(out)
    copy_notebooks(out)


def setup(app):
    app.connect("builder-inited", generate)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
