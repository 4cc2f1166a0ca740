"""The joint-space (adaptive) control scheme of document 002, Fig. 5, as a Drake diagram.

Blocks, in the order of the figure::

    Cartesian trajectory planner ──desired_pose_state──▶ SPBM inverse kinematics
        ──desired_leg_state──▶ PD controller (fixed gains, or gains from the adaptation law)
        ──leg_forces──▶ SPBM (MultibodyPlant, SAP, closed chains) ◀── payload (string)
        ──plant_state──▶ LDTs ──leg_state──▶ (back to the controller)
                              ──leg_lengths──▶ forward kinematics (IRIS display) → pose

plus a ground-truth pose sensor and ``VectorLogSink`` loggers.  :func:`run_spbm` simulates
one study case and returns the logged signals; :func:`spbm_metrics` computes the errors of
Tables 1-2 in inches; :func:`tune_fixed_gains` is the documented fixed-gain tuning
procedure (grid search on the unloaded vertical path).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import MeshcatVisualizer
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from drake_robctl.controllers.mrac import MRACLegController, adaptation_rates
from drake_robctl.controllers.stewart_pd import LegPDController
from drake_robctl.kinematics.stewart import (INCH, SPBM_GEOMETRY, StewartGeometry,
                                             StewartInverseKinematicsSystem)
from drake_robctl.observers.stewart_fk import ForwardKinematicsObserver
from drake_robctl.planners.stewart_paths import (CirclePath, HoldPath, VerticalPath,
                                                 make_pose_source)
from drake_robctl.plants.stewart import (PAYLOAD_MASS, LegLengthSensor, PlatformPoseSensor,
                                         StewartPlantParameters, StewartPlatform, StringPayload,
                                         TimedPayload, add_stewart_platform)
from drake_robctl.simulation import SimulationSettings, simulate
from drake_robctl.validation import as_gain_matrix, check_positive

__all__ = ["FIXED_GAINS", "nominal_leg_mass", "SPBMHandles", "make_path",
           "build_spbm_diagram", "run_spbm", "spbm_metrics", "tune_fixed_gains",
           "default_adaptation_rates"]


FIXED_GAINS = (3887.8, 544.3)
"""(Kp, Kd) [N/m, N·s/m] chosen by :func:`tune_fixed_gains` with its default grid
(:math:`\\omega_n = 10` rad/s, :math:`\\zeta = 0.7` on :math:`\\hat m = 38.88` kg); the
adaptive controller starts from them.  Measured max |z error| on the unloaded vertical
path: 0.253 in (the sag under the platform's own weight); 0.394 in at 8 rad/s, 5.53 in at
2 rad/s; the damping changes it by < 0.1 %."""


@dataclass
class SPBMHandles:
    """The blocks of a diagram built by :func:`build_spbm_diagram`."""

    plant: object
    scene_graph: object
    platform: StewartPlatform
    path: object
    planner: object
    inverse_kinematics: StewartInverseKinematicsSystem
    controller: object
    ldt: LegLengthSensor
    observer: ForwardKinematicsObserver
    pose_sensor: PlatformPoseSensor
    payload: object
    loggers: dict = field(default_factory=dict)
    kp0: np.ndarray = None
    kd0: np.ndarray = None
    visualizer: object = None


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


def nominal_leg_mass(pose=None, geometry: StewartGeometry = SPBM_GEOMETRY,
                     parameters: StewartPlantParameters | None = None) -> float:
    """Mean diagonal of the leg-space mass matrix :math:`M_l = J_M^T S^T M S J_M` [kg].

    Evaluated at ``pose`` (default: the vertical path's start, z = 19.7 in); includes the
    reflected rotor inertia, the legs and the platform.
    """
    builder = DiagramBuilder()
    plant, _ = add_stewart_platform(builder, geometry, parameters=parameters, visual=False)
    platform = StewartPlatform(plant, geometry, parameters)
    a = VerticalPath().evaluate(0.0)[0] if pose is None else pose
    return float(np.mean(np.diag(platform.leg_space_mass_matrix(a))))


def default_adaptation_rates(kp0: float = FIXED_GAINS[0], kd0: float = FIXED_GAINS[1]):
    """:func:`~drake_robctl.controllers.mrac.adaptation_rates` with its defaults: a sustained
    1 mm length error (10 mm/s rate error) adds :math:`K_p(0)` (:math:`K_d(0)`) per second."""
    return adaptation_rates(kp0, kd0)


def _path_kind(path) -> str:
    return {VerticalPath: "vertical", CirclePath: "circle", HoldPath: "hold"}[type(path)]


def build_spbm_diagram(controller: str = "adaptive", path="vertical", *,
                       geometry: StewartGeometry = SPBM_GEOMETRY,
                       parameters: StewartPlantParameters | None = None,
                       time_step: float = 1e-3, kp=None, kd=None,
                       alpha1: float | None = None, alpha2: float | None = None,
                       adaptation_period: float | None = None,
                       continuous_adaptation: bool = False, payload: bool = True, payload_mass: float = PAYLOAD_MASS,
                       lift_height: float = 17.0 * INCH, load_time: float = 10.0,
                       string_stiffness: float = 2.0e4, observer_period: float | None = None,
                       log_period: float = 0.01, planner_dt: float = 0.01, log: bool = True,
                       meshcat=None):
    """Build the Fig. 5 scheme for one study case.

    Parameters
    ----------
    controller : {"fixed", "adaptive"}
        :class:`LegPDController` or :class:`MRACLegController`.
    path : {"vertical", "circle"} or VerticalPath or CirclePath or HoldPath
    geometry, parameters, time_step
        Passed to :func:`add_stewart_platform`.
    kp, kd : float or array_like, optional
        Fixed gains / :math:`K_p(0), K_d(0)`; default :data:`FIXED_GAINS`.
    alpha1, alpha2 : float, optional
        Adaptation rates; default :func:`default_adaptation_rates` of the scalar gains.
    adaptation_period : float, optional
        Sample period of the adaptation law (discrete gains, forward Euler); default
        ``time_step``, i.e. the gains are updated with every plant step, like the paper's PC.
    continuous_adaptation : bool
        Make the gains continuous state instead (integrated by the simulator between the
        plant's steps; same results to within the integration error, slower).
    payload : bool
        Add the payload: :class:`StringPayload` (lifted at ``lift_height``) on the vertical
        path, :class:`TimedPayload` (at ``load_time``) on the circle and the hold.
    payload_mass, lift_height, load_time, string_stiffness
        Payload data (defaults: 15 lb, 17 in, 10 s, 2e4 N/m).
    observer_period : float, optional
        Forward-kinematics sample period; default ``time_step``.
    log_period : float
        Logger period [s], > 0.
    planner_dt : float
        Knot spacing of the planner's ``PiecewisePolynomial`` [s].
    log : bool
        Add the ``VectorLogSink`` loggers (False: the bare Fig. 5 scheme, e.g. to render it).
    meshcat : Meshcat, optional
        If given, a ``MeshcatVisualizer`` is added.

    Returns
    -------
    diagram : Diagram
    handles : SPBMHandles
        ``handles.loggers`` maps ``desired_pose_state``, ``pose``, ``estimated_pose``,
        ``desired_leg_state``, ``leg_state``, ``leg_forces``, ``tension``,
        ``fk_iterations``, ``fk_converged`` (and ``kp_gains``, ``kd_gains`` if adaptive) to
        their ``VectorLogSink``.
    """
    if controller not in ("fixed", "adaptive"):
        raise ValueError(f"controller must be 'fixed' or 'adaptive', got {controller!r}")
    the_path = make_path(path)
    check_positive("log_period", log_period)
    kp = FIXED_GAINS[0] if kp is None else kp
    kd = FIXED_GAINS[1] if kd is None else kd

    builder = DiagramBuilder()
    # Cartesian trajectory planner -> SPBM inverse kinematics
    planner = builder.AddNamedSystem("cartesian_trajectory_planner",
                                     make_pose_source(the_path, planner_dt))
    ik = builder.AddNamedSystem("spbm_inverse_kinematics",
                                StewartInverseKinematicsSystem(geometry))
    builder.Connect(planner.get_output_port(), ik.get_input_port_desired_pose_state())
    # controller
    if controller == "fixed":
        ctrl = LegPDController(kp, kd)
        kp0, kd0 = ctrl.kp, ctrl.kd
        name = "fixed_gain_pd"
    else:
        kp_s = float(np.mean(np.diag(as_gain_matrix("kp", kp, 6))))
        kd_s = float(np.mean(np.diag(as_gain_matrix("kd", kd, 6, allow_semidefinite=True))))
        a1, a2 = default_adaptation_rates(kp_s, max(kd_s, 1e-12))
        period = None if continuous_adaptation else (
            time_step if adaptation_period is None else adaptation_period)
        ctrl = MRACLegController(kp, kd, a1 if alpha1 is None else alpha1,
                                 a2 if alpha2 is None else alpha2, period=period)
        kp0, kd0 = ctrl.gains(ctrl.CreateDefaultContext())
        name = "adaptive_pd"
    ctrl = builder.AddNamedSystem(name, ctrl)
    builder.Connect(ik.get_output_port_desired_leg_state(),
                    ctrl.get_input_port_desired_leg_state())
    # SPBM
    plant, scene_graph = add_stewart_platform(builder, geometry, time_step=time_step,
                                              parameters=parameters)
    platform = StewartPlatform(plant, geometry, parameters)
    builder.Connect(ctrl.get_output_port_leg_forces(), plant.get_actuation_input_port())
    # payload
    pl = None
    if payload:
        if isinstance(the_path, VerticalPath):
            pl = StringPayload(platform, payload_mass, lift_height, string_stiffness)
        else:
            pl = TimedPayload(platform, payload_mass, load_time)
        pl = builder.AddNamedSystem("payload", pl)
        builder.Connect(plant.get_state_output_port(), pl.get_input_port_plant_state())
        builder.Connect(pl.get_output_port_generalized_force(),
                        plant.get_applied_generalized_force_input_port())
    # LDTs -> controller
    ldt = builder.AddNamedSystem("ldt_sensors", LegLengthSensor(platform))
    builder.Connect(plant.get_state_output_port(), ldt.get_input_port_plant_state())
    builder.Connect(ldt.get_output_port_leg_state(), ctrl.get_input_port_estimated_leg_state())
    # forward kinematics (pose display)
    start_pose = the_path.evaluate(0.0)[0]
    obs = builder.AddNamedSystem(
        "forward_kinematics",
        ForwardKinematicsObserver(geometry, time_step if observer_period is None
                                  else observer_period, start_pose))
    builder.Connect(ldt.get_output_port_leg_lengths(), obs.get_input_port_leg_lengths())
    truth = builder.AddNamedSystem("true_pose", PlatformPoseSensor(platform))
    builder.Connect(plant.get_state_output_port(), truth.get_input_port_plant_state())
    # loggers
    loggers = {}

    def add_log(key, port):
        if not log:
            return
        lg = LogVectorOutput(port, builder, log_period)
        lg.set_name(f"log_{key}")
        loggers[key] = lg

    add_log("desired_pose_state", planner.get_output_port())
    add_log("pose", truth.get_output_port_pose())
    add_log("estimated_pose", obs.get_output_port_estimated_pose())
    add_log("fk_iterations", obs.get_output_port_iterations())
    add_log("fk_converged", obs.get_output_port_converged())
    add_log("desired_leg_state", ik.get_output_port_desired_leg_state())
    add_log("leg_state", ldt.get_output_port_leg_state())
    add_log("leg_forces", ctrl.get_output_port_leg_forces())
    if pl is not None:
        add_log("tension", pl.get_output_port_tension())
    if controller == "adaptive":
        add_log("kp_gains", ctrl.get_output_port_kp_gains())
        add_log("kd_gains", ctrl.get_output_port_kd_gains())
    visualizer = None
    if meshcat is not None:
        visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat)
    diagram = builder.Build()
    diagram.set_name(f"spbm_{controller}_{_path_kind(the_path)}")
    handles = SPBMHandles(plant=plant, scene_graph=scene_graph, platform=platform,
                          path=the_path, planner=planner, inverse_kinematics=ik,
                          controller=ctrl, ldt=ldt, observer=obs, pose_sensor=truth,
                          payload=pl, loggers=loggers, kp0=kp0, kd0=kd0,
                          visualizer=visualizer)
    return diagram, handles


def run_spbm(controller: str = "adaptive", path="vertical", duration: float | None = None, *,
             start: str = "equilibrium", record_gaps: bool = True, gap_period: float = 0.01,
             **build_kwargs) -> dict:
    """Simulate one study case and return the logged signals as arrays.

    Parameters
    ----------
    controller, path
        See :func:`build_spbm_diagram`.
    duration : float, optional
        Simulated time [s]; default the path's duration.
    start : {"equilibrium", "desired"}
        Initial platform pose: the rest pose of the (initial) PD gains holding the path's
        start pose against gravity (:meth:`StewartPlatform.pd_equilibrium_pose`; the
        hardware was holding position before the motion started), or the desired start
        pose itself (the platform then sags at first).
    record_gaps : bool
        Record the largest leg-tip / platform-joint gap every ``gap_period`` s.
    **build_kwargs
        Forwarded to :func:`build_spbm_diagram`.  With ``meshcat=...`` the run is recorded
        and published as a Meshcat animation (``meshcat.StaticHtml()`` then saves it).

    Returns
    -------
    dict
        ``t`` (N,), ``desired_pose``, ``desired_pose_rate``, ``pose``, ``estimated_pose``,
        ``desired_leg_lengths``, ``desired_leg_rates``, ``leg_lengths``, ``leg_rates``,
        ``leg_forces`` (N, 6), ``tension`` (N,), ``fk_iterations`` (N,), ``fk_converged``
        (N,), ``kp_gains``/``kd_gains`` (N, 6, 6) if adaptive; ``gap_t``, ``gap`` if
        recorded; and ``controller``, ``path``, ``start_pose``, ``kp0``, ``kd0``.
    """
    if start not in ("equilibrium", "desired"):
        raise ValueError(f"start must be 'equilibrium' or 'desired', got {start!r}")
    if not build_kwargs.pop("log", True):
        raise ValueError("log must be True for run_spbm (it returns the logged signals)")
    diagram, h = build_spbm_diagram(controller, path, **build_kwargs)
    T = h.path.duration if duration is None else check_positive("duration", duration)
    context = diagram.CreateDefaultContext()
    plant_ctx = h.plant.GetMyMutableContextFromRoot(context)
    a_des0 = h.path.evaluate(0.0)[0]
    a0 = h.platform.pd_equilibrium_pose(a_des0, h.kp0) if start == "equilibrium" else a_des0
    h.platform.set_pose(plant_ctx, a0)
    h.observer.set_estimate(h.observer.GetMyMutableContextFromRoot(context), a0)
    gap_t, gap = [], []

    def record_gap(t, _duration):
        gap_t.append(context.get_time())
        gap.append(float(h.platform.constraint_gaps(plant_ctx).max()))

    if record_gaps:
        record_gap(0.0, T)
    if h.visualizer is not None:
        h.visualizer.StartRecording()
    # chunked and guarded: a diverging run stops with the time it diverged (adaptive gains
    # are state too, hence the generous bound)
    simulate(diagram, T, context=context,
             settings=SimulationSettings(state_bound=1e9, chunks=max(1, int(round(T / gap_period)))),
             progress=record_gap if record_gaps else None)
    if h.visualizer is not None:
        h.visualizer.StopRecording()
        h.visualizer.PublishRecording()

    def data(key):
        lg = h.loggers[key].FindLog(context)
        return lg.sample_times(), lg.data().T

    t, dps = data("desired_pose_state")
    out = {"t": t, "desired_pose": dps[:, :6], "desired_pose_rate": dps[:, 6:]}
    out["pose"] = data("pose")[1]
    out["estimated_pose"] = data("estimated_pose")[1]
    out["fk_iterations"] = data("fk_iterations")[1][:, 0]
    out["fk_converged"] = data("fk_converged")[1][:, 0]
    dls = data("desired_leg_state")[1]
    out["desired_leg_lengths"], out["desired_leg_rates"] = dls[:, :6], dls[:, 6:]
    ls = data("leg_state")[1]
    out["leg_lengths"], out["leg_rates"] = ls[:, :6], ls[:, 6:]
    out["leg_forces"] = data("leg_forces")[1]
    out["tension"] = data("tension")[1][:, 0] if "tension" in h.loggers else np.zeros_like(t)
    if "kp_gains" in h.loggers:
        out["kp_gains"] = data("kp_gains")[1].reshape(-1, 6, 6)
        out["kd_gains"] = data("kd_gains")[1].reshape(-1, 6, 6)
    if record_gaps:
        out["gap_t"], out["gap"] = np.array(gap_t), np.array(gap)
    out.update(controller=controller,
               path=_path_kind(h.path),
               start_pose=a0, kp0=h.kp0, kd0=h.kd0)
    return out


def spbm_metrics(result: dict) -> dict:
    """Tracking errors of Tables 1-2 in inches: max and mean of :math:`|e|`, e = desired − actual.

    The actual pose is the forward-kinematics estimate from the LDT lengths (as the paper's
    recorded data); the leg errors use the LDT lengths.

    Returns
    -------
    dict
        vertical: ``max_error_z_in``, ``avg_error_z_in``, ``max_error_leg1_in``,
        ``avg_error_leg1_in``; circle: ``max_error_{x,y,z}_in``, ``max_error_leg6_in`` and the
        ``avg_`` of each; hold: x, y, z.  The same with ``_loaded`` (e.g.
        ``max_error_z_loaded_in``) over the samples where the string carries load.  All also
        give ``max_fk_iterations``, ``fk_all_converged``,
        ``max_constraint_gap_m`` (if recorded) and, for the adaptive runs, the final mean
        diagonal gains ``final_kp_diag_mean``, ``final_kd_diag_mean``.
    """
    e_pose = (result["desired_pose"] - result["estimated_pose"]) / INCH
    e_leg = (result["desired_leg_lengths"] - result["leg_lengths"]) / INCH
    m = {}
    if result["path"] == "vertical":
        cols = {"z": e_pose[:, 2], "leg1": e_leg[:, 0]}
    elif result["path"] == "hold":
        cols = {k: e_pose[:, i] for i, k in enumerate("xyz")}
    else:
        cols = {"x": e_pose[:, 0], "y": e_pose[:, 1], "z": e_pose[:, 2], "leg6": e_leg[:, 5]}
    loaded = np.asarray(result.get("tension", np.zeros(len(e_pose)))) > 0.0
    for k, e in cols.items():
        m[f"max_error_{k}_in"] = float(np.max(np.abs(e)))
        m[f"avg_error_{k}_in"] = float(np.mean(np.abs(e)))
    if np.any(loaded):
        for k, e in cols.items():
            m[f"max_error_{k}_loaded_in"] = float(np.max(np.abs(e[loaded])))
            m[f"avg_error_{k}_loaded_in"] = float(np.mean(np.abs(e[loaded])))
    m["max_fk_iterations"] = int(np.max(result["fk_iterations"]))
    m["fk_all_converged"] = bool(np.all(result["fk_converged"] > 0.5))
    if "gap" in result and len(result["gap"]):
        m["max_constraint_gap_m"] = float(np.max(result["gap"]))
    if "kp_gains" in result:
        m["final_kp_diag_mean"] = float(np.mean(np.diagonal(result["kp_gains"][-1])))
        m["final_kd_diag_mean"] = float(np.mean(np.diagonal(result["kd_gains"][-1])))
    return m


def tune_fixed_gains(omegas=(2.0, 4.0, 6.0, 8.0, 10.0), zetas=(0.5, 0.7, 1.0, 1.4, 2.0), *,
                     leg_mass: float | None = None, path=None,
                     criterion: str = "max_error_z_in", tie_tolerance: float = 0.01,
                     preferred_zeta: float = 0.7, **run_kwargs):
    """The fixed-gain tuning procedure: least tracking error on the unloaded vertical path.

    Document 002 tunes :math:`K_p, K_d` "by trial and error ... until the payload motion can
    be completed with the least tracking errors possible under no payload".  We replace the
    trial and error by a grid of closed-loop designs on the nominal leg inertia
    :math:`\\hat m` (``leg_mass``),

    .. math:: K_p = \\hat m\\,\\omega_n^2, \\qquad K_d = 2\\zeta\\omega_n \\hat m,

    simulate the unloaded vertical up-and-down motion for each, and keep the pair with the
    least ``criterion`` (max |z error| by default).  The grid stops at the reference model's
    :math:`\\omega = 10` rad/s (eq. 79), the closed-loop behaviour the paper asks for: with
    ideal sensing and no actuator limits in the model the unloaded error (the sag under the
    platform's own weight — eq. 40 has no gravity term) keeps falling as :math:`K_p` grows,
    so without a bound the "best" gains would be arbitrarily stiff.  For the same reason the
    damping hardly matters (< 0.1 % on the default grid): rows within ``tie_tolerance``
    (relative) of the least error count as ties, broken in favour of the damping closest to
    ``preferred_zeta`` (the reference model's 0.7), then the smaller :math:`K_d`.

    Parameters
    ----------
    omegas, zetas : sequence of float
        Grid of :math:`\\omega_n` [rad/s] and :math:`\\zeta`.
    leg_mass : float, optional
        :math:`\\hat m` [kg], > 0; default :func:`nominal_leg_mass` () (≈ 38.9 kg).
    path : VerticalPath, optional
        Default ``VerticalPath()``.
    criterion : str
        A key of :func:`spbm_metrics` to minimise.
    tie_tolerance : float
        Relative tolerance for ties, >= 0.
    preferred_zeta : float
        Tie-break target damping, > 0.
    **run_kwargs
        Forwarded to :func:`run_spbm` (``payload`` is forced to False).

    Returns
    -------
    kp, kd : float
        The best pair.
    table : list of dict
        One row per grid point: ``omega``, ``zeta``, ``kp``, ``kd`` and the metrics.
    """
    m_hat = nominal_leg_mass() if leg_mass is None else check_positive("leg_mass", leg_mass)
    the_path = VerticalPath() if path is None else path
    run_kwargs = dict(run_kwargs, payload=False, record_gaps=False)
    table = []
    for w, z in itertools.product(omegas, zetas):
        kp, kd = m_hat * w**2, 2.0 * z * w * m_hat
        res = run_spbm("fixed", the_path, kp=kp, kd=kd, **run_kwargs)
        row = dict(omega=float(w), zeta=float(z), kp=float(kp), kd=float(kd))
        row.update(spbm_metrics(res))
        table.append(row)
    check_positive("tie_tolerance", tie_tolerance, allow_zero=True)
    check_positive("preferred_zeta", preferred_zeta)
    least = min(r[criterion] for r in table)
    ties = [r for r in table if r[criterion] <= least * (1.0 + tie_tolerance)]
    best = min(ties, key=lambda r: (abs(r["zeta"] - preferred_zeta), r["kd"]))
    for r in table:
        r["selected"] = r is best
    return best["kp"], best["kd"], table
