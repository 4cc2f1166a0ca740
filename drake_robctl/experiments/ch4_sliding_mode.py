r"""Chapter 4 of the Puma report: robust sliding-mode control of the uncertain Puma.

The report (document 001, ch. 4) adds a robust term to the inverse-dynamics law of chapter 3
and drives the uncertain Puma (link 2: +20 % mass, +30 % inertia; the controller keeps the
nominal model) along the same ``jtraj``:

.. math::

    y = \ddot q_d + K_d \dot{\tilde q} + K_p \tilde q + w, \quad
    z = D^T Q \xi, \quad \tilde H^T Q + Q \tilde H = -P, \quad
    w = \begin{cases} \rho\, z/\lVert z \rVert & \lVert z \rVert \ge \varepsilon \\
                      \rho\, z/\varepsilon & \lVert z \rVert < \varepsilon \end{cases}

with the cases "Z_1" and "Z_10" read as :math:`P = I` and :math:`P = 10 I`, each without
(:math:`\varepsilon = 0`) and with a boundary layer.

Choices (documented rules, never tuned to a claim)
--------------------------------------------------
* **ρ** (``rho = 0``: automatic): :func:`~drake_robctl.controllers.suggest_rho` on the
  simulated robot against the nominal model, bounding :math:`\lVert\eta\rVert/(1-\alpha)` at
  every sample of the move and at ``rho_error_samples`` random errors per sample in the box
  :math:`|\tilde q_i| \le` ``rho_position_error`` (0.01 rad),
  :math:`|\dot{\tilde q}_i| \le` ``rho_velocity_error`` (0.1 rad/s), times ``rho_margin``
  (1.2).  The reaching run below starts inside that box.
* **Sampling**: the controller is sampled at ``period`` = 20 µs with a zero-order hold.  The
  report's law is continuous-time (Simulink); a continuous switching law makes an
  error-controlled integrator chatter instead of the torque, so the law is sampled, and the
  period must be short enough for the sampled relay to act like the continuous one (see
  below: at 1 ms it only adds the stiffness :math:`2k_d/((k_p+1)T_s)` and divides the error by
  1.25; the ≥ 10× of the continuous law needs :math:`T_s \lesssim` 28 µs).  20 µs is the
  longest round period inside that bound; ``--set period=1e-3`` shows the 1 ms behaviour.
* **ε** (``boundary_layer_scale`` κ = 1 in the ``-bl`` experiments, or an explicit
  ``boundary_layer``): :math:`\varepsilon = \kappa\,\rho\,T_s\,\lambda_{max}(Q_{22})`
  (:func:`~drake_robctl.analysis.sliding_mode_sampling.switching_band`), the change of z that one sample of the full switching term
  causes (:math:`\Delta\dot{\tilde q} \approx \rho T_s`, :math:`z \approx Q_{21}\tilde q +
  Q_{22}\dot{\tilde q}`).  It is twice the ‖z‖ level at which the switching run chatters, and
  it is the thinnest layer inside which the sampled linear law does not oscillate: inside,
  :math:`w = (\rho/\varepsilon) z` adds the velocity gain :math:`\rho Q_{22}/\varepsilon =
  1/T_s` (one sample to cancel a velocity error; the ZOH loop oscillates above 1/Ts and is
  unstable above 2/Ts).

What the sampling does to the error
-----------------------------------
:mod:`~drake_robctl.analysis.sliding_mode_sampling` derives it: sampled, the relay chatters
with :math:`\lVert z \rVert \approx \rho T_s Q_{22}/2` and adds the stiffness
:math:`2k_d/((k_p + 1) T_s)` to :math:`k_p`, so the residual error of inverse dynamics is only
divided by :math:`r = 1 + \rho Q_{21}/(\varepsilon_{eff} k_p)`
(:func:`~drake_robctl.analysis.sliding_mode_sampling.predicted_error_reduction`; 1.25 at
:math:`T_s` = 1 ms), which the experiments measure.  Since z scales with p,
:math:`w = \rho z/\lVert z\rVert` and the ε rule are invariant under P = pI: the Z_1 and
Z_10 runs are the same closed loop (they differ only through round-off in the chattering).

Lyapunov function: a *reaching run* of ``reaching_duration`` starts on the trajectory with
the velocity error :math:`\dot{\tilde q}_i(0) =` ``reaching_velocity_error``; V = ξᵀQξ (the
controller's ``lyapunov_value``) must decrease at every logged step with ‖z‖ above the layer
:math:`\theta = \max(\varepsilon, \rho T_s \lambda_{max}(Q_{22}))` (below one sample's
switching step a sampled law cannot act like the continuous one).

The loop is :func:`~drake_robctl.schemes.joint_space.sliding_mode_loop` (Fig. 4.1).
"""

from __future__ import annotations

import numpy as np

from ..analysis.joint_stability import lyapunov_increase_outside_layer
from ..analysis.joint_tracking import (
    JOINT_METRIC_UNITS,
    JOINT_METRICS,
    torque_total_variation,
    tracking_metrics,
)
from ..analysis.sliding_mode_sampling import predicted_error_reduction, switching_band
from ..controllers import sliding_mode_lyapunov_matrix, suggest_rho
from ..planners.puma_report_paths import chapter3_trajectory
from ..plants.puma560 import link2_perturbation, make_puma560_plant
from ..schemes import simulate_scheme
from ..schemes.joint_space import initial_context, joint_signals, sliding_mode_loop
from ..simulation import SimulationSettings
from .ch3_inverse_dynamics import move_parameters, plot_tracking, record_tracking
from .common import joint_figure
from .registry import (MAX_SAMPLES, MAX_SIMULATED_TIME, Claim, ClaimResult, Parameter,
                       register_claim)
from .skeleton import define_experiment

__all__ = ["design_rho", "sliding_mode_study", "sliding_mode_metrics", "SLIDING_MODE_CASES",
           "DEFAULT_PERIOD"]

#: Default controller sample period (s): short enough for the sampled relay to act like the
#: report's continuous-time law (the error reduction bound r above exceeds 10).
DEFAULT_PERIOD = 2e-5

#: id suffix -> (P scale, boundary_layer_scale κ, report section, report figures).
SLIDING_MODE_CASES: dict[str, tuple[float, float, str, tuple[str, str, str]]] = {
    "z1": (1.0, 0.0, "§4.5 (Z_1 without boundary layer)", ("Fig. 4.3", "Fig. 4.4", "Fig. 4.5")),
    "z1-bl": (1.0, 1.0, "§4.6 (Z_1 with boundary layer)", ("Fig. 4.6", "Fig. 4.7", "Fig. 4.8")),
    "z10": (10.0, 0.0, "§4.7 (Z_10 without boundary layer)", ("Fig. 4.9", "Fig. 4.10", "Fig. 4.11")),
    "z10-bl": (10.0, 1.0, "§4.8 (Z_10 with boundary layer)", ("Fig. 4.12", "Fig. 4.13", "Fig. 4.14")),
}


def design_rho(params: dict, traj, model_plant, plant) -> float:
    """ρ of an experiment: ``params["rho"]`` if > 0, else the documented suggest_rho rule."""
    if params["rho"] > 0.0:
        return float(params["rho"])
    return suggest_rho(model_plant, plant, traj.q, traj.qd, traj.qdd, kp=params["kp"],
                       kd=params["kd"], position_error=params["rho_position_error"],
                       velocity_error=params["rho_velocity_error"],
                       num_error_samples=params["rho_error_samples"], margin=params["rho_margin"])


def _boundary_layer(params: dict, rho: float, Q: np.ndarray) -> float:
    if params["boundary_layer"] > 0.0:
        return float(params["boundary_layer"])
    if params["boundary_layer_scale"] == 0.0:
        return 0.0
    if params["period"] == 0.0:
        raise ValueError("boundary_layer_scale needs a sampled controller (period > 0); give "
                         "boundary_layer explicitly for a continuous law")
    return params["boundary_layer_scale"] * switching_band(rho, params["period"], Q)


def sliding_mode_study(params: dict) -> dict:
    """Simulate one sliding-mode experiment: the tracking run and the reaching run.

    Returns
    -------
    dict
        ``scheme``, ``trajectory``, ``rho``, ``boundary_layer``, ``Q``, ``band`` (the
        switching band), ``threshold`` (the layer θ of the Lyapunov check), ``run`` and
        ``reaching`` (the :func:`~drake_robctl.schemes.joint_space.joint_signals` of the two
        runs; ``reaching`` is None when ``reaching_velocity_error`` is 0).
    """
    traj = chapter3_trajectory(params["q_init"], params["q_final"], params["trajectory_time"])
    perturbation = link2_perturbation(params["link2_mass_scale"], params["link2_inertia_scale"])
    n = traj.n
    Q = sliding_mode_lyapunov_matrix(params["kp"] * np.eye(n), params["kd"] * np.eye(n),
                                     params["P"] * np.eye(2 * n))
    rho = design_rho(params, traj, make_puma560_plant(),
                     make_puma560_plant(perturbation=perturbation))
    eps = _boundary_layer(params, rho, Q)
    scheme = sliding_mode_loop(
        traj, params["kp"], params["kd"], rho=rho, P=params["P"], boundary_layer=eps,
        perturbation=perturbation, period=params["period"], log_period=params["log_period"])
    settings = SimulationSettings(accuracy=params["accuracy"])
    run = joint_signals(simulate_scheme(scheme, params["duration"], settings=settings))
    band = switching_band(rho, params["period"], Q)
    reaching = None
    if params["reaching_velocity_error"] > 0.0:
        q0, v0, _ = traj.sample(0.0)
        x0 = np.concatenate([q0, v0 - params["reaching_velocity_error"]])   # q̃̇(0) = e_v
        reaching = joint_signals(simulate_scheme(scheme, params["reaching_duration"],
                                                 context=initial_context(scheme, x0),
                                                 settings=settings))
    return {"scheme": scheme, "trajectory": traj, "rho": rho, "boundary_layer": eps, "Q": Q,
            "band": band, "threshold": max(eps, band), "run": run, "reaching": reaching}


def sliding_mode_metrics(res: dict, params: dict) -> dict:
    """Tracking metrics, the chattering during the hold, the predicted error reduction and
    the Lyapunov check of the reaching run."""
    run, traj, rho, eps = res["run"], res["trajectory"], res["rho"], res["boundary_layer"]
    t = run["t"]
    metrics = tracking_metrics(t, run["q_desired"], run["q"], run["actuation"])
    hold = t >= traj.end_time
    late = t >= traj.end_time + 0.5 * (t[-1] - traj.end_time)
    z_norm = np.linalg.norm(run["sliding_variable"], axis=1)
    metrics |= {
        "rho": rho,
        "sample_period": params["period"],
        "boundary_layer": eps,
        "switching_band": res["band"],
        "predicted_error_reduction": predicted_error_reduction(params["kp"], res["Q"], rho,
                                                               params["period"], eps),
        "sliding_variable_hold_level": float(np.median(z_norm[late])) if late.any() else float("nan"),
        "torque_total_variation_hold": (torque_total_variation(t[hold], run["actuation"][hold])
                                        if hold.sum() > 1 else float("nan")),
    }
    threshold = res["threshold"]
    metrics |= {"lyapunov_layer_threshold": threshold, "lyapunov_increase_outside_layer": float("nan"),
                "lyapunov_reaching_ratio": float("nan"), "reaching_time": float("nan")}
    reaching = res["reaching"]
    if reaching is not None:
        rz = np.linalg.norm(reaching["sliding_variable"], axis=1)
        V = reaching["lyapunov_value"]
        inside = np.flatnonzero(rz <= threshold)
        metrics["lyapunov_increase_outside_layer"] = lyapunov_increase_outside_layer(V, rz, threshold)
        if inside.size:
            metrics["reaching_time"] = float(reaching["t"][inside[0]])
            metrics["lyapunov_reaching_ratio"] = float(V[inside[0]] / V[0])
    return metrics


def _plot(ctx, res: dict, label: str, figures) -> None:
    import matplotlib.pyplot as plt

    run, controller = res["run"], res["scheme"].blocks["controller"]
    t = run["t"]
    plot_tracking(ctx, run, label, tuple(f"report {f}" for f in figures),
                  extra=f", ρ = {res['rho']:.3g}, ε = {res['boundary_layer']:.3g}")
    t_hold = res["trajectory"].end_time
    window = (t >= t_hold + 0.5 * (t[-1] - t_hold)) & (t <= t_hold + 0.5 * (t[-1] - t_hold) + 0.05)
    if window.sum() > 1:
        u = run["actuation"][window]
        fig = joint_figure(t[window], [u - u.mean(axis=0)], ylabel="u − mean over window (N·m)",
                           title=f"torque during the hold, 50 ms window, {label}")
        ctx.save_figure(fig, "torque_zoom", "Torque (minus its mean) over 50 ms of the hold: the "
                        "chattering of the sampled switching law, or its absence")
    w = np.array([controller.robust_term(z) for z in run["sliding_variable"]])
    ctx.save_figure(joint_figure(t, [w], ylabel="robust term w (rad/s²)",
                                 title=f"robust term w = ρ z / max(‖z‖, ε), {label}"),
                    "robust_term", "Robust term w(z) at the logged samples (the report's ±ρ switching)")
    fig, axes = plt.subplots(1, 2, figsize=(11.0, 3.6))
    reach = res["reaching"]
    if reach is not None:
        ax = axes[0]
        ax.semilogy(reach["t"], reach["lyapunov_value"], label="V = ξᵀQξ")
        ax.semilogy(reach["t"], np.linalg.norm(reach["sliding_variable"], axis=1), label="‖z‖")
        ax.axhline(res["threshold"], color="k", lw=0.8, ls="--", label="layer θ")
        ax.set_xlabel("time (s)")
        ax.set_title("reaching run (initial velocity error)")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    ax = axes[1]
    ax.semilogy(t, np.maximum(np.linalg.norm(run["sliding_variable"], axis=1), 1e-16), lw=0.6,
                label="‖z‖")
    ax.semilogy(t, np.maximum(run["lyapunov_value"], 1e-30), lw=0.8, label="V")
    ax.axhline(res["threshold"], color="k", lw=0.8, ls="--", label="layer θ")
    ax.set_ylim(bottom=1e-4 * res["threshold"] if res["threshold"] > 0 else 1e-16)
    ax.set_xlabel("time (s)")
    ax.set_title("tracking run")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    ctx.save_figure(fig, "lyapunov", "V = ξᵀQξ and ‖z‖ (log axes): V decreases outside the layer")


def _record(res: dict, params: dict, ctx) -> None:
    reach = res["reaching"]
    extra = {} if reach is None else {
        "reaching_t": reach["t"], "reaching_lyapunov_value": reach["lyapunov_value"],
        "reaching_sliding_variable": reach["sliding_variable"]}
    record_tracking(ctx, res["run"], params, **extra)


def _experiment(suffix: str):
    p_scale, kappa, section, figures = SLIDING_MODE_CASES[suffix]
    label = section.split("(")[1].rstrip(")")
    # 8 s: the 2 s move and a 6 s hold; at 20 µs the error settles within ~1 s of the hold
    parameters = move_parameters(duration=8.0, link2_mass_scale=1.2, link2_inertia_scale=1.3,
                                 period=DEFAULT_PERIOD) + (
        Parameter("P", p_scale, "", "Lyapunov right-hand side P = P·I (the report's Z_1 / Z_10)",
                  low=1e-9),
        Parameter("rho", 0.0, "rad/s²", "robust gain ρ (0: suggest_rho rule)", low=0.0),
        Parameter("rho_margin", 1.2, "", "safety factor of the ρ rule", low=1.0),
        Parameter("rho_position_error", 0.01, "rad", "half-width of the position-error box of "
                  "the ρ rule", low=0.0),
        Parameter("rho_velocity_error", 0.1, "rad/s", "half-width of the velocity-error box of "
                  "the ρ rule", low=0.0),
        Parameter("rho_error_samples", 10, "", "random errors per trajectory sample (ρ rule)",
                  low=0, high=MAX_SAMPLES),
        Parameter("boundary_layer", 0.0, "rad·s", "explicit boundary layer ε on ‖z‖ (0: use "
                  "boundary_layer_scale)", low=0.0),
        Parameter("boundary_layer_scale", kappa, "", "ε = scale·ρ·Ts·λmax(Q22) (0 with "
                  "boundary_layer 0: pure switching)", low=0.0),
        Parameter("reaching_velocity_error", 0.1, "rad/s", "initial velocity error of the "
                  "reaching run (0: no reaching run)", low=0.0),
        Parameter("reaching_duration", 0.5, "s", "length of the reaching run",
                  low=1e-3, high=MAX_SIMULATED_TIME),
    )
    return define_experiment(
        id=f"ch4-sliding-mode-{suffix}",
        title=f"robust sliding mode on the uncertain Puma, {label}",
        source=f"001 {section}",
        description=("Inverse dynamics on the nominal model plus the robust term "
                     "w = ρ z/max(‖z‖, ε), z = DᵀQξ, P = p·I, driving the uncertain Puma (link 2 "
                     "+20 % mass, +30 % inertia) along the chapter 3 jtraj; ρ by suggest_rho, "
                     "ε = κ ρ Ts λmax(Q22), controller sampled at 20 µs; a reaching run from a "
                     "velocity error checks that V = ξᵀQξ decreases outside the layer."),
        parameters=parameters, study=sliding_mode_study, measure=sliding_mode_metrics,
        figures=lambda res, params, ctx: _plot(ctx, res, label, figures), record=_record,
        schemes=("sliding_mode", "sliding_mode_compensation"),
        metric_units=JOINT_METRIC_UNITS | {"rho": "rad/s²", "torque_total_variation_hold": "N·m/s"},
        metrics=JOINT_METRICS + ("rho", "boundary_layer", "switching_band",
                                 "predicted_error_reduction", "torque_total_variation_hold",
                                 "lyapunov_increase_outside_layer"))


for _suffix in SLIDING_MODE_CASES:
    _experiment(_suffix)

_SMC_IDS = tuple(f"ch4-sliding-mode-{s}" for s in SLIDING_MODE_CASES)


def _judge_error(m) -> ClaimResult:
    id_error = m["ch3-inverse-dynamics-uncertain"]["final_error_norm"]
    ratios = {s: id_error / m[f"ch4-sliding-mode-{s}"]["final_error_norm"] for s in SLIDING_MODE_CASES}
    pred = {s: m[f"ch4-sliding-mode-{s}"]["predicted_error_reduction"] for s in SLIDING_MODE_CASES}
    return ClaimResult(
        f"final error norm: inverse dynamics {id_error:.3g} rad; reduction by sliding mode "
        + ", ".join(f"{s} {ratios[s]:.3g}× (predicted {pred[s]:.3g}×)" for s in SLIDING_MODE_CASES)
        + f"; ρ = {m['ch4-sliding-mode-z1']['rho']:.3g} rad/s², "
          f"Ts = {m['ch4-sliding-mode-z1']['sample_period'] * 1e6:.3g} µs",
        ratios["z1"] >= 10.0 and ratios["z10"] >= 10.0)


register_claim(Claim(
    id="ch4-sliding-mode-removes-error", source="001 ch. 4",
    text="sliding mode on the uncertain model removes the residual error of inverse dynamics "
         "(final error ≥ 10× smaller than inverse dynamics on the same robot)",
    paper_value="the error goes to zero with the robust term (Figs. 4.4, 4.7, 4.10, 4.13)",
    experiments=("ch3-inverse-dynamics-uncertain",) + _SMC_IDS, evaluate=_judge_error))


def _judge_chattering(m) -> ClaimResult:
    tv = {s: m[f"ch4-sliding-mode-{s}"]["torque_total_variation"] for s in SLIDING_MODE_CASES}
    tv_id = m["ch3-inverse-dynamics-uncertain"]["torque_total_variation"]
    r1, r10 = tv["z1"] / tv["z1-bl"], tv["z10"] / tv["z10-bl"]
    return ClaimResult(
        "torque total variation (N·m/s): "
        + ", ".join(f"{s} {v:.4g}" for s, v in tv.items())
        + f" (inverse dynamics {tv_id:.3g}); boundary layer divides it by {r1:.3g} (Z_1) and "
          f"{r10:.3g} (Z_10)",
        r1 >= 5.0 and r10 >= 5.0 and tv["z1"] > 10.0 * tv_id and tv["z10"] > 10.0 * tv_id)


register_claim(Claim(
    id="ch4-boundary-layer-smooths-chattering", source="001 ch. 4",
    text="without boundary layer the torque chatters; the boundary layer smooths it (torque total "
         "variation ≥ 5× smaller)",
    paper_value="w switches between ±ρ (±20) very quickly without boundary layer; smooth with it "
                "(Figs. 4.5, 4.8, 4.11, 4.14)",
    experiments=("ch3-inverse-dynamics-uncertain",) + _SMC_IDS, evaluate=_judge_chattering))


def _judge_lyapunov(m) -> ClaimResult:
    inc = {s: m[f"ch4-sliding-mode-{s}"]["lyapunov_increase_outside_layer"] for s in SLIDING_MODE_CASES}
    ratio = {s: m[f"ch4-sliding-mode-{s}"]["lyapunov_reaching_ratio"] for s in SLIDING_MODE_CASES}
    fmt = lambda v: "n/a" if v is None else f"{v:.2e}"  # noqa: E731
    return ClaimResult(
        "largest step increase of V outside the layer (relative to V0): "
        + ", ".join(f"{s} {fmt(v)}" for s, v in inc.items())
        + "; V on entering the layer / V0: " + ", ".join(f"{s} {fmt(v)}" for s, v in ratio.items()),
        all(v is not None and v < 0.0 for v in inc.values()))


register_claim(Claim(
    id="ch4-sliding-mode-lyapunov", source="001 §4.1",
    text="V(ξ) = ξᵀQξ decreases outside the boundary layer (V̇ = −ξᵀPξ + 2zᵀ(η − w) < 0 for "
         "ρ ≥ ‖η‖)",
    paper_value="V̇ < 0 (theory)", experiments=_SMC_IDS, evaluate=_judge_lyapunov))
