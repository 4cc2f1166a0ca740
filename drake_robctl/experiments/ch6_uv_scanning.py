r"""Chapter 6 of the Puma report: scanning a known surface with a UV lamp at the wrist.

The lamp sits at the wrist centre (the flange origin, :math:`d_6 = 0`) and lights a square
pyramid of 30° full aperture along :math:`z_6` (:mod:`drake_robctl.planners.uv_scan`).  Two
experiments plan a raster scan at a fixed distance with the lamp normal to the surface and
its footprint inside it, convert it to joint space on one analytic-IK branch, and execute it
in closed loop on the simulated Puma 560 with a joint-space controller tracking the joint
trajectory (inverse dynamics by default, sampled at ``control_period``;
:func:`~drake_robctl.schemes.uv_scan.uv_scan_loop`):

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
from dataclasses import dataclass
from functools import partial

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from ..kinematics import puma560 as kin
from ..planners.uv_lamp import (Coverage, CylindricalPatch, PlanarPatch, SurfaceGrid, coverage,
                                lamp_surface_errors)
from ..planners.uv_scan import UVScanPlan, plan_cylinder_scan, plan_plane_scan, scan_joint_trajectory
from ..planners.trajectory import JointTrajectory
from ..plants.puma560 import UNCERTAIN_PUMA
from ..schemes import Scheme, simulate_scheme
from ..schemes import joint_via_ik as ik_scheme
from ..schemes import uv_scan as uv
from ..simulation import SimulationSettings
from .common import joint_figure, save_puma_animation
from .registry import (MAX_GRID_POINTS, MAX_RATE, MAX_SIMULATED_TIME, Claim, ClaimResult,
                       Parameter, register_claim)
from .skeleton import define_experiment

__all__ = ["KINDS", "TILES", "UVScanRun", "surface_from_params", "plan_from_params", "study",
           "measure", "scene_callbacks", "tile_lit_times"]

#: The two surfaces, in the order of the experiments.
KINDS: tuple[str, ...] = ("plane", "cylinder")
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
    raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")


def plan_from_params(kind: str, params: dict):
    """``(surface, plan, joint_trajectory)`` of an experiment's parameters."""
    surface = surface_from_params(kind, params)
    planner = plan_plane_scan if kind == "plane" else plan_cylinder_scan
    plan = planner(surface, params["distance"], passes=params["passes"] or None,
                   duration=params["duration"], margin=params["margin"],
                   sample_rate=params["sample_rate"])
    return surface, plan, scan_joint_trajectory(plan, config=params["config"])


@dataclass
class UVScanRun:
    """What a chapter-6 study computed.

    Attributes
    ----------
    kind : str
        ``"plane"`` or ``"cylinder"``.
    surface : PlanarPatch or CylindricalPatch
    plan : UVScanPlan
        The planned lamp trajectory.
    joint_trajectory : JointTrajectory
        The plan in joint space (one IK branch).
    scheme : Scheme
        The simulated closed loop.
    wall_time : float
        Wall time of the simulation (s).
    t : (N,) ndarray
        Executed samples (the state scope at ``coverage_rate``, plus the final state).
    q, qd, q_desired : (N, 6) ndarray
    grid : SurfaceGrid
        Coverage grid of cell centres.
    planned, executed : Coverage
    planned_poses : (M, 4, 4) ndarray
        Lamp poses of the planned samples (at ``coverage_rate``, plus every segment end).
    executed_poses : (N, 4, 4) ndarray
        Lamp (flange) poses of the executed samples.
    distance_error, normal_error : (N,) ndarray
        Lamp distance from the surface minus the planned distance (m), angle between the lamp
        axis and the inward normal (rad).
    """

    kind: str
    surface: object
    plan: UVScanPlan
    joint_trajectory: JointTrajectory
    scheme: Scheme
    wall_time: float
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    q_desired: np.ndarray
    grid: SurfaceGrid
    planned: Coverage
    executed: Coverage
    planned_poses: np.ndarray
    executed_poses: np.ndarray
    distance_error: np.ndarray
    normal_error: np.ndarray


def study(kind: str, params: dict) -> UVScanRun:
    """Plan the scan, execute it in closed loop (:func:`~drake_robctl.schemes.uv_scan.uv_scan_loop`)
    and compute the planned and executed coverage."""
    surface, plan, jtraj = plan_from_params(kind, params)
    law = params["controller"]
    if law == "inverse_dynamics":
        w, z = params["omega"], params["zeta"]
        kp, kd = w * w, 2.0 * z * w
    else:
        kp, kd = params["joint_kp"], params["joint_kd"]
    scheme = uv.uv_scan_loop(
        jtraj, joint_law=law, kp=kp, kd=kd, period=params["control_period"],
        model_perturbation=UNCERTAIN_PUMA if params["model"] == "uncertain" else None,
        log_period=1.0 / params["coverage_rate"])
    wall = time.perf_counter()
    logs = simulate_scheme(scheme, plan.scan_duration,
                           settings=SimulationSettings(max_step=min(1e-2, params["control_period"])))
    wall = time.perf_counter() - wall
    root, plant = logs.context, scheme.plant
    t, x = logs.time("state"), logs["state"]
    if t[-1] < root.get_time() - 1e-9:
        t = np.append(t, root.get_time())
        x = np.vstack([x, plant.GetPositionsAndVelocities(plant.GetMyContextFromRoot(root))])
    q = x[:, :6]
    grid = surface.grid(params["grid_u"], params["grid_v"])
    planned_poses, planned_t = plan.coverage_samples(params["coverage_rate"])
    executed_poses = kin.fkine_many(q)
    dist_err, normal_err = lamp_surface_errors(surface, executed_poses, plan.distance)
    return UVScanRun(kind, surface, plan, jtraj, scheme, wall, t, q, x[:, 6:], jtraj.sample(t)[0],
                     grid, coverage(planned_poses, planned_t, grid, plan.half_angle),
                     coverage(executed_poses, t, grid, plan.half_angle), planned_poses,
                     executed_poses, dist_err, normal_err)


def measure(run: UVScanRun, params: dict) -> dict:
    """Coverage (planned, executed), lamp errors, the plan's figures and the tracking error."""
    plan, jtraj = run.plan, run.joint_trajectory
    step = np.linalg.norm(np.diff(run.planned_poses[:, :3, 3], axis=0), axis=1)
    manip = np.array([kin.manipulability(qk) for qk in jtraj.q])
    fp = plan.footprint
    width = fp if run.kind == "plane" else 2.0 * fp.axial_half_extent_centre
    metrics = {
        "coverage_planned": run.planned.fraction,
        "coverage_executed": run.executed.fraction,
        "distance_error_max": float(np.abs(run.distance_error).max()),
        "normal_error_max": float(run.normal_error.max()),
        "scan_duration": plan.scan_duration,
        "passes": plan.num_passes,
        "pass_spacing": plan.pass_spacing,
        "max_pass_spacing": plan.max_pass_spacing,
        "footprint_width": float(width),
        "grid_points": run.grid.num_points,
        "uncovered_points_executed": int(np.count_nonzero(~run.executed.covered)),
        "max_joint_tracking_error": float(np.abs(run.q - run.q_desired).max()),
        "min_manipulability": float(manip.min()),
        "max_joint_speed": float(np.abs(jtraj.qd).max()),
        "coverage_sample_spacing_max": float(step.max()),
        "simulation_wall_time_s": run.wall_time,
    }
    if run.kind == "cylinder":
        metrics["footprint_angular_half_extent"] = fp.angular_half_extent
        metrics["footprint_axial_half_extent_edge"] = fp.axial_half_extent_edge
    return metrics


# ------------------------------------------------------------------ figures
def _coverage_maps(ctx, run: UVScanRun, kind: str) -> None:
    import matplotlib.pyplot as plt

    grid = run.grid
    extent = [grid.u[0], grid.u[-1], grid.v[0], grid.v[-1]]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for ax, (name, cov) in zip(axes, (("planned", run.planned), ("executed", run.executed))):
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
    im = ax.imshow(run.executed.count.reshape(grid.shape), origin="lower", extent=extent,
                   aspect="equal", cmap="magma")
    fig.colorbar(im, ax=ax, label="samples lit", shrink=0.8)
    ax.set_xlabel(grid.labels[0])
    ax.set_ylabel(grid.labels[1])
    ax.set_title("executed: number of samples each point is lit")
    fig.tight_layout()
    ctx.save_figure(fig, "lit_count", "Number of executed samples lighting each grid point (exposure)")


def figures(run: UVScanRun, params: dict, ctx) -> None:
    """Coverage maps, exposure, lamp errors, joints and the planned path."""
    import matplotlib.pyplot as plt

    kind = run.kind
    _coverage_maps(ctx, run, kind)
    t = run.t
    fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    axes[0].plot(t, run.distance_error * 1e3)
    axes[0].set_ylabel("distance error (mm)")
    axes[1].plot(t, np.degrees(run.normal_error))
    axes[1].set_ylabel("normal error (deg)")
    axes[1].set_xlabel("time (s)")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].set_title("executed lamp: distance and orientation with respect to the surface")
    fig.tight_layout()
    ctx.save_figure(fig, "lamp_errors", "Executed lamp distance error along the normal and angle from the normal")
    ctx.save_figure(joint_figure(t, [run.q_desired, run.q], title="joint evolution (scan)",
                                 legend=["planned", "executed"]), "joints", "Joint evolution: planned (solid), executed (dashed)")
    fig = plt.figure(figsize=(6, 5))
    ax = fig.add_subplot(projection="3d")
    pts = run.grid.points[::7]
    ax.scatter(pts[:, 0], pts[:, 1], pts[:, 2], s=1, c="0.6")
    lamp = run.plan.trajectory.position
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


def tile_lit_times(run: UVScanRun) -> np.ndarray:
    """Time at which every grid point of each tile has been lit (inf if never), executed motion."""
    grid = run.grid
    first = run.executed.first_lit.reshape(grid.shape)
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


def scene_callbacks(run: UVScanRun):
    """``(setup, on_frame)`` for :func:`~drake_robctl.experiments.common.save_puma_animation`.

    ``setup`` adds the surface, ``TILES × TILES`` coloured tiles over it and the lamp pyramid;
    ``on_frame`` moves the pyramid with the flange (forward kinematics of the executed
    joint angles) and makes each tile visible from the time all the grid points under it
    have been lit in the executed motion (it is hidden before; a tile never fully lit stays
    hidden), both as keyframes of the recording (``time_in_recording``).
    """
    from pydrake.geometry import Box, Rgba

    kind, surface, plan = run.kind, run.surface, run.plan
    t, q = run.t, run.q
    tile_poses, tile_sizes = _tiles(surface, kind)
    tile_times = tile_lit_times(run)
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


def record(run: UVScanRun, params: dict, ctx) -> None:
    """The logged signals (``signals.npz``) and the Meshcat animation of the scan."""
    ctx.save_signals("signals", t=run.t, q=run.q, qd=run.qd, q_desired=run.q_desired,
                     distance_error=run.distance_error, normal_error=run.normal_error,
                     grid_points=run.grid.points, planned_first_lit=run.planned.first_lit,
                     executed_first_lit=run.executed.first_lit, executed_lit_count=run.executed.count,
                     planned_lamp_poses=run.plan.trajectory.T)
    if not ctx.animate:
        return
    setup, on_frame = scene_callbacks(run)
    save_puma_animation(ctx, run.t, run.q, setup=setup, on_frame=on_frame)


# ------------------------------------------------------------------ parameters and registration
def _floats(values) -> tuple[float, ...]:
    return tuple(float(v) for v in values)


_TABLE, _DRUM = uv.TABLE, uv.DRUM
_COMMON = (
    Parameter("passes", 0, "", "number of passes; 0 = the fewest that leave no gap",
              low=0, high=MAX_GRID_POINTS),
    Parameter("margin", uv.MARGIN, "m", "minimum overlap of adjacent footprints", low=0.0),
    Parameter("config", "auto", "", "IK branch of the scan ('auto': first feasible of run, ruf, ...)",
              choices=("auto", "run", "ruf", "rdn", "rdf", "lun", "luf", "ldn", "ldf")),
    Parameter("sample_rate", uv.SAMPLE_RATE, "Hz", "rate of the planned pose samples converted by IK",
              low=1.0, high=MAX_RATE),
    Parameter("coverage_rate", uv.COVERAGE_RATE, "Hz", "rate of the planned / logged samples used for coverage",
              low=1.0, high=MAX_RATE),
    Parameter("controller", "inverse_dynamics", "", "joint-space controller tracking the scan",
              choices=("inverse_dynamics", "pd_gravity")),
    Parameter("model", "nominal", "", "controller's model of the robot", choices=("nominal", "uncertain")),
    Parameter("omega", uv.OMEGA, "rad/s", "inverse dynamics: natural frequency (kp = ω²)", low=1e-6),
    Parameter("zeta", uv.ZETA, "", "inverse dynamics: damping ratio (kd = 2ζω)", low=1e-6),
    Parameter("joint_kp", ik_scheme.JOINT_KP, "N·m/rad", "PD + gravity: kp"),
    Parameter("joint_kd", ik_scheme.JOINT_KD, "N·m·s/rad", "PD + gravity: kd"),
    Parameter("control_period", uv.CONTROL_PERIOD, "s", "sample period of the joint controller", low=1e-5),
)

_PLANE = (
    Parameter("duration", 30.0, "s", "scan duration (simulated time)",
              low=1e-2, high=MAX_SIMULATED_TIME),
    Parameter("plane_centre", _floats(_TABLE.centre), "m", "centre of the rectangle (a table top)"),
    Parameter("plane_normal", _floats(_TABLE.normal), "", "outward normal (the lamp's side)"),
    Parameter("plane_u_axis", _floats(_TABLE.u_axis), "", "direction of the passes (projected on the plane)"),
    Parameter("plane_length", _TABLE.length, "m", "side along the passes", low=1e-3),
    Parameter("plane_width", _TABLE.width, "m", "side across the passes", low=1e-3),
    Parameter("distance", uv.TABLE_DISTANCE, "m", "lamp distance from the surface", low=1e-3),
    Parameter("grid_u", 120, "", "coverage grid points along the passes",
              low=2, high=MAX_GRID_POINTS),
    Parameter("grid_v", 90, "", "coverage grid points across the passes",
              low=2, high=MAX_GRID_POINTS),
)

_CYLINDER = (
    Parameter("duration", 30.0, "s", "scan duration (simulated time)",
              low=1e-2, high=MAX_SIMULATED_TIME),
    Parameter("cylinder_axis_point", _floats(_DRUM.axis_point), "m", "point of the axis at height 0"),
    Parameter("cylinder_axis", _floats(_DRUM.axis), "", "axis direction"),
    Parameter("cylinder_reference", _floats(_DRUM.reference), "", "direction of angle 0"),
    Parameter("cylinder_radius", _DRUM.radius, "m", "radius", low=1e-3),
    Parameter("angle_start", _DRUM.angle_start, "rad", "start angle of the arc (from the reference)"),
    Parameter("angle_end", _DRUM.angle_end, "rad", "end angle of the arc"),
    Parameter("cylinder_height", _DRUM.height, "m", "height of the patch along the axis", low=1e-3),
    Parameter("distance", uv.DRUM_DISTANCE, "m", "lamp distance from the surface", low=1e-3),
    Parameter("grid_u", 110, "", "coverage grid points along the arc", low=2, high=MAX_GRID_POINTS),
    Parameter("grid_v", 100, "", "coverage grid points along the height",
              low=2, high=MAX_GRID_POINTS),
)

_METRICS = ("coverage_planned", "coverage_executed", "distance_error_max", "normal_error_max",
            "scan_duration")
_METRIC_UNITS = {"distance_error_max": "m", "normal_error_max": "rad", "scan_duration": "s",
                 "pass_spacing": "m", "max_pass_spacing": "m", "footprint_width": "m",
                 "max_joint_tracking_error": "rad", "max_joint_speed": "rad/s",
                 "coverage_sample_spacing_max": "m", "simulation_wall_time_s": "s"}

define_experiment(
    id="ch6-uv-scan-plane",
    title="UV-lamp raster scan of a planar rectangle at a fixed distance",
    source="001 ch. 6.1",
    description=("Lamp (30° square pyramid along z6 at the wrist centre) normal to a table top at a fixed "
                 "distance, footprint inside the rectangle, boustrophedon passes spaced to leave no "
                 "gap; one IK branch; executed with joint-space control; coverage planned and executed."),
    parameters=_PLANE + _COMMON, study=partial(study, "plane"), measure=measure, figures=figures,
    record=record, metrics=_METRICS, schemes=("ch6_uv_scan_closed_loop",),
    metric_units=_METRIC_UNITS)

define_experiment(
    id="ch6-uv-scan-cylinder",
    title="UV-lamp scan of a cylindrical patch at a fixed distance",
    source="001 ch. 6",
    description=("Lamp normal to the outside of a vertical cylinder at a fixed distance, circumferential "
                 "passes with the footprint (pyramid ∩ cylinder) inside the patch; one IK branch; executed "
                 "with joint-space control; coverage planned and executed."),
    parameters=_CYLINDER + _COMMON, study=partial(study, "cylinder"), measure=measure, figures=figures,
    record=record, metrics=_METRICS, schemes=("ch6_uv_scan_closed_loop",),
    metric_units=_METRIC_UNITS)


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

