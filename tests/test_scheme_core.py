"""The one handle type, the one logs type and the one registry type, on small exact systems."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.primitives import ConstantVectorSource, Integrator

from drake_robctl.registry import Registry, UnknownIdError
from drake_robctl.schemes import SchemeAssembly, simulate_scheme


def _ramp_scheme(rate=2.0, x0=1.0, period=0.1):
    a = SchemeAssembly("ramp")
    source = a.add("source", ConstantVectorSource([rate]))
    integrator = a.add("integrator", Integrator(1))
    a.connect(source.get_output_port(), integrator.get_input_port())
    a.scope("position", integrator.get_output_port(), period)
    a.scope("rate", source.get_output_port(), period)

    def initialize(context):
        integrator.set_integral_value(integrator.GetMyMutableContextFromRoot(context), [x0])

    return a.build(initialize=initialize, info={"rate": rate})


def test_simulated_ramp_is_exact_and_logs_share_a_time_base():
    scheme = _ramp_scheme()
    logs = simulate_scheme(scheme, 1.0)
    t = logs.t
    assert t[0] == 0.0 and t[-1] == pytest.approx(1.0)
    np.testing.assert_allclose(logs["position"][:, 0], 1.0 + 2.0 * t, atol=1e-12)
    np.testing.assert_allclose(logs.rate, 2.0)
    assert scheme.scopes["position"].get_name() == "position_log"
    assert scheme.blocks["integrator"].get_name() == "integrator"


def test_logs_name_what_was_logged_when_asked_for_something_else():
    logs = simulate_scheme(_ramp_scheme(), 0.2)
    with pytest.raises(KeyError, match="logged: position, rate"):
        logs["velocity"]
    with pytest.raises(AttributeError, match="logged: position, rate"):
        logs.velocity


def test_a_scheme_without_plant_says_so():
    with pytest.raises(ValueError, match="0 plants"):
        _ramp_scheme().plant


def test_assembly_refuses_two_blocks_or_scopes_with_one_name():
    a = SchemeAssembly("twice")
    src = a.add("source", ConstantVectorSource([1.0]))
    with pytest.raises(ValueError, match="already has a block 'source'"):
        a.add("source", ConstantVectorSource([1.0]))
    a.scope("x", src.get_output_port(), 0.1)
    with pytest.raises(ValueError, match="already logs a signal 'x'"):
        a.scope("x", src.get_output_port(), 0.1)
    with pytest.raises(ValueError, match="log_period"):
        a.scope("y", src.get_output_port(), 0.0)


class _Item:
    def __init__(self, ident):
        self.id = ident


def test_registry_orders_refuses_duplicates_and_names_valid_ids():
    loaded = []
    reg = Registry("thing", loader=lambda: loaded.append(reg.add(_Item("b"))))
    reg.add(_Item("a"))
    assert reg.ids() == ["a", "b"] and len(loaded) == 1
    reg.ids()
    assert len(loaded) == 1  # the loader runs once
    with pytest.raises(ValueError, match="already registered"):
        reg.add(_Item("a"))
    with pytest.raises(UnknownIdError, match="unknown thing id 'c'; valid ids: a, b"):
        reg.get("c")
    assert reg.remove("a").id == "a" and "a" not in reg


def test_a_catalog_module_that_does_not_import_is_an_error_naming_it(monkeypatch):
    from drake_robctl.experiments import catalog

    monkeypatch.setattr(catalog, "MODULES", ("no_such_chapter",))
    monkeypatch.setattr(catalog, "_loaded", False)
    with pytest.raises(ImportError, match="drake_robctl.experiments.no_such_chapter"):
        catalog.load_all()
