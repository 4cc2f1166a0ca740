"""Benchmarks of the SPBM pieces (run on demand, not part of the test suite).

    /work/venv/bin/python benchmarks/bench_stewart.py [--duration 30] [--repeat 2000]

Reports

* warm-started Newton-Raphson forward kinematics: time per solve along the circle sampled at
  the observer rate (1 ms), mean iterations;
* cold FK from the home pose to random workspace poses;
* simulated seconds per wall second (and per CPU second) of the adaptive and fixed circle
  runs (the whole Fig. 5 diagram: SAP plant with 6 ball constraints, IK, controller, FK
  observer at 1 kHz, payload, loggers), target >= 1 on one core.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from pydrake.systems.analysis import Simulator

from drake_robctl.kinematics.stewart import (forward_kinematics, inverse_kinematics,
                                             pose_from_inches)
from drake_robctl.planners.stewart_paths import CirclePath, sample_path
from drake_robctl.schemes.stewart import spbm_joint_space_loop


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


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=30.0, help="simulated seconds per run")
    ap.add_argument("--repeat", type=int, default=2000, help="FK solves")
    args = ap.parse_args(argv)
    out = bench_fk(args.repeat)
    out.update(bench_sim("adaptive", "circle", args.duration))
    out.update(bench_sim("fixed", "circle", args.duration))
    print(json.dumps(out, indent=2))
    return out


if __name__ == "__main__":
    main()
