"""Sphinx support for Drake's ``.. pydrake_system::`` directive.

Drake documents a system's ports with a YAML block in its docstring::

    .. pydrake_system::

        name: PDGravityController
        input_ports:
        - estimated_state
        - desired_state
        output_ports:
        - actuation

Drake's own documentation draws it as a block with its inputs on the left and its outputs on
the right; this extension does the same: an HTML table (arrows into and out of a box that
names the system) for the HTML builders and a plain text figure for the others.  A block
that is not a YAML mapping with a ``name`` and lists of port names is an error of the
document (reported at the docstring's line), not something dropped silently.
"""

from __future__ import annotations

import html

import yaml
from docutils import nodes
from docutils.parsers.rst import Directive
from sphinx.transforms.post_transforms import SphinxPostTransform

_KEYS = {"name", "input_ports", "output_ports"}


class pydrake_system_node(nodes.General, nodes.Element):
    """A system's ports; attributes ``name``, ``inputs`` and ``outputs``."""


def _ports(spec: dict, key: str) -> list[str]:
    ports = spec.get(key) or []
    if not isinstance(ports, list) or not all(isinstance(p, (str, int, float)) for p in ports):
        raise ValueError(f"{key} must be a list of port names")
    return [str(p) for p in ports]


def parse_system_block(text: str) -> tuple[str, list[str], list[str]]:
    """The ``(name, inputs, outputs)`` of a ``pydrake_system`` YAML block.

    Raises
    ------
    ValueError
        If the block is not a mapping with a ``name`` and lists of port names, or has other
        keys.
    """
    spec = yaml.safe_load(text)
    if not isinstance(spec, dict) or "name" not in spec:
        raise ValueError("expected a YAML mapping with 'name', 'input_ports', 'output_ports'")
    unknown = set(spec) - _KEYS
    if unknown:
        raise ValueError(f"unknown keys {sorted(unknown)}; valid keys: {sorted(_KEYS)}")
    return str(spec["name"]), _ports(spec, "input_ports"), _ports(spec, "output_ports")


class PydrakeSystemDirective(Directive):
    """``.. pydrake_system::`` with the YAML port list as its content."""

    has_content = True

    def run(self):
        try:
            name, inputs, outputs = parse_system_block("\n".join(self.content))
        except (ValueError, yaml.YAMLError) as error:
            raise self.error(f"pydrake_system: {error}") from None
        node = pydrake_system_node(name=name, inputs=inputs, outputs=outputs)
        # Searchable text and a caption that non-HTML readers also get.
        node["text"] = text_figure(name, inputs, outputs)
        return [node]


def text_figure(name: str, inputs: list[str], outputs: list[str]) -> str:
    """The block as monospaced text: ``input →`` | name | ``→ output``."""
    rows = max(len(inputs), len(outputs), 1)
    left = [f"{p} →" for p in inputs] + [""] * (rows - len(inputs))
    right = [f"→ {p}" for p in outputs] + [""] * (rows - len(outputs))
    lw = max((len(s) for s in left), default=0)
    box = max(len(name) + 4, 8)
    lines = []
    for i in range(rows):
        middle = f"| {name:^{box - 4}} |" if i == (rows - 1) // 2 else "|" + " " * (box - 2) + "|"
        lines.append(f"{left[i]:>{lw}} {middle} {right[i]}".rstrip())
    return "\n".join(lines)


def _port_html(port: str) -> str:
    """A port name as code; a remark after it (``name (only with ...)``) as plain text."""
    name, space, remark = port.partition(" ")
    text = f"<code>{html.escape(name)}</code>"
    if space:
        text += f' <span class="pydrake-system-remark">{html.escape(remark)}</span>'
    return text


def visit_html(self, node):
    rows = max(len(node["inputs"]), len(node["outputs"]), 1)
    out = [('<table class="pydrake-system" '
            f'aria-label="ports of {html.escape(node["name"])}"><tbody>')]
    for i in range(rows):
        out.append("<tr>")
        if i < len(node["inputs"]):
            out.append(f'<td class="pydrake-system-input">'
                       f'{_port_html(node["inputs"][i])}&nbsp;→</td>')
        else:
            out.append('<td class="pydrake-system-input"></td>')
        if i == 0:
            out.append(f'<td class="pydrake-system-block" rowspan="{rows}">'
                       f'{html.escape(node["name"])}</td>')
        if i < len(node["outputs"]):
            out.append(f'<td class="pydrake-system-output">→&nbsp;'
                       f'{_port_html(node["outputs"][i])}</td>')
        else:
            out.append('<td class="pydrake-system-output"></td>')
        out.append("</tr>")
    out.append("</tbody></table>")
    self.body.append("".join(out))
    raise nodes.SkipNode


def visit_text(self, node):
    self.add_text(node["text"])
    raise nodes.SkipNode


class PortsAsLiteral(SphinxPostTransform):
    """For builders other than HTML and text (LaTeX, man, ...): the text figure, literally."""

    default_priority = 400

    def run(self, **kwargs):
        if self.app.builder.format in ("html", "text"):
            return
        for node in list(self.document.findall(pydrake_system_node)):
            node.replace_self(nodes.literal_block(node["text"], node["text"]))


def setup(app):
    app.add_node(
        pydrake_system_node,
        html=(visit_html, None),
        text=(visit_text, None),
    )
    app.add_directive("pydrake_system", PydrakeSystemDirective)
    app.add_post_transform(PortsAsLiteral)
    app.add_css_file("pydrake_system.css")
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
