r"""The joint-space adaptive control scheme of the SPBM, document 002, Fig. 5.

Blocks, in the order of the figure::

    Cartesian trajectory planner ──desired_pose_state──▶ SPBM inverse kinematics
        ──desired_leg_state──▶ PD controller (fixed gains, or gains from the adaptation law)
        ──leg_forces──▶ SPBM (MultibodyPlant, SAP, closed chains) ◀── payload (string)
        ──plant_state──▶ LDTs ──leg_state──▶ (back to the controller)
                              ──leg_lengths──▶ forward kinematics (IRIS display) → pose

plus a ground-truth pose sensor.  The payload step is a block of the diagram
(:class:`~drake_robctl.plants.stewart.StringPayload` on the vertical path,
:class:`~drake_robctl.plants.stewart.TimedPayload` otherwise), so a run needs no mid-run
intervention: :func:`simulate_spbm` is :func:`~drake_robctl.schemes.simulate_scheme` with
the run's chunking and the closed-chain constraint gap read between the chunks.
:func:`spbm_signals` splits the scopes into the quantities of the paper's figures.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import MeshcatVisualizer

from ..controllers.mrac import MRACLegController, adaptation_rates
from ..controllers.stewart_pd import LegPDController
from ..kinematics.stewart import INCH, SPBM_GEOMETRY, StewartGeometry
from ..kinematics.stewart_ik_system import StewartInverseKinematicsSystem
from ..observers.stewart_fk import ForwardKinematicsObserver
from ..planners.stewart_paths import CirclePath, HoldPath, VerticalPath, make_pose_source
from ..plants.stewart import (PAYLOAD_MASS, LegLengthSensor, PlatformPoseSensor,
                              StewartPlantParameters, StewartPlatform, StringPayload,
                              TimedPayload, add_stewart_platform)
from ..simulation import SimulationSettings
from ..validation import as_gain_matrix, check_positive
from .scheme import Logs, Scheme, SchemeAssembly, simulate_scheme

__all__ = ["FIXED_GAINS", "PayloadStep", "default_adaptation_rates", "make_path", "path_kind",
           "spbm_joint_space_loop", "simulate_spbm", "spbm_signals"]


FIXED_GAINS = (3887.8, 544.3)
r"""(Kp, Kd) [N/m, N·s/m] chosen by the tuning procedure
(:func:`~drake_robctl.experiments.spbm_tuning.tune_fixed_gains`) with its default grid:
:math:`K_p = \hat m\,\omega_n^2`, :math:`K_d = 2\zeta\omega_n\hat m` with
:math:`\omega_n = 10` rad/s, :math:`\zeta = 0.7` on the nominal leg inertia :math:`\hat m`
(:func:`~drake_robctl.analysis.stewart_gains.nominal_leg_mass`), rounded to 0.1; the
adaptive controller starts from them.  Measured max ``|z error|`` on the unloaded vertical
path: 0.253 in (the sag under the platform's own weight); 0.394 in at 8 rad/s, 5.53 in at
2 rad/s; the damping changes it by < 0.1 %.  The paper's own eq. (78), 2.68646 / 80.5 with
no units, is not used: in any consistent units it is an overdamped loop with a 30 s time
constant (:math:`K_d/K_p` = 30 s), see
:func:`~drake_robctl.analysis.stewart_gains.eq78_readings`."""


def default_adaptation_rates(kp0: float = FIXED_GAINS[0], kd0: float = FIXED_GAINS[1]):
    """:func:`~drake_robctl.controllers.mrac.adaptation_rates` with its defaults: a sustained
    1 mm length error (10 mm/s rate error) adds :math:`K_p(0)` (:math:`K_d(0)`) per second."""
    return adaptation_rates(kp0, kd0)


@dataclass(frozen=True)
class PayloadStep:
    """The payload of document 002 §5: a block hung from the platform centroid.

    On the vertical path the block rests on a table and is lifted by a string when the
    platform passes ``lift_height`` (:class:`~drake_robctl.plants.stewart.StringPayload`);
    on the circle and the hold its supports are removed at ``load_time``
    (:class:`~drake_robctl.plants.stewart.TimedPayload`).

    Attributes
    ----------
    mass : float
        Block mass [kg], > 0; default 15 lb.
    lift_height : float
        z in {B} where the string lifts the block [m] (vertical path); default 17 in.
    load_time : float
        Time the supports are removed [s] (circle, hold); default 10 s.
    string_stiffness : float
        [N/m] (vertical path); default 2e4 N/m.
    """

    mass: float = PAYLOAD_MASS
    lift_height: float = 17.0 * INCH
    load_time: float = 10.0
    string_stiffness: float = 2.0e4


def make_path(path):
    """``"vertical"`` / ``"circle"`` (the paper's defaults) or a path object, returned as is."""
    if isinstance(path, (VerticalPath, CirclePath, HoldPath)):
        return path
    if path == "vertical":
        return VerticalPath()
    if path == "circle":
        return CirclePath()
    raise ValueError(f"path must be 'vertical', 'circle', a VerticalPath, a CirclePath or a "
                     f"HoldPath, got {path!r}")


def path_kind(path) -> str:
    """``"vertical"``, ``"circle"`` or ``"hold"`` for a path object."""
    return {VerticalPath: "vertical", CirclePath: "circle", HoldPath: "hold"}[type(path)]


def spbm_joint_space_loop(controller: str = "adaptive", path="vertical", *,
                             kp=None, kd=None, alpha1: float | None = None,
                             alpha2: float | None = None,
                             adaptation_period: float | None = None,
                             continuous_adaptation: bool = False,
                             payload: PayloadStep | None = PayloadStep(),
                             start: str = "equilibrium",
                             geometry: StewartGeometry = SPBM_GEOMETRY,
                             parameters: StewartPlantParameters | None = None,
                             time_step: float = 1e-3, observer_period: float | None = None,
                             planner_dt: float = 0.01, log_period: float | None = 0.01,
                             meshcat=None) -> Scheme:
    r"""The joint-space (adaptive) control scheme of document 002, Fig. 5.

    The leg forces are the PD of eq. (40) on the leg lengths measured by the LDTs,

    .. math::

        \tau = K_p(t)\, q_e + K_d(t)\, \dot q_e, \qquad q_e = q_d - q, \qquad
        q_d = \mathrm{IK}(a_d) \;\text{(eq. 16)},

    with constant :math:`K_p, K_d` (``controller="fixed"``) or the MRAC adaptation law of
    eqs. (76)-(77) (``controller="adaptive"``),

    .. math::

        \dot K_p = \alpha_1 (P_2 q_e + P_3 \dot q_e)\, q_e^T, \qquad
        \dot K_d = \alpha_2 (P_2 q_e + P_3 \dot q_e)\, \dot q_e^T,

    :math:`P_2, P_3` from the reference model :math:`\omega = 10` rad/s, :math:`\zeta = 0.7`,
    :math:`Q = 2 I_{12}` (eq. 80).  The forward-kinematics observer (Newton-Raphson,
    warm-started, §3.2) turns the LDT lengths into the displayed pose.

    Parameters
    ----------
    controller : {"fixed", "adaptive"}
        :class:`~drake_robctl.controllers.stewart_pd.LegPDController` or
        :class:`~drake_robctl.controllers.mrac.MRACLegController`.
    path : {"vertical", "circle"} or VerticalPath or CirclePath or HoldPath
    kp, kd : float or array_like, optional
        Fixed gains / :math:`K_p(0), K_d(0)`; default :data:`FIXED_GAINS`.
    alpha1, alpha2 : float, optional
        Adaptation rates; default :func:`default_adaptation_rates` of the mean diagonal
        gains.
    adaptation_period : float, optional
        Sample period of the adaptation law (discrete gains, forward Euler); default
        ``time_step``, i.e. the gains are updated with every plant step, like the paper's PC.
    continuous_adaptation : bool
        Make the gains continuous state instead (integrated by the simulator between the
        plant's steps; same results to within the integration error, slower).
    payload : PayloadStep or None
        The payload block (None: no payload).
    start : {"equilibrium", "desired"}
        Initial platform pose set by :attr:`Scheme.initialize`: the rest pose of the
        (initial) PD gains holding the path's start pose against gravity
        (:meth:`~drake_robctl.plants.stewart.StewartPlatform.pd_equilibrium_pose`; the
        hardware was holding position before the motion started), or the desired start pose
        itself (the platform then sags at first).  The observer's estimate starts there too.
    geometry, parameters, time_step
        Passed to :func:`~drake_robctl.plants.stewart.add_stewart_platform`.
    observer_period : float, optional
        Forward-kinematics sample period; default ``time_step``.
    planner_dt : float
        Knot spacing of the planner's ``PiecewisePolynomial`` [s].
    log_period : float or None
        Scope period [s], > 0; None: the bare Fig. 5 scheme without scopes (the picture).
    meshcat : Meshcat, optional
        If given, a ``MeshcatVisualizer`` (block ``visualizer``); :func:`simulate_spbm` then
        records the run and publishes it.

    Returns
    -------
    Scheme
        Blocks ``trajectory``, ``inverse_kinematics``, ``controller``, ``plant``,
        ``scene_graph``, ``payload`` (if any), ``sensors`` (LDTs), ``observer``,
        ``pose_sensor``; scopes ``desired_pose_state``, ``pose`` (true), ``estimated_pose``,
        ``fk_iterations``, ``fk_converged``, ``desired_leg_state``, ``leg_state``,
        ``leg_forces``, ``tension`` (with a payload) and ``kp_gains``, ``kd_gains``
        (adaptive); info ``controller``, ``path``, ``path_kind``, ``platform``, ``kp0``,
        ``kd0``, ``start``.

    Raises
    ------
    ValueError
        On an unknown ``controller``, ``path`` or ``start``, or a bad gain or period.
    """
    if controller not in ("fixed", "adaptive"):
        raise ValueError(f"controller must be 'fixed' or 'adaptive', got {controller!r}")
    if start not in ("equilibrium", "desired"):
        raise ValueError(f"start must be 'equilibrium' or 'desired', got {start!r}")
    if payload is not None and not isinstance(payload, PayloadStep):
        raise ValueError(f"payload must be a PayloadStep or None, got {payload!r}")
    the_path = make_path(path)
    if log_period is not None:
        check_positive("log_period", log_period)
    kp = FIXED_GAINS[0] if kp is None else kp
    kd = FIXED_GAINS[1] if kd is None else kd

    s = SchemeAssembly(f"spbm_{controller}_{path_kind(the_path)}")
    # Cartesian trajectory planner -> SPBM inverse kinematics
    planner = s.add("trajectory", make_pose_source(the_path, planner_dt),
                    name="cartesian_trajectory_planner")
    ik = s.add("inverse_kinematics", StewartInverseKinematicsSystem(geometry),
               name="spbm_inverse_kinematics")
    s.connect(planner.get_output_port(), ik.get_input_port_desired_pose_state())
    # controller
    if controller == "fixed":
        law = LegPDController(kp, kd)
        kp0, kd0 = law.kp, law.kd
        name = "fixed_gain_pd"
    else:
        kp_s = float(np.mean(np.diag(as_gain_matrix("kp", kp, 6))))
        kd_s = float(np.mean(np.diag(as_gain_matrix("kd", kd, 6, allow_semidefinite=True))))
        a1, a2 = default_adaptation_rates(kp_s, max(kd_s, 1e-12))
        period = None if continuous_adaptation else (
            time_step if adaptation_period is None else adaptation_period)
        law = MRACLegController(kp, kd, a1 if alpha1 is None else alpha1,
                                a2 if alpha2 is None else alpha2, period=period)
        kp0, kd0 = law.gains(law.CreateDefaultContext())
        name = "adaptive_pd"
    ctrl = s.add("controller", law, name=name)
    s.connect(ik.get_output_port_desired_leg_state(), ctrl.get_input_port_desired_leg_state())
    # SPBM (AddMultibodyPlant adds the plant and its scene graph to the builder)
    plant, scene_graph = add_stewart_platform(s.builder, geometry, time_step=time_step,
                                              parameters=parameters)
    s.record("plant", plant, plant=True)
    s.record("scene_graph", scene_graph)
    platform = StewartPlatform(plant, geometry, parameters)
    s.connect(ctrl.get_output_port_leg_forces(), plant.get_actuation_input_port())
    # payload
    pl = None
    if payload is not None:
        if isinstance(the_path, VerticalPath):
            pl = StringPayload(platform, payload.mass, payload.lift_height,
                               payload.string_stiffness)
        else:
            pl = TimedPayload(platform, payload.mass, payload.load_time)
        pl = s.add("payload", pl)
        s.connect(plant.get_state_output_port(), pl.get_input_port_plant_state())
        s.connect(pl.get_output_port_generalized_force(),
                  plant.get_applied_generalized_force_input_port())
    # LDTs -> controller
    ldt = s.add("sensors", LegLengthSensor(platform), name="ldt_sensors")
    s.connect(plant.get_state_output_port(), ldt.get_input_port_plant_state())
    s.connect(ldt.get_output_port_leg_state(), ctrl.get_input_port_estimated_leg_state())
    # forward kinematics (pose display)
    start_pose = the_path.evaluate(0.0)[0]
    obs = s.add("observer", ForwardKinematicsObserver(
        geometry, time_step if observer_period is None else observer_period, start_pose),
        name="forward_kinematics")
    s.connect(ldt.get_output_port_leg_lengths(), obs.get_input_port_leg_lengths())
    truth = s.add("pose_sensor", PlatformPoseSensor(platform), name="true_pose")
    s.connect(plant.get_state_output_port(), truth.get_input_port_plant_state())
    # scopes
    if log_period is not None:
        s.scope("desired_pose_state", planner.get_output_port(), log_period)
        s.scope("pose", truth.get_output_port_pose(), log_period)
        s.scope("estimated_pose", obs.get_output_port_estimated_pose(), log_period)
        s.scope("fk_iterations", obs.get_output_port_iterations(), log_period)
        s.scope("fk_converged", obs.get_output_port_converged(), log_period)
        s.scope("desired_leg_state", ik.get_output_port_desired_leg_state(), log_period)
        s.scope("leg_state", ldt.get_output_port_leg_state(), log_period)
        s.scope("leg_forces", ctrl.get_output_port_leg_forces(), log_period)
        if pl is not None:
            s.scope("tension", pl.get_output_port_tension(), log_period)
        if controller == "adaptive":
            s.scope("kp_gains", ctrl.get_output_port_kp_gains(), log_period)
            s.scope("kd_gains", ctrl.get_output_port_kd_gains(), log_period)
    if meshcat is not None:
        s.record("visualizer", MeshcatVisualizer.AddToBuilder(s.builder, scene_graph, meshcat))

    def initialize(context) -> None:
        a_des0 = the_path.evaluate(0.0)[0]
        a0 = platform.pd_equilibrium_pose(a_des0, kp0) if start == "equilibrium" else a_des0
        platform.set_pose(plant.GetMyMutableContextFromRoot(context), a0)
        obs.set_estimate(obs.GetMyMutableContextFromRoot(context), a0)

    return s.build(initialize=initialize,
                   info=dict(controller=controller, path=the_path,
                             path_kind=path_kind(the_path), platform=platform, kp0=kp0,
                             kd0=kd0, start=start))


def simulate_spbm(scheme: Scheme, duration: float | None = None, *, record_gaps: bool = True,
                  gap_period: float = 0.01) -> Logs:
    """Simulate a scheme of :func:`spbm_joint_space_loop` from its initial state.

    The run is advanced in chunks of ``gap_period`` s (guarded: a diverging run stops with
    the time it diverged; the adaptive gains are state too, hence the generous state bound)
    and, if ``record_gaps``, the largest leg-tip / platform-joint gap is read after each.

    Parameters
    ----------
    scheme : Scheme
        From :func:`spbm_joint_space_loop` with scopes.
    duration : float, optional
        Simulated time [s], > 0; default the path's duration.
    record_gaps : bool
        Add the signal ``constraint_gap`` (largest gap [m], (N, 1), its own sample times
        ``logs.time("constraint_gap")``: t = 0 and the end of every chunk).
    gap_period : float
        Chunk length [s], > 0.

    Returns
    -------
    Logs
        The scheme's scopes (and ``constraint_gap``).
    """
    if not scheme.scopes:
        raise ValueError("scheme has no scopes (built with log_period=None); nothing to return")
    T = scheme.info["path"].duration if duration is None else check_positive("duration", duration)
    check_positive("gap_period", gap_period)
    platform = scheme.info["platform"]
    context = scheme.create_context()
    plant_ctx = platform.plant.GetMyMutableContextFromRoot(context)
    gap_t, gap = [], []

    def record_gap(*_progress) -> None:        # also simulate_scheme's progress(t, duration)
        gap_t.append(context.get_time())
        gap.append(float(platform.constraint_gaps(plant_ctx).max()))

    if record_gaps:
        record_gap()
    visualizer = scheme.blocks.get("visualizer")
    if visualizer is not None:
        visualizer.StartRecording()
    logs = simulate_scheme(scheme, T, context=context,
                           settings=SimulationSettings(state_bound=1e9,
                                                       chunks=max(1, int(round(T / gap_period)))),
                           progress=record_gap if record_gaps else None)
    if visualizer is not None:
        visualizer.StopRecording()
        visualizer.PublishRecording()
    if not record_gaps:
        return logs
    return Logs({**logs.times, "constraint_gap": np.array(gap_t)},
                {**logs.signals, "constraint_gap": np.array(gap)[:, None]}, logs.context)


def spbm_signals(logs: Logs) -> dict:
    """The scopes of a Fig. 5 run split into the quantities of the paper's figures.

    Returns
    -------
    dict
        ``t`` (N,), ``desired_pose``, ``desired_pose_rate``, ``pose``, ``estimated_pose``,
        ``desired_leg_lengths``, ``desired_leg_rates``, ``leg_lengths``, ``leg_rates``,
        ``leg_forces`` (N, 6), ``tension`` (N,; zeros without a payload), ``fk_iterations``,
        ``fk_converged`` (N,); ``kp_gains``, ``kd_gains`` (N, 6, 6) if adaptive; ``gap_t``,
        ``gap`` if the constraint gap was recorded.
    """
    t = logs.time("desired_pose_state")
    dps, dls, ls = logs["desired_pose_state"], logs["desired_leg_state"], logs["leg_state"]
    out = {"t": t, "desired_pose": dps[:, :6], "desired_pose_rate": dps[:, 6:],
           "pose": logs["pose"], "estimated_pose": logs["estimated_pose"],
           "fk_iterations": logs["fk_iterations"][:, 0],
           "fk_converged": logs["fk_converged"][:, 0],
           "desired_leg_lengths": dls[:, :6], "desired_leg_rates": dls[:, 6:],
           "leg_lengths": ls[:, :6], "leg_rates": ls[:, 6:],
           "leg_forces": logs["leg_forces"],
           "tension": logs["tension"][:, 0] if "tension" in logs else np.zeros_like(t)}
    if "kp_gains" in logs:
        out["kp_gains"] = logs["kp_gains"].reshape(-1, 6, 6)
        out["kd_gains"] = logs["kd_gains"].reshape(-1, 6, 6)
    if "constraint_gap" in logs:
        out["gap_t"], out["gap"] = logs.time("constraint_gap"), logs["constraint_gap"][:, 0]
    return out
