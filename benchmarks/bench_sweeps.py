"""Parallel efficiency of ``robctl sweep`` on a local Dask cluster.

Runs the same sweep (default 32 runs of about 1-2 s each) with 1 and with 2 worker processes
and prints the parallel efficiency :math:`T_1 / (2 T_2)`.

What is timed: :func:`~drake_robctl.sweeps.engine.run_sweep` from the call to its return
(planning, connecting to the scheduler, the runs, writing every run record and the tables;
``plots=False``: the figures are client-side work that does not parallelise).  What is not
timed: starting the cluster and warming its workers (importing pydrake, the experiment catalog
and this module, and one run of the experiment in each worker).

The default experiment is the registered ``dob-siso-step-load`` (a rotor on a Drake
``MultibodyPlant`` under P-D control with a disturbance observer), sampled over the inertia
estimate ``M̂/M ∈ [0.8, 1.2]``: a small model-mismatch Monte Carlo.  Where it is not
registered, the built-in ``bench-pendulum`` is used (registered when this file is imported as
the module ``bench_sweeps``, as the workers do): a point-mass pendulum on a revolute joint of a
``MultibodyPlant`` under Drake's ``PidController``
(:math:`u = k_p (q_d - q) + k_d (\\dot q_d - \\dot q)`), integrated with error-controlled
RK3 at a tight accuracy, sampled over :math:`k_p`.  Any registered experiment can be swept with
``--experiment ID --sample K=DIST``.

Run::

    /work/venv/bin/python benchmarks/bench_sweeps.py [--runs 32] [--experiment ID --sample K=DIST]
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys
import tempfile
import time

import numpy as np

EXPERIMENT_ID = "bench-pendulum"


def _pendulum_run(params, ctx):
    """Simulate the PD-controlled pendulum; metrics: final error, peak torque, final speed."""
    from pydrake.all import (ConstantVectorSource, DiagramBuilder, MultibodyPlant,
                             PidController, RevoluteJoint, SpatialInertia)

    from drake_robctl.simulation import SimulationSettings, simulate

    m, length = params["mass"], params["length"]
    plant = MultibodyPlant(0.0)
    bob = plant.AddRigidBody("bob", SpatialInertia.SolidSphereWithMass(m, 0.05).Shift(
        [0.0, 0.0, length]))  # about the pivot (body origin); the centre of mass at z = -length
    joint = plant.AddJoint(RevoluteJoint("pivot", plant.world_frame(), bob.body_frame(),
                                         [0.0, 1.0, 0.0], params["damping"]))
    plant.AddJointActuator("torque", joint)
    plant.Finalize()
    builder = DiagramBuilder()
    builder.AddSystem(plant)
    pid = builder.AddSystem(PidController([params["kp"]], [0.0], [params["kd"]]))
    target = builder.AddSystem(ConstantVectorSource([params["q_desired"], 0.0]))
    builder.Connect(plant.get_state_output_port(), pid.get_input_port_estimated_state())
    builder.Connect(target.get_output_port(), pid.get_input_port_desired_state())
    builder.Connect(pid.get_output_port_control(), plant.get_actuation_input_port())
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    peak = [0.0]

    def track(t, duration):  # the simulator advances ``context`` in place
        u = pid.get_output_port_control().Eval(pid.GetMyContextFromRoot(context))[0]
        peak[0] = max(peak[0], abs(u))

    simulate(diagram, params["duration"], context=context, progress=track,
             settings=SimulationSettings(integrator="runge_kutta3", accuracy=params["accuracy"],
                                         max_step=1e-3, chunks=100))
    q, v = plant.GetPositions(plant_context)[0], plant.GetVelocities(plant_context)[0]
    return {"final_error": abs(params["q_desired"] - q), "final_speed": abs(v),
            "peak_torque": peak[0]}


def register() -> None:
    from drake_robctl.experiments.registry import Experiment, Parameter, register as add

    add(Experiment(
        id=EXPERIMENT_ID, title="PD pendulum (benchmark)", source="benchmark",
        description="A MultibodyPlant pendulum under PidController, tight RK3 accuracy.",
        parameters=(Parameter("kp", 20.0, "N m/rad", low=0.0),
                    Parameter("kd", 2.0, "N m s/rad", low=0.0),
                    Parameter("mass", 1.0, "kg", low=1e-6),
                    Parameter("length", 0.5, "m", low=1e-3),
                    Parameter("damping", 0.01, "N m s/rad", low=0.0),
                    Parameter("q_desired", 1.0, "rad"),
                    Parameter("duration", 80.0, "s", low=1e-3),
                    Parameter("accuracy", 1e-10, "", low=1e-14, high=1e-2)),
        run=_pendulum_run, metrics=("final_error", "final_speed", "peak_torque")))


if __name__ == "bench_sweeps":  # imported by name (the client and the workers), not as a script
    register()


def _warm(modules, experiment_id, overrides):
    """Import what the runs need and run the experiment once, in a worker (not timed)."""
    for name in modules:
        importlib.import_module(name)
    from drake_robctl.experiments.runner import run_experiment

    with tempfile.TemporaryDirectory() as tmp:
        run_experiment(experiment_id, overrides, tmp, animate=False, plots=False)
    return os.getpid()


def _timed_sweep(n_workers, args, modules):
    from distributed import Client, LocalCluster

    import dask

    from drake_robctl.sweeps import run_sweep
    from drake_robctl.sweeps.spec import parse_assignments

    with dask.config.set({"distributed.scheduler.worker-saturation": 1.0}):
        cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR,
                               scheduler_kwargs={"dashboard_address": ":0"})
    with cluster, Client(cluster) as client:
        client.run(_warm, modules, args.experiment, parse_assignments(args.set, "--set"))
        cpu_before = client.run(time.process_time)
        load_before = os.getloadavg()[0]
        with tempfile.TemporaryDirectory() as out:
            start = time.perf_counter()
            df = run_sweep(args.experiment, samples=parse_assignments(args.sample, "--sample"),
                           n_samples=args.runs, seed=args.seed,
                           overrides=parse_assignments(args.set, "--set"), out=out,
                           scheduler=cluster.scheduler_address, imports=modules,
                           progress=False, plots=False)
            elapsed = time.perf_counter() - start
        cpu = sum(t - cpu_before[w] for w, t in client.run(time.process_time).items())
    ok = int((df["status"] == "ok").sum())
    per_run = df["elapsed"].to_numpy(dtype=float)
    # CPU time the workers got over their wall time: well below 100 % for CPU-bound runs means
    # other processes of the machine took cores (the load average says how many)
    print(f"{n_workers} worker(s): {elapsed:7.2f} s for {len(df)} runs ({ok} ok); "
          f"per run {np.nanmean(per_run):.2f} s (min {np.nanmin(per_run):.2f}, "
          f"max {np.nanmax(per_run):.2f}); workers had the CPU "
          f"{cpu / (n_workers * elapsed):.0%} of the time; 1-min load average "
          f"{load_before:.1f} -> {os.getloadavg()[0]:.1f}", flush=True)
    return elapsed, df


#: The real experiment benchmarked by default (when registered), and what the sweep samples.
REAL_EXPERIMENT = ("dob-siso-step-load", "inertia_estimate_scale=uniform:0.8:1.2")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=32)
    parser.add_argument("--experiment", default=None,
                        help=f"registered experiment to sweep (default: {REAL_EXPERIMENT[0]} if "
                             f"registered, else the built-in {EXPERIMENT_ID})")
    parser.add_argument("--sample", action="append", default=None, metavar="K=DIST",
                        help="sampled parameter(s), so that the runs differ")
    parser.add_argument("--set", action="append", default=[], metavar="K=V")
    parser.add_argument("--duration", type=float, default=80.0,
                        help=f"simulated seconds per {EXPERIMENT_ID} run (sets its cost)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    from drake_robctl.experiments.registry import experiments

    registered = [e.id for e in experiments()]
    if args.experiment is None:
        args.experiment = REAL_EXPERIMENT[0] if REAL_EXPERIMENT[0] in registered else EXPERIMENT_ID
        if args.experiment == REAL_EXPERIMENT[0]:
            args.sample = args.sample or [REAL_EXPERIMENT[1]]
    modules = []
    if args.experiment == EXPERIMENT_ID:
        sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
        modules = ["bench_sweeps"]
        args.sample = args.sample or ["kp=uniform:10:40"]
        args.set = [f"duration={args.duration}", *args.set]
    elif not args.sample:
        parser.error("--experiment needs --sample K=DIST so that the runs differ")
    print(f"{args.runs} runs of {args.experiment}, sampling {', '.join(args.sample)}; "
          f"cluster start-up and worker warm-up are not timed", flush=True)
    t1, df1 = _timed_sweep(1, args, modules)
    t2, df2 = _timed_sweep(2, args, modules)
    same = df1.drop(columns="elapsed").equals(df2.drop(columns="elapsed"))
    print(f"parallel efficiency T1 / (2 T2) = {t1:.2f} / (2 x {t2:.2f}) = {t1 / (2 * t2):.1%}; "
          f"identical results with 1 and 2 workers: {same}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
