"""The full report: every experiment run with a progress bar, claims judged, one HTML page."""

from __future__ import annotations

import json

import numpy as np
import pytest
from pydrake.systems.primitives import ConstantVectorSource, Integrator

from drake_robctl.experiments import registry
from drake_robctl.experiments.registry import Claim, ClaimResult, Experiment, Parameter
from drake_robctl.report import build_report
from drake_robctl.schemes import SchemeAssembly
from drake_robctl.schemes.catalog import SchemeEntry
from drake_robctl.schemes.render import render_schemes


def _ramp(params, ctx):
    return {"slope": params["slope"], "end": params["slope"] * params["duration"]}


def _broken(params, ctx):
    raise RuntimeError("this experiment is broken on purpose")


@pytest.fixture
def registered():
    exps = [Experiment("test-ramp", "ramp", "test", "x = slope t",
                       (Parameter("duration", 2.0, "s"), Parameter("slope", 3.0)), _ramp),
            Experiment("test-broken", "broken", "test", "raises", (Parameter("duration", 1.0, "s"),),
                       _broken)]
    claim = Claim("test-claim", "test", "the ramp ends at 6", "6", ("test-ramp",),
                  lambda m: ClaimResult(f"end = {m['test-ramp']['end']:g}",
                                        abs(m["test-ramp"]["end"] - 6.0) < 1e-12))
    for e in exps:
        registry.register(e)
    registry.register_claim(claim)
    yield
    for e in exps:
        registry.EXPERIMENTS.remove(e.id)
    registry.CLAIMS.remove(claim.id)


def test_report_runs_judges_and_survives_a_broken_experiment(registered, tmp_path):
    rep = build_report(tmp_path, only=["test-ramp", "test-broken"], progress=False)
    assert set(rep.results) == {"test-ramp"} and set(rep.failures) == {"test-broken"}
    rows = {r["id"]: r for r in json.loads((tmp_path / "claims.json").read_text())}
    assert rows["test-claim"]["holds"] is True and rows["test-claim"]["measured"] == "end = 6"
    page = (tmp_path / "index.html").read_text()
    assert "the ramp ends at 6" in page and "broken on purpose" in page


def test_report_overrides_apply_and_change_the_verdict(registered, tmp_path):
    rep = build_report(tmp_path, only=["test-ramp"], overrides={"duration": 1.0}, progress=False)
    row = next(r for r in rep.claims if r["id"] == "test-claim")
    assert row["holds"] is False and row["measured"] == "end = 3"


def test_scheme_renders_live_diagram_to_svg(tmp_path):
    def build():
        a = SchemeAssembly("ramp")
        src = a.add("source", ConstantVectorSource(np.ones(1)))
        integ = a.add("integrator", Integrator(1))
        a.connect(src.get_output_port(), integ.get_input_port())
        return a.build()

    entry = SchemeEntry("test_scheme", "test", "Fig. 0", "a ramp", build)
    paths = render_schemes(tmp_path, only=["test_scheme"], entries=[entry], progress=False)
    svg = paths[0].read_text()
    assert svg.lstrip().startswith("<?xml") and "integrator" in svg
    assert "Fig. 0" in (tmp_path / "INDEX.md").read_text()
    with pytest.raises(ValueError, match="unknown scheme"):
        render_schemes(tmp_path, only=["nope"], entries=[entry])
