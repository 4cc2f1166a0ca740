"""Benchmarks of the SPBM pieces (run on demand, not part of the test suite).

    /work/venv/bin/python benchmarks/bench_stewart.py [--duration 30] [--repeat 2000]

Reports

* warm-started Newton-Raphson forward kinematics: time per solve along the circle sampled at
  the observer rate (1 ms), mean iterations;
* cold FK from the home pose to random workspace poses;
* simulated seconds per wall second (and per CPU second) of the adaptive and fixed circle
  runs (the whole Fig. 5 diagram: SAP plant with 6 ball constraints, IK, controller, FK
  observer at 1 kHz, payload, loggers), target >= 1 on one core;
* yardstick, in the same run: the same plant (same time step, same start pose) holding the
  circle's start pose with a leg PD made of Drake C++ blocks (``MatrixGain`` + ``Adder``,
  the fixed gains), no Python system at all: the rate the Fig. 5 loop would reach if its
  Python blocks cost nothing.  ``*_over_cpp_hold`` is each run's rate over that one.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, ConstantVectorSource, MatrixGain

from drake_robctl.kinematics.stewart import (forward_kinematics, inverse_kinematics,
                                             pose_from_inches)
from drake_robctl.planners.stewart_paths import CirclePath, sample_path
from drake_robctl.plants.stewart import StewartPlatform, add_stewart_platform
from drake_robctl.schemes.stewart import FIXED_GAINS, spbm_joint_space_loop


def bench_fk(repeat: int) -> dict:
    s = sample_path(CirclePath(), dt=1e-3)
    n = min(repeat, len(s.t) - 1)
    guess = s.pose[0]
    iters = []
    t0 = time.perf_counter()
    for l in s.lengths[1:n + 1]:
        r = forward_kinematics(l, guess)
        guess = r.pose
        iters.append(r.iterations)
    warm = (time.perf_counter() - t0) / n
    rng = np.random.default_rng(0)
    targets = pose_from_inches(np.column_stack([rng.uniform(-3, 3, (n, 2)),
                                                rng.uniform(14, 20, n),
                                                rng.uniform(-10, 10, (n, 3))]))
    home = pose_from_inches([0, 0, 17, 0, 0, 0])
    lengths = inverse_kinematics(targets)
    t0 = time.perf_counter()
    cold_it = [forward_kinematics(l, home).iterations for l in lengths]
    cold = (time.perf_counter() - t0) / n
    return dict(fk_warm_us=warm * 1e6, fk_warm_mean_iterations=float(np.mean(iters)),
                fk_cold_us=cold * 1e6, fk_cold_mean_iterations=float(np.mean(cold_it)))


def bench_sim(controller: str, path: str, duration: float) -> dict:
    # the platform starts at the desired start pose (the plain simulator, no guard chunks)
    scheme = spbm_joint_space_loop(controller, path, start="desired")
    sim = Simulator(scheme.diagram, scheme.create_context())
    sim.Initialize()
    t0, c0 = time.perf_counter(), time.process_time()
    sim.AdvanceTo(duration)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    # simulated seconds per wall second, and per CPU second of this process (the figure
    # that holds on a shared machine)
    return {f"{controller}_{path}_realtime_factor": duration / wall,
            f"{controller}_{path}_realtime_factor_cpu": duration / cpu,
            f"{controller}_{path}_wall_s": wall}


def bench_cpp_hold(duration: float) -> dict:
    """The plant of the circle runs holding the start pose with a C++ leg PD (no Python)."""
    b = DiagramBuilder()
    plant, _ = add_stewart_platform(b)
    platform = StewartPlatform(plant)
    a0 = CirclePath().evaluate(0.0)[0]
    kp, kd = FIXED_GAINS
    nx = plant.num_multibody_states()
    D = np.zeros((6, nx))
    D[np.arange(6), platform.prismatic_position_indices] = -kp
    D[np.arange(6), platform.prismatic_velocity_indices] = -kd
    # tau = kp (l_d - l) - kd l', l = q_prismatic + offset
    c = kp * (inverse_kinematics(a0) - platform.leg_length_offset)
    gain = b.AddSystem(MatrixGain(D))
    bias = b.AddSystem(ConstantVectorSource(c))
    add = b.AddSystem(Adder(2, 6))
    b.Connect(plant.get_state_output_port(), gain.get_input_port())
    b.Connect(gain.get_output_port(), add.get_input_port(0))
    b.Connect(bias.get_output_port(), add.get_input_port(1))
    b.Connect(add.get_output_port(), plant.get_actuation_input_port())
    diagram = b.Build()
    context = diagram.CreateDefaultContext()
    platform.set_pose(plant.GetMyMutableContextFromRoot(context), a0)
    sim = Simulator(diagram, context)
    sim.Initialize()
    t0, c0 = time.perf_counter(), time.process_time()
    sim.AdvanceTo(duration)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    pose, _ = platform.get_pose(plant.GetMyContextFromRoot(context))
    # the loop holds: the sag of the fixed gains under the platform's weight, no drift
    return {"cpp_hold_realtime_factor": duration / wall,
            "cpp_hold_realtime_factor_cpu": duration / cpu,
            "cpp_hold_final_position_error_in": float(np.linalg.norm(pose[:3] - a0[:3]) / 0.0254)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=30.0, help="simulated seconds per run")
    ap.add_argument("--repeat", type=int, default=2000, help="FK solves")
    args = ap.parse_args(argv)
    out = bench_fk(args.repeat)
    out.update(bench_sim("adaptive", "circle", args.duration))
    out.update(bench_sim("fixed", "circle", args.duration))
    out.update(bench_cpp_hold(args.duration))
    for run in ("adaptive_circle", "fixed_circle"):
        out[f"{run}_over_cpp_hold"] = (out[f"{run}_realtime_factor"]
                                       / out["cpp_hold_realtime_factor"])
    print(json.dumps(out, indent=2))
    return out


if __name__ == "__main__":
    main()
