"""The report page as a reader meets it: a short real report, parsed, every link followed.

Three cheap experiments (a kinematic path with its animation, the one-joint servo with its two
claims, a short inverse-dynamics run) are run by :func:`build_report` with a short duration;
the HTML is parsed with the standard library and every link, picture and frame is resolved
against the report folder.
"""

from __future__ import annotations

import json
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest

from drake_robctl.experiments.registry import get_experiment
from drake_robctl.report import build_report

ONLY = ["ch1-line-q5-pi4", "dob-siso-step-load", "ch3-inverse-dynamics-nominal"]


class _Page(HTMLParser):
    """Ids, links, pictures and frames of a page, and the claim rows with their links."""

    def __init__(self):
        super().__init__()
        self.ids: set[str] = set()
        self.links: list[str] = []
        self.images: list[dict] = []
        self.frames: list[dict] = []
        self.claim_rows: dict[str, list[str]] = {}
        self.section_links: dict[str, list[str]] = {}
        self._row: str | None = None
        self._section: str | None = None
        self._depth = 0

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            assert a["id"] not in self.ids, f"duplicate id {a['id']!r}"
            self.ids.add(a["id"])
        if tag == "tr" and a.get("id", "").startswith("claim-"):
            self._row = a["id"]
            self.claim_rows[self._row] = []
        if tag == "section":
            self._section = a.get("id")
            self.section_links[self._section] = []
        if tag == "a" and "href" in a:
            self.links.append(a["href"])
            if self._row:
                self.claim_rows[self._row].append(a["href"])
            if self._section:
                self.section_links[self._section].append(a["href"])
        if tag == "img":
            self.images.append(a)
        if tag == "iframe":
            self.frames.append(a)

    def handle_endtag(self, tag):
        if tag == "tr":
            self._row = None
        if tag == "section":
            self._section = None


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    rep = build_report(out, only=ONLY, overrides={"duration": 1.5}, progress=False)
    assert not rep.failures, rep.failures
    page = _Page()
    page.feed(rep.index.read_text())
    return rep, out, page


def _resolve(out: Path, ref: str, ids: set[str]) -> bool:
    parts = urlsplit(ref)
    assert not parts.scheme and not parts.netloc, f"the report links outside itself: {ref}"
    if not parts.path:
        return parts.fragment in ids
    return (out / unquote(parts.path)).is_file()


def test_every_link_picture_and_frame_resolves(report):
    _, out, page = report
    refs = page.links + [i["src"] for i in page.images] + [f["src"] for f in page.frames]
    assert len(refs) > 20
    broken = [r for r in refs if not _resolve(out, r, page.ids)]
    assert not broken, f"links that resolve to nothing: {broken}"
    assert all(i.get("alt", "").strip() for i in page.images), "a picture without alt text"


def test_claim_rows_link_to_their_experiments_and_back(report):
    rep, _, page = report
    judged = [r for r in rep.claims if not r["measured"].startswith("not run:")]
    assert {f"claim-{r['id']}" for r in judged} == set(page.claim_rows)
    assert len(judged) >= 2 and all(r["holds"] is not None for r in judged)
    for r in judged:
        links = page.claim_rows[f"claim-{r['id']}"]
        for exp_id in r["experiments"]:
            assert f"#{exp_id}" in links and exp_id in page.ids
            # the experiment's section shows the claim, linked back to its row
            assert f"#claim-{r['id']}" in page.section_links[exp_id]


def test_claims_not_run_are_counted_not_listed_as_rows(report):
    rep, _, page = report
    hidden = [r for r in rep.claims if r["measured"].startswith("not run:")]
    assert hidden, "a three-experiment report leaves most claims without their experiments"
    html = rep.index.read_text()
    assert f"{len(hidden)} claims not judged" in html
    assert not any(f"claim-{r['id']}" in page.ids for r in hidden)


def test_contents_by_document_and_chapter(report):
    rep = report[0]
    html = rep.index.read_text()
    toc = html[html.index("<nav"):html.index("</nav>")]
    for doc in ("001:", "003:"):
        assert doc in toc
    assert "Ch. 1:" in toc and "Ch. 3:" in toc and "servomechanism" in toc
    for exp_id in ONLY:
        assert f"href='#{exp_id}'" in toc


def test_units_schemes_and_animation_beside_the_figures(report):
    rep, out, page = report
    html = rep.index.read_text()
    assert "<td title='simulated time" in html and "<td>s</td>" in html  # parameter units
    assert "<td>rad/s</td>" in html                                      # a metric unit
    for exp_id in ONLY:
        exp = get_experiment(exp_id)
        figures = json.loads((out / exp_id / "figures.json").read_text())
        srcs = [i["src"] for i in page.images]
        for fig in figures:
            assert f"{exp_id}/{fig['file']}" in srcs
        for name in exp.schemes:
            svg = out / "schemes" / f"{name}.svg"
            assert f"schemes/{name}.svg" in srcs and "<svg" in svg.read_text()
    assert get_experiment("dob-siso-step-load").schemes
    animated = [f["src"] for f in page.frames]
    assert "ch1-line-q5-pi4/animation.html" in animated
    assert all(f.get("loading") == "lazy" for f in page.frames)


def test_a_claim_on_a_failed_run_is_shown_and_links_to_the_failure(tmp_path):
    from drake_robctl.experiments import registry
    from drake_robctl.experiments.registry import (
        Claim,
        ClaimResult,
        Experiment,
        Parameter,
    )

    def broken(params, ctx):
        raise RuntimeError("broken on purpose")

    exp = registry.register(Experiment("test-page-broken", "broken", "test", "raises",
                                       (Parameter("duration", 1.0, "s"),), broken))
    claim = registry.register_claim(Claim("test-page-claim", "test", "the broken run holds", "-",
                                          (exp.id,), lambda m: ClaimResult("", True)))
    try:
        rep = build_report(tmp_path, only=[exp.id], progress=False)
    finally:
        registry.EXPERIMENTS.remove(exp.id)
        registry.CLAIMS.remove(claim.id)
    row = next(r for r in rep.claims if r["id"] == claim.id)
    assert row["holds"] is None and row["measured"] == f"failed: {exp.id}"
    page = _Page()
    page.feed(rep.index.read_text())
    assert f"#{exp.id}" in page.claim_rows[f"claim-{claim.id}"]
    assert all(_resolve(tmp_path, r, page.ids) for r in page.links)


def test_a_warning_during_a_report_is_one_line_naming_the_experiment(capsys):
    import warnings

    from drake_robctl.report import _warnings_as_lines

    with _warnings_as_lines("dob-rect-dob-1000-2ms"):
        warnings.warn("omega_r·period = 2 is on the limit", UserWarning, stacklevel=1)
    err = capsys.readouterr().err
    assert err == "dob-rect-dob-1000-2ms: UserWarning: omega_r·period = 2 is on the limit\n"
    with warnings.catch_warnings(record=True) as caught:  # the usual handling is back after it
        warnings.simplefilter("always")
        warnings.warn("after", UserWarning, stacklevel=1)
    assert [str(w.message) for w in caught] == ["after"]
