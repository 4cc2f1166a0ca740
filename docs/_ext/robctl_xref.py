"""Resolve the package's short and re-exported cross-references, and only those.

The docstrings name objects as a reader would: by their short name in the module's context
(``:class:`JointTrajectory```) or through the package that re-exports them
(``:class:`drake_robctl.controllers.PDGravityController```), while each object is documented
once, in the module that defines it.  A reference Sphinx cannot resolve is looked up here:

1. imported from the referring module's context (or as a dotted path), then linked at the
   object's defining ``module.qualname`` if that is documented, or at its module (a constant
   without a docstring of its own);
2. else, when exactly one documented object ends with ``.<target>``, linked there;
3. else, an attribute named in its class's docstring (set in ``__init__``): the class.

What resolves to another library (pydrake, numpy, scipy, Dask, the standard library) is
Drake's or that library's documentation, not reachable offline: those references stay plain
text without a warning.  Anything else that does not resolve stays a nitpicky warning.
"""

from __future__ import annotations

import builtins
import importlib

_EXTERNAL = ("pydrake", "numpy", "scipy", "dask", "distributed", "matplotlib", "pandas",
             "builtins", "collections", "pathlib", "typing", "dataclasses")


def _import(dotted: str):
    """``(object, module it was found in)`` for a dotted path, or ``(None, None)``."""
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except Exception:  # noqa: BLE001, S112 - any failure means "not this path"
            continue
        module = obj.__name__
        try:
            for part in parts[i:]:
                obj = getattr(obj, part)
        except Exception:  # noqa: BLE001 - pybind properties may raise anything
            return None, None
        return obj, module
    return None, None


def _lookup(target: str, module: str | None, cls: str | None):
    target = target.lstrip(".~")
    if not target:
        return None, None
    tries = []
    if module and cls:
        tries.append(f"{module}.{cls}.{target}")
    if module:
        tries.append(f"{module}.{target}")
    tries.append(target)
    for dotted in tries:
        obj, found_in = _import(dotted)
        if obj is not None:
            return obj, found_in
    if "." not in target and hasattr(builtins, target):
        return getattr(builtins, target), "builtins"
    return None, None


def _defining_name(obj) -> str | None:
    if isinstance(obj, type(builtins)):
        return obj.__name__
    target = getattr(obj, "fget", None) or getattr(obj, "__func__", None) or obj
    module = getattr(target, "__module__", None)
    qualname = getattr(target, "__qualname__", None)
    if isinstance(module, str) and isinstance(qualname, str):
        return f"{module}.{qualname}"
    return None


def _candidates(env, node):
    domain = env.get_domain("py")
    objects = domain.objects
    target = node["reftarget"].lstrip(".~")
    obj, found_in = _lookup(target, node.get("py:module"), node.get("py:class"))
    if obj is not None:
        name = _defining_name(obj)
        if name in objects:
            return name, False
        defined_in = name.rsplit(".", 1)[0] if name else None
        if name and name.split(".")[0] in _EXTERNAL:
            return None, True
        # a constant without a docstring of its own: link to the module that holds it
        for module in (defined_in, found_in):
            if module in objects and module.startswith("drake_robctl"):
                return module, False
        if (found_in or "").split(".")[0] in _EXTERNAL:
            return None, True
    # a member reached through a re-exported class: the class's defining name + the member
    head, _, member = target.rpartition(".")
    if head and member:
        owner, _ = _lookup(head, node.get("py:module"), node.get("py:class"))
        name = _defining_name(owner) if owner is not None else None
        if name and f"{name}.{member}" in objects:
            return f"{name}.{member}", False
    matches = {n for n in objects if n.endswith("." + target)}
    if len(matches) == 1:
        return matches.pop(), False
    # an instance attribute named from its class's docstring: link to the class
    owner = f"{node.get('py:module')}.{node.get('py:class')}"
    if node["reftype"] == "attr" and "." not in target and owner in objects:
        return owner, False
    if target.split(".")[0] in _EXTERNAL:
        return None, True
    return None, False


def resolve(app, env, node, contnode):
    if node.get("refdomain") != "py":
        return None
    full, _ = _candidates(env, node)
    if full is None:
        return None
    domain = env.get_domain("py")
    docname, anchor = domain.objects[full].docname, domain.objects[full].node_id
    from sphinx.util.nodes import make_refnode

    return make_refnode(app.builder, node["refdoc"], docname, anchor, contnode, full)


def quiet_external(app, domain, node):
    if node.get("refdomain") == "py":
        _, external = _candidates(app.env, node)
        if external:
            return True
    return None


def setup(app):
    app.connect("missing-reference", resolve)
    app.connect("warn-missing-reference", quiet_external)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
