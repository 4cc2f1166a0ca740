r"""Document 002 §5: fixed-gain versus MRAC adaptive PD on the Stewart platform (Tables 1-2).

Both study cases run the Fig. 5 scheme
(:func:`~drake_robctl.schemes.stewart.spbm_joint_space_loop`): Cartesian trajectory
planner → SPBM inverse kinematics → leg PD → SAP ``MultibodyPlant`` with its six closed
chains ← payload, and the LDTs feeding the PD and the forward-kinematics observer.  The leg
forces are eq. (40),

.. math::

    \tau = K_p(t)\, q_e + K_d(t)\, \dot q_e, \qquad q_e = q_d - q,

with constant :math:`K_p = k_p I_6, K_d = k_d I_6` (``*-fixed``) or the adaptation law of
eqs. (76)-(77) started from them (``*-adaptive``),

.. math::

    K_p(t) = K_p(0) + \alpha_1\!\int_0^t (P_2 q_e + P_3 \dot q_e)\, q_e^T dt, \qquad
    K_d(t) = K_d(0) + \alpha_2\!\int_0^t (P_2 q_e + P_3 \dot q_e)\, \dot q_e^T dt,

:math:`P_2, P_3` from the reference model :math:`\omega = 10` rad/s, :math:`\zeta = 0.7`,
:math:`Q = 2 I_{12}` (computed, eq. 80).

* **Study case 1, vertical motion** (``spbm-vertical-*``, Table 1, Figs. 6-13): z from
  19.7 in up to 14.5 in at 0.4 in/s and back (:class:`VerticalPath`);
  a 15 lb block on a string leaves the table when the platform passes
  z = 17 in going up and is set down there going down
  (:class:`~drake_robctl.plants.stewart.StringPayload`).
* **Study case 2, circle** (``spbm-circle-*``, Table 2, Figs. 14-19): R = 3 in at
  ω = 0.350 rad/s (:class:`~drake_robctl.planners.stewart_paths.CirclePath`); the block's
  supports are removed 10 s after the start (:class:`TimedPayload`).

The errors are those of the tables: max and mean of :math:`|e|`, e = desired − actual, with
the actual pose the forward-kinematics estimate from the LDT lengths (what the paper
recorded) and the leg errors from the LDTs, in inches
(:mod:`~drake_robctl.analysis.stewart_tables`); the ``_loaded`` variants cover
only the samples where the string carries load.  ``spbm-tables`` runs the four cases
(reusing finished runs of them with the same parameters in the same output folder) and
draws Tables 1 and 2 with the paper's numbers beside the measured ones.

Reading of the paper and choices (see also the library modules):

* The paper prints no masses and no blend time of the circle; the library's documented
  defaults are used (:math:`t_1` = 11.1 s so that the circle is a quarter done at the
  payload step).
* Fixed gains: eq. (78) prints :math:`K_p = 2.68646\,I_6`, :math:`K_d = 80.5\,I_6` without
  units.  In every consistent reading (one force and one length unit, seconds)
  :math:`K_d/K_p` = 30 s, so the leg loop is overdamped with a 30 s time constant; only
  N/mm (kN/m) gives a stiffness near the paper's loaded sag (static −0.59 in at z = 14.5 in
  against the paper's −0.475 in), and then :math:`K_d` = 80 500 N·s/m is past the sampled
  stability limit of our 1 ms step (:math:`K_d T/\hat m` = 2.07 > 2); see
  :func:`~drake_robctl.analysis.stewart_gains.eq78_readings`.  Run at 0.5 ms
  (``kp=2686.46 kd=80500 time_step=5e-4``) on the vertical path it is consistent with
  Table 1's fixed column only if the platform was already resting in its sag
  (``start=equilibrium``: z max 0.424, avg 0.374, steady −0.401 in, leg 1 max 0.372, avg
  0.329 in against 0.499, 0.386, −0.475, 0.359, 0.207); switched on at the start pose the
  30 s creep leaves z at −0.23 in by the end of the dwell (no steady state).  The runs keep
  :data:`~drake_robctl.schemes.stewart.FIXED_GAINS` from the tuning procedure the paper
  describes (:func:`~drake_robctl.experiments.spbm_tuning.tune_fixed_gains`).
* Adaptation rates: not printed.  :func:`~drake_robctl.schemes.stewart.default_adaptation_rates`
  times one common scale, :data:`ADAPTATION_RATE_SCALE`, the one
  parameter calibrated to one stated number (the adaptive steady state −0.056 in).
* Start: the paper's runs start "at a vertical position z0" and the adaptive maximum
  (0.188 in) is below the fixed average (0.386 in), so the record cannot begin in the fixed
  gains' sag; the cases start at rest at the start pose with the controller switched on
  (``start="desired"``: eq. (40) has no gravity term, so the platform first sags under its
  weight, −0.25 in with the fixed gains).  ``start="equilibrium"`` (the old default, at
  rest in that sag) shows the sensitivity: the adaptive maximum is then the 0.215 in sag at
  t = 0.
* The payload pulls straight down at the platform centroid: the paper says only that the
  block is tied to the platform by a long string.
* Table 2's fixed-gain leg 6 maximum reads 0.6020 in the scanned table and 0.6620 in the
  text; :data:`PAPER_TABLE2` keeps the text's value (both are far above the adaptive 0.1952).

The module follows the experiment skeleton (parameters, study through
:mod:`drake_robctl.schemes`, measure, record, figures in
:mod:`~drake_robctl.experiments.spbm_figures`, claims); ``spbm-tables`` is a skeleton
experiment whose study reads the four cases' finished runs beside its own (``reads_runs``).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..analysis.stewart_tables import case_metrics
from ..atomic_io import atomic_write_text
from ..kinematics.stewart import INCH
from ..planners.stewart_paths import CirclePath, VerticalPath
from ..plants.stewart import POUND
from ..schemes import Logs, Scheme
from ..schemes.stewart import (FIXED_GAINS, PayloadStep, default_adaptation_rates,
                               simulate_spbm, spbm_joint_space_loop, spbm_signals)
from .registry import (MAX_SIMULATED_TIME, Claim, ClaimResult, Parameter,
                       claim_metric, get_experiment, register_claim)
from .runner import is_up_to_date, load_result
from .skeleton import define_experiment
from .spbm_figures import (animate_case, circle_figures, common_figures, paper_table_figure,
                           vertical_figures)

__all__ = ["ADAPTATION_RATE_SCALE", "PaperTable", "PAPER_TABLE1", "PAPER_TABLE2", "PAPER_STEADY_ERROR_Z_IN",
           "POUND", "VERTICAL_METRICS", "CIRCLE_METRICS", "SPBM_EXPERIMENTS", "TABLE_CASES",
           "SPBMCase", "vertical_path", "circle_path", "study_case", "measure_case"]


# ---------------------------------------------------------------------------- paper data
@dataclass(frozen=True)
class PaperTable:
    """A table of document 002 with its printed values.

    Attributes
    ----------
    name : str
        ``"Table 1"`` or ``"Table 2"``.
    source : str
        Where the numbers are printed.
    caption : str
        The table's caption.
    rows : dict
        Metric name (a key of :func:`~drake_robctl.analysis.stewart_tables.spbm_metrics`) ->
        ``(fixed, adaptive)`` [in].
    labels : dict
        Metric name -> row label as in the paper.
    notes : str
        Reading notes (scan ambiguities).
    """

    name: str
    source: str
    caption: str
    rows: dict
    labels: dict
    notes: str = ""


PAPER_TABLE1 = PaperTable(
    name="Table 1",
    source="document 002 §5, study case 1, Table 1 (and the text before it)",
    caption="Errors for tracking the vertical motion",
    rows={"max_error_z_in": (0.4990, 0.1880), "avg_error_z_in": (0.3859, 0.0950),
          "max_error_leg1_in": (0.3593, 0.1796), "avg_error_leg1_in": (0.2073, 0.0361)},
    labels={"max_error_z_in": "z max [in]", "avg_error_z_in": "z avg [in]",
            "max_error_leg1_in": "l1 max [in]", "avg_error_leg1_in": "l1 avg [in]"})
"""Table 1 of document 002 (inches): (fixed, adaptive) per error."""

PAPER_TABLE2 = PaperTable(
    name="Table 2",
    source="document 002 §5, study case 2, Table 2 (and the text before it)",
    caption="Errors for tracking the circular motion",
    rows={"max_error_z_in": (0.2710, 0.1500), "avg_error_z_in": (0.1261, 0.0744),
          "max_error_y_in": (0.3490, 0.2530), "avg_error_y_in": (0.1391, 0.1060),
          "max_error_x_in": (0.4370, 0.2930), "avg_error_x_in": (0.1724, 0.0941),
          "max_error_leg6_in": (0.6620, 0.1952), "avg_error_leg6_in": (0.1733, 0.0790)},
    labels={"max_error_z_in": "z max [in]", "avg_error_z_in": "z avg [in]",
            "max_error_y_in": "y max [in]", "avg_error_y_in": "y avg [in]",
            "max_error_x_in": "x max [in]", "avg_error_x_in": "x avg [in]",
            "max_error_leg6_in": "l6 max [in]", "avg_error_leg6_in": "l6 avg [in]"},
    notes="l6 fixed max: 0.6620 in the text, 0.6020 in the scanned table; the text's value "
          "is kept")
"""Table 2 of document 002 (inches): (fixed, adaptive) per error."""

PAPER_STEADY_ERROR_Z_IN = {"fixed": -0.475, "adaptive": -0.056}
"""Steady-state z error under full payload (document 002 §5, Figs. 8-9, text) [in]."""

ADAPTATION_RATE_SCALE = 0.026
r"""The one calibrated parameter: α1, α2 = 0.026 ×
:func:`~drake_robctl.schemes.stewart.default_adaptation_rates`, the common scale that gives the paper's adaptive steady state
(−0.056 in, :data:`PAPER_STEADY_ERROR_Z_IN`) on ``spbm-vertical-adaptive`` (start=desired):
scales 0.01 and 0.03 gave −0.0763 and −0.0535 in (a power law, error ∝ scale^−0.32, as
:math:`\dot K_p \propto q_e^2` with :math:`q_e \propto 1/K_p` predicts, −1/3), whose
interpolation 0.026 gave −0.0560 in.  Every other Table 1-2 entry is a check
(``spbm-tables``, ratios measured / paper)."""

#: Contractual metrics of the experiments (issue 6).
VERTICAL_METRICS = ("max_error_z_in", "avg_error_z_in", "max_error_leg1_in",
                    "avg_error_leg1_in")
CIRCLE_METRICS = ("max_error_x_in", "max_error_y_in", "max_error_z_in", "max_error_leg6_in",
                  "avg_error_x_in", "avg_error_y_in", "avg_error_z_in", "avg_error_leg6_in")

#: experiment id -> (path kind, controller, paper table)
SPBM_EXPERIMENTS = {
    "spbm-vertical-fixed": ("vertical", "fixed", PAPER_TABLE1),
    "spbm-vertical-adaptive": ("vertical", "adaptive", PAPER_TABLE1),
    "spbm-circle-fixed": ("circle", "fixed", PAPER_TABLE2),
    "spbm-circle-adaptive": ("circle", "adaptive", PAPER_TABLE2),
}
TABLE_CASES = tuple(SPBM_EXPERIMENTS)
"""The four study-case experiments ``spbm-tables`` runs."""

_V = VerticalPath()
_C = CirclePath()


# ---------------------------------------------------------------------------- parameters
def vertical_path(params: dict) -> VerticalPath:
    """The study case 1 path from experiment parameters (inches and seconds)."""
    return VerticalPath(z0=params["z0_in"] * INCH, zf=params["zf_in"] * INCH,
                        speed=params["speed_in_s"] * INCH, dwell=params["dwell"],
                        end_hold=params["end_hold"])


def circle_path(params: dict) -> CirclePath:
    """The study case 2 path from experiment parameters (inches, rad/s, seconds)."""
    return CirclePath(radius=params["radius_in"] * INCH, angular_speed=params["angular_speed"],
                      accel_time=params["accel_time"], z=params["z_in"] * INCH,
                      end_hold=params["end_hold"])


def _case_parameters(kind: str, controller: str) -> tuple[Parameter, ...]:
    full = round((_V if kind == "vertical" else _C).duration, 9)
    ps = [
        Parameter("duration", full, "s", f"simulated time (default: the whole path, {full:.2f} s)",
                  low=1e-3, high=MAX_SIMULATED_TIME),
        Parameter("payload_mass_lb", 15.0, "lb", "payload block mass (0: no payload)", low=0.0,
                  high=100.0),
        Parameter("kp", float(FIXED_GAINS[0]), "N/m",
                  "proportional gain Kp = kp·I" + (" (Kp(0) of the adaptation)"
                                                    if controller == "adaptive" else ""),
                  low=1e-6),
        Parameter("kd", float(FIXED_GAINS[1]), "N·s/m",
                  "derivative gain Kd = kd·I" + (" (Kd(0))" if controller == "adaptive" else ""),
                  low=1e-6),
    ]
    if controller == "adaptive":
        ps.append(Parameter("adaptation_rate_scale", ADAPTATION_RATE_SCALE, "",
                            "α1, α2 = scale × the library's default rates (a sustained 1 mm "
                            "error adds Kp(0) per second); default calibrated to the paper's "
                            "adaptive steady state −0.056 in", low=1e-6, high=1e6))
    if kind == "vertical":
        ps += [
            Parameter("lift_height_in", 17.0, "in", "z where the string lifts the block", low=1.0),
            Parameter("string_stiffness", 2.0e4, "N/m", "string stiffness", low=1.0),
            Parameter("z0_in", round(_V.z0 / INCH, 9), "in", "start (and end) height z0 in {B}",
                      low=1.0),
            Parameter("zf_in", round(_V.zf / INCH, 9), "in", "turn-around height zf in {B}",
                      low=1.0),
            Parameter("speed_in_s", round(_V.speed / INCH, 9), "in/s", "cruise speed v", low=1e-3),
            Parameter("dwell", _V.dwell, "s", "rest at zf before the way back",
                      low=0.0, high=MAX_SIMULATED_TIME),
            Parameter("end_hold", _V.end_hold, "s", "rest at the end",
                      low=0.0, high=MAX_SIMULATED_TIME),
        ]
    else:
        ps += [
            Parameter("load_time", 10.0, "s", "time the block's supports are removed",
                      low=0.0, high=MAX_SIMULATED_TIME),
            Parameter("radius_in", round(_C.radius / INCH, 9), "in", "circle radius R", low=0.01),
            Parameter("angular_speed", _C.angular_speed, "rad/s", "cruise angular speed ω",
                      low=1e-3),
            Parameter("accel_time", round(_C.accel_time, 9), "s",
                      "acceleration time t1 (not printed; default: a quarter circle at 10 s)",
                      low=1e-3, high=MAX_SIMULATED_TIME),
            Parameter("z_in", round(_C.z / INCH, 9), "in", "height of the circle in {B}", low=1.0),
            Parameter("end_hold", _C.end_hold, "s", "rest at the end",
                      low=0.0, high=MAX_SIMULATED_TIME),
        ]
    ps += [
        Parameter("start", "desired", "",
                  "initial state: at rest at the path's start pose when the controller is "
                  "switched on (the paper's 'first starting at z0'; the platform then sags "
                  "under its weight), or already at rest in the sagged equilibrium of the "
                  "initial PD gains (the old default)", choices=("desired", "equilibrium")),
        Parameter("time_step", 1e-3, "s", "SAP plant step (also the FK and adaptation period)",
                  low=1e-4, high=5e-3),
        Parameter("log_period", 0.01, "s", "logger period", low=1e-3, high=0.1),
    ]
    return tuple(ps)



# ---------------------------------------------------------------------------- study
@dataclass(frozen=True)
class SPBMCase:
    """One simulated study case.

    Attributes
    ----------
    kind : {"vertical", "circle"}
    controller : {"fixed", "adaptive"}
    path : VerticalPath or CirclePath
    scheme : Scheme
        The Fig. 5 scheme that ran.
    logs : Logs
        Its scopes and the constraint gap.
    signals : dict
        :func:`~drake_robctl.schemes.stewart.spbm_signals` of the logs.
    alphas : tuple of float or None
        (α1, α2) of the adaptive controller.
    """

    kind: str
    controller: str
    path: object
    scheme: Scheme
    logs: Logs
    signals: dict
    alphas: tuple | None


def study_case(kind: str, controller: str, params: dict) -> SPBMCase:
    """Build the Fig. 5 scheme of one study case from experiment parameters and run it.

    Parameters
    ----------
    kind : {"vertical", "circle"}
    controller : {"fixed", "adaptive"}
    params : dict
        Resolved parameters of the matching ``spbm-*`` experiment.
    """
    if kind not in ("vertical", "circle"):
        raise ValueError(f"kind must be 'vertical' or 'circle', got {kind!r}")
    path = vertical_path(params) if kind == "vertical" else circle_path(params)
    mass = params["payload_mass_lb"] * POUND
    payload = None
    if mass > 0.0:
        payload = (PayloadStep(mass=mass, lift_height=params["lift_height_in"] * INCH,
                               string_stiffness=params["string_stiffness"])
                   if kind == "vertical" else PayloadStep(mass=mass,
                                                          load_time=params["load_time"]))
    alphas = None
    if controller == "adaptive":
        a1, a2 = default_adaptation_rates(params["kp"], params["kd"])
        s = params["adaptation_rate_scale"]
        alphas = (s * a1, s * a2)
    scheme = spbm_joint_space_loop(
        controller, path, kp=params["kp"], kd=params["kd"],
        alpha1=None if alphas is None else alphas[0],
        alpha2=None if alphas is None else alphas[1], payload=payload, start=params["start"],
        time_step=params["time_step"], log_period=params["log_period"])
    logs = simulate_spbm(scheme, params["duration"])
    return SPBMCase(kind, controller, path, scheme, logs, spbm_signals(logs), alphas)


# ---------------------------------------------------------------------------- measure
def measure_case(result: SPBMCase, params: dict) -> dict:
    """Every metric of a study case (:func:`case_metrics`) and, if adaptive,
    the rates ``alpha1``, ``alpha2``."""
    metrics = case_metrics(result.signals, result.path, result.kind, result.scheme.info["kp0"])
    if result.alphas is not None:
        metrics["alpha1"], metrics["alpha2"] = result.alphas
    return metrics


# ---------------------------------------------------------------------------- record, figures
def _record(result: SPBMCase, params: dict, ctx) -> None:
    res = result.signals
    sig = dict(t=res["t"], desired_pose=res["desired_pose"], pose=res["pose"],
               estimated_pose=res["estimated_pose"],
               desired_leg_lengths=res["desired_leg_lengths"],
               leg_lengths=res["leg_lengths"], leg_rates=res["leg_rates"],
               leg_forces=res["leg_forces"], tension=res["tension"],
               fk_iterations=res["fk_iterations"], gap_t=res["gap_t"], gap=res["gap"])
    if "kp_gains" in res:
        sig.update(kp_diag=np.diagonal(res["kp_gains"], axis1=1, axis2=2),
                   kd_diag=np.diagonal(res["kd_gains"], axis1=1, axis2=2),
                   kp_final=res["kp_gains"][-1], kd_final=res["kd_gains"][-1])
    ctx.save_signals("signals", **sig)
    animate_case(ctx, res, result.path, params, result.kind,
                 result.scheme.info["platform"].X_WB)


def _label(controller: str, params: dict) -> str:
    s = "fixed-gain PD" if controller == "fixed" else "adaptive PD (MRAC)"
    if controller == "adaptive" and params["adaptation_rate_scale"] != ADAPTATION_RATE_SCALE:
        s += f", α × {params['adaptation_rate_scale']:g}"
    if params["payload_mass_lb"] != 15.0:
        s += f", payload {params['payload_mass_lb']:g} lb"
    return s


def _figures(result: SPBMCase, params: dict, ctx) -> None:
    res, kind, controller = result.signals, result.kind, result.controller
    table = SPBM_EXPERIMENTS[f"spbm-{kind}-{controller}"][2]
    label = _label(controller, params)
    if kind == "vertical":
        vertical_figures(ctx, res, controller, label, PAPER_STEADY_ERROR_Z_IN[controller])
    else:
        circle_figures(ctx, res, result.path, label)
    common_figures(ctx, res, label)
    fig = paper_table_figure(table, {controller: measure_case(result, params)},
                             title=f"{table.name} ({kind}): paper vs this {controller} run")
    ctx.save_figure(fig, "table", f"{table.name}: the paper's values beside this run's")


# ---------------------------------------------------------------------------- experiments
_TITLES = {
    "spbm-vertical-fixed": "SPBM vertical motion with a payload step, fixed-gain PD",
    "spbm-vertical-adaptive": "SPBM vertical motion with a payload step, MRAC adaptive PD",
    "spbm-circle-fixed": "SPBM circular motion with a payload step, fixed-gain PD",
    "spbm-circle-adaptive": "SPBM circular motion with a payload step, MRAC adaptive PD",
}


def _case(kind: str, controller: str):
    return lambda params: study_case(kind, controller, params)


#: Units of the case and table metrics (errors in inches, as the paper's tables).
_INCH_METRICS = {f"{stat}_error_{k}{load}_in": "in" for stat in ("max", "avg")
                 for k in ("x", "y", "z", "leg1", "leg6") for load in ("", "_loaded")}
_INCH_METRICS |= {f"{kind}_{c}_{m}": "in" for kind in ("vertical", "circle")
                  for c in ("fixed", "adaptive") for m in list(_INCH_METRICS)}
_INCH_METRICS |= {"max_constraint_gap_m": "m", "final_kp_diag_mean": "N/m",
                  "final_kd_diag_mean": "N·s/m"}

#: Rough wall seconds of a study case, 31-36 s simulated on the closed-chain SAP plant
#: (measured: 24-26 s for spbm-vertical-fixed and spbm-circle-fixed on an idle 2-core machine).
_CASE_COST = 25.0

for _id, (_kind, _ctrl, _table) in SPBM_EXPERIMENTS.items():
    _figs = "Figs. 6-13" if _kind == "vertical" else "Figs. 14-19"
    define_experiment(
        id=_id, title=_TITLES[_id], source=f"002 §5, {_table.name}, {_figs}",
        description=(
            ("Study case 1: z from 19.7 in up to 14.5 in at 0.4 in/s and back; a 15 lb block on a "
             "string is lifted off the table at z = 17 in and set down there. "
             if _kind == "vertical" else
             "Study case 2: a 3 in circle at 0.35 rad/s; the 15 lb block's supports are removed "
             "at 10 s. ")
            + ("Leg PD of eq. (40) with constant gains (FIXED_GAINS, tuned on the unloaded "
               "vertical path). " if _ctrl == "fixed" else
               "Leg PD of eq. (40) with the gains adapted by eqs. (76)-(77) from the fixed "
               "gains (reference model ω = 10 rad/s, ζ = 0.7, Q = 2 I12; rates scaled by "
               "ADAPTATION_RATE_SCALE, calibrated to the paper's steady state −0.056 in). ")
            + "Fig. 5 scheme on the SAP plant with its six closed chains, switched on with the "
              "platform at rest at the start pose; errors in inches of the FK estimate from the "
              "LDTs (max/avg of |e|, all samples and payload-on only)."),
        parameters=_case_parameters(_kind, _ctrl), study=_case(_kind, _ctrl),
        measure=measure_case, record=_record, figures=_figures,
        metrics=VERTICAL_METRICS if _kind == "vertical" else CIRCLE_METRICS,
        schemes=(f"spbm_fig5_{_ctrl}",), metric_units=_INCH_METRICS, cost=_CASE_COST)


# ---------------------------------------------------------------------------- spbm-tables
def _case_overrides(exp_id: str, params: dict) -> dict:
    names = {p.name for p in get_experiment(exp_id).parameters}
    over = {k: params[k] for k in ("payload_mass_lb", "kp", "kd", "adaptation_rate_scale",
                                   "start") if k in names}
    if params["duration"] > 0.0:
        over["duration"] = params["duration"]
    return over



def _tables_study(params: dict, ctx) -> dict:
    """The four cases' metrics, from finished runs beside this run when allowed, else run."""
    # the runner stages each run inside its ``out`` folder: the cases' runs are beside it
    out = Path(ctx.out_dir).parent
    measured, reused = {}, {}
    for exp_id in TABLE_CASES:
        kind, controller, _ = SPBM_EXPERIMENTS[exp_id]
        case = get_experiment(exp_id).resolve(_case_overrides(exp_id, params))
        if params["reuse_runs"] and is_up_to_date(exp_id, case, out):
            measured[exp_id] = load_result(exp_id, out).metrics
            reused[exp_id] = True
        else:
            measured[exp_id] = measure_case(study_case(kind, controller, case), case)
            reused[exp_id] = False
    return {"measured": measured, "reused": reused}


def _ratio(measured, paper: float):
    """measured / paper, or None when not measured."""
    return None if measured is None or not math.isfinite(measured) else measured / paper


def _table_rows(result: dict):
    """``(table, kind, metric, row)`` for every row of Tables 1-2: paper beside measured."""
    measured = result["measured"]
    for table, kind in ((PAPER_TABLE1, "vertical"), (PAPER_TABLE2, "circle")):
        mf, ma = measured[f"spbm-{kind}-fixed"], measured[f"spbm-{kind}-adaptive"]
        for k, (pf, pa) in table.rows.items():
            kl = k.replace("_in", "_loaded_in")
            yield table, kind, k, {
                "paper_fixed": pf, "paper_adaptive": pa,
                "measured_fixed": mf.get(k), "measured_adaptive": ma.get(k),
                "measured_fixed_loaded": mf.get(kl), "measured_adaptive_loaded": ma.get(kl),
                "ratio_fixed": _ratio(mf.get(k), pf), "ratio_adaptive": _ratio(ma.get(k), pa)}


def _tables_measure(result: dict, params: dict) -> dict:
    metrics = {}
    for _, kind, k, row in _table_rows(result):
        kl = k.replace("_in", "_loaded_in")
        for c in ("fixed", "adaptive"):
            metrics[f"{kind}_{c}_{k}"] = row[f"measured_{c}"]
            metrics[f"{kind}_{c}_{kl}"] = row[f"measured_{c}_loaded"]
            metrics[f"{kind}_{c}_{k[:-3]}_ratio"] = row[f"ratio_{c}"]
    metrics["reused_runs"] = float(sum(result["reused"].values()))
    return metrics


def _tables_record(result: dict, params: dict, ctx) -> None:
    """``tables.json`` and ``tables.csv``."""
    doc = {"units": "in", "paper_note": {"Table 2": PAPER_TABLE2.notes}, "tables": {},
           "reused_runs": result["reused"]}
    rows_csv = []
    for table, _, k, row in _table_rows(result):
        doc["tables"].setdefault(table.name, {})[table.labels[k]] = row
        rows_csv.append({"table": table.name, "error": table.labels[k], **row})
    ctx.save_json("tables", doc)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows_csv[0]))
    w.writeheader()
    for r in rows_csv:
        w.writerow({k: ("" if v is None else v) for k, v in r.items()})
    atomic_write_text(ctx.path("tables.csv"), buf.getvalue())
    ctx.files.append("tables.csv")


def _tables_figures(result: dict, params: dict, ctx) -> None:
    measured = result["measured"]
    for table, kind in ((PAPER_TABLE1, "vertical"), (PAPER_TABLE2, "circle")):
        mf, ma = measured[f"spbm-{kind}-fixed"], measured[f"spbm-{kind}-adaptive"]
        ctx.save_figure(paper_table_figure(table, {"fixed": mf, "adaptive": ma}, ratios=True),
                        "table1" if table is PAPER_TABLE1 else "table2",
                        f"{table.name} ({table.caption.lower()}): the paper's numbers beside "
                        "the measured ones (inches) and their ratios measured / paper")


_TABLE_METRICS = tuple(f"{kind}_{c}_{k}" for table, kind in ((PAPER_TABLE1, "vertical"),
                                                             (PAPER_TABLE2, "circle"))
                       for k in table.rows for c in ("fixed", "adaptive"))

define_experiment(
    id="spbm-tables", title="SPBM Tables 1-2: paper vs measured, fixed and adaptive PD",
    source="002 §5, Tables 1-2",
    description=("Runs the four study cases (spbm-vertical-fixed/-adaptive, "
                 "spbm-circle-fixed/-adaptive) with their defaults and the parameters below — "
                 "reusing a finished run of a case with exactly these parameters in the same "
                 "output folder — and draws Tables 1 and 2 with the paper's fixed and adaptive "
                 "errors beside the measured ones (all samples and payload-on only); also "
                 "tables.json and tables.csv."),
    parameters=(
        Parameter("duration", 0.0, "s", "simulated time of every case (0: each case's whole "
                  "path, 36.2 s vertical and 31.1 s circle)", low=0.0, high=MAX_SIMULATED_TIME),
        Parameter("payload_mass_lb", 15.0, "lb", "payload block mass (0: no payload)", low=0.0,
                  high=100.0),
        Parameter("kp", float(FIXED_GAINS[0]), "N/m", "fixed gain / Kp(0): Kp = kp·I", low=1e-6),
        Parameter("kd", float(FIXED_GAINS[1]), "N·s/m", "fixed gain / Kd(0): Kd = kd·I",
                  low=1e-6),
        Parameter("adaptation_rate_scale", ADAPTATION_RATE_SCALE, "",
                  "α1, α2 = scale × the default rates (default: calibrated)",
                  low=1e-6, high=1e6),
        Parameter("start", "desired", "", "initial state of every case (see the cases' "
                  "'start')", choices=("desired", "equilibrium")),
        Parameter("reuse_runs", True, "", "reuse finished case runs with the same parameters "
                  "found in the output folder"),
    ),
    study=_tables_study, measure=_tables_measure, record=_tables_record,
    figures=_tables_figures, reads_runs=TABLE_CASES, metrics=_TABLE_METRICS,
    schemes=("spbm_fig5_fixed", "spbm_fig5_adaptive"), metric_units=_INCH_METRICS,
    cost=len(TABLE_CASES) * _CASE_COST)  # when it finds no finished case to reuse


# ---------------------------------------------------------------------------- claims
#: Table 1's ratio of the adaptive to the fixed maximum ``|z error|``, 0.1880 / 0.4990 = 0.377.
PAPER_VERTICAL_MAX_RATIO = PAPER_TABLE1.rows["max_error_z_in"][1] / PAPER_TABLE1.rows["max_error_z_in"][0]
#: The band the vertical claim accepts for that ratio: at most ½ (adaptive at most half the
#: fixed maximum, as the claim says "beats"), at least half the paper's ratio (an adaptive
#: maximum far below the paper's would be adaptation the paper's record does not show).
VERTICAL_RATIO_BAND = (0.5 * PAPER_VERTICAL_MAX_RATIO, 0.5)


def _judge_vertical(m) -> ClaimResult:
    f, a = m["spbm-vertical-fixed"], m["spbm-vertical-adaptive"]
    zf, za = claim_metric(f, "max_error_z_in"), claim_metric(a, "max_error_z_in")
    lf, la = claim_metric(f, "max_error_z_loaded_in"), claim_metric(a, "max_error_z_loaded_in")
    gf, ga = claim_metric(f, "avg_error_z_loaded_in"), claim_metric(a, "avg_error_z_loaded_in")
    ta = claim_metric(a, "time_of_max_error_z_s")
    lo, hi = VERTICAL_RATIO_BAND
    r = za / zf if math.isfinite(zf) and zf > 0.0 else float("nan")
    holds = bool(math.isfinite(r) and lo <= r <= hi)
    why = "" if holds else (" — does not hold: " + (
        "a run is missing" if not math.isfinite(r) else
        f"the ratio is above {hi:g}, the adaptive maximum is not half the fixed one" if r > hi
        else f"the ratio is below {lo:.2f}: the adaptive controller beats the fixed one by far "
             f"more than Table 1 does"))
    return ClaimResult(
        f"max |z error| {za:.3f} in (adaptive, at t = {ta:.2f} s) vs {zf:.3f} in (fixed), ratio "
        f"{r:.2f} (paper {PAPER_VERTICAL_MAX_RATIO:.2f}; accepted {lo:.2f}-{hi:.2f}); with the "
        f"payload on: max {la:.3f} vs {lf:.3f} in, mean {ga:.3f} vs {gf:.3f} in" + why, holds)


register_claim(Claim(
    id="spbm-vertical-adaptive-beats-fixed", source="002 Tables 1-2",
    text="vertical motion with the 15 lb step: the adaptive PD's maximum |z error| is a fraction "
         "of the fixed PD's. Document: Table 1, 0.1880 vs 0.4990 in (ratio 0.38), over the "
         "recorded run. Measured: max |z error| of the FK estimate over the whole run. Our "
         "reading where the document is silent: the controller is switched on with the platform "
         "at rest at the start pose z0 ('first starting at z0'; parameter start=desired — with "
         "start=equilibrium the adaptive maximum is the 0.215 in initial sag of the fixed gains "
         "and the claim fails), and the adaptation rates are the library's rule times one "
         "common scale calibrated to the document's adaptive steady state (−0.056 in; at the "
         "uncalibrated scale 1 the adaptive maximum is 0.033 in, ratio 0.08, and the claim "
         "fails the other way). Judged two-sided on the ratio adaptive/fixed: ≤ 0.5 and ≥ half "
         "the paper's ratio (0.19)",
    paper_value="max |z error| 0.1880 in (adaptive) vs 0.4990 in (fixed), Table 1",
    experiments=("spbm-vertical-fixed", "spbm-vertical-adaptive"), evaluate=_judge_vertical))


def _judge_circle(m) -> ClaimResult:
    f, a = m["spbm-circle-fixed"], m["spbm-circle-adaptive"]
    xf, xa = claim_metric(f, "max_error_x_in"), claim_metric(a, "max_error_x_in")
    lf, la = claim_metric(f, "max_error_x_loaded_in"), claim_metric(a, "max_error_x_loaded_in")
    rf, ra = claim_metric(f, "max_radial_error_loaded_in"), claim_metric(a, "max_radial_error_loaded_in")
    return ClaimResult(
        f"max |x error| {xa:.3f} in (adaptive) vs {xf:.3f} in (fixed); payload on: "
        f"{la:.3f} vs {lf:.3f} in; largest radial deviation from the circle with the payload "
        f"on {ra:.3f} vs {rf:.3f} in",
        bool(math.isfinite(xf) and math.isfinite(xa) and xa < xf))


register_claim(Claim(
    id="spbm-circle-adaptive-stays-on-circle", source="002 Tables 1-2",
    text="circle: adaptive stays on the circle where the fixed one drifts (x 0.293 vs 0.437 in) "
         "(judged: adaptive max |x error| < fixed)",
    paper_value="max |x error| 0.2930 in (adaptive) vs 0.4370 in (fixed), Table 2",
    experiments=("spbm-circle-fixed", "spbm-circle-adaptive"), evaluate=_judge_circle))


#: Table 2's bound on the fixed controller's radial deviation from the circle: the deviation
#: cannot exceed the largest xy error, √(0.437² + 0.349²) = 0.559 in.
TABLE2_FIXED_RADIAL_BOUND = math.hypot(PAPER_TABLE2.rows["max_error_x_in"][0],
                                       PAPER_TABLE2.rows["max_error_y_in"][0])
#: The range of the fixed radial deviation the off-track claim accepts: half the bound to the
#: bound [in] (our choice: the table gives the bound, not where on the circle x and y peak).
OFF_TRACK_RANGE = (0.5 * TABLE2_FIXED_RADIAL_BOUND, TABLE2_FIXED_RADIAL_BOUND)


def _judge_off_track(m) -> ClaimResult:
    f, a = m["spbm-circle-fixed"], m["spbm-circle-adaptive"]
    rf, ra = claim_metric(f, "max_radial_error_loaded_in"), claim_metric(a, "max_radial_error_loaded_in")
    lo, hi = OFF_TRACK_RANGE
    in_range = math.isfinite(rf) and lo <= rf <= hi
    twice = math.isfinite(rf) and math.isfinite(ra) and rf >= 2.0 * ra
    holds = bool(in_range and twice)
    why = []
    if not (math.isfinite(rf) and math.isfinite(ra)):
        why.append("a run is missing")
    else:
        if not in_range:
            why.append(f"the fixed deviation is {'above' if rf > hi else 'below'} Table 2's "
                       f"range {lo:.2f}-{hi:.2f} in")
        if not twice:
            why.append(f"it is only {rf / ra:.2f}× the adaptive one (< 2×)")
    return ClaimResult(
        f"largest radial deviation from the R = 3 in circle with the payload on: {rf:.3f} in "
        f"(fixed) vs {ra:.3f} in (adaptive), ratio {rf / ra if ra > 0 else float('nan'):.2f}; "
        f"Table 2's range for the fixed one {lo:.2f}-{hi:.2f} in"
        + ("" if holds else " — does not hold: " + "; ".join(why)), holds)


register_claim(Claim(
    id="spbm-circle-fixed-off-track", source="002 §5 (Fig. 14), Table 2",
    text="circle with the 15 lb step at 10 s: the fixed-gain controller deviates from the circle "
         "much more than the adaptive one. Document: the text says the fixed controller "
         "'finally gets totally off-track after it completes half of the circle' while the "
         "adaptive one keeps a 'relatively small deviation' (Fig. 14); but Table 2's own fixed "
         "maxima (x 0.437, y 0.349 in) bound its radial deviation by √(0.437² + 0.349²) = "
         "0.56 in on the 3 in circle (19 % of R): the text and the table disagree, and the claim "
         "is judged on the table. Measured: the largest |r − R| of the FK estimate with the "
         "payload on. Our reading where the document is silent: the block hangs from the "
         "platform centroid and pulls straight down (the paper says only that it is 'tied to "
         "the payload platform by a string', a long one; hanging straight below, its swing "
         "along the circle would add a lateral force m ω² R ≈ 0.06 N, 0.1 % of its weight); "
         "the range accepted for the fixed deviation is half the bound to the bound; the "
         "verdict does not depend on the start (start=equilibrium: 0.355 vs 0.122 in, 2.9×). "
         "Judged: fixed deviation in 0.28-0.56 in and ≥ 2× the adaptive one",
    paper_value="text: 'totally off-track' (fixed) vs 'relatively small deviation' (adaptive); "
                "Table 2: fixed x, y maxima 0.437, 0.349 in (radial ≤ 0.56 in)",
    experiments=("spbm-circle-fixed", "spbm-circle-adaptive"), evaluate=_judge_off_track))


def _judge_steady(m) -> ClaimResult:
    sf = claim_metric(m["spbm-vertical-fixed"], "steady_error_z_loaded_in")
    sa = claim_metric(m["spbm-vertical-adaptive"], "steady_error_z_loaded_in")
    if not (math.isfinite(sf) and math.isfinite(sa)):
        return ClaimResult("no loaded dwell at zf in these runs (too short): not judged", False)
    return ClaimResult(
        f"mean z error over the second half of the dwell at zf with the payload on: "
        f"{sf:+.3f} in (fixed) vs {sa:+.3f} in (adaptive)", bool(abs(sa) <= 0.25 * abs(sf)))


register_claim(Claim(
    id="spbm-vertical-steady-state", source="002 §5 (Figs. 8-9)",
    text="under full payload the fixed gains leave a steady-state z error; the adaptive gains "
         "reduce it to a small fraction (judged: |adaptive| ≤ ¼ |fixed|). The adaptive value is "
         "the one number the adaptation-rate scale is calibrated to (ADAPTATION_RATE_SCALE), so "
         "only the fixed side is an independent check",
    paper_value=f"{PAPER_STEADY_ERROR_Z_IN['fixed']:+.3f} in (fixed) vs "
                f"{PAPER_STEADY_ERROR_Z_IN['adaptive']:+.3f} in (adaptive)",
    experiments=("spbm-vertical-fixed", "spbm-vertical-adaptive"), evaluate=_judge_steady))


def _pair_judge(kind: str, key: str):
    def judge(m) -> ClaimResult:
        f, a = claim_metric(m[f"spbm-{kind}-fixed"], key), claim_metric(m[f"spbm-{kind}-adaptive"], key)
        kl = key.replace("_in", "_loaded_in")
        lf, la = claim_metric(m[f"spbm-{kind}-fixed"], kl), claim_metric(m[f"spbm-{kind}-adaptive"], kl)
        return ClaimResult(f"{a:.4f} in (adaptive) vs {f:.4f} in (fixed); payload on: "
                           f"{la:.4f} vs {lf:.4f} in",
                           bool(math.isfinite(f) and math.isfinite(a) and a < f))
    return judge


for _table, _kind in ((PAPER_TABLE1, "vertical"), (PAPER_TABLE2, "circle")):
    for _key, (_pf, _pa) in _table.rows.items():
        _lab = _table.labels[_key]
        register_claim(Claim(
            id=f"spbm-{_table.name.lower().replace(' ', '')}-{_key[:-3].replace('_', '-')}",
            source=f"002 {_table.name}",
            text=f"{_table.name} ({_kind}), {_lab}: the adaptive error is below the fixed one",
            paper_value=f"{_pa:.4f} in (adaptive) vs {_pf:.4f} in (fixed)",
            experiments=(f"spbm-{_kind}-fixed", f"spbm-{_kind}-adaptive"),
            evaluate=_pair_judge(_kind, _key)))
