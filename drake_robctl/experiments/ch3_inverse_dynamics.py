r"""Chapter 3 of the Puma report: inverse dynamics (computed torque) in joint space.

The report (document 001, ch. 3) steers the Puma 560 along a quintic ``jtraj`` from
:math:`q_{init} = [0, 0.1, 0, 0, 0.1, 0]` to :math:`q_{final} = [0.2, 0.3, 0.1, 0.4, 0.25, 0.35]`
with

.. math::

    u = \hat M(q)\, y + \hat n(q, \dot q), \qquad
    y = \ddot q_d + K_d \dot{\tilde q} + K_p \tilde q, \qquad K_p = 400 I,\ K_d = 20 I,

first on the nominal robot (the closed loop is then
:math:`\ddot{\tilde q} + K_d \dot{\tilde q} + K_p \tilde q = 0`: the error vanishes), then on
the "uncertain" Puma whose link 2 is 20 % heavier with 30 % more inertia
(:data:`~drake_robctl.plants.puma560.UNCERTAIN_PUMA`) while the controller keeps the nominal
model: the mismatch :math:`\eta = (M^{-1}\hat M - I) y + M^{-1}(\hat n - n)` leaves the
steady-state error :math:`\tilde q_\infty = -K_p^{-1} \eta_\infty` (mostly the gravity
mismatch of link 2, which couples into joints 1 and 3).

Choices: the move takes ``trajectory_time`` = 2 s and the end point is then held until
``duration`` = 20 s (the same run length as chapter 4, whose slowest mode needs it); the
controller is sampled at 1 ms with a zero-order hold (``period``; 0 gives the continuous
law), the same setting as the chapter 4 sliding-mode controller so that the two compare.

The loop is :func:`~drake_robctl.schemes.joint_space.inverse_dynamics_loop` (Fig. 3.1); the
move :func:`~drake_robctl.planners.puma_report_paths.chapter3_trajectory`; the predicted
residual error
:func:`~drake_robctl.analysis.joint_stability.inverse_dynamics_steady_state_error`.
"""

from __future__ import annotations

import numpy as np

from ..analysis.joint_stability import inverse_dynamics_steady_state_error
from ..analysis.joint_tracking import (
    JOINT_METRIC_UNITS,
    JOINT_METRICS,
    tracking_metrics,
)
from ..planners.puma_report_paths import Q_FINAL, Q_INIT, chapter3_trajectory
from ..plants.puma560 import link2_perturbation
from ..schemes import simulate_scheme
from ..schemes.joint_space import inverse_dynamics_loop, joint_signals
from ..simulation import SimulationSettings
from .common import joint_figure, save_puma_animation
from .registry import MAX_SIMULATED_TIME, Claim, ClaimResult, Parameter, register_claim
from .skeleton import define_experiment

__all__ = ["inverse_dynamics_study", "inverse_dynamics_metrics", "move_parameters",
           "plot_tracking", "record_tracking", "SETTLING_THRESHOLD"]

#: Settling bound (rad) on the largest joint error.
SETTLING_THRESHOLD = 1e-3


def move_parameters(*, duration: float, link2_mass_scale: float, link2_inertia_scale: float,
                    period: float) -> tuple[Parameter, ...]:
    """Parameters shared by the chapter 3 and chapter 4 experiments (the move and the robot)."""
    return (
        Parameter("duration", duration, "s", "simulated time: the move, then its end point held",
                  low=1e-3, high=MAX_SIMULATED_TIME),
        Parameter("trajectory_time", 2.0, "s", "duration of the jtraj move",
                  low=1e-3, high=MAX_SIMULATED_TIME),
        Parameter("q_init", Q_INIT, "rad", "start configuration"),
        Parameter("q_final", Q_FINAL, "rad", "end configuration"),
        Parameter("kp", 400.0, "1/s²", "outer-loop proportional gain Kp = kp·I", low=1e-9),
        Parameter("kd", 20.0, "1/s", "outer-loop derivative gain Kd = kd·I", low=1e-9),
        Parameter("link2_mass_scale", link2_mass_scale, "", "link 2 mass of the simulated robot / "
                  "nominal (the controller's model stays nominal)", low=1e-3),
        Parameter("link2_inertia_scale", link2_inertia_scale, "",
                  "link 2 central inertia of the simulated robot / nominal", low=1e-3),
        Parameter("period", period, "s", "controller sample period, zero-order hold "
                  "(0: continuous law)", low=0.0),
        Parameter("log_period", 1e-3, "s", "scope sample period (uniform logs)", low=1e-6),
        Parameter("accuracy", 1e-6, "", "integrator target accuracy", low=1e-12, high=1e-1),
    )


def inverse_dynamics_study(params: dict) -> dict:
    """Simulate one inverse-dynamics experiment and predict its residual error.

    Returns
    -------
    dict
        ``scheme``, ``trajectory``, ``run`` (:func:`~drake_robctl.schemes.joint_space.joint_signals`
        of the logs) and
        ``predicted`` (q̃∞ of
        :func:`~drake_robctl.analysis.joint_stability.inverse_dynamics_steady_state_error`).
    """
    traj = chapter3_trajectory(params["q_init"], params["q_final"], params["trajectory_time"])
    scheme = inverse_dynamics_loop(
        traj, params["kp"], params["kd"],
        perturbation=link2_perturbation(params["link2_mass_scale"], params["link2_inertia_scale"]),
        period=params["period"], log_period=params["log_period"])
    logs = simulate_scheme(scheme, params["duration"],
                           settings=SimulationSettings(accuracy=params["accuracy"]))
    predicted = inverse_dynamics_steady_state_error(scheme.blocks["controller"].model_plant,
                                                    scheme.plant, traj.q[-1], params["kp"])
    return {"scheme": scheme, "trajectory": traj, "run": joint_signals(logs),
            "predicted": predicted}


def inverse_dynamics_metrics(res: dict, params: dict | None = None) -> dict:
    """Tracking metrics, the error during the motion and the predicted residual error."""
    run = res["run"]
    metrics = tracking_metrics(run["t"], run["q_desired"], run["q"], run["actuation"],
                               threshold=SETTLING_THRESHOLD)
    moving = run["t"] <= res["trajectory"].end_time
    metrics["max_error_during_motion"] = float(np.abs(run["error"][moving]).max())
    metrics["predicted_steady_state_error_norm"] = float(np.linalg.norm(res["predicted"]))
    return metrics


def plot_tracking(ctx, run: dict, label: str, figures, extra: str = "") -> None:
    """Joint evolution, error and torque figures of a chapter 3/4 run (its joint signals)."""
    t = run["t"]
    ctx.save_figure(joint_figure(t, [run["q"], run["q_desired"]], ylabel="joint position (rad)",
                                 title=f"joint evolution, {label}", legend=["actual", "desired"]),
                    "joints", f"Joint evolution: actual (solid), desired (dashed) ({figures[0]})")
    ctx.save_figure(joint_figure(t, [run["error"]], ylabel="position error q_d − q (rad)",
                                 title=f"position error, {label}"),
                    "error", f"Joint position error ({figures[1]})")
    ctx.save_figure(joint_figure(t, [run["actuation"]], ylabel="torque (N·m)",
                                 title=f"torque, {label}{extra}"),
                    "torque", f"Joint torques ({figures[2]})")


def record_tracking(ctx, run: dict, params: dict, **extra) -> None:
    """Signals (``signals.npz``: the run's joint signals and ``extra``) and the animation."""
    keys = ("t", "q", "v", "q_desired", "v_desired", "actuation", "sliding_variable",
            "lyapunov_value")
    ctx.save_signals("signals", **{k: run[k] for k in keys if k in run}, **extra)
    step = max(1, int(round(0.04 / params["log_period"])))
    save_puma_animation(ctx, run["t"][::step], run["q"][::step],
                        perturbation=link2_perturbation(params["link2_mass_scale"],
                                                        params["link2_inertia_scale"]))


def _experiment(exp_id: str, label: str, mass: float, inertia: float, section: str, figures):
    return define_experiment(
        id=exp_id, title=f"inverse dynamics, {label}", source=f"001 {section}",
        description=("Computed torque u = M̂(q)(q̈d + Kd q̃̇ + Kp q̃) + n̂(q, q̇) with the nominal "
                     "Puma as model, Kp = 400·I, Kd = 20·I, along a jtraj from q_init to q_final, "
                     "then holding q_final; the simulated robot's link 2 mass and inertia are "
                     f"scaled by {mass:g} and {inertia:g}."),
        parameters=move_parameters(duration=20.0, link2_mass_scale=mass,
                                   link2_inertia_scale=inertia, period=1e-3),
        study=inverse_dynamics_study, measure=inverse_dynamics_metrics,
        figures=lambda res, params, ctx: plot_tracking(ctx, res["run"], label, figures),
        record=lambda res, params, ctx: record_tracking(ctx, res["run"], params),
        schemes=("inverse_dynamics", "inverse_dynamics_controller"),
        metric_units=JOINT_METRIC_UNITS | {"max_error_during_motion": "rad",
                                           "predicted_steady_state_error_norm": "rad"},
        metrics=JOINT_METRICS + ("max_error_during_motion", "predicted_steady_state_error_norm"))


_experiment("ch3-inverse-dynamics-nominal", "nominal model", 1.0, 1.0, "§3.3.1",
            ("report Fig. 3.3", "report Fig. 3.4", "torque"))
_experiment("ch3-inverse-dynamics-uncertain", "uncertain link 2 (+20 % mass, +30 % inertia)",
            1.2, 1.3, "§3.3.2", ("report Fig. 3.5", "report Fig. 3.6", "torque"))


def _judge(m) -> ClaimResult:
    nom, unc = m["ch3-inverse-dynamics-nominal"], m["ch3-inverse-dynamics-uncertain"]
    e = [unc[f"steady_state_error_j{j}"] for j in range(1, 7)]
    floor = max(10.0 * nom["final_error_norm"], 1e-5)
    holds = (nom["final_error_norm"] < 1e-6 and nom["max_error"] < 1e-3
             and all(abs(v) > floor for v in e[:3]))
    return ClaimResult(
        f"nominal: final error norm {nom['final_error_norm']:.1e} rad, max {nom['max_error']:.1e} rad; "
        f"uncertain: steady-state error joints 1-3 = {e[0]:.2e}, {e[1]:.2e}, {e[2]:.2e} rad "
        f"(joints 4-6 ≤ {max(abs(v) for v in e[3:]):.1e} rad), norm {unc['final_error_norm']:.3g} "
        f"rad vs Kp⁻¹M̂⁻¹(g − ĝ) = {unc['predicted_steady_state_error_norm']:.3g} rad",
        holds)


register_claim(Claim(
    id="ch3-inverse-dynamics", source="001 ch. 3",
    text="inverse dynamics: error → 0 on the nominal model; residual error on joints 1-3 with the "
         "uncertain link 2",
    paper_value="error → 0 after a transient (ideal model); a residual error on joint 2 and, "
                "through the coupling, joints 1 and 3 (uncertain link 2)",
    experiments=("ch3-inverse-dynamics-nominal", "ch3-inverse-dynamics-uncertain"),
    evaluate=_judge))
