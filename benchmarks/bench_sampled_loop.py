"""The chapter 4 loop sampled every 20 µs: cost per sample, and the report's floor from it.

    python benchmarks/bench_sampled_loop.py [--duration 0.3] [--repeats 7] [--workers 2]

Every variant simulates the same closed loop for ``--duration`` seconds: the uncertain Puma 560
(link 2 +20 % mass, +30 % inertia, continuous plant, the report's simulator settings: RK3,
accuracy 1e-6) along the chapter 3 ``jtraj``, its controller sampled with a zero-order hold at
Ts = 20 µs (:data:`~drake_robctl.experiments.ch4_sliding_mode.DEFAULT_PERIOD`), scopes at 1 ms:

* ``leaf``: sliding mode Z_1 (ρ = 20, no boundary layer), the Python leaf system
  :class:`~drake_robctl.controllers.SlidingModeController` (one Python update per sample);
* ``blocks``: the same law as the blocks of Fig. 4.2
  (:func:`~drake_robctl.schemes.controller_insides.sliding_mode_controller_blocks`, what the
  chapter 4 experiments and the robust-link2 study run): Drake primitives, Drake's
  ``InverseDynamics`` and a C++ ``SymbolicVectorSystem`` for w(z), no Python per sample;
* ``cpp_inverse_dynamics``: the inverse-dynamics blocks of Fig. 3.2 behind the same hold: the
  law without its robust term, all C++, the cheapest controller of this loop;
* ``plant_alone``: the same plant and integrator with the actuation held constant through a
  20 µs zero-order hold, no controller: one RK3 step (three evaluations of the
  ``MultibodyPlant``'s forward dynamics) per sample, which any implementation of these runs
  has to pay.

Repeats are interleaved (each repeat runs every variant, in alternating order, after
``gc.collect()``); the table gives CPU µs per sample (median and quartiles over repeats), the
integrator's steps and derivative evaluations per sample, and each variant's CPU time over
``plant_alone`` and over ``blocks`` (per-repeat ratios).

Then the report's floor: the samples of every run the full report simulates at a sample
period of the chapter 4 controller, counted from the registered defaults (the four chapter 4
experiments with their starts and reaching runs, ``ch4-sliding-mode-sample-period``'s periods,
the sliding-mode arms of the ``robust-link2`` study), times the ``plant_alone`` and the
``blocks`` cost per sample, over ``--workers`` cores.  ``plant_alone`` bounds the wall time of
that work from below for any controller at the report's integrator settings on this machine
(the runs' other costs, and the integrator taking more than one step per sample at 1 ms, only
add); ``one_evaluation`` (``plant_alone`` over its derivative evaluations per sample) is the
bound for any integrator that still evaluates the continuous plant once per sample.
"""

from __future__ import annotations

import argparse
import gc
import sys
import time

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, ZeroOrderHold

from drake_robctl.experiments.ch4_sliding_mode import DEFAULT_PERIOD, DEFAULT_RHO
from drake_robctl.experiments.registry import get_experiment
from drake_robctl.planners.puma_report_paths import chapter3_trajectory
from drake_robctl.plants.puma560 import link2_perturbation, make_puma560_plant
from drake_robctl.schemes.controller_insides import inverse_dynamics_controller_blocks
from drake_robctl.schemes.joint_space import joint_control_loop, sliding_mode_loop
from drake_robctl.simulation import SimulationSettings, simulator_config
from drake_robctl.sweeps.robustness_studies import ROBUST_LINK2

VARIANTS = ("leaf", "blocks", "cpp_inverse_dynamics", "plant_alone")
KP, KD = 400.0, 20.0


def _perturbation():
    return link2_perturbation(1.2, 1.3)


def build(variant: str, period: float):
    """(diagram, root context) of one variant, the robot on the trajectory at t = 0."""
    trajectory = chapter3_trajectory()
    if variant in ("leaf", "blocks"):
        scheme = sliding_mode_loop(trajectory, KP, KD, rho=DEFAULT_RHO, P=1.0, period=period,
                                   perturbation=_perturbation(), realization=variant)
    elif variant == "cpp_inverse_dynamics":
        model = make_puma560_plant()
        controller = inverse_dynamics_controller_blocks(model, KP, KD, period=period)
        scheme = joint_control_loop(trajectory, controller.diagram, model_plant=model,
                                    perturbation=_perturbation())
    elif variant == "plant_alone":
        builder = DiagramBuilder()
        plant = builder.AddSystem(make_puma560_plant(perturbation=_perturbation()))
        torque = builder.AddSystem(ConstantVectorSource(np.zeros(plant.num_actuators())))
        hold = builder.AddSystem(ZeroOrderHold(period, plant.num_actuators()))
        builder.Connect(torque.get_output_port(), hold.get_input_port())
        builder.Connect(hold.get_output_port(), plant.get_actuation_input_port())
        diagram = builder.Build()
        context = diagram.CreateDefaultContext()
        q0, v0, _ = trajectory.sample(0.0)
        plant.SetPositionsAndVelocities(plant.GetMyMutableContextFromRoot(context),
                                        np.concatenate([q0, v0]))
        return diagram, context
    else:
        raise ValueError(f"variant must be one of {', '.join(VARIANTS)}, got {variant!r}")
    return scheme.diagram, scheme.create_context()


def run_once(variant: str, duration: float, period: float) -> dict:
    """CPU and wall time of one ``AdvanceTo(duration)`` (after ``Initialize``), and counts."""
    diagram, context = build(variant, period)
    settings = SimulationSettings()
    simulator = Simulator(diagram, context)
    ApplySimulatorConfig(simulator_config(settings), simulator)
    simulator.Initialize()
    gc.collect()
    wall, cpu = time.perf_counter(), time.process_time()
    simulator.AdvanceTo(duration)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    integrator = simulator.get_integrator()
    samples = duration / period
    return {"cpu_us": cpu / samples * 1e6, "wall_us": wall / samples * 1e6,
            "steps": integrator.get_num_steps_taken() / samples,
            "derivatives": integrator.get_num_derivative_evaluations() / samples}


def _quartiles(values) -> str:
    q1, q2, q3 = np.percentile(values, [25, 50, 75])
    return f"{q2:.3g} [{q1:.3g}, {q3:.3g}]"


def report_samples(period: float) -> dict:
    """Controller samples the full report simulates, per part, from the registered defaults."""
    parts = {}
    for case in ("z1", "z1-bl", "z10", "z10-bl"):
        p = get_experiment(f"ch4-sliding-mode-{case}").resolve()
        seconds = p["duration"] * p["starts"] + (
            p["reaching_duration"] if p["reaching_velocity_error"] > 0.0 else 0.0)
        parts[f"ch4-sliding-mode-{case}"] = seconds / p["period"]
    p = get_experiment("ch4-sliding-mode-sample-period").resolve()
    periods = np.atleast_1d(p["periods"])
    parts["ch4-sliding-mode-sample-period"] = 2 * sum(p["duration"] / Ts for Ts in periods)
    total = 0.0
    for arm in ROBUST_LINK2.arms:
        if not arm.experiment.startswith("ch4-"):
            continue
        q = get_experiment(arm.experiment).resolve(dict(arm.overrides))
        total += ROBUST_LINK2.n_samples * q["duration"] * q["starts"] / q["period"]
    parts["robust-link2 (sliding-mode arms)"] = total
    return parts


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=0.3, help="simulated s per run")
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--workers", type=int, default=2, help="cores of the floor estimate")
    parser.add_argument("--variants", default=",".join(VARIANTS))
    args = parser.parse_args(argv)
    variants = [v.strip() for v in args.variants.split(",") if v.strip()]
    unknown = sorted(set(variants) - set(VARIANTS))
    if unknown or not variants:
        print(f"bench_sampled_loop: --variants must name some of {', '.join(VARIANTS)}, got "
              f"{args.variants!r}", file=sys.stderr)
        return 2
    if not (args.duration > 0 and args.repeats >= 1 and args.workers >= 1):
        print("bench_sampled_loop: --duration must be > 0 s, --repeats and --workers >= 1",
              file=sys.stderr)
        return 2
    period = DEFAULT_PERIOD
    for v in variants:   # warm-up: imports, first allocations
        run_once(v, 0.01, period)
    results = {v: [] for v in variants}
    for k in range(args.repeats):
        for v in (variants if k % 2 == 0 else variants[::-1]):
            results[v].append(run_once(v, args.duration, period))
        print(f"repeat {k + 1}/{args.repeats} done", file=sys.stderr, flush=True)

    cpu = {v: np.array([r["cpu_us"] for r in results[v]]) for v in variants}
    print(f"\n{args.duration:g} s simulated at Ts = {period * 1e6:g} µs, {args.repeats} interleaved "
          "repeats; CPU µs per sample, median [quartiles]\n")
    print("| variant | CPU µs / sample | wall µs / sample | steps / sample | derivatives / sample "
          "| / plant_alone | / blocks |")
    print("|---|---|---|---|---|---|---|")
    for v in variants:
        wall = [r["wall_us"] for r in results[v]]
        over = lambda ref: _quartiles(cpu[v] / cpu[ref]) if ref in cpu else ""   # noqa: E731
        print(f"| {v} | {_quartiles(cpu[v])} | {_quartiles(wall)} | "
              f"{np.median([r['steps'] for r in results[v]]):.3g} | "
              f"{np.median([r['derivatives'] for r in results[v]]):.3g} | "
              f"{over('plant_alone')} | {over('blocks')} |")

    parts = report_samples(period)
    print(f"\nThe report's sampled sliding-mode work, on {args.workers} cores "
          "(samples × CPU µs per sample / cores):\n")
    cols = [v for v in ("plant_alone", "blocks", "leaf") if v in cpu]
    per = {v: float(np.median(cpu[v])) * 1e-6 / args.workers / 60.0 for v in cols}
    if "plant_alone" in cpu:   # one forward-dynamics evaluation per sample: any integrator's least
        evaluations = np.median([r["derivatives"] for r in results["plant_alone"]])
        cols.insert(0, "one_evaluation")
        per["one_evaluation"] = per["plant_alone"] / evaluations
    print("| part | samples | " + " | ".join(f"{v} (min)" for v in cols) + " |")
    print("|---|---|" + "---|" * len(cols))
    for name, n in list(parts.items()) + [("all", sum(parts.values()))]:
        print(f"| {name} | {n:.3g} | " + " | ".join(f"{n * per[v]:.1f}" for v in cols) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
