r"""Block schemes, simulation and metrics shared by chapters 2-4 of the Puma report.

Document 001 draws every joint-space controller the same way (Figs. 2.2-2.3, 3.1, 4.1)::

    trajectory ──q_d, q̇_d (, q̈_d)──► controller ──u──► Puma 560 ──┬──► scopes
                                        ▲                         │
                                        └────────── q, q̇ ─────────┘

:func:`build_joint_control_diagram` builds that loop as a Drake diagram, blocks added and
connected in the order of the figure, every block named so that the rendered picture reads
like the Simulink one:

* ``joint_trajectory``: a :class:`~drake_robctl.planners.JointTrajectorySource`;
* the controller (``pd_gravity_controller``, ``inverse_dynamics_controller`` or
  ``sliding_mode_controller``), whose belief is a *separate* nominal Puma
  (:func:`~drake_robctl.plants.puma560.make_puma560_plant`);
* ``puma560``: the simulated robot, nominal or perturbed (:func:`link2_perturbation`);
* scopes (``VectorLogSink``): ``state_log`` (q, q̇), ``desired_state_log`` (q_d, q̇_d),
  ``actuation_log`` (u) and, for sliding mode, ``sliding_variable_log`` (z) and
  ``lyapunov_log`` (V = ξᵀQξ).

:func:`build_inverse_dynamics_controller_diagram` (Fig. 3.2) and
:func:`build_sliding_mode_controller_diagram` (Fig. 4.2) draw the controllers' insides from
Drake primitives (``Adder``, ``Gain``, ``MatrixGain`` and Drake's ``InverseDynamics``) plus,
for sliding mode, the two nonlinear blocks of :mod:`drake_robctl.controllers.sliding_mode_blocks`.
They compute the same laws as the library's leaf systems, and their closed loops give the same
trajectories (the tests check both). The experiments use the leaf systems, which can also be
sampled with a period Ts. The block schemes run faster: the inverse-dynamics scheme has no
Python at run time (``benchmarks/bench_joint_controllers.py``, variant ``ours_blocks``).

Metrics: :func:`tracking_metrics` (error, settling, torque and its total variation, the
chattering measure), :func:`pd_gravity_lyapunov` and :func:`lyapunov_max_increase` for
PD + gravity, :func:`lyapunov_increase_outside_layer` for sliding mode, and
:func:`gravity_fixed_point` for partial gravity compensation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, Gain, MatrixGain, VectorLogSink

from ..controllers import (
    InverseDynamicsController,
    PDGravityController,
    QuadraticForm,
    RobustCompensation,
    SlidingModeController,
    sliding_mode_lyapunov_matrix,
    validate_model_plant,
)
from ..planners import JointTrajectory
from ..plants.puma560 import LinkPerturbation, PumaPerturbation, make_puma560_plant
from ..simulation import SimulationSettings, simulate
from ..validation import as_gain_matrix, as_vector, check_in_range, check_positive

__all__ = [
    "JointControlDiagram",
    "JointControlRun",
    "link2_perturbation",
    "build_joint_control_diagram",
    "build_pd_gravity_diagram",
    "build_inverse_dynamics_diagram",
    "build_sliding_mode_diagram",
    "build_inverse_dynamics_controller_diagram",
    "build_sliding_mode_controller_diagram",
    "simulate_joint_control",
    "tracking_metrics",
    "settling_time",
    "torque_total_variation",
    "pd_gravity_lyapunov",
    "lyapunov_max_increase",
    "lyapunov_increase_outside_layer",
    "gravity_fixed_point",
    "JOINT_METRICS",
]

#: The metrics :func:`tracking_metrics` returns (contractual names of issue 3).
JOINT_METRICS: tuple[str, ...] = (
    "final_error_norm", "max_error", "settling_time",
    *(f"steady_state_error_j{j}" for j in range(1, 7)),
    "max_torque", "torque_total_variation",
)


# ---------------------------------------------------------------------- plant perturbation
def link2_perturbation(mass_scale: float = 1.0, inertia_scale: float = 1.0) -> PumaPerturbation | None:
    """The perturbation of the simulated Puma used by chapters 2-4: link 2's mass and inertia.

    Parameters
    ----------
    mass_scale, inertia_scale : float
        Factors (> 0) on link 2's mass and central inertia; the report's uncertain Puma is
        1.2 / 1.3 (:data:`~drake_robctl.plants.puma560.UNCERTAIN_PUMA`).

    Returns
    -------
    PumaPerturbation or None
        ``None`` (the nominal robot) when both factors are 1.

    Raises
    ------
    ValueError
        If a factor is not > 0 (named ``mass_scale`` / ``inertia_scale``).
    """
    mass_scale = check_positive("mass_scale", mass_scale)
    inertia_scale = check_positive("inertia_scale", inertia_scale)
    if mass_scale == 1.0 and inertia_scale == 1.0:
        return None
    return PumaPerturbation(links={2: LinkPerturbation(mass_scale=mass_scale,
                                                       inertia_scale=inertia_scale)})


# ---------------------------------------------------------------------- the loop of Figs. 2.2, 3.1, 4.1
@dataclass
class JointControlDiagram:
    """Handles to a built joint-control loop.

    Attributes
    ----------
    diagram : Diagram
        The closed loop (no exported ports).
    plant : MultibodyPlant
        The simulated robot (block ``puma560``).
    model_plant : MultibodyPlant
        The controller's belief (nominal Puma); kept here so that it outlives the controller.
    source : JointTrajectorySource
        Block ``joint_trajectory``.
    controller : System
        The controller block.
    trajectory : JointTrajectory
        The desired motion (held at its end point after its last time).
    state_log, desired_state_log, actuation_log : VectorLogSink
        Scopes of ``[q; q̇]``, ``[q_d; q̇_d]`` and the actuation ``u``.
    sliding_variable_log, lyapunov_log : VectorLogSink or None
        Scopes of z and V = ξᵀQξ when the controller has those outputs (sliding mode).
    log_period : float
        Sample period of the scopes (s).
    """

    diagram: Diagram
    plant: object
    model_plant: object
    source: object
    controller: object
    trajectory: JointTrajectory
    state_log: VectorLogSink
    desired_state_log: VectorLogSink
    actuation_log: VectorLogSink
    sliding_variable_log: VectorLogSink | None
    lyapunov_log: VectorLogSink | None
    log_period: float


def build_joint_control_diagram(trajectory: JointTrajectory, controller, *, model_plant,
                                perturbation: PumaPerturbation | None = None,
                                log_period: float = 1e-3, name: str = "joint_control",
                                controller_name: str | None = None) -> JointControlDiagram:
    r"""Build the joint-space control loop of document 001 (Figs. 2.2-2.3, 3.1, 4.1).

    .. math::

        x_d(t) = \begin{bmatrix} q_d \\ \dot q_d \end{bmatrix},\ \ddot q_d(t)
        \;\longrightarrow\; u = \kappa(x, x_d, \ddot q_d)
        \;\longrightarrow\; M(q)\ddot q + C(q, \dot q)\dot q + D\dot q + g(q) = u

    Parameters
    ----------
    trajectory : JointTrajectory
        Desired motion (6 joints); its source holds the end point after the last time.
    controller : System
        Any system with input ports ``estimated_state`` (12), ``desired_state`` (12), optionally
        ``desired_acceleration`` (6), and an output port ``actuation`` (6); optional outputs
        ``sliding_variable`` and ``lyapunov_value`` are logged too.
    model_plant : MultibodyPlant
        The controller's model (kept alive by the returned handle).
    perturbation : PumaPerturbation or None
        Perturbation of the simulated robot (``None``: nominal).
    log_period : float
        Sample period of the scopes (s), > 0: the logs are uniform.
    name : str
        Name of the diagram.
    controller_name : str, optional
        Block name of the controller (default: the controller's own name).

    Returns
    -------
    JointControlDiagram

    Raises
    ------
    ValueError
        If ``trajectory`` is not a 6-joint :class:`JointTrajectory`, ``log_period`` is not
        > 0, or ``controller`` lacks a required port.
    """
    if not isinstance(trajectory, JointTrajectory) or trajectory.n != 6:
        raise ValueError("trajectory must be a JointTrajectory of the 6 Puma joints")
    log_period = check_positive("log_period", log_period)
    for port in ("estimated_state", "desired_state"):
        if not controller.HasInputPort(port):
            raise ValueError(f"controller must have an input port {port!r}")
    if not controller.HasOutputPort("actuation"):
        raise ValueError("controller must have an output port 'actuation'")

    builder = DiagramBuilder()
    # Trajectory generator (the report's jtraj / chapter 1 block).
    source = builder.AddNamedSystem("joint_trajectory", trajectory.to_source())
    # Controller.
    controller = builder.AddNamedSystem(controller_name or controller.get_name(), controller)
    builder.Connect(source.get_output_port_desired_state(), controller.GetInputPort("desired_state"))
    if controller.HasInputPort("desired_acceleration"):
        builder.Connect(source.get_output_port_desired_acceleration(),
                        controller.GetInputPort("desired_acceleration"))
    # Robot, and the state feedback.
    plant = builder.AddNamedSystem("puma560", make_puma560_plant(perturbation=perturbation))
    builder.Connect(controller.GetOutputPort("actuation"), plant.get_actuation_input_port())
    builder.Connect(plant.get_state_output_port(), controller.GetInputPort("estimated_state"))

    # Scopes.
    def scope(block, port):
        sink = builder.AddNamedSystem(block, VectorLogSink(port.size(), log_period))
        builder.Connect(port, sink.get_input_port())
        return sink

    state_log = scope("state_log", plant.get_state_output_port())
    desired_log = scope("desired_state_log", source.get_output_port_desired_state())
    actuation_log = scope("actuation_log", controller.GetOutputPort("actuation"))
    z_log = (scope("sliding_variable_log", controller.GetOutputPort("sliding_variable"))
             if controller.HasOutputPort("sliding_variable") else None)
    v_log = (scope("lyapunov_log", controller.GetOutputPort("lyapunov_value"))
             if controller.HasOutputPort("lyapunov_value") else None)
    diagram = builder.Build()
    diagram.set_name(name)
    return JointControlDiagram(diagram, plant, model_plant, source, controller, trajectory,
                               state_log, desired_log, actuation_log, z_log, v_log, log_period)


def _period(period):
    return None if period is None or period == 0.0 else period


def build_pd_gravity_diagram(trajectory: JointTrajectory, kp, kd, *, gravity_compensation=1.0,
                             perturbation=None, period=None, log_period=1e-2,
                             name="pd_gravity") -> JointControlDiagram:
    r"""PD + gravity compensation on the Puma 560 (document 001, Figs. 2.2-2.3).

    .. math::

        u = \gamma\,\hat g(q) + K_p (q_d - q) - K_d \dot q

    with :math:`\hat g` from the nominal model (:class:`~drake_robctl.controllers.PDGravityController`).

    Parameters
    ----------
    trajectory : JointTrajectory
        Desired motion (the chapter 1 line or circle).
    kp, kd : float or array_like
        Gains (scalar = ``k·I``) [N·m/rad], [N·m·s/rad].
    gravity_compensation : float
        Compensated fraction γ of the model's gravity.
    perturbation : PumaPerturbation or None
        Perturbation of the simulated robot; the controller's model stays nominal.
    period : float or None
        Sample period of the controller (s), ``None`` or 0 for a continuous law.
    log_period : float
        Scope period (s).
    name : str
        Diagram name.
    """
    model = make_puma560_plant()
    controller = PDGravityController(model, kp, kd, gravity_compensation=gravity_compensation,
                                     period=_period(period))
    return build_joint_control_diagram(trajectory, controller, model_plant=model,
                                       perturbation=perturbation, log_period=log_period, name=name,
                                       controller_name="pd_gravity_controller")


def build_inverse_dynamics_diagram(trajectory: JointTrajectory, kp, kd, *, perturbation=None,
                                   period=None, log_period=1e-3,
                                   name="inverse_dynamics") -> JointControlDiagram:
    r"""Inverse dynamics (computed torque) on the Puma 560 (document 001, Fig. 3.1).

    .. math::

        u = \hat M(q)\,y + \hat n(q, \dot q), \qquad
        y = \ddot q_d + K_d(\dot q_d - \dot q) + K_p(q_d - q)

    with :math:`\hat M, \hat n` from the nominal model
    (:class:`~drake_robctl.controllers.InverseDynamicsController`).

    Parameters
    ----------
    trajectory : JointTrajectory
        Desired motion (``jtraj``).
    kp, kd : float or array_like
        Outer-loop gains [1/s²], [1/s].
    perturbation : PumaPerturbation or None
        Perturbation of the simulated robot (the uncertain Puma); the model stays nominal.
    period : float or None
        Controller sample period (s), ``None`` or 0 for a continuous law.
    log_period : float
        Scope period (s).
    name : str
        Diagram name.
    """
    model = make_puma560_plant()
    controller = InverseDynamicsController(model, kp, kd, period=_period(period))
    return build_joint_control_diagram(trajectory, controller, model_plant=model,
                                       perturbation=perturbation, log_period=log_period, name=name,
                                       controller_name="inverse_dynamics_controller")


def build_sliding_mode_diagram(trajectory: JointTrajectory, kp, kd, *, rho, P=1.0,
                               boundary_layer=0.0, perturbation=None, period=None,
                               log_period=1e-3, name="sliding_mode") -> JointControlDiagram:
    r"""Robust sliding-mode control on the Puma 560 (document 001, Fig. 4.1).

    .. math::

        u = \hat M(q)(\ddot q_d + K_d \dot{\tilde q} + K_p \tilde q + w) + \hat n(q, \dot q),
        \qquad w = \rho\,\frac{z}{\max(\lVert z \rVert, \varepsilon)},\quad z = D^T Q \xi

    (:class:`~drake_robctl.controllers.SlidingModeController`; its ``sliding_variable`` and
    ``lyapunov_value`` outputs are logged).

    Parameters
    ----------
    trajectory : JointTrajectory
        Desired motion.
    kp, kd : float or array_like
        Outer-loop gains [1/s²], [1/s].
    rho : float
        Robust gain ρ [rad/s²].
    P : float or array_like
        Right-hand side of the Lyapunov equation (scalar ``p`` = ``p·I``).
    boundary_layer : float
        ε ≥ 0 (0: pure switching).
    perturbation, period, log_period, name
        As :func:`build_inverse_dynamics_diagram`.
    """
    model = make_puma560_plant()
    controller = SlidingModeController(model, kp, kd, rho=rho, P=P, boundary_layer=boundary_layer,
                                       period=_period(period))
    return build_joint_control_diagram(trajectory, controller, model_plant=model,
                                       perturbation=perturbation, log_period=log_period, name=name,
                                       controller_name="sliding_mode_controller")


# ---------------------------------------------------------------------- controller insides (Figs. 3.2, 4.2)
def _outer_loop(builder, n, kp, kd, extra_inputs: int = 0):
    """ξ = x_d − x (``state_error``), y = q̈_d + [Kp Kd] ξ (+ more terms) (``outer_loop_sum``)."""
    negate = builder.AddNamedSystem("negate_state", Gain(-1.0, 2 * n))
    error = builder.AddNamedSystem("state_error", Adder(2, 2 * n))
    builder.Connect(negate.get_output_port(), error.get_input_port(1))
    pd = builder.AddNamedSystem("pd_gains", MatrixGain(np.hstack([kp, kd])))
    builder.Connect(error.get_output_port(), pd.get_input_port())
    y = builder.AddNamedSystem("outer_loop_sum", Adder(2 + extra_inputs, n))
    builder.Connect(pd.get_output_port(), y.get_input_port(1))
    builder.ExportInput(error.get_input_port(0), "desired_state")
    builder.ExportInput(y.get_input_port(0), "desired_acceleration")
    return negate, error, y


def _inner_loop(builder, model_plant, y, negate):
    """u = M̂(q) y + n̂(q, q̇): Drake's InverseDynamics on the model, then B⁻¹."""
    inverse_dynamics = builder.AddNamedSystem("inverse_dynamics", InverseDynamics(model_plant))
    builder.Connect(y.get_output_port(), inverse_dynamics.get_input_port_desired_acceleration())
    builder.ExportInput(inverse_dynamics.get_input_port_estimated_state(), "estimated_state")
    builder.ConnectInput("estimated_state", negate.get_input_port())
    B = model_plant.MakeActuationMatrix()
    tau = inverse_dynamics.get_output_port_generalized_force()
    if not np.array_equal(B, np.eye(B.shape[0])):
        to_actuation = builder.AddNamedSystem("actuation_map", MatrixGain(np.linalg.inv(B)))
        builder.Connect(tau, to_actuation.get_input_port())
        tau = to_actuation.get_output_port()
    builder.ExportOutput(tau, "actuation")


def build_inverse_dynamics_controller_diagram(model_plant, kp, kd) -> Diagram:
    r"""The inverse-dynamics controller drawn as its blocks (document 001, Fig. 3.2).

    .. math::

        \xi = x_d - x, \qquad y = \ddot q_d + [K_p\ K_d]\,\xi, \qquad
        u = \hat M(q)\,y + \hat n(q, \dot q)

    Blocks: ``negate_state`` and ``state_error`` (the Simulink sum x_d − x), ``pd_gains``
    (``MatrixGain`` [Kp Kd]), ``outer_loop_sum`` (+ q̈_d), ``inverse_dynamics`` (Drake's
    ``InverseDynamics`` of the model: one Newton-Euler pass with gravity and joint damping).
    Same law and ports as :class:`~drake_robctl.controllers.InverseDynamicsController`
    (continuous only).

    Parameters
    ----------
    model_plant : MultibodyPlant
        Finalized, fully actuated model (the returned diagram keeps a reference to it).
    kp, kd : float or array_like
        Outer-loop gains (scalar, diagonal or SPD matrix).

    Returns
    -------
    Diagram
        Inputs ``estimated_state``, ``desired_state``, ``desired_acceleration``; output
        ``actuation``.
    """
    n = validate_model_plant(model_plant)
    kp, kd = as_gain_matrix("kp", kp, n), as_gain_matrix("kd", kd, n)
    builder = DiagramBuilder()
    negate, _, y = _outer_loop(builder, n, kp, kd)
    _inner_loop(builder, model_plant, y, negate)
    diagram = builder.Build()
    diagram.set_name("inverse_dynamics_controller")
    diagram._model_plant = model_plant   # Drake's InverseDynamics does not keep its plant alive
    return diagram


def build_sliding_mode_controller_diagram(model_plant, kp, kd, *, rho, P=1.0,
                                          boundary_layer=0.0) -> Diagram:
    r"""The sliding-mode controller drawn as its blocks, robust compensation included (Fig. 4.2).

    .. math::

        \xi = x_d - x,\quad z = D^T Q \xi,\quad
        w = \begin{cases} \rho\, z/\lVert z \rVert & \lVert z \rVert \ge \varepsilon \\
                          \rho\, z/\varepsilon & \lVert z \rVert < \varepsilon \end{cases},\quad
        y = \ddot q_d + [K_p\ K_d]\,\xi + w,\quad u = \hat M(q)\,y + \hat n(q, \dot q)

    Blocks: the inverse-dynamics blocks of :func:`build_inverse_dynamics_controller_diagram`
    plus ``sliding_variable`` (``MatrixGain`` DᵀQ, Q from
    :func:`~drake_robctl.controllers.sliding_mode_lyapunov_matrix`), ``robust_compensation``
    (:class:`~drake_robctl.controllers.sliding_mode_blocks.RobustCompensation`, w(z); w = 0 at
    z = 0 when ε = 0) and ``lyapunov_function``
    (:class:`~drake_robctl.controllers.sliding_mode_blocks.QuadraticForm`, V = ξᵀQξ).  Same
    law and ports as :class:`~drake_robctl.controllers.SlidingModeController` (continuous
    only).

    Parameters
    ----------
    model_plant : MultibodyPlant
        Finalized, fully actuated model (the returned diagram keeps a reference to it).
    kp, kd : float or array_like
        Outer-loop gains.
    rho : float
        Robust gain ρ > 0.
    P : float or array_like
        Lyapunov right-hand side (scalar ``p`` = ``p·I``).
    boundary_layer : float
        ε ≥ 0.

    Returns
    -------
    Diagram
        Inputs ``estimated_state``, ``desired_state``, ``desired_acceleration``; outputs
        ``actuation``, ``sliding_variable``, ``lyapunov_value``.
    """
    n = validate_model_plant(model_plant)
    kp, kd = as_gain_matrix("kp", kp, n), as_gain_matrix("kd", kd, n)
    Q = sliding_mode_lyapunov_matrix(kp, kd, as_gain_matrix("P", P, 2 * n))

    builder = DiagramBuilder()
    negate, error, y = _outer_loop(builder, n, kp, kd, extra_inputs=1)
    sliding = builder.AddNamedSystem("sliding_variable", MatrixGain(Q[n:, :]))
    builder.Connect(error.get_output_port(), sliding.get_input_port())
    robust = builder.AddNamedSystem("robust_compensation", RobustCompensation(n, rho, boundary_layer))
    builder.Connect(sliding.get_output_port(), robust.get_input_port())
    builder.Connect(robust.get_output_port(), y.get_input_port(2))
    lyapunov = builder.AddNamedSystem("lyapunov_function", QuadraticForm(Q))
    builder.Connect(error.get_output_port(), lyapunov.get_input_port())
    _inner_loop(builder, model_plant, y, negate)
    builder.ExportOutput(sliding.get_output_port(), "sliding_variable")
    builder.ExportOutput(lyapunov.get_output_port(), "lyapunov_value")
    diagram = builder.Build()
    diagram.set_name("sliding_mode_controller")
    diagram._model_plant = model_plant   # Drake's InverseDynamics does not keep its plant alive
    return diagram


# ---------------------------------------------------------------------- simulation
@dataclass(frozen=True)
class JointControlRun:
    """Logged signals of a joint-control run, time-major (N samples).

    Attributes
    ----------
    t : (N,) array
        Sample times (s), uniform with the scopes' period.
    q, v : (N, 6) arrays
        Joint positions (rad) and velocities (rad/s).
    q_desired, v_desired : (N, 6) arrays
        Desired positions and velocities.
    actuation : (N, 6) array
        Joint torques (N·m).
    sliding_variable : (N, 6) array or None
        z (sliding mode only).
    lyapunov_value : (N,) array or None
        V = ξᵀQξ (sliding mode only).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    q_desired: np.ndarray
    v_desired: np.ndarray
    actuation: np.ndarray
    sliding_variable: np.ndarray | None = None
    lyapunov_value: np.ndarray | None = None

    @property
    def error(self) -> np.ndarray:
        """Position error q̃ = q_d − q, (N, 6) (rad)."""
        return self.q_desired - self.q

    @property
    def velocity_error(self) -> np.ndarray:
        """Velocity error q̃̇ = q̇_d − q̇, (N, 6) (rad/s)."""
        return self.v_desired - self.v


def simulate_joint_control(system: JointControlDiagram, duration: float, *, initial_state=None,
                           settings: SimulationSettings = SimulationSettings()) -> JointControlRun:
    """Simulate a :class:`JointControlDiagram` for ``duration`` s and return its logs.

    Parameters
    ----------
    system : JointControlDiagram
    duration : float
        Simulated time (s), > 0.
    initial_state : array_like (12,), optional
        ``[q; q̇]`` of the robot at t = 0; default: on the trajectory, ``[q_d(0); q̇_d(0)]``.
        A sampled controller's held torque starts at its law's value at this state
        (bumpless start), not at zero.
    settings : SimulationSettings
        Integrator and divergence guards (:func:`~drake_robctl.simulation.simulate`).

    Returns
    -------
    JointControlRun

    Raises
    ------
    SimulationDivergedError
        If the run diverges (the error says when).
    """
    n = system.plant.num_positions()
    if initial_state is None:
        q0, v0, _ = system.trajectory.sample(0.0)
        initial_state = np.concatenate([q0, v0])
    x0 = as_vector("initial_state", initial_state, 2 * n)
    context = system.diagram.CreateDefaultContext()
    system.plant.SetPositionsAndVelocities(system.plant.GetMyMutableContextFromRoot(context), x0)
    if context.num_discrete_state_groups():
        # Bumpless start of a sampled controller: its zero-order hold starts at the law's value
        # at the initial state (as if it had been running), not at zero torque.
        context.SetDiscreteState(system.diagram.EvalUniquePeriodicDiscreteUpdate(context))
    simulator = simulate(system.diagram, duration, context=context, settings=settings)
    root = simulator.get_context()

    def log(sink):
        data = sink.FindLog(root)
        return data.sample_times().copy(), data.data().T.copy()

    t, x = log(system.state_log)
    _, xd = log(system.desired_state_log)
    _, u = log(system.actuation_log)
    z = log(system.sliding_variable_log)[1] if system.sliding_variable_log is not None else None
    V = log(system.lyapunov_log)[1][:, 0] if system.lyapunov_log is not None else None
    return JointControlRun(t, x[:, :n], x[:, n:], xd[:, :n], xd[:, n:], u, z, V)


# ---------------------------------------------------------------------- metrics
def settling_time(t, error, threshold: float = 1e-3) -> float:
    r"""Last time the largest joint error exceeds ``threshold``.

    .. math::

        t_s = \max\{\, t_k : \lVert \tilde q(t_k) \rVert_\infty > \text{threshold} \,\}

    Returns ``t[0]`` if the error never exceeds the threshold and NaN if it still exceeds
    it at the last sample (the run has not settled).

    Parameters
    ----------
    t : (N,) array
        Sample times (s).
    error : (N, n) array
        Joint errors (rad).
    threshold : float
        Error bound (rad), > 0.
    """
    threshold = check_positive("threshold", threshold)
    outside = np.abs(np.asarray(error)).max(axis=1) > threshold
    if not outside.any():
        return float(t[0])
    if outside[-1]:
        return float("nan")
    return float(t[np.flatnonzero(outside)[-1]])


def torque_total_variation(t, actuation) -> float:
    r"""Mean total variation of the torque per second, the chattering measure.

    .. math::

        TV = \frac{1}{t_{N-1} - t_0} \sum_{k=0}^{N-2} \sum_{j} \lvert u_{j,k+1} - u_{j,k} \rvert
        \quad [\mathrm{N\,m/s}]

    ``t`` must be a uniform log (the scopes' period) so that runs compare.
    """
    u = np.asarray(actuation)
    return float(np.abs(np.diff(u, axis=0)).sum() / (t[-1] - t[0]))


def tracking_metrics(t, q_desired, q, actuation, *, threshold: float = 1e-3) -> dict[str, float]:
    """The joint-control metrics of chapters 2-4 (:data:`JOINT_METRICS`).

    Parameters
    ----------
    t : (N,) array
        Uniform sample times (s).
    q_desired, q : (N, 6) arrays
        Desired and actual joint positions (rad).
    actuation : (N, 6) array
        Joint torques (N·m).
    threshold : float
        Settling bound (rad) on the largest joint error.

    Returns
    -------
    dict
        ``final_error_norm`` ‖q̃(T)‖₂ (rad); ``max_error`` max over time and joints of |q̃|
        (rad); ``settling_time`` (s, :func:`settling_time`, measured from t = 0, NaN if not
        settled); ``steady_state_error_j1`` .. ``_j6`` q̃_j(T) (rad, signed); ``max_torque``
        max |u| (N·m); ``torque_total_variation`` (N·m/s, :func:`torque_total_variation`).
    """
    error = np.asarray(q_desired) - np.asarray(q)
    metrics = {
        "final_error_norm": float(np.linalg.norm(error[-1])),
        "max_error": float(np.abs(error).max()),
        "settling_time": settling_time(t, error, threshold),
    }
    metrics |= {f"steady_state_error_j{j + 1}": float(e) for j, e in enumerate(error[-1])}
    metrics["max_torque"] = float(np.abs(actuation).max())
    metrics["torque_total_variation"] = torque_total_variation(t, actuation)
    return metrics


def pd_gravity_lyapunov(plant, q, v, q_desired, kp) -> np.ndarray:
    r"""The PD + gravity Lyapunov function along logged states (document 001, §2.1).

    .. math::

        V = \tfrac12 \dot q^T M(q)\, \dot q + \tfrac12 \tilde q^T K_p \tilde q,
        \qquad \dot V = -\dot q^T (D + K_d)\, \dot q \le 0 \ \text{for constant } q_d

    Parameters
    ----------
    plant : MultibodyPlant
        The robot whose mass matrix M(q) is used (the simulated one).
    q, v, q_desired : (N, n) arrays
        Logged positions, velocities and desired positions.
    kp : float or array_like
        The controller's proportional gain.

    Returns
    -------
    (N,) array
        V at each sample (J).
    """
    n = plant.num_positions()
    kp = as_gain_matrix("kp", kp, n)
    context = plant.CreateDefaultContext()
    V = np.empty(len(q))
    for k, (qk, vk, qdk) in enumerate(zip(q, v, q_desired)):
        plant.SetPositions(context, qk)
        e = qdk - qk
        V[k] = 0.5 * vk @ plant.CalcMassMatrix(context) @ vk + 0.5 * e @ kp @ e
    return V


def lyapunov_max_increase(V) -> float:
    r"""Largest step increase of V relative to its first value: :math:`\max_k (V_{k+1} - V_k) / V_0`.

    Negative when V decreases at every step.  NaN for fewer than two samples or V_0 = 0.
    """
    V = np.asarray(V, dtype=float)
    if V.size < 2 or V[0] == 0.0:
        return float("nan")
    return float(np.diff(V).max() / V[0])


def lyapunov_increase_outside_layer(V, z_norm, threshold: float) -> float:
    r"""Largest step increase of V over steps that stay outside a layer, relative to V_0.

    .. math::

        \max \{\, (V_{k+1} - V_k)/V_0 \;:\; \lVert z_k \rVert > \theta,\ \lVert z_{k+1} \rVert > \theta \,\}

    Negative when V decreases at every step outside the layer; NaN if no step is outside.

    Parameters
    ----------
    V : (N,) array
        Lyapunov values ξᵀQξ.
    z_norm : (N,) array
        ‖z‖ at the same samples.
    threshold : float
        Layer width θ ≥ 0 (the boundary layer ε, or the sampled law's switching band).
    """
    V, z_norm = np.asarray(V, dtype=float), np.asarray(z_norm, dtype=float)
    threshold = check_positive("threshold", threshold, allow_zero=True)
    outside = (z_norm[:-1] > threshold) & (z_norm[1:] > threshold)
    if not outside.any() or V[0] == 0.0:
        return float("nan")
    return float(np.diff(V)[outside].max() / V[0])


def gravity_fixed_point(model_plant, q_desired, kp, gravity_compensation: float, *,
                        plant=None) -> np.ndarray:
    r"""Steady-state error of PD + partial gravity compensation (document 001, §2.5.4).

    At rest (q̇ = 0, so no friction) the law :math:`u = \gamma \hat g(q) + K_p \tilde q`
    balances the robot's gravity, :math:`u = g(q)`; with :math:`q = q_d - \tilde q`

    .. math::

        K_p \tilde q = g(q_d - \tilde q) - \gamma\, \hat g(q_d - \tilde q),

    which for a robot equal to its model is :math:`K_p \tilde q = (1 - \gamma)\, g(q_d - \tilde q)`.
    Solved with ``scipy.optimize.fsolve`` from :math:`\tilde q = 0`.

    Parameters
    ----------
    model_plant : MultibodyPlant
        The controller's model (:math:`\hat g`).
    q_desired : array_like (n,)
        Desired (held) configuration.
    kp : float or array_like
        Proportional gain.
    gravity_compensation : float
        Compensated fraction γ in [0, 2].
    plant : MultibodyPlant, optional
        The robot (:math:`g`); default ``model_plant``.

    Returns
    -------
    (n,) array
        q̃ at the fixed point (rad).

    Raises
    ------
    RuntimeError
        If ``fsolve`` does not converge.
    """
    from scipy.optimize import fsolve

    n = validate_model_plant(model_plant)
    q_desired = as_vector("q_desired", q_desired, n)
    kp = as_gain_matrix("kp", kp, n)
    gamma = check_in_range("gravity_compensation", gravity_compensation, 0.0, 2.0)
    robot = model_plant if plant is None else plant
    validate_model_plant(robot, "plant")
    model_context, robot_context = model_plant.CreateDefaultContext(), robot.CreateDefaultContext()

    def holding_torque(system, context, q):                      # g(q) = -τ_g(q)
        system.SetPositions(context, q)
        return -system.CalcGravityGeneralizedForces(context)

    def residual(e):
        q = q_desired - e
        return kp @ e - holding_torque(robot, robot_context, q) + gamma * holding_torque(
            model_plant, model_context, q)

    e, _, ier, message = fsolve(residual, np.zeros(n), xtol=1e-13, full_output=True)
    if ier != 1 and np.abs(residual(e)).max() > 1e-9 * max(1.0, np.abs(kp).max()):
        raise RuntimeError(f"gravity fixed point not found: {message}")
    return e
