"""Every registered block scheme builds as a live Drake diagram, and diagrams/ is current."""

from __future__ import annotations

from pathlib import Path

import pytest

from drake_robctl.experiments.schemes import schemes

DIAGRAMS = Path(__file__).resolve().parents[1] / "diagrams"
SCHEMES = schemes()


@pytest.mark.parametrize("scheme", SCHEMES, ids=[s.name for s in SCHEMES])
def test_scheme_builds_and_has_graphviz_picture(scheme):
    diagram = scheme.build()
    dot = diagram.GetGraphvizString(max_depth=scheme.max_depth)
    assert dot.startswith("digraph") and len(diagram.GetSystems()) >= 2


def test_diagrams_folder_has_every_scheme_and_index():
    index = (DIAGRAMS / "INDEX.md").read_text() if (DIAGRAMS / "INDEX.md").exists() else ""
    missing = [s.name for s in SCHEMES if not (DIAGRAMS / f"{s.name}.svg").exists()
               or f"{s.name}.svg" not in index]
    assert not missing, f"run `robctl diagrams` to render: {missing}"
