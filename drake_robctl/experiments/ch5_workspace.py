r"""Chapter 5 of the Puma report: control in the workspace, with position and orientation.

Three schemes track the same tool-pose trajectory, a ``ctraj`` between two poses that differ
in position **and** orientation, followed by a hold of the final pose:

``ch5-workspace-pd-gravity``
    :class:`~drake_robctl.controllers.workspace.WorkspacePDGravityController`
    (report Fig. 5.1), :math:`u = J^\mathsf{T}(K_p e - K_d J\dot q) + \hat g(q)`.
``ch5-workspace-inverse-dynamics``
    :class:`~drake_robctl.controllers.workspace.WorkspaceInverseDynamicsController`,
    :math:`u = \hat M J^{-1}(\ddot x_d + K_d\dot e + K_p e - \dot J\dot q) + \hat n`.
``ch5-joint-via-ik``
    the report's own scheme (ch. 5.1):
    :class:`~drake_robctl.controllers.ik_joint_scheme.JointViaIKController`, i.e. analytic
    IK at a lower rate, linear interpolation (one IK period of delay), joint-space PD +
    gravity (or inverse dynamics).

All three control laws are sampled at the same ``control_period`` (zero-order hold), the
robot is the continuous nominal Puma 560 and the model (belief) is the same nominal plant.
The tool frame is ``tool_length`` metres along :math:`z_6` from the flange.

Errors (report Figs. 5.2-5.3) are those of the tool frame with respect to the desired pose,
from the simulated state: :math:`e_P = p_d - p` (m) and the axis-angle orientation error
:math:`e_O` of :math:`R_d R^\mathsf{T}` (rad, :func:`~drake_robctl.controllers.workspace.orientation_error`).

Computation per control step
----------------------------
``controller_time_per_step_us`` is measured the same way for the three schemes, after the
simulation, from the logged signals: for every logged sample :math:`k` the controller's own
context is given the logged inputs with ``FixValue`` (estimated state, desired pose /
velocity / acceleration, or joint reference / IK samples) and the time set to
:math:`t_k`, and the wall time (``time.perf_counter_ns``) of **one evaluation of the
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
from dataclasses import dataclass

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from ..controllers.ik_joint_scheme import JointViaIKController
from ..controllers.inverse_dynamics import InverseDynamicsController
from ..controllers.pd_gravity import PDGravityController
from ..controllers.workspace import (WorkspaceInverseDynamicsController,
                                     WorkspacePDGravityController, orientation_error)
from ..kinematics import puma560 as kin
from ..planners import CartesianTrajectory, ctraj
from ..plants.puma560 import make_puma560_plant
from ..simulation import SimulationSettings, simulate
from .common import joint_figure, save_puma_animation
from .registry import Claim, ClaimResult, Experiment, Parameter, register, register_claim
from .schemes import BlockScheme, register_scheme

__all__ = ["SCHEMES", "Ch5Run", "tool_transform", "pose_trajectory", "build_ch5_diagram",
           "run_scheme", "time_per_step", "pose_errors"]

#: Scheme names, in the order of the experiments.
SCHEMES: tuple[str, ...] = ("workspace_pd_gravity", "workspace_inverse_dynamics", "joint_via_ik")

_Q_INITIAL = (0.0, np.pi / 4, -np.pi, 0.0, np.pi / 4, 0.0)   # qn, q3 inside the limits


def tool_transform(tool_length: float) -> np.ndarray:
    """Tool transform (4, 4): ``tool_length`` m along the flange's :math:`z_6` axis."""
    T = np.eye(4)
    T[2, 3] = float(tool_length)
    return T


def _rotation_from_vector(r) -> np.ndarray:
    r = np.asarray(r, dtype=float)
    angle = float(np.linalg.norm(r))
    if angle == 0.0:
        return np.eye(3)
    return RotationMatrix(AngleAxis(angle, r / angle)).matrix()


def pose_trajectory(params: dict) -> CartesianTrajectory:
    r"""The tool-pose trajectory of chapter 5: ``ctraj`` from the start pose, then a hold.

    Start :math:`T_0 = \operatorname{fkine}(q_{initial}, T_{tool})`; goal
    :math:`p_1 = p_0 + \Delta p` (``displacement``), :math:`R_1 = \exp([r]_\times) R_0`
    (``rotation``, a rotation vector in the base frame).  ``ctraj`` takes
    ``move_fraction · duration`` seconds; the source holds :math:`T_1` afterwards.
    """
    tool = tool_transform(params["tool_length"])
    T0 = kin.fkine(np.asarray(params["q_initial"], float), tool)
    T1 = T0.copy()
    T1[:3, 3] += np.asarray(params["displacement"], float)
    T1[:3, :3] = _rotation_from_vector(params["rotation"]) @ T0[:3, :3]
    move_time = params["move_fraction"] * params["duration"]
    return ctraj(T0, T1, np.linspace(0.0, move_time, max(3, int(round(move_time * 100)) + 1)))


def _diag(position: float, orientation: float) -> np.ndarray:
    return np.array([position] * 3 + [orientation] * 3, dtype=float)


def _make_controller(scheme: str, params: dict, model):
    period = params["control_period"]
    tool = tool_transform(params["tool_length"])
    if scheme == "workspace_pd_gravity":
        return WorkspacePDGravityController(
            model, _diag(params["kp_position"], params["kp_orientation"]),
            _diag(params["kd_position"], params["kd_orientation"]), tool=tool, period=period,
            orientation=params["orientation_error"])
    if scheme == "workspace_inverse_dynamics":
        w, z = params["omega"], params["zeta"]
        return WorkspaceInverseDynamicsController(model, w * w, 2.0 * z * w, tool=tool, period=period,
                                                  orientation=params["orientation_error"])
    if scheme == "joint_via_ik":
        if params["joint_controller"] == "pd_gravity":
            joint = PDGravityController(model, np.asarray(params["joint_kp"], float),
                                        np.asarray(params["joint_kd"], float), period=period)
        else:
            w, z = params["omega"], params["zeta"]
            joint = InverseDynamicsController(model, w * w, 2.0 * z * w, period=period)
        return JointViaIKController(joint, ik_period=1.0 / params["ik_rate"],
                                    q_initial=params["q_initial"], tool=tool)
    raise ValueError(f"scheme must be one of {SCHEMES}, got {scheme!r}")


@dataclass
class Ch5Run:
    """A built chapter-5 closed loop: the diagram and the parts the experiment reads."""

    diagram: object
    plant: object
    controller: object
    trajectory: CartesianTrajectory
    loggers: dict


def build_ch5_diagram(scheme: str, params: dict | None = None, *, loggers: bool = True) -> Ch5Run:
    """Trajectory source → controller of ``scheme`` → Puma 560, with loggers.

    Parameters
    ----------
    scheme : {"workspace_pd_gravity", "workspace_inverse_dynamics", "joint_via_ik"}
    params : dict, optional
        The experiment's parameters (defaults of the matching experiment if omitted).
    loggers : bool
        Add the ``VectorLogSink`` systems the experiment reads (state, actuation, and the
        scheme's diagnostics, at ``log_rate``); the block-scheme pictures leave them out.
    """
    if scheme not in SCHEMES:
        raise ValueError(f"scheme must be one of {SCHEMES}, got {scheme!r}")
    if params is None:
        params = _EXPERIMENTS[scheme].defaults()
    traj = pose_trajectory(params)
    builder = DiagramBuilder()
    plant = builder.AddNamedSystem("puma560", make_puma560_plant())
    model = make_puma560_plant()
    source = builder.AddNamedSystem("pose_trajectory", traj.to_source())
    controller = builder.AddNamedSystem(scheme, _make_controller(scheme, params, model))
    builder.Connect(source.get_output_port_desired_pose(), controller.get_input_port_desired_pose())
    if scheme == "workspace_inverse_dynamics":
        builder.Connect(source.get_output_port_desired_spatial_velocity(),
                        controller.get_input_port_desired_spatial_velocity())
        builder.Connect(source.get_output_port_desired_spatial_acceleration(),
                        controller.get_input_port_desired_spatial_acceleration())
    builder.Connect(plant.get_state_output_port(), controller.get_input_port_estimated_state())
    builder.Connect(controller.get_output_port_actuation(), plant.get_actuation_input_port())
    run = Ch5Run(None, plant, controller, traj, {})
    if loggers:
        run.loggers = _add_loggers(builder, scheme, plant, controller, 1.0 / params["log_rate"])
    run.diagram = builder.Build()
    run.diagram.set_name(f"ch5_{scheme}")
    return run


def _add_loggers(builder, scheme, plant, controller, period) -> dict:
    loggers = {"state": LogVectorOutput(plant.get_state_output_port(), builder, period),
               "actuation": LogVectorOutput(controller.get_output_port_actuation(), builder, period)}
    if scheme == "workspace_inverse_dynamics":
        loggers["min_singular_value"] = LogVectorOutput(
            controller.get_output_port_min_singular_value(), builder, period)
        loggers["singularity_damping"] = LogVectorOutput(
            controller.get_output_port_singularity_damping(), builder, period)
    if scheme == "joint_via_ik":
        loggers["joint_reference"] = LogVectorOutput(controller.get_output_port_joint_reference(),
                                                     builder, period)
        loggers["ik_samples"] = LogVectorOutput(controller.get_output_port_ik_samples(), builder, period)
    for name, logger in loggers.items():
        logger.set_name(f"log_{name}")
    return loggers


def pose_errors(q: np.ndarray, T_desired: np.ndarray, tool: np.ndarray):
    """Tool position errors (N, 3) and axis-angle orientation errors (N, 3) along ``q``."""
    T = kin.fkine_many(q, tool)
    e_p = T_desired[:, :3, 3] - T[:, :3, 3]
    e_o = np.array([orientation_error(Td[:3, :3], Tk[:3, :3]) for Td, Tk in zip(T_desired, T)])
    return e_p, e_o


# ------------------------------------------------------------------ computation per step
_TIMING_REPEATS = 3


def _update_evaluator(system, context):
    """Callable evaluating one control step of ``system`` in ``context``."""
    if getattr(system, "period", None) is not None:
        return lambda: system.EvalUniquePeriodicDiscreteUpdate(context)
    port = system.get_output_port_actuation()
    return lambda: port.Eval(context)


def _interleaved_times(evaluators, samples) -> list[np.ndarray]:
    """Per-sample wall times (µs) of each ``(prepare(k), evaluate())`` pair, interleaved.

    For every sample the evaluators run one after the other; each is timed
    ``_TIMING_REPEATS`` times (its inputs re-fixed before each, so no cached result is
    reused) and the minimum is kept.
    """
    out = [np.empty(len(samples)) for _ in evaluators]
    clock = time.perf_counter_ns
    for i, k in enumerate(samples):
        for j, (prepare, evaluate) in enumerate(evaluators):
            best = np.inf
            for _ in range(_TIMING_REPEATS):
                prepare(k)
                start = clock()
                evaluate()
                best = min(best, clock() - start)
            out[j][i] = best * 1e-3
    return out


def time_per_step(run: Ch5Run, scheme: str, params: dict, signals: dict, *,
                  max_samples: int = 1000) -> dict:
    """Wall time (µs) of one control step of ``scheme``, from the logged signals.

    See the module docstring.  Every sample is also evaluated, interleaved, by a reference
    law, a joint-space :class:`~drake_robctl.controllers.PDGravityController` sampled at the
    same period on the same model and state; ``controller_time_relative`` is the scheme's
    time over the reference's, which does not depend on how loaded the machine is.

    Returns
    -------
    dict
        ``controller_time_per_step_us``, ``reference_joint_pd_time_us``,
        ``controller_time_relative`` and, for ``joint_via_ik``, its three parts
        (``joint_controller_time_us``, ``interpolation_time_us``, ``ik_time_per_update_us``).
    """
    t, x = signals["t"], signals["x"]
    samples = np.unique(np.linspace(0, len(t) - 1, min(max_samples, len(t))).astype(int))
    traj = run.trajectory
    poses = [traj.pose(tk) for tk in t]
    model = make_puma560_plant()
    reference = PDGravityController(model, 100.0, 10.0, period=params["control_period"])
    rctx = reference.CreateDefaultContext()

    def prepare_reference(k):
        rctx.SetTime(t[k])
        reference.get_input_port_estimated_state().FixValue(rctx, x[k])
        reference.get_input_port_desired_state().FixValue(rctx, x[k])

    evaluators = [(prepare_reference, _update_evaluator(reference, rctx))]
    if scheme != "joint_via_ik":
        c = run.controller
        ctx = c.CreateDefaultContext()
        rates = [traj.evaluate(tk) for tk in t]

        def prepare(k):
            ctx.SetTime(t[k])
            c.get_input_port_estimated_state().FixValue(ctx, x[k])
            c.get_input_port_desired_pose().FixValue(ctx, poses[k])
            if scheme == "workspace_inverse_dynamics":
                c.get_input_port_desired_spatial_velocity().FixValue(ctx, rates[k][2])
                c.get_input_port_desired_spatial_acceleration().FixValue(ctx, rates[k][3])

        evaluators.append((prepare, _update_evaluator(c, ctx)))
        t_ref, t_law = (np.median(v) for v in _interleaved_times(evaluators, samples))
        parts = {"controller_time_per_step_us": float(t_law)}
    else:
        scheme_diagram = run.controller
        joint, ik, interp = (scheme_diagram.joint_controller, scheme_diagram.inverse_kinematics,
                             scheme_diagram.interpolator)
        ref, iks = signals["joint_reference"], signals["ik_samples"]
        has_accel = isinstance(joint, InverseDynamicsController)
        jctx, ictx, pctx = (joint.CreateDefaultContext(), ik.CreateDefaultContext(),
                            interp.CreateDefaultContext())

        def prepare_joint(k):
            jctx.SetTime(t[k])
            joint.get_input_port_estimated_state().FixValue(jctx, x[k])
            joint.get_input_port_desired_state().FixValue(jctx, ref[k])
            if has_accel:
                joint.get_input_port_desired_acceleration().FixValue(jctx, np.zeros(6))

        def prepare_ik(k):
            ictx.SetTime(t[k])
            ictx.SetDiscreteState(0, iks[k])
            ik.get_input_port_desired_pose().FixValue(ictx, poses[k])

        def prepare_interp(k):
            pctx.SetTime(t[k])
            interp.get_input_port_ik_samples().FixValue(pctx, iks[k])

        interp_port = interp.get_output_port_desired_state()
        evaluators += [(prepare_joint, _update_evaluator(joint, jctx)),
                       (prepare_interp, lambda: interp_port.Eval(pctx)),
                       (prepare_ik, _update_evaluator(ik, ictx))]
        t_ref, t_joint, t_interp, t_ik = (np.median(v) for v in _interleaved_times(evaluators, samples))
        ratio = params["control_period"] * params["ik_rate"]
        parts = {"joint_controller_time_us": float(t_joint), "interpolation_time_us": float(t_interp),
                 "ik_time_per_update_us": float(t_ik),
                 "controller_time_per_step_us": float(t_joint + t_interp + t_ik * ratio)}
    if scheme == "joint_via_ik":
        parts["ik_rate_hz"] = float(params["ik_rate"])
    parts["reference_joint_pd_time_us"] = float(t_ref)
    parts["controller_time_relative"] = parts["controller_time_per_step_us"] / float(t_ref)
    return parts


# ------------------------------------------------------------------ running
def run_scheme(scheme: str, params: dict) -> dict:
    """Build, simulate and post-process one scheme; returns signals and metrics."""
    run = build_ch5_diagram(scheme, params)
    diagram, plant = run.diagram, run.plant
    context = diagram.CreateDefaultContext()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), np.asarray(params["q_initial"], float))
    wall = time.perf_counter()
    simulator = simulate(diagram, params["duration"], context=context,
                         settings=SimulationSettings(max_step=min(1e-2, params["control_period"])))
    wall = time.perf_counter() - wall
    root = simulator.get_context()
    logs = {name: logger.FindLog(root) for name, logger in run.loggers.items()}
    t = logs["state"].sample_times()
    x = logs["state"].data().T
    signals = {"t": t, "x": x, "q": x[:, :6], "qd": x[:, 6:],
               "u": logs["actuation"].data().T}
    for name in ("min_singular_value", "singularity_damping", "joint_reference", "ik_samples"):
        if name in logs:
            signals[name] = logs[name].data().T
    tool = tool_transform(params["tool_length"])
    T_des, _, _ = run.trajectory.sample(t)
    e_p, e_o = pose_errors(signals["q"], T_des, tool)
    signals.update(T_desired=T_des, position_error=e_p, orientation_error=e_o)
    # final state from the simulator (the log's last sample may precede the final time)
    q_end = plant.GetPositions(plant.GetMyContextFromRoot(root))
    T_end = kin.fkine(q_end, tool)
    T_d_end = run.trajectory.sample(root.get_time())[0]
    ep_norm = np.linalg.norm(e_p, axis=1)
    eo_norm = np.linalg.norm(e_o, axis=1)
    metrics = {
        "final_position_error": float(np.linalg.norm(T_d_end[:3, 3] - T_end[:3, 3])),
        "final_orientation_error": float(np.linalg.norm(orientation_error(T_d_end[:3, :3], T_end[:3, :3]))),
        "max_position_error": float(ep_norm.max()),
        "max_orientation_error": float(eo_norm.max()),
        "rms_position_error": float(np.sqrt(np.mean(ep_norm ** 2))),
        "rms_orientation_error": float(np.sqrt(np.mean(eo_norm ** 2))),
        "max_torque": float(np.abs(signals["u"]).max()),
        "simulation_wall_time_s": wall,
    }
    if "singularity_damping" in signals:
        metrics["damped_inverse_samples"] = int(np.count_nonzero(signals["singularity_damping"][:, 0] > 0.0))
        metrics["min_singular_value"] = float(signals["min_singular_value"][:, 0].min())
    metrics.update(time_per_step(run, scheme, params, signals))
    return {"run": run, "signals": signals, "metrics": metrics}


# ------------------------------------------------------------------ figures
def _plot(ctx, scheme: str, res: dict, title: str) -> None:
    import matplotlib.pyplot as plt

    s = res["signals"]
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


def _animate(ctx, res: dict, params: dict) -> None:
    if not ctx.animate:
        return
    from pydrake.geometry import Cylinder, Rgba, Sphere

    s = res["signals"]
    tool = tool_transform(params["tool_length"])
    traj = res["run"].trajectory
    path = traj.position.T.copy()
    q, t = s["q"], s["t"]

    def setup(meshcat):
        meshcat.SetLine("ch5/desired_path", np.asfortranarray(path), 2.0, Rgba(0.1, 0.4, 0.9, 1.0))
        meshcat.SetObject("ch5/goal", Sphere(0.012), Rgba(0.1, 0.7, 0.2, 0.8))
        meshcat.SetTransform("ch5/goal", RigidTransform(traj.T[-1][:3, 3]))
        if params["tool_length"] > 0:
            meshcat.SetObject("ch5/tool/stick", Cylinder(0.008, params["tool_length"]),
                              Rgba(0.9, 0.5, 0.1, 1.0))
            meshcat.SetTransform("ch5/tool/stick", RigidTransform([0, 0, -0.5 * params["tool_length"]]))

    def on_frame(meshcat, tf, k):
        if params["tool_length"] <= 0:
            return
        qk = np.array([np.interp(tf + t[0], t, q[:, j]) for j in range(6)])
        meshcat.SetTransform("ch5/tool", RigidTransform(kin.fkine(qk, tool)), time_in_recording=tf)

    save_puma_animation(ctx, t, q, setup=setup, on_frame=on_frame)


def _experiment_run(scheme: str, title: str):
    def run(params, ctx):
        res = run_scheme(scheme, params)
        s = res["signals"]
        extra = {k: s[k] for k in ("min_singular_value", "singularity_damping", "joint_reference",
                                   "ik_samples") if k in s}
        ctx.save_signals("signals", t=s["t"], q=s["q"], qd=s["qd"], u=s["u"],
                         position_error=s["position_error"], orientation_error=s["orientation_error"],
                         desired_position=s["T_desired"][:, :3, 3], **extra)
        if ctx.plots:
            _plot(ctx, scheme, res, title)
        _animate(ctx, res, params)
        return res["metrics"]
    return run


# ------------------------------------------------------------------ registration
_COMMON = (
    Parameter("duration", 5.0, "s", "simulated time (move, then hold the final pose)", low=1e-3),
    Parameter("move_fraction", 0.5, "", "fraction of the duration taken by the ctraj move", low=0.01, high=1.0),
    Parameter("q_initial", _Q_INITIAL, "rad", "initial configuration (start pose and IK branch)"),
    Parameter("tool_length", 0.1, "m", "tool frame offset along z6 from the flange", low=0.0),
    Parameter("displacement", (-0.10, 0.20, 0.15), "m", "goal position minus start position"),
    Parameter("rotation", (0.3, -0.4, 0.5), "rad", "rotation vector (base frame) from start to goal orientation"),
    Parameter("control_period", 1e-3, "s", "sample period of every control law (zero-order hold)", low=1e-5),
    Parameter("log_rate", 200.0, "Hz", "rate of the logged signals (and of the timing samples)", low=1.0),
)

_PD_GAINS = (
    Parameter("kp_position", 4000.0, "N/m", "workspace stiffness on the position error", low=1e-9),
    Parameter("kp_orientation", 150.0, "N·m/rad", "workspace stiffness on the orientation error", low=1e-9),
    Parameter("kd_position", 600.0, "N·s/m", "workspace damping on the linear velocity", low=1e-9),
    Parameter("kd_orientation", 12.0, "N·m·s/rad", "workspace damping on the angular velocity", low=1e-9),
)
_ID_GAINS = (
    Parameter("omega", 20.0, "rad/s", "outer-loop natural frequency (kp = ω²)", low=1e-6),
    Parameter("zeta", 1.0, "", "outer-loop damping ratio (kd = 2ζω)", low=1e-6),
)
_ORIENTATION = (
    Parameter("orientation_error", "axis_angle", "", "orientation-error vector used by the law",
              choices=("axis_angle", "quaternion")),
)
_IK_PARAMS = (
    Parameter("ik_rate", 50.0, "Hz", "rate of the sampled inverse kinematics", low=1e-3),
    Parameter("joint_controller", "pd_gravity", "", "joint-space controller after the IK",
              choices=("pd_gravity", "inverse_dynamics")),
    Parameter("joint_kp", (1500.0, 1500.0, 1500.0, 100.0, 100.0, 100.0), "N·m/rad",
              "joint PD + gravity proportional gains"),
    Parameter("joint_kd", (150.0, 150.0, 150.0, 6.0, 6.0, 6.0), "N·m·s/rad",
              "joint PD + gravity derivative gains"),
)

_EXPERIMENTS = {
    "workspace_pd_gravity": register(Experiment(
        id="ch5-workspace-pd-gravity",
        title="PD + gravity compensation in the workspace (position and orientation)",
        source="001 ch. 5",
        description=("Workspace PD + gravity u = Jᵀ(Kp e − Kd J q̇) + ĝ(q) on the tool pose (position "
                     "and axis-angle orientation error), ctraj between two poses then hold; sampled "
                     "at control_period; computation per control step measured."),
        parameters=_COMMON + _PD_GAINS + _ORIENTATION,
        run=_experiment_run("workspace_pd_gravity", "workspace PD + gravity"),
        metrics=("final_position_error", "final_orientation_error", "max_position_error",
                 "max_orientation_error", "controller_time_per_step_us"))),
    "workspace_inverse_dynamics": register(Experiment(
        id="ch5-workspace-inverse-dynamics",
        title="inverse dynamics in the workspace (position and orientation)",
        source="001 ch. 5",
        description=("Workspace inverse dynamics u = M̂ J⁻¹(ẍd + Kd ė + Kp e − J̇q̇) + n̂ (damped "
                     "inverse near singularities, reported) on the same tool-pose trajectory."),
        parameters=_COMMON + _ID_GAINS + _ORIENTATION,
        run=_experiment_run("workspace_inverse_dynamics", "workspace inverse dynamics"),
        metrics=("final_position_error", "final_orientation_error", "max_position_error",
                 "max_orientation_error", "controller_time_per_step_us"))),
    "joint_via_ik": register(Experiment(
        id="ch5-joint-via-ik",
        title="the report's scheme: workspace trajectory → IK at a lower rate → linear interpolation → joint control",
        source="001 ch. 5.1",
        description=("Analytic IK of the tool pose at ik_rate on one branch, linear interpolation "
                     "(one IK period of delay), joint-space PD + gravity (or inverse dynamics) at "
                     "control_period; same trajectory as the workspace controllers."),
        parameters=_COMMON + _IK_PARAMS + _ID_GAINS,
        run=_experiment_run("joint_via_ik", "joint control via IK"),
        metrics=("final_position_error", "final_orientation_error", "max_position_error",
                 "max_orientation_error", "controller_time_per_step_us"))),
}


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


for _scheme, _name, _figure, _title in (
        ("workspace_pd_gravity", "ch5_workspace_pd_gravity", "001 Fig. 5.1",
         "PD + gravity compensation in the workspace: u = Jᵀ(Kp e − Kd J q̇) + ĝ(q), pose error with orientation"),
        ("workspace_inverse_dynamics", "ch5_workspace_inverse_dynamics", "001 ch. 5",
         "inverse dynamics in the workspace: u = M̂ J⁻¹(ẍd + Kd ė + Kp e − J̇q̇) + n̂, damped inverse reported"),
        ("joint_via_ik", "ch5_joint_via_ik", "001 ch. 5.1",
         "workspace trajectory → analytic IK at a lower rate → linear interpolation → joint PD + gravity")):
    register_scheme(BlockScheme(name=_name, figure=_figure, title=_title,
                                build=lambda s=_scheme: build_ch5_diagram(s, loggers=False).diagram,
                                max_depth=2 if _scheme == "joint_via_ik" else 1))
