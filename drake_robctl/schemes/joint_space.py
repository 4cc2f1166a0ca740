r"""The joint-space control loop of the Puma report (document 001, Figs. 2.2-2.3, 3.1, 4.1).

Document 001 draws every joint-space controller the same way::

    trajectory ──q_d, q̇_d (, q̈_d)──► controller ──u──► Puma 560 ──┬──► scopes
                                        ▲                         │
                                        └────────── q, q̇ ─────────┘

:func:`joint_control_loop` builds that loop around any controller, blocks added and connected
in the order of the figure, every block named so that the rendered picture reads like the
Simulink one:

* ``joint_trajectory`` (role ``"trajectory"``): a
  :class:`~drake_robctl.planners.JointTrajectorySource`;
* the controller (role ``"controller"``: ``pd_gravity_controller``,
  ``inverse_dynamics_controller`` or ``sliding_mode_controller``), whose belief is a
  *separate* model plant (default the nominal Puma,
  :func:`~drake_robctl.plants.puma560.make_puma560_plant`);
* ``puma560``: the simulated robot, nominal or perturbed
  (:func:`~drake_robctl.plants.puma560.link2_perturbation`);
* scopes: ``state`` (q, q̇), ``desired_state`` (q_d, q̇_d), ``actuation`` (u) and, when the
  controller has them, ``sliding_variable`` (z) and ``lyapunov_value`` (V = ξᵀQξ).

:func:`pd_gravity_loop` (Figs. 2.2-2.3), :func:`inverse_dynamics_loop` (Fig. 3.1) and
:func:`sliding_mode_loop` (Fig. 4.1) are that loop with the library's leaf controllers.
The scheme starts with the robot on the trajectory and a sampled controller's held torque
at its law's value (:attr:`~drake_robctl.schemes.Scheme.initialize`);
:func:`initial_context` starts it elsewhere.  The ``default_*`` functions build the figures
with the report's settings (the catalog's pictures).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Context

from ..controllers import InverseDynamicsController, PDGravityController, SlidingModeController
from ..planners import JointTrajectory
from ..planners.puma_report_paths import chapter1_trajectory, chapter3_trajectory
from ..plants.puma560 import PumaPerturbation, link2_perturbation, make_puma560_plant
from ..validation import as_vector
from .controller_insides import sliding_mode_controller_blocks
from .scheme import Logs, Scheme, SchemeAssembly

__all__ = [
    "add_joint_loop", "joint_control_loop", "pd_gravity_loop", "inverse_dynamics_loop", "sliding_mode_loop",
    "initial_context", "joint_signals", "default_pd_gravity_linear", "default_pd_gravity_circular",
    "default_inverse_dynamics", "default_sliding_mode",
]

#: Optional controller outputs that the loop logs when the controller has them.
_OPTIONAL_SCOPES = ("sliding_variable", "lyapunov_value")


def _start(plant, controller, context: Context, initial_state: np.ndarray) -> None:
    """Robot at ``initial_state``; a sampled controller's hold at its law's value there."""
    plant.SetPositionsAndVelocities(plant.GetMyMutableContextFromRoot(context), initial_state)
    controller_context = controller.GetMyMutableContextFromRoot(context)
    if controller_context.num_discrete_state_groups():
        # Bumpless start: the zero-order hold starts at the law's value at the initial state
        # (as if the controller had been running), not at zero torque.
        controller_context.SetDiscreteState(
            controller.EvalUniquePeriodicDiscreteUpdate(controller_context))


def add_joint_loop(scheme: SchemeAssembly, trajectory: JointTrajectory, controller, plant, *,
                   log_period: float | None, source_name: str = "joint_trajectory",
                   controller_name: str | None = None):
    """Add the trajectory → controller → Puma 560 loop to ``scheme`` (the one place it is wired).

    Blocks ``"trajectory"`` (a :class:`~drake_robctl.planners.JointTrajectorySource`, named
    ``source_name``), ``"controller"`` and the plant ``"puma560"``; the controller gets
    ``desired_state`` (and ``desired_acceleration`` when it has that input) from the source and
    ``estimated_state`` from the plant, whose actuation it drives.  With a ``log_period``, the
    scopes ``state``, ``desired_state``, ``actuation`` and the controller's optional
    ``sliding_variable`` / ``lyapunov_value``.  Builders that add blocks of their own (a
    feed-forward, another scope) call this, then add them, then build.

    Returns
    -------
    tuple
        ``(source, controller, plant)`` as added.
    """
    if not isinstance(trajectory, JointTrajectory) or trajectory.n != 6:
        raise ValueError("trajectory must be a JointTrajectory of the 6 Puma joints")
    for port in ("estimated_state", "desired_state"):
        if not controller.HasInputPort(port):
            raise ValueError(f"controller must have an input port {port!r}")
    if not controller.HasOutputPort("actuation"):
        raise ValueError("controller must have an output port 'actuation'")
    # Trajectory generator (the report's jtraj / chapter 1 block).
    source = scheme.add("trajectory", trajectory.to_source(), name=source_name)
    # Controller.
    controller = scheme.add("controller", controller, name=controller_name or controller.get_name())
    scheme.connect(source.get_output_port_desired_state(), controller.GetInputPort("desired_state"))
    if controller.HasInputPort("desired_acceleration"):
        scheme.connect(source.get_output_port_desired_acceleration(),
                       controller.GetInputPort("desired_acceleration"))
    # Robot, and the state feedback.
    plant = scheme.add_plant("puma560", plant)
    scheme.connect(controller.GetOutputPort("actuation"), plant.get_actuation_input_port())
    scheme.connect(plant.get_state_output_port(), controller.GetInputPort("estimated_state"))
    # Scopes.
    if log_period is not None:
        scheme.scope("state", plant.get_state_output_port(), log_period)
        scheme.scope("desired_state", source.get_output_port_desired_state(), log_period)
        scheme.scope("actuation", controller.GetOutputPort("actuation"), log_period)
        for signal in _OPTIONAL_SCOPES:
            if controller.HasOutputPort(signal):
                scheme.scope(signal, controller.GetOutputPort(signal), log_period)
    return source, controller, plant


def joint_control_loop(trajectory: JointTrajectory, controller, *, model_plant,
                       perturbation: PumaPerturbation | None = None, time_step: float = 0.0,
                       log_period: float | None = 1e-3, name: str = "joint_control",
                       controller_name: str | None = None) -> Scheme:
    r"""The joint-space control loop of document 001 (Figs. 2.2-2.3, 3.1, 4.1).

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
        The controller's model (kept alive by the returned scheme).
    perturbation : PumaPerturbation or None
        Perturbation of the simulated robot (``None``: nominal).
    time_step : float
        Time step of the simulated robot (s): 0 for the continuous plant, > 0 for a discrete one.
    log_period : float or None
        Sample period of the scopes (s), > 0 (uniform logs); ``None`` for no scopes.
    name : str
        Name of the diagram.
    controller_name : str, optional
        Block name of the controller (default: the controller's own name).

    Returns
    -------
    Scheme
        Blocks ``"trajectory"``, ``"controller"``, ``"puma560"``; plant ``"puma560"``; scopes
        ``state``, ``desired_state``, ``actuation`` (and ``sliding_variable``,
        ``lyapunov_value``); ``info``: ``trajectory``, ``log_period``, ``initial_state``
        (``[q_d(0); q̇_d(0)]``, where :attr:`~Scheme.initialize` puts the robot).

    Raises
    ------
    ValueError
        If ``trajectory`` is not a 6-joint :class:`JointTrajectory`, ``log_period`` is not
        > 0, or ``controller`` lacks a required port.
    """
    scheme = SchemeAssembly(name)
    scheme.keep(model_plant)
    _, controller, plant = add_joint_loop(
        scheme, trajectory, controller,
        make_puma560_plant(time_step, perturbation=perturbation),
        log_period=log_period, controller_name=controller_name)
    q0, v0, _ = trajectory.sample(0.0)
    x0 = np.concatenate([q0, v0])
    return scheme.build(initialize=lambda context: _start(plant, controller, context, x0),
                        info={"trajectory": trajectory, "log_period": log_period,
                              "initial_state": x0})


def initial_context(scheme: Scheme, initial_state=None) -> Context:
    """A root context of a :func:`joint_control_loop` scheme with the robot at ``initial_state``.

    Parameters
    ----------
    scheme : Scheme
        Built by :func:`joint_control_loop` (or one of the loops below).
    initial_state : array_like (12,), optional
        ``[q; q̇]`` of the robot at t = 0; default: on the trajectory, ``[q_d(0); q̇_d(0)]``.
        A sampled controller's held torque starts at its law's value at this state
        (bumpless start), not at zero.

    Returns
    -------
    Context
        Pass it to :func:`~drake_robctl.schemes.simulate_scheme` (``context=``).
    """
    if initial_state is None:
        return scheme.create_context()
    plant = scheme.plants["puma560"]
    x0 = as_vector("initial_state", initial_state, 2 * plant.num_positions())
    context = scheme.diagram.CreateDefaultContext()
    _start(plant, scheme.blocks["controller"], context, x0)
    return context


def joint_signals(logs: Logs) -> dict:
    """The joint signals in the logs of a :func:`joint_control_loop` run, time-major.

    Parameters
    ----------
    logs : Logs
        What :func:`~drake_robctl.schemes.simulate_scheme` returned for the scheme.

    Returns
    -------
    dict
        ``t`` (s); ``q``, ``v``, ``q_desired``, ``v_desired``, ``error`` (q_d − q),
        ``actuation``; and ``sliding_variable`` / ``lyapunov_value`` (a 1-D array) when logged.
    """
    q, v = np.split(logs.state, 2, axis=1)
    q_desired, v_desired = np.split(logs.desired_state, 2, axis=1)
    signals = {"t": logs.time("state"), "q": q, "v": v, "q_desired": q_desired,
               "v_desired": v_desired, "error": q_desired - q, "actuation": logs.actuation}
    if "sliding_variable" in logs:
        signals["sliding_variable"] = logs.sliding_variable
    if "lyapunov_value" in logs:
        signals["lyapunov_value"] = logs.lyapunov_value[:, 0]
    return signals


def _period(period):
    return None if period is None or period == 0.0 else period


def _default_model(model_plant):
    return make_puma560_plant() if model_plant is None else model_plant


def pd_gravity_loop(trajectory: JointTrajectory, kp, kd, *, gravity_compensation: float = 1.0,
                    model_plant=None, perturbation: PumaPerturbation | None = None,
                    period: float | None = None, time_step: float = 0.0,
                    log_period: float | None = 1e-2, name: str = "pd_gravity") -> Scheme:
    r"""PD + gravity compensation on the Puma 560 (document 001, Figs. 2.2-2.3).

    .. math::

        u = \gamma\,\hat g(q) + K_p (q_d - q) - K_d \dot q

    with :math:`\hat g` from the model (:class:`~drake_robctl.controllers.PDGravityController`).

    Parameters
    ----------
    trajectory : JointTrajectory
        Desired motion (the chapter 1 line or circle).
    kp, kd : float or array_like
        Gains (scalar = ``k·I``) [N·m/rad], [N·m·s/rad].
    gravity_compensation : float
        Compensated fraction γ of the model's gravity.
    model_plant : MultibodyPlant, optional
        The controller's model (default: the nominal Puma).
    perturbation : PumaPerturbation or None
        Perturbation of the simulated robot; the controller's model stays as given.
    period : float or None
        Sample period of the controller (s), ``None`` or 0 for a continuous law.
    time_step, log_period, name
        As :func:`joint_control_loop`.

    Returns
    -------
    Scheme
        As :func:`joint_control_loop`; ``info`` adds ``kp``, ``kd``, ``gravity_compensation``,
        ``period``.
    """
    model = _default_model(model_plant)
    controller = PDGravityController(model, kp, kd, gravity_compensation=gravity_compensation,
                                     period=_period(period))
    scheme = joint_control_loop(trajectory, controller, model_plant=model,
                                perturbation=perturbation, time_step=time_step,
                                log_period=log_period, name=name,
                                controller_name="pd_gravity_controller")
    scheme.info |= {"kp": kp, "kd": kd, "gravity_compensation": gravity_compensation,
                    "period": period}
    return scheme


def inverse_dynamics_loop(trajectory: JointTrajectory, kp, kd, *, model_plant=None,
                          perturbation: PumaPerturbation | None = None,
                          period: float | None = None, time_step: float = 0.0,
                          log_period: float | None = 1e-3,
                          name: str = "inverse_dynamics") -> Scheme:
    r"""Inverse dynamics (computed torque) on the Puma 560 (document 001, Fig. 3.1).

    .. math::

        u = \hat M(q)\,y + \hat n(q, \dot q), \qquad
        y = \ddot q_d + K_d(\dot q_d - \dot q) + K_p(q_d - q)

    with :math:`\hat M, \hat n` from the model
    (:class:`~drake_robctl.controllers.InverseDynamicsController`).

    Parameters
    ----------
    trajectory : JointTrajectory
        Desired motion (``jtraj``).
    kp, kd : float or array_like
        Outer-loop gains [1/s²], [1/s].
    model_plant : MultibodyPlant, optional
        The controller's model (default: the nominal Puma).
    perturbation : PumaPerturbation or None
        Perturbation of the simulated robot (the uncertain Puma); the model stays as given.
    period : float or None
        Controller sample period (s), ``None`` or 0 for a continuous law.
    time_step, log_period, name
        As :func:`joint_control_loop`.

    Returns
    -------
    Scheme
        As :func:`joint_control_loop`; ``info`` adds ``kp``, ``kd``, ``period``.
    """
    model = _default_model(model_plant)
    controller = InverseDynamicsController(model, kp, kd, period=_period(period))
    scheme = joint_control_loop(trajectory, controller, model_plant=model,
                                perturbation=perturbation, time_step=time_step,
                                log_period=log_period, name=name,
                                controller_name="inverse_dynamics_controller")
    scheme.info |= {"kp": kp, "kd": kd, "period": period}
    return scheme


def sliding_mode_loop(trajectory: JointTrajectory, kp, kd, *, rho: float, P=1.0,
                      boundary_layer: float = 0.0, model_plant=None,
                      perturbation: PumaPerturbation | None = None, period: float | None = None,
                      time_step: float = 0.0, log_period: float | None = 1e-3,
                      name: str = "sliding_mode", realization: str = "leaf") -> Scheme:
    r"""Robust sliding-mode control on the Puma 560 (document 001, Fig. 4.1).

    .. math::

        u = \hat M(q)(\ddot q_d + K_d \dot{\tilde q} + K_p \tilde q + w) + \hat n(q, \dot q),
        \qquad w = \rho\,\frac{z}{\max(\lVert z \rVert, \varepsilon)},\quad z = D^T Q \xi

    (:class:`~drake_robctl.controllers.SlidingModeController`, or the same law drawn as the
    blocks of Fig. 4.2; its ``sliding_variable`` and ``lyapunov_value`` outputs are logged).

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
    model_plant, perturbation, period, time_step, log_period, name
        As :func:`inverse_dynamics_loop`.
    realization : {"leaf", "blocks"}
        The controller block: ``"leaf"``, the Python leaf system
        :class:`~drake_robctl.controllers.SlidingModeController`; ``"blocks"``, the diagram of
        Drake blocks of
        :func:`~drake_robctl.schemes.controller_insides.sliding_mode_controller_blocks`
        (Fig. 4.2), the same law evaluated in C++ (only the logged V in Python), sampled
        through its ``sample_and_hold``.  Same ports and, up to round-off, the same run.

    Returns
    -------
    Scheme
        As :func:`joint_control_loop`; ``info`` adds ``kp``, ``kd``, ``rho``, ``P``,
        ``boundary_layer``, ``period``, ``realization``.

    Raises
    ------
    ValueError
        If ``realization`` is not ``"leaf"`` or ``"blocks"`` (and as the controller).
    """
    model = _default_model(model_plant)
    law = dict(rho=rho, P=P, boundary_layer=boundary_layer, period=_period(period))
    if realization == "leaf":
        controller = SlidingModeController(model, kp, kd, **law)
    elif realization == "blocks":
        controller = sliding_mode_controller_blocks(model, kp, kd, **law).diagram
    else:
        raise ValueError(f"realization must be 'leaf' or 'blocks', got {realization!r}")
    scheme = joint_control_loop(trajectory, controller, model_plant=model,
                                perturbation=perturbation, time_step=time_step,
                                log_period=log_period, name=name,
                                controller_name="sliding_mode_controller")
    scheme.info |= {"kp": kp, "kd": kd, "rho": rho, "P": P, "boundary_layer": boundary_layer,
                    "period": period, "realization": realization}
    return scheme


# ---------------------------------------------------------------------- the report's settings
def default_pd_gravity_linear() -> Scheme:
    """Document 001 §2.2 (Simulink "Scheme Linear trajectory"): PD + gravity (Kp = 100 I,
    Kd = 40 I) tracking the chapter 1 straight segment (q5 = π/4, 10 s)."""
    return pd_gravity_loop(chapter1_trajectory("line"), 100.0, 40.0, name="pd_gravity_linear")


def default_pd_gravity_circular() -> Scheme:
    """Document 001 §2.3 (Simulink "Scheme Circular trajectory"): PD + gravity (Kp = 100 I,
    Kd = 40 I) tracking the chapter 1 circle (q5 = π/4, 10 s)."""
    return pd_gravity_loop(chapter1_trajectory("circle"), 100.0, 40.0, name="pd_gravity_circular")


def default_inverse_dynamics() -> Scheme:
    """Document 001 Fig. 3.1: inverse dynamics (Kp = 400 I, Kd = 20 I) of the uncertain Puma
    (link 2 +20 % mass, +30 % inertia) along the chapter 3 jtraj."""
    scheme = inverse_dynamics_loop(chapter3_trajectory(), 400.0, 20.0,
                                   perturbation=link2_perturbation(1.2, 1.3))
    scheme.retitle("joint_trajectory", "jtraj")  # the figure's name of the chapter 3 move
    return scheme


def default_sliding_mode() -> Scheme:
    """Document 001 Fig. 4.1: sliding mode (Kp = 400 I, Kd = 20 I, ρ = 1, P = I, sampled at
    1 ms) of the uncertain Puma along the chapter 3 jtraj, with scopes of z and V."""
    scheme = sliding_mode_loop(chapter3_trajectory(), 400.0, 20.0, rho=1.0, P=1.0,
                               perturbation=link2_perturbation(1.2, 1.3), period=1e-3)
    scheme.retitle("joint_trajectory", "jtraj")
    return scheme
