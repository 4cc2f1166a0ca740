"""The full reproduction report: every experiment run, every claim judged, one HTML page."""

from __future__ import annotations

import contextlib
import html
import importlib
import logging
import os
import sys
import traceback
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm.auto import tqdm

from . import __version__
from .atomic_io import atomic_write_json, atomic_write_text
from .experiments.registry import (ClaimResult, Experiment, UnknownExperimentError, claims,
                                   experiments, get_experiment)
from .experiments.runner import (RunResult, is_up_to_date, load_result, remove_stale_staging,
                                 run_experiment)
from .schemes.catalog import SCHEMES
from .schemes.picture import write_scheme_pictures
from .sweeps.studies import get_study, studies

_log = logging.getLogger(__name__)

__all__ = ["CHAPTERS", "DOCUMENTS", "PARALLEL_MIN_COST", "ReportResult", "build_report",
           "judge_claims"]


@dataclass(frozen=True)
class ReportResult:
    index: Path
    results: dict
    failures: dict
    claims: list
    studies: dict


def _run_studies(out: Path, progress: bool, failures: dict, workers: int | None = None) -> dict:
    from .sweeps.engine import run_sweep  # pandas and Dask, only when studies run

    tables = {}
    for study in studies():
        try:
            tables[study.id] = run_sweep(study.id, out=out / "studies" / study.id, workers=workers,
                                         progress=progress)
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
             f"<a href='studies/{e(study_id)}/summary.csv'>summary.csv</a>.</p><div class='grid'>"]
    for png in sorted((folder / "plots").glob("*.png")):
        rel = os.path.relpath(png, out)
        parts.append(f"<figure><a href='{e(rel)}'><img src='{e(rel)}' alt='{e(png.stem)}' "
                     f"loading='lazy'></a><figcaption>{e(png.stem)}</figcaption></figure>")
    parts.append("</div>")
    return "\n".join(parts)


def judge_claims(metrics_by_id: dict, failed=()) -> list[dict]:
    """Evaluate every registered claim whose experiments (or studies) all have results.

    ``metrics_by_id`` maps an experiment id to its metrics and a study id to its table;
    ``failed`` names the experiments (or studies) that were run and failed.  A claim missing
    a result says ``not run: ...`` or, if one of them failed, ``failed: ...`` (``holds`` None).
    """
    studies()  # the studies' claims are registered with the studies
    failed = set(failed)
    rows = []
    for claim in claims():
        row = {"id": claim.id, "source": claim.source, "claim": claim.text,
               "paper": claim.paper_value, "experiments": list(claim.experiments)}
        missing = [e for e in claim.experiments if e not in metrics_by_id]
        broken = [e for e in missing if e in failed]
        if broken:
            row |= {"measured": f"failed: {', '.join(broken)}", "holds": None}
        elif missing:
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


#: The source documents, by the number that starts an experiment's ``source``.
DOCUMENTS = {
    "001": "Puma 560 course report (trajectories, joint-space and workspace control, UV scanning)",
    "002": "NASA report: model-reference adaptive control of a Stewart platform (SPBM)",
    "003": "Gorez & Galardini: decentralized discrete-time disturbance observers",
}

#: Chapters of the report, by experiment-id prefix (the first prefix that matches wins).
CHAPTERS = (
    ("ch1-", "Ch. 1: trajectories in the joint space and the workspace"),
    ("ch2-", "Ch. 2: PD + gravity compensation"),
    ("ch3-", "Ch. 3: inverse dynamics"),
    ("ch4-", "Ch. 4: robust sliding-mode control"),
    ("ch5-", "Ch. 5: workspace control"),
    ("ch6-", "Ch. 6: UV-lamp scanning"),
    ("dob-rect-", "Figs. 7-9: the Puma rectangle"),
    ("dob-", "Figs. 1-6: the one-joint servomechanism"),
    ("spbm-", "§5: the Stewart platform study cases"),
)

_CSS = """body{font-family:sans-serif;max-width:1400px;margin:auto;padding:1em;line-height:1.35}
table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #bbb;padding:3px 8px;
vertical-align:top}th{background:#f4f4f4;text-align:left}
.yes{background:#d8f5d0}.no{background:#f9d0d0}.na{background:#eee}
code{background:#f3f3f3}.summary{font-size:1.05em}
nav.toc{display:flex;flex-wrap:wrap;gap:0.5em 2em;border:1px solid #ddd;padding:0.5em 1em;
background:#fafafa}nav.toc .doc{flex:1 1 300px}nav.toc h3{margin:0.4em 0 0.2em;font-size:1em}
nav.toc ul{margin:0 0 0.3em;padding-left:1.2em}
.badge{font-size:0.8em;padding:0 4px;border-radius:3px;margin-left:4px}
.tables{display:flex;flex-wrap:wrap;gap:1.5em;align-items:flex-start}
.grid{display:grid;grid-template-columns:repeat(auto-fill,minmax(420px,1fr));gap:12px;margin:0.5em 0}
.grid figure{margin:0;border:1px solid #ddd;padding:6px;background:#fff}
.grid img{width:100%;height:300px;object-fit:contain;display:block}
.grid figcaption{font-size:0.85em;color:#333}
.grid figure.scheme{background:#f7fbff;grid-column:span 2}.grid figure.scheme img{height:360px}
.animation iframe{width:100%;height:480px;border:1px solid #ccc}
details.notrun{margin:0.5em 0}section.experiment{border-top:2px solid #ccc;margin-top:1.5em}
.claims-of{margin:0.3em 0;padding-left:1.2em}"""

_VERDICT = {True: ("yes", "holds"), False: ("no", "does not hold"), None: ("na", "n/a")}


def _chapter_of(exp_id: str) -> str:
    return next((title for prefix, title in CHAPTERS if exp_id.startswith(prefix)), "other")


def _document_of(source: str) -> str:
    return source.split()[0] if source else "?"


def _anchor(target: str) -> str:
    return f"<a href='#{html.escape(target)}'>{html.escape(target)}</a>"


def _claim_anchor(claim_id: str) -> str:
    return f"claim-{claim_id}"


def _toc(results: dict, failures: dict, claim_rows: list, tables: dict) -> str:
    """Links to every experiment of this report, by document and chapter."""
    e = html.escape
    ids = list(results) + [i for i in failures if i in {x.id for x in experiments()}]
    by_doc: dict[str, dict[str, list[str]]] = {}
    for exp in experiments():  # registration order = report order
        if exp.id in ids:
            by_doc.setdefault(_document_of(exp.source), {}).setdefault(
                _chapter_of(exp.id), []).append(exp.id)
    judged = {}
    for row in claim_rows:
        for x in row["experiments"]:
            if row["holds"] is not None:
                judged.setdefault(x, []).append(row["holds"])
    parts = ["<nav class='toc' aria-label='contents'><div class='doc'><h3>Contents</h3><ul>"
             "<li><a href='#claims'>Claims</a></li>"
             + ("<li><a href='#failures'>Failed runs</a></li>" if failures else "")
             + "<li><a href='#experiments'>Experiments</a></li>"
             + ("<li><a href='#studies'>Robustness studies</a>: "
                + ", ".join(_anchor(sid) for sid in tables) + "</li>" if tables else "")
             + "</ul></div>"]
    for doc in sorted(by_doc):
        parts.append(f"<div class='doc'><h3>{e(doc)}: {e(DOCUMENTS.get(doc, ''))}</h3>")
        for chapter, exp_ids in by_doc[doc].items():
            parts.append(f"<b>{e(chapter)}</b><ul>")
            for x in exp_ids:
                verdicts = judged.get(x, [])
                note = ("<span class='badge no'>failed</span>" if x in failures else
                        f"<span class='badge {'yes' if all(verdicts) else 'no'}'>"
                        f"{sum(verdicts)}/{len(verdicts)} claims hold</span>" if verdicts else "")
                parts.append(f"<li>{_anchor(x)}{note}</li>")
            parts.append("</ul>")
        parts.append("</div>")
    parts.append("</nav>")
    return "\n".join(parts)


def _claims_section(claim_rows: list) -> str:
    e = html.escape
    shown = [r for r in claim_rows if not r["measured"].startswith("not run:")]
    hidden = [r for r in claim_rows if r["measured"].startswith("not run:")]
    held = sum(r["holds"] is True for r in shown)
    failed = sum(r["holds"] is False for r in shown)
    parts = [f"<h2 id='claims'>Claims</h2><p class='summary'>{len(shown)} of the "
             f"{len(claim_rows)} registered claims judged here: <b>{held} hold</b>, "
             f"<b>{failed} do not</b>, {len(shown) - held - failed} could not be judged."
             + (f" {len(hidden)} claims need experiments this report did not run (list below)."
                if hidden else "") + "</p>"]
    if shown:
        parts.append("<table><tr><th>source</th><th>claim</th><th>paper</th><th>measured</th>"
                     "<th>holds</th><th>experiments</th></tr>")
        for row in shown:
            cls, word = _VERDICT[row["holds"]]
            links = ", ".join(_anchor(x) for x in row["experiments"])
            parts.append(f"<tr id='{e(_claim_anchor(row['id']))}'><td>{e(row['source'])}</td>"
                         f"<td>{e(row['claim'])}</td><td>{e(row['paper'])}</td>"
                         f"<td>{e(row['measured'])}</td><td class='{cls}'>{word}</td>"
                         f"<td>{links}</td></tr>")
        parts.append("</table>")
    if hidden:
        parts.append(f"<details class='notrun'><summary>{len(hidden)} claims not judged "
                     f"(experiments not run)</summary><ul>"
                     + "".join(f"<li>{e(r['source'])}: {e(r['claim'])} — needs "
                               f"{', '.join(f'<code>{e(x)}</code>' for x in r['experiments'])}</li>"
                               for r in hidden) + "</ul></details>")
    return "\n".join(parts)


def _value_table(head: str, rows, units) -> str:
    e = html.escape
    body = "".join(f"<tr><td title='{e(desc)}'>{e(k)}</td><td>{_fmt(v)}</td><td>{e(units.get(k, ''))}"
                   f"</td></tr>" for k, v, desc in rows)
    return f"<table><tr><th>{e(head)}</th><th>value</th><th>unit</th></tr>{body}</table>"


def _experiment_section(exp_id: str, res: RunResult, out: Path, claim_rows: list,
                        scheme_files: dict) -> str:
    e = html.escape
    exp = get_experiment(exp_id)
    rel = Path(os.path.relpath(res.out_dir, out)).as_posix()
    parts = [f"<section class='experiment' id='{e(exp_id)}'><h3>{e(exp_id)}: {e(exp.title)}</h3>"
             f"<p>{e(exp.source)}. {e(exp.description)}</p>"]
    mine = [r for r in claim_rows if exp_id in r["experiments"]]
    if mine:
        parts.append("<p><b>Claims that rest on this experiment</b></p><ul class='claims-of'>")
        for r in mine:
            cls, word = _VERDICT[r["holds"]]
            target = (f"<a href='#{e(_claim_anchor(r['id']))}'>{e(r['claim'])}</a>"
                      if not r["measured"].startswith("not run:") else e(r["claim"]))
            parts.append(f"<li>{target}: <span class='badge {cls}'>{word}</span> "
                         f"{e(r['measured'])}</li>")
        parts.append("</ul>")
    params = {p.name: p for p in exp.parameters}
    units = {p.name: p.unit for p in exp.parameters}
    parts.append("<div class='tables'>" + _value_table(
        "parameter", [(k, v, params[k].description if k in params else "")
                      for k, v in res.params.items()], units)
        + _value_table("metric", [(k, v, "") for k, v in res.metrics.items()], exp.metric_units)
        + "</div>")
    parts.append("<div class='grid'>")
    for name in exp.schemes:
        if name in scheme_files:
            entry = SCHEMES.get(name)
            src = Path(os.path.relpath(scheme_files[name], out)).as_posix()
            parts.append(f"<figure class='scheme'><a href='{e(src)}'><img src='{e(src)}' "
                         f"alt='block scheme {e(name)}: {e(entry.title)}' loading='lazy'></a>"
                         f"<figcaption>Block scheme <code>{e(name)}</code> ({e(entry.document)} "
                         f"{e(entry.figure)}): {e(entry.title)}</figcaption></figure>")
    for fig in res.figures:
        src = f"{rel}/{fig['file']}"
        caption = fig.get("caption") or Path(fig["file"]).stem
        parts.append(f"<figure><a href='{e(src)}'><img src='{e(src)}' alt='{e(caption)}' "
                     f"loading='lazy'></a><figcaption>{e(caption)}</figcaption></figure>")
    parts.append("</div>")
    if (Path(res.out_dir) / "animation.html").exists():
        src = f"{rel}/animation.html"
        parts.append(f"<div class='animation'><iframe src='{e(src)}' loading='lazy' "
                     f"title='Meshcat animation of {e(exp_id)}'></iframe><p>Meshcat animation "
                     f"(drag to orbit; <a href='{e(src)}'>open on its own page</a>).</p></div>")
    parts.append("</section>")
    return "\n".join(parts)


def _page(results: dict, failures: dict, claim_rows: list, out: Path, tables: dict,
          scheme_files: dict | None = None) -> str:
    e = html.escape
    parts = [f"""<!doctype html><html lang="en"><head><meta charset="utf-8">
<title>drake_robctl reproduction report</title><style>{_CSS}</style></head><body>
<h1>drake_robctl reproduction report</h1><p>drake_robctl {e(__version__)}. Every experiment below was
run by <code>robctl report</code>; the claims table judges the source documents' claims from the
measured metrics. {len(results)} experiments ran{f", {len(failures)} runs failed" if failures else ""}.</p>"""]
    parts.append(_toc(results, failures, claim_rows, tables))
    parts.append(_claims_section(claim_rows))
    if failures:
        parts.append("<h2 id='failures'>Failed runs</h2><ul>")
        known = {x.id for x in experiments()} | {s.id for s in studies()}
        for exp_id, err in failures.items():
            target = exp_id.removeprefix("study ")  # the anchor a claim row links to
            anchor = f" id='{e(target)}'" if target in known else ""
            parts.append(f"<li{anchor}><b>{e(exp_id)}</b>: <pre>{e(err)}</pre></li>")
        parts.append("</ul>")
    parts.append("<h2 id='experiments'>Experiments</h2>")
    for exp_id, res in results.items():
        parts.append(_experiment_section(exp_id, res, out, claim_rows, scheme_files or {}))
    if tables:
        parts.append("<h2 id='studies'>Robustness studies</h2>")
        parts.extend(_study_section(sid, df, out) for sid, df in tables.items())
    parts.append("</body></html>")
    return "\n".join(parts)


def _scheme_pictures(results: dict, out: Path, resume: bool, failures: dict) -> dict:
    """Render the block schemes of the experiments that ran to ``out/schemes/<name>.svg``."""
    names = [n for exp_id in results for n in get_experiment(exp_id).schemes]
    if not names:
        return {}
    try:
        return write_scheme_pictures(out / "schemes", names, overwrite=not resume)
    except KeyboardInterrupt:
        raise
    except Exception:
        failures["block-scheme pictures"] = traceback.format_exc(limit=6)
        return {}


@contextlib.contextmanager
def _warnings_as_lines(experiment_id: str, write: Callable[[str], None] | None = None):
    """Inside the block, a warning is one line ``<experiment>: <Category>: <message>`` written
    above the progress bar (``tqdm.write``), not Python's two-line form glued to the bar.

    ``write`` receives each line instead (a worker of a parallel report collects them, and
    the report writes them above its bar when the experiment comes back).
    """
    def show(message, category, filename, lineno, file=None, line=None):
        text = f"{experiment_id}: {category.__name__}: {message}"
        if write is None:
            tqdm.write(text, file=sys.stderr)
        else:
            write(text)

    with warnings.catch_warnings():
        warnings.showwarning = show
        yield


def _overrides_of(exp: Experiment, overrides: Mapping[str, Any] | None) -> dict:
    """The report's overrides that ``exp`` has a parameter for."""
    names = {p.name for p in exp.parameters}
    return {k: v for k, v in (overrides or {}).items() if k in names}


def _run_here(exp: Experiment, overrides: dict, out: Path, animate: bool, resume: bool,
              write: Callable[[str], None] | None = None) -> tuple[RunResult | None, str]:
    """Run one experiment in this process: its result, or None and the traceback text."""
    try:
        with _warnings_as_lines(exp.id, write):
            return run_experiment(exp.id, overrides, out, animate=animate, resume=resume), ""
    except Exception:  # Ctrl-C and SIGTERM are no Exception: they stop the report
        return None, traceback.format_exc(limit=6)


def _run_in_worker(experiment_id: str, overrides: Mapping[str, Any], out: str, animate: bool,
                  resume: bool, imports: Sequence[str] = ()) -> dict:
    """Run one experiment of a parallel report in this process (the Dask task).

    Imports ``imports`` (modules that register experiments the catalog does not), then runs
    :func:`~drake_robctl.experiments.runner.run_experiment` into ``out`` as a serial report
    does; any error, that of an import included, is caught and returned as its traceback text.

    Returns
    -------
    dict
        ``result`` (the :class:`~drake_robctl.experiments.runner.RunResult`, or None),
        ``error`` (the traceback, or ``""``), ``warnings`` (the one-line warnings of the
        run, ``<experiment>: <Category>: <message>``) and ``unknown`` (True if this process
        does not know the experiment: it was registered in the client only).
    """
    os.environ.setdefault("MPLBACKEND", "Agg")
    lines: list[str] = []
    outcome = {"result": None, "error": "", "warnings": lines, "unknown": False}
    try:
        for name in imports:
            importlib.import_module(name)
        exp = get_experiment(experiment_id)
    except UnknownExperimentError:
        return outcome | {"unknown": True}
    except Exception:
        return outcome | {"error": traceback.format_exc(limit=6)}
    outcome["result"], outcome["error"] = _run_here(exp, dict(overrides), Path(out), animate,
                                                    resume, lines.append)
    return outcome


def _schedule(todo: list[Experiment]) -> tuple[list[Experiment], dict[str, set[str]]]:
    """The experiments in the order to start them, costliest first (ties: report order), and
    for each the ones it must wait for: those of ``todo`` before it whose runs it reads."""
    position = {exp.id: i for i, exp in enumerate(todo)}
    waits = {exp.id: {x for x in exp.reads_runs if position.get(x, len(todo)) < position[exp.id]}
             for exp in todo}
    return sorted(todo, key=lambda exp: (-exp.cost, position[exp.id])), waits


def _run_parallel(todo: list[Experiment], overrides: Mapping[str, Any] | None, out: Path,
                  animate: bool, resume: bool, workers: int, imports: Sequence[str], bar,
                  done: dict[str, RunResult], failures: dict[str, str]) -> list[Experiment]:
    """Run ``todo`` on a local Dask cluster of ``workers`` processes, ``workers`` at a time.

    The client submits an experiment whenever a worker is free, the costliest first among
    those whose read runs are done; each one comes back as it finishes, into ``done`` or
    ``failures``.  Returns the experiments that the workers do not know (registered in this
    process only, not by the catalog or ``imports``), for the caller to run here.  On any
    exception here (Ctrl-C, SIGTERM) the runs in flight are cancelled, the cluster and its
    processes are closed, and the staging folders of the killed runs are removed; the finished
    runs stay in ``out``.
    """
    from distributed import as_completed

    from .sweeps.cluster import dask_client, task_outcome

    queue, waits = _schedule(todo)
    by_future: dict = {}
    started: list[str] = []
    unknown: list[Experiment] = []
    try:
        with dask_client(workers, None, len(todo)) as client:
            finished = as_completed(loop=client.loop)

            def submit() -> None:
                while len(by_future) < workers:
                    exp = next((e for e in queue if not waits[e.id]), None)
                    if exp is None:
                        return
                    queue.remove(exp)
                    future = client.submit(_run_in_worker, exp.id, _overrides_of(exp, overrides),
                                           str(out), animate, resume, tuple(imports),
                                           key=f"robctl-report-{exp.id}", pure=False, retries=0)
                    by_future[future] = exp.id
                    started.append(exp.id)
                    finished.add(future)
                    _log.debug("submitted %s", exp.id)

            try:
                submit()
                for future in finished:
                    exp_id = by_future.pop(future)
                    outcome, why = task_outcome(future)
                    future.release()
                    _log.debug("came back: %s", exp_id)
                    if outcome is not None and outcome["unknown"]:
                        unknown.append(get_experiment(exp_id))  # counted when it has run
                    else:
                        if outcome is None:
                            failures[exp_id] = f"{why} (the worker running {exp_id} was lost)"
                        else:
                            for line in outcome["warnings"]:
                                tqdm.write(line, file=sys.stderr)
                            if outcome["result"] is not None:
                                done[exp_id] = outcome["result"]
                            else:
                                failures[exp_id] = outcome["error"]
                        bar.set_postfix_str(f"{'failed' if exp_id in failures else 'finished'} "
                                            f"{exp_id}", refresh=False)
                        bar.update(1)
                    for w in waits.values():
                        w.discard(exp_id)
                    submit()
            except BaseException:
                client.cancel(list(by_future), force=True)
                raise
    finally:
        # a run killed with its worker could not remove its staging folder; its process is
        # gone now, so remove_stale_staging takes it (a finished run's folder is in place)
        for exp_id in started:
            remove_stale_staging(exp_id, out)
    return sorted(unknown, key=todo.index)


#: Expected seconds of work (the sum of the cost hints of the experiments to run) from which
#: a report run with the default number of workers starts them: below it, starting the
#: cluster (~5 s, and each worker's first run pays its imports again) costs more than it saves.
PARALLEL_MIN_COST = 20.0


def _run_experiments(chosen: list[Experiment], overrides: Mapping[str, Any] | None, out: Path,
                     animate: bool, resume: bool, workers: int | None, imports: Sequence[str],
                     progress: bool) -> tuple[dict[str, RunResult], dict[str, str]]:
    """Run ``chosen``; their results and failures, each in the order of ``chosen``."""
    from .sweeps.cluster import default_workers

    done: dict[str, RunResult] = {}
    failures: dict[str, str] = {}
    todo = chosen
    if workers != 1:  # the finished runs are read here: no cluster to find that all are done
        todo = []
        for exp in chosen:
            try:
                params = exp.resolve(_overrides_of(exp, overrides))
                if resume and is_up_to_date(exp.id, params, out):
                    done[exp.id] = load_result(exp.id, out)
                    continue
            except Exception:
                failures[exp.id] = traceback.format_exc(limit=6)
                continue
            todo.append(exp)
        if workers is None:
            worth_it = sum(exp.cost for exp in todo) >= PARALLEL_MIN_COST
            workers = default_workers() if worth_it else 1
        workers = min(workers, len(todo))
    bar = tqdm(total=len(chosen), initial=len(chosen) - len(todo), unit="exp",
               desc="report" if workers <= 1 else f"report ({workers} workers)",
               disable=not progress)
    try:
        if workers > 1:
            # an experiment registered in this process only (not by the catalog or imports)
            # is unknown to the workers: it runs here afterwards
            todo = _run_parallel(todo, overrides, out, animate, resume, workers, imports, bar,
                                 done, failures)
        for exp in todo:
            bar.set_postfix_str(exp.id)
            result, error = _run_here(exp, _overrides_of(exp, overrides), out, animate, resume)
            if result is not None:
                done[exp.id] = result
            else:
                failures[exp.id] = error
            bar.update(1)
    finally:
        bar.close()
    order = [exp.id for exp in chosen]
    return ({i: done[i] for i in order if i in done},
            {i: failures[i] for i in order if i in failures})


def build_report(out: str | Path = "report", *, only: list[str] | None = None,
                 overrides: dict | None = None, resume: bool = True, animate: bool = True,
                 progress: bool = True, studies: bool | None = None, workers: int | None = None,
                 imports: Sequence[str] = ()) -> ReportResult:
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
        Write animations; show a progress bar (over the experiments, as they finish).
    studies : bool, optional
        Run the registered robustness studies (:mod:`drake_robctl.sweeps`, resumable) and show
        their plots; default: only for a full report (no ``only``, no ``overrides``).
    workers : int, optional
        Experiments run at once (``--workers``), each in a worker process of a local Dask
        cluster (:mod:`drake_robctl.sweeps.cluster`); the studies' sweeps use as many.  The
        costliest experiments (by their ``cost`` hint, see
        :class:`~drake_robctl.experiments.registry.Experiment`) start first; one that reads
        other experiments' runs (``reads_runs``) starts after them.  With 1, or when only one
        experiment is left to run, they run one after another in this process.  Default: the
        number of cores, unless the experiments left to run are expected to take less than
        :data:`PARALLEL_MIN_COST` seconds in all (a quick ``only``), which run here.  The
        outputs, the page and ``claims.json`` are the same for any number of workers.
    imports : sequence of str
        Modules to import, here and in the workers, before running (they register experiments
        that the catalog does not).

    Returns
    -------
    ReportResult
        The page, the results and failures (each in report order), the judged claims and the
        studies' tables.

    Raises
    ------
    UnknownExperimentError
        For an id of ``only`` that is not registered.
    ValueError
        For a ``workers`` that is not an integer >= 1, or a module of ``imports`` that does
        not import.
    KeyboardInterrupt
        After stopping the runs in flight (their workers are terminated, their staging folders
        removed); the finished experiments are kept in ``out`` for a resume.

    Notes
    -----
    The page has a table of contents by document and chapter, the judged claims (each linked
    to its experiments; claims whose experiments did not run are counted and listed apart),
    and for each experiment its claims, parameters and metrics with units, the pictures of its
    block schemes (``out/schemes/<name>.svg``) beside its figures, and its Meshcat animation.
    A failed experiment is listed with its traceback (also in ``failures.json``) and does not
    stop the others.  The workers are new processes: in a script, call this under
    ``if __name__ == "__main__":``, as any multiprocessing code; an experiment registered in
    this process only (not by the catalog or a module of ``imports``) runs here, after the
    others.
    """
    from .sweeps.cluster import check_workers, import_modules

    workers = check_workers(workers)
    import_modules(imports)
    out = Path(out)
    chosen = [get_experiment(i) for i in only] if only else experiments()
    results, failures = _run_experiments(chosen, overrides, out, animate, resume, workers,
                                         imports, progress)
    if studies is None:
        studies = not only and not overrides
    tables = _run_studies(out, progress, failures, workers) if studies else {}
    claim_rows = judge_claims({k: r.metrics for k, r in results.items()} | tables,
                              failed={k.removeprefix("study ") for k in failures})
    scheme_files = _scheme_pictures(results, out, resume, failures)
    atomic_write_json(out / "claims.json", claim_rows)
    atomic_write_json(out / "failures.json", failures)
    index = atomic_write_text(out / "index.html", _page(results, failures, claim_rows, out, tables,
                                                        scheme_files))
    return ReportResult(index, results, failures, claim_rows, tables)
