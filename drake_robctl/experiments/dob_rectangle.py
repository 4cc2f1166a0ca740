"""Rectangular-path experiments of document 003 on the Puma 560 (Gorez & Galardini 1991, Figs. 7-9).

The paper's PUMA 562 end effector follows a rectangle "at constant velocity except for short
acceleration and deceleration periods after and before the end-corners"; Figs. 8-9 plot the
x-y-z position errors in the work space for P-D control alone, P-D with exact gravity
feed-forward and P-D with disturbance observers (ωr = 1000 s⁻¹ or 143 s⁻¹, Ts = 1 ms or 2 ms),
and the text reports ±20 % inertia-estimate errors and a load of up to 10 kg.

Setting (our choices where the paper gives nothing; all are parameters)
-----------------------------------------------------------------------
* **Robot**: the Puma 560 ``MultibodyPlant`` (Corke's model) **without friction**
  (``viscous_friction=False``): the paper's analysis assumes "that friction is negligibly
  small" (003, Fig. 3) and lists friction among the unmodelled "loading efforts", and its
  gravity feed-forward is the "exact compensation of the disturbing torques" (Conclusions),
  which it is only on a frictionless robot; ``viscous_friction=True`` adds Corke's viscous
  joint friction :math:`BG^2` (no Coulomb friction) uncompensated, our earlier default.
  **Continuous-time**, integrated by Drake's
  error-controlled RK3 with steps of at most the controller period.  The controller is the
  discrete bank of P-D controllers
  (:class:`~drake_robctl.controllers.discrete_pd_bank.DiscretePDBank`, :math:`T_s`) and of
  disturbance observers
  (:class:`~drake_robctl.observers.discrete_disturbance_observer.DiscreteDisturbanceObserver`,
  :math:`T_o`) whose torque is held (zero-order hold) between samples: a digital controller
  on a continuous robot, as in the paper.
* **Path**: a 0.3 m (along y) × 0.2 m (along z) rectangle in the vertical plane x = 0.55 m in
  front of the robot, centred at (0.55, 0, −0.2) m in the base frame (shoulder height is
  z = 0), tool pointing along +x (the orientation of the named pose ``qn``), 0.2 s constant
  accelerations / decelerations at the corners, on the "run" IK branch (right arm, elbow up,
  no wrist flip; manipulability ≥ 0.083, ``|q5|`` ≥ 0.99 rad); 0.5 s at rest on the first corner
  before the motion and 0.5 s after.  The paper gives neither the rectangle's size nor its
  speed, but its Figs. 8-9 span 8 s (time axes 0-8000 ms): the cruise speed is the one that
  makes the run last those 8 s, 1/6.2 ≈ 0.161 m/s (0.81 m/s² at the corners;
  :data:`~drake_robctl.planners.rectangle.PAPER_TIMED_SPEED`).  ``speed=0.25`` is our
  earlier default (1.25 m/s² at the corners, 5.8 s in all).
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
* **Two rates**: the P-D bank and the observer bank are separate discrete blocks, each with
  its own period.  The paper raises the sampling interval "for the disturbance observers
  only" to 2 ms: ``dob-rect-dob-1000-2ms`` (P-D at 1 ms) and, at the same two rates, the
  −20 % inertia estimate ``dob-rect-dob-2ms-inertia-minus20``;
  ``dob-rect-dob-1000-2ms-single-rate`` samples both at 2 ms.
* **Sensitivity runs** (not the paper's setting): ``dob-rect-pd-gravity-viscous`` (Corke's
  viscous friction on, same path), ``dob-rect-pd-gravity-viscous-fast`` and
  ``dob-rect-dob-1000-1ms-viscous-fast`` (friction on and the 0.25 m/s, 5.8 s path: our
  earlier setting) show how much the "100 times better than P-D alone" ratios of Fig. 8 owe
  to these two choices; the claims report them beside the judged ratio.

Layout: the block scheme is
:func:`~drake_robctl.schemes.puma_disturbance_observer.puma_pd_observer_bank_loop`, the path
:func:`~drake_robctl.planners.rectangle.puma_rectangle`, the error summary
:mod:`drake_robctl.analysis.rectangle_tracking`, the linear analysis of the sampled loop :mod:`drake_robctl.analysis.sampled_loop` (Drake's
linearizations of the simulated plant and of the controller itself), the figures
:mod:`drake_robctl.experiments.dob_figures`.

Metrics
-------
``max_cartesian_error``, ``rms_cartesian_error`` (m): max and RMS over the run of
:math:`|p(q) - p_d(t)|` (flange position by forward kinematics of the simulated joint angles
against the exact rectangle); ``max_error_x/y/z``: max of each component's magnitude;
``error_ratio_to_pd``: ``max_cartesian_error`` over that of P-D alone run with the same
parameters (a second simulation in the same run, omega_r = 0 and no feed-forward; 1 for P-D
alone itself).  More: errors during the motion only, at the corners and at cruise speed, in
the start transient; the torque peak; whether the run diverged and when (``divergence_time``:
when some state of the scheme, robot or block, first exceeds 10⁴, checked every 5 ms);
``sampled_loop_spectral_radius``: the spectral radius of the sampled closed loop linearized at
the start configuration, per hyper-period (1 ms, or 2 ms with a 2 ms period), from
:func:`~drake_robctl.analysis.sampled_loop.lifted_loop_matrix`; ``max_stable_period``: the
largest P-D period ``Ts`` for which that loop is stable, every block resampled with the ratio
``observer_period / period`` kept.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from drake_robctl.analysis.rectangle_tracking import (
    cartesian_errors,
    rectangle_error_metrics,
)
from drake_robctl.analysis.sampled_loop import (
    lifted_loop_matrix,
    max_stable_period,
    spectral_radius,
)
from drake_robctl.experiments import dob_figures as figures
from drake_robctl.experiments.common import save_puma_animation
from drake_robctl.experiments.registry import (
    MAX_SIMULATED_TIME,
    Claim,
    ClaimResult,
    Parameter,
    claim_metric,
    register_claim,
)
from drake_robctl.experiments.skeleton import define_experiment
from drake_robctl.planners.rectangle import (
    RECTANGLE_PLANES,
    RectanglePath,
    RectangleTask,
    puma_rectangle,
)
from drake_robctl.planners.trajectory import JointTrajectory
from drake_robctl.plants.puma560 import PumaPerturbation
from drake_robctl.schemes.puma_disturbance_observer import (
    PD_OMEGA_N,
    PD_ZETA,
    BankRun,
    puma_pd_observer_bank_loop,
    simulate_bank,
    start_inertia_estimate,
)
from drake_robctl.schemes.scheme import Scheme
from drake_robctl.validation import as_vector

__all__ = [
    "RECTANGLE_METRICS",
    "RECTANGLE_EXPERIMENTS",
    "DEFAULT_DURATION",
    "RectangleStudy",
    "rectangle_task",
    "rectangle_study",
    "rectangle_metrics",
]

_N = 6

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

#: Units of the rectangle metrics (the Cartesian errors are in metres, as the analysis returns them).
RECTANGLE_METRIC_UNITS = {
    **{name: "m" for name in RECTANGLE_METRICS if "error" in name and name != "error_ratio_to_pd"},
    "max_torque": "N·m",
    "divergence_time": "s",
    "max_stable_period": "s",
}

_TASK = RectangleTask()
#: Full length of the default run (s): holds plus four sides.
DEFAULT_DURATION = round(_TASK.duration, 9)


def rectangle_task(params: dict) -> RectangleTask:
    """The :class:`~drake_robctl.planners.rectangle.RectangleTask` of the path entries of ``params``."""
    return RectangleTask(centre=tuple(float(c) for c in as_vector("centre", params["centre"], 3)),
                         width=float(params["width"]), height=float(params["height"]),
                         plane=str(params["plane"]), speed=float(params["speed"]),
                         ramp_time=float(params["ramp_time"]),
                         start_hold=float(params["start_hold"]),
                         end_hold=float(params["end_hold"]), path_rate=float(params["path_rate"]))


# ----------------------------------------------------------------------------------------------
# The study
# ----------------------------------------------------------------------------------------------

def _parameters(*, omega_r=0.0, period=1e-3, observer_period=None, gravity_feedforward=False,
                inertia_estimate_scale=1.0, payload_mass=0.0, viscous_friction=False,
                speed=None) -> tuple[Parameter, ...]:
    d = _TASK if speed is None else RectangleTask(speed=speed)
    return (
        Parameter("duration", round(d.duration, 9), "s",
                  "simulated time (the default covers holds and the whole rectangle)",
                  low=1e-3, high=MAX_SIMULATED_TIME),
        Parameter("omega_r", float(omega_r), "1/s", "observer gain Kr = bandwidth (0: P-D alone)",
                  low=0.0),
        Parameter("period", float(period), "s", "P-D bank sample period Ts", low=1e-5, high=0.05),
        Parameter("observer_period", float(period if observer_period is None else observer_period),
                  "s", "disturbance-observer sample period To (the paper's Fig. 9, dotted: "
                  "2 ms with P-D at 1 ms)", low=1e-5, high=0.05),
        Parameter("gravity_feedforward", bool(gravity_feedforward), "",
                  "add the exact gravity torque g(q_d) as a-priori estimate τ̂_d"),
        Parameter("inertia_estimate_scale", float(inertia_estimate_scale), "",
                  "M̂ = scale · diag M(q0) of the nominal model (estimate error)", low=0.05,
                  high=20.0),
        Parameter("payload_mass", float(payload_mass), "kg",
                  "point mass at the flange of the simulated robot (unknown to the controller)",
                  low=0.0, high=50.0),
        Parameter("omega_n", PD_OMEGA_N, "rad/s", "P-D natural frequency, every joint (Kp = ωn²)",
                  low=1e-2),
        Parameter("zeta", PD_ZETA, "", "P-D damping factor, every joint (Kv = 2ζωn)", low=1e-3),
        Parameter("viscous_friction", bool(viscous_friction), "",
                  "Corke's viscous joint friction BG² in the simulated robot, uncompensated "
                  "(off: the paper's 'friction negligibly small')"),
        Parameter("centre", tuple(d.centre), "m", "rectangle centre (base frame x, y, z)"),
        Parameter("width", d.width, "m", "first side length (along the plane's first axis)",
                  low=1e-3),
        Parameter("height", d.height, "m", "second side length", low=1e-3),
        Parameter("plane", d.plane, "", "plane of the rectangle (yz: vertical, facing the "
                  "robot; xy: horizontal; xz: vertical through the base)",
                  choices=tuple(RECTANGLE_PLANES)),
        Parameter("speed", d.speed, "m/s", "cruise speed along the sides (default: the run "
                  "lasts the paper's 8 s record; 0.25: our earlier 5.8 s path)", low=1e-3),
        Parameter("ramp_time", d.ramp_time, "s",
                  "constant acceleration/deceleration time at each corner",
                  low=1e-3, high=MAX_SIMULATED_TIME),
        Parameter("start_hold", d.start_hold, "s", "rest on the first corner before moving",
                  low=0.0, high=MAX_SIMULATED_TIME),
        Parameter("end_hold", d.end_hold, "s", "rest after the last side",
                  low=0.0, high=MAX_SIMULATED_TIME),
        Parameter("path_rate", d.path_rate, "Hz", "IK sampling rate of the path (quintic "
                  "Hermite interpolation between samples)", low=10.0, high=5000.0),
        Parameter("accuracy", 1e-8, "", "integrator target accuracy (RK3, steps <= Ts)",
                  low=1e-14, high=1e-2),
    )


def _scheme(params: dict, trajectory: JointTrajectory) -> Scheme:
    q0 = trajectory.q[0]
    return puma_pd_observer_bank_loop(
        trajectory, omega_r=params["omega_r"], period=params["period"],
        observer_period=params["observer_period"], omega_n=params["omega_n"], zeta=params["zeta"],
        inertia_estimate=start_inertia_estimate(q0, params["inertia_estimate_scale"]),
        gravity_feedforward=params["gravity_feedforward"], payload_mass=params["payload_mass"],
        viscous_friction=params["viscous_friction"])


_PD_KEYS = ("duration", "period", "inertia_estimate_scale", "payload_mass", "omega_n", "zeta",
            "viscous_friction", "centre", "width", "height", "plane", "speed", "ramp_time",
            "start_hold", "end_hold", "path_rate", "accuracy")


@functools.lru_cache(maxsize=16)
def _pd_reference_cached(key: tuple) -> dict:
    params = dict(key)
    params.update(omega_r=0.0, gravity_feedforward=False, observer_period=params["period"])
    path, trajectory = puma_rectangle(rectangle_task(params))
    run = simulate_bank(_scheme(params, trajectory), params["duration"],
                        accuracy=params["accuracy"])
    t = run.logs.time("state")
    _, e = cartesian_errors(path, t, run.logs["state"][:, :_N])
    return {"t": t, "error": e, "diverged": run.diverged}


def _pd_reference(params: dict) -> dict:
    """P-D alone (ωr = 0, no feed-forward) with the other parameters of ``params`` (cached)."""
    return _pd_reference_cached(tuple((k, params[k]) for k in _PD_KEYS))


def _is_pd_alone(params: dict) -> bool:
    return params["omega_r"] == 0.0 and not params["gravity_feedforward"]


@dataclass(frozen=True)
class RectangleStudy:
    """One rectangle run and its P-D-alone reference.

    Attributes
    ----------
    path : RectanglePath
    trajectory : JointTrajectory
    scheme : Scheme
        The simulated scheme (Fig. 7 or 8).
    run : BankRun
        Its logs and divergence.
    t, q, qdot, q_desired, torque, disturbance_estimate : ndarray
        The logged signals on the state's sample times (samples in rows).
    position, error : (N, 3) ndarray
        Flange position and its error against the rectangle (m).
    reference : dict
        P-D alone with the same parameters: ``t``, ``error``, ``diverged``.
    """

    path: RectanglePath
    trajectory: JointTrajectory
    scheme: Scheme
    run: BankRun
    t: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    q_desired: np.ndarray
    torque: np.ndarray
    disturbance_estimate: np.ndarray
    position: np.ndarray
    error: np.ndarray
    reference: dict

    @property
    def diverged(self) -> bool:
        return self.run.diverged


def rectangle_study(params: dict) -> RectangleStudy:
    """Simulate the scheme of ``params`` along its rectangle, and P-D alone with the rest equal.

    The robot starts at rest on the first corner; a diverging run is stopped and reported
    with its logs up to the divergence.
    """
    path, trajectory = puma_rectangle(rectangle_task(params))
    scheme = _scheme(params, trajectory)
    run = simulate_bank(scheme, params["duration"], accuracy=params["accuracy"])
    logs = run.logs
    t = logs.time("state")
    n = t.size
    x = logs["state"]
    p, e = cartesian_errors(path, t, x[:, :_N])
    if _is_pd_alone(params):
        reference = {"t": t, "error": e, "diverged": run.diverged}
    else:
        reference = _pd_reference(params)
    return RectangleStudy(path, trajectory, scheme, run, t, x[:, :_N], x[:, _N:],
                          logs["desired_state"][:n, :_N], logs["actuation"][:n],
                          logs["disturbance_estimate"][:n] if "disturbance_estimate" in logs
                          else np.zeros((n, _N)), p, e, reference)


# ----------------------------------------------------------------------------------------------
# Metrics
# ----------------------------------------------------------------------------------------------

def _sampled_loop_metrics(study: RectangleStudy, params: dict) -> dict:
    """Spectral radius of the sampled loop linearized at rest on the first corner (the lifted
    map over one hyper-period, max(Ts, To) here), and the largest P-D period for which it is
    stable (every block resampled, To/Ts kept)."""
    q0 = study.trajectory.q[0]

    def rho(scale: float) -> float:
        return spectral_radius(lifted_loop_matrix(study.scheme, q0, period_scale=scale))

    period = params["period"]
    return {"sampled_loop_spectral_radius": rho(1.0),
            "max_stable_period": max_stable_period(lambda ts: rho(ts / period))}


def rectangle_metrics(study: RectangleStudy, params: dict) -> dict:
    """Metrics of a rectangle experiment (see the module docstring)."""
    metrics = rectangle_error_metrics(study.path, study.t, study.error, study.diverged)
    ref = study.reference
    ref_max = (float("inf") if ref["diverged"]
               else float(np.linalg.norm(ref["error"], axis=1).max()))
    metrics["pd_max_cartesian_error"] = ref_max
    metrics["error_ratio_to_pd"] = (1.0 if _is_pd_alone(params) and not study.diverged
                                    else metrics["max_cartesian_error"] / ref_max)
    metrics["max_torque"] = (float("inf") if study.diverged else
                             float(np.abs(study.torque).max()) if study.t.size else float("nan"))
    metrics["diverged"] = float(study.diverged)
    metrics["divergence_time"] = study.run.divergence_time
    metrics.update(_sampled_loop_metrics(study, params))
    return metrics


def _record(study: RectangleStudy, params: dict, ctx) -> None:
    ctx.save_signals("signals", t=study.t, q=study.q, qdot=study.qdot,
                     q_desired=study.q_desired, position=study.position,
                     position_desired=study.position - study.error, error=study.error,
                     torque=study.torque, disturbance_estimate=study.disturbance_estimate,
                     pd_t=study.reference["t"], pd_error=study.reference["error"])
    if ctx.animate and study.t.size > 1:
        _animate(ctx, params, study.path, study.t, study.q)


def _animate(ctx, params, path, t, q) -> None:
    from pydrake.geometry import Rgba

    corners = np.ascontiguousarray(path.corners.T)

    def setup(meshcat):
        meshcat.SetLine("/rectangle_path", corners, 2.0, Rgba(0.9, 0.1, 0.1, 1.0))

    perturbation = (PumaPerturbation(payload_mass=params["payload_mass"])
                    if params["payload_mass"] > 0.0 else None)
    save_puma_animation(ctx, t, q, perturbation=perturbation, setup=setup)


def _figures(study: RectangleStudy, params: dict, ctx) -> None:
    figures.rectangle_figures(study, params, ctx, label=_label(params),
                              pd_alone=_is_pd_alone(params))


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
    if params["omega_r"] > 0.0 and params["observer_period"] != params["period"]:
        s += f" (observers {1e3 * params['observer_period']:g} ms)"
    if params["inertia_estimate_scale"] != 1.0:
        s += f", M̂ × {params['inertia_estimate_scale']:g}"
    if params["payload_mass"] > 0.0:
        s += f", payload {params['payload_mass']:g} kg"
    return s


# ----------------------------------------------------------------------------------------------
# The experiments
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class _Spec:
    id: str
    title: str
    omega_r: float = 0.0
    period: float = 1e-3
    observer_period: float | None = None
    gravity_feedforward: bool = False
    note: str = ""
    inertia_estimate_scale: float = 1.0
    payload_mass: float = 0.0
    viscous_friction: bool = False
    speed: float | None = None

    @property
    def schemes(self) -> tuple[str, ...]:
        """The catalog schemes of this case: Fig. 7 with observers, Fig. 8's gravity feed-forward
        loop without (P-D alone has no catalog picture of its own)."""
        if self.omega_r > 0.0 and not self.gravity_feedforward:
            two_rate = self.observer_period is not None and self.observer_period != self.period
            return ("dob_fig7_puma_two_rate" if two_rate else "dob_fig7_puma_pd_observer",)
        return ("dob_fig8_puma_pd_gravity",) if self.gravity_feedforward else ()


#: The paper's words for its two-rate run (Fig. 9, dotted).
_TWO_RATE_NOTE = (
    "The paper's two-rate setting: \"the effect of an increase of the sampling interval (for "
    "the disturbance observers only) is also examined; setting Ts = 2 ms (stability limit of "
    "the secondary velocity feedback loops) leads to short relatively large transients at each "
    "corner of the trajectory, but does not decrease the tracking accuracy\" (003, Simulation "
    "results): observers at To = 2 ms (ωr·To = 2, the limit), P-D bank at 1 ms.  ")

#: The sensitivity runs: our settings where the paper assumes no friction or gives no timing.
_SENSITIVITY_NOTE = (
    "Not the paper's setting: a sensitivity run of the Fig. 8 comparison to our modelling "
    "choices (Corke's viscous joint friction on and uncompensated, where the paper assumes "
    "friction 'negligibly small'; or the 0.25 m/s path of 5.8 s, where the paper's records "
    "last 8 s).  ")

_SPECS = (
    _Spec("dob-rect-pd", "Puma rectangle: P-D control alone (Fig. 8, dotted)"),
    _Spec("dob-rect-pd-gravity", "Puma rectangle: P-D + exact gravity feed-forward (Fig. 8, broken)",
          gravity_feedforward=True),
    _Spec("dob-rect-dob-1000-1ms", "Puma rectangle: P-D + observers, ωr = 1000 1/s, Ts = 1 ms "
          "(Figs. 8-9, full)", omega_r=1000.0),
    _Spec("dob-rect-dob-143-1ms", "Puma rectangle: P-D + observers, ωr = 143 1/s, Ts = 1 ms "
          "(Fig. 9, broken)", omega_r=143.0),
    _Spec("dob-rect-dob-1000-2ms", "Puma rectangle: P-D at 1 ms + observers at 2 ms, ωr = 1000 1/s "
          "(Fig. 9, dotted)", omega_r=1000.0, period=1e-3, observer_period=2e-3,
          note=_TWO_RATE_NOTE),
    _Spec("dob-rect-dob-1000-2ms-single-rate", "Puma rectangle: P-D and observers both at 2 ms, "
          "ωr = 1000 1/s (single-rate variant of Fig. 9, dotted)", omega_r=1000.0, period=2e-3,
          note="Single-rate variant: P-D bank and observers both sampled at Ts = 2 ms (not the "
               "paper's setting, which samples the observers only at 2 ms).  "),
    _Spec("dob-rect-dob-2ms-inertia-minus20", "Puma rectangle: P-D at 1 ms + observers at 2 ms, "
          "inertia estimate −20 %", omega_r=1000.0, period=1e-3, observer_period=2e-3,
          inertia_estimate_scale=0.8, note=_TWO_RATE_NOTE),
    _Spec("dob-rect-dob-inertia-plus20", "Puma rectangle: P-D + observers, inertia estimate +20 %",
          omega_r=1000.0, inertia_estimate_scale=1.2),
    _Spec("dob-rect-dob-inertia-minus20", "Puma rectangle: P-D + observers, inertia estimate −20 %",
          omega_r=1000.0, inertia_estimate_scale=0.8),
    _Spec("dob-rect-dob-load-10kg", "Puma rectangle: P-D + observers, 10 kg payload unknown to "
          "the controller", omega_r=1000.0, payload_mass=10.0),
    # Sensitivity of the Fig. 8 ratios to our choices where the paper is silent or assumes.
    _Spec("dob-rect-pd-gravity-viscous", "Puma rectangle: P-D + exact gravity feed-forward, "
          "Corke's viscous friction on (sensitivity of Fig. 8)", gravity_feedforward=True,
          viscous_friction=True, note=_SENSITIVITY_NOTE),
    _Spec("dob-rect-pd-gravity-viscous-fast", "Puma rectangle: P-D + exact gravity feed-forward, "
          "viscous friction, 0.25 m/s (our earlier setting; sensitivity of Fig. 8)",
          gravity_feedforward=True, viscous_friction=True, speed=0.25, note=_SENSITIVITY_NOTE),
    _Spec("dob-rect-dob-1000-1ms-viscous-fast", "Puma rectangle: P-D + observers, ωr = 1000 1/s, "
          "Ts = 1 ms, viscous friction, 0.25 m/s (our earlier setting; sensitivity of Fig. 8)",
          omega_r=1000.0, viscous_friction=True, speed=0.25, note=_SENSITIVITY_NOTE),
)

#: Ids of the rectangle experiments.
RECTANGLE_EXPERIMENTS = tuple(s.id for s in _SPECS)

_DESCRIPTION = (
    "Puma 560 (continuous MultibodyPlant, frictionless unless viscous_friction is on) whose "
    "flange follows a 0.3 m × 0.2 m rectangle in the vertical plane x = 0.55 m, at the speed "
    "that makes the run last the paper's 8 s record (1/6.2 ≈ 0.161 m/s) unless speed is set, "
    "with 0.2 s ramps at the corners "
    "(0.5 s rest before and after), driven by the discrete bank of P-D controllers "
    "(ωn = 20 rad/s, ζ = 1, acceleration feed-forward, M̂ = diag M(q0)) with or without "
    "disturbance observers (each block with its own sample period) and exact gravity "
    "feed-forward, torque held between samples.  "
    "Metrics: workspace position errors, their ratio to P-D alone with the same parameters, "
    "divergence, and the spectral radius of the linearized sampled loop (the lifted map over "
    "one hyper-period, composed from the blocks' own linearizations) and its stability limit "
    "on Ts.")

for _spec in _SPECS:
    define_experiment(
        id=_spec.id,
        title=_spec.title,
        source="003 Figs. 7-9",
        description=_spec.note + _DESCRIPTION,
        parameters=_parameters(omega_r=_spec.omega_r, period=_spec.period,
                               observer_period=_spec.observer_period,
                               gravity_feedforward=_spec.gravity_feedforward,
                               inertia_estimate_scale=_spec.inertia_estimate_scale,
                               payload_mass=_spec.payload_mass,
                               viscous_friction=_spec.viscous_friction, speed=_spec.speed),
        study=rectangle_study,
        measure=rectangle_metrics,
        figures=_figures,
        record=_record,
        metrics=RECTANGLE_METRICS,
        metric_units=RECTANGLE_METRIC_UNITS,
        schemes=_spec.schemes,
        tags=("003", "puma", "rectangle"),
    )


# ----------------------------------------------------------------------------------------------
# Claims (003 Figs. 8-9 and the robustness sentence)
# ----------------------------------------------------------------------------------------------

#: "100 times better": an improvement closer to 100× than to 10× or to 1000× on a log scale,
#: i.e. an error ratio in [10^-2.5, 10^-1.5] (316× to 31.6× better).
_HUNDREDFOLD = (10.0 ** -2.5, 10.0 ** -1.5)
#: "slightly smaller": smaller (ratio ≤ 1) but not by more than a factor 2 (ratio ≥ 0.5): the
#: paper plots both at the same ×100 scale in Fig. 8 and calls them "of the same order of
#: magnitude" (Conclusions); a factor 2 or more is not "slightly".
_SLIGHTLY_SMALLER = (0.5, 1.0)
#: "barely worse", "insensitive", "does not decrease the accuracy": at most 1.5×.
_NOT_SIGNIFICANTLY = 1.5
#: "fairly robust versus the load": the loaded observer's error at most 2× the unloaded one
#: (a looser bound than the 1.5× of "unsensitive", said of the inertia error in the same
#: sentence).
_FAIRLY_ROBUST = 2.0


def _m(m, exp, name):
    return claim_metric(m.get(exp, {}), name)


def _fmt(x, unit="m"):
    if np.isnan(x):
        return "n/a (not measured or diverged)"
    if not np.isfinite(x):
        return "unbounded (diverged)"
    return f"{x:.3g} {unit}".strip()


def _ratio(a, b) -> float:
    return a / b if np.isfinite(a) and np.isfinite(b) and b > 0 else float("nan")


def _in_band(x, band) -> bool:
    return bool(np.isfinite(x) and band[0] <= x <= band[1])


def _claim_observer_vs_gravity(m) -> ClaimResult:
    obs = _m(m, _OBS, "max_cartesian_error")
    grav = _m(m, "dob-rect-pd-gravity", "max_cartesian_error")
    obs_mo = _m(m, _OBS, "max_cartesian_error_motion")
    grav_mo = _m(m, "dob-rect-pd-gravity", "max_cartesian_error_motion")
    obs_rms = _m(m, _OBS, "rms_cartesian_error_motion")
    grav_rms = _m(m, "dob-rect-pd-gravity", "rms_cartesian_error_motion")
    r_run, r_mo, r_rms = _ratio(obs, grav), _ratio(obs_mo, grav_mo), _ratio(obs_rms, grav_rms)
    holds = _in_band(r_run, _SLIGHTLY_SMALLER) and _in_band(r_mo, _SLIGHTLY_SMALLER)
    lo, hi = _SLIGHTLY_SMALLER
    why = ""
    if not holds:
        worse = [w for w, r in (("over the run", r_run), ("during the motion", r_mo))
                 if not _in_band(r, _SLIGHTLY_SMALLER)]
        why = (f"; not 'slightly smaller' {' and '.join(worse)}: "
               + ("the observer's error is the larger" if max(r_run, r_mo) > hi
                  else f"the observer's error is more than {1 / lo:g}× smaller (on a "
                       f"frictionless robot gravity feed-forward leaves the coupling, "
                       f"Coriolis and inertia-variation torques (M(q) − M̂)q̈ + C(q, q̇)q̇, "
                       f"which the observers reject too; over the run the observers' max is "
                       f"their start transient at rest)"))
    old_obs = _m(m, _OBS + "-viscous-fast", "max_cartesian_error")
    old_grav = _m(m, "dob-rect-pd-gravity-viscous-fast", "max_cartesian_error")
    old_obs_mo = _m(m, _OBS + "-viscous-fast", "max_cartesian_error_motion")
    old_grav_mo = _m(m, "dob-rect-pd-gravity-viscous-fast", "max_cartesian_error_motion")
    why += (f"; with viscous friction at 0.25 m/s (our earlier setting) the ratios are "
            f"{_ratio(old_obs, old_grav):.3g} over the run and "
            f"{_ratio(old_obs_mo, old_grav_mo):.3g} during the motion")
    return ClaimResult(
        f"paper: observers (ωr = 1000, Ts = 1 ms) give \"errors slightly smaller than those "
        f"resulting from exact feed forward compensation of the gravity effects\" (Fig. 8 "
        f"plots both ×100); measured (frictionless, 8 s record): max error over the run "
        f"{_fmt(obs)} with observers vs {_fmt(grav)} with gravity feed-forward (ratio "
        f"{r_run:.3g}), during the motion {_fmt(obs_mo)} vs {_fmt(grav_mo)} ({r_mo:.3g}), RMS "
        f"during the motion {_fmt(obs_rms)} vs {_fmt(grav_rms)} ({r_rms:.3g}); our reading of "
        f"'slightly smaller': ratio in [{lo:g}, {hi:g}] both over the run and during the "
        f"motion" + why, holds)


def _claim_hundredfold(exp, what, sensitivity=()):
    """'100 times better than P-D alone' on ``exp`` (max error over the run, as Fig. 8 plots
    the whole record); ``sensitivity``: (experiment, setting) pairs whose ratios are reported
    beside it, not judged."""
    lo, hi = _HUNDREDFOLD

    def evaluate(m) -> ClaimResult:
        ratio = _m(m, exp, "error_ratio_to_pd")
        err = _m(m, exp, "max_cartesian_error")
        pd = _m(m, exp, "pd_max_cartesian_error")
        motion = _ratio(_m(m, "dob-rect-pd", "max_cartesian_error_motion"),
                        _m(m, exp, "max_cartesian_error_motion"))
        holds = _in_band(ratio, _HUNDREDFOLD)
        if not (np.isfinite(ratio) and ratio > 0):
            return ClaimResult(f"{what}: no finite ratio", False)
        text = (f"paper: \"in both cases the accuracy is 100 times better than with P-D "
                f"control alone\" (Fig. 8: observer and gravity errors plotted ×100 against P-D "
                f"alone); measured on the paper's assumptions (frictionless robot, the path timed "
                f"to its 8 s record): {what}: max error over the run {_fmt(err)} vs {_fmt(pd)} "
                f"for P-D alone, i.e. {1.0 / ratio:.3g}× better (judged: between {1 / hi:.3g}× "
                f"and {1 / lo:.3g}×, closer to 100× than to 10× or 1000×; during the motion "
                f"alone {motion:.3g}×, not judged)")
        if not holds:
            text += (f"; not 100×: {'less than' if ratio > hi else 'more than'} "
                     f"{1 / (hi if ratio > hi else lo):.3g}×")
        parts = []
        for e, setting in sensitivity:
            r = _m(m, e, "error_ratio_to_pd")
            parts.append(f"{1.0 / r:.3g}× {setting}" if np.isfinite(r) and r > 0
                         else f"n/a {setting}")
        if parts:
            text += ("; sensitivity to the modelling choices: " + ", ".join(parts)
                     + " (P-D alone sags under gravity at rest, so its error shrinks little "
                       "with speed while the compensated error grows with the corners' "
                       "accelerations; uncompensated friction adds to the compensated error)")
        return ClaimResult(text, holds)
    return evaluate


def _claim_omega143(m) -> ClaimResult:
    a = _m(m, _OBS, "max_cartesian_error_motion")
    b = _m(m, "dob-rect-dob-143-1ms", "max_cartesian_error_motion")
    sa = _m(m, _OBS, "start_transient_error")
    sb = _m(m, "dob-rect-dob-143-1ms", "start_transient_error")
    rb = _m(m, "dob-rect-dob-143-1ms", "error_ratio_to_pd")
    ratio = _ratio(b, a)
    holds = bool(np.isfinite(ratio) and ratio <= _NOT_SIGNIFICANTLY)
    predicted = 1000.0 / 143.0
    text = (f"paper: \"reducing the observer gains by a factor of 7 ... does not decrease "
            f"significantly the performances, except for short larger 'pulses' at the very "
            f"beginning\" (Fig. 9); measured: max error during the motion {_fmt(b)} with "
            f"ωr = 143 vs {_fmt(a)} with ωr = 1000 ({ratio:.3g}×; judged: ≤ "
            f"{_NOT_SIGNIFICANTLY:g}×); the paper's own eq. 8, Fr(s) = s/(s + ωr) / (s² + "
            f"2ζωn s + ωn²), predicts a residual ≈ ḋ/(ωr ωn²) below ωr, i.e. "
            f"{predicted:.3g}× for the 7× gain cut; start transient {_fmt(sb)} vs {_fmt(sa)}; "
            f"still {1.0 / rb:.3g}× better than P-D alone")
    if not holds and np.isfinite(ratio):
        text += (f"; it does not hold: the 7× smaller gain leaves a {ratio:.3g}× larger error "
                 f"during the motion, as eq. 8 says it must grow (with 1/ωr for a disturbance "
                 f"slower than ωr), not 'insignificantly'")
    return ClaimResult(text, holds)


def _limit_text(omega_r: float, observer_period: float) -> str:
    product = omega_r * observer_period
    return (f"the paper sits on its own stability limit: ωr·To = {omega_r:g} × "
            f"{1e3 * observer_period:g} ms = {product:g} (limit 2), i.e. the decoupled, "
            f"exact-inertia observer pole 1 − ωr·To = {1.0 - product:g} is on the unit circle")


def _claim_corner_run(exp, what, rate_ratio):
    """The paper's Ts = 2 ms sentence judged on experiment ``exp``."""
    def evaluate(m) -> ClaimResult:
        a = _m(m, _OBS, "max_cartesian_error_motion")
        b = _m(m, exp, "max_cartesian_error_motion")
        div = _m(m, exp, "diverged")
        when = _m(m, exp, "divergence_time")
        rho = _m(m, exp, "sampled_loop_spectral_radius")
        ts_max = _m(m, exp, "max_stable_period")
        tail = (f"; {_limit_text(1000.0, 2e-3)}; linearized at the start, the coupled sampled "
                f"loop has spectral radius {rho:.3g} per hyper-period ({what}) and is stable "
                f"only for a P-D period Ts < {1e3 * ts_max:.3g} ms (observers at "
                f"{rate_ratio:g}·Ts = {1e3 * rate_ratio * ts_max:.3g} ms)")
        if div == 1.0:
            return ClaimResult(f"{what}: the closed loop is unstable, the run diverged at "
                               f"t = {when:.3g} s" + tail, False)
        ca = _m(m, _OBS, "max_error_at_corners")
        cb = _m(m, exp, "max_error_at_corners")
        holds = bool(np.isfinite(a) and np.isfinite(b) and b <= _NOT_SIGNIFICANTLY * a)
        return ClaimResult(
            f"{what}: max error during the motion {_fmt(b)} vs {_fmt(a)} at 1 ms ({b / a:.3g}×; "
            f"judged: ≤ {_NOT_SIGNIFICANTLY:g}×); near the corners {_fmt(cb)} vs {_fmt(ca)}"
            + tail, holds)
    return evaluate


def _claim_two_rate_inertia(m) -> ClaimResult:
    exp = "dob-rect-dob-2ms-inertia-minus20"
    nominal = _m(m, _OBS, "max_cartesian_error")
    err = _m(m, exp, "max_cartesian_error")
    div = _m(m, exp, "diverged")
    when = _m(m, exp, "divergence_time")
    rho = _m(m, exp, "sampled_loop_spectral_radius")
    rho_nominal = _m(m, "dob-rect-dob-1000-2ms", "sampled_loop_spectral_radius")
    tail = (f"; spectral radius of the lifted 2 ms loop {rho:.3g} with M̂ −20 % vs "
            f"{rho_nominal:.3g} with the nominal estimate (a smaller M̂ lowers the effective "
            f"observer gain M̂·ωr: the most negative residual pole 1 − ωr·To·eig(M⁻¹M̂) moves "
            f"from outside the unit circle toward it); "
            + _limit_text(1000.0, 2e-3))
    if div == 1.0:
        return ClaimResult(f"the run diverged at t = {when:.3g} s" + tail, False)
    holds = bool(np.isfinite(err) and np.isfinite(nominal) and err <= _NOT_SIGNIFICANTLY * nominal)
    return ClaimResult(f"max error {_fmt(err)} vs {_fmt(nominal)} for observers at 1 ms with the "
                       f"nominal estimate ({err / nominal:.3g}×; judged: ≤ "
                       f"{_NOT_SIGNIFICANTLY:g}×)" + tail, holds)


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
    exp = "dob-rect-dob-load-10kg"
    load = _m(m, exp, "max_cartesian_error")
    nominal = _m(m, _OBS, "max_cartesian_error")
    load_mo = _m(m, exp, "max_cartesian_error_motion")
    nominal_mo = _m(m, _OBS, "max_cartesian_error_motion")
    ratio = _m(m, exp, "error_ratio_to_pd")
    pd = _m(m, exp, "pd_max_cartesian_error")
    r_run, r_mo = _ratio(load, nominal), _ratio(load_mo, nominal_mo)
    holds = bool(np.isfinite(r_run) and np.isfinite(r_mo)
                 and max(r_run, r_mo) <= _FAIRLY_ROBUST)
    text = (f"paper: \"fairly robust versus the load (up to 10 kgs) carried by the robot "
            f"end-effector\" (Simulation results, no figure); our reading of 'fairly robust': "
            f"the loaded observer's max error at most {_FAIRLY_ROBUST:g}× the unloaded one, over "
            f"the run and during the motion (looser than the {_NOT_SIGNIFICANTLY:g}× of "
            f"'unsensitive' said of the inertia error); measured: {_fmt(load)} with a 10 kg "
            f"payload vs {_fmt(nominal)} unloaded over the run ({r_run:.3g}×), {_fmt(load_mo)} "
            f"vs {_fmt(nominal_mo)} during the motion ({r_mo:.3g}×); for scale, P-D alone with "
            f"the same payload {_fmt(pd)} ({1.0 / ratio:.3g}× worse than the loaded observer)")
    if not holds and np.isfinite(r_run) and np.isfinite(r_mo):
        text += (f"; it does not hold: the payload multiplies the error by more than "
                 f"{_FAIRLY_ROBUST:g}× (its gravity and inertia torques, unknown to the "
                 f"controller, are a larger disturbance, whose residual after the observer, "
                 f"≈ ḋ/(ωr ωn²) by eq. 8, grows with it)")
    return ClaimResult(text, holds)


_OBS = "dob-rect-dob-1000-1ms"

register_claim(Claim(
    id="003-fig8-observer-vs-gravity",
    source="003 Fig. 8",
    text="High-gain disturbance observers (ωr = 1000 s⁻¹, Ts = 1 ms) give workspace position "
         "errors slightly smaller than exact feed-forward compensation of gravity (our reading: "
         "observer/gravity max error in [0.5, 1] over the run and during the motion).",
    paper_value="observer errors slightly below gravity feed-forward",
    experiments=(_OBS, "dob-rect-pd-gravity", _OBS + "-viscous-fast",
                 "dob-rect-pd-gravity-viscous-fast"),
    evaluate=_claim_observer_vs_gravity,
))
register_claim(Claim(
    id="003-fig8-observer-100x",
    source="003 Fig. 8",
    text="With the observers the accuracy is about 100 times better than with P-D control alone "
         "(judged on a frictionless robot along the path timed to the paper's 8 s record; our "
         "earlier setting shown beside it).",
    paper_value="~100× better than P-D alone",
    experiments=(_OBS, "dob-rect-pd", "dob-rect-dob-1000-1ms-viscous-fast"),
    evaluate=_claim_hundredfold(_OBS, "observers ωr = 1000, Ts = 1 ms", sensitivity=(
        ("dob-rect-dob-1000-1ms-viscous-fast",
         "with Corke's viscous friction at 0.25 m/s (5.8 s; our earlier setting)"),)),
))
register_claim(Claim(
    id="003-fig8-gravity-100x",
    source="003 Fig. 8",
    text="With exact gravity feed-forward the accuracy is also about 100 times better than with "
         "P-D control alone (judged on a frictionless robot along the path timed to the paper's "
         "8 s record; with friction and on our earlier path shown beside it).",
    paper_value="~100× better than P-D alone",
    experiments=("dob-rect-pd-gravity", "dob-rect-pd", "dob-rect-pd-gravity-viscous",
                 "dob-rect-pd-gravity-viscous-fast"),
    evaluate=_claim_hundredfold("dob-rect-pd-gravity", "exact gravity feed-forward", sensitivity=(
        ("dob-rect-pd-gravity-viscous", "with Corke's viscous friction on the same path"),
        ("dob-rect-pd-gravity-viscous-fast",
         "with viscous friction at 0.25 m/s (5.8 s; our earlier setting)"))),
))
register_claim(Claim(
    id="003-fig9-omega143",
    source="003 Fig. 9",
    text="Reducing the observer gains by a factor of 7 (ωr = 143 s⁻¹) does not decrease the "
         "performance significantly, except for short larger pulses at the very beginning "
         "(judged: ≤ 1.5× during the motion; the paper's eq. 8 predicts ≈ 7×).",
    paper_value="barely worse than ωr = 1000 (except start pulses)",
    experiments=(_OBS, "dob-rect-dob-143-1ms"),
    evaluate=_claim_omega143,
))
register_claim(Claim(
    id="003-fig9-ts-2ms",
    source="003 Fig. 9",
    text="Setting Ts = 2 ms for the disturbance observers only (the stability limit of the "
         "secondary velocity loops) leads to short, relatively large transients at each corner "
         "but does not decrease the tracking accuracy.",
    paper_value="corner transients, same accuracy (observers at 2 ms, P-D at 1 ms)",
    experiments=(_OBS, "dob-rect-dob-1000-2ms"),
    evaluate=_claim_corner_run("dob-rect-dob-1000-2ms", "observers at 2 ms, P-D at 1 ms", 2.0),
))
register_claim(Claim(
    id="003-fig9-ts-2ms-single-rate",
    source="003 Fig. 9",
    text="(Our variant, not the paper's setting) The same sentence with P-D and observers both "
         "sampled at Ts = 2 ms.",
    paper_value="corner transients, same accuracy",
    experiments=(_OBS, "dob-rect-dob-1000-2ms-single-rate"),
    evaluate=_claim_corner_run("dob-rect-dob-1000-2ms-single-rate",
                               "P-D and observers both at 2 ms", 1.0),
))
register_claim(Claim(
    id="003-fig9-ts-2ms-inertia-minus20",
    source="003 Simulation results",
    text="The control system is insensitive to underestimation (−20 %) of the inertia matrix, "
         "here at the paper's two-rate setting (observers at 2 ms, P-D at 1 ms).",
    paper_value="insensitive to −20 % inertia error",
    experiments=(_OBS, "dob-rect-dob-1000-2ms", "dob-rect-dob-2ms-inertia-minus20"),
    evaluate=_claim_two_rate_inertia,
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
         "effector (our reading: the loaded observer's error at most 2× the unloaded one).",
    paper_value="fairly robust up to 10 kg",
    experiments=(_OBS, "dob-rect-dob-load-10kg"),
    evaluate=_claim_load,
))
