"""The servomechanism with P-D control and a disturbance observer (document 003, Figs. 1-3).

Gorez & Galardini (1991), Figs. 1-3: a P-D main loop computing the basic control variable
:math:`a` (an acceleration), a final control element of gain :math:`\\hat M`, and the
disturbance observer, a plain integrator model driven by :math:`a` whose velocity is compared
with the measured one.  Blocks, in the order of the figure:

.. code-block:: text

    desired_trajectory ──► pd_controller ──a──► final_control_element (M̂) ──► actuation_sum ──► servo plant
                              ▲      │                                            ▲               │  ▲
                              │      └──a──► disturbance_observer ──M̂·ωr·r───────┘               │  │
                              └──────────────────────────── [q, q̇] ◄───────────────────────────────┘  │
                                                                          load_torque (−τ_L) ─────────┘

:func:`servo_pd_observer_loop` builds Fig. 3, and the same servo with the observer removed
(the reference of eq. 7).  :data:`FIG3_SETTINGS` are our settings for
the pictures and for the experiment ``dob-siso-step-load`` (the paper gives no numbers for
this servo).
"""

from __future__ import annotations

from types import MappingProxyType

import numpy as np
from pydrake.systems.controllers import PidController
from pydrake.systems.primitives import Adder, Gain, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from ..controllers.discrete_pd_bank import DiscretePDBank
from ..observers.discrete_disturbance_observer import DiscreteDisturbanceObserver
from ..observers.disturbance_observer import DisturbanceObserver
from ..planners.rest_to_rest import rest_to_rest_trajectory
from ..plants.servo import make_servo_plant
from ..validation import check_finite, check_positive
from .scheme import Scheme, SchemeAssembly

__all__ = ["FIG3_SETTINGS", "FIG3_SAMPLE_PERIOD", "servo_pd_observer_loop",
           "fig3_servo_pd_observer", "fig3_servo_pd_observer_discrete", "fig3_servo_pd_alone"]

#: Our settings of the Fig. 3 servo: a rotor of 0.05 kg·m², ωn = 20 rad/s, ζ = 1, observer
#: ωr = 40 1/s, exact inertia estimate, a 1 rad quintic move from t = 0.1 s lasting 0.5 s,
#: then a 1 N·m step load at t = 1 s, 2.5 s in all.
FIG3_SETTINGS = MappingProxyType(dict(
    inertia=0.05, omega_n=20.0, zeta=1.0, omega_r=40.0, load_torque=1.0, load_time=1.0,
    move_amplitude=1.0, move_start=0.1, move_duration=0.5, duration=2.5))
#: Sample period of the discrete Fig. 3 servo (s): the paper's Ts = 1 ms of Figs. 8-9.
FIG3_SAMPLE_PERIOD = 1e-3


def servo_pd_observer_loop(inertia: float, omega_n: float, zeta: float, omega_r: float,
                             inertia_estimate: float | None = None, *,
                             with_observer: bool = True, damping: float = 0.0,
                             stiffness: float = 0.0, load_torque: float = 0.0,
                             load_time: float = 0.0,
                             desired_trajectory: PiecewisePolynomial | None = None,
                             acceleration_feedforward: bool = False, time_step: float = 0.0,
                             sample_period: float | None = None,
                             log_period: float = 1e-3) -> Scheme:
    """The P-D + disturbance-observer servomechanism of document 003, Fig. 3 (Figs. 1-2 inside).

    .. math::

        a = \\omega_n^2 e + 2\\zeta\\omega_n \\dot e\\,[+\\,\\ddot q_d],\\quad e = q_d - q,
        \\qquad \\dot v = a,\\quad r = v - \\dot q,\\qquad
        \\tau = \\hat M\\,(a + \\omega_r r),

    on the plant :math:`M\\ddot q + B\\dot q + Kq = \\tau - \\tau_L`.  The P-D controller is
    Drake's :class:`~pydrake.systems.controllers.PidController` with :math:`K_p = \\omega_n^2`,
    :math:`K_i = 0`, :math:`K_d = 2\\zeta\\omega_n` (acceleration units, eq. 6).  With
    ``with_observer=False`` the observer is removed (P-D alone, the reference of eq. 7):
    :math:`\\tau = \\hat M a`, and a constant load leaves the position error
    :math:`\\tau_L/(\\hat M\\omega_n^2 + K)`.

    Parameters
    ----------
    inertia : float
        True rotor inertia :math:`M` [kg·m²], > 0.
    omega_n : float
        Nominal closed-loop natural frequency :math:`\\omega_n` [rad/s], > 0.
    zeta : float
        Nominal damping factor :math:`\\zeta`, > 0.
    omega_r : float
        Observer bandwidth :math:`\\omega_r` [1/s], > 0 (unused without the observer).
    inertia_estimate : float, optional
        :math:`\\hat M` (gain of the final control element and of the observer); default
        ``inertia`` (exact model).
    with_observer : bool, optional
        False gives P-D alone (diagram ``siso_pd`` instead of ``siso_dob``).
    damping, stiffness : float, optional
        Plant viscous friction :math:`B` and restoring stiffness :math:`K` (unknown to the
        controller), >= 0.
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
    sample_period : float, optional
        If given (> 0), the paper's digital implementation (eqs. 14-17, Fig. 7 for one
        joint): the P-D controller is a
        :class:`~drake_robctl.controllers.discrete_pd_bank.DiscretePDBank` and the observer a
        :class:`~drake_robctl.observers.DiscreteDisturbanceObserver`, both sampled at this
        period with their outputs held (diagram ``siso_dob_discrete`` / ``siso_pd_discrete``);
        the desired acceleration enters the bank's own feed-forward input (0 without
        ``acceleration_feedforward``).  Default: the continuous scheme of Figs. 1-3.
    log_period : float, optional
        Sampling period of the scopes [s], > 0.

    Returns
    -------
    Scheme
        Plant ``servo``; blocks ``trajectory``, ``controller``, ``final_control_element``,
        ``load`` (with the observer ``observer`` and ``actuation_sum``; with the feed-forward
        ``desired_acceleration`` and ``acceleration_sum``); scopes ``state``
        :math:`[q, \\dot q]`, ``desired_state``, ``actuation`` (motor torque) and, with the
        observer, ``disturbance_estimate`` (:math:`\\hat M\\omega_r r`).  The servo starts
        at rest at :math:`q = 0`.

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

    if sample_period is not None:
        sample_period = check_positive("sample_period", sample_period)
    discrete = sample_period is not None
    asm = SchemeAssembly(("siso_dob" if with_observer else "siso_pd")
                         + ("_discrete" if discrete else ""))
    # Desired motion [q_d, q̇_d].
    desired = asm.add("trajectory", TrajectorySource(desired_trajectory,
                                                     output_derivative_order=1),
                      name="desired_trajectory")
    if discrete:
        # Discrete P-D controller with its acceleration feed-forward input (eqs. 14-15).
        controller = asm.add("controller", DiscretePDBank(1, omega_n ** 2, 2.0 * zeta * omega_n,
                                                          sample_period),
                             name="pd_controller")
        asm.connect(desired.get_output_port(), controller.get_input_port_desired_state())
        accel = asm.add("desired_acceleration", TrajectorySource(
            desired_trajectory.MakeDerivative(2) if acceleration_feedforward
            else PiecewisePolynomial(np.zeros((1, 1)))))
        asm.connect(accel.get_output_port(), controller.get_input_port_desired_acceleration())
        basic_control = controller.get_output_port_commanded_acceleration()
    else:
        # Main P-D controller: a = ωn² e + 2ζωn ė (acceleration units).
        controller = asm.add("controller", PidController(kp=[omega_n ** 2], ki=[0.0],
                                                         kd=[2.0 * zeta * omega_n]),
                             name="pd_controller")
        asm.connect(desired.get_output_port(), controller.get_input_port_desired_state())
        basic_control = controller.get_output_port_control()
    if acceleration_feedforward and not discrete:
        accel = asm.add("desired_acceleration",
                        TrajectorySource(desired_trajectory.MakeDerivative(2)))
        accel_sum = asm.add("acceleration_sum", Adder(2, 1))
        asm.connect(basic_control, accel_sum.get_input_port(0))
        asm.connect(accel.get_output_port(), accel_sum.get_input_port(1))
        basic_control = accel_sum.get_output_port()
    # Final control element: gain M̂ turns the acceleration into a torque.
    final_element = asm.add("final_control_element", Gain(inertia_estimate, 1))
    asm.connect(basic_control, final_element.get_input_port())
    # The actual system.
    plant = asm.add_plant("servo", make_servo_plant(inertia, damping, time_step,
                                                    stiffness=stiffness))
    state = plant.get_state_output_port()
    asm.connect(state, controller.get_input_port_estimated_state())

    if with_observer:
        observer = asm.add("observer", DiscreteDisturbanceObserver(
            inertia_estimate, omega_r, sample_period) if discrete
            else DisturbanceObserver(inertia_estimate, omega_r), name="disturbance_observer")
        asm.connect(basic_control, observer.get_input_port_commanded_acceleration())
        asm.connect(state, observer.get_input_port_estimated_state())
        actuation_sum = asm.add("actuation_sum", Adder(2, 1))
        asm.connect(final_element.get_output_port(), actuation_sum.get_input_port(0))
        asm.connect(observer.get_output_port_disturbance_estimate(),
                    actuation_sum.get_input_port(1))
        actuation = actuation_sum.get_output_port()
        asm.scope("disturbance_estimate", observer.get_output_port_disturbance_estimate(),
                  log_period)
    else:
        actuation = final_element.get_output_port()
    asm.connect(actuation, plant.get_actuation_input_port())

    # External load: a step of −τ_L on the joint's applied generalized force.
    if load_time > 0.0:
        load_profile = PiecewisePolynomial.ZeroOrderHold(
            [0.0, load_time, load_time + 1.0], np.array([[0.0, -load_torque, -load_torque]]))
    else:
        load_profile = PiecewisePolynomial(np.array([[-float(load_torque)]]))
    load = asm.add("load", TrajectorySource(load_profile), name="load_torque")
    asm.connect(load.get_output_port(), plant.get_applied_generalized_force_input_port())

    asm.scope("state", state, log_period)
    asm.scope("desired_state", desired.get_output_port(), log_period)
    asm.scope("actuation", actuation, log_period)
    return asm.build(info=dict(inertia_estimate=inertia_estimate, omega_n=omega_n, zeta=zeta,
                               omega_r=omega_r, desired_trajectory=desired_trajectory,
                               load_torque=float(load_torque), load_time=load_time,
                               sample_period=sample_period))


def _fig3(with_observer: bool, sample_period: float | None = None) -> Scheme:
    s = FIG3_SETTINGS
    trajectory = rest_to_rest_trajectory(0.0, s["move_amplitude"], s["move_start"],
                                         s["move_duration"], s["duration"])
    return servo_pd_observer_loop(s["inertia"], s["omega_n"], s["zeta"], s["omega_r"],
                                    with_observer=with_observer, load_torque=s["load_torque"],
                                    load_time=s["load_time"], desired_trajectory=trajectory,
                                    sample_period=sample_period)


def fig3_servo_pd_observer() -> Scheme:
    """:func:`servo_pd_observer_loop` with :data:`FIG3_SETTINGS` (the picture of Figs. 1-3)."""
    return _fig3(True)


def fig3_servo_pd_observer_discrete() -> Scheme:
    """The paper's digital implementation of Fig. 3: P-D and observer sampled at
    :data:`FIG3_SAMPLE_PERIOD` (1 ms, the paper's Ts of Figs. 8-9)."""
    return _fig3(True, FIG3_SAMPLE_PERIOD)


def fig3_servo_pd_alone() -> Scheme:
    """The same without the observer (the picture of Fig. 3 with the observer removed)."""
    return _fig3(False)
