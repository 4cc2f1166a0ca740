"""Parameter sweeps and Monte-Carlo studies over registered experiments, on Dask.

A sweep runs one registered experiment (or every arm of a registered :class:`Study`) over a
grid of parameter values and/or random samples, on Dask distributed, and keeps every finished
run in a content-addressed store so that an interrupted sweep resumes where it stopped.

Locally (a ``LocalCluster`` of one single-threaded worker process per core)::

    robctl sweep dob-siso-step-load --grid omega_r=20,40,80 --grid zeta=0.7,1 \\
        --sample inertia_estimate_scale=uniform:0.8:1.2 --samples 50 --seed 1

    # 3 x 2 grid points x 50 samples = 300 runs into sweeps/dob-siso-step-load/:
    #   runs/<key>.json     one record per run (parameters, metrics, status, error, elapsed)
    #   results.csv/.parquet one row per run;  summary.csv  statistics per group and metric
    #   plots/dist_<metric>.png (histogram + box plot),  plots/heatmap_<metric>.png (2-key grid)

Grid values: ``k=v1,v2,...``, ``k=linspace:a:b:n``, ``k=geomspace:a:b:n``.  Distributions:
``uniform:a:b``, ``loguniform:a:b``, ``normal:mean:std``, ``truncnormal:mean:std:low:high``.
Fixed values: ``--set k=v``.  Every key and value is checked by the experiment's own parameter
definitions before anything runs.  Run the same command again and only the missing runs
execute (``--retry-failed`` also re-runs the failed ones); ``--workers N`` sets the number
of processes, ``--metrics m1,m2`` the plotted metrics, ``robctl sweep --list`` the studies.

On an existing Dask cluster (every machine needs the same drake_robctl version installed;
the results come back to the machine running ``robctl sweep``, no shared disk is needed)::

    dask scheduler --host 10.0.0.5 --port 8786           # on the scheduler machine
    dask worker tcp://10.0.0.5:8786 --nthreads 1         # on each worker machine, once per core
    robctl sweep STUDY_OR_EXPERIMENT --samples 200 --scheduler tcp://10.0.0.5:8786

The same from Python (in a script, keep the call under ``if __name__ == "__main__":``, as for
any multiprocessing code)::

    from drake_robctl.sweeps import run_sweep
    df = run_sweep("dob-siso-step-load", grid={"omega_r": [20, 40, 80]},
                   samples={"inertia_estimate_scale": "uniform:0.8:1.2"}, n_samples=50)
    df.groupby("omega_r")["steady_state_error_with_observer"].describe()

A run that raises (e.g. a diverging simulation) is a row with ``status = "failed"`` and its
error, never the end of the sweep.  A study's arms see identical samples (same seed, same
draws), so they are compared on the same perturbations.
"""

import importlib

__all__ = ["run_sweep", "plan_sweep", "Distribution", "SweepSpec", "ResultStore", "RunRecord",
           "run_key", "Arm", "Study", "get_study", "register_study"]

_HOME = {"run_sweep": "engine", "plan_sweep": "engine", "Distribution": "spec",
         "SweepSpec": "spec", "ResultStore": "store", "RunRecord": "store", "run_key": "store",
         "Arm": "studies", "Study": "studies", "get_study": "studies",
         "register_study": "studies"}


def __getattr__(name):
    # lazy, so that experiment modules registering studies do not import pandas and Dask
    if name in _HOME:
        return getattr(importlib.import_module(f".{_HOME[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + __all__)
