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
* **ρ** = 20 rad/s² (``rho``) for every case: the report's amplitude of w ("the input
  oscillates between -20 and +20 very quickly", §4.7, Fig. 4.11).  Beside it each run reports
  ``rho_uncertainty_bound``, the bound :math:`\lVert\eta_0\rVert/(1-\alpha)` of
  :func:`~drake_robctl.controllers.suggest_rho` on the simulated robot (every sample of the
  move, ``rho_error_samples`` random errors per sample in the box
  :math:`|\tilde q_i| \le` ``rho_position_error``, :math:`|\dot{\tilde q}_i| \le`
  ``rho_velocity_error``; about 1 rad/s²), so ρ = 20 holds the Lyapunov condition
  ρ ≥ ‖η‖ with a wide margin.  ``rho = 0`` selects ``rho_margin`` × that bound instead.
* **ε** = 1e-4 (``boundary_layer``), one absolute value for Z_1 and Z_10, as the report's law
  has one ε.  The report gives no number; 1e-4 is the thinnest layer inside which the sampled
  linear law does not oscillate for the stiffer case, Z_10, at the sample period below
  (:math:`\rho T_s \lambda_{max}(Q_{22}) = 20 \cdot 2\cdot10^{-5} \cdot 0.2506 = 1.0\cdot10^{-4}`;
  inside the layer :math:`w = (\rho/\varepsilon) z` adds the velocity gain
  :math:`\rho Q_{22}/\varepsilon = 1/T_s`).  Z_1's z is ten times smaller, so the same ε is
  ten times wider for it: its layer is a weaker linear law (added stiffness
  :math:`\rho Q_{21}/\varepsilon` = 250 1/s² against 2500 for Z_10), and the two cases
  differ as the report shows them to.  Without boundary layer the two cases are the same
  closed loop (w = ρ z/‖z‖ does not change when z is scaled by p): they differ only in
  round-off.  ``boundary_layer_scale`` κ > 0 selects the older relative rule
  :math:`\varepsilon = \kappa\rho T_s\lambda_{max}(Q_{22})` instead.
* **Sampling**: the controller is sampled at ``period`` = 20 µs with a zero-order hold.  The
  report's law is continuous-time (Simulink) and gives no period; a continuous switching law
  makes an error-controlled integrator chatter instead of the torque.  20 µs is chosen by
  convergence: the experiment ``ch4-sliding-mode-sample-period`` runs Z_1 without and Z_10
  with boundary layer at 1 ms … 10 µs, and at 20 µs the boundary-layer (Lipschitz) law's
  error is within 5 % of its value at 10 µs.  The pure switching law has no such limit: its
  sampled error keeps falling with Ts (the relay's equivalent gain is 2/(Ts Q22), see below),
  so it is judged at the same 20 µs.

Judged on statistics, not on one instant
----------------------------------------
A sampled relay amplifies round-off, and w = ρ z/‖z‖ is discontinuous at z = 0.  A run that
starts exactly on the trajectory has z(0) = 0 to the last bit and w = 0 at first; a start
1e-12 rad away gets a full ρ = 20 rad/s² along the offset, and the two end in different
chattering regimes (measured at 20 µs, Z_1: median hold error 2.9e-4 rad from the exact
start, 9.5e-5 rad from starts 1e-12 rad away along ±(1, …, 1)).  Off the exact start the error
still depends on the direction: the run medians of starts in random directions spread by
2.2× over three directions and 5.5× over five, while ‖z‖ stays at the relay's chattering level.
Which run a machine computes is otherwise decided by round-off, which is why the error at the
last instant differed between machines.
The runs without boundary layer therefore start ``start_offset`` = 1e-12 rad off the
trajectory in ``starts`` = 3 seeded random directions, and the claims are judged on
statistics over the second half of the hold and over the starts: the quartiles of ‖q̃‖
(``hold_error_median``, the median of the runs' medians; ``hold_error_q25`` /
``hold_error_q75`` the outer quartiles, ``hold_error_start_spread`` the ratio of the largest
to the smallest run median), the median over the starts of the torque's total variation over
the hold and of ‖z‖ over the late hold.  The boundary-layer law is Lipschitz and starts
exactly on the trajectory.  ``tests/test_sliding_mode_claims.py`` checks that the statistics
and verdicts do not move between start directions.

What the sampling does to the error
-----------------------------------
:mod:`~drake_robctl.analysis.sliding_mode_sampling` derives it: sampled, the relay chatters
with :math:`\lVert z \rVert \approx \rho T_s Q_{22}/2` and adds the stiffness
:math:`2k_d/((k_p + 1) T_s)` to :math:`k_p`, so the residual error of inverse dynamics is only
divided by :math:`r = 1 + \rho Q_{21}/(\varepsilon_{eff} k_p)`
(:func:`~drake_robctl.analysis.sliding_mode_sampling.predicted_error_reduction`; 1.25 at
:math:`T_s` = 1 ms, 13.5 at 20 µs), in steady state.  The sliding surface is slow (time
constant :math:`(k_p + 1)/k_d \approx 20` s), so during the 6 s hold the error is still
decaying along it from its value at the end of the move, and the measured reductions differ
from the steady-state prediction.  The relay holds z only to its chattering band, which
bounds :math:`\tilde q` only to about :math:`\rho T_s Q_{22}/(2 Q_{21})`: with the report's
ρ = 20 that is 4e-3 rad for both Z_1 and Z_10, above the error inverse dynamics leaves, so
the pure switching law needs a shorter period than the layer law to remove the error
(``ch4-sliding-mode-sample-period``).

Lyapunov function: a *reaching run* of ``reaching_duration`` starts on the trajectory with
the velocity error :math:`\dot{\tilde q}_i(0) =` ``reaching_velocity_error``; V = ξᵀQξ (the
controller's ``lyapunov_value``) must decrease at every logged step with ‖z‖ above the layer
:math:`\theta = \max(\varepsilon, \rho T_s \lambda_{max}(Q_{22}))` (below one sample's
switching step a sampled law cannot act like the continuous one).

The loop is :func:`~drake_robctl.schemes.joint_space.sliding_mode_loop` (Fig. 4.1) with the
controller drawn as the blocks of Fig. 4.2 (``realization="blocks"``): the law of
:class:`~drake_robctl.controllers.SlidingModeController`, evaluated in C++ and latched by a
zero-order hold, so the 400,000 samples of a run cost no call into Python (the leaf gives the
same runs to round-off, ``tests/test_joint_control_experiments.py``; it costs 13-25 % more
per sample, ``benchmarks/bench_sampled_loop.py``).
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
from ..controllers.sliding_mode import robust_gain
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

__all__ = [
    "DEFAULT_BOUNDARY_LAYER",
    "DEFAULT_PERIOD",
    "DEFAULT_RHO",
    "RUN_COST",
    "SLIDING_MODE_CASES",
    "design_rho",
    "hold_error_statistics",
    "late_hold",
    "rho_uncertainty_bound",
    "sliding_mode_metrics",
    "sliding_mode_study",
    "start_offsets",
]

#: Default controller sample period (s), chosen by convergence
#: (``ch4-sliding-mode-sample-period``).
DEFAULT_PERIOD = 2e-5
#: Robust gain ρ (rad/s²): the report's ±20 amplitude of w (001 §4.7, Fig. 4.11).
DEFAULT_RHO = 20.0
#: Boundary layer ε on ‖z‖, one absolute value for Z_1 and Z_10 (module docstring).
DEFAULT_BOUNDARY_LAYER = 1e-4

#: id suffix -> (P scale, boundary layer ε, report section, report figures).
SLIDING_MODE_CASES: dict[str, tuple[float, float, str, tuple[str, str, str]]] = {
    "z1": (1.0, 0.0, "§4.5 (Z_1 without boundary layer)", ("Fig. 4.3", "Fig. 4.4", "Fig. 4.5")),
    "z1-bl": (1.0, DEFAULT_BOUNDARY_LAYER, "§4.6 (Z_1 with boundary layer)",
              ("Fig. 4.6", "Fig. 4.7", "Fig. 4.8")),
    "z10": (10.0, 0.0, "§4.7 (Z_10 without boundary layer)", ("Fig. 4.9", "Fig. 4.10", "Fig. 4.11")),
    "z10-bl": (10.0, DEFAULT_BOUNDARY_LAYER, "§4.8 (Z_10 with boundary layer)",
               ("Fig. 4.12", "Fig. 4.13", "Fig. 4.14")),
}


def rho_uncertainty_bound(params: dict, traj, model_plant, plant) -> float:
    r"""The Lyapunov bound :math:`\max \lVert\eta_0\rVert/(1-\alpha)` of an experiment's move.

    :func:`~drake_robctl.controllers.suggest_rho` with margin 1 on the simulated robot against
    the nominal model, over the move and the error box of ``rho_position_error``,
    ``rho_velocity_error`` (``rho_error_samples`` errors per sample).
    """
    return suggest_rho(model_plant, plant, traj.q, traj.qd, traj.qdd, kp=params["kp"],
                       kd=params["kd"], position_error=params["rho_position_error"],
                       velocity_error=params["rho_velocity_error"],
                       num_error_samples=params["rho_error_samples"], margin=1.0)


def design_rho(params: dict, bound: float) -> float:
    """ρ of an experiment: ``params["rho"]`` if > 0, else ``rho_margin`` × ``bound``."""
    if params["rho"] > 0.0:
        return float(params["rho"])
    return params["rho_margin"] * bound


def _boundary_layer(params: dict, rho: float, Q: np.ndarray) -> float:
    if params["boundary_layer_scale"] == 0.0:
        return float(params["boundary_layer"])
    if params["boundary_layer"] > 0.0:
        raise ValueError("give boundary_layer or boundary_layer_scale, not both (boundary_layer="
                         f"{params['boundary_layer']:g}, boundary_layer_scale="
                         f"{params['boundary_layer_scale']:g})")
    if params["period"] == 0.0:
        raise ValueError("boundary_layer_scale needs a sampled controller (period > 0); give "
                         "boundary_layer explicitly for a continuous law")
    return params["boundary_layer_scale"] * switching_band(rho, params["period"], Q)


def sliding_mode_study(params: dict) -> dict:
    """Simulate one sliding-mode experiment: the tracking run and the reaching run.

    Returns
    -------
    dict
        ``scheme``, ``trajectory``, ``runs`` (one per start of :func:`start_offsets`; ``run``
        is the first), ``rho``, ``rho_bound`` (:func:`rho_uncertainty_bound`),
        ``boundary_layer``, ``Q``, ``band`` (the
        switching band), ``threshold`` (the layer θ of the Lyapunov check), ``run`` and
        ``reaching`` (the :func:`~drake_robctl.schemes.joint_space.joint_signals` of the two
        runs; ``reaching`` is None when ``reaching_velocity_error`` is 0).
    """
    traj = chapter3_trajectory(params["q_init"], params["q_final"], params["trajectory_time"])
    perturbation = link2_perturbation(params["link2_mass_scale"], params["link2_inertia_scale"])
    n = traj.n
    Q = sliding_mode_lyapunov_matrix(params["kp"] * np.eye(n), params["kd"] * np.eye(n),
                                     params["P"] * np.eye(2 * n))
    bound = rho_uncertainty_bound(params, traj, make_puma560_plant(),
                                  make_puma560_plant(perturbation=perturbation))
    rho = design_rho(params, bound)
    eps = _boundary_layer(params, rho, Q)
    scheme = sliding_mode_loop(
        traj, params["kp"], params["kd"], rho=rho, P=params["P"], boundary_layer=eps,
        perturbation=perturbation, period=params["period"], log_period=params["log_period"],
        realization="blocks")
    settings = SimulationSettings(accuracy=params["accuracy"])
    q0, v0, _ = traj.sample(0.0)
    runs = []
    for offset in start_offsets(params, n):
        start = None if not offset.any() else initial_context(scheme, np.concatenate([q0 + offset, v0]))
        runs.append(joint_signals(simulate_scheme(scheme, params["duration"], context=start,
                                                  settings=settings)))
    band = switching_band(rho, params["period"], Q)
    reaching = None
    if params["reaching_velocity_error"] > 0.0:
        x0 = np.concatenate([q0, v0 - params["reaching_velocity_error"]])   # q̃̇(0) = e_v
        reaching = joint_signals(simulate_scheme(scheme, params["reaching_duration"],
                                                 context=initial_context(scheme, x0),
                                                 settings=settings))
    return {"scheme": scheme, "trajectory": traj, "rho": rho, "rho_bound": bound,
            "boundary_layer": eps, "Q": Q, "band": band, "threshold": max(eps, band), "run": runs[0], "runs": runs,
            "reaching": reaching}


def start_offsets(params: dict, n: int) -> list[np.ndarray]:
    """Initial position offsets q(0) − q_d(0) (rad) of an experiment's tracking runs.

    ``starts`` offsets of norm ``start_offset`` in directions drawn uniformly on the sphere
    (seeded with ``start_seed``); one zero offset when ``start_offset`` is 0.  The relay
    w = ρ z/‖z‖ is discontinuous at z = 0: from the exact start (z(0) = 0 to the last bit) its
    first action is w = 0, from any start off it a full ρ along the offset, and which of the
    two a run sees is otherwise decided by round-off.
    """
    if params["start_offset"] == 0.0:
        return [np.zeros(n)]
    rng = np.random.default_rng(int(params["start_seed"]))
    directions = rng.standard_normal((int(params["starts"]), n))
    return [params["start_offset"] * d / np.linalg.norm(d) for d in directions]


def late_hold(t, hold_start: float) -> np.ndarray:
    r"""Mask of the second half of the hold, :math:`t \ge t_h + (t_{end} - t_h)/2`: the window
    of every hold statistic of these experiments."""
    t = np.asarray(t)
    return t >= hold_start + 0.5 * (t[-1] - hold_start)


def hold_error_statistics(t, q_desired, q, hold_start: float) -> dict:
    r"""Median and quartiles of ‖q̃(t)‖ over the second half of the hold (rad).

    The window is :math:`t \ge t_h + (t_{end} - t_h)/2`, :math:`t_h` the end of the move; a
    statistic over it, unlike the error at the last instant, does not follow the round-off
    that a sampled relay amplifies.  NaN when the run has no hold.
    """
    t = np.asarray(t)
    late = late_hold(t, hold_start)
    if t[-1] <= hold_start or not late.any():
        return dict.fromkeys(("hold_error_median", "hold_error_q25", "hold_error_q75"), float("nan"))
    e = np.linalg.norm(np.asarray(q_desired)[late] - np.asarray(q)[late], axis=1)
    q25, q50, q75 = np.percentile(e, [25.0, 50.0, 75.0])
    return {"hold_error_median": float(q50), "hold_error_q25": float(q25),
            "hold_error_q75": float(q75)}


def sliding_mode_metrics(res: dict, params: dict) -> dict:
    """Tracking metrics, the error and chattering statistics over the hold, the predicted error
    reduction and the Lyapunov check of the reaching run."""
    run, traj, rho, eps = res["run"], res["trajectory"], res["rho"], res["boundary_layer"]
    t = run["t"]
    metrics = tracking_metrics(t, run["q_desired"], run["q"], run["actuation"])
    hold = t >= traj.end_time
    late = late_hold(t, traj.end_time)
    per_run = [hold_error_statistics(t, r["q_desired"], r["q"], traj.end_time)
               | {"tv": (torque_total_variation(t[hold], r["actuation"][hold])
                         if hold.sum() > 1 else float("nan")),
                  "z": (float(np.median(np.linalg.norm(r["sliding_variable"][late], axis=1)))
                        if late.any() else float("nan"))}
               for r in res["runs"]]
    medians = [s["hold_error_median"] for s in per_run]
    metrics |= {   # over the window and the starts: median of the medians, outer quartiles
        "hold_error_median": float(np.median(medians)),
        "hold_error_q25": float(min(s["hold_error_q25"] for s in per_run)),
        "hold_error_q75": float(max(s["hold_error_q75"] for s in per_run)),
        "hold_error_start_spread": float(max(medians) / min(medians)),
        "starts": len(per_run),
    }
    metrics |= {
        "rho": rho,
        "rho_uncertainty_bound": res["rho_bound"],
        "sample_period": params["period"],
        "boundary_layer": eps,
        "switching_band": res["band"],
        "predicted_error_reduction": predicted_error_reduction(params["kp"], res["Q"], rho,
                                                               params["period"], eps),
        "sliding_variable_hold_level": float(np.median([s["z"] for s in per_run])),
        "torque_total_variation_hold": float(np.median([s["tv"] for s in per_run])),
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

    run = res["run"]
    t = run["t"]
    plot_tracking(ctx, run, label, tuple(f"report {f}" for f in figures),
                  extra=f", ρ = {res['rho']:.3g}, ε = {res['boundary_layer']:.3g}")
    t_hold = res["trajectory"].end_time
    window = late_hold(t, t_hold) & (t <= t_hold + 0.5 * (t[-1] - t_hold) + 0.05)
    if window.sum() > 1:
        u = run["actuation"][window]
        fig = joint_figure(t[window], [u - u.mean(axis=0)], ylabel="u − mean over window (N·m)",
                           title=f"torque during the hold, 50 ms window, {label}")
        ctx.save_figure(fig, "torque_zoom", "Torque (minus its mean) over 50 ms of the hold: the "
                        "chattering of the sampled switching law, or its absence")
    w = np.array([robust_gain(z, res["rho"], res["boundary_layer"]) * z
                  for z in run["sliding_variable"]])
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


_HOLD_METRICS = ("hold_error_median", "hold_error_q25", "hold_error_q75",
                 "hold_error_start_spread", "starts")
_HOLD_UNITS = {"rho": "rad/s²", "rho_uncertainty_bound": "rad/s²",
               "torque_total_variation_hold": "N·m/s"} | dict.fromkeys(_HOLD_METRICS[:3], "rad")
#: Rough wall seconds of one tracking run of a case (8 s simulated, controller at
#: :data:`DEFAULT_PERIOD`); a case costs that times its default number of starts (measured: 112-145 s for the three of
#: ch4-sliding-mode-z1 and -z10 on an idle 2-core machine).
RUN_COST = 40.0


def _experiment(suffix: str):
    p_scale, epsilon, section, figures = SLIDING_MODE_CASES[suffix]
    label = section.split("(")[1].rstrip(")")
    starts = 1 if epsilon > 0.0 else 3  # pure switching: three starts show its spread
    # 8 s: the 2 s move and a 6 s hold; at 20 µs the error settles within ~1 s of the hold
    parameters = move_parameters(duration=8.0, link2_mass_scale=1.2, link2_inertia_scale=1.3,
                                 period=DEFAULT_PERIOD) + (
        Parameter("P", p_scale, "", "Lyapunov right-hand side P = P·I (the report's Z_1 / Z_10)",
                  low=1e-9),
        Parameter("rho", DEFAULT_RHO, "rad/s²", "robust gain ρ (the report's ±20; 0: "
                  "rho_margin × the suggest_rho bound)", low=0.0),
        Parameter("rho_margin", 1.2, "", "safety factor of the ρ rule (rho = 0)", low=1.0),
        Parameter("rho_position_error", 0.01, "rad", "half-width of the position-error box of "
                  "the ρ rule", low=0.0),
        Parameter("rho_velocity_error", 0.1, "rad/s", "half-width of the velocity-error box of "
                  "the ρ rule", low=0.0),
        Parameter("rho_error_samples", 10, "", "random errors per trajectory sample (ρ rule)",
                  low=0, high=MAX_SAMPLES),
        Parameter("boundary_layer", epsilon, "rad·s", "boundary layer ε on ‖z‖, one absolute "
                  "value for Z_1 and Z_10 (0: pure switching)", low=0.0),
        Parameter("boundary_layer_scale", 0.0, "", "> 0: ε = scale·ρ·Ts·λmax(Q22) instead of "
                  "boundary_layer (the older relative rule)", low=0.0),
        Parameter("start_offset", 0.0 if epsilon > 0.0 else 1e-12, "rad", "norm of q(0) − "
                  "q_d(0) of the tracking runs (0: the exact start; the relay is discontinuous "
                  "at z = 0, so its runs start 1e-12 off, in seeded random directions)",
                  low=0.0, high=0.1),
        Parameter("starts", starts, "", "tracking runs, one per start "
                  "direction (the metrics of the hold are statistics over them)", low=1, high=50),
        Parameter("start_seed", 0, "", "seed of the start directions", low=0, high=2**31 - 1),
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
                     "+20 % mass, +30 % inertia) along the chapter 3 jtraj; ρ = 20 rad/s² (the "
                     "report's ±20), one absolute ε = 1e-4 for Z_1 and Z_10 (0 without boundary "
                     "layer), controller sampled at 20 µs (chosen by convergence); the error is "
                     "judged by its quartiles over the second half of the hold; a reaching run from "
                     "a velocity error checks that V = ξᵀQξ decreases outside the layer."),
        parameters=parameters, study=sliding_mode_study, measure=sliding_mode_metrics,
        figures=lambda res, params, ctx: _plot(ctx, res, label, figures), record=_record,
        schemes=("sliding_mode", "sliding_mode_compensation"),
        metric_units=JOINT_METRIC_UNITS | _HOLD_UNITS,
        metrics=JOINT_METRICS + _HOLD_METRICS + (
            "rho", "rho_uncertainty_bound", "boundary_layer", "switching_band",
            "predicted_error_reduction", "sliding_variable_hold_level",
            "torque_total_variation_hold", "lyapunov_increase_outside_layer"),
        cost=RUN_COST * starts)


for _suffix in SLIDING_MODE_CASES:
    _experiment(_suffix)

_SMC_IDS = tuple(f"ch4-sliding-mode-{s}" for s in SLIDING_MODE_CASES)


def _judge_error(m) -> ClaimResult:
    id_error = m["ch3-inverse-dynamics-uncertain"]["final_error_norm"]
    runs = {s: m[f"ch4-sliding-mode-{s}"] for s in SLIDING_MODE_CASES}
    # judged on the upper quartile over the late hold and the starts: the error must stay
    # 10× below inverse dynamics for three quarters of the window in every start
    ratio = {s: id_error / r["hold_error_q75"] for s, r in runs.items()}
    parts = []
    for s, r in runs.items():
        part = (f"{s} {ratio[s]:.3g}× (median {id_error / r['hold_error_median']:.3g}×, best "
                f"quartile {id_error / r['hold_error_q25']:.3g}×")
        if r["starts"] > 1:
            part += f"; run medians over {r['starts']:.0f} starts spread {r['hold_error_start_spread']:.3g}×"
        part += f"; steady-state prediction {r['predicted_error_reduction']:.3g}×)"
        if r["boundary_layer"] == 0.0 and ratio[s] < 10.0:
            part += (" [the sampled relay holds ‖z‖ only within its chattering band "
                     f"{0.5 * r['switching_band']:.2g}, where round-off decides the error; it "
                     "falls as Ts does (ch4-sliding-mode-sample-period)]")
        if r["boundary_layer"] > 0.0 and ratio[s] < 10.0:
            # r − 1 = ρ Q21/(ε kp): the layer that would predict 10× in steady state
            need = r["boundary_layer"] * (r["predicted_error_reduction"] - 1.0) / 9.0
            part += (f" [ε = {r['boundary_layer']:.3g} is a linear law too weak for 10×: the "
                     f"steady-state 10× needs ε ≤ {need:.2g}, where the sampled law oscillates "
                     f"(one sample's switching step is {r['switching_band']:.2g})]")
        parts.append(part)
    z1 = runs["z1"]
    return ClaimResult(
        f"inverse dynamics leaves {id_error:.3g} rad; sliding mode divides it (upper quartile "
        "of ‖q̃‖ over the second half of the hold and the starts) by " + "; ".join(parts)
        + f"; ρ = {z1['rho']:.3g} rad/s² (bound of ‖η‖ along the move "
          f"{z1['rho_uncertainty_bound']:.3g}), Ts = {z1['sample_period'] * 1e6:.3g} µs",
        all(v >= 10.0 for v in ratio.values()))


register_claim(Claim(
    id="ch4-sliding-mode-removes-error", source="001 ch. 4",
    text="sliding mode on the uncertain model removes the residual error of inverse dynamics: "
         "‖q̃‖ ≥ 10× below inverse dynamics on the same robot for three quarters of the second "
         "half of the hold (its upper quartile; the runs without boundary layer start 1e-12 rad "
         "off the trajectory in three directions and the quartile is over all of them), for "
         "Z_1 and Z_10 with and without boundary layer.  The report prints no error values "
         "and no ε; our reading: ρ = 20 (its ±20) and one absolute ε = 1e-4 for both cases, "
         "the controller sampled at 20 µs (chosen by convergence).  Without boundary layer "
         "Z_1 and Z_10 are the same loop (w = ρz/‖z‖ ignores the scale of z); with it, Z_1's "
         "layer is ten times wider relative to its z, a weaker linear law",
    paper_value="\"in steady state ξ = ξ̇ = 0 then q̃ = q̃̇ = 0\" (§4.1); error plots Figs. 4.4, "
                "4.7, 4.10, 4.13",
    experiments=("ch3-inverse-dynamics-uncertain",) + _SMC_IDS, evaluate=_judge_error))


def _judge_chattering(m) -> ClaimResult:
    runs = {s: m[f"ch4-sliding-mode-{s}"] for s in SLIDING_MODE_CASES}
    tv = {s: r["torque_total_variation_hold"] for s, r in runs.items()}
    smooth = {p: tv[p] / tv[f"{p}-bl"] for p in ("z1", "z10")}
    # the sampled relay's signature: ‖z‖ chatters at half of one sample's switching step
    level = {p: runs[p]["sliding_variable_hold_level"] / (0.5 * runs[p]["switching_band"])
             for p in ("z1", "z10")}
    return ClaimResult(
        "torque total variation over the hold (N·m/s): "
        + ", ".join(f"{s} {v:.4g}" for s, v in tv.items())
        + f"; the boundary layer divides it by {smooth['z1']:.3g} (Z_1) and {smooth['z10']:.3g} "
          "(Z_10); without it the median ‖z‖ over the hold is "
        + ", ".join(f"{level[p]:.3g}× (Z_{p[1:]})" for p in level)
        + " half a sample's switching step ρTsλmax(Q22)/2, the chattering relay",
        all(v >= 5.0 for v in smooth.values()) and all(0.25 <= v <= 4.0 for v in level.values()))


register_claim(Claim(
    id="ch4-boundary-layer-smooths-chattering", source="001 ch. 4",
    text="without boundary layer the control chatters (‖z‖ held at the relay's chattering "
         "level, ρTsλmax(Q22)/2 within a factor 4); the boundary layer smooths it (torque total "
         "variation over the hold ≥ 5× smaller), for Z_1 and for Z_10",
    paper_value="w switches between ±ρ (±20) very quickly without boundary layer; smooth with it "
                "(Figs. 4.5, 4.8, 4.11, 4.14)",
    experiments=_SMC_IDS, evaluate=_judge_chattering))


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
