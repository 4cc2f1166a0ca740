"""SISO servomechanism with P-D control and disturbance observer as a Drake diagram (Fig. 3).

Gorez & Galardini (1991), document 003, Fig. 3.  Blocks, in the order of the figure:

.. code-block:: text

    desired_trajectory ──► pd_controller ──a──► final_control_element (M̂) ──► actuation_sum ──► servo plant
                              ▲      │                                            ▲               │  ▲
                              │      └──a──► disturbance_observer ──M̂·ωr·r───────┘               │  │
                              └──────────────────────────── [q, q̇] ◄───────────────────────────────┘  │
                                                                          load_torque (−τ_L) ─────────┘

The P-D controller is Drake's :class:`~pydrake.systems.controllers.PidController` with
:math:`K_p = \\omega_n^2`, :math:`K_i = 0`, :math:`K_d = 2\\zeta\\omega_n` (acceleration units,
eq. 6), so the applied torque is

.. math::

    a = \\omega_n^2 (q_d - q) + 2\\zeta\\omega_n(\\dot q_d - \\dot q)\\;[+\\,\\ddot q_d],\\qquad
    \\dot v = a,\\qquad r = v - \\dot q,\\qquad \\tau = \\hat M\\,(a + \\omega_r r),

on the plant :math:`M\\ddot q + B\\dot q + Kq = \\tau - \\tau_L`.  Without the observer the
torque is :math:`\\hat M a`, and a constant load leaves the position error
:math:`\\tau_L/(\\hat M\\omega_n^2 + K)`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.polynomial import Polynomial
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import PidController
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, Gain, TrajectorySource, VectorLogSink
from pydrake.trajectories import PiecewisePolynomial

from drake_robctl.observers.disturbance_observer import DisturbanceObserver
from drake_robctl.plants.servo import make_servo_plant
from drake_robctl.validation import check_finite, check_positive

__all__ = [
    "SisoDobDiagram",
    "rest_to_rest_trajectory",
    "build_siso_dob_diagram",
    "simulate_siso_dob",
    "run_siso_step_load",
]


@dataclass
class SisoDobDiagram:
    """Handles to the SISO disturbance-observer diagram and its blocks.

    Attributes
    ----------
    diagram : Diagram
        The built diagram (no exported ports; everything is inside).
    plant : MultibodyPlant
        The servo plant (state ``[q, q̇]``).
    controller : PidController
        The P-D controller (its output is the basic control variable :math:`a`).
    observer : DisturbanceObserver or None
        The observer, ``None`` when built ``with_observer=False``.
    state_log, desired_state_log, actuation_log : VectorLogSink
        Loggers of ``[q, q̇]``, ``[q_d, q̇_d]`` and the motor torque.
    disturbance_estimate_log : VectorLogSink or None
        Logger of :math:`\\hat M\\omega_r r` (``None`` without observer).
    inertia_estimate, omega_n, zeta, omega_r : float
        The design parameters the diagram was built with.
    """

    diagram: Diagram
    plant: MultibodyPlant
    controller: PidController
    observer: DisturbanceObserver | None
    state_log: VectorLogSink
    desired_state_log: VectorLogSink
    actuation_log: VectorLogSink
    disturbance_estimate_log: VectorLogSink | None
    inertia_estimate: float
    omega_n: float
    zeta: float
    omega_r: float


def rest_to_rest_trajectory(q_start: float, q_end: float, t_start: float, duration: float,
                            t_final: float) -> PiecewisePolynomial:
    """Quintic rest-to-rest move (zero velocity and acceleration at both ends).

    .. math::

        q_d(t) = q_0 + (q_1 - q_0)(10\\tau^3 - 15\\tau^4 + 6\\tau^5),\\quad
        \\tau = (t - t_0)/T \\in [0, 1],

    constant before :math:`t_0` and after :math:`t_0 + T` up to ``t_final``.

    Raises
    ------
    ValueError
        If ``t_start`` < 0, ``duration`` <= 0 or ``t_final`` <= ``t_start + duration``.
    """
    check_finite("q_start", q_start)
    check_finite("q_end", q_end)
    t_start = check_positive("t_start", t_start, allow_zero=True)
    duration = check_positive("duration", duration)
    if not t_final > t_start + duration:
        raise ValueError(f"t_final must be > t_start + duration = {t_start + duration:g}, "
                         f"got {t_final!r}")
    d, T = float(q_end) - float(q_start), duration
    move = Polynomial([float(q_start), 0.0, 0.0, 10.0 * d / T ** 3, -15.0 * d / T ** 4,
                       6.0 * d / T ** 5])
    segments, breaks = [move, Polynomial([float(q_end)])], [t_start, t_start + T, t_final]
    if t_start > 0.0:
        segments.insert(0, Polynomial([float(q_start)]))
        breaks.insert(0, 0.0)
    return PiecewisePolynomial(segments, breaks)


def build_siso_dob_diagram(inertia: float, omega_n: float, zeta: float, omega_r: float,
                           inertia_estimate: float | None = None, *, damping: float = 0.0,
                           stiffness: float = 0.0, with_observer: bool = True,
                           load_torque: float = 0.0, load_time: float = 0.0,
                           desired_trajectory: PiecewisePolynomial | None = None,
                           acceleration_feedforward: bool = False, time_step: float = 0.0,
                           log_period: float = 1e-3) -> SisoDobDiagram:
    """Build the P-D + disturbance observer servomechanism of the paper's Fig. 3.

    .. math::

        \\tau = \\hat M\\,(a + \\omega_r (v - \\dot q)),\\quad \\dot v = a,\\quad
        a = \\omega_n^2 e + 2\\zeta\\omega_n \\dot e\\,[+\\,\\ddot q_d],\\quad e = q_d - q

    Parameters
    ----------
    inertia : float
        True rotor inertia :math:`M` [kg·m²], > 0.
    omega_n : float
        Nominal closed-loop natural frequency :math:`\\omega_n` [rad/s], > 0
        (:math:`K_p = \\omega_n^2`).
    zeta : float
        Nominal damping factor :math:`\\zeta`, > 0 (:math:`K_d = 2\\zeta\\omega_n`).
    omega_r : float
        Observer bandwidth :math:`\\omega_r` [1/s], > 0 (used only ``with_observer``).
    inertia_estimate : float, optional
        :math:`\\hat M` (gain of the final control element and of the observer); default
        ``inertia`` (exact model).
    damping, stiffness : float, optional
        Plant viscous friction :math:`B` and restoring stiffness :math:`K` (unknown to the
        controller), >= 0.
    with_observer : bool, optional
        False gives P-D alone (:math:`\\tau = \\hat M a`).
    load_torque : float, optional
        Size of the step load :math:`\\tau_L` [N·m] (it opposes the motor torque).
    load_time : float, optional
        Time of the load step [s], >= 0.
    desired_trajectory : PiecewisePolynomial, optional
        Desired position :math:`q_d(t)` (1x1, differentiable twice); default: hold 0.
    acceleration_feedforward : bool, optional
        Add :math:`\\ddot q_d` to :math:`a` (makes the nominal tracking transfer equal to 1).
    time_step : float, optional
        Plant time step; 0 (default) for a continuous plant.
    log_period : float, optional
        Sampling period of the loggers [s], > 0.

    Returns
    -------
    SisoDobDiagram

    Raises
    ------
    ValueError
        If a parameter is out of range (the message names it), or ``desired_trajectory`` is
        not 1x1.
    """
    inertia = check_positive("inertia", inertia)
    omega_n = check_positive("omega_n", omega_n)
    zeta = check_positive("zeta", zeta)
    omega_r = check_positive("omega_r", omega_r)
    inertia_estimate = inertia if inertia_estimate is None else check_positive(
        "inertia_estimate", inertia_estimate)
    check_finite("load_torque", load_torque)
    load_time = check_positive("load_time", load_time, allow_zero=True)
    log_period = check_positive("log_period", log_period)
    if desired_trajectory is None:
        desired_trajectory = PiecewisePolynomial(np.zeros((1, 1)))
    elif desired_trajectory.rows() != 1 or desired_trajectory.cols() != 1:
        raise ValueError("desired_trajectory must be a 1x1 PiecewisePolynomial, got "
                         f"{desired_trajectory.rows()}x{desired_trajectory.cols()}")

    builder = DiagramBuilder()
    # Desired motion [q_d, q̇_d] (and q̈_d for the optional feed-forward).
    desired = builder.AddNamedSystem(
        "desired_trajectory", TrajectorySource(desired_trajectory, output_derivative_order=1))
    # Main P-D controller: a = ωn² e + 2ζωn ė (acceleration units).
    controller = builder.AddNamedSystem(
        "pd_controller", PidController(kp=[omega_n ** 2], ki=[0.0], kd=[2.0 * zeta * omega_n]))
    builder.Connect(desired.get_output_port(), controller.get_input_port_desired_state())
    basic_control = controller.get_output_port_control()
    if acceleration_feedforward:
        accel = builder.AddNamedSystem(
            "desired_acceleration", TrajectorySource(desired_trajectory.MakeDerivative(2)))
        accel_sum = builder.AddNamedSystem("acceleration_sum", Adder(2, 1))
        builder.Connect(basic_control, accel_sum.get_input_port(0))
        builder.Connect(accel.get_output_port(), accel_sum.get_input_port(1))
        basic_control = accel_sum.get_output_port()
    # Final control element: gain M̂ turns the acceleration into a torque.
    final_element = builder.AddNamedSystem("final_control_element", Gain(inertia_estimate, 1))
    builder.Connect(basic_control, final_element.get_input_port())
    # The actual system.
    plant = builder.AddNamedSystem(
        "servo", make_servo_plant(inertia, damping, time_step, stiffness=stiffness))
    state = plant.get_state_output_port()
    builder.Connect(state, controller.get_input_port_estimated_state())

    observer = None
    disturbance_log = None
    if with_observer:
        observer = builder.AddNamedSystem(
            "disturbance_observer", DisturbanceObserver(inertia_estimate, omega_r))
        builder.Connect(basic_control, observer.get_input_port_commanded_acceleration())
        builder.Connect(state, observer.get_input_port_estimated_state())
        actuation_sum = builder.AddNamedSystem("actuation_sum", Adder(2, 1))
        builder.Connect(final_element.get_output_port(), actuation_sum.get_input_port(0))
        builder.Connect(observer.get_output_port_disturbance_estimate(),
                        actuation_sum.get_input_port(1))
        actuation = actuation_sum.get_output_port()
        disturbance_log = builder.AddNamedSystem("disturbance_estimate_log",
                                                 VectorLogSink(1, log_period))
        builder.Connect(observer.get_output_port_disturbance_estimate(),
                        disturbance_log.get_input_port())
    else:
        actuation = final_element.get_output_port()
    builder.Connect(actuation, plant.get_actuation_input_port())

    # External load: a step of −τ_L on the joint's applied generalized force.
    if load_time > 0.0:
        load_profile = PiecewisePolynomial.ZeroOrderHold(
            [0.0, load_time, load_time + 1.0], np.array([[0.0, -load_torque, -load_torque]]))
    else:
        load_profile = PiecewisePolynomial(np.array([[-float(load_torque)]]))
    load = builder.AddNamedSystem("load_torque", TrajectorySource(load_profile))
    builder.Connect(load.get_output_port(), plant.get_applied_generalized_force_input_port())

    state_log = builder.AddNamedSystem("state_log", VectorLogSink(2, log_period))
    builder.Connect(state, state_log.get_input_port())
    desired_log = builder.AddNamedSystem("desired_state_log", VectorLogSink(2, log_period))
    builder.Connect(desired.get_output_port(), desired_log.get_input_port())
    actuation_log = builder.AddNamedSystem("actuation_log", VectorLogSink(1, log_period))
    builder.Connect(actuation, actuation_log.get_input_port())

    diagram = builder.Build()
    diagram.set_name("siso_dob" if with_observer else "siso_pd")
    return SisoDobDiagram(diagram, plant, controller, observer, state_log, desired_log,
                          actuation_log, disturbance_log, inertia_estimate, omega_n, zeta,
                          omega_r)


def simulate_siso_dob(system: SisoDobDiagram, t_final: float, *,
                      accuracy: float = 1e-10) -> dict[str, np.ndarray]:
    """Simulate a :class:`SisoDobDiagram` from rest at ``q = 0`` and return the logs.

    Uses Drake's error-controlled Runge-Kutta 3 integrator with the given target accuracy
    (continuous plants).

    Returns
    -------
    dict
        ``t``, ``q``, ``qdot``, ``q_desired``, ``qdot_desired``, ``torque`` and, with an
        observer, ``disturbance_estimate`` (1-D arrays on the loggers' sample times).

    Raises
    ------
    ValueError
        If ``t_final`` <= 0 or ``accuracy`` <= 0.
    """
    t_final = check_positive("t_final", t_final)
    accuracy = check_positive("accuracy", accuracy)
    simulator = Simulator(system.diagram)
    integrator = simulator.get_mutable_integrator()
    integrator.set_target_accuracy(accuracy)
    simulator.AdvanceTo(t_final)
    root = simulator.get_context()

    def log(sink):
        return sink.FindLog(root)

    state = log(system.state_log)
    out = {
        "t": state.sample_times().copy(),
        "q": state.data()[0].copy(),
        "qdot": state.data()[1].copy(),
        "q_desired": log(system.desired_state_log).data()[0].copy(),
        "qdot_desired": log(system.desired_state_log).data()[1].copy(),
        "torque": log(system.actuation_log).data()[0].copy(),
    }
    if system.disturbance_estimate_log is not None:
        out["disturbance_estimate"] = log(system.disturbance_estimate_log).data()[0].copy()
    return out


def run_siso_step_load(inertia: float = 0.05, omega_n: float = 20.0, zeta: float = 1.0,
                       omega_r: float = 40.0, inertia_estimate: float | None = None, *,
                       damping: float = 0.0, stiffness: float = 0.0, load_torque: float = 1.0,
                       load_time: float = 1.0, move: tuple[float, float, float] = (1.0, 0.1, 0.5),
                       t_final: float = 2.5, acceleration_feedforward: bool = False,
                       log_period: float = 1e-3, accuracy: float = 1e-10) -> dict:
    """Step-load experiment: P-D with and without disturbance observer, same move and load.

    The servo makes a rest-to-rest move of ``move = (amplitude, t_start, duration)`` and then a
    step load ``load_torque`` hits at ``load_time``.  Both schemes are simulated on the same
    logger grid.

    Returns
    -------
    dict
        Arrays ``t``, ``q_desired``, ``q_with_observer``, ``q_without_observer``,
        ``error_with_observer``, ``error_without_observer`` (:math:`q_d - q`),
        ``torque_with_observer``, ``torque_without_observer``, ``disturbance_estimate``; and
        float metrics:

        - ``steady_state_error_with_observer`` / ``..._without_observer``: :math:`|q_d - q|` at
          ``t_final``;
        - ``predicted_steady_state_error_without_observer``: :math:`\\tau_L/(\\hat M\\omega_n^2+K)`;
        - ``tracking_difference_max``: :math:`\\max |q_{with} - q_{without}|` before the load;
        - ``peak_error_after_load_with_observer`` / ``..._without_observer``: largest
          :math:`|q_d - q|` after ``load_time``;
        - ``disturbance_estimate_final``: observer estimate at ``t_final`` (→ τ_L).

    Raises
    ------
    ValueError
        If ``load_time`` is not inside (end of move, ``t_final``), or a parameter is invalid.
    """
    amplitude, t_start, duration = (float(x) for x in move)
    if not (t_start + duration <= load_time < t_final):
        raise ValueError(f"load_time must be in [{t_start + duration:g}, t_final={t_final:g}) "
                         f"(after the move), got {load_time!r}")
    trajectory = rest_to_rest_trajectory(0.0, amplitude, t_start, duration, t_final)
    runs = {}
    for with_observer in (True, False):
        system = build_siso_dob_diagram(
            inertia, omega_n, zeta, omega_r, inertia_estimate, damping=damping,
            stiffness=stiffness, with_observer=with_observer, load_torque=load_torque,
            load_time=load_time, desired_trajectory=trajectory,
            acceleration_feedforward=acceleration_feedforward, log_period=log_period)
        runs[with_observer] = simulate_siso_dob(system, t_final, accuracy=accuracy)
    w, wo = runs[True], runs[False]
    n = min(w["t"].size, wo["t"].size)
    t = w["t"][:n]
    if not np.allclose(t, wo["t"][:n]):
        raise RuntimeError("the two runs were not logged on the same time grid")
    err_w = w["q_desired"][:n] - w["q"][:n]
    err_wo = wo["q_desired"][:n] - wo["q"][:n]
    before, after = t < load_time, t >= load_time
    m_hat = inertia if inertia_estimate is None else float(inertia_estimate)
    return {
        "t": t,
        "q_desired": w["q_desired"][:n],
        "q_with_observer": w["q"][:n],
        "q_without_observer": wo["q"][:n],
        "error_with_observer": err_w,
        "error_without_observer": err_wo,
        "torque_with_observer": w["torque"][:n],
        "torque_without_observer": wo["torque"][:n],
        "disturbance_estimate": w["disturbance_estimate"][:n],
        "steady_state_error_with_observer": float(abs(err_w[-1])),
        "steady_state_error_without_observer": float(abs(err_wo[-1])),
        "predicted_steady_state_error_without_observer":
            float(abs(load_torque) / (m_hat * omega_n ** 2 + stiffness)),
        "tracking_difference_max": float(np.max(np.abs(w["q"][:n][before] - wo["q"][:n][before]))),
        "peak_error_after_load_with_observer": float(np.max(np.abs(err_w[after]))),
        "peak_error_after_load_without_observer": float(np.max(np.abs(err_wo[after]))),
        "disturbance_estimate_final": float(w["disturbance_estimate"][n - 1]),
    }
