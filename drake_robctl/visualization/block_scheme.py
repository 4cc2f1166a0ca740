r"""A live Drake Diagram drawn as a block scheme (Graphviz DOT written over the Diagram API).

Drake's own ``GetGraphvizString`` draws every port of every system, titles each box with its
class path and leaves the lines unlabelled.  :func:`block_scheme_dot` walks the diagram
instead (``GetSystems``, ``connection_map``, ``GetInputPortLocators``,
``get_output_port_locator``) and writes the picture a control text would draw:

* signal flow left to right (``rankdir=LR``, blocks ranked in the order they were added, which
  is the order of the figure); a line into an earlier block is a feedback line, drawn back;
* each block titled by its role (``titles``, keyed by the system's path below the root,
  ``"controller/pd_gains"``), the class name small underneath and in the tooltip;
* only the ports that carry a line; a side with two or more of them shows one cell per port;
* every line labelled with its signal (:func:`signal_label`: the source port's name through
  :data:`SIGNALS`, a generic primitive port such as ``y0`` or ``sum`` by its block's name,
  anything unknown by the name itself);
* ``VectorLogSink`` as a small scope, ``Adder`` as a Σ circle, ``Gain``/``MatrixGain`` as a
  triangle, ``Multiplexer``/``Demultiplexer`` as a bar;
* the diagram's own (exported) ports as the round In/Out terminals of a subsystem;
* a nested diagram collapsed to one block, or (``max_depth`` > its depth) expanded as a framed
  cluster with its exported ports as terminals on the frame.

:func:`scheme_graph` is the same walk as data (blocks and lines, in drawing order), which the
DOT writer turns into text; the output depends only on the diagram (no Drake ids, no
dictionary order), so renders are reproducible byte for byte.
"""

from __future__ import annotations

import html
import re
import shutil
import subprocess
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from pydrake.systems.framework import Diagram, InputPortIndex, OutputPortIndex, System

from ..atomic_io import atomic_write_bytes

__all__ = ["SIGNALS", "Block", "Line", "SchemeGraph", "scheme_graph", "signal_label",
           "feedback_lines", "block_scheme_dot", "block_scheme_svg", "render_block_scheme"]

#: Signal symbols by port name (HTML-like Graphviz markup).  A port not listed here is
#: labelled with its own name, so a new port gets a readable default.
SIGNALS: dict[str, str] = {
    # joint space
    "state": "q, q̇",
    "estimated_state": "q, q̇",
    "desired_state": "q<SUB>d</SUB>, q̇<SUB>d</SUB>",
    "desired_acceleration": "q̈<SUB>d</SUB>",
    "joint_reference": "q<SUB>r</SUB>, q̇<SUB>r</SUB>",
    "ik_samples": "q<SUB>IK</SUB>[k]",
    "actuation": "u",
    "generalized_force": "τ",
    "applied_generalized_force": "τ<SUB>ext</SUB>",
    "torque_feedforward": "τ̂<SUB>d</SUB>",
    # controllers' inner signals
    "sliding_variable": "z",
    "lyapunov_value": "V",
    "robust_acceleration": "w",
    "disturbance_estimate": "d̂",
    "commanded_acceleration": "v",
    "control": "v",
    # workspace
    "desired_pose": "x<SUB>d</SUB>",
    "desired_spatial_velocity": "ẋ<SUB>d</SUB>",
    "desired_spatial_acceleration": "ẍ<SUB>d</SUB>",
    "min_singular_value": "σ<SUB>min</SUB>",
    "singularity_damping": "λ",
    # Stewart platform
    "desired_pose_state": "X<SUB>d</SUB>, Ẋ<SUB>d</SUB>",
    "desired_leg_state": "l<SUB>d</SUB>, l̇<SUB>d</SUB>",
    "estimated_leg_state": "l, l̇",
    "leg_state": "l, l̇",
    "leg_lengths": "l",
    "leg_forces": "f",
    "plant_state": "x",
    "pose": "X",
    "estimated_pose": "X̂",
    "tension": "T",
    "kp_gains": "K<SUB>p</SUB>(t)",
    "kd_gains": "K<SUB>d</SUB>(t)",
    # MultibodyPlant ↔ SceneGraph plumbing
    "geometry_pose": "poses",
    "plant_pose": "poses",
    "deformable_body_configuration": "configuration",
    "plant_configuration": "configuration",
    "geometry_query": "query",
}

#: Port names that say nothing about the signal (Drake primitives' ``y0``, ``sum``, ...):
#: such a port is labelled by its block's name instead.
_GENERIC_PORT = re.compile(r"^(u|y|x|sum|data|value|u\d+|y\d+)$")

_SCOPE_CLASSES = ("VectorLogSink",)
_SUM_CLASSES = ("Adder",)
_GAIN_CLASSES = ("Gain", "MatrixGain")
_BAR_CLASSES = ("Multiplexer", "Demultiplexer")
_PLANT_CLASSES = ("MultibodyPlant",)


def class_name(system: System) -> str:
    """The system's class name without module path or scalar-type suffix."""
    return re.sub(r"_?𝓣.*𝓤$", "", type(system).__name__)


def _sample_period(system: System) -> float:
    """The period (s) of the system's one periodic discrete update, 0 if it has none."""
    if isinstance(system, Diagram):
        return 0.0
    attribute = system.GetUniquePeriodicDiscreteUpdateAttribute()
    return float(attribute.period_sec()) if attribute is not None else 0.0


def period_text(period: float) -> str:
    """``"Ts = 1 ms"``: a sample period as a block scheme writes it."""
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("µs", 1e-6)):
        if period >= scale:
            return f"T<SUB>s</SUB> = {period / scale:.4g} {unit}"
    return f"T<SUB>s</SUB> = {period:.3g} s"


def _kind(system: System) -> str:
    cls = class_name(system)
    if isinstance(system, Diagram):
        return "diagram"
    for kind, classes in (("scope", _SCOPE_CLASSES), ("sum", _SUM_CLASSES),
                          ("gain", _GAIN_CLASSES), ("bar", _BAR_CLASSES),
                          ("plant", _PLANT_CLASSES)):
        if cls in classes:
            return kind
    return "block"


def _label_key(block_name: str, port_name: str) -> str:
    return block_name if _GENERIC_PORT.match(port_name) else port_name


def signal_label(key: str, signals: Mapping[str, str] = SIGNALS) -> str:
    """The HTML-like label of signal ``key``: ``signals[key]``, else ``key`` itself (escaped)."""
    return signals[key] if key in signals else html.escape(key)


@dataclass
class Block:
    """One drawn block: a system (collapsed), a cluster (expanded diagram) or a terminal.

    ``path`` is the system's path below the root (``"a/b"``); a terminal's path is its
    diagram's path plus ``":in:<port>"`` / ``":out:<port>"`` (``"in:<port>"`` at the root).  ``inputs``/``outputs`` are the
    indices of the connected ports.
    """

    id: str
    path: str
    kind: str  # block, plant, scope, sum, gain, bar, diagram, cluster, in, out
    title: str
    cls: str
    parent: str  # id of the enclosing cluster, "" at the root
    inputs: list[int] = field(default_factory=list)
    outputs: list[int] = field(default_factory=list)
    input_names: list[str] = field(default_factory=list)
    output_names: list[str] = field(default_factory=list)
    signal: str = ""  # the label key of a scope's or a terminal's signal
    period: float = 0.0  # sample period (s) of a discrete-time block, 0 if it has none


@dataclass(frozen=True)
class Line:
    """One drawn line from block ``source`` (output ``source_port``) to block ``target``
    (input ``target_port``); ports are ``None`` for a terminal.  ``key`` names the signal."""

    source: str
    source_port: int | None
    target: str
    target_port: int | None
    key: str


@dataclass
class SchemeGraph:
    """The blocks and lines of a drawn diagram, in drawing order."""

    blocks: list[Block]
    lines: list[Line]

    def block(self, id: str) -> Block:
        return next(b for b in self.blocks if b.id == id)


def _terminal(path: str, side: str, name: str) -> str:
    """The path of diagram ``path``'s exported port ``name`` (``side``: in/out)."""
    return f"{path}:{side}:{name}" if path else f"{side}:{name}"


class _Walk:
    def __init__(self, root: Diagram, max_depth: int, titles: Mapping[str, str]):
        self.max_depth = max_depth
        self.titles = titles
        self.blocks: list[Block] = []
        self.lines: list[Line] = []
        self.ids: dict[tuple[int, str], str] = {}  # (id(system), role) -> block id
        self._expand(root, "", depth=0, parent="", is_root=True)

    def _new(self, **kw) -> Block:
        block = Block(id=f"b{len(self.blocks) + 1}", **kw)
        self.blocks.append(block)
        return block

    def _title(self, path: str, system: System) -> str:
        return self.titles.get(path, system.get_name().replace("_", " "))

    def _expand(self, diagram: Diagram, path: str, depth: int, parent: str, is_root=False):
        """Draw ``diagram``'s systems (and, for a cluster, its exported-port terminals)."""
        cluster = parent
        if not is_root:
            cluster = self._new(path=path, kind="cluster", title=self._title(path, diagram),
                                cls=class_name(diagram), parent=parent).id
            self.ids[(id(diagram), "cluster")] = cluster
        for i in range(diagram.num_input_ports()):
            name = diagram.get_input_port(i).get_name()
            self.ids[(id(diagram), f"in{i}")] = self._new(
                path=_terminal(path, "in", name), kind="in", title=name, cls="", parent=cluster,
                signal=name).id
        systems = diagram.GetSystems()
        connections = diagram.connection_map()
        used_in = {(id(s), int(i)) for s, i in connections}
        used_out = {(id(s), int(i)) for s, i in connections.values()}
        for i in range(diagram.num_input_ports()):
            for s, j in diagram.GetInputPortLocators(InputPortIndex(i)):
                used_in.add((id(s), int(j)))
        for i in range(diagram.num_output_ports()):
            s, j = diagram.get_output_port_locator(OutputPortIndex(i))
            used_out.add((id(s), int(j)))
        for system in systems:
            sub = f"{path}/{system.get_name()}" if path else system.get_name()
            if isinstance(system, Diagram) and depth + 1 < self.max_depth:
                self._expand(system, sub, depth + 1, cluster)
                continue
            kind = _kind(system)
            inputs = [i for i in range(system.num_input_ports()) if (id(system), i) in used_in]
            outputs = [i for i in range(system.num_output_ports()) if (id(system), i) in used_out]
            name = system.get_name()
            signal = name[:-4] if kind == "scope" and name.endswith("_log") else ""
            block = self._new(
                path=sub, kind=kind, title=self._title(sub, system), cls=class_name(system),
                parent=cluster, inputs=inputs, outputs=outputs,
                input_names=[system.get_input_port(i).get_name() for i in inputs],
                output_names=[system.get_output_port(i).get_name() for i in outputs],
                signal=signal, period=_sample_period(system) if kind == "block" else 0.0)
            self.ids[(id(system), "block")] = block.id
        for i in range(diagram.num_output_ports()):
            name = diagram.get_output_port(i).get_name()
            self.ids[(id(diagram), f"out{i}")] = self._new(
                path=_terminal(path, "out", name), kind="out", title=name, cls="", parent=cluster,
                signal=name).id
        # Lines: the connections (sorted by the destination's place, then port), then the
        # exported inputs' fan-out and the exported outputs.
        order = {id(s): k for k, s in enumerate(systems)}
        for (dst, di), (src, so) in sorted(connections.items(),
                                           key=lambda kv: (order[id(kv[0][0])], int(kv[0][1]))):
            self._line(src, int(so), dst, int(di))
        for i in range(diagram.num_input_ports()):
            locators = sorted(diagram.GetInputPortLocators(InputPortIndex(i)),
                              key=lambda sj: (order[id(sj[0])], int(sj[1])))
            for s, j in locators:
                target, tport = self._target(s, int(j))
                self.lines.append(Line(self.ids[(id(diagram), f"in{i}")], None, target, tport,
                                       diagram.get_input_port(i).get_name()))
        for i in range(diagram.num_output_ports()):
            s, j = diagram.get_output_port_locator(OutputPortIndex(i))
            source, sport, key = self._source(s, int(j))
            self.lines.append(Line(source, sport, self.ids[(id(diagram), f"out{i}")], None, key))

    def _source(self, system: System, port: int):
        """Where a line from ``system``'s output ``port`` starts, and its signal key."""
        if (id(system), f"out{port}") in self.ids:  # an expanded diagram: its terminal
            return (self.ids[(id(system), f"out{port}")], None,
                    system.get_output_port(port).get_name())
        return (self.ids[(id(system), "block")], port,
                _label_key(system.get_name(), system.get_output_port(port).get_name()))

    def _target(self, system: System, port: int):
        if (id(system), f"in{port}") in self.ids:
            return self.ids[(id(system), f"in{port}")], None
        return self.ids[(id(system), "block")], port

    def _line(self, src, so, dst, di):
        source, sport, key = self._source(src, so)
        target, tport = self._target(dst, di)
        self.lines.append(Line(source, sport, target, tport, key))


def scheme_graph(diagram: Diagram, *, max_depth: int = 1,
                 titles: Mapping[str, str] | None = None) -> SchemeGraph:
    """The blocks and lines drawn for ``diagram`` (nested diagrams expanded below
    ``max_depth``: 1 draws the root's systems, each nested diagram as one block)."""
    if max_depth < 1:
        raise ValueError(f"max_depth must be >= 1, got {max_depth}")
    walk = _Walk(diagram, max_depth, titles or {})
    return SchemeGraph(walk.blocks, walk.lines)


def feedback_lines(graph: SchemeGraph) -> set[int]:
    """Indices of the lines that close a loop: the back edges of a depth-first walk from the
    blocks in drawing order (the order of the figure), following lines in drawing order."""
    out: dict[str, list[tuple[int, str]]] = {}
    for k, line in enumerate(graph.lines):
        out.setdefault(line.source, []).append((k, line.target))
    state: dict[str, int] = {}  # 1 on the walk's stack, 2 done
    back: set[int] = set()
    for start in (b.id for b in graph.blocks):
        if start in state:
            continue
        state[start] = 1
        stack = [(start, iter(out.get(start, ())))]
        while stack:
            node, edges = stack[-1]
            step = next(edges, None)
            if step is None:
                state[node] = 2
                stack.pop()
                continue
            k, target = step
            if state.get(target) == 1:
                back.add(k)
            elif target not in state:
                state[target] = 1
                stack.append((target, iter(out.get(target, ()))))
    return back


# ----------------------------------------------------------------------------- DOT writing
_FONT = "DejaVu Sans"


_SUBSCRIPT = re.compile(r"_(\w+)")


def _title_markup(title: str) -> str:
    """A title as HTML-like markup: escaped, ``x_d`` written x<SUB>d</SUB>."""
    return _SUBSCRIPT.sub(r"<SUB>\1</SUB>", html.escape(title))


def _q(text: str) -> str:
    """A DOT double-quoted string."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _tooltip(block: Block) -> str:
    rate = f", sampled every {block.period:.6g} s" if block.period > 0.0 else ""
    return f"{block.title} — {block.cls} ‘{block.path.rsplit('/', 1)[-1]}’{rate}"


def _ports_table(side: str, names: list[str], indices: list[int], signals) -> str:
    rows = "".join(
        f'<TR><TD PORT="{side}{i}" BORDER="1" SIDES="{"L" if side == "i" else "R"}" '
        f'CELLPADDING="2"><FONT POINT-SIZE="9" COLOR="#555555">{signal_label(n, signals)}'
        f'</FONT></TD></TR>'
        for n, i in zip(names, indices))
    return f'<TABLE BORDER="0" CELLBORDER="0" CELLSPACING="0">{rows}</TABLE>'


def _block_label(block: Block, signals) -> str:
    title = _title_markup(block.title)
    rate = f" · {period_text(block.period)}" if block.period > 0.0 else ""
    cls = f'<BR/><FONT POINT-SIZE="8" COLOR="#777777">{html.escape(block.cls)}{rate}</FONT>'
    cells = []
    if len(block.inputs) > 1:
        cells.append(f"<TD>{_ports_table('i', block.input_names, block.inputs, signals)}</TD>")
    cells.append(f'<TD CELLPADDING="6">{title}{cls}</TD>')
    if len(block.outputs) > 1:
        cells.append(f"<TD>{_ports_table('o', block.output_names, block.outputs, signals)}</TD>")
    return f'<<TABLE BORDER="0" CELLBORDER="0" CELLSPACING="0"><TR>{"".join(cells)}</TR></TABLE>>'


def _node(block: Block, signals) -> str:
    return _node_shape(block, signals)[:-2] + f", id={_q(_svg_id(block))}, class={block.kind}];"


def _svg_id(block: Block) -> str:
    """The SVG id of a drawn block: ``block:<path>`` (a terminal: ``port:<path>``)."""
    return f"{'port' if block.kind in ('in', 'out') else 'block'}:{block.path}"


def _endpoint(block: Block, port: int | None, side: str) -> str:
    """A line's end as text: ``path.port_name`` of a block, a terminal's path."""
    if port is None:
        return block.path
    names = block.output_names if side == "o" else block.input_names
    ports = block.outputs if side == "o" else block.inputs
    return f"{block.path}.{names[ports.index(port)]}"


def _node_shape(block: Block, signals) -> str:
    tip = _q(_tooltip(block))
    if block.kind == "scope":
        return (f'{block.id} [shape=box, style="rounded,filled", fillcolor="#fff6d5", '
                f'height=0.3, width=0.5, margin="0.05,0.02", tooltip={tip}, '
                f'label=<<FONT POINT-SIZE="8" COLOR="#8a6d00">scope</FONT><BR/>'
                f'{signal_label(block.signal, signals)}>];')
    if block.kind == "sum":
        return (f'{block.id} [shape=circle, width=0.4, fixedsize=true, label="Σ", '
                f'xlabel=<<FONT POINT-SIZE="8" COLOR="#555555">{_title_markup(block.title)}'
                f'</FONT>>, tooltip={tip}];')
    if block.kind == "gain":
        return (f'{block.id} [shape=triangle, orientation=270, margin=0, width=0.7, height=0.7, '
                f'label=<<FONT POINT-SIZE="10">{_title_markup(block.title)}</FONT>>, '
                f'tooltip={tip}];')
    if block.kind == "bar":
        return (f'{block.id} [shape=box, style=filled, fillcolor=black, width=0.07, '
                f'height=0.8, label="", xlabel={_q(block.title)}, tooltip={tip}];')
    if block.kind in ("in", "out"):
        return (f'{block.id} [shape=ellipse, style=filled, fillcolor="#e8e8e8", height=0.3, '
                f'margin="0.05,0.02", label=<{signal_label(block.signal, signals)}>, '
                f'tooltip={_q(f"{block.kind} port ‘{block.title}’")}];')
    fill = {"plant": "#dde8f5", "diagram": "#eef3e8"}.get(block.kind, "white")
    return (f'{block.id} [shape=box, style="filled", fillcolor="{fill}", margin=0, '
            f'tooltip={tip}, label={_block_label(block, signals)}];')


def _end(block: Block, port: int | None, side: str) -> str:
    """A line's end in DOT: the port's cell, else the block; out of its right side, into its
    left side (signal flow left to right, a feedback line loops back around)."""
    compass = "e" if side == "o" else "w"
    ports = block.outputs if side == "o" else block.inputs
    if port is not None and block.kind in ("block", "plant", "diagram") and len(ports) > 1:
        return f"{block.id}:{side}{port}:{compass}"
    return f"{block.id}:{compass}"


def block_scheme_dot(diagram: Diagram, *, max_depth: int = 1,
                     titles: Mapping[str, str] | None = None,
                     signals: Mapping[str, str] = SIGNALS, caption: str | None = None) -> str:
    """The DOT text of ``diagram`` drawn as a block scheme (see the module docstring).

    Parameters
    ----------
    diagram : Diagram
    max_depth : int
        Nested diagrams at depth < ``max_depth`` are expanded as clusters (1: none).
    titles : mapping, optional
        Block title by system path (``"name"`` at the root, ``"outer/inner"`` inside a
        diagram; a cluster by its diagram's path); default: the name with spaces.
    signals : mapping
        Signal label (HTML-like markup) by port name or, for generic primitive ports, by
        block name; default :data:`SIGNALS`.
    caption : str, optional
        The picture's caption (default: the diagram's name).
    """
    graph = scheme_graph(diagram, max_depth=max_depth, titles=titles)
    caption = diagram.get_name() if caption is None else caption
    out = ["digraph block_scheme {",
           (f'  graph [rankdir=LR, fontname="{_FONT}", fontsize=12, labelloc=t, '
            f'label={_q(caption)}, nodesep=0.35, ranksep=0.55, newrank=true, '
            'forcelabels=true];'),
           f'  node [fontname="{_FONT}", fontsize=11];',
           f'  edge [fontname="{_FONT}", fontsize=10, arrowsize=0.7];']
    children: dict[str, list[Block]] = {}
    for block in graph.blocks:
        children.setdefault(block.parent, []).append(block)

    def emit(parent: str, indent: str):
        for block in children.get(parent, []):
            if block.kind == "cluster":
                out.append(f"{indent}subgraph cluster_{block.id} {{")
                out.append(f'{indent}  graph [id={_q("cluster:" + block.path)}, '
                           f'label=<{_title_markup(block.title)}'
                           f'<BR/><FONT POINT-SIZE="8" COLOR="#777777">{html.escape(block.cls)}'
                           f'</FONT>>, style="rounded", color="#6a8d4a", tooltip='
                           f'{_q(_tooltip(block))}];')
                emit(block.id, indent + "  ")
                out.append(f"{indent}}}")
            else:
                out.append(indent + _node(block, signals))

    emit("", "  ")
    by_id = {b.id: b for b in graph.blocks}
    back = feedback_lines(graph)
    for k, line in enumerate(graph.lines):
        source, target = by_id[line.source], by_id[line.target]
        ends = (f"{_endpoint(source, line.source_port, 'o')} → "
                f"{_endpoint(target, line.target_port, 'i')}")
        attrs = [f"label=<{signal_label(line.key, signals)}>", f"id={_q('line:' + ends)}",
                 f"tooltip={_q(line.key + ': ' + ends)}"]
        if k in back:
            attrs.append('color="#1f4e9a", fontcolor="#1f4e9a"')
        out.append(f"  {_end(source, line.source_port, 'o')} -> "
                   f"{_end(target, line.target_port, 'i')} [{', '.join(attrs)}];")
    out.append("}")
    return "\n".join(out) + "\n"


def _dot(fmt: str, source: str) -> bytes:
    dot = shutil.which("dot")
    if dot is None:
        raise RuntimeError("Graphviz 'dot' is needed to render diagrams; install it "
                           "(Debian/Ubuntu: apt-get install graphviz)")
    return subprocess.run([dot, f"-T{fmt}"], input=source.encode(), capture_output=True,
                          check=True).stdout


def block_scheme_svg(diagram: Diagram, **options) -> str:
    """The SVG text of :func:`block_scheme_dot` (same options)."""
    return _dot("svg", block_scheme_dot(diagram, **options)).decode()


def render_block_scheme(diagram: Diagram, path: str | Path, **options) -> Path:
    """Render :func:`block_scheme_dot` (same options) to ``path``: SVG, PNG or PDF by suffix.

    Raises
    ------
    ValueError
        If ``path`` does not end in ``.svg``, ``.png`` or ``.pdf``.
    RuntimeError
        If Graphviz's ``dot`` is not installed.
    """
    path = Path(path)
    fmt = path.suffix.lstrip(".").lower()
    if fmt not in ("svg", "png", "pdf"):
        raise ValueError(f"path must end in .svg, .png or .pdf, got {path.name!r}")
    return atomic_write_bytes(path, _dot(fmt, block_scheme_dot(diagram, **options)))
