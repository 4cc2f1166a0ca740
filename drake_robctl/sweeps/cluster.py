"""The Dask cluster that sweeps and the report run their tasks on.

:func:`dask_client` gives a :class:`distributed.Client` either of a local cluster (one
single-threaded worker process per core, at most one per task, each holding only the task it
executes) or of an existing scheduler; leaving the block closes the local cluster and its
worker processes, also on Ctrl-C or SIGTERM.  :func:`check_workers` is the one check of a
``workers`` / ``--workers`` value.  Nothing here imports pandas, and Dask only when a client
is made.
"""

from __future__ import annotations

import logging
import math
import numbers
import os
from contextlib import contextmanager

__all__ = ["DEFAULT_SCHEDULER_TIMEOUT", "SchedulerUnreachableError", "check_workers",
           "dask_client", "default_workers"]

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

    Text (from the command line) is parsed.

    Raises
    ------
    ValueError
        For anything but a whole number >= 1; the message names ``name`` and the range.
    """
    if workers is None:
        return None
    value = workers
    if isinstance(value, str):
        try:
            value = float(value.strip())
        except ValueError:
            value = None
    if (isinstance(value, bool) or not isinstance(value, numbers.Real)
            or not math.isfinite(value) or value != int(value) or value < 1):
        raise ValueError(f"{name} must be an integer >= 1, got {workers!r}")
    return int(value)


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
    # a worker holds only the run it executes: no run waits behind another on a busy worker
    # while an idle one could take it, and a worker that dies takes no queued runs with it
    with dask.config.set({"distributed.scheduler.worker-saturation": 1.0}):
        # pydrake installs a root log handler at INFO; keep the scheduler's chatter out of it
        logging.getLogger("distributed").setLevel(logging.WARNING)
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR,
                               # the scheduler's HTTP routes on a free port, not 8787
                               scheduler_kwargs={"dashboard_address": ":0"})
    with cluster, Client(cluster, timeout=max(timeout, _LOCAL_CONNECT_TIMEOUT),
                         set_as_default=False) as client:
        yield client
