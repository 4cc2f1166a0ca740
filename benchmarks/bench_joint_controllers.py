"""Wall time of our Python joint-space controllers against Drake's C++ built-ins.

Run on demand (not collected by pytest)::

    python benchmarks/bench_joint_controllers.py [--duration 3] [--repeats 9] [--cases pd_gravity,...]

Each case simulates the same closed loop once per controller variant: the same Puma 560 plant
(continuous, and discrete with a 1 ms step), the same desired signals, the same initial state
and the same simulator settings, those of the report's experiments
(:class:`drake_robctl.simulation.SimulationSettings`: RK3 with error control, target accuracy
1e-6, largest step 10 ms).  The laws are the same, so the integrators take the same steps and
evaluate the controllers equally often: the table prints the steps and, on the continuous
plant, the derivative evaluations (one controller evaluation each), and the largest difference
of the final states (round-off when the laws are the same).

Timing, made robust to a shared machine: the systems are built and warmed up once; then each
repeat runs every variant once, in an order that alternates between repeats, each run on a fresh
``Simulator`` after ``gc.collect()``; only ``Simulator.AdvanceTo`` is timed, in wall time and
in CPU time of the simulating thread (``time.thread_time``, which other processes on the machine
do not inflate as much).  The ratio ours / reference is computed per repeat, between runs that
were adjacent in time, and its median and quartiles are printed.  Two summaries close the
output: the ratio ours / built-in (target ``TARGET``) and the speed issue's yardstick, ours /
(built-in + one empty Python callback) (``python_callback``, target ``TARGET_CALLBACK``),
beside the minimal Python law on the same yardstick (``python_floor`` / ``python_callback``):
the least a Python ``LeafSystem`` doing this law costs, so whether the target is reachable.

Cases
-----
``pd_gravity``
    :class:`~drake_robctl.controllers.PDGravityController` vs Drake's
    ``JointStiffnessController``, regulation from the report's q_init to q_final
    (a held ``jtraj`` end point: constant ``desired_state`` with v_d = 0).  ``JointStiffnessController`` computes
    τ = −τ_g(q) − τ_app + Kp(q_d − q) + Kd(v_d − v), where τ_app holds the model's force
    elements, joint damping included; our law does not cancel damping.  So the model given to
    both is the Puma *without* viscous friction: then both compute −τ_g + Kp q̃ − Kd q̇
    exactly.  The simulated robot keeps its friction.  ``JointStiffnessController`` does three
    passes over the tree (force elements, inverse dynamics, bias term) where our law needs one
    (``CalcGravityGeneralizedForces``); a stateless C++ composition with that one pass
    (``Multiplexer`` [x_d; x], ``MatrixGain`` [Kp, 0, −Kp, −Kd], Drake's ``InverseDynamics`` in
    gravity-compensation mode, ``Adder``) is reported as well.
``inverse_dynamics``
    :class:`~drake_robctl.controllers.InverseDynamicsController` vs Drake's
    ``InverseDynamicsController`` (ki = 0, reference acceleration on), tracking a 2 s
    ``jtraj`` q_init → q_final, model = nominal Puma with friction.  Drake's controller is a
    Diagram whose ``PidController`` always carries n continuous integrator states (even with
    ki = 0), which the simulator must integrate, also beside a discrete plant (hence a few
    extra steps there).  So a second, stricter reference is reported: a stateless C++
    composition doing the same law (``MatrixGain`` [Kp Kd] on x_d − x, ``Adder`` with q̈_d,
    Drake's ``InverseDynamics``).
``sliding_mode``
    Our :class:`~drake_robctl.controllers.SlidingModeController` (boundary layer 1e-3, ρ from
    :func:`~drake_robctl.controllers.suggest_rho`) on the same tracking task, against the
    same two references (it costs one inverse-dynamics pass plus the robust term; its law
    differs by w, which stays small here because the simulated robot is the nominal one).

``observer_bank``
    Document 003's Fig. 7 (Gorez & Galardini): our
    :class:`~drake_robctl.controllers.discrete_pd_bank.DiscretePDBank` (a_k, Ts = 1 ms) and
    :class:`~drake_robctl.observers.DiscreteDisturbanceObserver` (ωr = 1000 1/s, To = 1 ms),
    M̂ and the actuation sum, wired as
    :func:`~drake_robctl.schemes.puma_disturbance_observer.puma_pd_observer_bank_loop` (no
    scopes) on its rectangle, from q_d(0) at rest.  The built-in ("drake") is the same two laws
    as Drake's C++ discrete ``LinearSystem``s (x⁺ = A x + B u, y = C x, behind a
    ``Multiplexer``): the same numbers to round-off.  Its ``python_callback`` adds one
    empty Python periodic discrete update (:class:`_ZeroUpdate`, 1 ms) per Python bank of
    ours, i.e. two: the discrete kind of the yardstick.

``ours_blocks`` (inverse dynamics and sliding mode)
    The same laws as this package's block schemes of Figs. 3.2 and 4.2
    (:func:`~drake_robctl.schemes.controller_insides.inverse_dynamics_controller_blocks`,
    :func:`~drake_robctl.schemes.controller_insides.sliding_mode_controller_blocks`):
    Diagrams of Drake's C++ blocks (``InverseDynamics``, ``MatrixGain``, ``Adder``): no Python
    at run time for inverse dynamics; sliding mode adds one small Python block for w(z)
    (:class:`~drake_robctl.controllers.RobustCompensation`).  They are not the
    ``LeafSystem`` controllers the acceptance ratio is about; the row shows what a user who
    needs speed gets from the block-scheme realization.

``python_callback`` (every case)
    Drake's built-in plus a Python ``LeafSystem`` that reads ``estimated_state`` and outputs
    zeros, added to the built-in's actuation by an ``Adder``: the same law, plus exactly one
    call from C++ into Python per evaluation that does nothing.  For sliding mode the
    built-in is Drake's ``InverseDynamicsController`` (the law without the robust term); for
    the observer bank see ``observer_bank``.  It is the lower bound of any
    Python ``LeafSystem`` in this diagram; if it misses a target ratio, so does every Python law.

``python_floor`` (in the first two cases)
    The same law as a *minimal* Python ``LeafSystem``: no validation, no B⁻¹ map, the model
    context held on the system (which this package's style forbids: it is not per-context),
    the fewest pydrake calls.  Not a product, a yardstick: its ratio to the built-in is what
    any Python ``LeafSystem`` doing this law costs on the machine at hand (the callback from
    C++ into Python alone costs several µs), so it tells whether a target ratio is reachable
    here at all.
"""

from __future__ import annotations

import argparse
import gc
import statistics
import time
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.tree import MultibodyForces
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.controllers import InverseDynamics, JointStiffnessController
from pydrake.systems.controllers import InverseDynamicsController as DrakeInverseDynamicsController
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Adder, Gain, LinearSystem, MatrixGain, Multiplexer

from drake_robctl.controllers import (
    suggest_rho,
)
from drake_robctl.controllers.discrete_pd_bank import DiscretePDBank
from drake_robctl.observers import DiscreteDisturbanceObserver
from drake_robctl.planners import JointTrajectory, jtraj
from drake_robctl.planners.rectangle import puma_rectangle
from drake_robctl.plants.puma560 import make_puma560_plant, make_uncertain_puma560_plant
from drake_robctl.schemes.controller_insides import (
    inverse_dynamics_controller_blocks,
    sliding_mode_controller_blocks,
)
from drake_robctl.schemes.joint_space import (
    inverse_dynamics_loop,
    joint_control_loop,
    pd_gravity_loop,
    sliding_mode_loop,
)
from drake_robctl.schemes.puma_disturbance_observer import (
    PD_OMEGA_N,
    PD_ZETA,
    start_inertia_estimate,
)
from drake_robctl.simulation import SimulationSettings, simulator_config

Q_INIT = np.array([0.0, 0.1, 0.0, 0.0, 0.1, 0.0])
Q_FINAL = np.array([0.2, 0.3, 0.1, 0.4, 0.25, 0.35])
N = 6
KP_PD, KD_PD = 100.0, 40.0
KP_ID, KD_ID = 400.0, 20.0
SETTINGS = SimulationSettings()          # the report's experiments: RK3, 1e-6, max step 10 ms
TARGET = 1.25                            # acceptance: median wall-time ratio ours / built-in
TARGET_CALLBACK = 1.10                   # acceptance: ours / (built-in + one empty Python callback)
OMEGA_R, BANK_PERIOD = 1000.0, 1e-3      # observer_bank: Fig. 7 of document 003 (ωr, Ts = To)


# ---------------------------------------------------------------------- references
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


class _StatelessPD:
    """Builder of the pure-C++ PD reference: u = −τ_g(q) + [Kp, 0, −Kp, −Kd] [x_d; x]."""

    def __init__(self, model, kp, kd):
        self.model, self.kp, self.kd = model, kp, kd

    def add_to(self, builder):
        eye, zero = np.eye(N), np.zeros((N, N))
        stack = builder.AddSystem(Multiplexer([2 * N, 2 * N]))                 # [x_d; x]
        pd = builder.AddSystem(MatrixGain(np.hstack([self.kp * eye, zero, -self.kp * eye,
                                                     -self.kd * eye])))
        gravity = builder.AddSystem(InverseDynamics(
            self.model, InverseDynamics.InverseDynamicsMode.kGravityCompensation))   # −τ_g(q)
        total = builder.AddSystem(Adder(2, N))
        builder.Connect(stack.get_output_port(), pd.get_input_port())
        builder.Connect(pd.get_output_port(), total.get_input_port(0))
        builder.Connect(gravity.get_output_port_generalized_force(), total.get_input_port(1))
        return {"estimated_state": [stack.get_input_port(1), gravity.get_input_port_estimated_state()],
                "desired_state": [stack.get_input_port(0)],
                "actuation": total.get_output_port()}                  # B = I for the Puma


class _PythonFloorPD(LeafSystem):
    """Yardstick only: u = −τ_g(q) + Kp q̃ − Kd q̇ with the fewest pydrake calls (context on self)."""

    def __init__(self, model, kp, kd):
        LeafSystem.__init__(self)
        self._model, self._model_context = model, model.CreateDefaultContext()
        eye = np.eye(N)
        self._K = np.hstack([kp * eye, 0 * eye, -kp * eye, -kd * eye, -eye])
        self._x = self.DeclareVectorInputPort("estimated_state", 2 * N)
        self._xd = self.DeclareVectorInputPort("desired_state", 2 * N)
        self.DeclareVectorOutputPort("actuation", N, self._calc, {self.all_input_ports_ticket()})

    def _calc(self, context, output):
        x = self._x.Eval(context)
        self._model.SetPositionsAndVelocities(self._model_context, x)
        g = self._model.CalcGravityGeneralizedForces(self._model_context)
        output.SetFromVector(self._K.dot(np.concatenate((self._xd.Eval(context), x, g))))


class _PythonFloorID(LeafSystem):
    """Yardstick only: u = ID(q, v, q̈_d + Kp q̃ + Kd q̃̇) with the fewest pydrake calls."""

    def __init__(self, model, kp, kd):
        LeafSystem.__init__(self)
        self._model, self._model_context = model, model.CreateDefaultContext()
        self._forces = MultibodyForces(model)
        eye = np.eye(N)
        self._K = np.hstack([eye, kp * eye, kd * eye, -kp * eye, -kd * eye])
        self._x = self.DeclareVectorInputPort("estimated_state", 2 * N)
        self._xd = self.DeclareVectorInputPort("desired_state", 2 * N)
        self._ad = self.DeclareVectorInputPort("desired_acceleration", N)
        self.DeclareVectorOutputPort("actuation", N, self._calc, {self.all_input_ports_ticket()})

    def _calc(self, context, output):
        x = self._x.Eval(context)
        self._model.SetPositionsAndVelocities(self._model_context, x)
        self._model.CalcForceElementsContribution(self._model_context, self._forces)
        y = self._K.dot(np.concatenate((self._ad.Eval(context), self._xd.Eval(context), x)))
        output.SetFromVector(self._model.CalcInverseDynamics(self._model_context, y, self._forces))


class _ZeroCallback(LeafSystem):
    """Yardstick only: a Python output that depends on the state and is always zero."""

    def __init__(self):
        LeafSystem.__init__(self)
        self._zero = np.zeros(N)
        self.DeclareVectorInputPort("estimated_state", 2 * N)
        self.DeclareVectorOutputPort("zero", N, self._calc, {self.all_input_ports_ticket()})

    def _calc(self, context, output):
        output.SetFromVector(self._zero)


class _ZeroUpdate(LeafSystem):
    """Yardstick only: a periodic discrete update in Python that writes zeros, held on an output.

    The discrete kind of :class:`_ZeroCallback`: one call from C++ into Python per sample
    (the update), which writes its state once, as our banks' updates do; the output is a state
    output port (no Python), as the P-D bank's."""

    def __init__(self, period):
        LeafSystem.__init__(self)
        self._zero = np.zeros(N)
        self.DeclareVectorInputPort("estimated_state", 2 * N)
        state = self.DeclareDiscreteState(N)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareStateOutputPort("zero", state)

    def _update(self, context, discrete_state):
        discrete_state.set_value(0, self._zero)


def _with_python_callback(builder, ports):
    """``ports`` of a controller, its actuation plus the output of a :class:`_ZeroCallback`."""
    zero = builder.AddSystem(_ZeroCallback())
    total = builder.AddSystem(Adder(2, N))
    builder.Connect(ports["actuation"], total.get_input_port(0))
    builder.Connect(zero.get_output_port(), total.get_input_port(1))
    return {**ports, "estimated_state": ports["estimated_state"] + [zero.get_input_port()],
            "actuation": total.get_output_port()}


def _controller_ports(controller):
    if hasattr(controller, "get_output_port_actuation"):
        actuation = controller.get_output_port_actuation()
    elif controller.HasOutputPort("actuation"):
        actuation = controller.GetOutputPort("actuation")     # yardsticks
    else:
        actuation = controller.get_output_port_control()          # Drake's InverseDynamicsController
    ports = {"estimated_state": [controller.GetInputPort("estimated_state")],
             "desired_state": [controller.GetInputPort("desired_state")],
             "actuation": actuation}
    if controller.HasInputPort("desired_acceleration"):
        ports["desired_acceleration"] = [controller.GetInputPort("desired_acceleration")]
    return ports


# ---------------------------------------------------------------------- diagrams
@dataclass
class System:
    """A yardstick's closed loop; ``model`` is kept alive here (Drake's C++ controllers hold a
    reference).  Our variants are :class:`~drake_robctl.schemes.Scheme` objects, which have the
    same ``diagram`` and ``plant``.  ``x0``: the plant's initial state (default q_init at rest)."""

    diagram: object
    plant: object
    model: object
    x0: np.ndarray | None = None


def _cpp_pd_bank(builder, kp, kd, period):
    """Drake's C++ equivalent of :class:`DiscretePDBank`: a = Kp(q_d − q) + Kv(q̇_d − q̇) + q̈_d,
    held: ``Multiplexer`` [x; x_d; q̈_d] into a discrete ``LinearSystem`` (A = 0, C = I)."""
    eye = np.eye(N)
    stack = builder.AddSystem(Multiplexer([2 * N, 2 * N, N]))
    B = np.hstack([-kp * eye, -kd * eye, kp * eye, kd * eye, eye])
    bank = builder.AddSystem(LinearSystem(np.zeros((N, N)), B, eye, np.zeros((N, 5 * N)), period))
    builder.Connect(stack.get_output_port(), bank.get_input_port())
    return {"estimated_state": stack.get_input_port(0), "desired_state": stack.get_input_port(1),
            "desired_acceleration": stack.get_input_port(2), "output": bank.get_output_port()}


def _cpp_observer(builder, gain, period):
    """Drake's C++ equivalent of :class:`DiscreteDisturbanceObserver` (state [v; r]):
    v⁺ = v + To a, r⁺ = v⁺ − q̇, output M̂ Kr r: a discrete ``LinearSystem`` on [a; x]."""
    eye, zero = np.eye(N), np.zeros((N, N))
    stack = builder.AddSystem(Multiplexer([N, 2 * N]))
    A = np.block([[eye, zero], [eye, zero]])
    B = np.block([[period * eye, zero, zero], [period * eye, zero, -eye]])
    C = np.hstack([zero, np.diag(gain)])
    observer = builder.AddSystem(LinearSystem(A, B, C, np.zeros((N, 3 * N)), period))
    builder.Connect(stack.get_output_port(), observer.get_input_port())
    return {"commanded_acceleration": stack.get_input_port(0),
            "estimated_state": stack.get_input_port(1), "output": observer.get_output_port()}


def build_observer_bank(variant: str, time_step: float):
    """Document 003's Fig. 7 (P-D bank, M̂, observer bank, ωr = 1000 1/s, Ts = To = 1 ms) on the
    rectangle, wired as :func:`~drake_robctl.schemes.puma_disturbance_observer.puma_pd_observer_bank_loop`
    (no scopes), with the banks ours (Python), Drake's C++ ``LinearSystem``s, or the latter plus
    one empty Python discrete update per Python bank of ours (two)."""
    trajectory = puma_rectangle()[1]
    m_hat = start_inertia_estimate(trajectory.q[0])
    kp, kd = PD_OMEGA_N ** 2, 2.0 * PD_ZETA * PD_OMEGA_N
    builder = DiagramBuilder()
    plant = builder.AddSystem(make_puma560_plant(time_step))
    source = builder.AddSystem(trajectory.to_source())
    if variant == "ours":
        pd = builder.AddSystem(DiscretePDBank(N, kp, kd, BANK_PERIOD))
        observer = builder.AddSystem(DiscreteDisturbanceObserver(m_hat, OMEGA_R, BANK_PERIOD, N))
        pd_ports = {"estimated_state": pd.get_input_port_estimated_state(),
                    "desired_state": pd.get_input_port_desired_state(),
                    "desired_acceleration": pd.get_input_port_desired_acceleration(),
                    "output": pd.get_output_port_commanded_acceleration()}
        observer_ports = {"commanded_acceleration": observer.get_input_port_commanded_acceleration(),
                          "estimated_state": observer.get_input_port_estimated_state(),
                          "output": observer.get_output_port_disturbance_estimate()}
    else:
        pd_ports = _cpp_pd_bank(builder, kp, kd, BANK_PERIOD)
        observer_ports = _cpp_observer(builder, m_hat * OMEGA_R, BANK_PERIOD)
    state = plant.get_state_output_port()
    builder.Connect(state, pd_ports["estimated_state"])
    builder.Connect(source.GetOutputPort("desired_state"), pd_ports["desired_state"])
    builder.Connect(source.GetOutputPort("desired_acceleration"), pd_ports["desired_acceleration"])
    final = builder.AddSystem(Gain(m_hat))
    builder.Connect(pd_ports["output"], final.get_input_port())
    builder.Connect(pd_ports["output"], observer_ports["commanded_acceleration"])
    builder.Connect(state, observer_ports["estimated_state"])
    torques = [final.get_output_port(), observer_ports["output"]]
    if variant == "python_callback":
        for _ in range(2):
            zero = builder.AddSystem(_ZeroUpdate(BANK_PERIOD))
            builder.Connect(state, zero.get_input_port())
            torques.append(zero.get_output_port())
    total = builder.AddSystem(Adder(len(torques), N))
    for i, port in enumerate(torques):
        builder.Connect(port, total.get_input_port(i))
    builder.Connect(total.get_output_port(), plant.get_actuation_input_port())
    return System(builder.Build(), plant, None, np.r_[trajectory.q[0], np.zeros(N)])


def _ours(case: str, variant: str, time_step: float, rho: float):
    """Our closed loop, built by the package's block-scheme builders (no scopes)."""
    loop = dict(time_step=time_step, log_period=None)
    if case == "pd_gravity":
        return pd_gravity_loop(_hold(), KP_PD, KD_PD,
                               model_plant=make_puma560_plant(viscous_friction=False), **loop)
    smc = dict(rho=rho, P=1.0, boundary_layer=1e-3)
    if variant == "ours":
        if case == "inverse_dynamics":
            return inverse_dynamics_loop(_trajectory(), KP_ID, KD_ID, **loop)
        return sliding_mode_loop(_trajectory(), KP_ID, KD_ID, **smc, **loop)
    model = make_puma560_plant()
    blocks = (inverse_dynamics_controller_blocks(model, KP_ID, KD_ID) if case == "inverse_dynamics"
              else sliding_mode_controller_blocks(model, KP_ID, KD_ID, **smc))
    return joint_control_loop(_trajectory(), blocks.diagram, model_plant=model, **loop)


def build(case: str, variant: str, time_step: float, rho: float):
    """The closed loop of one case and controller variant."""
    if case == "observer_bank":
        return build_observer_bank(variant, time_step)
    if variant in ("ours", "ours_blocks"):
        return _ours(case, variant, time_step, rho)
    builder = DiagramBuilder()
    plant = builder.AddSystem(make_puma560_plant(time_step))
    # python_callback is the built-in ("drake"), plus one empty Python callback (added below).
    controller_variant = "drake" if variant == "python_callback" else variant
    if case == "pd_gravity":
        model = make_puma560_plant(viscous_friction=False)
        if variant == "stateless_cpp":
            ports = _StatelessPD(model, KP_PD, KD_PD).add_to(builder)
        else:
            controller = {
                "drake": lambda: JointStiffnessController(model, KP_PD * np.ones(N), KD_PD * np.ones(N)),
                "python_floor": lambda: _PythonFloorPD(model, KP_PD, KD_PD),
            }[controller_variant]()
            ports = _controller_ports(builder.AddSystem(controller))
        trajectory = _hold()
    else:
        model = make_puma560_plant()
        if variant == "stateless_cpp":
            ports = _StatelessInverseDynamics(model, KP_ID, KD_ID).add_to(builder)
        else:
            controller = {
                ("inverse_dynamics", "python_floor"): lambda: _PythonFloorID(model, KP_ID, KD_ID),
            }.get((case, controller_variant), lambda: DrakeInverseDynamicsController(
                model, KP_ID * np.ones(N), np.zeros(N), KD_ID * np.ones(N), True))()
            ports = _controller_ports(builder.AddSystem(controller))
        trajectory = _trajectory()
    # The same desired signals as our loops (the package's JointTrajectorySource).
    source = builder.AddSystem(trajectory.to_source())
    desired_ports = {"desired_state": source.GetOutputPort("desired_state"),
                     "desired_acceleration": source.GetOutputPort("desired_acceleration")}
    if variant == "python_callback":
        ports = _with_python_callback(builder, ports)
    for port in ports["estimated_state"]:
        builder.Connect(plant.get_state_output_port(), port)
    for name, output in desired_ports.items():
        for port in ports.get(name, ()):
            builder.Connect(output, port)
    builder.Connect(ports["actuation"], plant.get_actuation_input_port())
    return System(builder.Build(), plant, model)


def _trajectory():
    return jtraj(Q_INIT, Q_FINAL, np.linspace(0.0, 2.0, 201))


def _hold() -> JointTrajectory:
    """q_final held (v_d = q̈_d = 0): the regulation task of the PD case."""
    q = np.vstack([Q_FINAL, Q_FINAL])
    return JointTrajectory(np.array([0.0, 2.0]), q, np.zeros_like(q), np.zeros_like(q))


# ---------------------------------------------------------------------- timing
@dataclass
class Run:
    wall: float                  # s, Simulator.AdvanceTo only
    cpu: float                   # s, CPU time of this thread during AdvanceTo
    steps: int
    derivative_evaluations: int
    x: np.ndarray                # final plant state


def time_run(system, duration: float) -> Run:
    """Simulate ``duration`` s from q_init at rest with the report's simulator settings."""
    simulator = Simulator(system.diagram)
    ApplySimulatorConfig(simulator_config(SETTINGS), simulator)
    context = simulator.get_mutable_context()
    plant = system.plant
    x0 = getattr(system, "x0", None)
    plant.SetPositionsAndVelocities(plant.GetMyMutableContextFromRoot(context),
                                    np.r_[Q_INIT, np.zeros(N)] if x0 is None else x0)
    simulator.Initialize()
    gc.collect()
    wall0, cpu0 = time.perf_counter(), time.thread_time()
    simulator.AdvanceTo(duration)
    cpu, wall = time.thread_time() - cpu0, time.perf_counter() - wall0
    return Run(wall, cpu, simulator.get_num_steps_taken(),
               simulator.get_integrator().get_num_derivative_evaluations(),
               plant.GetPositionsAndVelocities(plant.GetMyContextFromRoot(context)))


def _quartiles(values):
    q1, q2, q3 = np.percentile(values, [25, 50, 75])
    return q2, q1, q3


def measure(systems: dict, duration: float, repeats: int) -> dict:
    """Interleaved runs: {variant: [Run, ...]} with repeat r of every variant adjacent in time."""
    variants = list(systems)
    for v in variants:                                   # warm-up (first-call costs), untimed
        time_run(systems[v], min(duration, 0.2))
    runs = {v: [] for v in variants}
    for r in range(repeats):
        for v in (variants if r % 2 == 0 else variants[::-1]):
            runs[v].append(time_run(systems[v], duration))
    return runs


def paired_ratios(runs: dict, variant: str, attribute: str = "wall") -> np.ndarray:
    """ours / variant per repeat (runs of the same repeat were adjacent in time)."""
    return np.array([getattr(a, attribute) / getattr(b, attribute)
                     for a, b in zip(runs["ours"], runs[variant])])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=3.0, help="simulated time per run [s]")
    parser.add_argument("--repeats", type=int, default=9, help="interleaved runs per variant")
    parser.add_argument("--cases", default="pd_gravity,inverse_dynamics,sliding_mode,observer_bank",
                        help="comma-separated subset of the cases")
    args = parser.parse_args(argv)

    traj = _trajectory()
    # ρ the uncertain Puma would need on this trajectory (the robot simulated here is nominal).
    rho = suggest_rho(make_puma560_plant(), make_uncertain_puma560_plant(), traj.q, traj.qd,
                      traj.qdd, kp=KP_ID, kd=KD_ID)
    plans = {"pd_gravity": ("ours", "drake", "stateless_cpp", "python_floor", "python_callback"),
             "inverse_dynamics": ("ours", "drake", "stateless_cpp", "python_floor",
                                  "python_callback", "ours_blocks"),
             "sliding_mode": ("ours", "drake", "stateless_cpp", "python_callback", "ours_blocks"),
             "observer_bank": ("ours", "drake", "python_callback")}
    cases = [c for c in args.cases.split(",") if c]
    unknown = set(cases) - set(plans)
    if unknown:
        parser.error(f"unknown case(s) {sorted(unknown)}; valid: {sorted(plans)}")

    print(f"simulated {args.duration} s per run, {args.repeats} interleaved repeats; "
          f"{SETTINGS.integrator}, accuracy {SETTINGS.accuracy:g}, max step {SETTINGS.max_step:g} s")
    print("wall/cpu: median time of AdvanceTo; ratio: ours / this variant, median of the paired "
          "ratios [quartiles]")
    print(f"{'case':17s} {'plant':10s} {'variant':13s} {'wall [s]':>8s} {'cpu [s]':>8s} "
          f"{'steps':>6s} {'f evals':>7s} {'wall ratio':>19s} {'cpu ratio':>9s} {'max|dx|':>8s}")
    summary = []
    for time_step in (0.0, 1e-3):
        plant_name = "continuous" if time_step == 0.0 else "dt=1ms"
        for case in cases:
            variants = plans[case]
            runs = measure({v: build(case, v, time_step, rho) for v in variants},
                           args.duration, args.repeats)
            for v in variants:
                last = runs[v][-1]
                wall = statistics.median(r.wall for r in runs[v])
                cpu = statistics.median(r.cpu for r in runs[v])
                if v == "ours":
                    ratio, cpu_ratio, dx = "", "", ""
                else:
                    m, q1, q3 = _quartiles(paired_ratios(runs, v))
                    ratio = f"{m:.3f} [{q1:.3f}, {q3:.3f}]"
                    cpu_ratio = f"{np.median(paired_ratios(runs, v, 'cpu')):.3f}"
                    dx = f"{np.abs(runs['ours'][-1].x - last.x).max():.1e}"
                print(f"{case:17s} {plant_name:10s} {v:13s} {wall:8.4f} {cpu:8.4f} "
                      f"{last.steps:6d} {last.derivative_evaluations:7d} {ratio:>19s} "
                      f"{cpu_ratio:>9s} {dx:>8s}")
            builtin = "drake"
            row = {"case": case, "plant": plant_name,
                   "ours": _quartiles(paired_ratios(runs, builtin)),
                   "ours_cpu": float(np.median(paired_ratios(runs, builtin, "cpu")))}
            for yardstick in ("python_floor", "python_callback"):
                if yardstick in runs:
                    row[yardstick] = _quartiles(np.array(
                        [f.wall / b.wall for f, b in zip(runs[yardstick], runs[builtin])]))
            if "python_callback" in runs:
                # The yardstick: ours / (built-in + one empty Python callback), paired.
                row["vs_callback"] = _quartiles(paired_ratios(runs, "python_callback"))
                row["vs_callback_cpu"] = float(np.median(paired_ratios(runs, "python_callback",
                                                                       "cpu")))
                if "python_floor" in runs:     # the least a Python law costs, same yardstick
                    row["floor_vs_callback"] = _quartiles(np.array(
                        [f.wall / c.wall for f, c in zip(runs["python_floor"],
                                                         runs["python_callback"])]))
            summary.append(row)

    print(f"\nsummary: wall-time ratio to Drake's built-in (median [quartiles]); target <= {TARGET}")
    print("(minimal Python: python_floor / built-in; empty callback: python_callback / built-in, "
          "the least any Python LeafSystem adds)")
    print(f"{'case':17s} {'plant':10s} {'ours':>22s} {'ours (cpu)':>10s} {'minimal Python':>22s} "
          f"{'empty callback':>22s}  target")
    for row in summary:
        m, q1, q3 = row["ours"]
        yardsticks = ["" if key not in row else "{:.3f} [{:.3f}, {:.3f}]".format(*row[key])
                      for key in ("python_floor", "python_callback")]
        print(f"{row['case']:17s} {row['plant']:10s} {m:8.3f} [{q1:.3f}, {q3:.3f}] "
              f"{row['ours_cpu']:10.3f} {yardsticks[0]:>22s} {yardsticks[1]:>22s}  "
              f"{'met' if m <= TARGET else 'not met'}")

    print(f"\nsummary: ours / (built-in + empty Python callback), wall time, median [quartiles] of "
          f"paired repeats; target <= {TARGET_CALLBACK}")
    print("(observer_bank: C++ LinearSystem banks + one empty Python discrete update per Python "
          "bank of ours; minimal Python law / the same yardstick, where measured)")
    print(f"{'case':17s} {'plant':10s} {'ours / callback':>22s} {'(cpu)':>7s} "
          f"{'minimal Python / callback':>26s}  target")
    for row in summary:
        if "vs_callback" not in row:
            continue
        m, q1, q3 = row["vs_callback"]
        floor = ("" if "floor_vs_callback" not in row
                 else "{:.3f} [{:.3f}, {:.3f}]".format(*row["floor_vs_callback"]))
        print(f"{row['case']:17s} {row['plant']:10s} {m:8.3f} [{q1:.3f}, {q3:.3f}] "
              f"{row['vs_callback_cpu']:7.3f} {floor:>26s}  "
              f"{'met' if m <= TARGET_CALLBACK else 'not met'}")


if __name__ == "__main__":
    main()
