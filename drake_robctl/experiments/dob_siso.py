"""Experiments of document 003 on the one-joint servomechanism (Gorez & Galardini 1991).

* ``dob-sensitivity``: roots of the characteristic polynomial :math:`P_c(s)` (eq. 10) of the
  P-D + disturbance-observer servo under model mismatch, over the paper's ranges: root loci
  (Fig. 5), their envelopes (Fig. 6), the Routh-Hurwitz stability region; smallest damping
  ratio and largest time-constant ratio (the claims of Figs. 5-6).
* ``dob-siso-step-load``: the servomechanism of Fig. 3 simulated with and without the observer
  (a rest-to-rest move, then a step load torque): the tracking response is unchanged by the
  observer (eq. 3) and the load is rejected with zero steady-state error only with it (eq. 4).
* ``dob-siso-step-load-discrete``: the same with the paper's digital implementation (discrete
  P-D and discrete observer at 1 ms), and the sampled loop's spectral radius and observer pole.

Block scheme: :func:`~drake_robctl.schemes.servo_disturbance_observer.servo_pd_observer_loop`
(Figs. 1-3 as built: P-D main loop, integrator model observer driven by the basic control
variable, velocity as the intermediate variable; and the same servo with the observer removed,
the reference of eq. 7).  Analysis: :mod:`drake_robctl.analysis.dob_sensitivity`; figures:
:mod:`drake_robctl.experiments.dob_figures`.

The characteristic polynomial, in :math:`\\sigma = s/\\omega_n` with :math:`W = \\omega_r/\\omega_n`,

.. math::

    P_c = (1+\\delta)\\sigma^3 + (2\\zeta + W + \\beta)\\sigma^2 + (1 + 2\\zeta W + \\gamma)\\sigma + W,
    \\qquad \\delta = \\frac{M-\\hat M}{\\hat M},\\ \\beta = \\frac{B}{\\hat M\\omega_n},\\
    \\gamma = \\frac{K}{\\hat M\\omega_n^2}.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drake_robctl.analysis import dob_sensitivity as ds
from drake_robctl.analysis.sampled_loop import lifted_loop_matrix, spectral_radius
from drake_robctl.experiments import dob_figures as figures
from drake_robctl.experiments.registry import (
    MAX_SIMULATED_TIME,
    Claim,
    ClaimResult,
    Parameter,
    claim_metric,
    register_claim,
)
from drake_robctl.experiments.skeleton import define_experiment
from drake_robctl.planners.rest_to_rest import rest_to_rest_trajectory
from drake_robctl.schemes.scheme import simulate_scheme
from drake_robctl.schemes.servo_disturbance_observer import (
    FIG3_SAMPLE_PERIOD,
    FIG3_SETTINGS,
    servo_pd_observer_loop,
)
from drake_robctl.simulation import SimulationSettings

__all__ = [
    "SENSITIVITY_METRICS",
    "STEP_LOAD_METRICS",
    "STEP_LOAD_DISCRETE_METRICS",
    "STEP_LOAD_SIMULATION",
    "SensitivityStudy",
    "StepLoadStudy",
    "sensitivity_study",
    "sensitivity_metrics",
    "step_load_study",
    "step_load_metrics",
    "step_load_discrete_metrics",
]

# ----------------------------------------------------------------------------------------------
# dob-sensitivity
# ----------------------------------------------------------------------------------------------

SENSITIVITY_METRICS = (
    "min_damping",
    "min_damping_at_w",
    "min_damping_at_delta",
    "max_time_constant_ratio",
    "max_time_constant_ratio_at_w",
    "max_time_constant_ratio_at_delta",
    "max_time_constant_ratio_servo",
    "min_damping_beta01",
    "max_time_constant_ratio_beta01",
    "max_time_constant_ratio_beta01_at_beta",
    "all_stable",
    "min_routh_hurwitz_margin",
    "min_damping_overestimated",
)

_SENSITIVITY_PARAMETERS = (
    Parameter("zeta", ds.PAPER_ZETA, "", "nominal damping factor ζ of the servo", low=1e-3),
    Parameter("gamma", ds.PAPER_GAMMA, "", "stiffness mismatch γ = K/(M̂ωn²)", low=-1.0),
    Parameter("delta_min", ds.PAPER_DELTA_RANGE[0], "", "smallest inertia mismatch δ = (M−M̂)/M̂",
              low=-0.99),
    Parameter("delta_max", ds.PAPER_DELTA_RANGE[1], "", "largest inertia mismatch δ", low=-0.99),
    Parameter("w_min", ds.PAPER_BANDWIDTH_RATIO_RANGE[0], "", "smallest W = ωr/ωn", low=1e-3),
    Parameter("w_max", ds.PAPER_BANDWIDTH_RATIO_RANGE[1], "", "largest W = ωr/ωn", low=1e-3),
    Parameter("beta_max", ds.PAPER_BETA_RANGE[1], "",
              "largest friction β = B/(M̂ωn) of the Fig. 6 grid (our reading of the scan)", low=0.0),
    Parameter("n_delta", 151, "", "grid points in δ", low=2, high=2001),
    Parameter("n_w", 71, "", "grid points in W", low=2, high=2001),
    Parameter("n_beta", 21, "", "grid points in β for the Fig. 6 grid", low=2, high=201),
)




@dataclass(frozen=True)
class SensitivityStudy:
    """The two grids of ``dob-sensitivity``: Fig. 5 (β = 0) and Fig. 6 (β ∈ [0, ``beta_max``])."""

    grid_fig5: ds.SensitivityGrid
    grid_fig6: ds.SensitivityGrid


def sensitivity_study(params: dict) -> SensitivityStudy:
    """Roots of :math:`P_c` over the Fig. 5 and Fig. 6 grids of ``params``.

    Raises
    ------
    ValueError
        If ``delta_max`` <= ``delta_min`` or ``w_max`` <= ``w_min``.
    """
    if params["delta_max"] <= params["delta_min"]:
        raise ValueError(f"delta_max must be > delta_min = {params['delta_min']}, "
                         f"got {params['delta_max']}")
    if params["w_max"] <= params["w_min"]:
        raise ValueError(f"w_max must be > w_min = {params['w_min']}, got {params['w_max']}")
    deltas = np.linspace(params["delta_min"], params["delta_max"], params["n_delta"])
    ws = np.linspace(params["w_min"], params["w_max"], params["n_w"])
    betas = np.linspace(0.0, params["beta_max"], params["n_beta"])
    zeta, gamma = params["zeta"], params["gamma"]
    return SensitivityStudy(ds.sensitivity_grid(deltas, ws, [0.0], zeta=zeta, gamma=gamma),
                            ds.sensitivity_grid(deltas, ws, betas, zeta=zeta, gamma=gamma))


def sensitivity_metrics(study: SensitivityStudy, params: dict) -> dict:
    """Metrics of ``dob-sensitivity``.

    Damping ratio of a root :math:`s`: :math:`-\\mathrm{Re}\\,s/|s|`; time-constant ratio:
    slowest :math:`-1/\\mathrm{Re}\\,s` over that of the nominal :math:`P_c` at the same W
    (``max_time_constant_ratio_servo``: over that of :math:`s^2 + 2\\zeta s + 1`).
    """
    g5, g6 = study.grid_fig5, study.grid_fig6
    zmap = g5.min_damping_map
    tmap = g5.time_constant_ratio_map("nominal")
    iz = np.unravel_index(np.nanargmin(zmap), zmap.shape)
    it = np.unravel_index(np.nanargmax(tmap), tmap.shape)
    # β at which the Fig. 6 maximum occurs
    tau6 = ds.time_constants(g6.roots).max(axis=-1)                   # (nW, nδ, nβ)
    tau_ref = ds.time_constants(g6.nominal_roots).max(axis=-1)[:, None, None]
    i6 = np.unravel_index(np.nanargmax(tau6 / tau_ref), tau6.shape)
    over = g5.delta_values <= 0.0
    return {
        "min_damping": float(zmap.min()),
        "min_damping_at_w": float(g5.bandwidth_ratios[iz[0]]),
        "min_damping_at_delta": float(g5.delta_values[iz[1]]),
        "max_time_constant_ratio": float(tmap.max()),
        "max_time_constant_ratio_at_w": float(g5.bandwidth_ratios[it[0]]),
        "max_time_constant_ratio_at_delta": float(g5.delta_values[it[1]]),
        "max_time_constant_ratio_servo": float(g5.time_constant_ratio_map("servo").max()),
        "min_damping_beta01": float(g6.min_damping_map.min()),
        "max_time_constant_ratio_beta01": float(g6.time_constant_ratio_map("nominal").max()),
        "max_time_constant_ratio_beta01_at_beta": float(g6.beta_values[i6[2]]),
        "all_stable": float(bool(g5.stable.all() and g6.stable.all())),
        # Routh-Hurwitz margin δ_max(W, β) − δ over the Fig. 6 grid (> 0 means stable)
        "min_routh_hurwitz_margin": g6.routh_hurwitz_margin(),
        "min_damping_overestimated": float(zmap[:, over].min()) if over.any() else float("nan"),
    }


def _record_sensitivity(study: SensitivityStudy, params: dict, ctx) -> None:
    # The Fig. 6 roots (~10 MB) go with the figures only: sweeps run without plots.  They are a
    # computed map over (δ, W, β), not logged signals (nothing is simulated): not signals.npz.
    if ctx.plots:
        g6 = study.grid_fig6
        ctx.save_arrays("sensitivity_grid", delta=g6.delta_values, w=g6.bandwidth_ratios,
                        beta=g6.beta_values, roots=g6.roots, nominal_roots=g6.nominal_roots)


define_experiment(
    id="dob-sensitivity",
    title="Sensitivity of the P-D + disturbance observer servo to model mismatch (Figs. 5-6)",
    source="003 Figs. 5-6, eqs. 9-12",
    description=(
        "Roots of Pc(s) = (s+ωr)(s²+2ζωn s+ωn²) + s(δs²+βωn s+γωn²) over δ ∈ [−0.5, 1] and "
        "W = ωr/ωn ∈ [0.5, 4] with ζ = 1, γ = 0: root loci (Fig. 5, β = 0), their envelopes "
        "(Fig. 6, β ∈ [0, 1] as we read the scan), the Routh-Hurwitz region.  Metrics: smallest "
        "damping ratio and largest time-constant ratio to the nominal Pc, for β = 0 and over "
        "β ∈ [0, 1]."),
    parameters=_SENSITIVITY_PARAMETERS,
    study=sensitivity_study,
    measure=sensitivity_metrics,
    figures=figures.sensitivity_figures,
    record=_record_sensitivity,
    metrics=SENSITIVITY_METRICS,
    schemes=("dob_fig3_siso_pd_observer",),
    tags=("003", "analysis"),
)


# ----------------------------------------------------------------------------------------------
# dob-siso-step-load
# ----------------------------------------------------------------------------------------------

STEP_LOAD_METRICS = (
    "steady_state_error_with_observer",
    "steady_state_error_without_observer",
    "predicted_steady_state_error_without_observer",
    "tracking_difference_max",
    "tracking_error_max",
    "peak_error_after_load_with_observer",
    "peak_error_after_load_without_observer",
    "disturbance_estimate_final",
    "load_rejection_ratio",
)

#: Units of the step-load metrics (errors in rad, the estimate in N·m).
STEP_LOAD_METRIC_UNITS = {
    **{name: "rad" for name in STEP_LOAD_METRICS if "error" in name or "difference" in name},
    "disturbance_estimate_final": "N·m",
}

_STEP_LOAD_PARAMETERS = (
    Parameter("duration", FIG3_SETTINGS["duration"], "s", "simulated time (must exceed load_time)",
              low=1e-3, high=MAX_SIMULATED_TIME),
    Parameter("inertia", FIG3_SETTINGS["inertia"], "kg·m²", "true rotor inertia M", low=1e-6),
    Parameter("inertia_estimate_scale", 1.0, "", "M̂/M (1: exact model)", low=0.05, high=20.0),
    Parameter("omega_n", FIG3_SETTINGS["omega_n"], "rad/s",
              "nominal closed-loop natural frequency ωn", low=1e-3),
    Parameter("zeta", FIG3_SETTINGS["zeta"], "", "nominal damping factor ζ", low=1e-3),
    Parameter("omega_r", FIG3_SETTINGS["omega_r"], "1/s", "observer bandwidth ωr", low=1e-3),
    Parameter("load_torque", FIG3_SETTINGS["load_torque"], "N·m", "size of the step load τ_L"),
    Parameter("load_time", FIG3_SETTINGS["load_time"], "s", "time of the load step (after the move)",
              low=0.0, high=MAX_SIMULATED_TIME),
    Parameter("move_amplitude", FIG3_SETTINGS["move_amplitude"], "rad",
              "rest-to-rest move q_d: 0 → amplitude"),
    Parameter("move_start", FIG3_SETTINGS["move_start"], "s", "start of the move",
              low=0.0, high=MAX_SIMULATED_TIME),
    Parameter("move_duration", FIG3_SETTINGS["move_duration"], "s",
              "duration of the (quintic) move", low=1e-3, high=MAX_SIMULATED_TIME),
    Parameter("damping", 0.0, "N·m·s/rad", "plant viscous friction B (unknown to the controller)",
              low=0.0),
    Parameter("stiffness", 0.0, "N·m/rad", "plant restoring stiffness K (unknown)", low=0.0),
    Parameter("acceleration_feedforward", False, "", "add q̈_d to the basic control variable"),
)


def _step_load_parameters(sample_period: float) -> tuple[Parameter, ...]:
    return _STEP_LOAD_PARAMETERS + (
        Parameter("sample_period", sample_period, "s",
                  "0: the continuous scheme of Figs. 1-3; > 0: the paper's digital "
                  "implementation, discrete P-D and discrete observer sampled at this period",
                  low=0.0, high=0.05),)


#: Metrics of the discrete variant: those of the continuous one, and the sampled loop's.
STEP_LOAD_DISCRETE_METRICS = STEP_LOAD_METRICS + (
    "sampled_loop_spectral_radius", "observer_pole", "observer_pole_in_loop_spectrum")


#: Drake's error-controlled RK3 at a 1e-10 target accuracy (steps <= 0.1 s), in one piece.
STEP_LOAD_SIMULATION = SimulationSettings(integrator="runge_kutta3", accuracy=1e-10,
                                          max_step=0.1, chunks=1)


@dataclass(frozen=True)
class StepLoadStudy:
    """The two runs of ``dob-siso-step-load``.

    Attributes
    ----------
    signals : dict
        Arrays ``t``, ``q_desired``, ``q_with_observer``, ``q_without_observer``,
        ``error_with_observer``, ``error_without_observer`` (:math:`q_d - q`),
        ``torque_with_observer``, ``torque_without_observer``, ``disturbance_estimate``.
    predicted_error_without_observer : float
        The closed-form steady-state error of P-D alone, :math:`\\tau_L/(\\hat M\\omega_n^2+K)`.
    """

    signals: dict[str, np.ndarray]
    predicted_error_without_observer: float
    scheme: object = None


def step_load_study(params: dict) -> StepLoadStudy:
    """The Fig. 3 servo with and without the observer: the same move, then the same step load.

    The servo makes a quintic rest-to-rest move, then a step load ``load_torque`` hits at
    ``load_time``.  Both schemes are simulated on the same scope grid.

    Raises
    ------
    ValueError
        If ``load_time`` is not inside (end of move, ``duration``).
    """
    t_start, t_final = params["move_start"], params["duration"]
    if not (t_start + params["move_duration"] <= params["load_time"] < t_final):
        raise ValueError(f"load_time must be in [{t_start + params['move_duration']:g}, "
                         f"t_final={t_final:g}) (after the move), got {params['load_time']!r}")
    trajectory = rest_to_rest_trajectory(0.0, params["move_amplitude"], t_start,
                                         params["move_duration"], t_final)
    runs = {}
    for with_observer in (True, False):
        scheme = servo_pd_observer_loop(
            params["inertia"], params["omega_n"], params["zeta"], params["omega_r"],
            params["inertia"] * params["inertia_estimate_scale"], with_observer=with_observer,
            damping=params["damping"], stiffness=params["stiffness"],
            load_torque=params["load_torque"], load_time=params["load_time"],
            desired_trajectory=trajectory,
            acceleration_feedforward=params["acceleration_feedforward"],
            sample_period=params["sample_period"] or None)
        runs[with_observer] = simulate_scheme(scheme, t_final, settings=STEP_LOAD_SIMULATION)
        if with_observer:
            observer_scheme = scheme
    w, wo = runs[True], runs[False]
    n = min(w.time("state").size, wo.time("state").size)
    t = w.time("state")[:n]
    if not np.allclose(t, wo.time("state")[:n]):
        raise RuntimeError("the two runs were not logged on the same time grid")
    q_desired = w["desired_state"][:n, 0]
    m_hat = params["inertia"] * params["inertia_estimate_scale"]
    predicted = float(abs(params["load_torque"]) / (m_hat * params["omega_n"] ** 2
                                                    + params["stiffness"]))
    return StepLoadStudy({
        "t": t,
        "q_desired": q_desired,
        "q_with_observer": w["state"][:n, 0],
        "q_without_observer": wo["state"][:n, 0],
        "error_with_observer": q_desired - w["state"][:n, 0],
        "error_without_observer": wo["desired_state"][:n, 0] - wo["state"][:n, 0],
        "torque_with_observer": w["actuation"][:n, 0],
        "torque_without_observer": wo["actuation"][:n, 0],
        "disturbance_estimate": w["disturbance_estimate"][:n, 0],
    }, predicted, observer_scheme)


def step_load_metrics(study: StepLoadStudy, params: dict) -> dict:
    """Metrics of ``dob-siso-step-load``.

    - ``steady_state_error_with_observer`` / ``..._without_observer``: :math:`|q_d - q|` at
      the end;
    - ``predicted_steady_state_error_without_observer``: :math:`\\tau_L/(\\hat M\\omega_n^2+K)`;
    - ``tracking_difference_max``: :math:`\\max |q_{with} - q_{without}|` before the load, and
      ``tracking_error_max`` the largest error of P-D alone then;
    - ``peak_error_after_load_with_observer`` / ``..._without_observer``: largest
      :math:`|q_d - q|` after ``load_time``;
    - ``disturbance_estimate_final``: observer estimate at the end (→ τ_L);
    - ``load_rejection_ratio``: final error with the observer over that without.
    """
    r = study.signals
    t, err_w, err_wo = r["t"], r["error_with_observer"], r["error_without_observer"]
    before, after = t < params["load_time"], t >= params["load_time"]
    ss_with, ss_without = float(abs(err_w[-1])), float(abs(err_wo[-1]))
    return {
        "steady_state_error_with_observer": ss_with,
        "steady_state_error_without_observer": ss_without,
        "predicted_steady_state_error_without_observer": study.predicted_error_without_observer,
        "tracking_difference_max": float(np.max(np.abs(r["q_with_observer"][before]
                                                       - r["q_without_observer"][before]))),
        "tracking_error_max": float(np.max(np.abs(err_wo[before]))),
        "peak_error_after_load_with_observer": float(np.max(np.abs(err_w[after]))),
        "peak_error_after_load_without_observer": float(np.max(np.abs(err_wo[after]))),
        "disturbance_estimate_final": float(r["disturbance_estimate"][-1]),
        "load_rejection_ratio": ss_with / ss_without if ss_without > 0.0 else float("nan"),
    }


def step_load_discrete_metrics(study: StepLoadStudy, params: dict) -> dict:
    """Metrics of ``dob-siso-step-load-discrete``: those of :func:`step_load_metrics`, and

    - ``sampled_loop_spectral_radius``: of the lifted map of the simulated scheme linearized
      at rest (:func:`~drake_robctl.analysis.sampled_loop.lifted_loop_matrix`);
    - ``observer_pole``: the closed form :math:`1 - \\omega_r T_s` of the residual loop, a
      pole of the sampled loop when :math:`\\hat M = M` (with a mismatch the residual couples
      with the P-D loop);
    - ``observer_pole_in_loop_spectrum``: distance from it to the nearest eigenvalue of that map.
    """
    metrics = step_load_metrics(study, params)
    loop = lifted_loop_matrix(study.scheme, [0.0])
    pole = 1.0 - params["omega_r"] * params["sample_period"]
    metrics["sampled_loop_spectral_radius"] = spectral_radius(loop)
    metrics["observer_pole"] = pole
    metrics["observer_pole_in_loop_spectrum"] = float(np.min(np.abs(np.linalg.eigvals(loop)
                                                                    - pole)))
    return metrics


def _record_step_load(study: StepLoadStudy, params: dict, ctx) -> None:
    ctx.save_signals("signals", **study.signals)


define_experiment(
    id="dob-siso-step-load",
    title="P-D servomechanism with and without disturbance observer: move, then step load (Fig. 3)",
    source="003 Fig. 3, eqs. 3-8",
    description=(
        "One rotor on a Drake MultibodyPlant joint, P-D main loop (Kp = ωn², Kd = 2ζωn, "
        "acceleration units, final control element M̂) with and without the integrator-model "
        "disturbance observer (ωr).  A quintic rest-to-rest move, then a step load torque: the "
        "tracking response is the same with and without the observer (exact model), and only "
        "the observer removes the steady-state error τ_L/(M̂ωn²) of the load."),
    parameters=_step_load_parameters(0.0),
    study=step_load_study,
    measure=step_load_metrics,
    figures=figures.step_load_figures,
    record=_record_step_load,
    metrics=STEP_LOAD_METRICS,
    metric_units=STEP_LOAD_METRIC_UNITS,
    schemes=("dob_fig3_siso_pd_observer", "dob_fig3_siso_pd_alone"),
    tags=("003", "siso"),
)

define_experiment(
    id="dob-siso-step-load-discrete",
    title="The same servomechanism as the paper implements it: discrete P-D and discrete "
          "observer at 1 ms (Figs. 3 and 7, one joint)",
    source="003 Fig. 3, Fig. 7, eqs. 14-17",
    description=(
        "The dob-siso-step-load servo with the paper's digital implementation (\"both in "
        "discrete-time\", Fig. 7 for one joint): a discrete P-D controller (eqs. 14-15) and a "
        "discrete disturbance observer, a numerical integrator driven by the commanded "
        "acceleration (eqs. 16-17), both sampled at Ts with held outputs, on the continuous "
        "rotor.  Besides the continuous experiment's metrics: the spectral radius of the "
        "sampled loop (lifted map from the scheme's own blocks) and how far the observer pole "
        "1 − ωr·Ts (exact model) is from its spectrum."),
    parameters=_step_load_parameters(FIG3_SAMPLE_PERIOD),
    study=step_load_study,
    measure=step_load_discrete_metrics,
    figures=figures.step_load_figures,
    record=_record_step_load,
    metrics=STEP_LOAD_DISCRETE_METRICS,
    metric_units=STEP_LOAD_METRIC_UNITS,
    schemes=("dob_fig3_siso_pd_observer_discrete",),
    tags=("003", "siso"),
)


# ----------------------------------------------------------------------------------------------
# Claims
# ----------------------------------------------------------------------------------------------

def _get(metrics, exp, name):
    return claim_metric(metrics.get(exp, {}), name)


def _claim_damping(m) -> ClaimResult:
    z0 = _get(m, "dob-sensitivity", "min_damping")
    z1 = _get(m, "dob-sensitivity", "min_damping_beta01")
    w = _get(m, "dob-sensitivity", "min_damping_at_w")
    d = _get(m, "dob-sensitivity", "min_damping_at_delta")
    holds = bool(np.isfinite(z0) and z0 >= 0.5 - 1e-9 and (not np.isfinite(z1) or z1 >= 0.5 - 1e-9))
    return ClaimResult(
        f"smallest damping ratio {z0:.4f} over the Fig. 5 grid (β = 0), reached at W = {w:.3g}, "
        f"δ = {d:.3g} (the grid corner: it equals 0.5 there, it is never below); {z1:.4f} with "
        f"friction β ∈ [0, 1] (our reading of Fig. 6)", holds)


def _claim_response_time(m) -> ClaimResult:
    r0 = _get(m, "dob-sensitivity", "max_time_constant_ratio")
    r1 = _get(m, "dob-sensitivity", "max_time_constant_ratio_beta01")
    b1 = _get(m, "dob-sensitivity", "max_time_constant_ratio_beta01_at_beta")
    rs = _get(m, "dob-sensitivity", "max_time_constant_ratio_servo")
    w = _get(m, "dob-sensitivity", "max_time_constant_ratio_at_w")
    d = _get(m, "dob-sensitivity", "max_time_constant_ratio_at_delta")
    holds = bool(np.isfinite(r0) and r0 <= 2.0 + 1e-6)
    return ClaimResult(
        f"largest ratio of the slowest time constant to that of the nominal Pc (same W): "
        f"{r0:.3f} on the Fig. 5 grid (β = 0, reached at W = {w:.3g}, δ = {d:.3g}); but "
        f"{r1:.3f} (> 2, at β = {b1:.3g}) if Fig. 6's second range is friction β ∈ [0, 1] as we "
        f"read the scan; {rs:.3f} (β = 0) against the servo polynomial s² + 2ζωn s + ωn² alone "
        f"(the slow observer root at W = 0.5 counts there). Judged on the β = 0 grid.", holds)


register_claim(Claim(
    id="003-fig5-6-damping",
    source="003 Figs. 5-6",
    text="With ζ = 1, γ = 0, over δ ∈ [−0.5, 1] (M̂/2 ≤ M ≤ 2M̂) and W = ωr/ωn ∈ [0.5, 4], the "
         "actual damping factor of the P-D + observer servo stays better than 0.5.",
    paper_value="damping ≥ 0.5",
    experiments=("dob-sensitivity",),
    evaluate=_claim_damping,
))

register_claim(Claim(
    id="003-fig5-6-response-time",
    source="003 Figs. 5-6",
    text="Over the same ranges the response time stays better than twice its nominal value "
         "(slowest time constant of Pc at most 2× that of the nominal Pc).",
    paper_value="response time < 2 × nominal",
    experiments=("dob-sensitivity",),
    evaluate=_claim_response_time,
))


def _claim_tracking_unchanged(m) -> ClaimResult:
    diff = _get(m, "dob-siso-step-load", "tracking_difference_max")
    err = _get(m, "dob-siso-step-load", "tracking_error_max")
    holds = bool(np.isfinite(diff) and diff <= 1e-6 * max(err, 1e-12) + 1e-9)
    return ClaimResult(
        f"largest |q_with − q_without| before the load {diff:.2e} rad, against a tracking error "
        f"of up to {err:.3g} rad during the move (exact M̂ = M)", holds)


def _claim_load_rejection(m) -> ClaimResult:
    e_w = _get(m, "dob-siso-step-load", "steady_state_error_with_observer")
    e_wo = _get(m, "dob-siso-step-load", "steady_state_error_without_observer")
    e_pred = _get(m, "dob-siso-step-load", "predicted_steady_state_error_without_observer")
    est = _get(m, "dob-siso-step-load", "disturbance_estimate_final")
    holds = bool(np.isfinite(e_w) and np.isfinite(e_wo) and e_w <= 1e-3 * e_wo
                 and abs(e_wo - e_pred) <= 0.01 * e_pred)
    return ClaimResult(
        f"final error {e_w:.2e} rad with the observer (estimate {est:.4g} N·m of the load), "
        f"{e_wo:.4g} rad without it (predicted τ_L/(M̂ωn² + K) = {e_pred:.4g} rad)", holds)


register_claim(Claim(
    id="003-eq3-tracking-unchanged",
    source="003 eqs. 3, 7 (Fig. 3)",
    text="With a perfect model the tracking transfer function is the same as if there was no "
         "disturbance observer: the servo follows a move exactly as P-D alone does.",
    paper_value="identical tracking response",
    experiments=("dob-siso-step-load",),
    evaluate=_claim_tracking_unchanged,
))

register_claim(Claim(
    id="003-eq4-load-rejection",
    source="003 eqs. 4, 8 (Fig. 3)",
    text="The regulation transfer function gains the factor s/(s + ωr): a step load torque is "
         "rejected with zero steady-state error with the observer, and not without it.",
    paper_value="zero steady-state error with the observer",
    experiments=("dob-siso-step-load",),
    evaluate=_claim_load_rejection,
))
