r"""Chapter 2 of the Puma report: PD control with gravity compensation in joint space.

The report (document 001, ch. 2) drives the Puma 560 along the chapter 1 straight segment
(:func:`~drake_robctl.planners.puma_report_paths.chapter1_trajectory`, wrist at
:math:`q_5 = \pi/4`) with

.. math::

    u = \gamma\,\hat g(q) + K_p \tilde q - K_d \dot q, \qquad \tilde q = q_d - q,

for three gain cases, :math:`(K_p, K_d) = (1, 2)`, :math:`(100, 20)`, :math:`(100, 40)`
(times I), and for 90 % gravity compensation (:math:`\gamma = 0.9`, case III gains).  For a
constant :math:`q_d` and exact compensation the Lyapunov function
:math:`V = \tfrac12 \dot q^T M \dot q + \tfrac12 \tilde q^T K_p \tilde q` has
:math:`\dot V = -\dot q^T (D + K_d) \dot q \le 0`, so the error vanishes for any SPD gains;
with :math:`\gamma < 1` it settles at the fixed point of
:math:`K_p \tilde q = (1 - \gamma)\, g(q_d - \tilde q)`
(:func:`~drake_robctl.analysis.joint_stability.gravity_fixed_point`).  The loop is
:func:`~drake_robctl.schemes.joint_space.pd_gravity_loop` (Figs. 2.2-2.3).

Each experiment tracks the path (``trajectory_time``, 10 s as in chapter 1) and then holds
its end point until ``duration``; the robot starts on the path at rest.  The default
durations let every case reach its steady state: case I is slow because the Puma's joint
friction :math:`D = B G^2` (9.5 N·m·s/rad on joint 2) adds to :math:`K_d = 2`, so its
slowest mode has time constant :math:`\approx (D + K_d)/K_p \approx 11.5` s (joint 2).
Measured with the default settings: the largest joint error of case I stays above 1e-3 rad
until t = 76 s and above 1e-4 rad until t = 102 s (the path ends at 10 s), hence its
150 s; cases II and III are within 1e-4 rad 0.8 s and 1.8 s after the end of the path,
hence 20 s.  The Lyapunov function is computed along the hold (constant :math:`q_d`) from
the logged states and the robot's mass matrix.
"""

from __future__ import annotations

import numpy as np

from ..analysis.joint_stability import (
    gravity_fixed_point,
    lyapunov_max_increase,
    pd_gravity_lyapunov,
)
from ..analysis.joint_tracking import (
    JOINT_METRIC_UNITS,
    JOINT_METRICS,
    tracking_metrics,
)
from ..planners.puma_report_paths import CHAPTER1_DURATION, chapter1_trajectory
from ..plants.puma560 import link2_perturbation
from ..schemes import simulate_scheme
from ..schemes.joint_space import joint_signals, pd_gravity_loop
from ..simulation import SimulationSettings
from .common import joint_figure, save_puma_animation
from .registry import MAX_SIMULATED_TIME, Claim, ClaimResult, Parameter, register_claim
from .skeleton import define_experiment

__all__ = ["pd_gravity_study", "pd_gravity_metrics", "PD_GRAVITY_CASES", "SETTLING_THRESHOLD"]

#: Settling bound (rad) on the largest joint error.
SETTLING_THRESHOLD = 1e-3

#: id suffix -> (Kp, Kd, gravity compensation, default duration [s], report section).
PD_GRAVITY_CASES: dict[str, tuple[float, float, float, float, str]] = {
    "case1": (1.0, 2.0, 1.0, 150.0, "§2.5.1 (case I)"),
    "case2": (100.0, 20.0, 1.0, 20.0, "§2.5.2 (case II)"),
    "case3": (100.0, 40.0, 1.0, 20.0, "§2.5.3 (case III)"),
    "90pct": (100.0, 40.0, 0.9, 20.0, "§2.5.4 (90 % gravity compensation)"),
}


def pd_gravity_study(params: dict) -> dict:
    """Simulate one PD + gravity experiment; its Lyapunov function and fixed point.

    Parameters
    ----------
    params : dict
        Resolved parameters of a ``ch2-pd-gravity-*`` experiment.

    Returns
    -------
    dict
        ``scheme`` (:class:`~drake_robctl.schemes.Scheme`), ``trajectory``, ``run`` (the
        :func:`~drake_robctl.schemes.joint_space.joint_signals` of the logs), ``hold``
        (boolean mask of the hold samples), ``V`` (the Lyapunov function on the hold) and
        ``fixed_point`` (q̃ of the partial-compensation fixed point).
    """
    traj = chapter1_trajectory(params["path"], duration=params["trajectory_time"])
    scheme = pd_gravity_loop(
        traj, params["kp"], params["kd"], gravity_compensation=params["gravity_compensation"],
        perturbation=link2_perturbation(params["link2_mass_scale"], params["link2_inertia_scale"]),
        period=params["period"], log_period=params["log_period"])
    logs = simulate_scheme(scheme, params["duration"],
                           settings=SimulationSettings(accuracy=params["accuracy"]))
    run = joint_signals(logs)
    hold = run["t"] >= traj.end_time
    V = pd_gravity_lyapunov(scheme.plant, run["q"][hold], run["v"][hold],
                            run["q_desired"][hold], params["kp"])
    fixed_point = gravity_fixed_point(scheme.blocks["controller"].model_plant, traj.q[-1],
                                      params["kp"], params["gravity_compensation"],
                                      plant=scheme.plant)
    return {"scheme": scheme, "trajectory": traj, "run": run, "hold": hold, "V": V,
            "fixed_point": fixed_point}


def pd_gravity_metrics(res: dict, params: dict | None = None) -> dict:
    """Tracking, settling after the motion, the Lyapunov check and the fixed point."""
    run = res["run"]
    metrics = tracking_metrics(run["t"], run["q_desired"], run["q"], run["actuation"],
                               threshold=SETTLING_THRESHOLD)
    metrics["settling_time_after_motion"] = max(metrics["settling_time"]
                                                - res["trajectory"].end_time, 0.0)
    V = res["V"]
    metrics["lyapunov_max_increase"] = lyapunov_max_increase(V)
    metrics["lyapunov_final_ratio"] = float(V[-1] / V[0]) if V.size and V[0] > 0 else float("nan")
    fixed_point = res["fixed_point"]
    fp_norm = float(np.linalg.norm(fixed_point))
    metrics["fixed_point_error_norm"] = fp_norm
    metrics |= {f"fixed_point_error_j{j + 1}": float(e) for j, e in enumerate(fixed_point)}
    mismatch = float(np.linalg.norm(run["error"][-1] - fixed_point))
    metrics["fixed_point_deviation"] = mismatch
    metrics["fixed_point_relative_deviation"] = mismatch / fp_norm if fp_norm > 0 else float("nan")
    return metrics


def _plot(ctx, res: dict, label: str) -> None:
    import matplotlib.pyplot as plt

    run, hold = res["run"], res["hold"]
    t, error = run["t"], run["error"]
    ctx.save_figure(joint_figure(t, [run["q"], run["q_desired"]], ylabel="joint position (rad)",
                                 title=f"joint evolution, {label}", legend=["actual", "desired"]),
                    "joints", "Joint evolution: actual (solid) and desired (dashed) "
                    "(report Figs. 2.1/2.3/2.5/2.7)")
    fig = joint_figure(t, [error], ylabel="position error q_d − q (rad)", title=f"error, {label}")
    fig.axes[0].axvline(res["trajectory"].end_time, color="k", lw=0.8, ls=":")
    ctx.save_figure(fig, "error", "Position error; the dotted line is the end of the motion "
                    "(report Figs. 2.2/2.4/2.6/2.8)")
    fig, ax = plt.subplots(figsize=(7.0, 3.2))
    ax.semilogy(t, np.maximum(np.abs(error).max(axis=1), 1e-16))
    ax.axhline(SETTLING_THRESHOLD, color="k", lw=0.8, ls="--", label="1e-3 rad")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("max |q_d − q| (rad)")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    ctx.save_figure(fig, "error_log", "Largest joint error on a log scale (settling)")
    ctx.save_figure(joint_figure(t, [run["actuation"]], ylabel="torque (N·m)",
                                 title=f"torque, {label}"), "torque", "Joint torques")
    fig, ax = plt.subplots(figsize=(7.0, 3.2))
    ax.semilogy(t[hold], np.maximum(res["V"], 1e-300))
    ax.set_xlabel("time (s)")
    ax.set_ylabel("V = ½q̇ᵀMq̇ + ½q̃ᵀKpq̃ (J)")
    ax.set_title("Lyapunov function while the end point is held (constant q_d)")
    ax.grid(alpha=0.3, which="both")
    ctx.save_figure(fig, "lyapunov", "Lyapunov function during the hold: it never increases")


def _record(res: dict, params: dict, ctx) -> None:
    run = res["run"]
    t, q = run["t"], run["q"]
    ctx.save_signals("signals", t=t, q=q, v=run["v"], q_desired=run["q_desired"],
                     actuation=run["actuation"], lyapunov_hold=res["V"],
                     fixed_point=res["fixed_point"])
    step = max(1, int(round(0.04 / params["log_period"])))
    save_puma_animation(ctx, t[::step], q[::step],
                        perturbation=link2_perturbation(params["link2_mass_scale"],
                                                        params["link2_inertia_scale"]))


def _experiment(suffix: str):
    kp, kd, gamma, duration, section = PD_GRAVITY_CASES[suffix]
    label = section.split("(")[1].rstrip(")")
    parameters = (
        Parameter("duration", duration, "s", "simulated time: the path, then its end point held",
                  low=1e-3, high=MAX_SIMULATED_TIME),
        Parameter("trajectory_time", CHAPTER1_DURATION, "s", "time to travel the chapter 1 path",
                  low=1e-3, high=MAX_SIMULATED_TIME),
        Parameter("path", "line", "", "chapter 1 path tracked", choices=("line", "circle")),
        Parameter("kp", kp, "N·m/rad", "proportional gain Kp = kp·I", low=1e-9),
        Parameter("kd", kd, "N·m·s/rad", "derivative gain Kd = kd·I", low=1e-9),
        Parameter("gravity_compensation", gamma, "", "compensated fraction of the model's gravity",
                  low=0.0, high=2.0),
        Parameter("link2_mass_scale", 1.0, "", "link 2 mass of the simulated robot / nominal "
                  "(the controller's model stays nominal)", low=1e-3),
        Parameter("link2_inertia_scale", 1.0, "", "link 2 inertia of the simulated robot / nominal",
                  low=1e-3),
        Parameter("period", 0.0, "s", "controller sample period (0: continuous law)", low=0.0),
        Parameter("log_period", 0.01, "s", "scope sample period", low=1e-6),
        Parameter("accuracy", 1e-6, "", "integrator target accuracy", low=1e-12, high=1e-1),
    )
    return define_experiment(
        id=f"ch2-pd-gravity-{suffix}",
        title=f"PD + gravity compensation, {label}: Kp = {kp:g}·I, Kd = {kd:g}·I"
              + ("" if gamma == 1.0 else f", {gamma:.0%} gravity compensation"),
        source=f"001 {section}",
        description=("Puma 560 tracking the chapter 1 straight segment (q5 = π/4) with "
                     "u = γ ĝ(q) + Kp q̃ − Kd q̇ (model: nominal Puma), then holding its end "
                     "point; error, settling to 1e-3 rad (largest joint error), torques, the "
                     "Lyapunov function during the hold and the partial-compensation fixed point."),
        parameters=parameters, study=pd_gravity_study, measure=pd_gravity_metrics,
        figures=lambda res, params, ctx: _plot(ctx, res, label), record=_record,
        schemes=("pd_gravity_linear",),
        metric_units=JOINT_METRIC_UNITS | {"settling_time_after_motion": "s",
                                           "fixed_point_error_norm": "rad"},
        metrics=JOINT_METRICS + ("settling_time_after_motion", "lyapunov_max_increase",
                                 "fixed_point_error_norm", "fixed_point_relative_deviation"))


for _suffix in PD_GRAVITY_CASES:
    _experiment(_suffix)


def _judge_pd_gravity(m) -> ClaimResult:
    exact = [m[f"ch2-pd-gravity-case{i}"] for i in (1, 2, 3)]
    finals = [e["final_error_norm"] for e in exact]
    settle = [e["settling_time"] for e in exact]
    partial = m["ch2-pd-gravity-90pct"]
    rel = partial["fixed_point_relative_deviation"]
    zero = all(f is not None and f < 1e-4 for f in finals)
    ordered = (None not in settle) and settle[0] > settle[1] and settle[0] > settle[2]
    fixed = rel is not None and rel < 0.01 and partial["final_error_norm"] > 1e-3
    fmt = lambda v: "not settled" if v is None else f"{v:.3g} s"  # noqa: E731
    return ClaimResult(
        f"final error norm {finals[0]:.1e} / {finals[1]:.1e} / {finals[2]:.1e} rad (cases I/II/III); "
        f"settling to 1e-3 rad at {fmt(settle[0])} / {fmt(settle[1])} / {fmt(settle[2])}; 90 %: "
        f"steady error {partial['final_error_norm']:.4g} rad vs fixed point "
        f"{partial['fixed_point_error_norm']:.4g} rad (deviation {rel:.1e} relative)",
        zero and ordered and fixed)


register_claim(Claim(
    id="ch2-pd-gravity", source="001 ch. 2",
    text="PD + exact gravity: zero steady-state error for any PD gains; higher gains settle faster; "
         "90 % gravity compensation leaves a steady-state error",
    paper_value="zero error in all three cases (case I after ~45 s, case II after ~3 s, case III a "
                "little slower than II); a residual error with 90 % compensation",
    experiments=tuple(f"ch2-pd-gravity-{s}" for s in PD_GRAVITY_CASES),
    evaluate=_judge_pd_gravity))


def _judge_lyapunov(m) -> ClaimResult:
    rows = [(s, m[f"ch2-pd-gravity-{s}"]) for s in ("case1", "case2", "case3")]
    inc = [r["lyapunov_max_increase"] for _, r in rows]
    holds = all(v is not None and v < 1e-6 for v in inc)
    return ClaimResult(
        "largest step increase of V during the hold, relative to V at its start: "
        + ", ".join(f"{s} {v:.1e}" if v is not None else f"{s} n/a" for (s, _), v in zip(rows, inc))
        + "; V(end)/V(start of hold): "
        + ", ".join(f"{r['lyapunov_final_ratio']:.1e}" for _, r in rows),
        holds)


register_claim(Claim(
    id="ch2-pd-gravity-lyapunov", source="001 §2.1, §2.4",
    text="with constant q_d and exact gravity compensation V = ½q̇ᵀMq̇ + ½q̃ᵀKpq̃ never increases "
         "(V̇ = −q̇ᵀ(D + Kd)q̇ ≤ 0): global asymptotic stability for any SPD Kp, Kd",
    paper_value="V̇ ≤ 0 (theory)",
    experiments=tuple(f"ch2-pd-gravity-case{i}" for i in (1, 2, 3)),
    evaluate=_judge_lyapunov))
