"""The block-scheme pictures: every block and line of a committed picture is a system or a
connection of the live Drake diagram at the drawn depth (checked against the Diagram API by
a walk of its own here), only connected ports are drawn, titles are roles, scopes are small,
and the renderer's conventions (sums, gains, bars, clusters, feedback, labels) on small
hand-built diagrams."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.framework import (
    Diagram,
    DiagramBuilder,
    InputPortIndex,
    OutputPortIndex,
)
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    Demultiplexer,
    Gain,
    Integrator,
    Multiplexer,
    VectorLogSink,
)

from drake_robctl.schemes import SchemeAssembly
from drake_robctl.schemes.catalog import CATALOG, UnknownSchemeError
from drake_robctl.schemes.render import picture_options, scheme_svg
from drake_robctl.schemes.titles import scheme_titles
from drake_robctl.visualization.block_scheme import (
    block_scheme_dot,
    block_scheme_svg,
    feedback_lines,
    scheme_graph,
)

DIAGRAMS = Path(__file__).resolve().parents[1] / "diagrams"
SVG = "{http://www.w3.org/2000/svg}"
XLINK = "{http://www.w3.org/1999/xlink}"


# ------------------------------------------------------------------ the diagram, by the API
def _terminal(path, side, name):
    return f"{path}:{side}:{name}" if path else f"{side}:{name}"


def expected_picture(diagram: Diagram, max_depth: int):
    """What a faithful picture of ``diagram`` at ``max_depth`` holds, from the Diagram API
    alone: ``(blocks, clusters, lines)`` with blocks and clusters by path and lines as
    ``"source → target"`` (``path.port`` of a system, the path of an exported-port terminal)."""
    blocks, clusters, lines = set(), set(), Counter()

    def walk(d: Diagram, path: str, depth: int):
        join = (lambda n: f"{path}/{n}") if path else (lambda n: n)
        expanded = {id(s) for s in d.GetSystems()
                    if isinstance(s, Diagram) and depth + 1 < max_depth}

        def source(s, i):
            name = s.get_output_port(int(i)).get_name()
            return (_terminal(join(s.get_name()), "out", name) if id(s) in expanded
                    else f"{join(s.get_name())}.{name}")

        def target(s, i):
            name = s.get_input_port(int(i)).get_name()
            return (_terminal(join(s.get_name()), "in", name) if id(s) in expanded
                    else f"{join(s.get_name())}.{name}")

        for i in range(d.num_input_ports()):
            name = d.get_input_port(i).get_name()
            blocks.add(_terminal(path, "in", name))
            for s, j in d.GetInputPortLocators(InputPortIndex(i)):
                lines[f"{_terminal(path, 'in', name)} → {target(s, j)}"] += 1
        for i in range(d.num_output_ports()):
            name = d.get_output_port(i).get_name()
            blocks.add(_terminal(path, "out", name))
            s, j = d.get_output_port_locator(OutputPortIndex(i))
            lines[f"{source(s, j)} → {_terminal(path, 'out', name)}"] += 1
        for (dst, di), (src, so) in d.connection_map().items():
            lines[f"{source(src, so)} → {target(dst, di)}"] += 1
        for s in d.GetSystems():
            if id(s) in expanded:
                clusters.add(join(s.get_name()))
                walk(s, join(s.get_name()), depth + 1)
            else:
                blocks.add(join(s.get_name()))

    walk(diagram, "", 0)
    return blocks, clusters, lines


def _connection_count(diagram: Diagram, max_depth: int, depth: int = 0) -> int:
    """Connections + exported-input fan-out + exported outputs of every drawn diagram."""
    n = (len(diagram.connection_map()) + diagram.num_output_ports()
         + sum(len(diagram.GetInputPortLocators(InputPortIndex(i)))
               for i in range(diagram.num_input_ports())))
    return n + sum(_connection_count(s, max_depth, depth + 1) for s in diagram.GetSystems()
                   if isinstance(s, Diagram) and depth + 1 < max_depth)


# ------------------------------------------------------------------ the picture, by its SVG
def svg_picture(svg_text: str):
    """``(nodes, clusters, lines)`` of an SVG: ``id -> (classes, texts)`` per node,
    cluster ids, ``[(id, texts)]`` of the lines (ids without their ``block:``/``line:`` prefix)."""
    root = ET.fromstring(svg_text)
    nodes, clusters, lines = {}, set(), []
    widths.clear()
    for g in root.iter(f"{SVG}g"):
        classes = g.get("class", "").split()
        texts = ["".join(t.itertext()).strip() for t in g.iter(f"{SVG}text")]
        ident = g.get("id", "")
        if "node" in classes:
            nodes[ident.split(":", 1)[1]] = (classes, texts)
            widths[ident.split(":", 1)[1]] = _width(g)
        elif "cluster" in classes:
            clusters.add(ident.split(":", 1)[1])
        elif "edge" in classes:
            lines.append((ident.split(":", 1)[1], texts))
    return nodes, clusters, lines


#: Drawn width (pt) of each node of the last :func:`svg_picture`.
widths: dict[str, float] = {}


def _width(g) -> float:
    xs = []
    for shape in list(g.iter(f"{SVG}polygon")) + list(g.iter(f"{SVG}path")):
        numbers = [float(v) for v in re.findall(r"-?\d+(?:\.\d+)?",
                                                  shape.get("points") or shape.get("d"))]
        xs += numbers[0::2]
    return max(xs) - min(xs) if xs else 0.0


_BUILT = {}


def _scheme(entry):
    if entry.name not in _BUILT:
        _BUILT[entry.name] = entry.build()
    return _BUILT[entry.name]


@pytest.mark.parametrize("entry", CATALOG, ids=[e.name for e in CATALOG])
def test_committed_picture_is_the_live_diagram_one_to_one(entry):
    scheme = _scheme(entry)
    blocks, clusters, lines = expected_picture(scheme.diagram, entry.max_depth)
    assert sum(lines.values()) == _connection_count(scheme.diagram, entry.max_depth)
    assert max(lines.values()) == 1  # one line per connection
    nodes, drawn_clusters, drawn_lines = svg_picture((DIAGRAMS / f"{entry.name}.svg").read_text())
    assert set(nodes) == blocks
    assert drawn_clusters == clusters
    assert Counter(line for line, _ in drawn_lines) == lines
    # Every line carries a signal label.
    for line, texts in drawn_lines:
        assert any(texts), f"line {line} has no label"


@pytest.mark.parametrize("entry", CATALOG, ids=[e.name for e in CATALOG])
def test_pictures_draw_only_connected_ports_and_role_titles(entry):
    scheme = _scheme(entry)
    dot = block_scheme_dot(scheme.diagram, **picture_options(entry, scheme))
    # The systems drawn as blocks, by path, from the API; their connected ports too.
    systems, connected_in, connected_out = {}, set(), set()

    def walk(d, path, depth):
        join = (lambda n: f"{path}/{n}") if path else (lambda n: n)
        for (dst, di), (src, so) in d.connection_map().items():
            connected_in.add((id(dst), int(di)))
            connected_out.add((id(src), int(so)))
        for i in range(d.num_input_ports()):
            for s, j in d.GetInputPortLocators(InputPortIndex(i)):
                connected_in.add((id(s), int(j)))
        for i in range(d.num_output_ports()):
            s, j = d.get_output_port_locator(OutputPortIndex(i))
            connected_out.add((id(s), int(j)))
        for s in d.GetSystems():
            if isinstance(s, Diagram) and depth + 1 < entry.max_depth:
                walk(s, join(s.get_name()), depth + 1)
            else:
                systems[join(s.get_name())] = s

    walk(scheme.diagram, "", 0)
    for statement in re.findall(r"^\s*b\d+ \[.*\];$", dot, flags=re.MULTILINE):
        path = re.search(r'id="(?:block|port):([^"]*)"', statement).group(1)
        if path not in systems:
            continue  # a terminal
        system = systems[path]
        for side, index in re.findall(r'PORT="([io])(\d+)"', statement):
            key = (id(system), int(index))
            assert key in (connected_in if side == "i" else connected_out), \
                f"{path} draws the unconnected {'input' if side == 'i' else 'output'} {index}"
    svg = (DIAGRAMS / f"{entry.name}.svg").read_text()
    nodes, _, _ = svg_picture(svg)
    for path, (classes, texts) in nodes.items():
        for text in texts:
            assert not re.search(r"\b(drake_robctl|pydrake)\.", text), (path, text)
            assert not re.search(r"\w+\.\w+\.\w+", text), (path, text)
        if path in systems and isinstance(systems[path], VectorLogSink):
            # A compact scope: "scope" and its signal, no system box with class and ports.
            assert "scope" in classes and texts[0] == "scope", (path, texts)
            assert widths[path] < 60, (path, widths[path])
    assert "VectorLogSink" not in " ".join(t for _, ts in nodes.values() for t in ts)
    # The plant shows only its used ports: no MultibodyPlant port the scheme leaves open.
    for unused in ("contact_results", "WorldModelInstance", "DefaultModelInstance",
                   "reaction_forces", "body_poses"):
        assert unused not in dot
    # Blocks are titled by role (the scheme's titles), not by their Python name.
    titles = scheme_titles(scheme.diagram)
    for path, system in systems.items():
        if isinstance(system, VectorLogSink):
            continue
        drawn = "".join(nodes[path][1]).replace(" ", "")
        assert titles[path].replace("_", "").replace(" ", "") in drawn, (path, titles[path])
        assert "_" not in drawn, (path, drawn)


def test_figures_read_like_the_documents():
    names = {e.name: e for e in CATALOG}

    def texts(name):
        nodes, _, lines = svg_picture((DIAGRAMS / f"{name}.svg").read_text())
        return ({t for _, ts in nodes.values() for t in ts},
                {"".join(ts) for _, ts in lines}, nodes)

    # Fig. 4.1: jtraj → sliding-mode controller → Puma 560, scopes of z and V.
    words, labels, nodes = texts("sliding_mode")
    assert {"jtraj", "sliding mode (robust)", "Puma 560"} <= words
    assert {"z", "V", "u"} <= labels
    assert sum("scope" in c for c, _ in nodes.values()) == len(_scheme(names["sliding_mode"]).scopes)
    # Fig. 3.2: two sums, gains −1 and [Kp Kd], the inverse dynamics, In/Out terminals.
    words, labels, nodes = texts("inverse_dynamics_controller")
    assert sum("sum" in c for c, _ in nodes.values()) == 2
    assert {"−1", "[Kp Kd]", "inverse dynamics"} <= words
    assert sum(c[1] in ("in", "out") for c, _ in nodes.values()) == 4
    # Fig. 4.2 adds the sliding variable DᵀQ and the robust compensation w(z).
    words, labels, _ = texts("sliding_mode_compensation")
    assert {"DᵀQ", "robust compensation"} <= words and "w" in labels
    # Document 003 Fig. 3: P-D controller, gain M̂, disturbance observer, its estimate d̂.
    words, labels, _ = texts("dob_fig3_siso_pd_observer")
    assert {"P-D controller", "M̂", "disturbance observer", "servomechanism"} <= words
    assert "d̂" in labels


def test_scheme_svg_is_the_committed_picture_and_rejects_unknown_names():
    assert scheme_svg("inverse_dynamics_controller") == \
        (DIAGRAMS / "inverse_dynamics_controller.svg").read_text()
    with pytest.raises(UnknownSchemeError, match="valid ids"):
        scheme_svg("no_such_scheme")


# ------------------------------------------------------------ the renderer's conventions
def _loop():
    """r → Σ → Gain 2 → integrator → Σ (feedback through −1), logged; integrator state out."""
    a = SchemeAssembly("loop")
    src = a.add("reference", ConstantVectorSource(np.ones(2)), title="r")
    mux = a.add("mux", Multiplexer([1, 1]))
    demux = a.add("demux", Demultiplexer(2))
    a.connect(src.get_output_port(), demux.get_input_port())
    a.connect(demux.get_output_port(0), mux.get_input_port(0))
    a.connect(demux.get_output_port(1), mux.get_input_port(1))
    err = a.add("error_sum", Adder(2, 2))
    a.connect(mux.get_output_port(), err.get_input_port(0))
    gain = a.add("gain", Gain(2.0, 2), title="K")
    a.connect(err.get_output_port(), gain.get_input_port())
    integ = a.add("integrator", Integrator(2))
    a.connect(gain.get_output_port(), integ.get_input_port())
    neg = a.add("negate", Gain(-1.0, 2), title="−1")
    a.connect(integ.get_output_port(), neg.get_input_port())
    a.connect(neg.get_output_port(), err.get_input_port(1))
    a.scope("integrator_state", integ.get_output_port(), 0.1)
    a.builder.ExportOutput(integ.get_output_port(), "brand_new_signal")
    return a.build()


def test_renderer_draws_sums_gains_bars_scopes_and_feedback():
    scheme = _loop()
    graph = scheme_graph(scheme.diagram, titles=scheme.titles)
    kinds = {b.path: b.kind for b in graph.blocks}
    assert kinds == {"reference": "block", "mux": "bar", "demux": "bar", "error_sum": "sum",
                     "gain": "gain", "integrator": "block", "negate": "gain",
                     "integrator_state_log": "scope", "out:brand_new_signal": "out"}
    assert len(graph.lines) == len(scheme.diagram.connection_map()) + 1
    # The one loop is closed by exactly one feedback line, the one into the sum.
    back = [graph.lines[k] for k in feedback_lines(graph)]
    assert len(back) == 1 and graph.block(back[0].target).path == "error_sum"
    svg = scheme.svg()
    nodes, _, lines = svg_picture(svg)
    assert nodes["gain"][1] == ["K"] and nodes["reference"][1][0] == "r"
    # A port the vocabulary does not know is labelled with its own name.
    assert dict(lines)["integrator.y0 → out:brand_new_signal"] == ["integrator"]
    assert nodes["out:brand_new_signal"][1] == ["brand_new_signal"]
    assert scheme._repr_svg_() == svg and svg.lstrip().startswith("<?xml")


def test_nested_diagram_collapsed_or_expanded_as_a_cluster():
    inner = _loop()
    builder = DiagramBuilder()
    builder.AddNamedSystem("inner", inner.diagram)
    sink = builder.AddNamedSystem("sink", VectorLogSink(2))
    builder.Connect(inner.diagram.get_output_port(0), sink.get_input_port())
    outer = builder.Build()
    collapsed = scheme_graph(outer, max_depth=1)
    assert [b.path for b in collapsed.blocks] == ["inner", "sink"] and len(collapsed.lines) == 1
    expanded = scheme_graph(outer, max_depth=2)
    assert {b.path for b in expanded.blocks if b.kind == "cluster"} == {"inner"}
    assert {"inner/gain", "inner:out:brand_new_signal"} <= {b.path for b in expanded.blocks}
    blocks, clusters, lines = expected_picture(outer, 2)
    nodes, drawn_clusters, drawn_lines = svg_picture(block_scheme_svg(outer, max_depth=2))
    assert set(nodes) == blocks and drawn_clusters == clusters
    assert Counter(line for line, _ in drawn_lines) == lines
    with pytest.raises(ValueError, match="max_depth"):
        scheme_graph(outer, max_depth=0)


def test_titles_travel_with_a_nested_scheme():
    inner = _loop()
    assert inner.titles["gain"] == "K" and inner.titles["integrator"] == "integrator"
    builder = DiagramBuilder()
    builder.AddNamedSystem("inner", inner.diagram)
    outer = builder.Build()
    assert scheme_titles(outer)["inner/gain"] == "K"
    assert scheme_titles(outer)["inner/negate"] == "−1"
    inner.retitle("gain", "2")
    assert scheme_titles(outer)["inner/gain"] == "2" and inner.titles["gain"] == "2"
    with pytest.raises(ValueError, match="no block 'nope'"):
        inner.retitle("nope", "x")


def test_render_block_scheme_writes_the_picture_and_names_a_bad_suffix(tmp_path):
    from drake_robctl.visualization.block_scheme import render_block_scheme

    diagram = _loop().diagram
    svg = render_block_scheme(diagram, tmp_path / "loop.svg").read_text()
    assert svg == block_scheme_svg(diagram)
    assert render_block_scheme(diagram, tmp_path / "loop.png").read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(ValueError, match=r"\.svg, \.png or \.pdf"):
        render_block_scheme(diagram, tmp_path / "loop.gif")


def test_each_discrete_block_shows_its_own_sample_period():
    # the paper's two-rate Fig. 7: P-D bank every 1 ms, observer bank every 2 ms (its text:
    # "for the disturbance observers only"); continuous blocks carry no period
    from drake_robctl.schemes.puma_disturbance_observer import fig7_puma_two_rate

    scheme = fig7_puma_two_rate()
    periods = {b.path: b.period for b in scheme_graph(scheme.diagram).blocks}
    assert periods["pd_controller_bank"] == pytest.approx(1e-3)
    assert periods["disturbance_observer_bank"] == pytest.approx(2e-3)
    assert periods["puma560"] == 0.0 and periods["rectangle_trajectory"] == 0.0
    dot = block_scheme_dot(scheme.diagram)
    assert "DiscretePDBank · T<SUB>s</SUB> = 1 ms" in dot
    assert "DiscreteDisturbanceObserver · T<SUB>s</SUB> = 2 ms" in dot
