"""Experiments of document 003 on the one-joint servomechanism (Gorez & Galardini 1991).

* ``dob-sensitivity``: roots of the characteristic polynomial :math:`P_c(s)` (eq. 10) of the
  P-D + disturbance-observer servo under model mismatch, over the paper's ranges: root loci
  (Fig. 5), their envelopes (Fig. 6), the Routh-Hurwitz stability region; smallest damping
  ratio and largest time-constant ratio (the claims of Figs. 5-6).
* ``dob-siso-step-load``: the servomechanism of Fig. 3 simulated with and without the observer
  (a rest-to-rest move, then a step load torque): the tracking response is unchanged by the
  observer (eq. 3) and the load is rejected with zero steady-state error only with it (eq. 4).

Block schemes: ``dob_fig3_siso_pd_observer`` (Figs. 1-3 as built: P-D main loop, integrator
model observer driven by the basic control variable, velocity as the intermediate variable)
and ``dob_fig3_siso_pd_alone`` (the same servo with the observer removed, the reference of
eq. 7).

The characteristic polynomial, in :math:`\\sigma = s/\\omega_n` with :math:`W = \\omega_r/\\omega_n`,

.. math::

    P_c = (1+\\delta)\\sigma^3 + (2\\zeta + W + \\beta)\\sigma^2 + (1 + 2\\zeta W + \\gamma)\\sigma + W,
    \\qquad \\delta = \\frac{M-\\hat M}{\\hat M},\\ \\beta = \\frac{B}{\\hat M\\omega_n},\\
    \\gamma = \\frac{K}{\\hat M\\omega_n^2}.
"""

from __future__ import annotations

import numpy as np

from drake_robctl.analysis import dob_sensitivity as ds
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
from drake_robctl.observers.dob_schemes import (
    build_siso_dob_diagram,
    rest_to_rest_trajectory,
    run_siso_step_load,
)

__all__ = [
    "SENSITIVITY_METRICS",
    "STEP_LOAD_METRICS",
    "sensitivity_metrics",
    "run_sensitivity",
    "run_step_load",
    "build_fig3_scheme",
    "build_fig3_pd_alone_scheme",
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


def sensitivity_metrics(params: dict) -> tuple[dict, ds.SensitivityGrid, ds.SensitivityGrid]:
    """Metrics of ``dob-sensitivity`` and the two grids they come from.

    The Fig. 5 grid has β = 0; the Fig. 6 grid sweeps β ∈ [0, ``beta_max``].  Damping ratio
    of a root :math:`s`: :math:`-\\mathrm{Re}\\,s/|s|`; time-constant ratio: slowest
    :math:`-1/\\mathrm{Re}\\,s` over that of the nominal :math:`P_c` at the same W
    (``max_time_constant_ratio_servo``: over that of :math:`s^2 + 2\\zeta s + 1`).

    Returns
    -------
    metrics : dict
    grid_fig5, grid_fig6 : SensitivityGrid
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
    g5 = ds.sensitivity_grid(deltas, ws, [0.0], zeta=zeta, gamma=gamma)
    g6 = ds.sensitivity_grid(deltas, ws, betas, zeta=zeta, gamma=gamma)

    zmap = g5.min_damping_map
    tmap = g5.time_constant_ratio_map("nominal")
    iz = np.unravel_index(np.nanargmin(zmap), zmap.shape)
    it = np.unravel_index(np.nanargmax(tmap), tmap.shape)
    # β at which the Fig. 6 maximum occurs
    tau6 = ds.time_constants(g6.roots).max(axis=-1)                   # (nW, nδ, nβ)
    tau_ref = ds.time_constants(g6.nominal_roots).max(axis=-1)[:, None, None]
    i6 = np.unravel_index(np.nanargmax(tau6 / tau_ref), tau6.shape)
    # Routh-Hurwitz margin δ_max(W, β) − δ over the Fig. 6 grid (> 0 means stable)
    margin = np.array([[ds.stability_bounds(zeta, w, b, gamma).delta_max for b in betas]
                       for w in ws])                                  # (nW, nβ)
    margin = (margin[:, None, :] - deltas[None, :, None]).min()
    over = g5.delta_values <= 0.0
    metrics = {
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
        "min_routh_hurwitz_margin": float(margin),
        "min_damping_overestimated": float(zmap[:, over].min()) if over.any() else float("nan"),
    }
    return metrics, g5, g6


def run_sensitivity(params: dict, ctx) -> dict:
    """Run ``dob-sensitivity``: metrics over the grids and the Figs. 5-6 plots."""
    metrics, g5, g6 = sensitivity_metrics(params)
    if ctx.plots:
        deltas = (params["delta_min"], params["delta_max"])
        ws = (params["w_min"], params["w_max"])
        ctx.save_figure(
            ds.plot_root_loci(np.linspace(*deltas, 101), np.linspace(*ws, 101),
                              zeta=params["zeta"], gamma=params["gamma"]),
            "root_loci",
            f"Fig. 5: roots of Pc in s/ωn for δ ∈ [{deltas[0]:g}, {deltas[1]:g}] (full lines, one "
            f"per W) and W ∈ [{ws[0]:g}, {ws[1]:g}] (dotted, one per δ); ζ = {params['zeta']:g}, "
            f"γ = {params['gamma']:g}, β = 0.  Dashed: damping 0.5.")
        # The envelope figure draws one curve per W: a coarse W axis keeps it readable.
        g6_plot = ds.sensitivity_grid(g6.delta_values, np.linspace(*ws, 8), g6.beta_values,
                                      zeta=params["zeta"], gamma=params["gamma"])
        ctx.save_figure(
            ds.plot_root_locus_envelopes(g6_plot),
            "root_locus_envelopes",
            f"Fig. 6: envelopes over δ and β ∈ [0, {params['beta_max']:g}] (our reading of the "
            f"scan's lost symbol): region swept by the roots, smallest damping ratio and largest "
            f"time-constant ratio against δ, one curve per W.")
        ctx.save_figure(
            ds.plot_stability_region(zeta=params["zeta"], gamma=params["gamma"]),
            "stability_region",
            "Routh-Hurwitz stability region in (W, δ) for β = 0, with the range of Figs. 5-6.")
        ctx.save_signals("sensitivity_grid", delta=g6.delta_values, w=g6.bandwidth_ratios,
                         beta=g6.beta_values, roots=g6.roots, nominal_roots=g6.nominal_roots)
    return metrics


register(Experiment(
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
    run=run_sensitivity,
    metrics=SENSITIVITY_METRICS,
    tags=("003", "analysis"),
))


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

_STEP_LOAD_PARAMETERS = (
    Parameter("duration", 2.5, "s", "simulated time (must exceed load_time)", low=1e-3),
    Parameter("inertia", 0.05, "kg·m²", "true rotor inertia M", low=1e-6),
    Parameter("inertia_estimate_scale", 1.0, "", "M̂/M (1: exact model)", low=0.05, high=20.0),
    Parameter("omega_n", 20.0, "rad/s", "nominal closed-loop natural frequency ωn", low=1e-3),
    Parameter("zeta", 1.0, "", "nominal damping factor ζ", low=1e-3),
    Parameter("omega_r", 40.0, "1/s", "observer bandwidth ωr", low=1e-3),
    Parameter("load_torque", 1.0, "N·m", "size of the step load τ_L"),
    Parameter("load_time", 1.0, "s", "time of the load step (after the move)", low=0.0),
    Parameter("move_amplitude", 1.0, "rad", "rest-to-rest move q_d: 0 → amplitude"),
    Parameter("move_start", 0.1, "s", "start of the move", low=0.0),
    Parameter("move_duration", 0.5, "s", "duration of the (quintic) move", low=1e-3),
    Parameter("damping", 0.0, "N·m·s/rad", "plant viscous friction B (unknown to the controller)",
              low=0.0),
    Parameter("stiffness", 0.0, "N·m/rad", "plant restoring stiffness K (unknown)", low=0.0),
    Parameter("acceleration_feedforward", False, "", "add q̈_d to the basic control variable"),
)


def _step_load_kwargs(params: dict) -> dict:
    return dict(
        inertia=params["inertia"], omega_n=params["omega_n"], zeta=params["zeta"],
        omega_r=params["omega_r"], inertia_estimate=params["inertia"] * params["inertia_estimate_scale"],
        damping=params["damping"], stiffness=params["stiffness"],
        load_torque=params["load_torque"], load_time=params["load_time"],
        move=(params["move_amplitude"], params["move_start"], params["move_duration"]),
        t_final=params["duration"], acceleration_feedforward=params["acceleration_feedforward"])


def run_step_load(params: dict, ctx) -> dict:
    """Run ``dob-siso-step-load``: the Fig. 3 servo with and without observer, same move and load.

    Raises
    ------
    ValueError
        If ``load_time`` is not after the move and before ``duration``.
    """
    r = run_siso_step_load(**_step_load_kwargs(params))
    t = r["t"]
    before = t < params["load_time"]
    metrics = {k: r[k] for k in STEP_LOAD_METRICS if k in r}
    metrics["tracking_error_max"] = float(np.max(np.abs(r["error_without_observer"][before])))
    ss_without = r["steady_state_error_without_observer"]
    metrics["load_rejection_ratio"] = (r["steady_state_error_with_observer"] / ss_without
                                       if ss_without > 0.0 else float("nan"))
    ctx.save_signals("siso_step_load", **{k: v for k, v in r.items() if isinstance(v, np.ndarray)})
    if ctx.plots:
        _plot_step_load(ctx, r, params)
    return metrics


def _plot_step_load(ctx, r: dict, params: dict) -> None:
    import matplotlib.pyplot as plt

    t = r["t"]
    fig, axes = plt.subplots(3, 1, figsize=(7.5, 8.0), sharex=True)
    ax = axes[0]
    ax.plot(t, r["q_desired"], "k:", lw=1.2, label="desired q_d")
    ax.plot(t, r["q_with_observer"], "-", lw=1.4, label="P-D + observer")
    ax.plot(t, r["q_without_observer"], "--", lw=1.4, label="P-D alone")
    ax.axvline(params["load_time"], color="0.6", lw=0.8)
    ax.set_ylabel("q (rad)")
    ax.legend(fontsize=8)
    ax.set_title(f"Fig. 3 servo: M = {params['inertia']:g} kg·m², M̂/M = "
                 f"{params['inertia_estimate_scale']:g}, ωn = {params['omega_n']:g} rad/s, "
                 f"ζ = {params['zeta']:g}, ωr = {params['omega_r']:g} 1/s; load "
                 f"{params['load_torque']:g} N·m at t = {params['load_time']:g} s", fontsize=9)
    ax = axes[1]
    ax.plot(t, r["error_with_observer"], "-", lw=1.4, label="P-D + observer")
    ax.plot(t, r["error_without_observer"], "--", lw=1.4, label="P-D alone")
    ax.axhline(r["predicted_steady_state_error_without_observer"] * np.sign(params["load_torque"]),
               color="0.5", ls=":", lw=1.0, label="τ_L/(M̂ωn² + K)")
    ax.axvline(params["load_time"], color="0.6", lw=0.8)
    ax.set_ylabel("error q_d − q (rad)")
    ax.legend(fontsize=8)
    ax = axes[2]
    ax.plot(t, r["torque_with_observer"], "-", lw=1.4, label="motor torque, P-D + observer")
    ax.plot(t, r["torque_without_observer"], "--", lw=1.4, label="motor torque, P-D alone")
    ax.plot(t, r["disturbance_estimate"], "-.", lw=1.2, label="observer estimate M̂ωr r")
    ax.axvline(params["load_time"], color="0.6", lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("torque (N·m)")
    ax.legend(fontsize=8)
    for a in axes:
        a.grid(alpha=0.3)
    fig.tight_layout()
    ctx.save_figure(fig, "step_load_response",
                    "Rest-to-rest move then a step load: position, error and torques with and "
                    "without the disturbance observer (Fig. 3 scheme).")


register(Experiment(
    id="dob-siso-step-load",
    title="P-D servomechanism with and without disturbance observer: move, then step load (Fig. 3)",
    source="003 Fig. 3, eqs. 3-8",
    description=(
        "One rotor on a Drake MultibodyPlant joint, P-D main loop (Kp = ωn², Kd = 2ζωn, "
        "acceleration units, final control element M̂) with and without the integrator-model "
        "disturbance observer (ωr).  A quintic rest-to-rest move, then a step load torque: the "
        "tracking response is the same with and without the observer (exact model), and only "
        "the observer removes the steady-state error τ_L/(M̂ωn²) of the load."),
    parameters=_STEP_LOAD_PARAMETERS,
    run=run_step_load,
    metrics=STEP_LOAD_METRICS,
    tags=("003", "siso"),
))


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


# ----------------------------------------------------------------------------------------------
# Block schemes
# ----------------------------------------------------------------------------------------------

def _scheme_defaults() -> dict:
    return {p.name: p.default for p in _STEP_LOAD_PARAMETERS}


def _scheme_diagram(with_observer: bool):
    p = _scheme_defaults()
    kw = _step_load_kwargs(p)
    trajectory = rest_to_rest_trajectory(0.0, p["move_amplitude"], p["move_start"],
                                         p["move_duration"], p["duration"])
    return build_siso_dob_diagram(
        kw["inertia"], kw["omega_n"], kw["zeta"], kw["omega_r"], kw["inertia_estimate"],
        damping=kw["damping"], stiffness=kw["stiffness"], with_observer=with_observer,
        load_torque=kw["load_torque"], load_time=kw["load_time"],
        desired_trajectory=trajectory,
        acceleration_feedforward=kw["acceleration_feedforward"]).diagram


def build_fig3_scheme():
    """The ``dob-siso-step-load`` diagram with the observer (Figs. 1-3), default parameters."""
    return _scheme_diagram(True)


def build_fig3_pd_alone_scheme():
    """The ``dob-siso-step-load`` diagram without the observer (P-D alone), default parameters."""
    return _scheme_diagram(False)


register_scheme(BlockScheme(
    name="dob_fig3_siso_pd_observer",
    figure="003 Figs. 1-3",
    title="Servomechanism with P-D controller and disturbance observer (integrator model driven "
          "by the basic control variable, velocity as intermediate variable, gain M̂ as final "
          "control element, step load)",
    build=build_fig3_scheme,
))

register_scheme(BlockScheme(
    name="dob_fig3_siso_pd_alone",
    figure="003 Fig. 3 (observer removed)",
    title="The same servomechanism with P-D control alone (the reference of eq. 7)",
    build=build_fig3_pd_alone_scheme,
))
