"""Rectangular-path experiments of document 003 on the Puma 560 (Gorez & Galardini 1991, Figs. 7-9).

The paper's PUMA 562 end effector follows a rectangle "at constant velocity except for short
acceleration and deceleration periods after and before the end-corners"; Figs. 8-9 plot the
x-y-z position errors in the work space for P-D control alone, P-D with exact gravity
feed-forward and P-D with disturbance observers (ωr = 1000 s⁻¹ or 143 s⁻¹, Ts = 1 ms or 2 ms),
and the text reports ±20 % inertia-estimate errors and a load of up to 10 kg.

Setting (our choices where the paper gives nothing; all are parameters)
----------------------------------------------------------------------
* **Robot**: the Puma 560 ``MultibodyPlant`` (Corke's model, with its viscous joint friction
  :math:`BG^2`, no Coulomb friction), **continuous-time**, integrated by Drake's
  error-controlled RK3 with steps of at most the controller period.  The controller is the
  discrete :class:`~drake_robctl.controllers.decentralized_dob.DecentralizedDOBController`
  sampled at :math:`T_s` whose torque is held (zero-order hold) between samples: a digital
  controller on a continuous robot, as in the paper.
* **Path**: a 0.3 m (along y) × 0.2 m (along z) rectangle in the vertical plane x = 0.55 m in
  front of the robot, centred at (0.55, 0, −0.2) m in the base frame (shoulder height is
  z = 0), tool pointing along +x (the orientation of the named pose ``qn``), cruise speed
  0.25 m/s with 0.2 s constant accelerations / decelerations at the corners (1.25 m/s²), on
  the "run" IK branch (right arm, elbow up, no wrist flip; manipulability ≥ 0.083, |q5| ≥ 0.99
  rad, joint rates ≤ 0.55 rad/s along the path); 0.5 s at rest on the first corner before the motion and 0.5 s after:
  5.8 s in all (the paper's plots span 8 s; the rectangle's size and speed are not given).
* **Gains**: :math:`K_p = \\omega_n^2`, :math:`K_v = 2\\zeta\\omega_n` on every joint with
  ωn = 20 rad/s, ζ = 1 (the paper gives none); desired-acceleration feed-forward in every
  scheme (eq. 15).
* **Inertia estimate**: :math:`\\hat M` = the diagonal of the *nominal* model's mass matrix
  (reflected rotor inertia included) at the start configuration, times
  ``inertia_estimate_scale``; constant along the path.
* **Exact gravity feed-forward**: :math:`\\hat\\tau_d = g(q_d)` of the simulated plant (Drake
  ``InverseDynamics`` in gravity-compensation mode on a separate nominal model plant, fed the
  desired state), on the controller's ``torque_feedforward`` input.
* **Payload**: a point mass ``payload_mass`` at the flange origin of the *simulated* plant
  (``PumaPerturbation(payload_mass=...)``); the controller does not know it.
* **Ts = 2 ms**: the paper raises the sampling interval "for the disturbance observers only";
  the controller here has one period, so P-D *and* observer are sampled at 2 ms.

Metrics
-------
``max_cartesian_error``, ``rms_cartesian_error`` (m): max and RMS over the run of
:math:`|p(q) - p_d(t)|` (flange position by forward kinematics of the simulated joint angles
against the exact rectangle); ``max_error_x/y/z``: max of each component's magnitude;
``error_ratio_to_pd``: ``max_cartesian_error`` over that of P-D alone run with the same
parameters (a second simulation in the same run, omega_r = 0 and no feed-forward; 1 for P-D
alone itself).  More: errors during the motion only, at the corners and at cruise speed, in
the start transient; the torque peak; whether the run diverged and when; the spectral radius
of the sampled closed loop linearized at the start configuration and the largest period for
which that loop is stable.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Linearize, VectorLogSink

from drake_robctl.controllers.decentralized_dob import DecentralizedDOBController
from drake_robctl.experiments.common import JOINT_LABELS, joint_figure, save_puma_animation
from drake_robctl.experiments.registry import (
    Claim,
    ClaimResult,
    claim_metric,
    Experiment,
    Parameter,
    register,
    register_claim,
)
from drake_robctl.experiments.schemes import BlockScheme, register_scheme
from drake_robctl.kinematics import puma560 as kin
from drake_robctl.planners.rectangle import (
    RECTANGLE_PLANES,
    RectanglePath,
    rectangle_joint_trajectory,
    rectangle_path,
)
from drake_robctl.planners.sources import JointTrajectorySource
from drake_robctl.planners.trajectory import JointTrajectory
from drake_robctl.plants.puma560 import PumaPerturbation, make_puma560_plant
from drake_robctl.plants.puma560_data import NAMED_POSES
from drake_robctl.simulation import SimulationDivergedError, SimulationSettings, simulate
from drake_robctl.validation import as_vector, check_positive

__all__ = [
    "RECTANGLE_ORIENTATION",
    "RECTANGLE_CONFIG",
    "RECTANGLE_METRICS",
    "RECTANGLE_EXPERIMENTS",
    "DEFAULT_DURATION",
    "RectangleDiagram",
    "default_rectangle",
    "rectangle_trajectory",
    "start_inertia_estimate",
    "build_rectangle_diagram",
    "simulate_rectangle",
    "cartesian_errors",
    "sampled_loop_matrix",
    "sampled_loop_spectral_radius",
    "max_stable_period",
    "run_rectangle",
    "build_fig7_scheme",
    "build_fig8_gravity_scheme",
]

#: Constant flange orientation along the rectangle: that of the named pose ``qn`` (tool
#: pointing along the base x axis, towards the plane of the rectangle).
RECTANGLE_ORIENTATION = kin.fkine(NAMED_POSES["qn"])[:3, :3].copy()
#: IK branch of the path: right arm, elbow up, no wrist flip (as ``qn``).
RECTANGLE_CONFIG = "run"

_N = 6
#: Largest |state| entry (rad, rad/s, N·m) before a run is declared diverged.
_STATE_BOUND = 1e4
#: Wall-clock budget of one simulation (s).
_WALL_TIMEOUT = 900.0

RECTANGLE_METRICS = (
    "max_cartesian_error",
    "rms_cartesian_error",
    "max_error_x",
    "max_error_y",
    "max_error_z",
    "error_ratio_to_pd",
    "pd_max_cartesian_error",
    "max_cartesian_error_motion",
    "rms_cartesian_error_motion",
    "max_error_at_corners",
    "max_error_cruise",
    "start_transient_error",
    "final_cartesian_error",
    "max_torque",
    "diverged",
    "divergence_time",
    "sampled_loop_spectral_radius",
    "max_stable_period",
)


# ----------------------------------------------------------------------------------------------
# Path
# ----------------------------------------------------------------------------------------------

_PATH_DEFAULTS = dict(centre=(0.55, 0.0, -0.2), width=0.3, height=0.2, plane="yz", speed=0.25,
                      ramp_time=0.2, start_hold=0.5, end_hold=0.5, path_rate=200.0)


def _path_duration(width, height, speed, ramp_time, start_hold, end_hold, **_) -> float:
    return start_hold + 2.0 * (width / speed + ramp_time) + 2.0 * (height / speed + ramp_time) \
        + end_hold


#: Full length of the default run (s): holds plus four sides.
DEFAULT_DURATION = round(_path_duration(**_PATH_DEFAULTS), 9)


@functools.lru_cache(maxsize=8)
def _cached_rectangle(centre, width, height, plane, speed, ramp_time, start_hold, end_hold,
                      path_rate, config):
    path = rectangle_path(centre, width, height, RECTANGLE_ORIENTATION, plane=plane, speed=speed,
                          ramp_time=ramp_time, start_hold=start_hold, end_hold=end_hold,
                          rate=path_rate)
    return path, rectangle_joint_trajectory(path, config=config)


def rectangle_trajectory(params: dict | None = None) -> tuple[RectanglePath, JointTrajectory]:
    """The rectangle and its joint trajectory for the path entries of ``params``.

    Missing entries take the defaults (see the module docstring).  The result is cached per
    process (the inverse kinematics of a few thousand samples takes seconds).

    Returns
    -------
    path : RectanglePath
    joint : JointTrajectory
        On the ``"run"`` branch, ``[0, path.duration]``.
    """
    p = dict(_PATH_DEFAULTS)
    p.update({k: v for k, v in (params or {}).items() if k in _PATH_DEFAULTS})
    centre = tuple(float(c) for c in as_vector("centre", p["centre"], 3))
    return _cached_rectangle(centre, float(p["width"]), float(p["height"]), str(p["plane"]),
                             float(p["speed"]), float(p["ramp_time"]), float(p["start_hold"]),
                             float(p["end_hold"]), float(p["path_rate"]), RECTANGLE_CONFIG)


def default_rectangle() -> tuple[RectanglePath, JointTrajectory]:
    """:func:`rectangle_trajectory` with every default."""
    return rectangle_trajectory(None)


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


# ----------------------------------------------------------------------------------------------
# Diagram (Fig. 7 for every joint)
# ----------------------------------------------------------------------------------------------

@dataclass
class RectangleDiagram:
    """Handles to the Puma rectangle diagram.

    Attributes
    ----------
    diagram : Diagram
    plant : MultibodyPlant
        The simulated (continuous) Puma 560, possibly carrying a payload.
    controller : DecentralizedDOBController
    model : MultibodyPlant or None
        The controller's nominal model used by the gravity feed-forward (None without it).
    state_log, desired_state_log, actuation_log, disturbance_estimate_log : VectorLogSink
    trajectory : JointTrajectory
    inertia_estimate : (6,) ndarray
    """

    diagram: Diagram
    plant: MultibodyPlant
    controller: DecentralizedDOBController
    model: MultibodyPlant | None
    state_log: VectorLogSink
    desired_state_log: VectorLogSink
    actuation_log: VectorLogSink
    disturbance_estimate_log: VectorLogSink
    trajectory: JointTrajectory
    inertia_estimate: np.ndarray


def build_rectangle_diagram(trajectory: JointTrajectory, *, omega_r: float, period: float,
                            omega_n: float = 20.0, zeta: float = 1.0, inertia_estimate=None,
                            gravity_feedforward: bool = False, payload_mass: float = 0.0,
                            viscous_friction: bool = True,
                            log_period: float = 1e-3) -> RectangleDiagram:
    """Puma 560 driven by a bank of discrete P-D controllers with disturbance observers (Fig. 7).

    Blocks, in the order of Fig. 7: ``rectangle_trajectory`` (desired :math:`q_d, \\dot q_d,
    \\ddot q_d`) → [``gravity_feedforward`` :math:`\\hat\\tau_d = g(q_d)`] →
    ``pd_observer_bank`` (or ``pd_controller_bank`` when ``omega_r`` = 0) → ``puma560``, whose
    state is fed back.  Per joint, at :math:`t_k = kT_s` (eqs. 14-17):

    .. math::

        a_k = \\omega_n^2 (q_{d,k} - q_k) + 2\\zeta\\omega_n(\\dot q_{d,k} - \\dot q_k) + \\ddot q_{d,k},
        \\quad r_k = v_k - \\dot q_k,\\quad v_{k+1} = v_k + T_s a_k,\\\\
        \\tau_m(t) = \\hat M (a_k + \\omega_r r_k) + \\hat\\tau_{d,k}, \\quad t \\in [t_k, t_{k+1}).

    Parameters
    ----------
    trajectory : JointTrajectory
        Desired joint trajectory (6 joints).
    omega_r : float
        Observer gain :math:`K_r` (1/s), >= 0; 0 gives P-D alone.
    period : float
        Sample period :math:`T_s` (s), > 0.
    omega_n, zeta : float
        P-D design, the same on every joint, > 0.
    inertia_estimate : (6,) array_like, optional
        :math:`\\hat M`; default :func:`start_inertia_estimate` at ``trajectory.q[0]``.
    gravity_feedforward : bool
        Add the exact gravity torque of the nominal model along :math:`q_d`.
    payload_mass : float
        Point mass at the flange of the simulated plant (kg), >= 0 (unknown to the controller).
    viscous_friction : bool
        Corke's viscous joint friction in the simulated plant.
    log_period : float
        Sampling period of the loggers (s), > 0.

    Raises
    ------
    ValueError
        Naming the parameter, if a value is out of range.
    """
    if not isinstance(trajectory, JointTrajectory) or trajectory.n != _N:
        raise ValueError("trajectory must be a JointTrajectory of the 6 Puma joints")
    omega_r = check_positive("omega_r", omega_r, allow_zero=True)
    period = check_positive("period", period)
    omega_n = check_positive("omega_n", omega_n)
    zeta = check_positive("zeta", zeta)
    payload_mass = check_positive("payload_mass", payload_mass, allow_zero=True)
    log_period = check_positive("log_period", log_period)
    m_hat = (start_inertia_estimate(trajectory.q[0]) if inertia_estimate is None
             else as_vector("inertia_estimate", inertia_estimate, _N))

    builder = DiagramBuilder()
    source = builder.AddNamedSystem("rectangle_trajectory", JointTrajectorySource(trajectory))
    model = None
    feedforward = None
    if gravity_feedforward:
        model = make_puma560_plant()
        feedforward = builder.AddNamedSystem("gravity_feedforward", InverseDynamics(
            model, InverseDynamics.InverseDynamicsMode.kGravityCompensation))
    controller = builder.AddNamedSystem(
        "pd_observer_bank" if omega_r > 0.0 else "pd_controller_bank",
        DecentralizedDOBController(_N, omega_n ** 2, 2.0 * zeta * omega_n, omega_r, m_hat, period,
                                   torque_estimate=gravity_feedforward))
    perturbation = PumaPerturbation(payload_mass=payload_mass) if payload_mass > 0.0 else None
    plant = builder.AddNamedSystem("puma560", make_puma560_plant(
        0.0, viscous_friction=viscous_friction, perturbation=perturbation))

    builder.Connect(source.get_output_port_desired_state(),
                    controller.get_input_port_desired_state())
    builder.Connect(source.get_output_port_desired_acceleration(),
                    controller.get_input_port_desired_acceleration())
    if feedforward is not None:
        builder.Connect(source.get_output_port_desired_state(),
                        feedforward.get_input_port_estimated_state())
        builder.Connect(feedforward.get_output_port_generalized_force(),
                        controller.get_input_port_torque_feedforward())
    builder.Connect(controller.get_output_port_actuation(), plant.get_actuation_input_port())
    builder.Connect(plant.get_state_output_port(), controller.get_input_port_estimated_state())

    state_log = builder.AddNamedSystem("state_log", VectorLogSink(2 * _N, log_period))
    builder.Connect(plant.get_state_output_port(), state_log.get_input_port())
    desired_log = builder.AddNamedSystem("desired_state_log", VectorLogSink(2 * _N, log_period))
    builder.Connect(source.get_output_port_desired_state(), desired_log.get_input_port())
    actuation_log = builder.AddNamedSystem("actuation_log", VectorLogSink(_N, log_period))
    builder.Connect(controller.get_output_port_actuation(), actuation_log.get_input_port())
    estimate_log = builder.AddNamedSystem("disturbance_estimate_log",
                                          VectorLogSink(_N, log_period))
    builder.Connect(controller.get_output_port_disturbance_estimate(),
                    estimate_log.get_input_port())
    diagram = builder.Build()
    diagram.set_name("puma_rectangle_" + ("pd_observer" if omega_r > 0.0 else "pd")
                     + ("_gravity" if gravity_feedforward else ""))
    return RectangleDiagram(diagram, plant, controller, model, state_log, desired_log,
                            actuation_log, estimate_log, trajectory, m_hat)


def simulate_rectangle(system: RectangleDiagram, duration: float, *,
                       accuracy: float = 1e-8) -> dict:
    """Simulate from rest on the trajectory's first point and return the logs.

    The plant starts at :math:`q_d(0)`, :math:`\\dot q = 0`; the controller's model velocity
    and held torque start at 0.  A diverging run is stopped (:func:`simulate` guards) and
    reported, with its logs up to the divergence.

    Returns
    -------
    dict
        ``t``, ``q``, ``qdot``, ``q_desired``, ``torque``, ``disturbance_estimate`` arrays
        (samples in rows), ``diverged`` (bool), ``divergence_time`` (s, nan if not) and
        ``divergence_reason`` (str).
    """
    duration = check_positive("duration", duration)
    accuracy = check_positive("accuracy", accuracy)
    context = system.diagram.CreateDefaultContext()
    system.plant.SetPositions(system.plant.GetMyMutableContextFromRoot(context),
                              system.trajectory.q[0])
    period = system.controller.period
    # Guards: an unstable sampled loop grows by a factor ~|pole| per period, and an
    # error-controlled integrator then crawls; checking every 5 ms against a bound far above
    # any sane state (|q̇| ~ 10 rad/s, |τ| ~ 10² N·m) stops it while the steps are still cheap.
    settings = SimulationSettings(integrator="runge_kutta3", accuracy=accuracy, max_step=period,
                                  state_bound=_STATE_BOUND,
                                  chunks=max(1, int(np.ceil(duration / 0.005))),
                                  wall_timeout=_WALL_TIMEOUT)
    diverged, when, reason = False, float("nan"), ""
    try:
        simulate(system.diagram, duration, context=context, settings=settings)
    except SimulationDivergedError as err:
        diverged, when, reason = True, err.time, err.reason
    # ``context`` keeps its simulator alive (pydrake keep-alive), so the logs are readable.
    state = system.state_log.FindLog(context)
    t = state.sample_times().copy()
    x = state.data().T.copy()
    n = t.size

    def data(sink):
        return sink.FindLog(context).data().T[:n].copy()

    return {
        "t": t, "q": x[:, :_N], "qdot": x[:, _N:],
        "q_desired": data(system.desired_state_log)[:, :_N],
        "torque": data(system.actuation_log),
        "disturbance_estimate": data(system.disturbance_estimate_log),
        "diverged": diverged, "divergence_time": when, "divergence_reason": reason,
    }


def cartesian_errors(path: RectanglePath, t, q) -> tuple[np.ndarray, np.ndarray]:
    """Flange position and its error against the rectangle, :math:`e = p(q) - p_d(t)`.

    Returns
    -------
    p, e : (N, 3) ndarrays (m), base-frame x, y, z.
    """
    p = kin.fkine_many(np.asarray(q))[:, :3, 3]
    return p, p - path.position(np.asarray(t))


# ----------------------------------------------------------------------------------------------
# Linear analysis of the sampled loop
# ----------------------------------------------------------------------------------------------

@functools.lru_cache(maxsize=16)
def _plant_linearization(q0: tuple, payload_mass: float, viscous_friction: bool):
    plant = make_puma560_plant(
        0.0, viscous_friction=viscous_friction,
        perturbation=PumaPerturbation(payload_mass=payload_mass) if payload_mass > 0 else None)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, np.array(q0))
    plant.get_actuation_input_port().FixValue(context, -plant.CalcGravityGeneralizedForces(context))
    lin = Linearize(plant, context, plant.get_actuation_input_port().get_index(),
                    plant.get_state_output_port().get_index())
    return lin.A().copy(), lin.B().copy()


def sampled_loop_matrix(q0, *, omega_n: float, zeta: float, omega_r: float, inertia_estimate,
                        period: float, payload_mass: float = 0.0,
                        viscous_friction: bool = True) -> np.ndarray:
    """One-period transition matrix of the sampled closed loop linearized at rest at ``q0``.

    The continuous plant linearized about the gravity-balanced rest state,
    :math:`\\dot x = A x + B\\tau`, is discretized exactly for a torque held over
    :math:`T_s` (:math:`A_d = e^{AT_s}`, :math:`B_d = \\int_0^{T_s} e^{As}B\\,ds`), and closed
    with the controller's recursion (the desired motion is a constant, the constant observer
    estimate balancing gravity drops out of the deviations):

    .. math::

        a_k = -K_p q_k - K_v \\dot q_k,\\quad
        \\tau_k = \\hat M(a_k + K_r(v_k - \\dot q_k)),\\quad
        x_{k+1} = A_d x_k + B_d\\tau_k,\\quad v_{k+1} = v_k + T_s a_k .

    Returns
    -------
    (18, 18) ndarray
        Acting on :math:`[q; \\dot q; v]`; (12, 12) on :math:`[q; \\dot q]` when
        ``omega_r`` = 0 (P-D alone: :math:`v` does not act).
    """
    A, B = _plant_linearization(tuple(float(x) for x in as_vector("q0", q0, _N)),
                                float(payload_mass), bool(viscous_friction))
    period = check_positive("period", period)
    m_hat = as_vector("inertia_estimate", inertia_estimate, _N)
    n = _N
    E = scipy.linalg.expm(np.block([[A, B], [np.zeros((n, 3 * n))]]) * period)
    Ad, Bd = E[:2 * n, :2 * n], E[:2 * n, 2 * n:]
    I, Z = np.eye(n), np.zeros((n, n))
    Ka = np.hstack([-omega_n ** 2 * I, -2.0 * zeta * omega_n * I, Z])       # a = Ka z
    Kt = np.diag(m_hat) @ (Ka + omega_r * np.hstack([Z, -I, I]))            # τ = Kt z
    top = np.hstack([Ad, np.zeros((2 * n, n))]) + Bd @ Kt
    if omega_r == 0.0:
        # P-D alone: the model velocity v does not act on the torque (its eigenvalues 1
        # would only say that the unused integrator drifts), so the loop is [q; q̇].
        return top[:, :2 * n]
    bottom = np.hstack([Z, Z, I]) + period * Ka
    return np.vstack([top, bottom])


def sampled_loop_spectral_radius(q0, **kwargs) -> float:
    """Spectral radius of :func:`sampled_loop_matrix` (< 1: the linearized loop is stable)."""
    return float(np.abs(np.linalg.eigvals(sampled_loop_matrix(q0, **kwargs))).max())


def max_stable_period(q0, *, low: float = 1e-5, high: float = 2e-2, **kwargs) -> float:
    """Largest sample period for which the linearized sampled loop is stable.

    Scans 120 log-spaced periods in [``low``, ``high``] for the first unstable one
    (spectral radius >= 1) and bisects to 0.1 % between it and the last stable one.  Returns
    ``high`` if every period is stable and ``nan`` if even ``low`` is unstable.  Other keyword
    arguments as :func:`sampled_loop_matrix` (without ``period``).
    """
    def rho(ts):
        return sampled_loop_spectral_radius(q0, period=ts, **kwargs)

    grid = np.geomspace(low, high, 120)
    stable = [rho(ts) < 1.0 for ts in grid]
    if not stable[0]:
        return float("nan")
    if all(stable):
        return float(high)
    k = stable.index(False)
    a, b = grid[k - 1], grid[k]
    while b - a > 1e-3 * a:
        mid = 0.5 * (a + b)
        a, b = (mid, b) if rho(mid) < 1.0 else (a, mid)
    return float(a)


# ----------------------------------------------------------------------------------------------
# The experiments
# ----------------------------------------------------------------------------------------------

def _parameters(*, omega_r=0.0, period=1e-3, gravity_feedforward=False,
                inertia_estimate_scale=1.0, payload_mass=0.0) -> tuple[Parameter, ...]:
    d = _PATH_DEFAULTS
    return (
        Parameter("duration", DEFAULT_DURATION, "s",
                  "simulated time (the default covers holds and the whole rectangle)", low=1e-3),
        Parameter("omega_r", float(omega_r), "1/s", "observer gain Kr = bandwidth (0: P-D alone)",
                  low=0.0),
        Parameter("period", float(period), "s", "controller sample period Ts", low=1e-5, high=0.05),
        Parameter("gravity_feedforward", bool(gravity_feedforward), "",
                  "add the exact gravity torque g(q_d) as a-priori estimate τ̂_d"),
        Parameter("inertia_estimate_scale", float(inertia_estimate_scale), "",
                  "M̂ = scale · diag M(q0) of the nominal model (estimate error)", low=0.05,
                  high=20.0),
        Parameter("payload_mass", float(payload_mass), "kg",
                  "point mass at the flange of the simulated robot (unknown to the controller)",
                  low=0.0, high=50.0),
        Parameter("omega_n", 20.0, "rad/s", "P-D natural frequency, every joint (Kp = ωn²)",
                  low=1e-2),
        Parameter("zeta", 1.0, "", "P-D damping factor, every joint (Kv = 2ζωn)", low=1e-3),
        Parameter("viscous_friction", True, "", "viscous joint friction BG² in the simulated robot"),
        Parameter("centre", tuple(d["centre"]), "m", "rectangle centre (base frame x, y, z)"),
        Parameter("width", d["width"], "m", "first side length (along the plane's first axis)",
                  low=1e-3),
        Parameter("height", d["height"], "m", "second side length", low=1e-3),
        Parameter("plane", d["plane"], "", "plane of the rectangle (yz: vertical, facing the "
                  "robot; xy: horizontal; xz: vertical through the base)",
                  choices=tuple(RECTANGLE_PLANES)),
        Parameter("speed", d["speed"], "m/s", "cruise speed along the sides", low=1e-3),
        Parameter("ramp_time", d["ramp_time"], "s",
                  "constant acceleration/deceleration time at each corner", low=1e-3),
        Parameter("start_hold", d["start_hold"], "s", "rest on the first corner before moving",
                  low=0.0),
        Parameter("end_hold", d["end_hold"], "s", "rest after the last side", low=0.0),
        Parameter("path_rate", d["path_rate"], "Hz", "IK sampling rate of the path (quintic "
                  "Hermite interpolation between samples)", low=10.0, high=5000.0),
        Parameter("accuracy", 1e-8, "", "integrator target accuracy (RK3, steps <= Ts)",
                  low=1e-14, high=1e-2),
    )


def _controller_kwargs(params: dict, q0) -> dict:
    return dict(omega_r=params["omega_r"], period=params["period"], omega_n=params["omega_n"],
                zeta=params["zeta"],
                inertia_estimate=start_inertia_estimate(q0, params["inertia_estimate_scale"]),
                gravity_feedforward=params["gravity_feedforward"],
                payload_mass=params["payload_mass"],
                viscous_friction=params["viscous_friction"])


def _run_once(params: dict, trajectory: JointTrajectory) -> dict:
    system = build_rectangle_diagram(trajectory, **_controller_kwargs(params, trajectory.q[0]))
    return simulate_rectangle(system, params["duration"], accuracy=params["accuracy"])


_PD_KEYS = ("duration", "period", "inertia_estimate_scale", "payload_mass", "omega_n", "zeta",
            "viscous_friction", "centre", "width", "height", "plane", "speed", "ramp_time",
            "start_hold", "end_hold", "path_rate", "accuracy")


@functools.lru_cache(maxsize=16)
def _pd_reference_cached(key: tuple) -> dict:
    params = dict(key)
    params.update(omega_r=0.0, gravity_feedforward=False)
    path, trajectory = rectangle_trajectory(params)
    run = _run_once(params, trajectory)
    _, e = cartesian_errors(path, run["t"], run["q"])
    return {"t": run["t"], "error": e, "diverged": run["diverged"]}


def _pd_reference(params: dict) -> dict:
    """P-D alone (ωr = 0, no feed-forward) with the other parameters of ``params`` (cached)."""
    return _pd_reference_cached(tuple((k, params[k]) for k in _PD_KEYS))


def _is_pd_alone(params: dict) -> bool:
    return params["omega_r"] == 0.0 and not params["gravity_feedforward"]


def _windows(t, path: RectanglePath):
    """Masks: motion phase (t >= start_hold), near a corner (±ramp_time), cruise speed."""
    motion = t >= path.start_hold
    corners = np.zeros(t.shape, bool)
    for tc in path.corner_times:
        corners |= np.abs(t - tc) <= path.ramp_time
    cruise = np.zeros(t.shape, bool)
    for t0, side in zip(path.side_start_times, path.sides):
        cruise |= (t > t0 + path.ramp_time) & (t < t0 + side.duration - path.ramp_time)
    return motion, corners & motion, cruise


def _masked_max(x, mask):
    return float(x[mask].max()) if np.any(mask) else float("nan")


def _error_metrics(path: RectanglePath, t, e, diverged: bool) -> dict:
    norm = np.linalg.norm(e, axis=1)
    motion, corners, cruise = _windows(t, path)
    if diverged:  # the error is unbounded: no finite summary
        inf = float("inf")
        return {k: inf for k in ("max_cartesian_error", "rms_cartesian_error", "max_error_x",
                                 "max_error_y", "max_error_z", "max_cartesian_error_motion",
                                 "rms_cartesian_error_motion", "max_error_at_corners",
                                 "max_error_cruise", "start_transient_error",
                                 "final_cartesian_error")}
    return {
        "max_cartesian_error": float(norm.max()),
        "rms_cartesian_error": float(np.sqrt(np.mean(norm ** 2))),
        "max_error_x": float(np.abs(e[:, 0]).max()),
        "max_error_y": float(np.abs(e[:, 1]).max()),
        "max_error_z": float(np.abs(e[:, 2]).max()),
        "max_cartesian_error_motion": _masked_max(norm, motion),
        "rms_cartesian_error_motion": (float(np.sqrt(np.mean(norm[motion] ** 2)))
                                       if motion.any() else float("nan")),
        "max_error_at_corners": _masked_max(norm, corners),
        "max_error_cruise": _masked_max(norm, cruise),
        "start_transient_error": _masked_max(norm, t < path.start_hold),
        "final_cartesian_error": float(norm[-1]),
    }


def run_rectangle(params: dict, ctx) -> dict:
    """Run one rectangle experiment (any of :data:`RECTANGLE_EXPERIMENTS`) into ``ctx``."""
    path, trajectory = rectangle_trajectory(params)
    run = _run_once(params, trajectory)
    t = run["t"]
    p, e = cartesian_errors(path, t, run["q"])
    metrics = _error_metrics(path, t, e, run["diverged"])
    if _is_pd_alone(params):
        ref = {"t": t, "error": e, "diverged": run["diverged"]}
    else:
        ref = _pd_reference(params)
    ref_max = (float("inf") if ref["diverged"]
               else float(np.linalg.norm(ref["error"], axis=1).max()))
    metrics["pd_max_cartesian_error"] = ref_max
    metrics["error_ratio_to_pd"] = (1.0 if _is_pd_alone(params) and not run["diverged"]
                                    else metrics["max_cartesian_error"] / ref_max)
    metrics["max_torque"] = (float("inf") if run["diverged"] else
                             float(np.abs(run["torque"]).max()) if t.size else float("nan"))
    metrics["diverged"] = float(run["diverged"])
    metrics["divergence_time"] = run["divergence_time"]
    loop = dict(omega_n=params["omega_n"], zeta=params["zeta"], omega_r=params["omega_r"],
                inertia_estimate=start_inertia_estimate(trajectory.q[0],
                                                        params["inertia_estimate_scale"]),
                payload_mass=params["payload_mass"], viscous_friction=params["viscous_friction"])
    metrics["sampled_loop_spectral_radius"] = sampled_loop_spectral_radius(
        trajectory.q[0], period=params["period"], **loop)
    metrics["max_stable_period"] = max_stable_period(trajectory.q[0], **loop)

    ctx.save_signals("rectangle_run", t=t, q=run["q"], qdot=run["qdot"],
                     q_desired=run["q_desired"], position=p, position_desired=p - e, error=e,
                     torque=run["torque"], disturbance_estimate=run["disturbance_estimate"],
                     pd_t=ref["t"], pd_error=ref["error"])
    if ctx.plots:
        _plots(ctx, params, path, run, e, ref)
    if ctx.animate and t.size > 1:
        _animate(ctx, params, path, t, run["q"])
    return metrics


def _label(params: dict) -> str:
    if _is_pd_alone(params):
        s = "P-D alone"
    elif params["omega_r"] == 0.0:
        s = "P-D + exact gravity feed-forward"
    else:
        s = f"P-D + observer (ωr = {params['omega_r']:g} 1/s)"
        if params["gravity_feedforward"]:
            s += " + gravity feed-forward"
    s += f", Ts = {1e3 * params['period']:g} ms"
    if params["inertia_estimate_scale"] != 1.0:
        s += f", M̂ × {params['inertia_estimate_scale']:g}"
    if params["payload_mass"] > 0.0:
        s += f", payload {params['payload_mass']:g} kg"
    return s


def _plots(ctx, params, path, run, e, ref) -> None:
    import matplotlib.pyplot as plt

    t = run["t"]
    label = _label(params)
    pd_alone = _is_pd_alone(params)
    scale = 1.0 if pd_alone else 100.0
    diverged = run["diverged"]
    if diverged:
        scale = 1.0
    fig, axes = plt.subplots(3, 1, figsize=(8.0, 7.5), sharex=True)
    for j, (ax, name) in enumerate(zip(axes, "xyz")):
        if not pd_alone:
            ax.plot(ref["t"], ref["error"][:, j], ":", color="0.35", lw=1.2,
                    label="P-D alone (×1)")
        ax.plot(t, scale * e[:, j], "-", color="tab:blue", lw=1.2,
                label=f"{label} (×{scale:g})")
        for tc in path.corner_times:
            ax.axvline(tc, color="0.85", lw=0.8, zorder=0)
        ax.set_ylabel(f"{name} error (m)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="best")
    axes[-1].set_xlabel("time (s)")
    title = "Position errors in the x-y-z frame of the work space (Figs. 8-9 style)"
    if diverged:
        title += f"\nDIVERGED at t = {run['divergence_time']:.3f} s"
    axes[0].set_title(title, fontsize=9)
    fig.tight_layout()
    ctx.save_figure(fig, "cartesian_errors",
                    f"Flange position error p(q) − p_d(t) in the base frame: {label}"
                    + ("" if pd_alone or diverged else " ×100") +
                    "; P-D alone with the same parameters ×1 (dotted), as the paper's Figs. 8-9. "
                    "Grey lines: corners (end effector at rest).")

    fig = joint_figure(t, [run["q_desired"] - run["q"]], ylabel="q_d − q (rad)",
                       title=f"Joint errors: {label}")
    ctx.save_figure(fig, "joint_errors", f"Joint position errors, {label}.")

    fig, axes = plt.subplots(2, 1, figsize=(8.0, 6.0), sharex=True)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for j in range(_N):
        axes[0].plot(t, run["torque"][:, j], color=colors[j], lw=1.0, label=JOINT_LABELS[j])
        axes[1].plot(t, run["disturbance_estimate"][:, j], color=colors[j], lw=1.0)
    axes[0].set_ylabel("motor torque τ_m (N·m)")
    axes[1].set_ylabel("observer estimate M̂Kr r (N·m)")
    axes[1].set_xlabel("time (s)")
    axes[0].legend(ncol=6, fontsize=8)
    axes[0].set_title(f"Torques: {label}", fontsize=9)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    ctx.save_figure(fig, "torques", "Held motor torques and observer disturbance estimates "
                                    "(zero without observer).")

    fig, axes = plt.subplots(1, 2, figsize=(10.0, 3.8))
    tt = np.linspace(0.0, path.duration, 1200)
    pp = path.position(tt)
    u, w = (int(np.flatnonzero(np.asarray(a))[0]) for a in RECTANGLE_PLANES[params["plane"]])
    axes[0].plot(pp[:, u], pp[:, w], "k-", lw=1.0)
    axes[0].plot(*path.corners[0, [u, w]], "o", color="tab:red", label="start corner")
    axes[0].set_xlabel(f"{'xyz'[u]} (m)")
    axes[0].set_ylabel(f"{'xyz'[w]} (m)")
    axes[0].set_aspect("equal")
    axes[0].legend(fontsize=8)
    axes[0].set_title(f"Rectangle {params['width']:g} m × {params['height']:g} m in the "
                      f"{params['plane']} plane", fontsize=9)
    axes[1].plot(tt, np.linalg.norm(path.velocity(tt), axis=1), "k-")
    axes[1].set_xlabel("time (s)")
    axes[1].set_ylabel("desired speed (m/s)")
    axes[1].set_title(f"{params['speed']:g} m/s, {params['ramp_time']:g} s ramps", fontsize=9)
    axes[1].grid(alpha=0.3)
    fig.tight_layout()
    ctx.save_figure(fig, "rectangle_path", "The desired path and its speed profile.")


def _animate(ctx, params, path, t, q) -> None:
    from pydrake.geometry import Rgba

    corners = np.ascontiguousarray(path.corners.T)

    def setup(meshcat):
        meshcat.SetLine("/rectangle_path", corners, 2.0, Rgba(0.9, 0.1, 0.1, 1.0))

    perturbation = (PumaPerturbation(payload_mass=params["payload_mass"])
                    if params["payload_mass"] > 0.0 else None)
    save_puma_animation(ctx, t, q, perturbation=perturbation, setup=setup)


@dataclass(frozen=True)
class _Spec:
    id: str
    title: str
    omega_r: float = 0.0
    period: float = 1e-3
    gravity_feedforward: bool = False
    inertia_estimate_scale: float = 1.0
    payload_mass: float = 0.0


_SPECS = (
    _Spec("dob-rect-pd", "Puma rectangle: P-D control alone (Fig. 8, dotted)"),
    _Spec("dob-rect-pd-gravity", "Puma rectangle: P-D + exact gravity feed-forward (Fig. 8, broken)",
          gravity_feedforward=True),
    _Spec("dob-rect-dob-1000-1ms", "Puma rectangle: P-D + observers, ωr = 1000 1/s, Ts = 1 ms "
          "(Figs. 8-9, full)", omega_r=1000.0),
    _Spec("dob-rect-dob-143-1ms", "Puma rectangle: P-D + observers, ωr = 143 1/s, Ts = 1 ms "
          "(Fig. 9, broken)", omega_r=143.0),
    _Spec("dob-rect-dob-1000-2ms", "Puma rectangle: P-D + observers, ωr = 1000 1/s, Ts = 2 ms "
          "(Fig. 9, dotted)", omega_r=1000.0, period=2e-3),
    _Spec("dob-rect-dob-inertia-plus20", "Puma rectangle: P-D + observers, inertia estimate +20 %",
          omega_r=1000.0, inertia_estimate_scale=1.2),
    _Spec("dob-rect-dob-inertia-minus20", "Puma rectangle: P-D + observers, inertia estimate −20 %",
          omega_r=1000.0, inertia_estimate_scale=0.8),
    _Spec("dob-rect-dob-load-10kg", "Puma rectangle: P-D + observers, 10 kg payload unknown to "
          "the controller", omega_r=1000.0, payload_mass=10.0),
)

#: Ids of the eight rectangle experiments.
RECTANGLE_EXPERIMENTS = tuple(s.id for s in _SPECS)

_DESCRIPTION = (
    "Puma 560 (continuous MultibodyPlant, viscous friction) whose flange follows a 0.3 m × 0.2 m "
    "rectangle in the vertical plane x = 0.55 m at 0.25 m/s with 0.2 s ramps at the corners "
    "(0.5 s rest before and after), driven by the discrete bank of P-D controllers "
    "(ωn = 20 rad/s, ζ = 1, acceleration feed-forward, M̂ = diag M(q0)) with or without "
    "disturbance observers and exact gravity feed-forward, torque held between samples.  "
    "Metrics: workspace position errors, their ratio to P-D alone with the same parameters, "
    "divergence, and the linearized sampled loop's spectral radius and stability limit on Ts.")

for _spec in _SPECS:
    register(Experiment(
        id=_spec.id,
        title=_spec.title,
        source="003 Figs. 7-9",
        description=_DESCRIPTION,
        parameters=_parameters(omega_r=_spec.omega_r, period=_spec.period,
                               gravity_feedforward=_spec.gravity_feedforward,
                               inertia_estimate_scale=_spec.inertia_estimate_scale,
                               payload_mass=_spec.payload_mass),
        run=run_rectangle,
        metrics=RECTANGLE_METRICS,
        tags=("003", "puma", "rectangle"),
    ))


# ----------------------------------------------------------------------------------------------
# Claims (003 Figs. 8-9 and the robustness sentence)
# ----------------------------------------------------------------------------------------------

#: "~100× better": closer to 100× than to 10× on a log scale.
_HUNDREDFOLD = 10.0 ** -1.5
#: "≈": within 20 %.
_ABOUT = 1.2
#: "barely worse", "insensitive", "does not decrease the accuracy": at most 1.5×.
_NOT_SIGNIFICANTLY = 1.5


def _m(m, exp, name):
    return claim_metric(m.get(exp, {}), name)


def _fmt(x, unit="m"):
    if np.isnan(x):
        return "n/a (not measured or diverged)"
    if not np.isfinite(x):
        return "unbounded (diverged)"
    return f"{x:.3g} {unit}".strip()


def _claim_observer_vs_gravity(m) -> ClaimResult:
    obs = _m(m, "dob-rect-dob-1000-1ms", "max_cartesian_error")
    grav = _m(m, "dob-rect-pd-gravity", "max_cartesian_error")
    obs_rms = _m(m, "dob-rect-dob-1000-1ms", "rms_cartesian_error")
    grav_rms = _m(m, "dob-rect-pd-gravity", "rms_cartesian_error")
    holds = bool(np.isfinite(obs) and np.isfinite(grav) and obs <= _ABOUT * grav)
    return ClaimResult(
        f"max error {_fmt(obs)} with observers (ωr = 1000, Ts = 1 ms) vs {_fmt(grav)} with exact "
        f"gravity feed-forward (RMS {_fmt(obs_rms)} vs {_fmt(grav_rms)}); ratio "
        f"{obs / grav:.3g} (judged: ≤ {_ABOUT:g})", holds)


def _claim_hundredfold(exp, what):
    def evaluate(m) -> ClaimResult:
        ratio = _m(m, exp, "error_ratio_to_pd")
        err = _m(m, exp, "max_cartesian_error")
        pd = _m(m, exp, "pd_max_cartesian_error")
        holds = bool(np.isfinite(ratio) and ratio <= _HUNDREDFOLD)
        return ClaimResult(
            f"{what}: max error {_fmt(err)} vs {_fmt(pd)} for P-D alone, i.e. "
            f"{1.0 / ratio:.3g}× better (judged: ≥ {1.0 / _HUNDREDFOLD:.3g}×, closer to 100× "
            f"than to 10×)" if np.isfinite(ratio) and ratio > 0 else f"{what}: no finite ratio",
            holds)
    return evaluate


def _claim_omega143(m) -> ClaimResult:
    a = _m(m, "dob-rect-dob-1000-1ms", "max_cartesian_error_motion")
    b = _m(m, "dob-rect-dob-143-1ms", "max_cartesian_error_motion")
    sa = _m(m, "dob-rect-dob-1000-1ms", "start_transient_error")
    sb = _m(m, "dob-rect-dob-143-1ms", "start_transient_error")
    rb = _m(m, "dob-rect-dob-143-1ms", "error_ratio_to_pd")
    holds = bool(np.isfinite(a) and np.isfinite(b) and b <= _NOT_SIGNIFICANTLY * a)
    return ClaimResult(
        f"max error during the motion {_fmt(b)} with ωr = 143 vs {_fmt(a)} with ωr = 1000 "
        f"({b / a:.3g}×; judged: ≤ {_NOT_SIGNIFICANTLY:g}×); start transient {_fmt(sb)} vs "
        f"{_fmt(sa)}; still {1.0 / rb:.3g}× better than P-D alone", holds)


def _claim_two_ms(m) -> ClaimResult:
    a = _m(m, "dob-rect-dob-1000-1ms", "max_cartesian_error_motion")
    b = _m(m, "dob-rect-dob-1000-2ms", "max_cartesian_error_motion")
    div = _m(m, "dob-rect-dob-1000-2ms", "diverged")
    when = _m(m, "dob-rect-dob-1000-2ms", "divergence_time")
    rho = _m(m, "dob-rect-dob-1000-2ms", "sampled_loop_spectral_radius")
    ts_max = _m(m, "dob-rect-dob-1000-2ms", "max_stable_period")
    tail = (f"; the sampled loop linearized at the start has spectral radius {rho:.3g} at "
            f"Ts = 2 ms and is stable only for Ts < {1e3 * ts_max:.3g} ms (P-D and observers "
            f"both sampled at Ts here; the paper changed it for the observers only)")
    if div == 1.0:
        return ClaimResult(f"with Ts = 2 ms the closed loop is unstable: the run diverged at "
                           f"t = {when:.3g} s" + tail, False)
    ca = _m(m, "dob-rect-dob-1000-1ms", "max_error_at_corners")
    cb = _m(m, "dob-rect-dob-1000-2ms", "max_error_at_corners")
    holds = bool(np.isfinite(a) and np.isfinite(b) and b <= _NOT_SIGNIFICANTLY * a)
    return ClaimResult(
        f"max error during the motion {_fmt(b)} at Ts = 2 ms vs {_fmt(a)} at 1 ms ({b / a:.3g}×; "
        f"judged: ≤ {_NOT_SIGNIFICANTLY:g}×); near the corners {_fmt(cb)} vs {_fmt(ca)}" + tail,
        holds)


def _claim_inertia(m) -> ClaimResult:
    nominal = _m(m, "dob-rect-dob-1000-1ms", "max_cartesian_error")
    plus = _m(m, "dob-rect-dob-inertia-plus20", "max_cartesian_error")
    minus = _m(m, "dob-rect-dob-inertia-minus20", "max_cartesian_error")
    holds = bool(all(np.isfinite([nominal, plus, minus]))
                 and max(plus, minus) <= _NOT_SIGNIFICANTLY * nominal)
    return ClaimResult(
        f"max error {_fmt(plus)} with M̂ +20 %, {_fmt(minus)} with M̂ −20 %, {_fmt(nominal)} with "
        f"the nominal estimate ({plus / nominal:.3g}× and {minus / nominal:.3g}×; judged: both "
        f"≤ {_NOT_SIGNIFICANTLY:g}×)", holds)


def _claim_load(m) -> ClaimResult:
    load = _m(m, "dob-rect-dob-load-10kg", "max_cartesian_error")
    ratio = _m(m, "dob-rect-dob-load-10kg", "error_ratio_to_pd")
    pd = _m(m, "dob-rect-dob-load-10kg", "pd_max_cartesian_error")
    nominal = _m(m, "dob-rect-dob-1000-1ms", "max_cartesian_error")
    holds = bool(np.isfinite(ratio) and ratio <= 0.1)
    return ClaimResult(
        f"max error {_fmt(load)} with a 10 kg payload ({load / nominal:.3g}× the unloaded "
        f"{_fmt(nominal)}), against {_fmt(pd)} for P-D alone with the same payload "
        f"({1.0 / ratio:.3g}× better; judged: ≥ 10× better)", holds)


_OBS = "dob-rect-dob-1000-1ms"

register_claim(Claim(
    id="003-fig8-observer-vs-gravity",
    source="003 Fig. 8",
    text="High-gain disturbance observers (ωr = 1000 s⁻¹, Ts = 1 ms) give workspace position "
         "errors slightly smaller than exact feed-forward compensation of gravity.",
    paper_value="observer errors ≈ or below gravity feed-forward",
    experiments=(_OBS, "dob-rect-pd-gravity"),
    evaluate=_claim_observer_vs_gravity,
))
register_claim(Claim(
    id="003-fig8-observer-100x",
    source="003 Fig. 8",
    text="With the observers the accuracy is about 100 times better than with P-D control alone.",
    paper_value="~100× better than P-D alone",
    experiments=(_OBS,),
    evaluate=_claim_hundredfold(_OBS, "observers ωr = 1000, Ts = 1 ms"),
))
register_claim(Claim(
    id="003-fig8-gravity-100x",
    source="003 Fig. 8",
    text="With exact gravity feed-forward the accuracy is also about 100 times better than with "
         "P-D control alone.",
    paper_value="~100× better than P-D alone",
    experiments=("dob-rect-pd-gravity",),
    evaluate=_claim_hundredfold("dob-rect-pd-gravity", "exact gravity feed-forward"),
))
register_claim(Claim(
    id="003-fig9-omega143",
    source="003 Fig. 9",
    text="Reducing the observer gains by a factor of 7 (ωr = 143 s⁻¹) does not decrease the "
         "performance significantly, except for short larger pulses at the very beginning.",
    paper_value="barely worse than ωr = 1000 (except start pulses)",
    experiments=(_OBS, "dob-rect-dob-143-1ms"),
    evaluate=_claim_omega143,
))
register_claim(Claim(
    id="003-fig9-ts-2ms",
    source="003 Fig. 9",
    text="Setting Ts = 2 ms (the stability limit of the secondary velocity loops) leads to short, "
         "relatively large transients at each corner but does not decrease the tracking accuracy.",
    paper_value="corner transients, same accuracy",
    experiments=(_OBS, "dob-rect-dob-1000-2ms"),
    evaluate=_claim_two_ms,
))
register_claim(Claim(
    id="003-robust-inertia-20pct",
    source="003 Simulation results",
    text="The control system is insensitive to overestimation (+20 %) or underestimation "
         "(−20 %) of the inertia matrix.",
    paper_value="insensitive to ±20 % inertia error",
    experiments=(_OBS, "dob-rect-dob-inertia-plus20", "dob-rect-dob-inertia-minus20"),
    evaluate=_claim_inertia,
))
register_claim(Claim(
    id="003-robust-load-10kg",
    source="003 Simulation results",
    text="The control system is fairly robust versus the load (up to 10 kg) carried by the end "
         "effector.",
    paper_value="fairly robust up to 10 kg",
    experiments=(_OBS, "dob-rect-dob-load-10kg"),
    evaluate=_claim_load,
))


# ----------------------------------------------------------------------------------------------
# Block schemes
# ----------------------------------------------------------------------------------------------

def _scheme(**overrides) -> Diagram:
    defaults = {p.name: p.default for p in _parameters()}
    defaults.update(overrides)
    _, trajectory = rectangle_trajectory(defaults)
    return build_rectangle_diagram(trajectory, **_controller_kwargs(defaults,
                                                                    trajectory.q[0])).diagram


def build_fig7_scheme() -> Diagram:
    """The ``dob-rect-dob-1000-1ms`` diagram (Fig. 7 for every joint), default parameters."""
    return _scheme(omega_r=1000.0)


def build_fig8_gravity_scheme() -> Diagram:
    """The ``dob-rect-pd-gravity`` diagram (P-D + exact gravity feed-forward), defaults."""
    return _scheme(gravity_feedforward=True)


register_scheme(BlockScheme(
    name="dob_fig7_puma_pd_observer",
    figure="003 Fig. 7",
    title="Puma rectangle: bank of discrete P-D controllers with disturbance observers "
          "(numerical-integrator models), ωr = 1000 1/s, Ts = 1 ms, on the continuous robot",
    build=build_fig7_scheme,
))
register_scheme(BlockScheme(
    name="dob_fig8_puma_pd_gravity",
    figure="003 Fig. 8 (broken lines)",
    title="Puma rectangle: discrete P-D controllers with exact gravity feed-forward τ̂_d = g(q_d)",
    build=build_fig8_gravity_scheme,
))
