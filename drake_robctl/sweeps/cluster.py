"""The Dask cluster that sweeps and the report run their tasks on.

:func:`dask_client` gives a :class:`distributed.Client` either of a local cluster (one
single-threaded worker process per core, at most one per task, each holding only the task it
executes) or of an existing scheduler; leaving the block closes the local cluster and its
worker processes, also on Ctrl-C or SIGTERM (only the client acts on Ctrl-C: see
:func:`dask_setup`).  :func:`task_outcome` reads a finished task, :func:`check_workers` is
the one check of a ``workers`` / ``--workers`` value.  Nothing here imports pandas, and Dask
only when a client is made.
"""

from __future__ import annotations

import importlib
import logging
import os
import signal
from collections.abc import Iterable
from contextlib import contextmanager

from ..validation import check_whole

__all__ = ["DEFAULT_SCHEDULER_TIMEOUT", "SchedulerUnreachableError", "check_workers",
           "dask_client", "dask_setup", "default_workers", "import_modules", "task_outcome"]

#: Seconds to wait for an existing scheduler (``--scheduler-timeout``) unless told otherwise.
DEFAULT_SCHEDULER_TIMEOUT = 10.0
#: Seconds to wait for the client's connection to a local cluster it has just started.
_LOCAL_CONNECT_TIMEOUT = 60.0


def default_workers() -> int:
    """The number of CPU cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover (not Linux)
        return os.cpu_count() or 1


def check_workers(workers, name: str = "workers (--workers)") -> int | None:
    """Return ``workers`` as an int >= 1 (None stays None: the number of cores).

    Parameters
    ----------
    workers : int, str or None
        The value; text (from the command line) is parsed, a whole float is accepted.
    name : str
        How the message names it.

    Returns
    -------
    int or None

    Raises
    ------
    ValueError
        For anything but a whole number >= 1; the message names ``name`` and the range.
    """
    return None if workers is None else check_whole(name, workers, 1)


def import_modules(modules: Iterable[str]) -> None:
    """Import ``modules`` in this process (the client): they register experiments or studies
    that the catalog does not (the workers import them again before their tasks).

    Raises
    ------
    ValueError
        For a module that cannot be imported, naming it (``--import``).
    """
    for name in modules:
        try:
            importlib.import_module(name)
        except ImportError as err:
            raise ValueError(f"--import {name!r}: {err}") from err


class SchedulerUnreachableError(ConnectionError):
    """No connection to the Dask scheduler given by ``scheduler`` within the timeout."""


def _connect(scheduler: str, timeout: float):
    from distributed import Client

    try:
        return Client(scheduler, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError) as err:  # refused, unknown host, no answer in time
        raise SchedulerUnreachableError(
            f"cannot connect to the Dask scheduler at {scheduler} within {timeout:g} s "
            f"(--scheduler-timeout); is it running and reachable? ({type(err).__name__}: "
            f"{err})") from err


def dask_setup(worker) -> None:
    """Set up a worker process of the local cluster (Dask calls it first): ignore SIGINT.

    Ctrl-C in a terminal reaches every process of the terminal's process group, the workers
    too.  Only the client acts on it: it cancels the runs and closes the cluster, which stops
    the workers, instead of each worker printing a ``KeyboardInterrupt`` traceback of its own
    while its run goes on.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)


#: Dask settings of the local cluster.  A worker holds only the run it executes: no run waits
#: behind another on a busy worker while an idle one could take it, and a worker that dies
#: takes no queued runs with it.  The rest is for a dashboard nobody opens, paid for by the
#: runs: the statistical profiler's thread samples the run's stack every 10 ms, taking the GIL
#: from it each time (a 12 s run took 17-19 s on a busy machine, 13.6 s without it), and the
#: event-loop health checks (every 20 ms), system monitor (0.5 s) and memory monitor (0.1 s)
#: of the scheduler, nannies and workers kept 0.12 of a core busy while the runs slept (0.02
#: with these intervals).
_LOCAL_CONFIG = {
    "distributed.scheduler.worker-saturation": 1.0,
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.worker.memory.monitor-interval": "500ms",
}


@contextmanager
def dask_client(workers: int | None, scheduler: str | None, n_tasks: int,
                timeout: float = DEFAULT_SCHEDULER_TIMEOUT):
    """A Dask client for ``n_tasks`` independent tasks, closed (with its cluster) on exit.

    Parameters
    ----------
    workers : int, optional
        Worker processes of a local cluster (one thread each); default: the number of cores.
        At most ``n_tasks`` are started.
    scheduler : str, optional
        Address of an existing scheduler (``tcp://host:port``) to use instead of a local
        cluster.
    n_tasks : int
        Number of tasks the caller will run.
    timeout : float
        Seconds to wait for ``scheduler``.

    Yields
    ------
    distributed.Client

    Raises
    ------
    SchedulerUnreachableError
        If ``scheduler`` does not answer within ``timeout``.
    """
    from distributed import Client, LocalCluster

    if scheduler:
        with _connect(scheduler, timeout) as client:
            yield client
        return
    import dask

    n = max(1, min(workers or default_workers(), n_tasks))
    with dask.config.set(_LOCAL_CONFIG):
        # pydrake installs a root log handler at INFO; keep the scheduler's chatter out of it
        logging.getLogger("distributed").setLevel(logging.WARNING)
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=None,
                               # a worker logs a heartbeat that found the scheduler closing as
                               # an ERROR with a traceback, under the bar; what a run needs to
                               # say comes back with it (its error, or KilledWorker)
                               silence_logs=logging.CRITICAL,
                               preload=[__name__],  # dask_setup: only the client gets Ctrl-C
                               # the scheduler's HTTP routes on a free port, not 8787
                               scheduler_kwargs={"dashboard_address": ":0"})
    with cluster, Client(cluster, timeout=max(timeout, _LOCAL_CONNECT_TIMEOUT),
                         set_as_default=False) as client:
        yield client


def task_outcome(future) -> tuple[object | None, str]:
    """The value of a finished task, or None and why it has none.

    A task is without a value when the cluster cancelled it or its worker died (Dask's
    ``KilledWorker``), when its result was lost, or when it raised (the tasks of sweeps and of
    the report catch their own errors, so that is the infrastructure's failure too).

    Returns
    -------
    tuple
        ``(value, "")`` or ``(None, "Type: message")``.
    """
    if future.status == "cancelled":
        return None, "CancelledError: the run was cancelled by the cluster"
    try:
        return future.result(), ""
    except Exception as err:  # noqa: BLE001  (KilledWorker, a lost result, a comm error)
        return None, f"{type(err).__name__}: {err}"
