"""Wall time of our Python joint-space controllers against Drake's C++ built-ins.

Run on demand (not collected by pytest)::

    python benchmarks/bench_joint_controllers.py [--duration 3] [--repeats 5]

Each case simulates the same diagram twice, once with our controller and once with Drake's
built-in doing the same law, on the same Puma 560 plant (continuous, and discrete with a
1 ms step), the same desired signals and the same integrator settings (Drake's default RK3,
target accuracy 1e-6).  Runs of the two are interleaved; the median wall time of
``Simulator.AdvanceTo`` (construction and initialisation excluded) is reported, with the ratio
ours / built-in, the number of integrator steps and controller-free sanity numbers: the
largest difference of the final states (the laws are the same, so it is round-off).

Cases
-----
``pd_gravity``
    :class:`~drake_robctl.controllers.PDGravityController` vs Drake's
    ``JointStiffnessController``, regulation from the report's q_init to q_final
    (constant ``desired_state`` with v_d = 0).  ``JointStiffnessController`` computes
    τ = −τ_g(q) − τ_app + Kp(q_d − q) + Kd(v_d − v), where τ_app holds the model's force
    elements, joint damping included; our law does not cancel damping.  So the model given to
    both is the Puma *without* viscous friction: then both compute −τ_g + Kp q̃ − Kd q̇
    exactly.  The simulated robot keeps its friction.
``inverse_dynamics``
    :class:`~drake_robctl.controllers.InverseDynamicsController` vs Drake's
    ``InverseDynamicsController`` (ki = 0, reference acceleration on), tracking a 2 s
    ``jtraj`` q_init → q_final, model = nominal Puma with friction.  Drake's controller is a
    Diagram whose ``PidController`` always carries n continuous integrator states (even with
    ki = 0), which the simulator must integrate, also beside a discrete plant.  So a second
    reference is reported: a stateless C++ composition doing the same law
    (``MatrixGain`` [Kp Kd] on x_d − x, ``Adder`` with q̈_d, Drake's ``InverseDynamics``).
``sliding_mode``
    Our :class:`~drake_robctl.controllers.SlidingModeController` (boundary layer 1e-3, ρ from
    :func:`~drake_robctl.controllers.suggest_rho`) on the same tracking task, against the
    same two references (it costs one inverse-dynamics pass plus the robust term; its law
    differs by w, which stays small here because the simulated robot is the nominal one).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import InverseDynamics, JointStiffnessController
from pydrake.systems.controllers import InverseDynamicsController as DrakeInverseDynamicsController
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, ConstantVectorSource, Gain, MatrixGain

from drake_robctl.controllers import (
    InverseDynamicsController,
    PDGravityController,
    SlidingModeController,
    suggest_rho,
)
from drake_robctl.planners import jtraj
from drake_robctl.plants.puma560 import make_puma560_plant, make_uncertain_puma560_plant

Q_INIT = np.array([0.0, 0.1, 0.0, 0.0, 0.1, 0.0])
Q_FINAL = np.array([0.2, 0.3, 0.1, 0.4, 0.25, 0.35])
N = 6
KP_PD, KD_PD = 100.0, 40.0
KP_ID, KD_ID = 400.0, 20.0
ACCURACY = 1e-6


class _StatelessInverseDynamics:
    """Builder of the pure-C++ reference: y = q̈_d + [Kp Kd](x_d − x), τ = ID(q, v, y)."""

    def __init__(self, model, kp, kd):
        self.model, self.kp, self.kd = model, kp, kd

    def add_to(self, builder):
        error = builder.AddSystem(Adder(2, 2 * N))                # x_d + (−x)
        negate = builder.AddSystem(Gain(-1.0, 2 * N))
        pd = builder.AddSystem(MatrixGain(np.hstack([self.kp * np.eye(N), self.kd * np.eye(N)])))
        y = builder.AddSystem(Adder(2, N))
        inverse_dynamics = builder.AddSystem(InverseDynamics(self.model))
        builder.Connect(negate.get_output_port(), error.get_input_port(1))
        builder.Connect(error.get_output_port(), pd.get_input_port())
        builder.Connect(pd.get_output_port(), y.get_input_port(0))
        builder.Connect(y.get_output_port(), inverse_dynamics.get_input_port_desired_acceleration())
        ports = {
            # (input ports that take estimated_state, desired_state, desired_acceleration)
            "estimated_state": [negate.get_input_port(), inverse_dynamics.get_input_port_estimated_state()],
            "desired_state": [error.get_input_port(0)],
            "desired_acceleration": [y.get_input_port(1)],
            "actuation": inverse_dynamics.get_output_port_generalized_force(),   # B = I for the Puma
        }
        return ports


def _controller_ports(controller):
    if hasattr(controller, "get_output_port_actuation"):
        actuation = controller.get_output_port_actuation()
    else:
        actuation = controller.get_output_port_control()          # Drake's InverseDynamicsController
    ports = {"estimated_state": [controller.get_input_port_estimated_state()],
             "desired_state": [controller.get_input_port_desired_state()],
             "actuation": actuation}
    if controller.HasInputPort("desired_acceleration"):
        ports["desired_acceleration"] = [controller.get_input_port_desired_acceleration()]
    return ports


def build(case: str, variant: str, time_step: float, rho: float):
    """Return (diagram, plant, model) for one case and controller variant.

    The caller keeps ``model`` alive: Drake's C++ controllers hold it by reference only.
    """
    builder = DiagramBuilder()
    plant = builder.AddSystem(make_puma560_plant(time_step))
    if case == "pd_gravity":
        model = make_puma560_plant(viscous_friction=False)
        if variant == "ours":
            controller = PDGravityController(model, KP_PD, KD_PD)
        else:
            controller = JointStiffnessController(model, KP_PD * np.ones(N), KD_PD * np.ones(N))
        ports = _controller_ports(builder.AddSystem(controller))
        desired = builder.AddSystem(ConstantVectorSource(np.r_[Q_FINAL, np.zeros(N)]))
        desired_ports = {"desired_state": desired.get_output_port()}
    else:
        model = make_puma560_plant()
        if variant == "ours" and case == "inverse_dynamics":
            ports = _controller_ports(builder.AddSystem(InverseDynamicsController(model, KP_ID, KD_ID)))
        elif variant == "ours":
            ports = _controller_ports(builder.AddSystem(SlidingModeController(
                model, KP_ID, KD_ID, rho=rho, P=1.0, boundary_layer=1e-3)))
        elif variant == "drake":
            ports = _controller_ports(builder.AddSystem(DrakeInverseDynamicsController(
                model, KP_ID * np.ones(N), np.zeros(N), KD_ID * np.ones(N), True)))
        else:
            ports = _StatelessInverseDynamics(model, KP_ID, KD_ID).add_to(builder)
        source = builder.AddSystem(_trajectory().to_source())
        desired_ports = {"desired_state": source.GetOutputPort("desired_state"),
                         "desired_acceleration": source.GetOutputPort("desired_acceleration")}
    for port in ports["estimated_state"]:
        builder.Connect(plant.get_state_output_port(), port)
    for name, output in desired_ports.items():
        for port in ports[name]:
            builder.Connect(output, port)
    builder.Connect(ports["actuation"], plant.get_actuation_input_port())
    return builder.Build(), plant, model


def _trajectory():
    return jtraj(Q_INIT, Q_FINAL, np.linspace(0.0, 2.0, 201))


def time_run(diagram, plant, model, duration: float):
    simulator = Simulator(diagram)
    simulator.get_mutable_integrator().set_target_accuracy(ACCURACY)
    context = simulator.get_mutable_context()
    plant.SetPositionsAndVelocities(plant.GetMyMutableContextFromRoot(context), np.r_[Q_INIT, np.zeros(N)])
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(duration)
    elapsed = time.perf_counter() - start
    x = plant.GetPositionsAndVelocities(plant.GetMyContextFromRoot(context))
    return elapsed, simulator.get_num_steps_taken(), x


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=3.0, help="simulated time per run [s]")
    parser.add_argument("--repeats", type=int, default=5, help="runs per variant (median reported)")
    args = parser.parse_args(argv)

    traj = _trajectory()
    # ρ the uncertain Puma would need on this trajectory (the robot simulated here is nominal).
    rho = suggest_rho(make_puma560_plant(), make_uncertain_puma560_plant(), traj.q, traj.qd,
                      traj.qdd, kp=KP_ID, kd=KD_ID)
    plans = [("pd_gravity", ("ours", "drake")),
             ("inverse_dynamics", ("ours", "drake", "stateless_cpp")),
             ("sliding_mode", ("ours", "drake", "stateless_cpp"))]
    print(f"simulated {args.duration} s per run, median of {args.repeats}, RK3 accuracy {ACCURACY:g}")
    print(f"{'case':18s} {'plant':10s} {'variant':14s} {'wall [s]':>9s} {'steps':>7s} "
          f"{'ours/this':>9s} {'max|dx|':>9s}")
    for time_step in (0.0, 1e-3):
        plant_name = "continuous" if time_step == 0.0 else "dt=1ms"
        for case, variants in plans:
            systems = {v: build(case, v, time_step, rho) for v in variants}
            times = {v: [] for v in variants}
            result = {}
            for _ in range(args.repeats):
                for v in variants:                       # interleaved against load drift
                    elapsed, steps, x = time_run(*systems[v], args.duration)
                    times[v].append(elapsed)
                    result[v] = (steps, x)
            median = {v: statistics.median(times[v]) for v in variants}
            for v in variants:
                if v == "ours":
                    ratio, dx = "", ""
                else:
                    ratio = f"{median['ours'] / median[v]:.3f}"
                    dx = f"{np.abs(result['ours'][1] - result[v][1]).max():.2e}"
                print(f"{case:18s} {plant_name:10s} {v:14s} {median[v]:9.4f} {result[v][0]:7d} "
                      f"{ratio:>9s} {dx:>9s}")


if __name__ == "__main__":
    main()
