"""Document Drake systems as Drake documents them: our own members, our constructor.

A scalar-type templated system (``Foo_ = TemplateSystem.define(...)``, ``Foo = Foo_[None]``)
is a class whose ``__name__`` is the instantiation's (``Foo_𝓣float𝓤``), with Drake's scalar
conversion methods (``ToAutoDiffXd``, ...) in its own ``__dict__`` and a ``(*args, **kwargs)``
constructor.  For the documentation build only, the double-valued class is given its
module-level name, its docstring (not the ``#:`` comment of the assignment), the signature of
its ``_construct`` and only the members this package defines; the template object ``Foo_`` is
documented as the template of ``Foo``.  On every system, members inherited from pydrake are
left to Drake's documentation.
"""

from __future__ import annotations

import importlib
import inspect

from pydrake.common.cpp_template import TemplateBase

_RENAMED: dict[int, type] = {}  # by id: some objects autodoc meets are unhashable


def name_template_instantiations(module_names) -> None:
    for name in module_names:
        module = importlib.import_module(name)
        for attr, value in list(vars(module).items()):
            if (inspect.isclass(value) and value.__module__ == name
                    and "𝓣" in value.__name__ and "𝓣" not in attr
                    and not attr.startswith("_")):
                value.__name__ = value.__qualname__ = attr
                _RENAMED[id(value)] = value


def docstring(app, what, name, obj, options, lines):
    if isinstance(obj, TemplateBase) and not lines:
        short = name.rsplit(".", 1)[-1]
        plain = short.removesuffix("_")
        lines[:] = [(f"Scalar-type template of :class:`{plain}` (``{short}[float]``, "
                     f"``{short}[AutoDiffXd]``).")]
    elif _RENAMED.get(id(obj)) is obj:
        lines[:] = inspect.cleandoc(obj.__doc__ or "").splitlines() + [""]


def signature(app, what, name, obj, options, sig, return_annotation):
    if what == "class" and _RENAMED.get(id(obj)) is obj and hasattr(obj, "_construct"):
        params = list(inspect.signature(obj._construct).parameters.values())[1:]
        params = [p.replace(annotation=inspect.Parameter.empty) for p in params
                  if p.name != "converter"]
        return str(inspect.Signature(params)), return_annotation
    return None


def _from_pydrake(member) -> bool:
    target = getattr(member, "fget", None) or getattr(member, "__func__", None) or member
    module = str(getattr(target, "__module__", "") or "")
    return (module.startswith("pydrake") or isinstance(member, TemplateBase)
            or type(target).__name__ in ("instancemethod", "builtin_function_or_method"))


def skip_member(app, what, name, obj, skip, options):
    if what == "class" and not skip and _from_pydrake(obj):
        return True
    if "𝓣" in name:  # an instantiation pydrake registers under its mangled name
        return True
    return None


def setup(app):
    from robctl_pages import public_modules

    name_template_instantiations(public_modules())
    # Before numpydoc (priority 500), which parses the lines it is given.
    app.connect("autodoc-process-docstring", docstring, priority=100)
    app.connect("autodoc-process-signature", signature)
    app.connect("autodoc-skip-member", skip_member)
    return {"version": "1", "parallel_read_safe": True}
