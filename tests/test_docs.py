"""The documentation site builds with the one command, warnings as errors, and shows what it
promises: a system's ports as the live system declares them, every catalog picture, every
builder with its figure, every notebook."""

from __future__ import annotations

import html
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "docs" / "_ext"))

from pydrake_system import parse_system_block, text_figure


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    pytest.importorskip("sphinx")
    out = tmp_path_factory.mktemp("docs") / "html"
    env = dict(os.environ, PYTHON=sys.executable)
    start = time.perf_counter()
    done = subprocess.run([str(ROOT / "scripts" / "docs"), str(out)], cwd=ROOT, env=env, check=False,
                          capture_output=True, text=True, timeout=1200)
    print(f"docs build: {time.perf_counter() - start:.1f} s")
    assert done.returncode == 0, f"scripts/docs failed (warnings are errors):\n{done.stderr[-5000:]}"
    return out


def _page(site: Path, name: str) -> str:
    path = site / name
    assert path.exists(), f"no page {name}"
    return path.read_text()


def _text(page: str) -> str:
    """The page's text (tags removed, Sphinx's smart quotes made plain again)."""
    text = html.unescape(re.sub(r"<[^>]+>", "", page))
    return text.translate(str.maketrans({"’": "'", "‘": "'", "“": '"', "”": '"'}))


def _port_rows(page: str, system: str) -> tuple[list[str], list[str]]:
    table = re.search(r'<table class="pydrake-system" aria-label="ports of '
                      + re.escape(system) + r'">(.*?)</table>', page, re.DOTALL)
    assert table, f"no ports figure of {system}"
    inputs = re.findall(r'class="pydrake-system-input"><code>([^<]+)</code>', table.group(1))
    outputs = re.findall(r'class="pydrake-system-output">→&nbsp;<code>([^<]+)</code>',
                         table.group(1))
    return inputs, outputs


def test_a_system_page_shows_the_ports_the_live_system_declares(site):
    from drake_robctl.observers.disturbance_observer import DisturbanceObserver

    system = DisturbanceObserver(0.5, 40.0, num_joints=2)
    declared_in = [system.get_input_port(i).get_name() for i in range(system.num_input_ports())]
    declared_out = [system.get_output_port(i).get_name()
                    for i in range(system.num_output_ports())]
    page = _page(site, "generated/api/drake_robctl.observers.html")
    inputs, outputs = _port_rows(page, "DisturbanceObserver")
    assert sorted(inputs) == sorted(declared_in)
    assert sorted(outputs) == sorted(declared_out)
    # its law is on the page too (the docstring's first displayed equation), and no
    # "alias of" stands in for the docstring of the templated system
    doc = DisturbanceObserver.__doc__
    law = doc[doc.index(".. math::") + len(".. math::"):].strip().splitlines()[0].strip()
    assert law and law in html.unescape(page)
    assert "alias of" not in page


def test_the_gallery_shows_every_catalog_picture_with_its_figure(site):
    from drake_robctl.schemes.catalog import CATALOG

    page = html.unescape(_page(site, "generated/gallery.html"))
    images = set(re.findall(r'<img [^>]*src="\.\./_images/([^"]+)"', page))
    for entry in CATALOG:
        shown = [name for name in images if Path(name).stem == entry.name]
        assert shown, f"gallery misses the picture of {entry.name}"
        assert (site / "_images" / shown[0]).stat().st_size > 1000
        assert f"Document {entry.document}, {entry.figure}: {entry.title}" in _text(page)


def test_every_builder_is_listed_with_the_figure_it_mirrors(site):
    from drake_robctl.schemes.catalog import CATALOG

    page = html.unescape(_page(site, "generated/schemes.html"))
    for entry in CATALOG:
        assert f"{entry.figure}: {entry.name}" in _text(page)
    # each builder links to its API entry
    links = re.findall(r'href="api/drake_robctl\.schemes\.html#(drake_robctl\.schemes\.[\w.]+)"',
                       page)
    named = {e.build for e in CATALOG if getattr(e.build, "__name__", "") not in ("", "<lambda>")}
    assert len(set(links)) >= len(named)


def test_every_notebook_is_rendered(site):
    for notebook in sorted((ROOT / "notebooks").glob("*.ipynb")):
        page = _page(site, f"generated/notebooks/{notebook.stem}.html")
        assert 'class="cell' in page


def test_the_port_directive_rejects_a_malformed_block_and_draws_a_good_one():
    name, inputs, outputs = parse_system_block(
        "name: Foo\ninput_ports:\n- u\n- w\noutput_ports:\n- y\n")
    assert (name, inputs, outputs) == ("Foo", ["u", "w"], ["y"])
    figure = text_figure(name, inputs, outputs).splitlines()
    assert figure[0].startswith("u →") and figure[0].endswith("→ y")
    with pytest.raises(ValueError, match="unknown keys"):
        parse_system_block("name: Foo\ninputs:\n- u\n")
    with pytest.raises(ValueError, match="list of port names"):
        parse_system_block("name: Foo\ninput_ports: u\n")


def test_every_source_file_compiles_without_escape_warnings():
    """A docstring with LaTeX must be raw: in a plain string ``\\g`` is an invalid escape (a
    SyntaxWarning, an error in a future Python) and ``\\r``, ``\\a``, ``\\b`` silently become
    control characters that Sphinx renders as garbage."""
    import warnings

    sources = sorted((ROOT / "drake_robctl").rglob("*.py")) + sorted((ROOT / "benchmarks").glob("*.py"))
    assert sources
    bad = []
    for path in sources:
        text = path.read_text(encoding="utf-8")
        with warnings.catch_warnings():
            warnings.simplefilter("error", SyntaxWarning)
            try:
                compile(text, str(path), "exec")
            except SyntaxError as err:
                bad.append(f"{path.relative_to(ROOT)}:{err.lineno}: {err.msg}")
        for lineno, line in enumerate(text.splitlines(), 1):
            if re.search(r"(?<![rR])\"\"\".*(?<!\\)\\(rVert|rangle|right|beta|alpha|frac|nabla|vec)", line):
                bad.append(f"{path.relative_to(ROOT)}:{lineno}: LaTeX in a non-raw docstring")
    assert not bad, "\n".join(bad)
