"""``robctl sweep``: parameter sweeps and Monte-Carlo studies from the command line.

::

    robctl sweep ID [--grid K=V1,V2,...] [--sample K=DIST] [--samples N] [--seed S]
                    [--set K=V] [--out DIR] [--workers N | --scheduler tcp://HOST:PORT]
                    [--scheduler-timeout S]
                    [--import MODULE] [--retry-failed] [--metrics M1,M2] [--group COL]
                    [--no-plots] [--no-progress]
    robctl sweep --list                      registered studies

:func:`add_sweep_command` adds the subcommand to ``robctl``'s parser;
``python -m drake_robctl.sweeps.cli ID ...`` runs it on its own.
"""

from __future__ import annotations

import argparse
import os

from ..validation import check_positive, check_whole
from .cluster import check_workers

__all__ = ["add_sweep_command", "add_sweep_arguments"]


def _typed(option: str, check):
    """An argparse ``type`` for ``option`` from ``check(option, text)``: its ``ValueError``
    (the range and the value) becomes argparse's error for the option, which names it."""
    def parse(text: str):
        try:
            return check(option, text)
        except ValueError as err:
            raise argparse.ArgumentTypeError(str(err).removeprefix(f"{option} ")) from None
    parse.__name__ = option
    return parse


def _count(option: str):
    """The argparse ``type`` of a whole-number option >= 0."""
    return _typed(option, lambda name, text: check_whole(name, text, 0))


def _workers(name: str, text: str) -> int:
    return check_workers(text, name)


def add_sweep_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the options of ``robctl sweep`` to ``parser`` and set its ``func``."""
    parser.add_argument("id", nargs="?", help="experiment id (robctl list) or study id (--list)")
    parser.add_argument("--grid", action="append", metavar="KEY=V1,V2,...",
                        help="grid values of a parameter (also linspace:a:b:n, geomspace:a:b:n); "
                             "several --grid give the product")
    parser.add_argument("--sample", action="append", metavar="KEY=DIST",
                        help="random parameter: uniform:a:b, loguniform:a:b, normal:mean:std, "
                             "truncnormal:mean:std:low:high")
    parser.add_argument("--samples", type=_count("--samples"), default=None, metavar="N",
                        help="number of random samples (each combined with every grid point)")
    parser.add_argument("--seed", type=_count("--seed"), default=None,
                        help="seed of the samples (default 0)")
    parser.add_argument("--set", action="append", metavar="KEY=VALUE",
                        help="fixed parameter value of every run")
    parser.add_argument("--out", default=None, help="output folder (default: sweeps/ID)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=_typed("--workers", _workers), default=None, metavar="N",
                       help="worker processes of the local Dask cluster (default: cores)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="use an existing Dask scheduler, e.g. tcp://10.0.0.5:8786")
    parser.add_argument("--scheduler-timeout", type=_typed("--scheduler-timeout", check_positive),
                        default=None, metavar="S",
                        help="seconds to wait for --scheduler before giving up (default 10)")
    parser.add_argument("--import", dest="imports", action="append", default=[],
                        metavar="MODULE", help="module to import (here and in the workers) "
                                               "that registers experiments or studies")
    parser.add_argument("--retry-failed", action="store_true",
                        help="run the failed runs of the store again")
    parser.add_argument("--metrics", default=None, metavar="M1,M2",
                        help="metrics to summarise and plot (default: all numeric, capped)")
    parser.add_argument("--group", default=None, metavar="COLUMN",
                        help="column the plots group by (default: arm for a study)")
    parser.add_argument("--no-plots", action="store_true", help="write the tables only")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--list", action="store_true", help="list the registered studies")
    parser.set_defaults(func=_cmd_sweep)
    return parser


def add_sweep_command(subparsers) -> argparse.ArgumentParser:
    """Add ``sweep`` to the subcommands of ``robctl`` (the object from ``add_subparsers``)."""
    return add_sweep_arguments(subparsers.add_parser(
        "sweep", help="parameter sweep or Monte-Carlo study on Dask (resumable)",
        description="Run an experiment or a registered study over a grid and/or random "
                    "samples on a local or existing Dask cluster; finished runs are kept in "
                    "OUT/runs and a second call runs only what is missing."))


def _cmd_sweep(args) -> int:
    from .engine import DEFAULT_SCHEDULER_TIMEOUT, import_modules, run_sweep
    from .spec import parse_assignments
    from .studies import studies

    if args.list:
        import_modules(args.imports)
        for s in studies():
            arms = ", ".join(a.label for a in s.arms)
            print(f"{s.id}  [{arms}]  {s.description}")
        return 0
    if not args.id:
        raise ValueError("sweep needs an experiment or study id (robctl list, robctl sweep --list)")

    metrics = [m.strip() for m in args.metrics.split(",") if m.strip()] if args.metrics else None
    df = run_sweep(args.id, grid=parse_assignments(args.grid, "--grid"),
                   samples=parse_assignments(args.sample, "--sample"), n_samples=args.samples,
                   seed=args.seed, overrides=parse_assignments(args.set, "--set"), out=args.out,
                   workers=args.workers, scheduler=args.scheduler,
                   progress=not args.no_progress, imports=args.imports,
                   retry_failed=args.retry_failed, plots=not args.no_plots, metrics=metrics,
                   group=args.group,
                   timeout=(args.scheduler_timeout if args.scheduler_timeout is not None
                            else DEFAULT_SCHEDULER_TIMEOUT))
    a = df.attrs
    print(f"sweep {args.id}: {a['total']} rows, {a['runs']} runs (ran {a['ran']}, "
          f"skipped {a['skipped']}, lost {a['lost']}); {a['failed']} failed rows; "
          f"wrote {os.path.join(a['out'], 'results.csv')}")
    return 0
