"""SPBM kinematics (document 002 §3): geometry, closed-form IK, Newton-Raphson FK, modified
Jacobian, paths."""

import numpy as np
import pytest
from pydrake.math import RollPitchYaw

from drake_robctl.kinematics.stewart_ik_system import StewartInverseKinematicsSystem
from drake_robctl.kinematics.stewart import (
    INCH, SPBM_GEOMETRY, StewartGeometry, angular_velocity,
    forward_kinematics, fk_residual_and_jacobian, generalized_force_from_wrench,
    inverse_kinematics, leg_accelerations, leg_forces_for_generalized_force, leg_rates,
    leg_vectors, modified_jacobian, modified_jacobian_inverse, pose_from_inches,
    pose_in_inches, rotation_matrix)
from drake_robctl.planners.stewart_paths import (CirclePath, VerticalPath, make_leg_source,
                                                 make_pose_source, sample_path)

HOME = pose_from_inches([0.0, 0.0, 17.0, 0.0, 0.0, 0.0])


def random_poses(rng, n, xy_in=3.0, z_in=(14.0, 20.0), ang_deg=10.0):
    """Uniform poses in a box of the SPBM workspace (inches / degrees bounds)."""
    p = np.column_stack([rng.uniform(-xy_in, xy_in, n), rng.uniform(-xy_in, xy_in, n),
                         rng.uniform(*z_in, n), rng.uniform(-ang_deg, ang_deg, (n, 3))])
    return pose_from_inches(p)


def same_pose(a, b, tol):
    """Same position and same orientation matrix (angles may differ by equivalent triples)."""
    return (np.abs(a[:3] - b[:3]).max() < tol
            and np.abs(rotation_matrix(a[3:]) - rotation_matrix(b[3:])).max() < tol)


# ----------------------------------------------------------------------------- geometry
def test_attachment_angles_follow_eqs_1_and_2():
    g = SPBM_GEOMETRY
    np.testing.assert_allclose(np.rad2deg(g.base_angles), [52, 68, 172, 188, 292, 308],
                               atol=1e-12)
    np.testing.assert_allclose(np.rad2deg(g.payload_angles),
                               [10.4, 109.6, 130.4, 229.6, 250.4, 349.6], atol=1e-12)
    assert g.payload_radius_in == pytest.approx(10.441)
    assert g.base_radius_in == pytest.approx(13.838)
    for pts, r in ((g.base_points, g.base_radius), (g.payload_points, g.payload_radius)):
        np.testing.assert_allclose(np.linalg.norm(pts, axis=1), r, rtol=1e-14)
        # x axis perpendicular to the line P1-P6 (B1-B6): the two points mirror about x
        np.testing.assert_allclose(pts[0, 0], pts[5, 0], atol=1e-14)
        np.testing.assert_allclose(pts[0, 1], -pts[5, 1], atol=1e-14)
        assert np.all(pts[:, 2] == 0.0)


@pytest.mark.parametrize("kwargs, name", [
    (dict(payload_radius=-0.1), "payload_radius"),
    (dict(base_radius=0.0), "base_radius"),
    (dict(payload_angle=0.0), "payload_angle"),
    (dict(base_angle=np.deg2rad(120.0)), "base_angle"),
])
def test_geometry_rejects_invalid_parameters(kwargs, name):
    with pytest.raises(ValueError, match=name):
        StewartGeometry(**kwargs)


def test_geometry_from_inches_equals_si_defaults():
    g = StewartGeometry.from_inches()
    np.testing.assert_allclose(g.base_points, SPBM_GEOMETRY.base_points, rtol=1e-15)
    np.testing.assert_allclose(g.payload_points, SPBM_GEOMETRY.payload_points, rtol=1e-15)


def test_pose_unit_conversions_round_trip():
    p_in = np.array([1.0, -2.0, 17.0, 5.0, -3.0, 2.0])
    np.testing.assert_allclose(pose_in_inches(pose_from_inches(p_in)), p_in, rtol=1e-15)
    assert pose_from_inches(p_in)[2] == pytest.approx(17.0 * 0.0254)


# ------------------------------------------------------------------------ orientation
def test_rotation_matrix_is_eq17_zyx_about_fixed_base_axes():
    rng = np.random.default_rng(1)
    for ang in rng.uniform(-np.pi, np.pi, (20, 3)):
        al, be, ga = ang
        R = rotation_matrix(ang)
        # eq. (17): first gamma about x_B, then beta about y_B, then alpha about z_B
        np.testing.assert_allclose(R, RollPitchYaw(ga, be, al).ToRotationMatrix().matrix(),
                                   atol=1e-14)
        assert R[2, 0] == pytest.approx(-np.sin(be))
        assert R[2, 1] == pytest.approx(np.cos(be) * np.sin(ga))


def test_angular_velocity_matches_finite_difference_of_rotation():
    rng = np.random.default_rng(2)
    ang, rate = rng.uniform(-0.5, 0.5, 3), rng.uniform(-1, 1, 3)
    h = 1e-6
    Rd = (rotation_matrix(ang + h * rate) - rotation_matrix(ang - h * rate)) / (2 * h)
    W = Rd @ rotation_matrix(ang).T
    np.testing.assert_allclose([W[2, 1], W[0, 2], W[1, 0]], angular_velocity(ang, rate),
                               atol=1e-8)


# ----------------------------------------------------------------------------- IK / FK
def test_closed_form_ik_eq16_equals_leg_vector_norms():
    poses = random_poses(np.random.default_rng(3), 100, ang_deg=30.0)
    np.testing.assert_allclose(inverse_kinematics(poses),
                               np.linalg.norm(leg_vectors(poses), axis=-1), rtol=1e-13)
    # home pose: all legs equal by symmetry; about 19.4 in at z = 17 in
    l = inverse_kinematics(HOME)
    np.testing.assert_allclose(l, l[0], rtol=1e-14)
    assert l[0] / INCH == pytest.approx(np.hypot(17.0, 9.187), abs=0.01)


def test_fk_recovers_ik_at_200_random_workspace_poses():
    poses = random_poses(np.random.default_rng(4), 200)
    worst, iters = 0.0, []
    for a in poses:
        res = forward_kinematics(inverse_kinematics(a), HOME)
        assert res.converged
        worst = max(worst, np.abs(res.pose - a).max())
        iters.append(res.iterations)
    print(f"FK from the home guess: worst pose error {worst:.2e}, iterations max "
          f"{max(iters)}, mean {np.mean(iters):.2f}")
    assert worst < 1e-9


def test_fk_residual_jacobian_eqs_24_29_match_finite_differences():
    rng = np.random.default_rng(5)
    for a in random_poses(rng, 10, ang_deg=30.0):
        l = inverse_kinematics(a) + rng.uniform(-0.01, 0.01, 6)
        f, A = fk_residual_and_jacobian(a, l)
        np.testing.assert_allclose(f, np.sum(leg_vectors(a) ** 2, axis=1) - l**2, atol=1e-15)
        h = 1e-6
        An = np.column_stack([(fk_residual_and_jacobian(a + h * e, l)[0]
                               - fk_residual_and_jacobian(a - h * e, l)[0]) / (2 * h)
                              for e in np.eye(6)])
        np.testing.assert_allclose(A, An, atol=1e-9)


def test_modified_jacobian_inverse_eq38_matches_finite_differences_of_ik():
    for a in random_poses(np.random.default_rng(6), 10, ang_deg=20.0):
        h = 1e-6
        Kn = np.column_stack([(inverse_kinematics(a + h * e) - inverse_kinematics(a - h * e))
                              / (2 * h) for e in np.eye(6)])
        K = modified_jacobian_inverse(a)
        np.testing.assert_allclose(K, Kn, atol=1e-9)
        np.testing.assert_allclose(modified_jacobian(a) @ K, np.eye(6), atol=1e-10)


def test_leg_rates_and_accelerations_are_time_derivatives_of_ik():
    rng = np.random.default_rng(7)
    a = random_poses(rng, 1, ang_deg=20.0)[0]
    ad, add = rng.uniform(-0.1, 0.1, 6), rng.uniform(-0.5, 0.5, 6)

    def traj(t):
        return a + ad * t + 0.5 * add * t * t, ad + add * t

    h = 1e-5
    np.testing.assert_allclose(leg_rates(a, ad), modified_jacobian_inverse(a) @ ad, atol=1e-15)
    l_fd = (inverse_kinematics(traj(h)[0]) - inverse_kinematics(traj(-h)[0])) / (2 * h)
    np.testing.assert_allclose(leg_rates(a, ad), l_fd, atol=1e-9)
    ld_fd = (leg_rates(*traj(h)) - leg_rates(*traj(-h))) / (2 * h)
    np.testing.assert_allclose(leg_accelerations(a, ad, add), ld_fd, atol=1e-8)


def test_fk_from_random_guesses_in_workspace_measured_convergence_rate():
    """The paper: "any nonzero initial guess within the reachable workspace ... will make
    the algorithm converge".  Measured here on random (target, guess) pairs."""
    rng = np.random.default_rng(8)
    rates = {}
    for ang in (10.0, 30.0):
        targets = random_poses(rng, 300, ang_deg=ang)
        guesses = random_poses(rng, 300, ang_deg=ang)
        conv = right = 0
        iters = []
        for a, g in zip(targets, guesses):
            res = forward_kinematics(inverse_kinematics(a), g)
            conv += res.converged
            if res.converged and same_pose(res.pose, a, 1e-9):
                right += 1
                iters.append(res.iterations)
        rates[ang] = (conv / 300, right / 300, max(iters))
    print("FK from random guesses (box ±3 in, 14-20 in, ±ang): "
          + ", ".join(f"±{k:.0f}°: converged {v[0]:.3f}, to the true pose {v[1]:.3f}, "
                      f"max iterations {v[2]}" for k, v in rates.items()))
    assert rates[10.0][1] == 1.0          # measured: every pair converges to the true pose
    assert rates[10.0][2] <= 8
    assert 0.9 < rates[30.0][1] < 1.0     # measured ~0.98: not every guess works at ±30°


def test_fk_guess_on_the_mirror_side_converges_to_the_mirror_assembly():
    """A nonzero guess *outside* the workspace (z < 0, above the base plane) finds the
    mirror-image assembly mode, which has the same leg lengths."""
    l = inverse_kinematics(HOME)
    res = forward_kinematics(l, HOME * np.array([1, 1, -1, 1, 1, 1]))
    assert res.converged
    assert res.pose[2] == pytest.approx(-HOME[2], abs=1e-12)
    np.testing.assert_allclose(inverse_kinematics(res.pose), l, atol=1e-12)


def test_fk_reports_non_convergence_within_iteration_cap():
    l = inverse_kinematics(random_poses(np.random.default_rng(9), 1, ang_deg=10.0)[0])
    res = forward_kinematics(l, HOME, max_iter=1)
    assert not res.converged and res.iterations == 1 and res.residual > 1e-12
    with pytest.raises(ValueError, match="max_iter"):
        forward_kinematics(l, HOME, max_iter=0)
    with pytest.raises(ValueError, match="lengths"):
        forward_kinematics(-l, HOME)


@pytest.mark.parametrize("path", [VerticalPath(), CirclePath()], ids=["vertical", "circle"])
def test_warm_started_fk_converges_within_4_iterations_along_paths(path):
    """Warm start from the previous sample, at the observer rate (1 ms)."""
    s = sample_path(path, dt=1e-3)
    guess = s.pose[0]
    iters, worst = [], 0.0
    for a, l in zip(s.pose, s.lengths):
        res = forward_kinematics(l, guess)
        assert res.converged
        iters.append(res.iterations)
        worst = max(worst, np.abs(res.pose - a).max())
        guess = res.pose
    print(f"{type(path).__name__}: {len(iters)} samples, iterations max {max(iters)}, "
          f"mean {np.mean(iters):.2f}, worst error {worst:.1e}")
    assert max(iters) <= 4
    assert worst < 1e-10


# ------------------------------------------------------------------------- statics
def test_leg_forces_from_modified_jacobian_satisfy_virtual_work():
    rng = np.random.default_rng(10)
    a = random_poses(rng, 1, ang_deg=10.0)[0]
    F, r = rng.normal(size=3) * 50.0, rng.normal(size=3) * 0.05
    w = generalized_force_from_wrench(a, F, r)
    tau = leg_forces_for_generalized_force(a, w)
    # virtual work of legs + load vanishes for any virtual displacement
    for da in rng.normal(size=(5, 6)) * 1e-6:
        h = 1.0
        dl = modified_jacobian_inverse(a) @ da * h
        R = rotation_matrix(a[3:])
        dp = da[:3] + np.cross(angular_velocity(a[3:], da[3:]), R @ r)
        assert tau @ dl + F @ dp == pytest.approx(0.0, abs=1e-12)
    # a downward load through the platform centre is carried by legs in tension
    tau_z = leg_forces_for_generalized_force(HOME, generalized_force_from_wrench(
        HOME, [0, 0, 100.0]))
    assert np.all(tau_z < 0)
    np.testing.assert_allclose(tau_z.sum() * HOME[2] / inverse_kinematics(HOME)[0], -100.0,
                               rtol=1e-12)


# ----------------------------------------------------------------------- IK system
def test_inverse_kinematics_system_outputs_lengths_and_rates():
    sys = StewartInverseKinematicsSystem()
    ctx = sys.CreateDefaultContext()
    rng = np.random.default_rng(11)
    a = random_poses(rng, 1, ang_deg=15.0)[0]
    ad = rng.uniform(-0.05, 0.05, 6)
    sys.get_input_port_desired_pose_state().FixValue(ctx, np.concatenate([a, ad]))
    out = sys.get_output_port_desired_leg_state().Eval(ctx)
    np.testing.assert_allclose(out[:6], inverse_kinematics(a), atol=1e-15)
    np.testing.assert_allclose(out[6:], modified_jacobian_inverse(a) @ ad, atol=1e-14)
    with pytest.raises(ValueError, match="geometry"):
        StewartInverseKinematicsSystem(geometry="spbm")


# ---------------------------------------------------------------------------- paths
def test_vertical_path_parabolic_blends_eqs_81_83():
    p = VerticalPath()
    T = p.travel_time
    assert T == pytest.approx(6 * 5.2 / (5 * 0.4))          # 15.6 s
    assert p.acceleration == pytest.approx(6 * 0.4 * INCH / T)
    t = np.array([0.0, T / 6, T / 2, 5 * T / 6, T, T + p.dwell / 2])
    pose, rate, acc = p.evaluate(t)
    np.testing.assert_allclose(pose[:, 2] / INCH,
                               [19.7, 19.7 - 0.4 * T / 12, 17.1, 14.5 + 0.4 * T / 12, 14.5,
                                14.5], atol=1e-12)
    np.testing.assert_allclose(rate[2:4, 2] / INCH, [-0.4, -0.4], atol=1e-12)   # up = -z
    assert acc[0, 2] == pytest.approx(-p.acceleration)
    back, back_rate, _ = p.evaluate(T + p.dwell + T / 2)
    assert back[2] / INCH == pytest.approx(17.1) and back_rate[2] / INCH == pytest.approx(0.4)
    assert p.evaluate(p.duration)[0][2] / INCH == pytest.approx(19.7)
    # C1: rate continuous at the blends
    for tb in p.breakpoints[1:-1]:
        np.testing.assert_allclose(p.evaluate(tb - 1e-9)[1], p.evaluate(tb + 1e-9)[1],
                                   atol=1e-9)


def test_circle_path_eqs_84_87_closes_with_cruise_speed():
    c = CirclePath()
    assert c.cruise_end == pytest.approx(2 * np.pi / 0.35)
    phi, phid, _ = c.phase(np.array([c.accel_time, 0.5 * (c.accel_time + c.cruise_end),
                                     c.motion_time]))
    np.testing.assert_allclose(phid[:2], 0.35, rtol=1e-12)
    assert phi[2] == pytest.approx(2 * np.pi) and phid[2] == pytest.approx(0.0)
    assert c.phase(10.0)[0] == pytest.approx(np.pi / 2)       # quarter circle at 10 s
    pose, rate, acc = c.evaluate(np.linspace(0, c.duration, 400))
    np.testing.assert_allclose(np.hypot(pose[:, 0], pose[:, 1]) / INCH, 3.0, rtol=1e-12)
    np.testing.assert_allclose(pose[:, 2] / INCH, 17.0)
    with pytest.raises(ValueError, match="accel_time"):
        CirclePath(accel_time=30.0)


@pytest.mark.parametrize("path", [VerticalPath(), CirclePath()], ids=["vertical", "circle"])
def test_path_sources_reproduce_samples(path):
    s = sample_path(path, dt=0.01)
    pose_src, leg_src = make_pose_source(path), make_leg_source(path)
    pc, lc = pose_src.CreateDefaultContext(), leg_src.CreateDefaultContext()
    for k in np.linspace(0, len(s.t) - 1, 37).astype(int):
        t = s.t[k] + 0.003   # between knots
        a, ad, add = path.evaluate(t)
        pc.SetTime(t)
        lc.SetTime(t)
        out_p = pose_src.get_output_port().Eval(pc)
        out_l = leg_src.get_output_port().Eval(lc)
        np.testing.assert_allclose(out_p[:6], a, atol=1e-10)
        np.testing.assert_allclose(out_p[6:], ad, atol=1e-8)
        np.testing.assert_allclose(out_l[:6], inverse_kinematics(a), atol=1e-10)
        np.testing.assert_allclose(out_l[6:], leg_rates(a, ad), atol=1e-7)
    # leg accelerations are the derivative of the leg rates
    k = len(s.t) // 3
    h = 1e-5
    d = (leg_rates(*path.evaluate(s.t[k] + h)[:2]) - leg_rates(*path.evaluate(s.t[k] - h)[:2]))
    np.testing.assert_allclose(s.lengths_ddot[k], d / (2 * h), atol=1e-7)
