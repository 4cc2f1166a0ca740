"""The README's computed-torque job in this package and in its peers, side by side.

Run on demand (not collected by pytest); the peers come with the optional ``bench`` extra::

    pip install -e '.[bench]'
    python benchmarks/bench_peers.py [--repeats 7] [--regimes report,free] [--variants ours,drake,rtb,bdsim]

The job (README, "Python API"): the uncertain Puma 560 (link 2 with +20 % mass and +30 %
central inertia, :data:`~drake_robctl.plants.puma560.UNCERTAIN_PUMA`, the same as
``link2_perturbation(1.2, 1.3)``; viscous joint friction, no Coulomb friction) follows a 2 s
``jtraj`` from q_init to q_final, held until 3 s, under computed torque on the *nominal* model,

    y = q̈_d + Kd (q̇_d − q̇) + Kp (q_d − q),   u = M̂(q) y + n̂(q, q̇),   Kp = 400, Kd = 20,

continuous plant, starting on the trajectory at rest.  The same job in four implementations:

``ours``
    :class:`~drake_robctl.controllers.InverseDynamicsController` (a Python ``LeafSystem``) in
    the package's own scheme, :func:`~drake_robctl.schemes.joint_space.inverse_dynamics_loop`
    (no scopes), simulated by Drake.
``drake``
    Drake's C++ ``InverseDynamicsController`` (ki = 0, reference acceleration on) in the same
    diagram (:func:`~drake_robctl.schemes.joint_space.joint_control_loop`): no Python at run
    time.
``rtb``
    The Robotics Toolbox for Python: ``robot.fdyn`` (SciPy ``solve_ivp`` RK45 under the hood)
    on RTB's own ``models.DH.Puma560`` with a computed-torque callback that calls
    ``nominal.rne(q, q̇, y)`` (RTB's C recursive Newton-Euler); ``fdyn`` itself computes q̈ by
    Walker-Orin method 1 (``accel``: one ``rne`` for M, one for the bias).
``bdsim``
    bdsim's block diagram of the same loop: TIME → FUNCTION (the desired signals) → SUM / GAIN
    blocks for y → RTB's ``IDYN`` block (nominal model) → RTB's ``FDYN`` block (the uncertain
    robot), its q, q̇ fed back.

Matching the robots.  RTB's ``Puma560`` *is* Corke's ``mdl_puma560``, whose numbers are ours
(:mod:`drake_robctl.robot_data.puma560`): every mass, centre of mass, inertia, rotor inertia,
gear ratio and friction coefficient is equal; the only difference is d1 = 0.672 m (RTB puts
the base height into link 1), a shift along joint 1's axis, which is parallel to gravity, so it
changes no torque.  The script nevertheless sets each RTB link's mass, centre of mass and
inertia from ``perturbed_links(...)`` of our data (nominal for the controller's model, perturbed
for the robot) and zeroes RTB's Coulomb friction (our plant has none; RTB keeps viscous
friction B·G², as our joint damping), and then checks that RTB's ``rne`` and Drake's inverse
dynamics of our plants agree at random states (printed: round-off, ~1e-15 relative).

Matching the desired motion.  Our source plays the exact ``jtraj`` quintic and holds its end
point after 2 s.  The peers evaluate the same closed-form quintic with the same hold, in one
plain NumPy function shared by both (RTB's own ``JTRAJ`` block is not used: it does not hold
after its duration, and in RTB 1.4.4 it ends with velocity q_f instead of 0).  Its agreement
with our trajectory is checked (printed).

Matching the tolerances.  The final tracking error at 3 s is the steady-state error the model
mismatch leaves (about 1.3e-3 rad on joint 2).  A reference solution is computed once with
Drake's RK5 at accuracy 1e-12 (and cross-checked with SciPy's DOP853 at rtol = atol = 1e-12
on the RTB model when it is installed); every run prints its final error and how far it lies
from the reference, so the matching is visible.  Two regimes (``--regimes``):

``report`` (the issue's protocol)
    Every tool with the report's settings (:class:`drake_robctl.simulation.SimulationSettings`):
    largest step 10 ms; Drake's error-controlled RK3 at accuracy 1e-6; SciPy's RK45 at
    rtol = atol = 1e-6, the same tolerance class.  All final errors agree with the reference
    to ~1e-11 rad or better; RK45 (5th order) is then limited by the 10 ms cap, not by its
    tolerance, and is far more accurate than it needs to be (~1e-12 from the reference, which
    is the reference's own precision).
``free``
    No step cap (largest step = the duration) for anyone.  Drake's RK3 keeps accuracy 1e-6 (its
    final error moves to ~1e-10 from the reference); RK45 gets the loosest decade of
    rtol = atol whose final error is as close to the reference (~1e-10): 1e-7 (at 1e-6 it is
    ~1e-8 away).  This is the comparison at matched *final error*; RK45's higher order then
    needs far fewer evaluations than RK3.

Timing, as in ``bench_joint_controllers.py``: everything is built and warmed up once (untimed);
each repeat runs every variant once, in an order that reverses between repeats (A B C D,
D C B A, ...), each after ``gc.collect()``; only the simulation call is timed
(``Simulator.AdvanceTo``; ``robot.fdyn``; ``BDSim.run`` of the compiled diagram), in wall
time and in CPU time of the thread (``time.thread_time``).  Per variant: median and quartiles
of the wall time, derivative evaluations per run (the integrator's count; bdsim additionally
evaluates its diagram once per accepted step to record it, which is in its wall time), µs
per evaluation, and the ratio variant / ours as the median and quartiles of the per-repeat
ratios (runs of a repeat are adjacent in time), the median CPU-time ratio (less inflated by
other work on the machine) and the median ratio of µs per evaluation.  The issue's targets:
RTB / ours ≥ 4.5 and bdsim / ours ≥ 10 at matched tolerance.

A missing peer (``roboticstoolbox-python`` or ``bdsim`` not installed, or failing to import)
is skipped with a one-line note.  The machine's load average is printed before and after.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import importlib.metadata
import io
import os
import platform
import statistics
import time
from dataclasses import dataclass, replace

import numpy as np
from pydrake.multibody.tree import MultibodyForces
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.controllers import (
    InverseDynamicsController as DrakeInverseDynamicsController,
)

from drake_robctl.planners import jtraj
from drake_robctl.plants.puma560 import (
    UNCERTAIN_PUMA,
    make_puma560_plant,
    perturbed_links,
)
from drake_robctl.schemes.joint_space import inverse_dynamics_loop, joint_control_loop
from drake_robctl.simulation import SimulationSettings, simulator_config

Q_INIT = np.array([0.0, 0.1, 0.0, 0.0, 0.1, 0.0])
Q_FINAL = np.array([0.2, 0.3, 0.1, 0.4, 0.25, 0.35])
MOVE_TIME = 2.0                          # s, the jtraj; held after it
N = 6
KP, KD = 400.0, 20.0
PERTURBATION = UNCERTAIN_PUMA            # = link2_perturbation(1.2, 1.3)
SETTINGS = SimulationSettings()          # the report's: RK3, accuracy 1e-6, max step 10 ms
TARGETS = {"rtb": 4.5, "bdsim": 10.0}    # the issue's: peer / ours, median wall-time ratio
VARIANTS = ("ours", "drake", "rtb", "bdsim")
MATCH = 1e-9                             # rad: |final error − reference| counted as matched


@dataclass(frozen=True)
class Regime:
    """Integrator settings of one comparison (see the module docstring)."""

    name: str
    max_step: float | None               # None: the run's duration (no cap)
    drake_accuracy: float
    rk45_rtol: float
    rk45_atol: float

    def step_cap(self, duration: float) -> float:
        return duration if self.max_step is None else self.max_step


REGIMES = {
    "report": Regime("report", SETTINGS.max_step, SETTINGS.accuracy, 1e-6, 1e-6),
    "free": Regime("free", None, SETTINGS.accuracy, 1e-7, 1e-7),
}


@dataclass
class Run:
    wall: float                          # s, the simulation call only
    cpu: float                           # s, CPU time of this thread during it
    derivative_evaluations: int
    final_error: np.ndarray              # q_d(T) − q(T) (rad)


def _move():
    return jtraj(Q_INIT, Q_FINAL, np.linspace(0.0, MOVE_TIME, 201))


# ---------------------------------------------------------------------- desired motion (peers)
_DQ = Q_FINAL - Q_INIT
_C3, _C4, _C5 = 10 * _DQ / MOVE_TIME**3, -15 * _DQ / MOVE_TIME**4, 6 * _DQ / MOVE_TIME**5
_ZERO = np.zeros(N)


def desired(t: float):
    """q_d, q̇_d, q̈_d of the jtraj quintic (zero boundary velocities), end point held after it."""
    if t >= MOVE_TIME:
        return Q_FINAL, _ZERO, _ZERO
    t2 = t * t
    return (Q_INIT + t2 * t * (_C3 + t * (_C4 + t * _C5)),
            t2 * (3 * _C3 + t * (4 * _C4 + 5 * t * _C5)),
            t * (6 * _C3 + t * (12 * _C4 + 20 * t * _C5)))


def check_desired(move) -> float:
    """Largest difference of :func:`desired` from our trajectory (q, q̇, q̈) on a time grid."""
    worst = 0.0
    for t in np.linspace(0.0, 3.0, 61):
        ours = move.sample(t) if t <= MOVE_TIME else (Q_FINAL, _ZERO, _ZERO)
        worst = max(worst, *(float(np.abs(a - b).max()) for a, b in zip(desired(t), ours)))
    return worst


# ---------------------------------------------------------------------- Drake variants
class DrakeVariant:
    """Our scheme or the same diagram with Drake's C++ controller; timed ``AdvanceTo``."""

    def __init__(self, name: str, duration: float):
        self.name, self.duration = name, duration
        move = _move()
        if name == "ours":
            self.scheme = inverse_dynamics_loop(move, KP, KD, perturbation=PERTURBATION,
                                                log_period=None)
        else:
            model = make_puma560_plant()
            controller = DrakeInverseDynamicsController(model, KP * np.ones(N), np.zeros(N),
                                                        KD * np.ones(N), True)
            self.scheme = joint_control_loop(move, controller, model_plant=model,
                                             perturbation=PERTURBATION, log_period=None,
                                             name="drake_inverse_dynamics")

    def run(self, regime: Regime, duration: float | None = None, *,
            integrator: str = SETTINGS.integrator, accuracy: float | None = None) -> Run:
        duration = self.duration if duration is None else duration
        simulator = Simulator(self.scheme.diagram, self.scheme.create_context())
        ApplySimulatorConfig(simulator_config(replace(
            SETTINGS, integrator=integrator, max_step=regime.step_cap(duration),
            accuracy=regime.drake_accuracy if accuracy is None else accuracy)), simulator)
        simulator.Initialize()
        gc.collect()
        wall0, cpu0 = time.perf_counter(), time.thread_time()
        simulator.AdvanceTo(duration)
        cpu, wall = time.thread_time() - cpu0, time.perf_counter() - wall0
        plant = self.scheme.plant
        q = plant.GetPositions(plant.GetMyContextFromRoot(simulator.get_context()))
        return Run(wall, cpu, simulator.get_integrator().get_num_derivative_evaluations(),
                   desired(duration)[0] - q)


# ---------------------------------------------------------------------- Robotics Toolbox
def rtb_puma(perturbation=None):
    """RTB's own ``Puma560`` with our (perturbed) rigid-body data and no Coulomb friction."""
    import roboticstoolbox as rtb

    robot = rtb.models.DH.Puma560().nofriction(coulomb=True, viscous=False)
    for i, (link, ours) in enumerate(zip(robot.links, perturbed_links(perturbation))):
        # d1 differs (RTB's base height, 0.672 m along joint 1's axis: no dynamic effect)
        for name, value in ((("d", ours.d),) if i else ()) + (
                ("a", ours.a), ("alpha", ours.alpha), ("Jm", ours.Jm), ("G", ours.G),
                ("B", ours.B)):
            if not np.isclose(getattr(link, name), value, rtol=1e-12, atol=0.0):
                raise RuntimeError(f"RTB's Puma560 differs from ours in {name}: "
                                   f"{getattr(link, name)} != {value}")
        link.m = ours.mass
        link.r = np.array(ours.com)
        link.I = np.diag(ours.inertia)
    robot.dynchanged()
    return robot


def check_rtb_dynamics(nominal, uncertain, samples: int = 20) -> float:
    """Largest relative difference of RTB's ``rne`` from Drake's inverse dynamics of our plants."""
    rng = np.random.default_rng(0)
    worst = 0.0
    for robot, plant in ((nominal, make_puma560_plant()),
                         (uncertain, make_puma560_plant(perturbation=PERTURBATION))):
        context = plant.CreateDefaultContext()
        forces = MultibodyForces(plant)
        for _ in range(samples):
            q, v, a = rng.uniform(-2.0, 2.0, (3, N))
            plant.SetPositionsAndVelocities(context, np.r_[q, v])
            plant.CalcForceElementsContribution(context, forces)
            drake = plant.CalcInverseDynamics(context, a, forces)
            worst = max(worst, float(np.abs(robot.rne(q, v, a) - drake).max()
                                     / np.abs(drake).max()))
    return worst


class RTBVariant:
    """``uncertain.fdyn`` with a computed-torque callback on the nominal RTB model."""

    name = "rtb"

    def __init__(self, duration: float):
        self.duration = duration
        self.nominal, self.uncertain = rtb_puma(None), rtb_puma(PERTURBATION)

    def run(self, regime: Regime, duration: float | None = None, *, solver: str = "RK45",
            rtol: float | None = None, atol: float | None = None) -> Run:
        duration = self.duration if duration is None else duration
        nominal, calls = self.nominal, [0]

        def computed_torque(robot, t, q, qd):
            calls[0] += 1
            q_d, v_d, a_d = desired(t)
            return nominal.rne(q, qd, a_d + KD * (v_d - qd) + KP * (q_d - q))

        solver_args = {"rtol": regime.rk45_rtol if rtol is None else rtol,
                       "atol": regime.rk45_atol if atol is None else atol,
                       "max_step": regime.step_cap(duration)}
        gc.collect()
        wall0, cpu0 = time.perf_counter(), time.thread_time()
        out = self.uncertain.fdyn(duration, Q_INIT, computed_torque, solver=solver,
                                  solver_args=solver_args)
        cpu, wall = time.thread_time() - cpu0, time.perf_counter() - wall0
        return Run(wall, cpu, calls[0], desired(duration)[0] - out.q[-1])


# ---------------------------------------------------------------------- bdsim
class BdsimVariant:
    """bdsim's computed-torque block diagram, compiled once; timed ``BDSim.run``."""

    name = "bdsim"

    def __init__(self, duration: float):
        import bdsim

        self.duration = duration
        nominal, uncertain = rtb_puma(None), rtb_puma(PERTURBATION)
        # bdsim prints notes (toolboxes it did not find, unconnected ports) while it loads
        # its blocks and compiles; they are not errors.
        with contextlib.redirect_stdout(io.StringIO()):
            self.sim = bdsim.BDSim(banner=False, sysargs=False, graphics=False,
                                   animation=False, progress=False, quiet=True)
            bd = self.bd = self.sim.blockdiagram()
            clock = bd.TIME()
            trajectory = bd.FUNCTION(desired, nin=1, nout=3)       # q_d, q̇_d, q̈_d
            robot = bd.FDYN(uncertain, q0=Q_INIT)                   # q, q̇, q̈
            inverse_dynamics = bd.IDYN(nominal)                     # M̂ y + n̂
            position_error, velocity_error = bd.SUM("+-"), bd.SUM("+-")
            kp, kd = bd.GAIN(KP), bd.GAIN(KD)
            y = bd.SUM("+++")
            bd.connect(clock, trajectory)
            bd.connect(trajectory[0], position_error[0])
            bd.connect(robot[0], position_error[1])
            bd.connect(trajectory[1], velocity_error[0])
            bd.connect(robot[1], velocity_error[1])
            bd.connect(position_error, kp)
            bd.connect(velocity_error, kd)
            bd.connect(trajectory[2], y[0])
            bd.connect(kp, y[1])
            bd.connect(kd, y[2])
            bd.connect(robot[0], inverse_dynamics[0])
            bd.connect(robot[1], inverse_dynamics[1])
            bd.connect(y, inverse_dynamics[2])
            bd.connect(inverse_dynamics, robot)
            bd.compile(report=False)

    def run(self, regime: Regime, duration: float | None = None) -> Run:
        duration = self.duration if duration is None else duration
        gc.collect()
        wall0, cpu0 = time.perf_counter(), time.thread_time()
        out = self.sim.run(self.bd, duration, solver="RK45", max_step=regime.step_cap(duration),
                           solver_args={"rtol": regime.rk45_rtol, "atol": regime.rk45_atol})
        cpu, wall = time.thread_time() - cpu0, time.perf_counter() - wall0
        return Run(wall, cpu, int(out.stats.ydot_calls), desired(duration)[0] - out.x[-1, :N])


# ---------------------------------------------------------------------- set-up and timing
def _version(package: str) -> str:
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def _cpu_name() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def build_variants(names, duration: float) -> dict:
    """The requested variants that can run here; a missing peer is one printed line."""
    variants = {}
    for name in names:
        try:
            if name in ("ours", "drake"):
                variants[name] = DrakeVariant(name, duration)
            elif name == "rtb":
                variants[name] = RTBVariant(duration)
            else:
                variants[name] = BdsimVariant(duration)
        except ImportError as error:
            print(f"skipped {name}: {error} (pip install -e '.[bench]')")
        except Exception as error:  # noqa: BLE001 -- a peer failing at start-up (wrong versions)
            print(f"skipped {name}: {type(error).__name__}: {str(error).splitlines()[0]}")
    return variants


def reference_error(variants: dict, duration: float) -> np.ndarray:
    """The final error of a tight solution: Drake RK5, accuracy 1e-12, C++ controller."""
    tight = Regime("reference", None, 1e-12, 1e-12, 1e-12)
    drake = variants.get("drake") or DrakeVariant("drake", duration)
    ref = drake.run(tight, integrator="runge_kutta5").final_error
    print(f"reference final error (Drake RK5, accuracy 1e-12): "
          f"{np.array2string(ref, precision=10, max_line_width=200)} rad")
    if "rtb" in variants:
        dop = variants["rtb"].run(tight, solver="DOP853").final_error
        print(f"  cross-check, SciPy DOP853 rtol = atol = 1e-12 on the RTB model: "
              f"differs by {np.abs(dop - ref).max():.1e} rad")
    return ref


def measure(variants: dict, regime: Regime, repeats: int) -> dict:
    """Interleaved runs: {name: [Run, ...]}, repeat r of every variant adjacent in time."""
    names = list(variants)
    for name in names:                   # warm-up (first-call costs), untimed
        variants[name].run(regime)
    runs = {name: [] for name in names}
    for r in range(repeats):
        for name in (names if r % 2 == 0 else names[::-1]):
            runs[name].append(variants[name].run(regime))
    return runs


def _quartiles(values):
    q1, q2, q3 = np.percentile(values, [25, 50, 75])
    return q2, q1, q3


def paired_ratios(runs: dict, name: str, attribute: str = "wall") -> np.ndarray:
    """variant / ours per repeat (runs of the same repeat were adjacent in time)."""
    return np.array([getattr(b, attribute) / getattr(a, attribute)
                     for a, b in zip(runs["ours"], runs[name])])


def report(runs: dict, regime: Regime, ref: np.ndarray) -> dict:
    """Print the table of one regime; return {name: (median, q1, q3)} of the wall ratios."""
    cap = "none" if regime.max_step is None else f"{regime.max_step * 1e3:g} ms"
    print(f"\nregime '{regime.name}': max step {cap}; Drake RK3 accuracy {regime.drake_accuracy:g}; "
          f"SciPy RK45 rtol {regime.rk45_rtol:g}, atol {regime.rk45_atol:g}")
    print(f"{'variant':8s} {'wall [s]':>8s} {'quartiles':>17s} {'cpu [s]':>8s} {'f evals':>7s} "
          f"{'us/eval':>7s} {'wall ratio to ours':>23s} {'cpu ratio':>9s} {'us/eval ratio':>13s} "
          f"{'max|e(T)| [rad]':>15s} {'|e - e_ref|':>11s}")
    ratios = {}
    for name, rs in runs.items():
        walls = [r.wall for r in rs]
        m, q1, q3 = _quartiles(walls)
        evals = rs[-1].derivative_evaluations
        per_eval = np.median([r.wall / r.derivative_evaluations for r in rs]) * 1e6
        deviation = max(float(np.abs(r.final_error - ref).max()) for r in rs)
        if name == "ours" or "ours" not in runs:
            ratio, cpu_ratio, eval_ratio = "", "", ""
        else:
            ratios[name] = _quartiles(paired_ratios(runs, name))
            ratio = "{:.2f} [{:.2f}, {:.2f}]".format(*ratios[name])
            per_repeat = [(b.wall / b.derivative_evaluations) / (a.wall / a.derivative_evaluations)
                          for a, b in zip(runs["ours"], rs)]
            eval_ratio = f"{np.median(per_repeat):.2f}"
            cpu_ratio = f"{np.median(paired_ratios(runs, name, 'cpu')):.2f}"
        print(f"{name:8s} {m:8.4f} [{q1:.4f}, {q3:.4f}] {statistics.median(r.cpu for r in rs):8.4f} "
              f"{evals:7d} {per_eval:7.1f} {ratio:>23s} {cpu_ratio:>9s} {eval_ratio:>13s} "
              f"{np.abs(rs[-1].final_error).max():15.10f} {deviation:11.1e}")
    matched = all(max(float(np.abs(r.final_error - ref).max()) for r in rs) <= MATCH
                  for rs in runs.values())
    print(f"final errors {'' if matched else 'NOT '}matched: every run within {MATCH:g} rad of "
          f"the reference" + ("" if matched else " (the ratios compare unequal accuracy)"))
    for name, target in TARGETS.items():
        if name in ratios:
            m, q1, q3 = ratios[name]
            print(f"target {name} / ours >= {target:g}: median {m:.2f} [{q1:.2f}, {q3:.2f}] "
                  f"-> {'met' if m >= target else 'not met'}")
    return ratios


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=3.0, help="simulated time per run [s]")
    parser.add_argument("--repeats", type=int, default=7, help="interleaved runs per variant")
    parser.add_argument("--regimes", default="report,free",
                        help=f"comma-separated subset of {','.join(REGIMES)}")
    parser.add_argument("--variants", default=",".join(VARIANTS),
                        help=f"comma-separated subset of {','.join(VARIANTS)}")
    args = parser.parse_args(argv)
    regimes = [r for r in args.regimes.split(",") if r]
    names = [v for v in args.variants.split(",") if v]
    for given, valid, what in ((regimes, REGIMES, "regime"), (names, VARIANTS, "variant")):
        unknown = set(given) - set(valid)
        if unknown:
            parser.error(f"unknown {what}(s) {sorted(unknown)}; valid: {list(valid)}")
    if args.repeats < 1 or args.duration <= MOVE_TIME:
        parser.error(f"need --repeats >= 1 and --duration > {MOVE_TIME} (the move)")

    load_before = os.getloadavg()
    print(f"machine: {_cpu_name()}, {os.cpu_count()} cores; Python {platform.python_version()}; "
          + ", ".join(f"{p} {_version(p)}" for p in ("drake", "roboticstoolbox-python", "bdsim",
                                                     "numpy", "scipy")))
    print("load average (1, 5, 15 min) before: " + ", ".join(f"{x:.2f}" for x in load_before))
    print(f"job: README computed torque, Kp {KP:g}, Kd {KD:g}, {MOVE_TIME:g} s jtraj held to "
          f"{args.duration:g} s, uncertain Puma (link 2 mass x1.2, inertia x1.3), continuous plant; "
          f"{args.repeats} interleaved repeats")
    variants = build_variants(names, args.duration)
    if "ours" not in variants:
        print("ours did not build: no ratios")
    print(f"desired motion of the peers vs our trajectory: max difference "
          f"{check_desired(_move()):.1e}")
    if "rtb" in variants:
        rtb = variants["rtb"]
        print(f"RTB models vs Drake plants, inverse dynamics at random states: max relative "
              f"difference {check_rtb_dynamics(rtb.nominal, rtb.uncertain):.1e}")
    ref = reference_error(variants, args.duration)

    for regime in regimes:
        report(measure(variants, REGIMES[regime], args.repeats), REGIMES[regime], ref)
    print("\nload average (1, 5, 15 min) after: "
          + ", ".join(f"{x:.2f}" for x in os.getloadavg()))


if __name__ == "__main__":
    main()
