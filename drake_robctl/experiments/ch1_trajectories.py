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
one branch, continuity), and every sample is also solved by the numerical IK warm-started
from the previous sample, as Robotics Toolbox's ``ikine`` would be, to show where it
struggles and how the manipulability predicts it.

``ch1-ik-convergence`` makes the failure cases explicit: a radial line that leaves the
workspace (the arm stretches into the elbow singularity, then the pose is out of reach) and
a wrist motion through :math:`q_5 = 0`.
"""

from __future__ import annotations

import warnings

import numpy as np

from ..kinematics import puma560 as kin
from ..planners import CartesianTrajectory, SingularPathWarning, lspb, to_joint_trajectory
from .common import joint_figure, save_puma_animation
from .registry import (Claim, ClaimResult, Experiment, Parameter, get_experiment, register,
                       register_claim)

__all__ = ["workspace_path", "wrist_held_poses", "joint_path_study", "chapter1_trajectory"]

_Q_START = np.array([0.0, np.pi / 4, -np.pi, 0.0, np.pi / 4, 0.0])  # qn, with q3 inside limits


def workspace_path(kind: str, t: np.ndarray, params: dict) -> np.ndarray:
    """Flange positions (N, 3) along the line or circle, timed by a trapezoidal profile."""
    s, _, _ = lspb(0.0, 1.0, t)
    if kind == "line":
        p0, p1 = np.asarray(params["start"]), np.asarray(params["end"])
        return p0 + np.outer(s, p1 - p0)
    centre = np.asarray(params["centre"])
    radius = params["radius"]
    phi = 2.0 * np.pi * s
    return centre + radius * np.column_stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)])


def wrist_held_poses(positions: np.ndarray, q5: float, branch: str = "ru"):
    """Poses with the wrist at ``[0, q5, 0]`` and the arm on ``branch`` (2 letters) at each position.

    Returns
    -------
    T : (N, 4, 4) poses, q : (N, 6) the configurations, failures : list of sample indices
    where no solution of the branch exists (out of reach).
    """
    T, Q, failures = [], [], []
    q_prev = _Q_START.copy()
    for k, p in enumerate(positions):
        target = np.eye(4)
        target[:3, 3] = p
        sols = kin.ikine_analytic(target)
        sols = np.array([s for s in sols if kin.classify_configuration(s)[:2] == branch])
        if sols.size == 0:
            failures.append(k)
            continue
        q = kin.closest_solution(sols, q_prev)
        q = np.array([q[0], q[1], q[2], 0.0, q5, 0.0])
        T.append(kin.fkine(q))
        Q.append(q)
        q_prev = q
    return np.array(T), np.array(Q), failures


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


def joint_path_study(kind: str, params: dict) -> dict:
    """Everything chapter 1 measures for one path and wrist angle (arrays and metrics)."""
    t = np.linspace(0.0, params["duration"], params["samples"])
    positions = workspace_path(kind, t, params)
    T, Q, failures = wrist_held_poses(positions, params["q5"])
    if failures:
        k = failures[0]
        raise ValueError(f"the {kind} is out of reach from sample {k} (t = {t[k]:.3g} s, "
                         f"position {np.round(positions[k], 4).tolist()}); choose another path")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SingularPathWarning)
        traj = to_joint_trajectory(CartesianTrajectory(t, T), q_start=Q[0], velocity="spline")
    singular_warnings = sum(issubclass(w.category, SingularPathWarning) for w in caught)
    yosh = np.array([kin.manipulability(q) for q in traj.q])
    smin = np.array([kin.manipulability(q, "minsingular") for q in traj.q])
    icond = np.array([kin.manipulability(q, "invcondition") for q in traj.q])
    iters, success, reasons = _numeric_ik_along(T, traj.q[0])
    fk_error = max(np.abs(kin.fkine(q) - Tk).max() for q, Tk in zip(traj.q, T))
    metrics = {
        "min_manipulability": yosh.min(), "mean_manipulability": yosh.mean(),
        "max_manipulability": yosh.max(), "min_singular_value": smin.min(),
        "min_inverse_condition": icond.min(), "ik_failures": len(failures),
        "max_joint_speed": np.abs(traj.qd).max(), "fk_roundtrip_error": fk_error,
        "numeric_ik_failures": int((~success).sum()),
        "numeric_ik_mean_iterations": iters.mean(), "numeric_ik_max_iterations": iters.max(),
        "singular_path_warnings": singular_warnings,
    }
    return {"trajectory": traj, "t": t, "positions": positions, "T": T, "q": traj.q, "qd": traj.qd,
            "manipulability": yosh, "min_singular_value": smin, "inverse_condition": icond,
            "iterations": iters, "success": success, "reasons": reasons, "metrics": metrics}


def chapter1_trajectory(kind: str = "line", q5: float = np.pi / 4, **overrides):
    """The chapter 1 joint trajectory (a :class:`~drake_robctl.planners.JointTrajectory`).

    ``kind`` is ``"line"`` or ``"circle"``; ``overrides`` change the experiment's parameters
    (``duration``, ``samples``, ``start``, ``end``, ``centre``, ``radius``).  Chapters 2-4 track it.
    """
    if kind not in ("line", "circle"):
        raise ValueError(f"kind must be 'line' or 'circle', got {kind!r}")
    params = get_experiment(f"ch1-{kind}-q5-pi4").resolve(overrides) | {"q5": float(q5)}
    return joint_path_study(kind, params)["trajectory"]


def _plot_study(ctx, kind: str, res: dict) -> None:
    import matplotlib.pyplot as plt

    q5 = ctx.params["q5"]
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
    def run(params, ctx):
        res = joint_path_study(kind, params)
        ctx.save_signals("signals", t=res["t"], q=res["q"], qd=res["qd"], positions=res["positions"],
                         manipulability=res["manipulability"], iterations=res["iterations"])
        if ctx.plots:
            _plot_study(ctx, kind, res)
        save_puma_animation(ctx, res["t"], res["q"])
        return res["metrics"]

    common = (Parameter("duration", 10.0, "s", "time to travel the path", low=1e-3),
              Parameter("samples", 101, "", "number of path samples (the report's n_step)", low=3),
              Parameter("q5", q5, "rad", "wrist angle held along the path (q4 = q6 = 0)"))
    if kind == "line":
        geometry = (Parameter("start", (0.60, -0.30, 0.05), "m", "start point of the segment"),
                    Parameter("end", (0.40, 0.30, 0.30), "m", "end point of the segment"))
    else:
        geometry = (Parameter("centre", (0.55, 0.0, 0.10), "m", "centre (horizontal circle)"),
                    Parameter("radius", 0.15, "m", "radius", low=1e-4))
    tag = "pi4" if q5 else "0"
    name = "straight segment" if kind == "line" else "circle"
    return register(Experiment(
        id=f"ch1-{kind}-q5-{tag}",
        title=f"{name} in the workspace, wrist q5 = {'π/4' if q5 else '0'}",
        source="001 ch. 1",
        description=(f"Flange along a {name} (trapezoidal timing), wrist held at q4 = q6 = 0, "
                     f"q5 = {'π/4' if q5 else '0 (wrist singularity)'}; converted to joint space on "
                     "one IK branch; manipulability and numerical-IK convergence along the path."),
        parameters=common + geometry, run=run,
        metrics=("min_manipulability", "mean_manipulability", "max_manipulability",
                 "ik_failures", "max_joint_speed")))


for _kind in ("line", "circle"):
    for _q5 in (np.pi / 4, 0.0):
        _path_experiment(_kind, float(_q5))


def _convergence_run(params, ctx):
    """Numerical IK along a radial line leaving the workspace and through q5 = 0."""
    import matplotlib.pyplot as plt

    # 1) radial line from a comfortable pose outwards (wrist held at q5 = pi/4)
    n = params["samples"]
    direction = np.array([np.cos(params["azimuth"]), np.sin(params["azimuth"]), 0.0])
    start = np.array(params["radial_start"])
    dist = np.linspace(0.0, params["radial_length"], n)
    positions = start + np.outer(dist, direction)
    q = _Q_START.copy()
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
    ok = np.array(radial["success"])
    first_fail = int(np.argmin(ok)) if not ok.all() else None
    last_converged_manipulability = kin.manipulability(q)
    # 2) through the wrist singularity: q5 from +a to -a, poses from FK, warm-started numeric IK
    q5 = np.linspace(params["wrist_sweep"], -params["wrist_sweep"], n)
    qw = np.tile(np.array([0.2, 0.6, -2.4, 0.4, 0.0, -0.3]), (n, 1))
    qw[:, 4] = q5
    q = qw[0].copy()
    wrist = {"success": [], "iters": [], "manip": [], "reason": []}
    for qk in qw:
        res = kin.ikine_numeric(kin.fkine(qk), q)
        wrist["success"].append(res.success)
        wrist["iters"].append(res.iterations)
        wrist["reason"].append(res.reason)
        wrist["manip"].append(kin.manipulability(qk))
        if res.success:
            q = res.q
    w_ok = np.array(wrist["success"])
    w_manip = np.array(wrist["manip"])
    w_iters = np.array(wrist["iters"])
    near = np.abs(q5) < 0.05
    ctx.save_signals("signals", distance=dist, radial_success=ok, radial_iterations=radial["iters"],
                     radial_manipulability=radial["manip"], q5=q5, wrist_success=w_ok,
                     wrist_iterations=w_iters, wrist_manipulability=w_manip)
    if ctx.plots:
        fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=False)
        axes[0].plot(dist, radial["manip"], label="manipulability at the solution")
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
    return {
        "radial_first_failure_distance": dist[first_fail] if first_fail is not None else np.nan,
        "radial_manipulability_before_failure": (radial["manip"][first_fail - 1]
                                                 if first_fail else np.nan),
        "radial_manipulability_start": radial["manip"][0],
        "radial_failures": int((~ok).sum()),
        "radial_out_of_reach_reports": sum(r == "out of reach" for r in radial["reason"]),
        "wrist_failures": int((~w_ok).sum()),
        "wrist_failures_near_singularity": int((~w_ok[near]).sum()),
        "wrist_mean_iterations_near_singularity": w_iters[near].mean(),
        "wrist_mean_iterations_away": w_iters[~near].mean(),
        "wrist_min_manipulability": w_manip.min(),
        "last_converged_manipulability": last_converged_manipulability,
    }


register(Experiment(
    id="ch1-ik-convergence",
    title="where numerical IK does not converge, and what manipulability says",
    source="001 ch. 1",
    description=("Numerical IK (damped least squares) warm-started along (1) a radial line that "
                 "leaves the workspace, through the elbow singularity, and (2) a wrist motion "
                 "through q5 = 0; failures, reasons and iterations against the manipulability."),
    parameters=(Parameter("samples", 121, "", "samples on each path", low=3),
                Parameter("radial_start", (0.55, -0.15005, 0.0), "m", "start of the radial line"),
                Parameter("azimuth", 0.0, "rad", "direction of the radial line in the x-y plane"),
                Parameter("radial_length", 0.6, "m", "length of the radial line", low=1e-3),
                Parameter("wrist_sweep", 0.3, "rad", "q5 goes from +wrist_sweep to -wrist_sweep",
                          low=1e-6)),
    run=_convergence_run,
    metrics=("radial_first_failure_distance", "radial_manipulability_before_failure",
             "wrist_failures")))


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
