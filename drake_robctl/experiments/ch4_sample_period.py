r"""How the chapter 4 sliding-mode runs depend on the controller's sample period.

The report's law (document 001, ch. 4) is continuous-time and the report gives no sample
period; the experiments sample it with a zero-order hold.  This experiment chooses the period
by convergence instead of by a claim's threshold: it runs Z_1 without boundary layer (the pure
switching law) and Z_10 with boundary layer (the Lipschitz law) of
:mod:`~drake_robctl.experiments.ch4_sliding_mode` at every period of ``periods`` and divides
the error that inverse dynamics leaves on the same uncertain robot by the median of
:math:`\lVert\tilde q\rVert` over the second half of the hold.

* The boundary-layer law has a limit as :math:`T_s \to 0`: inside the layer it is the linear
  law :math:`w = (\rho/\varepsilon) z`, whose zero-order-hold loop is stable once the added
  velocity gain :math:`\rho Q_{22}/\varepsilon` is below :math:`2/T_s`.  ``converged_period``
  is the longest period whose reduction is within ``tolerance`` of the reductions at every
  shorter period (a plateau of the relay regime at longer periods does not count).
* The pure switching law has none: sampled, the relay acts like the linear gain
  :math:`2/(T_s Q_{22})`, so its error keeps falling with :math:`T_s`
  (:func:`~drake_robctl.analysis.sliding_mode_sampling.predicted_error_reduction`, drawn beside
  the measurements).

Runs are the chapter 4 experiments' own (same move, robot, ρ, ε, duration, start), without
the reaching run, and one start each: the switching law's start 1e-12 rad off the trajectory
(seed 0), so its curve carries the spread over starts that its experiments measure
(``hold_error_start_spread``).
"""

from __future__ import annotations

import numpy as np

from ..analysis.sliding_mode_sampling import predicted_error_reduction
from .ch3_inverse_dynamics import inverse_dynamics_metrics, inverse_dynamics_study
from .ch4_sliding_mode import (
    DEFAULT_PERIOD,
    RUN_COST,
    sliding_mode_metrics,
    sliding_mode_study,
)
from .registry import MAX_SIMULATED_TIME, Parameter, get_experiment
from .skeleton import define_experiment

__all__ = [
    "CASES",
    "PERIODS",
    "metric_name",
    "period_convergence_metrics",
    "period_convergence_study",
]

#: Sample periods (s) of the convergence runs, longest first.
PERIODS = (1e-3, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5)
#: The chapter 4 cases run at every period: the pure switching law and the Lipschitz one.
CASES = ("z1", "z10-bl")
#: Parameters handed to every run (the rest are the chapter 4 experiment's defaults).
_SHARED = ("duration", "trajectory_time", "link2_mass_scale", "link2_inertia_scale")


def metric_name(case: str, period: float) -> str:
    """``error_reduction_<case>_<period in µs>us``, e.g. ``error_reduction_z10_bl_20us``."""
    return f"error_reduction_{case.replace('-', '_')}_{period * 1e6:.4g}us"


def period_convergence_study(params: dict) -> dict:
    """Run inverse dynamics once and each case of :data:`CASES` at every period.

    Returns
    -------
    dict
        ``id_error`` (rad, inverse dynamics' final error), ``periods``; per case, the
        :func:`~drake_robctl.experiments.ch4_sliding_mode.sliding_mode_metrics` of its runs
        (``runs[case]``, in the order of ``periods``), its Lyapunov solution ``Q[case]`` and
        its gain ``kp[case]``.
    """
    shared = {k: params[k] for k in _SHARED}
    id_params = get_experiment("ch3-inverse-dynamics-uncertain").resolve(shared)
    id_error = inverse_dynamics_metrics(inverse_dynamics_study(id_params))["final_error_norm"]
    periods = sorted((float(p) for p in np.atleast_1d(params["periods"])), reverse=True)
    runs, Q, kp = {}, {}, {}
    for case in CASES:
        exp = get_experiment(f"ch4-sliding-mode-{case}")
        runs[case] = []
        for period in periods:
            p = exp.resolve(shared | {"period": period, "reaching_velocity_error": 0.0,
                                      "starts": 1})
            res = sliding_mode_study(p)
            runs[case].append(sliding_mode_metrics(res, p))
        Q[case], kp[case] = res["Q"], p["kp"]
    return {"id_error": id_error, "periods": periods, "runs": runs, "Q": Q, "kp": kp}


def period_convergence_metrics(res: dict, params: dict) -> dict:
    """Error reduction per case and period, and the converged period of the layer law."""
    metrics = {"inverse_dynamics_error": res["id_error"], "default_period": DEFAULT_PERIOD}
    reductions = {}
    for case, runs in res["runs"].items():
        reductions[case] = [res["id_error"] / m["hold_error_median"] for m in runs]
        for period, value in zip(res["periods"], reductions[case]):
            metrics[metric_name(case, period)] = value
    layer = reductions["z10-bl"]
    converged = float("nan")
    for k in range(len(layer) - 1):   # periods longest first
        if all(abs(v / layer[k] - 1.0) <= params["tolerance"] for v in layer[k + 1:]):
            converged = res["periods"][k]
            break
    metrics["converged_period"] = converged
    return metrics


def _plot(res: dict, params: dict, ctx) -> None:
    import matplotlib.pyplot as plt

    periods = np.array(res["periods"])
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    fine = np.geomspace(periods.min(), periods.max(), 100)
    for case, marker in zip(CASES, ("o", "s")):
        runs = res["runs"][case]
        median = np.array([res["id_error"] / m["hold_error_median"] for m in runs])
        low = np.array([res["id_error"] / m["hold_error_q75"] for m in runs])
        high = np.array([res["id_error"] / m["hold_error_q25"] for m in runs])
        line, = ax.loglog(periods * 1e6, median, marker=marker, label=f"{case}: measured (median, "
                          "quartiles over the late hold; one start)")
        ax.fill_between(periods * 1e6, low, high, color=line.get_color(), alpha=0.2)
        m0 = runs[0]
        pred = [predicted_error_reduction(res["kp"][case], res["Q"][case], m0["rho"], T,
                                          m0["boundary_layer"]) for T in fine]
        ax.loglog(fine * 1e6, pred, ls="--", color=line.get_color(), lw=0.9,
                  label=f"{case}: steady-state prediction")
    ax.axvline(DEFAULT_PERIOD * 1e6, color="k", lw=0.8, ls=":", label="chosen Ts = 20 µs")
    ax.axhline(10.0, color="gray", lw=0.8, ls="-.", label="10× (the claim's bound)")
    ax.set_xlabel("controller sample period Ts (µs)")
    ax.set_ylabel("error of inverse dynamics / sliding mode")
    ax.set_title("sliding mode on the uncertain Puma: error reduction against the sample period")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    fig.tight_layout()
    ctx.save_figure(fig, "period_convergence", "Error reduction of sliding mode against the "
                    "controller sample period, pure switching (z1) and boundary layer (z10-bl), "
                    "with the steady-state predictions; the band is the quartile range over the "
                    "second half of the hold")


define_experiment(
    id="ch4-sliding-mode-sample-period",
    title="sliding mode: the error reduction against the controller sample period",
    source="001 ch. 4 (the continuous law, sampled)",
    description=("Z_1 without and Z_10 with boundary layer (ρ = 20, ε = 1e-4) at sample periods "
                 "of 1 ms to 10 µs on the uncertain Puma: the error of inverse dynamics divided "
                 "by the median error over the second half of the hold.  The boundary-layer "
                 "law converges (the chosen 20 µs is where it does); the pure switching law "
                 "keeps improving as Ts falls, like its relay prediction."),
    parameters=(
        Parameter("duration", 8.0, "s", "simulated time of every run (the move, then its end "
                  "point held)", low=1e-3, high=MAX_SIMULATED_TIME),
        Parameter("trajectory_time", 2.0, "s", "duration of the jtraj move", low=1e-3,
                  high=MAX_SIMULATED_TIME),
        Parameter("link2_mass_scale", 1.2, "", "link 2 mass of the simulated robot / nominal",
                  low=1e-3),
        Parameter("link2_inertia_scale", 1.3, "", "link 2 central inertia / nominal", low=1e-3),
        Parameter("periods", PERIODS, "s", "controller sample periods of the runs", low=1e-6,
                  high=1e-2),
        Parameter("tolerance", 0.05, "", "relative change that counts as converged", low=0.0,
                  high=1.0),
    ),
    study=period_convergence_study, measure=period_convergence_metrics, figures=_plot,
    schemes=("sliding_mode",),
    metric_units={"inverse_dynamics_error": "rad", "default_period": "s",
                  "converged_period": "s"},
    metrics=("inverse_dynamics_error", "default_period", "converged_period")
    + tuple(metric_name(c, p) for c in CASES for p in PERIODS),
    # a run's wall time goes as 1 / period: ~300 s, the longest experiment of the report
    cost=len(CASES) * sum(RUN_COST * DEFAULT_PERIOD / p for p in PERIODS))
