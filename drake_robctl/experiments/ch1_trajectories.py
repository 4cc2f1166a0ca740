r"""Chapter 1 of the Puma report: joint-space trajectories from a line and a circle.

The report (document 001, ch. 1) moves the Puma 560's flange along a straight segment and a
circle in the workspace with the wrist held at :math:`q_4 = q_6 = 0` and :math:`q_5 = \pi/4`
(well-conditioned) or :math:`q_5 = 0` (wrist singularity), converts the path to joint space
and plots the joint evolution and the manipulability.  Its remark that "the joint evolution
is equal for both configurations" fixes the reading used here: the flange origin is the
wrist centre (:math:`d_6 = 0`), so the path fixes :math:`q_1, q_2, q_3` (one arm/elbow
branch), and the tool orientation at each sample is the one of the configuration
:math:`[q_1, q_2, q_3, 0, q_5, 0]`.  The resulting pose path is then converted back to
joint space by :func:`~drake_robctl.planners.to_joint_trajectory` (all analytic solutions,
one branch, continuity): the planner
:func:`~drake_robctl.planners.puma_report_paths.chapter1_path`.  Every sample is also solved
by the numerical IK warm-started from the previous sample, as Robotics Toolbox's ``ikine``
would be, to show where it struggles and how the manipulability predicts it
(:func:`joint_path_study`, :func:`joint_path_metrics`).

``ch1-ik-convergence`` makes the failure cases explicit: a radial line that leaves the
workspace (the arm stretches into the elbow singularity, then the pose is out of reach) and
a wrist motion through :math:`q_5 = 0` (:func:`ik_convergence_study`,
:func:`ik_convergence_metrics`).
"""

from __future__ import annotations

import numpy as np

from ..kinematics import puma560 as kin
from ..planners.puma_report_paths import (
    CHAPTER1_CIRCLE,
    CHAPTER1_DURATION,
    CHAPTER1_LINE,
    CHAPTER1_SAMPLES,
    Q_START,
    chapter1_path,
)
from .common import joint_figure, save_puma_animation
from .registry import (
    MAX_SAMPLES,
    MAX_SIMULATED_TIME,
    Claim,
    ClaimResult,
    Parameter,
    register_claim,
)
from .skeleton import define_experiment

__all__ = ["joint_path_study", "joint_path_metrics", "ik_convergence_study",
           "ik_convergence_metrics"]


def _numeric_ik_along(T: np.ndarray, q0: np.ndarray):
    iters, success, reasons, q = [], [], [], q0.copy()
    for Tk in T:
        res = kin.ikine_numeric(Tk, q)
        iters.append(res.iterations)
        success.append(res.success)
        reasons.append(res.reason)
        if res.success:
            q = res.q
    return np.array(iters), np.array(success), reasons


def _geometry(kind: str, params: dict) -> dict:
    keys = ("start", "end") if kind == "line" else ("centre", "radius")
    return {k: params[k] for k in keys}


def joint_path_study(kind: str, params: dict) -> dict:
    """One chapter 1 path and wrist angle: the joint path, manipulability, numerical IK.

    Parameters
    ----------
    kind : {"line", "circle"}
    params : dict
        Resolved parameters of a ``ch1-{kind}-*`` experiment.

    Returns
    -------
    dict
        ``trajectory``, ``t``, ``positions``, ``T`` (poses), ``q``, ``qd``,
        ``manipulability`` (Yoshikawa), ``min_singular_value``, ``inverse_condition``,
        ``iterations`` / ``success`` / ``reasons`` of the warm-started numerical IK, and
        ``singular_path_warnings``.

    Raises
    ------
    ValueError
        If the path is out of reach (the message names the first sample).
    """
    path = chapter1_path(kind, params["q5"], duration=params["duration"],
                         samples=params["samples"], **_geometry(kind, params))
    traj = path.trajectory
    yosh = np.array([kin.manipulability(q) for q in traj.q])
    smin = np.array([kin.manipulability(q, "minsingular") for q in traj.q])
    icond = np.array([kin.manipulability(q, "invcondition") for q in traj.q])
    iters, success, reasons = _numeric_ik_along(path.poses, traj.q[0])
    return {"trajectory": traj, "t": path.t, "positions": path.positions, "T": path.poses,
            "q": traj.q, "qd": traj.qd, "manipulability": yosh, "min_singular_value": smin,
            "inverse_condition": icond, "iterations": iters, "success": success,
            "reasons": reasons, "singular_path_warnings": path.singular_path_warnings}


def joint_path_metrics(res: dict, params: dict | None = None) -> dict:
    """The metrics of a :func:`joint_path_study` (manipulability, IK, joint speed)."""
    yosh, traj = res["manipulability"], res["trajectory"]
    fk_error = max(np.abs(kin.fkine(q) - Tk).max() for q, Tk in zip(traj.q, res["T"]))
    return {
        "min_manipulability": yosh.min(), "mean_manipulability": yosh.mean(),
        "max_manipulability": yosh.max(), "min_singular_value": res["min_singular_value"].min(),
        "min_inverse_condition": res["inverse_condition"].min(),
        "ik_failures": 0,                       # chapter1_path raises on any out-of-reach sample
        "max_joint_speed": np.abs(traj.qd).max(), "fk_roundtrip_error": fk_error,
        "numeric_ik_failures": int((~res["success"]).sum()),
        "numeric_ik_mean_iterations": res["iterations"].mean(),
        "numeric_ik_max_iterations": res["iterations"].max(),
        "singular_path_warnings": res["singular_path_warnings"],
    }


def _plot_study(ctx, kind: str, res: dict, q5: float) -> None:
    import matplotlib.pyplot as plt

    ctx.save_figure(joint_figure(res["t"], [res["q"]], title=f"joint evolution, {kind}, q5 = {q5:.3g}"),
                    "joints", "Joint evolution (report Figs. 1.1/1.3/1.5/1.7)")
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(res["t"], res["manipulability"], label="Yoshikawa √det(JJᵀ)")
    ax.plot(res["t"], res["inverse_condition"], "--", label="σmin/σmax")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("manipulability")
    ax.set_title(f"manipulability, {kind}, q5 = {q5:.3g}")
    ax.grid(alpha=0.3)
    ax.legend()
    ctx.save_figure(fig, "manipulability", "Manipulability along the path (report Figs. 1.2/1.4/1.6/1.8)")
    fig = plt.figure(figsize=(5, 4.5))
    ax = fig.add_subplot(projection="3d")
    p = res["positions"]
    ax.plot(p[:, 0], p[:, 1], p[:, 2])
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title(f"flange path ({kind})")
    ctx.save_figure(fig, "path", "Workspace path of the flange")
    fig, ax = plt.subplots(figsize=(7, 3.2))
    ax.plot(res["t"], res["iterations"], ".-")
    bad = ~res["success"]
    ax.plot(res["t"][bad], res["iterations"][bad], "rx", label="not converged")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("numerical IK iterations")
    ax.grid(alpha=0.3)
    if bad.any():
        ax.legend()
    ctx.save_figure(fig, "numeric_ik", "Numerical IK iterations per sample (warm start)")


def _path_experiment(kind: str, q5: float):
    def figures(res, params, ctx):
        _plot_study(ctx, kind, res, params["q5"])

    def record(res, params, ctx):
        ctx.save_signals("signals", t=res["t"], q=res["q"], qd=res["qd"], positions=res["positions"],
                         manipulability=res["manipulability"], iterations=res["iterations"])
        save_puma_animation(ctx, res["t"], res["q"])

    common = (Parameter("duration", CHAPTER1_DURATION, "s", "time to travel the path",
                        low=1e-3, high=MAX_SIMULATED_TIME),
              Parameter("samples", CHAPTER1_SAMPLES, "", "number of path samples (the report's "
                        "n_step)", low=3, high=MAX_SAMPLES),
              Parameter("q5", q5, "rad", "wrist angle held along the path (q4 = q6 = 0)"))
    if kind == "line":
        geometry = (Parameter("start", CHAPTER1_LINE["start"], "m", "start point of the segment"),
                    Parameter("end", CHAPTER1_LINE["end"], "m", "end point of the segment"))
    else:
        geometry = (Parameter("centre", CHAPTER1_CIRCLE["centre"], "m", "centre (horizontal circle)"),
                    Parameter("radius", CHAPTER1_CIRCLE["radius"], "m", "radius", low=1e-4))
    tag = "pi4" if q5 else "0"
    name = "straight segment" if kind == "line" else "circle"
    return define_experiment(
        id=f"ch1-{kind}-q5-{tag}",
        title=f"{name} in the workspace, wrist q5 = {'π/4' if q5 else '0'}",
        source="001 ch. 1",
        description=(f"Flange along a {name} (trapezoidal timing), wrist held at q4 = q6 = 0, "
                     f"q5 = {'π/4' if q5 else '0 (wrist singularity)'}; converted to joint space on "
                     "one IK branch; manipulability and numerical-IK convergence along the path."),
        parameters=common + geometry,
        study=lambda params: joint_path_study(kind, params), measure=joint_path_metrics,
        figures=figures, record=record,
        metrics=("min_manipulability", "mean_manipulability", "max_manipulability",
                 "ik_failures", "max_joint_speed"),
        metric_units={"max_joint_speed": "rad/s", "fk_roundtrip_error": "m"})


for _kind in ("line", "circle"):
    for _q5 in (np.pi / 4, 0.0):
        _path_experiment(_kind, float(_q5))


def ik_convergence_study(params: dict) -> dict:
    """Numerical IK along a radial line leaving the workspace and through q5 = 0.

    Parameters
    ----------
    params : dict
        Resolved parameters of ``ch1-ik-convergence``.

    Returns
    -------
    dict
        Radial line: ``distance``, ``radial_success``, ``radial_reasons``,
        ``radial_iterations``, ``radial_manipulability`` and
        ``last_converged_manipulability``; wrist crossing: ``q5``, ``wrist_success``,
        ``wrist_iterations``, ``wrist_manipulability``.
    """
    # 1) radial line from a comfortable pose outwards (wrist held at q5 = pi/4)
    n = params["samples"]
    direction = np.array([np.cos(params["azimuth"]), np.sin(params["azimuth"]), 0.0])
    start = np.array(params["radial_start"])
    dist = np.linspace(0.0, params["radial_length"], n)
    positions = start + np.outer(dist, direction)
    q = np.array(Q_START)
    radial = {"manip": [], "success": [], "reason": [], "iters": []}
    for p in positions:
        target = np.eye(4)
        target[:3, :3] = kin.fkine(q)[:3, :3]  # keep the last orientation: position is what changes
        target[:3, 3] = p
        res = kin.ikine_numeric(target, q)
        radial["success"].append(res.success)
        radial["reason"].append(res.reason)
        radial["iters"].append(res.iterations)
        radial["manip"].append(res.manipulability)
        if res.success:
            q = res.q
    last_converged_manipulability = kin.manipulability(q)
    # 2) through the wrist singularity: q5 from +a to -a, poses from FK, warm-started numeric IK
    q5 = np.linspace(params["wrist_sweep"], -params["wrist_sweep"], n)
    qw = np.tile(np.array([0.2, 0.6, -2.4, 0.4, 0.0, -0.3]), (n, 1))
    qw[:, 4] = q5
    q = qw[0].copy()
    wrist = {"success": [], "iters": [], "manip": []}
    for qk in qw:
        res = kin.ikine_numeric(kin.fkine(qk), q)
        wrist["success"].append(res.success)
        wrist["iters"].append(res.iterations)
        wrist["manip"].append(kin.manipulability(qk))
        if res.success:
            q = res.q
    return {"distance": dist, "radial_success": np.array(radial["success"]),
            "radial_reasons": radial["reason"], "radial_iterations": radial["iters"],
            "radial_manipulability": radial["manip"],
            "last_converged_manipulability": last_converged_manipulability,
            "q5": q5, "wrist_success": np.array(wrist["success"]),
            "wrist_iterations": np.array(wrist["iters"]),
            "wrist_manipulability": np.array(wrist["manip"])}


def ik_convergence_metrics(res: dict, params: dict | None = None) -> dict:
    """The metrics of an :func:`ik_convergence_study`: where and why numerical IK fails."""
    ok, w_ok = res["radial_success"], res["wrist_success"]
    manip, w_iters = res["radial_manipulability"], res["wrist_iterations"]
    first_fail = int(np.argmin(ok)) if not ok.all() else None
    near = np.abs(res["q5"]) < 0.05
    return {
        "radial_first_failure_distance": (res["distance"][first_fail] if first_fail is not None
                                          else np.nan),
        "radial_manipulability_before_failure": manip[first_fail - 1] if first_fail else np.nan,
        "radial_manipulability_start": manip[0],
        "radial_failures": int((~ok).sum()),
        "radial_out_of_reach_reports": sum(r == "out of reach" for r in res["radial_reasons"]),
        "wrist_failures": int((~w_ok).sum()),
        "wrist_failures_near_singularity": int((~w_ok[near]).sum()),
        "wrist_mean_iterations_near_singularity": w_iters[near].mean(),
        "wrist_mean_iterations_away": w_iters[~near].mean(),
        "wrist_min_manipulability": res["wrist_manipulability"].min(),
        "last_converged_manipulability": res["last_converged_manipulability"],
    }


def _convergence_figures(res: dict, params: dict, ctx) -> None:
    import matplotlib.pyplot as plt

    dist, ok, q5 = res["distance"], res["radial_success"], res["q5"]
    w_ok, w_iters, w_manip = res["wrist_success"], res["wrist_iterations"], res["wrist_manipulability"]
    fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=False)
    axes[0].plot(dist, res["radial_manipulability"], label="manipulability at the solution")
    axes[0].plot(dist[~ok], np.zeros((~ok).sum()), "rx", label="numerical IK failed")
    axes[0].set_xlabel("distance travelled outwards (m)")
    axes[0].set_ylabel("Yoshikawa")
    axes[0].legend(fontsize=8)
    axes[0].grid(alpha=0.3)
    axes[1].plot(q5, w_iters, ".-", label="iterations")
    axes[1].set_xlabel("q5 (rad)")
    axes[1].set_ylabel("iterations")
    ax2 = axes[1].twinx()
    ax2.semilogy(q5, np.maximum(w_manip, 1e-16), "g--", label="manipulability")
    ax2.set_ylabel("manipulability", color="g")
    axes[1].plot(q5[~w_ok], w_iters[~w_ok], "rx", label="not converged")
    axes[1].legend(fontsize=8, loc="upper left")
    axes[1].grid(alpha=0.3)
    fig.tight_layout()
    ctx.save_figure(fig, "ik_convergence", "Numerical IK leaving the workspace (top) and "
                    "crossing the wrist singularity (bottom)")


def _convergence_record(res: dict, params: dict, ctx) -> None:
    ctx.save_signals("signals", distance=res["distance"], radial_success=res["radial_success"],
                     radial_iterations=res["radial_iterations"],
                     radial_manipulability=res["radial_manipulability"], q5=res["q5"],
                     wrist_success=res["wrist_success"], wrist_iterations=res["wrist_iterations"],
                     wrist_manipulability=res["wrist_manipulability"])


define_experiment(
    id="ch1-ik-convergence",
    title="where numerical IK does not converge, and what manipulability says",
    source="001 ch. 1",
    description=("Numerical IK (damped least squares) warm-started along (1) a radial line that "
                 "leaves the workspace, through the elbow singularity, and (2) a wrist motion "
                 "through q5 = 0; failures, reasons and iterations against the manipulability."),
    parameters=(Parameter("samples", 121, "", "samples on each path", low=3, high=MAX_SAMPLES),
                Parameter("radial_start", (0.55, -0.15005, 0.0), "m", "start of the radial line"),
                Parameter("azimuth", 0.0, "rad", "direction of the radial line in the x-y plane"),
                Parameter("radial_length", 0.6, "m", "length of the radial line", low=1e-3),
                Parameter("wrist_sweep", 0.3, "rad", "q5 goes from +wrist_sweep to -wrist_sweep",
                          low=1e-6)),
    study=ik_convergence_study, measure=ik_convergence_metrics, figures=_convergence_figures,
    record=_convergence_record,
    metrics=("radial_first_failure_distance", "radial_manipulability_before_failure",
             "wrist_failures"),
    metric_units={"radial_first_failure_distance": "m"})


def _manip_claim(kind: str):
    a, b = f"ch1-{kind}-q5-0", f"ch1-{kind}-q5-pi4"

    def evaluate(m):
        sing_max = m[a]["max_manipulability"]
        good_min = m[b]["min_manipulability"]
        return ClaimResult(f"q5 = 0: max {sing_max:.2e}; q5 = π/4: min {good_min:.3g} "
                           f"(mean {m[b]['mean_manipulability']:.3g})",
                           sing_max < 1e-6 and good_min > 1e3 * max(sing_max, 1e-12))
    name = "line" if kind == "line" else "circle"
    return register_claim(Claim(
        id=f"ch1-manipulability-{kind}", source="001 ch. 1",
        text=f"{name}: at q5 = 0 the manipulability stays near zero along the whole path; at q5 = π/4 "
             "it stays well away from zero",
        paper_value="q5 = 0: ~1e-9 everywhere; q5 = π/4: 'quite good'", experiments=(a, b),
        evaluate=evaluate))


_manip_claim("line")
_manip_claim("circle")

register_claim(Claim(
    id="ch1-joint-evolution-equal", source="001 ch. 1",
    text="the joint evolution (arm joints) is the same for both wrist configurations",
    paper_value="'the joint evolution is equal for both configurations'",
    experiments=("ch1-line-q5-0", "ch1-line-q5-pi4"),
    evaluate=lambda m: ClaimResult(
        "same flange path, arm joints from the wrist-centre IK; max joint speed "
        f"{m['ch1-line-q5-0']['max_joint_speed']:.3g} vs {m['ch1-line-q5-pi4']['max_joint_speed']:.3g} rad/s",
        abs(m["ch1-line-q5-0"]["max_joint_speed"] - m["ch1-line-q5-pi4"]["max_joint_speed"]) < 1e-6)))

register_claim(Claim(
    id="ch1-ik-convergence", source="001 ch. 1",
    text="numerical IK fails where manipulability predicts it: at the edge of the workspace "
         "(out of reach) and at the wrist singularity",
    paper_value="(discussion only)", experiments=("ch1-ik-convergence",),
    evaluate=lambda m: ClaimResult(
        f"radial line: first failure after {m['ch1-ik-convergence']['radial_first_failure_distance']:.3g} m, "
        f"manipulability just before {m['ch1-ik-convergence']['radial_manipulability_before_failure']:.2e} "
        f"(start {m['ch1-ik-convergence']['radial_manipulability_start']:.3g}); wrist crossing: "
        f"{m['ch1-ik-convergence']['wrist_failures']:.0f} failures, "
        f"{m['ch1-ik-convergence']['wrist_mean_iterations_near_singularity']:.1f} iterations near q5 = 0 vs "
        f"{m['ch1-ik-convergence']['wrist_mean_iterations_away']:.1f} away",
        m["ch1-ik-convergence"]["radial_out_of_reach_reports"] > 0
        and m["ch1-ik-convergence"]["radial_manipulability_before_failure"]
        < 0.25 * m["ch1-ik-convergence"]["radial_manipulability_start"])))
