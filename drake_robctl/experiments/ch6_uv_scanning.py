r"""Chapter 6 of the Puma report: scanning a known surface with a UV lamp at the wrist.

The lamp sits at the wrist centre (the flange origin, :math:`d_6 = 0`) and lights a square
pyramid of 30° full aperture along :math:`z_6` (:mod:`drake_robctl.planners.uv_scan`).  Two
experiments plan a raster scan at a fixed distance with the lamp normal to the surface and
its footprint inside it, convert it to joint space on one analytic-IK branch, and execute it
in closed loop on the simulated Puma 560 with a joint-space controller of
:mod:`drake_robctl.controllers` tracking the joint trajectory (inverse dynamics by default,
sampled at ``control_period``):

``ch6-uv-scan-plane``
    a rectangular table top seen from above.
``ch6-uv-scan-cylinder``
    the outside of a vertical cylinder, an arc facing the robot.

Coverage is computed on a grid of cell centres of the surface (``grid_u × grid_v`` ≥ 10 000
points) for the planned motion (the exact lamp trajectory sampled at ``coverage_rate`` plus
every segment end) and for the executed one (lamp = flange pose from the forward kinematics
of the simulated joint angles, logged at ``coverage_rate``, plus the final state).  A point
is covered if it is lit at any of those samples; at the default rates the lamp moves less
than 1 mm between samples (``coverage_sample_spacing_max``), against a footprint about
0.1 m wide.  ``distance_error_max`` is the largest difference, over the executed samples,
between the lamp's distance from the surface along its normal and the planned distance;
``normal_error_max`` the largest angle between the lamp axis and the inward surface normal.

``duration`` is the scan duration: all segments share one cruise speed, chosen so the whole
scan takes ``duration`` seconds (a short ``duration`` is a fast scan).
"""

from __future__ import annotations

import math
import time

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from ..controllers.inverse_dynamics import InverseDynamicsController
from ..controllers.pd_gravity import PDGravityController
from ..kinematics import puma560 as kin
from ..planners.sources import JointTrajectorySource
from ..planners.uv_scan import (CylindricalPatch, PlanarPatch, coverage, lamp_surface_errors,
                                plan_cylinder_scan, plan_plane_scan, scan_joint_trajectory)
from ..plants.puma560 import make_puma560_plant, make_uncertain_puma560_plant
from ..simulation import SimulationSettings, simulate
from .common import joint_figure, save_puma_animation
from .registry import Claim, ClaimResult, Experiment, Parameter, get_experiment, register, register_claim
from .schemes import BlockScheme, register_scheme

__all__ = ["surface_from_params", "plan_from_params", "build_uv_scan_diagram", "run_uv_scan",
           "scene_callbacks", "build_uv_scan_scheme", "TILES"]

#: Tiles per side of the animated coverage map.
TILES = 20


def surface_from_params(kind: str, params: dict):
    """The :class:`PlanarPatch` or :class:`CylindricalPatch` of an experiment's parameters."""
    if kind == "plane":
        return PlanarPatch(params["plane_centre"], params["plane_normal"], params["plane_u_axis"],
                           params["plane_length"], params["plane_width"])
    if kind == "cylinder":
        return CylindricalPatch(params["cylinder_axis_point"], params["cylinder_axis"],
                                params["cylinder_reference"], params["cylinder_radius"],
                                params["angle_start"], params["angle_end"], params["cylinder_height"])
    raise ValueError(f"kind must be 'plane' or 'cylinder', got {kind!r}")


def plan_from_params(kind: str, params: dict):
    """``(surface, plan, joint_trajectory)`` of an experiment's parameters."""
    surface = surface_from_params(kind, params)
    planner = plan_plane_scan if kind == "plane" else plan_cylinder_scan
    plan = planner(surface, params["distance"], passes=params["passes"] or None,
                   duration=params["duration"], margin=params["margin"],
                   sample_rate=params["sample_rate"])
    return surface, plan, scan_joint_trajectory(plan, config=params["config"])


def _make_controller(params: dict):
    model = make_puma560_plant() if params["model"] == "nominal" else make_uncertain_puma560_plant()
    period = params["control_period"]
    if params["controller"] == "inverse_dynamics":
        w, z = params["omega"], params["zeta"]
        return InverseDynamicsController(model, w * w, 2.0 * z * w, period=period)
    return PDGravityController(model, np.asarray(params["joint_kp"], float),
                               np.asarray(params["joint_kd"], float), period=period)


def build_uv_scan_diagram(joint_trajectory, params: dict, *, logger: bool = True):
    """Joint trajectory source → joint controller → Puma 560, with a state logger.

    Returns
    -------
    diagram, plant, controller, state_logger
        ``state_logger`` (at ``coverage_rate``) is ``None`` when ``logger`` is False.
    """
    builder = DiagramBuilder()
    plant = builder.AddNamedSystem("puma560", make_puma560_plant())
    source = builder.AddNamedSystem("scan_joint_trajectory", JointTrajectorySource(joint_trajectory))
    controller = builder.AddNamedSystem(params["controller"], _make_controller(params))
    builder.Connect(source.get_output_port_desired_state(), controller.get_input_port_desired_state())
    if params["controller"] == "inverse_dynamics":
        builder.Connect(source.get_output_port_desired_acceleration(),
                        controller.get_input_port_desired_acceleration())
    builder.Connect(plant.get_state_output_port(), controller.get_input_port_estimated_state())
    builder.Connect(controller.get_output_port_actuation(), plant.get_actuation_input_port())
    if logger:
        logger = LogVectorOutput(plant.get_state_output_port(), builder, 1.0 / params["coverage_rate"])
        logger.set_name("log_state")
    else:
        logger = None
    diagram = builder.Build()
    diagram.set_name("uv_scan_closed_loop")
    return diagram, plant, controller, logger


def run_uv_scan(kind: str, params: dict) -> dict:
    """Plan, execute and evaluate one scan; returns arrays and metrics."""
    surface, plan, jtraj = plan_from_params(kind, params)
    diagram, plant, _, logger = build_uv_scan_diagram(jtraj, params)
    context = diagram.CreateDefaultContext()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), jtraj.q[0])
    plant.SetVelocities(plant.GetMyMutableContextFromRoot(context), jtraj.qd[0])
    wall = time.perf_counter()
    simulator = simulate(diagram, plan.scan_duration, context=context,
                         settings=SimulationSettings(max_step=min(1e-2, params["control_period"])))
    wall = time.perf_counter() - wall
    root = simulator.get_context()
    log = logger.FindLog(root)
    t, x = log.sample_times(), log.data().T
    if t[-1] < root.get_time() - 1e-9:
        t = np.append(t, root.get_time())
        x = np.vstack([x, plant.GetPositionsAndVelocities(plant.GetMyContextFromRoot(root))])
    q = x[:, :6]
    grid = surface.grid(params["grid_u"], params["grid_v"])
    planned_poses, planned_t = plan.coverage_samples(params["coverage_rate"])
    planned = coverage(planned_poses, planned_t, grid, plan.half_angle)
    executed_poses = kin.fkine_many(q)
    executed = coverage(executed_poses, t, grid, plan.half_angle)
    dist_err, normal_err = lamp_surface_errors(surface, executed_poses, plan.distance)
    q_des, _, _ = jtraj.sample(t)
    step = np.linalg.norm(np.diff(planned_poses[:, :3, 3], axis=0), axis=1)
    manip = np.array([kin.manipulability(qk) for qk in jtraj.q])
    fp = plan.footprint
    width = fp if kind == "plane" else 2.0 * fp.axial_half_extent_centre
    metrics = {
        "coverage_planned": planned.fraction,
        "coverage_executed": executed.fraction,
        "distance_error_max": float(np.abs(dist_err).max()),
        "normal_error_max": float(normal_err.max()),
        "scan_duration": plan.scan_duration,
        "passes": plan.num_passes,
        "pass_spacing": plan.pass_spacing,
        "max_pass_spacing": plan.max_pass_spacing,
        "footprint_width": float(width),
        "grid_points": grid.num_points,
        "uncovered_points_executed": int(np.count_nonzero(~executed.covered)),
        "max_joint_tracking_error": float(np.abs(q - q_des).max()),
        "min_manipulability": float(manip.min()),
        "max_joint_speed": float(np.abs(jtraj.qd).max()),
        "coverage_sample_spacing_max": float(step.max()),
        "simulation_wall_time_s": wall,
    }
    if kind == "cylinder":
        metrics["footprint_angular_half_extent"] = fp.angular_half_extent
        metrics["footprint_axial_half_extent_edge"] = fp.axial_half_extent_edge
    return {"surface": surface, "plan": plan, "joint_trajectory": jtraj, "grid": grid,
            "planned": planned, "executed": executed, "t": t, "q": q, "qd": x[:, 6:],
            "q_desired": q_des, "distance_error": dist_err, "normal_error": normal_err,
            "executed_poses": executed_poses, "metrics": metrics}


# ------------------------------------------------------------------ figures
def _coverage_maps(ctx, res: dict, kind: str) -> None:
    import matplotlib.pyplot as plt

    grid = res["grid"]
    extent = [grid.u[0], grid.u[-1], grid.v[0], grid.v[-1]]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for ax, (name, cov) in zip(axes, (("planned", res["planned"]), ("executed", res["executed"]))):
        first = np.where(np.isinf(cov.first_lit), np.nan, cov.first_lit).reshape(grid.shape)
        im = ax.imshow(first, origin="lower", extent=extent, aspect="equal", cmap="viridis")
        dark = ~cov.covered.reshape(grid.shape)
        if dark.any():
            vv, uu = np.nonzero(dark)
            ax.plot(grid.u[uu], grid.v[vv], "r.", ms=2, label=f"not covered ({dark.sum()})")
            ax.legend(fontsize=8, loc="upper right")
        ax.set_title(f"{name}: coverage {100 * cov.fraction:.3f} %")
        ax.set_xlabel(grid.labels[0])
        fig.colorbar(im, ax=ax, label="first lit (s)", shrink=0.8)
    axes[0].set_ylabel(grid.labels[1])
    fig.tight_layout()
    ctx.save_figure(fig, "coverage_map", f"Coverage map of the {kind}: time each grid point is first lit "
                    "(planned and executed motion; red: never lit)")
    fig, ax = plt.subplots(figsize=(6, 4.2))
    im = ax.imshow(res["executed"].count.reshape(grid.shape), origin="lower", extent=extent,
                   aspect="equal", cmap="magma")
    fig.colorbar(im, ax=ax, label="samples lit", shrink=0.8)
    ax.set_xlabel(grid.labels[0])
    ax.set_ylabel(grid.labels[1])
    ax.set_title("executed: number of samples each point is lit")
    fig.tight_layout()
    ctx.save_figure(fig, "lit_count", "Number of executed samples lighting each grid point (exposure)")


def _plot(ctx, res: dict, kind: str) -> None:
    import matplotlib.pyplot as plt

    _coverage_maps(ctx, res, kind)
    t = res["t"]
    fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    axes[0].plot(t, res["distance_error"] * 1e3)
    axes[0].set_ylabel("distance error (mm)")
    axes[1].plot(t, np.degrees(res["normal_error"]))
    axes[1].set_ylabel("normal error (deg)")
    axes[1].set_xlabel("time (s)")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].set_title("executed lamp: distance and orientation with respect to the surface")
    fig.tight_layout()
    ctx.save_figure(fig, "lamp_errors", "Executed lamp distance error along the normal and angle from the normal")
    ctx.save_figure(joint_figure(t, [res["q_desired"], res["q"]], title="joint evolution (scan)",
                                 legend=["planned", "executed"]), "joints", "Joint evolution: planned (solid), executed (dashed)")
    fig = plt.figure(figsize=(6, 5))
    ax = fig.add_subplot(projection="3d")
    pts = res["grid"].points[::7]
    ax.scatter(pts[:, 0], pts[:, 1], pts[:, 2], s=1, c="0.6")
    lamp = res["plan"].trajectory.position
    ax.plot(lamp[:, 0], lamp[:, 1], lamp[:, 2], "m-", lw=1.5, label="lamp path")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.legend()
    ax.set_title(f"{kind}: surface grid and planned lamp path")
    ctx.save_figure(fig, "path", "Surface and planned lamp (wrist-centre) path")


# ------------------------------------------------------------------ animation
def _pyramid_mesh(length: float, half_angle: float):
    h = length * math.tan(half_angle)
    vertices = np.array([[0, 0, 0], [h, h, length], [-h, h, length], [-h, -h, length], [h, -h, length]],
                        dtype=float).T
    faces = np.array([[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 1], [1, 3, 2], [1, 4, 3]], dtype=np.int32).T
    return np.asfortranarray(vertices), np.asfortranarray(faces)


def _tiles(surface, kind: str):
    """Poses and sizes of TILES × TILES tiles (row-major over v, u)."""
    poses = []
    if kind == "plane":
        R = RotationMatrix(np.column_stack([surface.u_axis, surface.w_axis, surface.normal]))
        a = (np.arange(TILES) + 0.5) / TILES - 0.5
        for bj in a * surface.width:
            for ai in a * surface.length:
                poses.append(RigidTransform(R, surface.point(ai, bj) + 0.0015 * surface.normal))
        size = (surface.length / TILES * 0.95, surface.width / TILES * 0.95, 0.002)
        return poses, [size] * len(poses)
    phis = surface.angle_start + (np.arange(TILES) + 0.5) / TILES * surface.arc
    hs = (np.arange(TILES) + 0.5) / TILES * surface.height
    chord = 2.0 * surface.radius * math.sin(0.5 * surface.arc / TILES)
    for h in hs:
        for phi in phis:
            R = RotationMatrix(np.column_stack([surface.tangent(phi), surface.axis, surface.radial(phi)]))
            poses.append(RigidTransform(R, surface.point(phi, h, 0.0015)))
    return poses, [(chord * 0.95, surface.height / TILES * 0.95, 0.002)] * len(poses)


def _tile_lit_times(res: dict) -> np.ndarray:
    """Time at which every grid point of each tile has been lit (inf if never), executed motion."""
    grid = res["grid"]
    first = res["executed"].first_lit.reshape(grid.shape)
    nv, nu = grid.shape
    iv = np.minimum((np.arange(nv) * TILES) // nv, TILES - 1)
    iu = np.minimum((np.arange(nu) * TILES) // nu, TILES - 1)
    out = np.full((TILES, TILES), -np.inf)
    np.maximum.at(out, (iv[:, None].repeat(nu, 1), iu[None, :].repeat(nv, 0)), first)
    return out.ravel()


def _surface_mesh(surface, n: int = 48):
    phis = np.linspace(surface.angle_start, surface.angle_end, n)
    bottom = surface.point(phis, np.zeros(n))
    top = surface.point(phis, np.full(n, surface.height))
    vertices = np.vstack([bottom, top]).T
    faces = []
    for i in range(n - 1):
        faces += [[i, i + 1, n + i + 1], [i, n + i + 1, n + i]]
    return np.asfortranarray(vertices), np.asfortranarray(np.array(faces, dtype=np.int32).T)


def scene_callbacks(res: dict, kind: str):
    """``(setup, on_frame)`` for :func:`~drake_robctl.experiments.common.save_puma_animation`.

    ``setup`` adds the surface, ``TILES × TILES`` coloured tiles over it and the lamp pyramid;
    ``on_frame`` moves the pyramid with the flange (forward kinematics of the executed
    joint angles) and makes each tile visible from the time all the grid points under it
    have been lit in the executed motion (it is hidden before; a tile never fully lit stays
    hidden), both as keyframes of the recording (``time_in_recording``).
    """
    from pydrake.geometry import Box, Rgba

    surface, plan = res["surface"], res["plan"]
    t, q = res["t"], res["q"]
    tile_poses, tile_sizes = _tiles(surface, kind)
    tile_times = _tile_lit_times(res)
    lamp_length = plan.distance * (1.0 if kind == "plane" else 1.15)

    def setup(meshcat):
        if kind == "plane":
            R = RotationMatrix(np.column_stack([surface.u_axis, surface.w_axis, surface.normal]))
            meshcat.SetObject("uv/surface", Box(surface.length, surface.width, 0.004), Rgba(0.55, 0.55, 0.6, 1))
            meshcat.SetTransform("uv/surface", RigidTransform(R, surface.centre - 0.002 * surface.normal))
        else:
            v, f = _surface_mesh(surface)
            meshcat.SetTriangleMesh("uv/surface", v, f, Rgba(0.55, 0.55, 0.6, 1))
        for i, (X, size) in enumerate(zip(tile_poses, tile_sizes)):
            meshcat.SetObject(f"uv/tiles/{i}", Box(*size), Rgba(0.35, 0.15, 0.95, 1.0))
            meshcat.SetTransform(f"uv/tiles/{i}", X)
        v, f = _pyramid_mesh(lamp_length, plan.half_angle)
        meshcat.SetTriangleMesh("uv/lamp/pyramid", v, f, Rgba(0.75, 0.45, 1.0, 0.3))

    state = {"last": -np.inf}

    def on_frame(meshcat, tf, k):
        qk = np.array([np.interp(tf + t[0], t, q[:, j]) for j in range(6)])
        meshcat.SetTransform("uv/lamp", RigidTransform(kin.fkine(qk)), time_in_recording=tf)
        if k == 0:
            for i, lit_at in enumerate(tile_times):
                meshcat.SetProperty(f"uv/tiles/{i}", "visible", bool(lit_at <= tf), time_in_recording=tf)
        else:
            for i in np.nonzero((tile_times > state["last"]) & (tile_times <= tf))[0]:
                meshcat.SetProperty(f"uv/tiles/{int(i)}", "visible", True, time_in_recording=tf)
        state["last"] = tf

    return setup, on_frame


def _animate(ctx, res: dict, kind: str) -> None:
    if not ctx.animate:
        return
    setup, on_frame = scene_callbacks(res, kind)
    save_puma_animation(ctx, res["t"], res["q"], setup=setup, on_frame=on_frame)


# ------------------------------------------------------------------ registration
def _experiment_run(kind: str):
    def run(params, ctx):
        res = run_uv_scan(kind, params)
        ctx.save_signals("signals", t=res["t"], q=res["q"], qd=res["qd"], q_desired=res["q_desired"],
                         distance_error=res["distance_error"], normal_error=res["normal_error"],
                         grid_points=res["grid"].points, planned_first_lit=res["planned"].first_lit,
                         executed_first_lit=res["executed"].first_lit,
                         executed_lit_count=res["executed"].count,
                         planned_lamp_poses=res["plan"].trajectory.T)
        if ctx.plots:
            _plot(ctx, res, kind)
        _animate(ctx, res, kind)
        return res["metrics"]
    return run


_COMMON = (
    Parameter("passes", 0, "", "number of passes; 0 = the fewest that leave no gap", low=0),
    Parameter("margin", 0.005, "m", "minimum overlap of adjacent footprints", low=0.0),
    Parameter("config", "auto", "", "IK branch of the scan ('auto': first feasible of run, ruf, ...)",
              choices=("auto", "run", "ruf", "rdn", "rdf", "lun", "luf", "ldn", "ldf")),
    Parameter("sample_rate", 50.0, "Hz", "rate of the planned pose samples converted by IK", low=1.0),
    Parameter("coverage_rate", 100.0, "Hz", "rate of the planned / logged samples used for coverage", low=1.0),
    Parameter("controller", "inverse_dynamics", "", "joint-space controller tracking the scan",
              choices=("inverse_dynamics", "pd_gravity")),
    Parameter("model", "nominal", "", "controller's model of the robot", choices=("nominal", "uncertain")),
    Parameter("omega", 20.0, "rad/s", "inverse dynamics: natural frequency (kp = ω²)", low=1e-6),
    Parameter("zeta", 1.0, "", "inverse dynamics: damping ratio (kd = 2ζω)", low=1e-6),
    Parameter("joint_kp", (1500.0, 1500.0, 1500.0, 100.0, 100.0, 100.0), "N·m/rad", "PD + gravity: kp"),
    Parameter("joint_kd", (150.0, 150.0, 150.0, 6.0, 6.0, 6.0), "N·m·s/rad", "PD + gravity: kd"),
    Parameter("control_period", 1e-3, "s", "sample period of the joint controller", low=1e-5),
)

_PLANE = (
    Parameter("duration", 30.0, "s", "scan duration (simulated time)", low=1e-2),
    Parameter("plane_centre", (0.55, 0.0, -0.35), "m", "centre of the rectangle (a table top)"),
    Parameter("plane_normal", (0.0, 0.0, 1.0), "", "outward normal (the lamp's side)"),
    Parameter("plane_u_axis", (0.0, 1.0, 0.0), "", "direction of the passes (projected on the plane)"),
    Parameter("plane_length", 0.40, "m", "side along the passes", low=1e-3),
    Parameter("plane_width", 0.30, "m", "side across the passes", low=1e-3),
    Parameter("distance", 0.20, "m", "lamp distance from the surface", low=1e-3),
    Parameter("grid_u", 120, "", "coverage grid points along the passes", low=2),
    Parameter("grid_v", 90, "", "coverage grid points across the passes", low=2),
)

_CYLINDER = (
    Parameter("duration", 30.0, "s", "scan duration (simulated time)", low=1e-2),
    Parameter("cylinder_axis_point", (0.70, 0.0, -0.30), "m", "point of the axis at height 0"),
    Parameter("cylinder_axis", (0.0, 0.0, 1.0), "", "axis direction"),
    Parameter("cylinder_reference", (1.0, 0.0, 0.0), "", "direction of angle 0"),
    Parameter("cylinder_radius", 0.15, "m", "radius", low=1e-3),
    Parameter("angle_start", 2.0 * math.pi / 3.0, "rad", "start angle of the arc (from the reference)"),
    Parameter("angle_end", 4.0 * math.pi / 3.0, "rad", "end angle of the arc"),
    Parameter("cylinder_height", 0.30, "m", "height of the patch along the axis", low=1e-3),
    Parameter("distance", 0.15, "m", "lamp distance from the surface", low=1e-3),
    Parameter("grid_u", 110, "", "coverage grid points along the arc", low=2),
    Parameter("grid_v", 100, "", "coverage grid points along the height", low=2),
)

_METRICS = ("coverage_planned", "coverage_executed", "distance_error_max", "normal_error_max",
            "scan_duration")

register(Experiment(
    id="ch6-uv-scan-plane",
    title="UV-lamp raster scan of a planar rectangle at a fixed distance",
    source="001 ch. 6.1",
    description=("Lamp (30° square pyramid along z6 at the wrist centre) normal to a table top at a fixed "
                 "distance, footprint inside the rectangle, boustrophedon passes spaced to leave no "
                 "gap; one IK branch; executed with joint-space control; coverage planned and executed."),
    parameters=_PLANE + _COMMON, run=_experiment_run("plane"), metrics=_METRICS))

register(Experiment(
    id="ch6-uv-scan-cylinder",
    title="UV-lamp scan of a cylindrical patch at a fixed distance",
    source="001 ch. 6",
    description=("Lamp normal to the outside of a vertical cylinder at a fixed distance, circumferential "
                 "passes with the footprint (pyramid ∩ cylinder) inside the patch; one IK branch; executed "
                 "with joint-space control; coverage planned and executed."),
    parameters=_CYLINDER + _COMMON, run=_experiment_run("cylinder"), metrics=_METRICS))


def _scan_claim(kind: str):
    exp = f"ch6-uv-scan-{kind}"

    def evaluate(m):
        r = m[exp]
        return ClaimResult(
            f"planned {100 * r['coverage_planned']:.3f} %, executed {100 * r['coverage_executed']:.3f} %, "
            f"distance error max {1e3 * r['distance_error_max']:.3g} mm, normal error max "
            f"{math.degrees(r['normal_error_max']):.3g}°, scan {r['scan_duration']:.3g} s",
            r["coverage_planned"] >= 1.0 and r["coverage_executed"] >= 0.995
            and r["distance_error_max"] <= 5e-3)
    name = "planar rectangle" if kind == "plane" else "cylindrical patch"
    register_claim(Claim(
        id=exp, source="001 ch. 6",
        text=(f"{name}: the planned scan covers 100 % of the surface, the executed one ≥ 99.5 % "
              "with lamp distance error ≤ 5 mm"),
        paper_value="'ensuring that the whole surface is covered by the UV light'",
        experiments=(exp,), evaluate=evaluate))


_scan_claim("plane")
_scan_claim("cylinder")


def build_uv_scan_scheme():
    """The ``ch6-uv-scan-plane`` closed loop with default parameters (a short scan)."""
    params = get_experiment("ch6-uv-scan-plane").resolve({"duration": 5.0})
    _, _, jtraj = plan_from_params("plane", params)
    return build_uv_scan_diagram(jtraj, params, logger=False)[0]


register_scheme(BlockScheme(
    name="ch6_uv_scan_closed_loop", figure="001 ch. 6",
    title="UV scan: planned lamp trajectory → IK on one branch → joint trajectory source → "
          "inverse dynamics → Puma 560",
    build=build_uv_scan_scheme))
