"""The full reproduction report: every experiment run, every claim judged, one HTML page."""

from __future__ import annotations

import html
import os
import traceback
from dataclasses import dataclass
from pathlib import Path

from tqdm.auto import tqdm

from . import __version__
from .atomic_io import atomic_write_json, atomic_write_text
from .experiments.registry import ClaimResult, claims, experiments, get_experiment
from .experiments.runner import RunResult, run_experiment
from .sweeps.studies import get_study, studies

__all__ = ["ReportResult", "build_report", "judge_claims"]


@dataclass(frozen=True)
class ReportResult:
    index: Path
    results: dict
    failures: dict
    claims: list
    studies: dict


def _run_studies(out: Path, progress: bool, failures: dict) -> dict:
    from .sweeps.engine import run_sweep  # pandas and Dask, only when studies run

    tables = {}
    for study in studies():
        try:
            tables[study.id] = run_sweep(study.id, out=out / "studies" / study.id, progress=progress)
        except KeyboardInterrupt:
            raise
        except Exception:
            failures[f"study {study.id}"] = traceback.format_exc(limit=6)
    return tables


def _study_section(study_id: str, df, out: Path) -> str:
    e = html.escape
    folder = out / "studies" / study_id
    a = df.attrs
    parts = [f"<h3 id='{e(study_id)}'>{e(study_id)}</h3><p>{e(get_study(study_id).description)}. "
             f"{a.get('total', len(df))} rows ({a.get('failed', 0)} failed); table: "
             f"<a href='studies/{e(study_id)}/results.csv'>results.csv</a>, "
             f"<a href='studies/{e(study_id)}/summary.csv'>summary.csv</a>.</p>"]
    for png in sorted((folder / "plots").glob("*.png")):
        rel = os.path.relpath(png, out)
        parts.append(f"<img src='{e(rel)}' title='{e(png.stem)}'>")
    return "\n".join(parts)


def judge_claims(metrics_by_id: dict) -> list[dict]:
    """Evaluate every registered claim whose experiments (or studies) all have results.

    ``metrics_by_id`` maps an experiment id to its metrics and a study id to its table.
    """
    studies()  # the studies' claims are registered with the studies
    rows = []
    for claim in claims():
        row = {"id": claim.id, "source": claim.source, "claim": claim.text,
               "paper": claim.paper_value, "experiments": list(claim.experiments)}
        missing = [e for e in claim.experiments if e not in metrics_by_id]
        if missing:
            row |= {"measured": f"not run: {', '.join(missing)}", "holds": None}
        else:
            try:
                res: ClaimResult = claim.evaluate({e: metrics_by_id[e] for e in claim.experiments})
                row |= {"measured": res.measured, "holds": bool(res.holds)}
            except Exception as err:  # a claim that cannot be judged is reported, not hidden
                row |= {"measured": f"could not evaluate: {err}", "holds": None}
        rows.append(row)
    return rows


def _fmt(v) -> str:
    if v is None:
        return "—"
    if isinstance(v, float):
        return f"{v:.4g}"
    return html.escape(str(v))


def _page(results: dict, failures: dict, claim_rows: list, out: Path, tables: dict) -> str:
    e = html.escape
    parts = [f"""<!doctype html><html><head><meta charset="utf-8">
<title>drake_robctl reproduction report</title>
<style>body{{font-family:sans-serif;max-width:1200px;margin:auto;padding:1em}}
table{{border-collapse:collapse;margin:0.5em 0}}td,th{{border:1px solid #bbb;padding:3px 8px;vertical-align:top}}
.yes{{background:#d8f5d0}}.no{{background:#f9d0d0}}.na{{background:#eee}}img{{max-width:560px;margin:4px}}
code{{background:#f3f3f3}}</style></head><body>
<h1>drake_robctl reproduction report</h1><p>drake_robctl {e(__version__)}. Every experiment below was
run by <code>robctl report</code>; the claims table judges the source documents' claims from the
measured metrics.</p><h2>Claims</h2><table><tr><th>source</th><th>claim</th><th>paper</th>
<th>measured</th><th>holds</th></tr>"""]
    for row in claim_rows:
        cls = {True: "yes", False: "no", None: "na"}[row["holds"]]
        word = {True: "yes", False: "no", None: "n/a"}[row["holds"]]
        parts.append(f"<tr><td>{e(row['source'])}</td><td>{e(row['claim'])}</td>"
                     f"<td>{e(row['paper'])}</td><td>{e(row['measured'])}</td>"
                     f"<td class='{cls}'>{word}</td></tr>")
    parts.append("</table>")
    if failures:
        parts.append("<h2>Failed experiments</h2><ul>")
        for exp_id, err in failures.items():
            parts.append(f"<li><b>{e(exp_id)}</b>: <pre>{e(err)}</pre></li>")
        parts.append("</ul>")
    parts.append("<h2>Experiments</h2>")
    for exp_id, res in results.items():
        exp = get_experiment(exp_id)
        rel = os.path.relpath(res.out_dir, out)
        parts.append(f"<h3 id='{e(exp_id)}'>{e(exp_id)}: {e(exp.title)}</h3>"
                     f"<p>{e(exp.source)}. {e(exp.description)}</p>")
        parts.append("<table><tr><th>parameter</th><th>value</th></tr>" + "".join(
            f"<tr><td>{e(k)}</td><td>{_fmt(v)}</td></tr>" for k, v in res.params.items()) + "</table>")
        parts.append("<table><tr><th>metric</th><th>value</th></tr>" + "".join(
            f"<tr><td>{e(k)}</td><td>{_fmt(v)}</td></tr>" for k, v in res.metrics.items()) + "</table>")
        for fig in res.figures:
            parts.append(f"<figure style='display:inline-block'><img src='{e(rel)}/{e(fig['file'])}'>"
                         f"<figcaption>{e(fig.get('caption', ''))}</figcaption></figure>")
        if (Path(res.out_dir) / "animation.html").exists():
            parts.append(f"<p><a href='{e(rel)}/animation.html'>Meshcat animation</a></p>")
    if tables:
        parts.append("<h2>Robustness studies</h2>")
        parts.extend(_study_section(sid, df, out) for sid, df in tables.items())
    parts.append("</body></html>")
    return "\n".join(parts)


def build_report(out: str | Path = "report", *, only: list[str] | None = None,
                 overrides: dict | None = None, resume: bool = True, animate: bool = True,
                 progress: bool = True, studies: bool | None = None) -> ReportResult:
    """Run every registered experiment (or ``only`` these) and write ``out/index.html``.

    Parameters
    ----------
    out : path
        Report folder; each experiment writes ``out/<id>/``.
    only : list of str, optional
        Experiment ids to run (unknown ids raise before anything runs).
    overrides : dict, optional
        ``{parameter: value}`` applied to every experiment that has that parameter (e.g.
        ``{"duration": 1.0}`` for a quick look).
    resume : bool
        Skip experiments whose finished outputs with the same parameters are already in ``out``.
    animate, progress : bool
        Write animations; show a progress bar.
    studies : bool, optional
        Run the registered robustness studies (:mod:`drake_robctl.sweeps`, resumable) and show
        their plots; default: only for a full report (no ``only``, no ``overrides``).
    """
    out = Path(out)
    chosen = [get_experiment(i) for i in only] if only else experiments()
    results: dict[str, RunResult] = {}
    failures: dict[str, str] = {}
    bar = tqdm(chosen, desc="report", unit="exp", disable=not progress)
    for exp in bar:
        bar.set_postfix_str(exp.id)
        names = {p.name for p in exp.parameters}
        exp_over = {k: v for k, v in (overrides or {}).items() if k in names}
        try:
            results[exp.id] = run_experiment(exp.id, exp_over, out, animate=animate, resume=resume)
        except KeyboardInterrupt:
            raise
        except Exception:
            failures[exp.id] = traceback.format_exc(limit=6)
    if studies is None:
        studies = not only and not overrides
    tables = _run_studies(out, progress, failures) if studies else {}
    claim_rows = judge_claims({k: r.metrics for k, r in results.items()} | tables)
    atomic_write_json(out / "claims.json", claim_rows)
    atomic_write_json(out / "failures.json", failures)
    index = atomic_write_text(out / "index.html", _page(results, failures, claim_rows, out, tables))
    return ReportResult(index, results, failures, claim_rows, tables)
