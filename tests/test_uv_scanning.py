"""UV-lamp scanning (document 001, ch. 6): lamp footprint, coverage, scan planning on a plane
and a cylinder, joint-space execution in closed loop, and the errors a bad request raises."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drake_robctl.experiments import ch6_uv_scanning as ch6
from drake_robctl.experiments.registry import get_experiment
from drake_robctl.experiments.runner import run_experiment
from drake_robctl.kinematics import puma560 as kin
from drake_robctl.planners.cartesian import UnreachablePathError
from drake_robctl.planners.uv_lamp import (LAMP_HALF_ANGLE, CylindricalPatch, PlanarPatch, coverage,
                                           cylinder_footprint, lamp_surface_errors, lit_points,
                                           plane_footprint_side)
from drake_robctl.planners.uv_scan import plan_cylinder_scan, plan_plane_scan, scan_joint_trajectory
from drake_robctl.plants.puma560 import UNCERTAIN_PUMA
from drake_robctl.schemes import simulate_scheme
from drake_robctl.schemes.uv_scan import uv_scan_loop

TAN = math.tan(LAMP_HALF_ANGLE)
TABLE = PlanarPatch(centre=(0.55, 0.0, -0.35), normal=(0, 0, 1), u_axis=(0, 1, 0), length=0.4, width=0.3)
DRUM = CylindricalPatch(axis_point=(0.7, 0.0, -0.3), axis=(0, 0, 1), reference=(1, 0, 0), radius=0.15,
                        angle_start=2 * math.pi / 3, angle_end=4 * math.pi / 3, height=0.3)


def lamp_pose(position, z_axis, x_hint=(1.0, 0.0, 0.0)):
    z = np.asarray(z_axis, float) / np.linalg.norm(z_axis)
    x = np.asarray(x_hint, float) - z * (z @ x_hint)
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    T[:3, 3] = position
    return T


# ---------------------------------------------------------------------- footprint and coverage
def test_single_pose_lights_the_analytic_square_on_a_plane():
    d = 0.2
    plane = PlanarPatch(centre=(0.5, 0.1, -0.3), normal=(0, 0, 1), u_axis=(1, 0, 0), length=0.3, width=0.3)
    grid = plane.grid(300, 300)                                   # 1 mm cells, 90 000 points
    T = lamp_pose(plane.centre + [0.0, 0.0, d], (0, 0, -1))
    lit = lit_points(grid.points, grid.normals, T)
    side = plane_footprint_side(d)
    assert side == pytest.approx(2 * d * TAN)
    # exactly the cell centres inside the square |u|, |w| <= d tan 15°
    inside_1d = np.count_nonzero(np.abs(grid.u) <= d * TAN)
    assert lit.sum() == inside_1d ** 2
    cell = (0.3 / 300) ** 2
    assert lit.sum() * cell == pytest.approx(side**2, rel=2 * 4 * 1e-3 / side)
    # a surface facing away from the lamp is not lit
    back = PlanarPatch(centre=plane.centre, normal=(0, 0, -1), u_axis=(1, 0, 0), length=0.3, width=0.3)
    g = back.grid(50, 50)
    assert not lit_points(g.points, g.normals, T).any()


def test_cylinder_footprint_is_the_pyramid_cylinder_intersection():
    R, d = DRUM.radius, 0.15
    fp = cylinder_footprint(R, d)
    delta = fp.angular_half_extent
    # a pyramid face is tangent-free: it meets the surface where R sin δ = tan α (R + d - R cos δ)
    assert R * math.sin(delta) == pytest.approx(TAN * (R + d - R * math.cos(delta)), rel=1e-12)
    assert fp.axial_half_extent_centre == pytest.approx(d * TAN)
    assert fp.axial_half_extent_edge > fp.axial_half_extent_centre
    # the lit set of one pose on a fine grid has that angular and axial extent
    phi_c, h_c = math.pi, 0.15
    big = CylindricalPatch(DRUM.axis_point, DRUM.axis, DRUM.reference, R, phi_c - 0.6, phi_c + 0.6, 0.3)
    grid = big.grid(1200, 600)
    T = np.eye(4)
    T[:3, :3] = big.lamp_rotation(phi_c)
    T[:3, 3] = big.point(phi_c, h_c, d)
    lit = lit_points(grid.points, grid.normals, T).reshape(grid.shape)
    phi = big.angle_start + grid.u / R
    lit_phi = phi[lit.any(axis=0)]
    cell_phi = 1.2 / 1200
    assert lit_phi.min() == pytest.approx(phi_c - delta, abs=cell_phi)
    assert lit_phi.max() == pytest.approx(phi_c + delta, abs=cell_phi)
    cell_h = 0.3 / 600
    centre_col = np.argmin(np.abs(phi - phi_c))
    heights = grid.v[lit[:, centre_col]]
    assert 0.5 * (heights.max() - heights.min()) == pytest.approx(fp.axial_half_extent_centre, abs=cell_h)
    edge_col = np.nonzero(lit.any(axis=0))[0][0]
    heights = grid.v[lit[:, edge_col]]
    expected = fp.axial_half_extent(phi_c - phi[edge_col])
    assert 0.5 * (heights.max() - heights.min()) == pytest.approx(expected, abs=cell_h)


def test_coverage_counts_and_first_lit_times():
    grid = TABLE.grid(40, 30)
    T0 = lamp_pose(TABLE.centre + [0, 0, 0.2], (0, 0, -1))
    T1 = T0.copy()
    T1[:3, 3] += [0.05, 0.0, 0.0]
    cov = coverage(np.array([T0, T1]), np.array([0.0, 1.0]), grid)
    lit0 = lit_points(grid.points, grid.normals, T0)
    lit1 = lit_points(grid.points, grid.normals, T1)
    np.testing.assert_array_equal(cov.count, lit0.astype(int) + lit1)
    np.testing.assert_array_equal(cov.first_lit[lit0], 0.0)
    assert np.all(cov.first_lit[lit1 & ~lit0] == 1.0)
    assert cov.fraction == pytest.approx(np.count_nonzero(lit0 | lit1) / grid.num_points)


# ---------------------------------------------------------------------- planning
def test_planned_scans_cover_the_whole_plane_and_cylinder():
    for surface, planner, d, shape in ((TABLE, plan_plane_scan, 0.2, (120, 90)),
                                       (DRUM, plan_cylinder_scan, 0.15, (110, 100))):
        plan = planner(surface, d, duration=8.0)
        grid = surface.grid(*shape)
        assert grid.num_points >= 10_000
        poses, t = plan.coverage_samples(100.0)
        assert coverage(poses, t, grid).fraction == 1.0
        assert plan.pass_spacing <= plan.max_pass_spacing
        dist, normal = lamp_surface_errors(surface, plan.trajectory.T, d)
        assert np.abs(dist).max() < 1e-12 and normal.max() < 1e-7
        assert plan.scan_duration == pytest.approx(8.0)


def test_planar_footprint_never_leaves_the_rectangle():
    d = 0.2
    plan = plan_plane_scan(TABLE, d, duration=5.0)
    h = d * TAN
    rel = plan.trajectory.T[:, :3, 3] - TABLE.centre
    a, b = rel @ TABLE.u_axis, rel @ TABLE.w_axis
    assert np.abs(a).max() <= 0.5 * TABLE.length - h + 1e-12
    assert np.abs(b).max() <= 0.5 * TABLE.width - h + 1e-12
    # and it reaches the edges: the outer passes and the pass ends touch them
    assert np.abs(a).max() == pytest.approx(0.5 * TABLE.length - h)
    assert np.abs(b).max() == pytest.approx(0.5 * TABLE.width - h)


def test_too_few_passes_for_the_distance_raise_naming_a_dark_point():
    with pytest.raises(ValueError, match=r"leave a gap.*first point left dark is near \[") as info:
        plan_plane_scan(TABLE, 0.05, passes=3, duration=5.0)
    assert "use at least" in str(info.value)
    with pytest.raises(ValueError, match="larger than the patch"):
        plan_plane_scan(TABLE, 0.7, duration=5.0)
    with pytest.raises(ValueError, match="leave a gap"):
        plan_cylinder_scan(DRUM, 0.05, passes=2, duration=5.0)
    short = CylindricalPatch(DRUM.axis_point, DRUM.axis, DRUM.reference, 0.15, 3.0, 3.5, 0.3)
    with pytest.raises(ValueError, match="shorter than 4 δ_max"):
        plan_cylinder_scan(short, 0.15, duration=5.0)


def test_unreachable_surface_raises_naming_the_first_failing_point():
    far = PlanarPatch(centre=(1.6, 0.0, -0.35), normal=(0, 0, 1), u_axis=(0, 1, 0), length=0.4, width=0.3)
    with pytest.raises(UnreachablePathError, match="sample 0 at t = 0 s, position") as info:
        scan_joint_trajectory(plan_plane_scan(far, 0.2, duration=5.0))
    assert isinstance(info.value, ValueError) and info.value.index == 0
    # a table that runs out of reach: the first poses are fine, the error names the first bad one
    long = PlanarPatch(centre=(0.75, 0.0, -0.35), normal=(0, 0, 1), u_axis=(1, 0, 0), length=0.9, width=0.2)
    plan = plan_plane_scan(long, 0.2, duration=10.0)
    with pytest.raises(UnreachablePathError) as info:
        scan_joint_trajectory(plan, config="ruf")
    err = info.value
    assert err.index > 0
    np.testing.assert_allclose(err.position, plan.trajectory.T[err.index, :3, 3])
    assert f"sample {err.index} " in str(err) and "manipulability" in str(err)
    before = plan.trajectory.T[err.index - 1]
    assert any(kin.classify_configuration(s) == "ruf" for s in kin.ikine_analytic(before))


# ---------------------------------------------------------------------- closed loop
def wires(diagram) -> set[tuple[str, str, str, str]]:
    """The diagram's connections as (source block, output port, destination block, input port)."""
    return {(src.get_name(), src.get_output_port(out).get_name(), dst.get_name(),
             dst.get_input_port(inp).get_name())
            for (dst, inp), (src, out) in diagram.connection_map().items()}


@pytest.mark.parametrize("law", ["inverse_dynamics", "pd_gravity"])
def test_uv_scan_scheme_plays_the_joint_scan_into_the_law_and_the_puma(law):
    jtraj = scan_joint_trajectory(plan_plane_scan(TABLE, 0.2, duration=2.0))
    scheme = uv_scan_loop(jtraj, joint_law=law, kp=400.0, kd=40.0)
    expected = {("joint_trajectory", "desired_state", law, "desired_state"),
                ("puma560", "state", law, "estimated_state"),
                (law, "actuation", "puma560", "actuation"),
                ("puma560", "state", "state_log", "data"),
                ("joint_trajectory", "desired_state", "desired_state_log", "data"),
                (law, "actuation", "actuation_log", "data")}
    if law == "inverse_dynamics":
        expected.add(("joint_trajectory", "desired_acceleration", law, "desired_acceleration"))
    assert wires(scheme.diagram) == expected
    # the robot starts on the scan: position and velocity of its first sample
    plant = scheme.plant
    x0 = plant.GetPositionsAndVelocities(plant.GetMyContextFromRoot(scheme.create_context()))
    np.testing.assert_array_equal(x0, np.concatenate([jtraj.q[0], jtraj.qd[0]]))
    with pytest.raises(ValueError, match="joint_law"):
        uv_scan_loop(jtraj, joint_law="sliding_mode")


def test_uv_scan_on_the_uncertain_model_tracks_worse_than_on_the_exact_one():
    """Continuous inverse dynamics on the exact model makes the error dynamics linear and
    unforced from a zero initial error, so the scan is tracked to the integrator's accuracy; with
    the uncertain link-2 model (+20 % mass, +30 % inertia) a residual error remains."""
    jtraj = scan_joint_trajectory(plan_plane_scan(TABLE, 0.2, duration=2.0))
    errors = []
    for perturbation in (None, UNCERTAIN_PUMA):
        scheme = uv_scan_loop(jtraj, model_perturbation=perturbation, period=None)
        logs = simulate_scheme(scheme, 0.5)
        errors.append(np.abs(logs.state[:, :6] - jtraj.sample(logs.time("state"))[0]).max())
    exact, uncertain = errors
    assert exact < 1e-6 and uncertain > 1e-4


@pytest.mark.parametrize("kind", ["plane", "cylinder"])
def test_executed_scan_covers_the_surface_with_small_distance_error(kind, tmp_path):
    res = run_experiment(f"ch6-uv-scan-{kind}", {"duration": 4.0}, tmp_path, animate=kind == "plane")
    m = res.metrics
    assert m["coverage_planned"] == 1.0
    assert m["coverage_executed"] >= 0.995
    assert m["distance_error_max"] <= 5e-3
    assert m["normal_error_max"] < math.radians(1.0)
    assert m["scan_duration"] == pytest.approx(4.0)
    assert m["grid_points"] >= 10_000
    assert (res.out_dir / "coverage_map.png").exists()
    if kind == "plane":
        assert (res.out_dir / "animation.html").stat().st_size > 100_000


class RecordingMeshcat:
    """Stands in for Meshcat: records what the animation callbacks send."""

    def __init__(self):
        self.objects, self.visible, self.transforms = set(), {}, {}

    def SetObject(self, path, *args):
        self.objects.add(path)

    def SetTriangleMesh(self, path, *args):
        self.objects.add(path)

    def SetTransform(self, path, X, time_in_recording=None):
        self.transforms.setdefault(path, []).append((time_in_recording, X))

    def SetProperty(self, path, prop, value, time_in_recording=None):
        assert prop == "visible"
        self.visible.setdefault(path, []).append((time_in_recording, value))


def test_animation_tiles_turn_on_when_their_area_is_lit():
    params = get_experiment("ch6-uv-scan-plane").resolve({"duration": 3.0})
    run = ch6.study("plane", params)
    setup, on_frame = ch6.scene_callbacks(run)
    mc = RecordingMeshcat()
    setup(mc)
    assert {"uv/surface", "uv/lamp/pyramid"} <= mc.objects
    assert sum(p.startswith("uv/tiles/") for p in mc.objects) == ch6.TILES ** 2
    frames = np.linspace(0.0, 3.0, 61)
    for k, tf in enumerate(frames):
        on_frame(mc, tf, k)
    lit_times = ch6.tile_lit_times(run)
    assert np.isfinite(lit_times).all() and np.count_nonzero(lit_times > 0.0) > 350
    for i in (0, 57, 210, 399):
        events = mc.visible[f"uv/tiles/{i}"]
        assert events[0] == (0.0, bool(lit_times[i] <= 0.0))   # hidden at the start unless lit then
        if lit_times[i] > 0.0:
            on_at = frames[np.searchsorted(frames, lit_times[i])]
            assert events[1:] == [(on_at, True)]               # shown from the first frame after it is lit
    # the pyramid follows the flange
    t_mid = 1.5
    X = dict(mc.transforms["uv/lamp"])[t_mid]
    q_mid = np.array([np.interp(t_mid, run.t, run.q[:, j]) for j in range(6)])
    np.testing.assert_allclose(X.GetAsMatrix4(), kin.fkine(q_mid), atol=1e-12)


def test_a_poorly_tracked_scan_loses_coverage_and_says_so(tmp_path):
    """Soft joint PD + gravity on a fast scan lags the plan: the errors and the coverage show it."""
    res = run_experiment("ch6-uv-scan-plane", {"duration": 2.0, "controller": "pd_gravity",
                                               "joint_kp": (150.0, 150.0, 150.0, 10.0, 10.0, 10.0),
                                               "joint_kd": (30.0, 30.0, 30.0, 1.0, 1.0, 1.0)},
                         tmp_path, animate=False, plots=False)
    m = res.metrics
    assert m["coverage_planned"] == 1.0
    assert m["distance_error_max"] > 5e-3
    assert m["coverage_executed"] < 1.0 and m["uncovered_points_executed"] > 0


def test_uv_experiments_default_to_full_length():
    for kind in ("plane", "cylinder"):
        assert get_experiment(f"ch6-uv-scan-{kind}").defaults()["duration"] >= 20.0
