"""The catalog of block schemes: every entry builds a live scheme, and diagrams/ is its
fresh render (pictures and index), nothing more and nothing less."""

from __future__ import annotations

from pathlib import Path

import pytest

from drake_robctl.schemes import Scheme
from drake_robctl.schemes.catalog import CATALOG, SCHEMES, UnknownSchemeError
from drake_robctl.schemes.render import FORMATS, index_markdown, render_schemes

DIAGRAMS = Path(__file__).resolve().parents[1] / "diagrams"


def _all_systems(diagram):
    """Every system of ``diagram``, nested diagrams' systems included."""
    found = []
    for system in diagram.GetSystems():
        found.append(system)
        if hasattr(system, "GetSystems"):
            found += _all_systems(system)
    return found


def _connected_inputs(diagram):
    """Every (system, input index) fed by a connection inside ``diagram``."""
    return {(system, int(index)) for system, index in diagram.connection_map()}


@pytest.mark.parametrize("entry", CATALOG, ids=[e.name for e in CATALOG])
def test_catalog_entry_builds_a_scheme_whose_scopes_are_wired(entry):
    scheme = entry.build()
    assert isinstance(scheme, Scheme)
    systems = scheme.diagram.GetSystems()
    assert len(systems) >= 2
    fed = _connected_inputs(scheme.diagram)
    for name, sink in scheme.scopes.items():
        assert sink in systems and sink.get_name() == f"{name}_log"
        assert (sink, 0) in fed, f"scope {name!r} is not connected"
    nested = _all_systems(scheme.diagram)
    for role, block in scheme.blocks.items():
        assert any(block is s for s in nested), f"block {role!r} is not in the diagram"


def test_catalog_covers_the_three_documents_with_unique_names():
    assert {e.document for e in CATALOG} == {"001", "002", "003"}
    assert len({e.name for e in CATALOG}) == len(CATALOG)
    with pytest.raises(UnknownSchemeError, match="valid ids"):
        SCHEMES.get("no_such_scheme")


def test_committed_pictures_equal_a_fresh_render(tmp_path):
    # SVG and PNG byte for byte: the DOT text depends only on the scheme, and Graphviz
    # renders both formats deterministically (no timestamps, fixed fonts on this machine).
    render_schemes(tmp_path, progress=False)
    fresh = {p.name: p.read_bytes() for fmt in FORMATS for p in tmp_path.glob(f"*.{fmt}")}
    committed = {p.name: p.read_bytes() for fmt in FORMATS for p in DIAGRAMS.glob(f"*.{fmt}")}
    assert set(FORMATS) == {"svg", "png"}
    assert sorted(committed) == sorted(fresh), "run `robctl diagrams` (pictures added or removed)"
    stale = [name for name in fresh if fresh[name] != committed[name]]
    assert not stale, f"run `robctl diagrams`: {stale} differ from a fresh render"
    assert (DIAGRAMS / "INDEX.md").read_text() == index_markdown(CATALOG)
