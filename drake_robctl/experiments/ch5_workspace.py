r"""Chapter 5 of the Puma report: control in the workspace, with position and orientation.

Three schemes track the same tool-pose trajectory, a ``ctraj`` between two poses that differ
in position **and** orientation, followed by a hold of the final pose
(:func:`~drake_robctl.schemes.workspace.chapter5_pose_trajectory`):

``ch5-workspace-pd-gravity``
    :func:`~drake_robctl.schemes.workspace.workspace_pd_gravity_loop`
    (report Fig. 5.1), :math:`u = J^\mathsf{T}(K_p e - K_d J\dot q) + \hat g(q)`.
``ch5-workspace-inverse-dynamics``
    :func:`~drake_robctl.schemes.workspace.workspace_inverse_dynamics_loop`,
    :math:`u = \hat M J^{-1}(\ddot x_d + K_d\dot e + K_p e - \dot J\dot q) + \hat n`.
``ch5-joint-via-ik``
    the report's own scheme (ch. 5.1),
    :func:`~drake_robctl.schemes.joint_via_ik.joint_via_ik_loop`: analytic IK at a
    lower rate, linear interpolation (one IK period of delay), joint-space PD + gravity (or
    inverse dynamics).

All three control laws are sampled at the same ``control_period`` (zero-order hold), the
robot is the continuous nominal Puma 560 and the model (belief) is the same nominal plant.
The tool frame is ``tool_length`` metres along :math:`z_6` from the flange.

Errors (report Figs. 5.2-5.3) are those of the tool frame with respect to the desired pose,
from the simulated state: :math:`e_P = p_d - p` (m) and the axis-angle orientation error
:math:`e_O` of :math:`R_d R^\mathsf{T}` (rad, :func:`~drake_robctl.rotations.orientation_error`).

Computation per control step
----------------------------
``controller_time_per_step_us`` is measured the same way for the three schemes, after the
simulation, from the logged signals (:mod:`drake_robctl.analysis.step_timing`): for every
logged sample :math:`k` the controller's own context is given the logged inputs with
``FixValue`` (estimated state, desired pose / velocity / acceleration, or joint reference /
IK samples) and the time set to :math:`t_k`, and the wall time of **one evaluation of the
sampled law**, ``EvalUniquePeriodicDiscreteUpdate`` (everything the controller computes in
one control step: the model's kinematics and dynamics and the law), is recorded.  Setting
the inputs is not timed.  The metric is the median over the samples (robust against other
processes on the machine).  For ``ch5-joint-via-ik`` it is

.. math::

    t_{step} = t_{joint\ controller} + t_{interpolation} + t_{IK}\,\frac{T_c}{T_{ik}},

the IK's update amortised over the :math:`T_{ik}/T_c` control steps it serves (the
interpolation is an output evaluation).  The trajectory source is common to the three
schemes and not counted.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import partial

import numpy as np
from pydrake.math import RigidTransform

from ..analysis.step_timing import interleaved_step_times, step_evaluator
from ..controllers import PDGravityController
from ..kinematics import puma560 as kin
from ..plants.puma560 import make_puma560_plant
from ..rotations import orientation_error
from ..schemes import Logs, Scheme, simulate_scheme
from ..schemes import joint_via_ik as ik_scheme
from ..schemes import workspace as ws
from ..simulation import SimulationSettings
from .common import joint_figure, save_puma_animation
from .registry import (
    MAX_RATE,
    MAX_SIMULATED_TIME,
    Claim,
    ClaimResult,
    Parameter,
    register_claim,
)
from .skeleton import define_experiment

__all__ = ["KINDS", "WorkspaceRun", "study", "measure", "pose_errors", "time_per_step"]

#: The three schemes, in the order of the experiments.
KINDS: tuple[str, ...] = ("workspace_pd_gravity", "workspace_inverse_dynamics", "joint_via_ik")

#: Signals that only some schemes log, saved when present.
_EXTRA_SIGNALS = ("min_singular_value", "singularity_damping", "joint_reference", "ik_samples")


@dataclass
class WorkspaceRun:
    """What a chapter-5 study computed.

    Attributes
    ----------
    kind : str
        One of :data:`KINDS`.
    scheme : Scheme
        The simulated block scheme.
    logs : Logs
        Its scopes; ``logs.context`` is the final state.
    wall_time : float
        Wall time of the simulation (s).
    signals : dict
        ``t``, ``x``, ``q``, ``qd``, ``u`` (N, ...), ``T_desired`` (N, 4, 4),
        ``position_error``, ``orientation_error`` (N, 3) and the scheme's own scopes.
    """

    kind: str
    scheme: Scheme
    logs: Logs
    wall_time: float
    signals: dict = field(default_factory=dict)

    @property
    def trajectory(self):
        """The desired tool-pose trajectory."""
        return self.scheme.info["trajectory"]


def pose_errors(q: np.ndarray, T_desired: np.ndarray, tool: np.ndarray):
    """Tool position errors (N, 3) and axis-angle orientation errors (N, 3) along ``q``."""
    T = kin.fkine_many(q, tool)
    e_p = T_desired[:, :3, 3] - T[:, :3, 3]
    e_o = np.array([orientation_error(Td[:3, :3], Tk[:3, :3]) for Td, Tk in zip(T_desired, T)])
    return e_p, e_o


# ------------------------------------------------------------------ study
def _scheme(kind: str, params: dict) -> Scheme:
    trajectory = ws.chapter5_pose_trajectory(
        params["q_initial"], params["tool_length"], params["displacement"], params["rotation"],
        params["move_fraction"] * params["duration"])
    common = dict(tool=ws.tool_transform(params["tool_length"]), period=params["control_period"],
                  q_initial=params["q_initial"], log_period=1.0 / params["log_rate"])
    if kind == "workspace_pd_gravity":
        return ws.workspace_pd_gravity_loop(
            trajectory, ws.pose_gains(params["kp_position"], params["kp_orientation"]),
            ws.pose_gains(params["kd_position"], params["kd_orientation"]),
            orientation=params["orientation_error"], **common)
    w, z = params["omega"], params["zeta"]
    if kind == "workspace_inverse_dynamics":
        return ws.workspace_inverse_dynamics_loop(
            trajectory, w * w, 2.0 * z * w, orientation=params["orientation_error"], **common)
    law = params["joint_controller"]
    kp, kd = (params["joint_kp"], params["joint_kd"]) if law == "pd_gravity" else (w * w, 2.0 * z * w)
    return ik_scheme.joint_via_ik_loop(trajectory, joint_law=law, kp=kp, kd=kd,
                                               ik_period=1.0 / params["ik_rate"], **common)


def study(kind: str, params: dict) -> WorkspaceRun:
    """Build the scheme ``kind`` from the experiment's parameters, simulate it, read the errors."""
    scheme = _scheme(kind, params)
    wall = time.perf_counter()
    logs = simulate_scheme(scheme, params["duration"],
                           settings=SimulationSettings(max_step=min(1e-2, params["control_period"])))
    wall = time.perf_counter() - wall
    t, x = logs.time("state"), logs["state"]
    signals = {"t": t, "x": x, "q": x[:, :6], "qd": x[:, 6:], "u": logs["actuation"]}
    signals.update({name: logs[name] for name in _EXTRA_SIGNALS if name in logs})
    T_des, _, _ = scheme.info["trajectory"].sample(t)
    e_p, e_o = pose_errors(signals["q"], T_des, ws.tool_transform(params["tool_length"]))
    signals.update(T_desired=T_des, position_error=e_p, orientation_error=e_o)
    return WorkspaceRun(kind, scheme, logs, wall, signals)


# ------------------------------------------------------------------ metrics
def time_per_step(run: WorkspaceRun, params: dict, *, max_samples: int = 1000) -> dict:
    """Wall time (µs) of one control step of the run's scheme, from the logged signals.

    See the module docstring.  Every sample is also evaluated, interleaved, by a reference
    law, a joint-space :class:`~drake_robctl.controllers.PDGravityController` sampled at the
    same period on the same model and state; ``controller_time_relative`` is the scheme's
    time over the reference's, which does not depend on how loaded the machine is.

    Returns
    -------
    dict
        ``controller_time_per_step_us``, ``reference_joint_pd_time_us``,
        ``controller_time_relative`` and, for ``joint_via_ik``, its three parts
        (``joint_controller_time_us``, ``interpolation_time_us``, ``ik_time_per_update_us``)
        and ``ik_rate_hz``.
    """
    s = run.signals
    t, x = s["t"], s["x"]
    samples = np.unique(np.linspace(0, len(t) - 1, min(max_samples, len(t))).astype(int))
    traj = run.trajectory
    poses = [traj.pose(tk) for tk in t]
    reference = PDGravityController(make_puma560_plant(), 100.0, 10.0, period=params["control_period"])
    evaluators = [_step(reference, _inputs(reference, t, estimated_state=x, desired_state=x))]
    blocks = run.scheme.blocks
    if run.kind != "joint_via_ik":
        inputs = {"estimated_state": x, "desired_pose": poses}
        if run.kind == "workspace_inverse_dynamics":
            rates = [traj.evaluate(tk) for tk in t]
            inputs.update(desired_spatial_velocity=[r[2] for r in rates],
                          desired_spatial_acceleration=[r[3] for r in rates])
        controller = blocks["controller"]
        evaluators.append(_step(controller, _inputs(controller, t, **inputs)))
        t_ref, t_law = (np.median(v) for v in interleaved_step_times(evaluators, samples))
        parts = {"controller_time_per_step_us": float(t_law)}
    else:
        joint, ik, interp = blocks["joint_controller"], blocks["inverse_kinematics"], blocks["interpolation"]
        joint_inputs = {"estimated_state": x, "desired_state": s["joint_reference"]}
        if joint.HasInputPort("desired_acceleration"):
            joint_inputs["desired_acceleration"] = np.zeros((len(t), 6))
        ik_context, fix_pose = _inputs(ik, t, desired_pose=poses)

        def prepare_ik(k):
            fix_pose(k)
            ik_context.SetDiscreteState(0, s["ik_samples"][k])

        interp_context, fix_samples = _inputs(interp, t, ik_samples=s["ik_samples"])
        interp_port = interp.get_output_port_desired_state()
        evaluators += [_step(joint, _inputs(joint, t, **joint_inputs)),
                       (fix_samples, lambda: interp_port.Eval(interp_context)),
                       (prepare_ik, step_evaluator(ik, ik_context))]
        t_ref, t_joint, t_interp, t_ik = (np.median(v) for v in interleaved_step_times(evaluators, samples))
        ratio = params["control_period"] * params["ik_rate"]
        parts = {"joint_controller_time_us": float(t_joint), "interpolation_time_us": float(t_interp),
                 "ik_time_per_update_us": float(t_ik),
                 "controller_time_per_step_us": float(t_joint + t_interp + t_ik * ratio),
                 "ik_rate_hz": float(params["ik_rate"])}
    parts["reference_joint_pd_time_us"] = float(t_ref)
    parts["controller_time_relative"] = parts["controller_time_per_step_us"] / float(t_ref)
    return parts


def _inputs(system, t, **inputs):
    """``(context, prepare)``: ``prepare(k)`` fixes the inputs of sample k in ``system``'s own context."""
    context = system.CreateDefaultContext()
    ports = [(system.GetInputPort(name), values) for name, values in inputs.items()]

    def prepare(k):
        context.SetTime(t[k])
        for port, values in ports:
            port.FixValue(context, values[k])

    return context, prepare


def _step(system, fixed):
    """``(prepare, evaluate)`` of one control step of ``system`` with the inputs ``fixed``."""
    context, prepare = fixed
    return prepare, step_evaluator(system, context)


def measure(run: WorkspaceRun, params: dict) -> dict:
    """Pose errors, torque, the damped-inverse count and the computation per control step."""
    s = run.signals
    plant, root = run.scheme.plant, run.logs.context
    tool = ws.tool_transform(params["tool_length"])
    # final state from the simulator (the log's last sample may precede the final time)
    T_end = kin.fkine(plant.GetPositions(plant.GetMyContextFromRoot(root)), tool)
    T_d_end = run.trajectory.sample(root.get_time())[0]
    ep_norm = np.linalg.norm(s["position_error"], axis=1)
    eo_norm = np.linalg.norm(s["orientation_error"], axis=1)
    metrics = {
        "final_position_error": float(np.linalg.norm(T_d_end[:3, 3] - T_end[:3, 3])),
        "final_orientation_error": float(np.linalg.norm(orientation_error(T_d_end[:3, :3], T_end[:3, :3]))),
        "max_position_error": float(ep_norm.max()),
        "max_orientation_error": float(eo_norm.max()),
        "rms_position_error": float(np.sqrt(np.mean(ep_norm ** 2))),
        "rms_orientation_error": float(np.sqrt(np.mean(eo_norm ** 2))),
        "max_torque": float(np.abs(s["u"]).max()),
        "simulation_wall_time_s": run.wall_time,
    }
    if "singularity_damping" in s:
        metrics["damped_inverse_samples"] = int(np.count_nonzero(s["singularity_damping"][:, 0] > 0.0))
        metrics["min_singular_value"] = float(s["min_singular_value"][:, 0].min())
    metrics.update(time_per_step(run, params))
    return metrics


# ------------------------------------------------------------------ figures and records
def figures(title: str, run: WorkspaceRun, params: dict, ctx) -> None:
    """Errors (report Figs. 5.2-5.3), joints, torques and, if logged, the singularity measures."""
    import matplotlib.pyplot as plt

    s = run.signals
    t = s["t"]
    for key, unit, fig_no, what in (("position_error", "m", "5.2", "position"),
                                    ("orientation_error", "rad", "5.3", "orientation")):
        fig, ax = plt.subplots(figsize=(7.0, 3.6))
        for j, axis in enumerate("xyz"):
            ax.plot(t, s[key][:, j], label=f"{axis}")
        ax.plot(t, np.linalg.norm(s[key], axis=1), "k--", lw=1, label="norm")
        ax.set_xlabel("time (s)")
        ax.set_ylabel(f"{what} error ({unit})")
        ax.set_title(f"{title}: end-effector {what} error")
        ax.grid(alpha=0.3)
        ax.legend(ncol=4, fontsize=8)
        fig.tight_layout()
        ctx.save_figure(fig, key, f"End-effector {what} error of the tool frame (report Fig. {fig_no})")
    series = [s["q"]] if "joint_reference" not in s else [s["joint_reference"][:, :6], s["q"]]
    ctx.save_figure(joint_figure(t, series, title=f"{title}: joint evolution",
                                 legend=["reference (interpolated IK)", "q"] if len(series) == 2 else None),
                    "joints", "Joint evolution" + (" (dashed: q, solid: interpolated IK reference)"
                                                   if len(series) == 2 else ""))
    ctx.save_figure(joint_figure(t, [s["u"]], ylabel="N·m", title=f"{title}: joint torques"),
                    "torques", "Actuation torques")
    if "min_singular_value" in s:
        fig, ax = plt.subplots(figsize=(7.0, 3.2))
        ax.plot(t, s["min_singular_value"][:, 0], label="σmin(J)")
        ax.plot(t, s["singularity_damping"][:, 0], label="λ² (damping)")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("σmin, λ²")
        ax.grid(alpha=0.3)
        ax.legend()
        ctx.save_figure(fig, "singularity", "Smallest singular value of J and the damping of its inverse")


def record(run: WorkspaceRun, params: dict, ctx) -> None:
    """The logged signals (``signals.npz``) and the Meshcat animation with the path and the tool."""
    s = run.signals
    ctx.save_signals("signals", t=s["t"], q=s["q"], qd=s["qd"], u=s["u"],
                     position_error=s["position_error"], orientation_error=s["orientation_error"],
                     desired_position=s["T_desired"][:, :3, 3],
                     **{k: s[k] for k in _EXTRA_SIGNALS if k in s})
    if not ctx.animate:
        return
    from pydrake.geometry import Cylinder, Rgba, Sphere

    tool_length = params["tool_length"]
    tool = ws.tool_transform(tool_length)
    traj = run.trajectory
    path = traj.position.T.copy()
    q, t = s["q"], s["t"]

    def setup(meshcat):
        meshcat.SetLine("ch5/desired_path", np.asfortranarray(path), 2.0, Rgba(0.1, 0.4, 0.9, 1.0))
        meshcat.SetObject("ch5/goal", Sphere(0.012), Rgba(0.1, 0.7, 0.2, 0.8))
        meshcat.SetTransform("ch5/goal", RigidTransform(traj.T[-1][:3, 3]))
        if tool_length > 0:
            meshcat.SetObject("ch5/tool/stick", Cylinder(0.008, tool_length), Rgba(0.9, 0.5, 0.1, 1.0))
            meshcat.SetTransform("ch5/tool/stick", RigidTransform([0, 0, -0.5 * tool_length]))

    def on_frame(meshcat, tf, k):
        if tool_length <= 0:
            return
        qk = np.array([np.interp(tf + t[0], t, q[:, j]) for j in range(6)])
        meshcat.SetTransform("ch5/tool", RigidTransform(kin.fkine(qk, tool)), time_in_recording=tf)

    save_puma_animation(ctx, t, q, setup=setup, on_frame=on_frame)


# ------------------------------------------------------------------ parameters and registration
_COMMON = (
    Parameter("duration", 2.0 * ws.MOVE_TIME, "s", "simulated time (move, then hold the final pose)",
              low=1e-3, high=MAX_SIMULATED_TIME),
    Parameter("move_fraction", 0.5, "", "fraction of the duration taken by the ctraj move", low=0.01, high=1.0),
    Parameter("q_initial", ws.Q_INITIAL, "rad", "initial configuration (start pose and IK branch)"),
    Parameter("tool_length", ws.TOOL_LENGTH, "m", "tool frame offset along z6 from the flange", low=0.0),
    Parameter("displacement", ws.DISPLACEMENT, "m", "goal position minus start position"),
    Parameter("rotation", ws.ROTATION, "rad", "rotation vector (base frame) from start to goal orientation"),
    Parameter("control_period", ws.CONTROL_PERIOD, "s", "sample period of every control law (zero-order hold)",
              low=1e-5),
    Parameter("log_rate", 1.0 / ws.LOG_PERIOD, "Hz", "rate of the logged signals (and of the timing samples)",
              low=1.0, high=MAX_RATE),
)
_PD_GAINS = (
    Parameter("kp_position", ws.KP_POSITION, "N/m", "workspace stiffness on the position error", low=1e-9),
    Parameter("kp_orientation", ws.KP_ORIENTATION, "N·m/rad", "workspace stiffness on the orientation error",
              low=1e-9),
    Parameter("kd_position", ws.KD_POSITION, "N·s/m", "workspace damping on the linear velocity", low=1e-9),
    Parameter("kd_orientation", ws.KD_ORIENTATION, "N·m·s/rad", "workspace damping on the angular velocity",
              low=1e-9),
)
_ID_GAINS = (
    Parameter("omega", ws.OMEGA, "rad/s", "outer-loop natural frequency (kp = ω²)", low=1e-6),
    Parameter("zeta", ws.ZETA, "", "outer-loop damping ratio (kd = 2ζω)", low=1e-6),
)
_ORIENTATION = (
    Parameter("orientation_error", "axis_angle", "", "orientation-error vector used by the law",
              choices=("axis_angle", "quaternion")),
)
_IK_PARAMS = (
    Parameter("ik_rate", ik_scheme.IK_RATE, "Hz", "rate of the sampled inverse kinematics",
              low=1e-3, high=MAX_RATE),
    Parameter("joint_controller", "pd_gravity", "", "joint-space controller after the IK",
              choices=ik_scheme.JOINT_LAWS),
    Parameter("joint_kp", ik_scheme.JOINT_KP, "N·m/rad", "joint PD + gravity proportional gains"),
    Parameter("joint_kd", ik_scheme.JOINT_KD, "N·m·s/rad", "joint PD + gravity derivative gains"),
)
_METRICS = ("final_position_error", "final_orientation_error", "max_position_error",
            "max_orientation_error", "controller_time_per_step_us")
_METRIC_UNITS = {"final_position_error": "m", "final_orientation_error": "rad",
                 "max_position_error": "m", "max_orientation_error": "rad",
                 "controller_time_per_step_us": "µs", "joint_controller_time_us": "µs",
                 "interpolation_time_us": "µs", "ik_time_per_update_us": "µs",
                 "reference_joint_pd_time_us": "µs", "simulation_wall_time_s": "s",
                 "rms_position_error": "m", "rms_orientation_error": "rad", "max_torque": "N·m"}

#: (scheme, id, title, description, parameters, figure title) of the three experiments.
_EXPERIMENTS = (
    ("workspace_pd_gravity", "ch5-workspace-pd-gravity",
     "PD + gravity compensation in the workspace (position and orientation)",
     "Workspace PD + gravity u = Jᵀ(Kp e − Kd J q̇) + ĝ(q) on the tool pose (position and axis-angle "
     "orientation error), ctraj between two poses then hold; sampled at control_period; computation "
     "per control step measured.",
     _COMMON + _PD_GAINS + _ORIENTATION, "workspace PD + gravity"),
    ("workspace_inverse_dynamics", "ch5-workspace-inverse-dynamics",
     "inverse dynamics in the workspace (position and orientation)",
     "Workspace inverse dynamics u = M̂ J⁻¹(ẍd + Kd ė + Kp e − J̇q̇) + n̂ (damped inverse near "
     "singularities, reported) on the same tool-pose trajectory.",
     _COMMON + _ID_GAINS + _ORIENTATION, "workspace inverse dynamics"),
    ("joint_via_ik", "ch5-joint-via-ik",
     "the report's scheme: workspace trajectory → IK at a lower rate → linear interpolation → joint control",
     "Analytic IK of the tool pose at ik_rate on one branch, linear interpolation (one IK period of "
     "delay), joint-space PD + gravity (or inverse dynamics) at control_period; same trajectory as the "
     "workspace controllers.",
     _COMMON + _IK_PARAMS + _ID_GAINS, "joint control via IK"),
)
for _kind, _id, _title, _description, _parameters, _figure_title in _EXPERIMENTS:
    define_experiment(id=_id, title=_title, source="001 ch. 5.1" if _kind == "joint_via_ik" else "001 ch. 5",
                      description=_description, parameters=_parameters, study=partial(study, _kind),
                      measure=measure, figures=partial(figures, _figure_title), record=record,
                      metrics=_METRICS, schemes=(f"ch5_{_kind}",), metric_units=_METRIC_UNITS)


def _claim(m):
    pd, idc, ik = (m["ch5-workspace-pd-gravity"], m["ch5-workspace-inverse-dynamics"],
                   m["ch5-joint-via-ik"])
    reaches = pd["final_position_error"] < 1e-3 and pd["final_orientation_error"] < 1e-3
    # the three runs may run in different processes under different machine loads: compare the
    # costs relative to the joint PD + gravity law timed interleaved with each scheme
    costs_more = pd["controller_time_relative"] > ik["controller_time_relative"]
    return ClaimResult(
        f"workspace PD + gravity final error {pd['final_position_error'] * 1e3:.3g} mm, "
        f"{pd['final_orientation_error']:.2e} rad; per control step {pd['controller_time_per_step_us']:.1f} µs "
        f"= {pd['controller_time_relative']:.2f}× a joint PD + gravity law (workspace inverse dynamics "
        f"{idc['controller_time_per_step_us']:.1f} µs = {idc['controller_time_relative']:.2f}×) vs "
        f"{ik['controller_time_per_step_us']:.1f} µs = {ik['controller_time_relative']:.2f}× for IK at "
        f"{ik.get('ik_rate_hz', float('nan')):.0f} Hz + interpolation + joint PD + gravity",
        reaches and costs_more)


register_claim(Claim(
    id="ch5-workspace-pd-gravity",
    source="001 ch. 5",
    text=("workspace PD + gravity reaches the pose (position and orientation; final errors < 1 mm and "
          "< 1e-3 rad); it costs more computation per step than the joint-space scheme"),
    paper_value="Figs. 5.2-5.3 errors → 0; 'heavy computation [...] in the control loop'",
    experiments=("ch5-workspace-pd-gravity", "ch5-workspace-inverse-dynamics", "ch5-joint-via-ik"),
    evaluate=_claim))
