"""The Puma driven by a bank of discrete P-D controllers with disturbance observers (document 003, Figs. 7-8).

Gorez & Galardini (1991), Fig. 7: one discrete SISO P-D controller (with a desired-acceleration
feed-forward) and one simple disturbance observer per joint, driving the robot, here the
Puma 560 (the paper's PUMA 562) whose end effector follows the rectangle of
:mod:`drake_robctl.planners.rectangle`.  The blocks are the paper's: the P-D bank
(:class:`~drake_robctl.controllers.discrete_pd_bank.DiscretePDBank`, period :math:`T_s`),
the final control element :math:`\\hat M` (a Drake ``Gain``), the observer bank
(:class:`~drake_robctl.observers.DiscreteDisturbanceObserver`, its own period :math:`T_o`,
the paper's Fig. 9 dotted: 2 ms with P-D at 1 ms) and the actuation sum (a Drake ``Adder``).
Fig. 8's other two schemes are the same bank with the observers removed (:math:`\\omega_r =
0`: P-D alone) and with the exact gravity torque of the nominal model as a-priori estimate
:math:`\\hat\\tau_d`.

The robot is **continuous-time** (Corke's model with its viscous joint friction
:math:`BG^2`, no Coulomb friction) and the banks' outputs are held between samples: a digital
controller on a continuous robot, as in the paper.  :func:`simulate_bank` is the one run of
these schemes: Drake's error-controlled RK3 with steps of at most the shortest period, stopped
(and reported) when the sampled loop diverges.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import Context
from pydrake.systems.primitives import Adder, Gain

from ..controllers.discrete_pd_bank import DiscretePDBank
from ..observers.discrete_disturbance_observer import (
    DiscreteDisturbanceObserver,
    ObserverStabilityWarning,
)
from ..planners.rectangle import puma_rectangle
from ..planners.trajectory import JointTrajectory
from ..plants.puma560 import PumaPerturbation, make_puma560_plant
from ..simulation import SimulationDivergedError, SimulationSettings
from ..validation import as_vector, check_positive
from .scheme import Logs, Scheme, SchemeAssembly, read_logs, simulate_scheme

__all__ = ["PD_OMEGA_N", "PD_ZETA", "start_inertia_estimate", "puma_pd_observer_bank_loop",
           "BankRun", "simulate_bank", "fig7_puma_pd_observer", "fig8_puma_pd_gravity"]

_N = 6
#: P-D design of every joint (the paper gives none): ωn = 20 rad/s, ζ = 1.
PD_OMEGA_N = 20.0
PD_ZETA = 1.0
#: Largest |state| entry (rad, rad/s, N·m) before a run is declared diverged.
_STATE_BOUND = 1e4
#: Wall-clock budget of one simulation (s).
_WALL_TIMEOUT = 900.0


def start_inertia_estimate(q0, scale: float = 1.0) -> np.ndarray:
    """Diagonal inertia estimate :math:`\\hat M = s\\,\\mathrm{diag}\\,M(q_0)` of the nominal model.

    .. math::

        \\hat M_{ii} = s\\,M_{ii}(q_0), \\qquad M = M_{links} + \\mathrm{diag}(J_m G^2)

    Parameters
    ----------
    q0 : (6,) array_like
        Configuration (the start of the path).
    scale : float
        Estimate error factor :math:`s` > 0 (1.2: inertia overestimated by 20 %).
    """
    q0 = as_vector("q0", q0, _N)
    scale = check_positive("scale", scale)
    model = make_puma560_plant()
    context = model.CreateDefaultContext()
    model.SetPositions(context, q0)
    return scale * np.diag(model.CalcMassMatrix(context)).copy()


def puma_pd_observer_bank_loop(trajectory: JointTrajectory, *, omega_r: float, period: float,
                                 observer_period: float | None = None,
                                 omega_n: float = PD_OMEGA_N, zeta: float = PD_ZETA,
                                 inertia_estimate=None, gravity_feedforward: bool = False,
                                 payload_mass: float = 0.0, viscous_friction: bool = True,
                                 log_period: float = 1e-3) -> Scheme:
    """Puma 560 driven by a bank of discrete P-D controllers with disturbance observers (003, Fig. 7).

    Blocks, in the order of Fig. 7 (each discrete block with its own period):

    .. code-block:: text

        rectangle_trajectory ─q_d, q̇_d, q̈_d─► pd_controller_bank (Ts) ─a─► final_control_element (M̂) ─► actuation_sum ─► puma560
                  │                                  ▲        │                                            ▲   ▲           │
                  │                                  │        └─a─► disturbance_observer_bank (To) ─τ̃──────┘   │           │
                  └─q_d─► [gravity_feedforward g(q_d)] ─τ̂_d──────────────────────────────────────────────────────┘           │
                                                     └───────────────────────── [q, q̇] ◄─────────────────────────────────────┘

    Per joint, the P-D bank at :math:`t_k = kT_s` and the observers at :math:`t_j = jT_o`
    (eqs. 14-17):

    .. math::

        a_k = \\omega_n^2 (q_{d,k} - q_k) + 2\\zeta\\omega_n(\\dot q_{d,k} - \\dot q_k) + \\ddot q_{d,k},
        \\quad v_j = v_{j-1} + T_o \\bar a_j,\\quad r_j = v_j - \\dot q_j,\\\\
        \\tau_m(t) = \\hat M a_k + \\hat M \\omega_r r_j + \\hat\\tau_d(t), \\quad t \\in [t_k, t_{k+1}) \\cap [t_j, t_{j+1}),

    (:math:`\\bar a_j`: the acceleration the P-D bank holds just before :math:`t_j`; see
    :class:`~drake_robctl.observers.DiscreteDisturbanceObserver`).  With :math:`T_o = T_s`
    this is the paper's single-rate recursion exactly; the paper's Fig. 9 (dotted) has
    :math:`T_o = 2T_s` ("an increase of the sampling interval (for the disturbance observers
    only)").

    Parameters
    ----------
    trajectory : JointTrajectory
        Desired joint trajectory (6 joints).
    omega_r : float
        Observer gain :math:`K_r` (1/s), >= 0; 0 leaves the observers out (P-D alone,
        Fig. 8, dotted).
    period : float
        Sample period :math:`T_s` of the P-D bank (s), > 0.
    observer_period : float, optional
        Sample period :math:`T_o` of the observers (s), > 0; default ``period``.
    omega_n, zeta : float
        P-D design, the same on every joint, > 0.
    inertia_estimate : (6,) array_like, optional
        :math:`\\hat M`; default :func:`start_inertia_estimate` at ``trajectory.q[0]``.
    gravity_feedforward : bool
        Add the exact gravity torque of the nominal model along :math:`q_d` (Drake
        ``InverseDynamics`` in gravity-compensation mode on a separate model plant fed the
        desired state; Fig. 8, broken lines) at the actuation sum.
    payload_mass : float
        Point mass at the flange of the simulated plant (kg), >= 0 (unknown to the controller).
    viscous_friction : bool
        Corke's viscous joint friction in the simulated plant.
    log_period : float
        Sampling period of the scopes (s), > 0.

    Returns
    -------
    Scheme
        Blocks ``trajectory``, ``controller`` (the P-D bank), ``final_control_element``,
        ``puma560`` and, when present, ``observer``, ``gravity_feedforward``,
        ``actuation_sum``; scopes ``state``, ``desired_state``, ``actuation`` and, with the
        observers, ``disturbance_estimate``.  The robot starts at rest
        on :math:`q_d(0)`, the held acceleration and the observers' state at 0.

    Raises
    ------
    ValueError
        Naming the parameter, if a value is out of range.

    Warns
    -----
    ObserverStabilityWarning
        If :math:`\\omega_r T_o \\geq 2` (the observers' stability limit).
    """
    if not isinstance(trajectory, JointTrajectory) or trajectory.n != _N:
        raise ValueError("trajectory must be a JointTrajectory of the 6 Puma joints")
    omega_r = check_positive("omega_r", omega_r, allow_zero=True)
    period = check_positive("period", period)
    observer_period = period if observer_period is None else check_positive(
        "observer_period", observer_period)
    omega_n = check_positive("omega_n", omega_n)
    zeta = check_positive("zeta", zeta)
    payload_mass = check_positive("payload_mass", payload_mass, allow_zero=True)
    log_period = check_positive("log_period", log_period)
    m_hat = (start_inertia_estimate(trajectory.q[0]) if inertia_estimate is None
             else as_vector("inertia_estimate", inertia_estimate, _N))

    asm = SchemeAssembly("puma_rectangle_" + ("pd_observer" if omega_r > 0.0 else "pd")
                         + ("_gravity" if gravity_feedforward else ""))
    # Desired motion (q_d, q̇_d, q̈_d) along the rectangle.
    source = asm.add("trajectory", trajectory.to_source(), name="rectangle_trajectory")
    # Main controllers: the bank of discrete P-D controllers, a_k (eqs. 14-15).
    pd = asm.add("controller", DiscretePDBank(_N, omega_n ** 2, 2.0 * zeta * omega_n, period),
                 name="pd_controller_bank")
    asm.connect(source.get_output_port_desired_state(), pd.get_input_port_desired_state())
    asm.connect(source.get_output_port_desired_acceleration(),
                pd.get_input_port_desired_acceleration())
    # Final control element: M̂ turns the acceleration into a torque.
    final = asm.add("final_control_element", Gain(m_hat))
    asm.connect(pd.get_output_port_commanded_acceleration(), final.get_input_port())
    torques = [final.get_output_port()]
    # The robot, whose state is fed back.
    plant = asm.add_plant("puma560", make_puma560_plant(
        0.0, viscous_friction=viscous_friction,
        perturbation=PumaPerturbation(payload_mass=payload_mass) if payload_mass > 0.0 else None))
    state = plant.get_state_output_port()
    asm.connect(state, pd.get_input_port_estimated_state())
    observer = None
    if omega_r > 0.0:
        # Disturbance observers (eqs. 16-17): numerical integrators driven by a.
        observer = asm.add("observer", DiscreteDisturbanceObserver(m_hat, omega_r,
                                                                   observer_period, _N),
                           name="disturbance_observer_bank")
        asm.connect(pd.get_output_port_commanded_acceleration(),
                    observer.get_input_port_commanded_acceleration())
        asm.connect(state, observer.get_input_port_estimated_state())
        torques.append(observer.get_output_port_disturbance_estimate())
    if gravity_feedforward:
        # A-priori estimate τ̂_d = g(q_d) on a separate nominal model.
        model = make_puma560_plant()
        asm.keep(model)
        feedforward = asm.add("gravity_feedforward", InverseDynamics(
            model, InverseDynamics.InverseDynamicsMode.kGravityCompensation))
        asm.connect(source.get_output_port_desired_state(),
                    feedforward.get_input_port_estimated_state())
        torques.append(feedforward.get_output_port_generalized_force())
    if len(torques) > 1:
        # τ_m = M̂ a + M̂ Kr r + τ̂_d (eqs. 17-18).
        total = asm.add("actuation_sum", Adder(len(torques), _N))
        for i, port in enumerate(torques):
            asm.connect(port, total.get_input_port(i))
        actuation = total.get_output_port()
    else:
        actuation = torques[0]
    asm.connect(actuation, plant.get_actuation_input_port())

    asm.scope("state", state, log_period)
    asm.scope("desired_state", source.get_output_port_desired_state(), log_period)
    asm.scope("actuation", actuation, log_period)
    if observer is not None:
        asm.scope("disturbance_estimate", observer.get_output_port_disturbance_estimate(),
                  log_period)

    q0 = trajectory.q[0].copy()

    def initialize(context: Context) -> None:
        plant.SetPositions(plant.GetMyMutableContextFromRoot(context), q0)

    return asm.build(initialize=initialize,
                     info=dict(trajectory=trajectory, inertia_estimate=m_hat, period=period,
                               observer_period=observer_period))


@dataclass(frozen=True)
class BankRun:
    """A run of a Fig. 7-8 scheme, possibly stopped by a divergence.

    Attributes
    ----------
    logs : Logs
        The scopes up to the end of the run (or to the divergence).
    diverged : bool
    divergence_time : float
        Simulated time (s) at which the divergence was detected; NaN if none.
    divergence_reason : str
        What was detected ("" if none).
    """

    logs: Logs
    diverged: bool
    divergence_time: float
    divergence_reason: str


def simulate_bank(scheme: Scheme, duration: float, *, accuracy: float = 1e-8) -> BankRun:
    """Simulate a :func:`puma_pd_observer_bank_loop` from its initial state.

    Drake's RK3 at the target ``accuracy`` with steps of at most the bank's period.  An
    unstable sampled loop grows by a factor ~|pole| per period, and an error-controlled
    integrator then crawls: the state is checked every 5 ms against a bound far above any
    sane state (``|q̇|`` ~ 10 rad/s, ``|τ|`` ~ 10² N·m), which stops it while the steps are still
    cheap; the logs up to that point are returned.

    Raises
    ------
    ValueError
        If ``duration`` or ``accuracy`` is not > 0.
    """
    duration = check_positive("duration", duration)
    accuracy = check_positive("accuracy", accuracy)
    settings = SimulationSettings(integrator="runge_kutta3", accuracy=accuracy,
                                  max_step=min(scheme.info["period"], scheme.info["observer_period"]), state_bound=_STATE_BOUND,
                                  chunks=max(1, int(np.ceil(duration / 0.005))),
                                  wall_timeout=_WALL_TIMEOUT)
    context = scheme.create_context()
    try:
        logs = simulate_scheme(scheme, duration, context=context, settings=settings)
    except SimulationDivergedError as err:
        # ``context`` keeps its simulator alive (pydrake keep-alive): the logs are readable.
        return BankRun(read_logs(scheme, context), True, err.time, err.reason)
    return BankRun(logs, False, float("nan"), "")


def fig7_puma_pd_observer() -> Scheme:
    """Fig. 7 on the default rectangle: observers ωr = 1000 1/s, Ts = 1 ms."""
    return puma_pd_observer_bank_loop(puma_rectangle()[1], omega_r=1000.0, period=1e-3)


def fig7_puma_two_rate() -> Scheme:
    """Fig. 7 in the paper's two-rate setting (Fig. 9, dotted): P-D bank at 1 ms, observers at
    2 ms, ωr = 1000 1/s.  The observers sit on their stability limit ωr·To = 2 there; the
    experiments that run this setting say so, so building the picture does not warn."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ObserverStabilityWarning)
        return puma_pd_observer_bank_loop(puma_rectangle()[1], omega_r=1000.0, period=1e-3,
                                            observer_period=2e-3)


def fig8_puma_pd_gravity() -> Scheme:
    """Fig. 8 (broken lines) on the default rectangle: P-D + exact gravity feed-forward, Ts = 1 ms."""
    return puma_pd_observer_bank_loop(puma_rectangle()[1], omega_r=0.0, period=1e-3,
                                        gravity_feedforward=True)
