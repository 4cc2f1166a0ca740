"""``robctl``: the command line of drake_robctl.

::

    robctl list                              registered experiments
    robctl show ID                           parameters (defaults, units), metrics, claims
    robctl run ID [--set k=v ...] [--out D]  run one experiment into D/ID
    robctl report [--out D] [--only ID ...] [--workers N]
                                             run everything (N at once), write D/index.html
    robctl diagrams [--out D]                render every block scheme to D/*.svg, *.png
    robctl sweep ID [--grid k=v1,v2] [--sample k=dist --samples N] [--scheduler ADDR]
                                             parameter sweep / Monte-Carlo study on Dask

A user's mistake (an unknown id or parameter, a bad value, an ``--out`` that cannot be
written) and a failure of the environment (an unreachable Dask scheduler, a full disk) end in
one line on stderr, ``robctl: error: ...``, never a traceback (``robctl --debug ...`` shows
it).  Exit codes: 0 success, 1 a run or the environment failed, 2 bad input, 130 interrupted
(Ctrl-C), 143 terminated (SIGTERM); an interrupted or terminated run leaves no partial folder.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import traceback

from .atomic_io import OutputPathError, check_output_dir
from .validation import parse_assignments

__all__ = ["Terminated", "main"]


class Terminated(SystemExit):
    """Raised in the main thread on SIGTERM, so that ``finally`` and clean-up code run (an
    unhandled SIGTERM kills Python at once and leaves the staging folder of a run behind)."""


def _on_sigterm(signum, frame):
    raise Terminated(128 + signum)


class _Parser(argparse.ArgumentParser):
    """argparse's own errors (a missing argument, an unknown option or choice, a value its
    ``type`` rejects) as one line ``robctl: error: ...`` with exit code 2, like every other
    input error, instead of the usage text and a second line; the subcommands' parsers, made
    by ``add_subparsers``, are of this class too."""

    def error(self, message: str):
        self.exit(2, f"robctl: error: {message} (see {self.prog} --help)\n")


def _parse_sets(items: list[str] | None) -> dict[str, str]:
    return parse_assignments(items, "--set")


def _cmd_list(args) -> int:
    from .experiments.registry import experiments

    exps = experiments()
    width = max((len(e.id) for e in exps), default=0)
    swidth = max((len(e.source) for e in exps), default=0)
    for e in exps:
        print(f"{e.id:<{width}}  {e.source:<{swidth}}  {e.title}")
    return 0


def _cmd_show(args) -> int:
    from .experiments.registry import claims, get_experiment

    e = get_experiment(args.id)
    print(f"{e.id}: {e.title}\nsource: {e.source}\n\n{e.description}\n\nparameters:")
    for p in e.parameters:
        rng = ""
        if p.low is not None or p.high is not None:
            rng = f" [{p.low if p.low is not None else '-inf'}, {p.high if p.high is not None else 'inf'}]"
        if p.choices:
            rng = f" one of {{{', '.join(p.choices)}}}"
        unit = f" {p.unit}" if p.unit else ""
        print(f"  {p.name} = {p.default!r}{unit}{rng}  {p.description}")
    if e.metrics:
        print("\nmetrics: " + ", ".join(e.metrics))
    related = [c for c in claims() if e.id in c.experiments]
    if related:
        print("\nclaims:")
        for c in related:
            print(f"  [{c.source}] {c.text} (paper: {c.paper_value})")
    return 0


def _cmd_run(args) -> int:
    from .experiments.registry import get_experiment
    from .experiments.runner import run_experiment
    from .simulation import simulation_progress

    overrides = _parse_sets(args.set)
    get_experiment(args.id).resolve(overrides)  # bad ids and values before touching --out
    check_output_dir(args.out)
    with simulation_progress(enabled=not args.no_progress):
        res = run_experiment(args.id, overrides, args.out, animate=not args.no_animation)
    print(json.dumps(res.metrics, indent=2))
    print(f"wrote {res.out_dir} ({res.elapsed:.1f} s)", file=sys.stderr)
    return 0


def _cmd_report(args) -> int:
    from .sweeps.cluster import check_workers, import_modules

    workers = check_workers(args.workers, "--workers")
    import_modules(args.imports)  # bad input before --out is made
    check_output_dir(args.out)
    from .report import build_report

    rep = build_report(args.out, only=args.only, overrides=_parse_sets(args.set),
                       resume=not args.force, animate=not args.no_animation,
                       studies=False if args.no_studies else None, workers=workers,
                       imports=args.imports)
    held = sum(1 for c in rep.claims if c["holds"])
    judged = sum(1 for c in rep.claims if not c["measured"].startswith("not run:"))
    print(f"wrote {rep.index}: {len(rep.results)} experiments, {len(rep.failures)} failed; "
          f"claims: {held} hold of {judged} judged ({len(rep.claims) - judged} need experiments "
          f"not run)")
    return 1 if rep.failures else 0


def _cmd_diagrams(args) -> int:
    check_output_dir(args.out)
    from .schemes.render import render_schemes

    paths = render_schemes(args.out, only=args.only)
    print(f"wrote {len(paths)} diagrams to {args.out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="robctl", description="drake_robctl: classic robot-control "
                     "schemes as Drake diagrams")
    parser.add_argument("--debug", action="store_true",
                        help="show the traceback of an error (after the one-line message)")
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="list registered experiments").set_defaults(func=_cmd_list)
    p = sub.add_parser("show", help="show an experiment's parameters, metrics and claims")
    p.add_argument("id")
    p.set_defaults(func=_cmd_show)
    p = sub.add_parser("run", help="run one experiment")
    p.add_argument("id")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a parameter")
    p.add_argument("--out", default="results", help="parent output folder (default: results)")
    p.add_argument("--no-animation", action="store_true", help="skip the Meshcat HTML animation")
    p.add_argument("--no-progress", action="store_true",
                   help="no progress bar (shown in simulated time once a simulation has taken "
                        "more than ROBCTL_PROGRESS_AFTER s of wall time, default 3)")
    p.set_defaults(func=_cmd_run)
    p = sub.add_parser("report", help="run every experiment and write the HTML report")
    p.add_argument("--out", default="report")
    p.add_argument("--only", nargs="+", metavar="ID", help="run only these experiments")
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a parameter in every experiment that has it")
    p.add_argument("--force", action="store_true", help="re-run experiments already in --out")
    p.add_argument("--no-animation", action="store_true")
    p.add_argument("--no-studies", action="store_true",
                   help="skip the robustness studies (run by default in a full report)")
    p.add_argument("--workers", default=None, metavar="N",
                   help="experiments run at once, each in a worker process of a local Dask "
                        "cluster, the longest first (default: the number of cores, but one "
                        "after another in this process for a few quick ones, as with 1)")
    p.add_argument("--import", dest="imports", action="append", default=[], metavar="MODULE",
                   help="module to import (here and in the workers) that registers experiments")
    p.set_defaults(func=_cmd_report)
    p = sub.add_parser("diagrams", help="render every block scheme as SVG and PNG with an index")
    p.add_argument("--out", default="diagrams")
    p.add_argument("--only", nargs="+", metavar="NAME")
    p.set_defaults(func=_cmd_diagrams)
    from .sweeps.cli import add_sweep_command

    add_sweep_command(sub)
    return parser


def _os_error_message(err: OSError) -> str:
    """``what: where`` of an OS error, without its class name or errno."""
    if isinstance(err, OutputPathError) or not err.strerror:
        return str(err)
    where = " -> ".join(f"{str(f)!r}" for f in (err.filename, err.filename2) if f is not None)
    return f"{err.strerror}: {where}" if where else err.strerror


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("MPLBACKEND", "Agg")
    parser = build_parser()
    args = parser.parse_args(argv)
    previous = None
    try:
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    except ValueError:  # not the main thread (main() called from a thread): keep the default
        pass
    status, message, error = 0, None, None
    try:
        status = int(args.func(args) or 0)
    except (KeyError, ValueError) as err:
        error = err
        msg = err.args[0] if isinstance(err, KeyError) and err.args else err
        status, message = 2, f"error: {msg}"
    except OutputPathError as err:
        error = err
        status, message = 2, f"error: {err}"
    except OSError as err:  # the environment: a full disk, an unreachable scheduler, ...
        error = err
        status, message = 1, f"error: {_os_error_message(err)}"
    except RuntimeError as err:  # a diverged run (e.g. gains past the stability limit) is no bug
        from .simulation import SimulationDivergedError

        if not isinstance(err, SimulationDivergedError):
            raise
        error = err
        status, message = 1, f"error: {err}"
    except KeyboardInterrupt as err:
        error = err
        status, message = 130, "interrupted (finished runs are kept in the store)"
    except Terminated as err:
        error = err
        status, message = int(err.code), "terminated by SIGTERM (finished runs are kept in the store)"
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    if message is not None:
        if args.debug:
            traceback.print_exception(error)
        print(f"robctl: {message}", file=sys.stderr)
    return status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
