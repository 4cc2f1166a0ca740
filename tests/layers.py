"""The package's layer order, and an AST walk that checks every import against it.

Layers, lowest first; a module may import from its own layer's package and from any
lower layer, never from a higher one.  Packages that share a layer (``controllers`` and
``observers``) do not import each other.  Every import counts: module level, inside
functions (lazy imports), and ``importlib.import_module`` of a literal name.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

PACKAGE = "drake_robctl"

#: Lowest first.  Each layer is a tuple of sibling units (a module or a package); a module
#: belongs to the unit that is the longest prefix of its dotted name.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("drake_robctl", "validation", "atomic_io", "registry", "robot_data"),
    ("rotations",),
    ("kinematics",),
    ("plants", "simulation"),
    ("planners",),
    ("controllers", "observers"),
    ("analysis",),
    ("visualization",),
    ("schemes",),
    ("experiments",),
    ("sweeps",),
    ("report",),
    ("cli",),
)


def _unit_table():
    table = {}
    for level, units in enumerate(LAYERS):
        for unit in units:
            table[unit if unit == PACKAGE else f"{PACKAGE}.{unit}"] = level
    return table


def unit_of(module: str) -> str:
    """The layer unit (dotted name) a module belongs to."""
    table = _unit_table()
    parts = module.split(".")
    for k in range(len(parts), 0, -1):
        prefix = ".".join(parts[:k])
        if prefix in table:
            return prefix
    raise KeyError(f"module {module!r} is in no layer; add its package to tests/layers.py")


def layer_of(module: str) -> int:
    return _unit_table()[unit_of(module)]


def _module_name(root: Path, path: Path) -> str:
    rel = path.relative_to(root.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def imports_of(root: Path) -> dict[str, set[tuple[str, int]]]:
    """``module -> {(imported module, line)}`` for every module of the package at ``root``."""
    found: dict[str, set[tuple[str, int]]] = defaultdict(set)
    for path in sorted(root.rglob("*.py")):
        module = _module_name(root, path)
        is_pkg = path.name == "__init__.py"
        here = module.split(".") if is_pkg else module.split(".")[:-1]
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = here[:len(here) - (node.level - 1)]
                    stem = ".".join(base + ([node.module] if node.module else []))
                else:
                    stem = node.module or ""
                # ``from pkg import sub`` may name a submodule: count both readings
                targets = [stem] + [f"{stem}.{a.name}" for a in node.names]
            elif (isinstance(node, ast.Call) and getattr(node.func, "attr", getattr(
                    node.func, "id", None)) == "import_module" and node.args
                  and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)):
                name = node.args[0].value
                if name.startswith(".") and len(node.args) > 1:
                    name = ".".join(here) + name  # import_module(".x", __name__)
                targets = [name]
            for target in targets:
                if target == PACKAGE or target.startswith(PACKAGE + "."):
                    found[module].add((target, node.lineno))
    return found


def _existing(target: str, modules: set[str]) -> str | None:
    """The longest prefix of ``target`` that is a module of the package."""
    parts = target.split(".")
    for k in range(len(parts), 0, -1):
        name = ".".join(parts[:k])
        if name in modules:
            return name
    return None


def violations(root: Path) -> list[str]:
    """Every import against the layer order, and every import cycle between modules."""
    graph = imports_of(root)
    modules = {_module_name(root, p) for p in root.rglob("*.py")}
    problems = []
    edges: dict[str, set[str]] = defaultdict(set)
    for module, targets in sorted(graph.items()):
        resolved = {(_existing(target, modules), line) for target, line in targets}
        for real, line in sorted(resolved, key=lambda r: (r[1], r[0] or "")):
            if real is None or real == module:
                continue
            src, dst = unit_of(module), unit_of(real)
            if src == PACKAGE and module != PACKAGE:
                src = module
            edges[module].add(real)
            if src == dst:
                continue
            ls, ld = layer_of(module), layer_of(real)
            if ld > ls:
                problems.append(f"{module}:{line} imports {real} (layer {ld} {dst!r} is above "
                                f"layer {ls} {src!r})")
            elif ld == ls and dst != PACKAGE and not dst.startswith(src + "."):
                problems.append(f"{module}:{line} imports {real}: siblings {src!r} and {dst!r} "
                                f"share layer {ls} and must not import each other")
    problems += [f"import cycle: {' -> '.join(c)}" for c in _cycles(edges)]
    return problems


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan), each as a cycle."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp) + [sorted(comp)[0]])

    for v in sorted(set(edges) | {w for ws in edges.values() for w in ws}):
        if v not in index:
            visit(v)
    return out
