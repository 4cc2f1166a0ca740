"""Trajectory planners: jtraj, lspb, ctraj, workspace line/circle, IK conversion, source systems."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import VectorLogSink

from drake_robctl.planners import (
    CartesianTrajectory,
    CartesianTrajectorySource,
    JointTrajectory,
    JointTrajectorySource,
    SingularPathWarning,
    UnreachablePathError,
    cartesian_circle,
    cartesian_line,
    ctraj,
    ctraj_source,
    jtraj,
    jtraj_source,
    lspb,
    lspb_joint,
    lspb_joint_source,
    to_joint_trajectory,
)
from drake_robctl.kinematics import puma560 as kin
from drake_robctl.robot_data.puma560 import JOINT_LIMITS, PUMA560_LINKS, qn

Q0 = np.array([0.1, -0.4, 1.2, 0.0, 2.0, -1.0])
QF = np.array([-0.7, 0.6, 1.2, 1.5, -0.5, 0.3])


def _pose(rpy, p) -> np.ndarray:
    return RigidTransform(RollPitchYaw(*rpy), p).GetAsMatrix4()


def _angle_axis(R: np.ndarray) -> tuple[float, np.ndarray]:
    aa = RotationMatrix(R).ToAngleAxis()
    return aa.angle(), aa.axis()


def _omega_fd(R_minus, R_plus, h):
    """Angular velocity (base frame) from a central difference of rotations."""
    W = (R_plus - R_minus) / (2 * h) @ (0.5 * (R_plus + R_minus)).T
    return np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]]) / 2


# ====================================================================== jtraj
def test_jtraj_boundary_conditions_zero_velocity_and_acceleration_by_default():
    t = np.linspace(0.0, 2.0, 51)
    tr = jtraj(Q0, QF, t)
    assert tr.q.shape == tr.qd.shape == tr.qdd.shape == (51, 6)
    np.testing.assert_array_equal(tr.q[0], Q0)
    np.testing.assert_array_equal(tr.q[-1], QF)
    for k in (0, -1):
        np.testing.assert_allclose(tr.qd[k], 0.0, atol=1e-13)
        np.testing.assert_allclose(tr.qdd[k], 0.0, atol=1e-12)
    # the interpolant agrees at the ends too
    for time, q_end in ((0.0, Q0), (2.0, QF)):
        q, qd, qdd = tr.sample(time)
        np.testing.assert_allclose(q, q_end, atol=1e-14)
        np.testing.assert_allclose(qd, 0.0, atol=1e-13)
        np.testing.assert_allclose(qdd, 0.0, atol=1e-12)


def test_jtraj_honours_given_boundary_velocities_with_zero_acceleration():
    t = np.linspace(1.0, 4.0, 31)   # does not start at 0
    qd0 = np.array([0.5, -0.2, 0.0, 1.0, 0.3, -0.1])
    qd1 = np.array([-0.3, 0.1, 0.4, 0.0, 0.2, 0.5])
    tr = jtraj(Q0, QF, t, qd0=qd0, qd1=qd1)
    np.testing.assert_allclose(tr.q[0], Q0, atol=1e-15)
    np.testing.assert_allclose(tr.q[-1], QF, atol=1e-15)
    np.testing.assert_allclose(tr.qd[0], qd0, atol=1e-13)
    np.testing.assert_allclose(tr.qd[-1], qd1, atol=1e-13)
    np.testing.assert_allclose(tr.qdd[[0, -1]], 0.0, atol=1e-12)
    _, qd_a, qdd_a = tr.sample(1.0)
    _, qd_b, qdd_b = tr.sample(4.0)
    np.testing.assert_allclose(qd_a, qd0, atol=1e-13)
    np.testing.assert_allclose(qd_b, qd1, atol=1e-13)
    np.testing.assert_allclose(np.r_[qdd_a, qdd_b], 0.0, atol=1e-12)


def test_jtraj_midpoint_matches_quintic_closed_form():
    T = 3.0
    t = np.linspace(0.0, T, 21)          # sample 10 is the midpoint
    tr = jtraj(Q0, QF, t)
    dq = QF - Q0
    np.testing.assert_allclose(tr.q[10], Q0 + 0.5 * dq, atol=1e-14)
    np.testing.assert_allclose(tr.qd[10], 15.0 * dq / (8.0 * T), atol=1e-14)
    np.testing.assert_allclose(tr.qdd[10], 0.0, atol=1e-13)
    # with boundary velocities: q(T/2) = q0 + dq/2 + 5 T (qd0 - qd1) / 32
    qd0, qd1 = np.full(6, 0.4), np.full(6, -0.2)
    trv = jtraj(Q0, QF, t, qd0=qd0, qd1=qd1)
    np.testing.assert_allclose(trv.q[10], Q0 + 0.5 * dq + 5.0 * T * (qd0 - qd1) / 32.0, atol=1e-14)
    # an arbitrary time, value, velocity and acceleration, against the normalised polynomial
    s = 0.3
    q, qd, qdd = tr.sample(s * T)
    np.testing.assert_allclose(q, Q0 + dq * (10 * s**3 - 15 * s**4 + 6 * s**5), atol=1e-14)
    np.testing.assert_allclose(qd, dq * (30 * s**2 - 60 * s**3 + 30 * s**4) / T, atol=1e-14)
    np.testing.assert_allclose(qdd, dq * (60 * s - 180 * s**2 + 120 * s**3) / T**2, atol=1e-13)


def test_jtraj_samples_are_derivatives_of_the_interpolant():
    t = np.linspace(0.0, 1.5, 7)
    tr = jtraj(Q0, QF, t, qd0=np.ones(6))
    h = 1e-6
    tt = np.array([0.2, 0.77, 1.3])
    qp, qdp, _ = tr.sample(tt + h)
    qm, qdm, _ = tr.sample(tt - h)
    _, qd, qdd = tr.sample(tt)
    np.testing.assert_allclose((qp - qm) / (2 * h), qd, atol=1e-8)
    np.testing.assert_allclose((qdp - qdm) / (2 * h), qdd, atol=1e-7)
    q_arr, qd_arr, qdd_arr = tr.sample(t)
    np.testing.assert_allclose(q_arr, tr.q, atol=1e-14)
    np.testing.assert_allclose(qd_arr, tr.qd, atol=1e-13)
    np.testing.assert_allclose(qdd_arr, tr.qdd, atol=1e-12)


def test_jtraj_start_equals_end_is_constant():
    tr = jtraj(Q0, Q0, np.linspace(0.0, 1.0, 11))
    np.testing.assert_array_equal(tr.q, np.tile(Q0, (11, 1)))
    assert np.all(tr.qd == 0.0) and np.all(tr.qdd == 0.0)


@pytest.mark.parametrize("t, match", [
    (np.array([1.0, 1.0]), "t must span a positive duration"),
    (np.array([0.0, 0.5, 0.5, 1.0]), "t must be strictly increasing"),
    (np.array([0.0, 0.7, 0.3, 1.0]), "t must be strictly increasing"),
    (np.array([0.0, np.nan, 1.0]), "t must be finite"),
    (np.array([0.0]), "t must hold at least 2 times"),
    (5, "t must be a 1-D array"),
])
def test_jtraj_rejects_bad_times(t, match):
    with pytest.raises(ValueError, match=match):
        jtraj(Q0, QF, t)


def test_jtraj_rejects_bad_vectors():
    t = np.linspace(0, 1, 5)
    with pytest.raises(ValueError, match="qf must have 6 elements"):
        jtraj(Q0, QF[:5], t)
    with pytest.raises(ValueError, match="q0 must be finite"):
        jtraj(np.r_[np.nan, Q0[1:]], QF, t)
    with pytest.raises(ValueError, match="qd1 must have 6 elements"):
        jtraj(Q0, QF, t, qd1=np.zeros(3))


# ====================================================================== lspb
def test_lspb_monotonic_cruise_at_v_area_equals_distance_and_piecewise_constant_acceleration():
    T, s0, s1 = 3.0, 0.5, 2.9
    t = np.linspace(0.0, T, 3001)        # default blend T/3: the breaks 1.0, 2.0 are samples
    s, sd, sdd = lspb(s0, s1, t)
    V = 1.5 * (s1 - s0) / T
    assert s[0] == s0 and abs(s[-1] - s1) < 1e-15
    assert np.all(np.diff(s) >= 0.0)
    assert sd.max() == pytest.approx(V, rel=1e-14)
    assert np.trapezoid(sd, t) == pytest.approx(s1 - s0, rel=1e-12)
    a = V / (T / 3.0)
    np.testing.assert_allclose(sdd[t < 1.0], a, rtol=1e-12)
    np.testing.assert_allclose(sdd[(t > 1.0 + 1e-9) & (t < 2.0 - 1e-9)], 0.0, atol=1e-15)
    np.testing.assert_allclose(sdd[t > 2.0 + 1e-9], -a, rtol=1e-12)
    assert set(np.round(sdd, 12)) <= {round(a, 12), 0.0, round(-a, 12)}
    # the cruise velocity can be chosen
    s, sd, _ = lspb(s0, s1, t, v=1.1)
    assert sd.max() == pytest.approx(1.1, rel=1e-14)
    assert np.trapezoid(sd, t) == pytest.approx(s1 - s0, rel=1e-6)
    assert abs(s[-1] - s1) < 1e-14 and np.all(np.diff(s) >= 0.0)


def test_lspb_triangular_profile_at_maximum_velocity_and_decreasing_motion():
    T = 2.0
    t = np.linspace(0.0, T, 201)
    s, sd, sdd = lspb(1.0, -1.0, t, v=2.0 * 2.0 / T)       # |Δ| = 2, v = 2|Δ|/T
    assert np.all(np.diff(s) <= 0.0)
    assert sd.min() == pytest.approx(-2.0, rel=1e-14) and abs(sd[100] + 2.0) < 1e-12
    assert np.all(sd <= 0.0)
    assert np.count_nonzero(np.abs(sdd) < 1e-12) == 0          # no cruise phase
    assert s[-1] == pytest.approx(-1.0, abs=1e-15)


@pytest.mark.parametrize("v", [0.5, 1.0, 2.0 + 1e-9, -1.5, 0.0])
def test_lspb_rejects_cruise_velocity_outside_range(v):
    # |Δ|/T = 1, 2|Δ|/T = 2: valid v in (1, 2]
    with pytest.raises(ValueError, match="^v must"):
        lspb(0.0, 2.0, np.linspace(0.0, 2.0, 5), v=v)


def test_lspb_start_equals_end_is_constant_without_nan():
    s, sd, sdd = lspb(0.7, 0.7, np.linspace(0.0, 1.0, 9), v=3.0)
    assert np.all(s == 0.7) and np.all(sd == 0.0) and np.all(sdd == 0.0)


def test_lspb_joint_matches_scalar_lspb_per_joint_and_interpolant_is_exact():
    T = 2.0
    t = np.linspace(0.0, T, 41)
    v = np.array([0.6, 1.0, 1.0, 1.5, 1.0, 0.8])
    q0 = np.zeros(6)
    qf = np.array([1.0, -1.5, 0.0, 2.0, 1.2, -1.0])
    tr = lspb_joint(q0, qf, t, v=v)
    for j in range(6):
        s, sd, sdd = lspb(q0[j], qf[j], t, v=v[j])
        np.testing.assert_allclose(tr.q[:, j], s, atol=1e-15)
        np.testing.assert_allclose(tr.qd[:, j], sd, atol=1e-15)
    assert np.all(tr.q[:, 2] == 0.0)                    # q0 == qf joint stays put
    tt = np.linspace(0.0, T, 997)
    q, qd, qdd = tr.sample(tt)
    for j in range(6):
        s, sd, sdd = lspb(q0[j], qf[j], tt, v=v[j])
        np.testing.assert_allclose(q[:, j], s, atol=1e-13)
        np.testing.assert_allclose(qd[:, j], sd, atol=1e-12)
    with pytest.raises(ValueError, match="joint 0: v must be in"):
        lspb_joint(q0, qf, t, v=np.full(6, 5.0))


# ====================================================================== value objects
def test_joint_trajectory_validates_samples():
    t = np.linspace(0, 1, 4)
    q = np.zeros((4, 2))
    with pytest.raises(ValueError, match="q must have shape"):
        JointTrajectory(t, np.zeros((3, 2)), q, q)
    with pytest.raises(ValueError, match="qd must have shape"):
        JointTrajectory(t, q, np.zeros((4, 3)), q)
    bad = q.copy()
    bad[2, 1] = np.inf
    with pytest.raises(ValueError, match="qdd must be finite"):
        JointTrajectory(t, q, q, bad)
    with pytest.raises(ValueError, match="t must be strictly increasing"):
        JointTrajectory(t[::-1], q, q, q)
    tr = JointTrajectory(t, q, q, q)
    with pytest.raises(ValueError):
        tr.q[0, 0] = 1.0                                  # read-only samples


def test_quintic_hermite_interpolant_reproduces_samples_and_approximates_jtraj():
    t = np.linspace(0.0, 2.0, 21)
    exact = jtraj(Q0, QF, t)
    sampled = JointTrajectory(exact.t, exact.q, exact.qd, exact.qdd)
    q, qd, qdd = sampled.sample(t)
    np.testing.assert_allclose(q, exact.q, atol=1e-14)
    np.testing.assert_allclose(qd, exact.qd, atol=1e-12)
    np.testing.assert_allclose(qdd, exact.qdd, atol=1e-10)
    tt = np.linspace(0.0, 2.0, 333)
    # a quintic is reproduced exactly by the quintic Hermite
    np.testing.assert_allclose(sampled.sample(tt)[0], exact.sample(tt)[0], atol=1e-12)
    np.testing.assert_allclose(sampled.sample(tt)[2], exact.sample(tt)[2], atol=1e-9)


def test_then_hold_keeps_end_point_with_zero_velocity():
    t = np.linspace(0.0, 1.0, 11)
    tr = jtraj(Q0, QF, t).then_hold(0.5)
    assert tr.duration == pytest.approx(1.5)
    assert tr.num_samples == 12
    q, qd, qdd = tr.sample(np.array([1.1, 1.5, 2.5]))       # inside the hold and beyond it
    np.testing.assert_allclose(q, np.tile(QF, (3, 1)), atol=1e-14)
    assert np.all(qd == 0.0) and np.all(qdd == 0.0)
    with pytest.raises(ValueError, match="duration must be > 0"):
        tr.then_hold(0.0)


def test_concatenate_shifts_time_and_requires_matching_end_point():
    a = jtraj(Q0, QF, np.linspace(0.0, 1.0, 11))
    b = jtraj(QF, Q0, np.linspace(0.0, 2.0, 21))
    ab = a.concatenate(b)
    assert ab.num_samples == 31 and ab.end_time == pytest.approx(3.0)
    np.testing.assert_allclose(ab.sample(2.0)[0], b.sample(1.0)[0], atol=1e-14)
    np.testing.assert_allclose(ab.sample(0.4)[0], a.sample(0.4)[0], atol=1e-14)
    with pytest.raises(ValueError, match="other must start at this trajectory's end point"):
        a.concatenate(a)


def test_cartesian_trajectory_rejects_bad_poses():
    t = np.array([0.0, 1.0])
    T = np.tile(np.eye(4), (2, 1, 1))
    T[1, :3, :3] *= 1.1
    with pytest.raises(ValueError, match=r"T\[1\] must be a homogeneous transform"):
        CartesianTrajectory(t, T)
    with pytest.raises(ValueError, match="T must have shape"):
        CartesianTrajectory(t, np.eye(4))
    with pytest.raises(ValueError, match="acceleration requires velocity"):
        CartesianTrajectory(t, np.tile(np.eye(4), (2, 1, 1)), acceleration=np.zeros((2, 6)))


# ====================================================================== ctraj
T0 = _pose((0.1, 0.2, 0.3), [0.5, -0.1, 0.2])
T1 = _pose((1.0, -0.5, 2.0), [0.2, 0.4, 0.6])


def test_ctraj_positions_lie_on_the_segment_with_lspb_timing():
    t = np.linspace(0.0, 2.0, 101)
    c = ctraj(T0, T1, t)
    p0, p1 = T0[:3, 3], T1[:3, 3]
    u = (p1 - p0) / np.linalg.norm(p1 - p0)
    rel = c.position - p0
    off_line = rel - np.outer(rel @ u, u)
    assert np.abs(off_line).max() < 1e-12
    s, sd, sdd = lspb(0.0, 1.0, t)
    np.testing.assert_allclose(rel @ u / np.linalg.norm(p1 - p0), s, atol=1e-12)
    np.testing.assert_allclose(c.T[0], T0, atol=1e-14)
    np.testing.assert_allclose(c.T[-1], T1, atol=1e-14)
    np.testing.assert_allclose(c.velocity[:, :3], np.outer(sd, p1 - p0), atol=1e-14)
    np.testing.assert_allclose(c.acceleration[:, :3], np.outer(sdd, p1 - p0), atol=1e-13)


def test_ctraj_orientation_is_slerp_about_a_fixed_axis():
    t = np.linspace(0.0, 2.0, 41)
    c = ctraj(T0, T1, t)
    R0 = T0[:3, :3]
    theta, axis = _angle_axis(R0.T @ T1[:3, :3])
    assert theta < np.pi
    s, sd, _ = lspb(0.0, 1.0, t)
    for k in range(1, 41):
        ang, ax = _angle_axis(R0.T @ c.rotation[k])
        assert ang == pytest.approx(s[k] * theta, abs=1e-12)
        np.testing.assert_allclose(ax, axis, atol=1e-9)
    np.testing.assert_allclose(c.velocity[:, 3:], np.outer(sd * theta, R0 @ axis), atol=1e-12)


def test_ctraj_velocity_and_acceleration_match_numerical_derivatives():
    c = ctraj(T0, T1, np.linspace(0.0, 2.0, 5), v=0.9)
    h = 1e-6
    for tk in (0.3, 1.0, 1.8):
        Tm, Vm, _ = c.sample(tk - h)
        Tp, Vp, _ = c.sample(tk + h)
        _, V, A = c.sample(tk)
        np.testing.assert_allclose((Tp[:3, 3] - Tm[:3, 3]) / (2 * h), V[:3], atol=1e-8)
        np.testing.assert_allclose(_omega_fd(Tm[:3, :3], Tp[:3, :3], h), V[3:], atol=1e-8)
        np.testing.assert_allclose((Vp - Vm) / (2 * h), A, atol=1e-6)


def test_ctraj_start_equals_end_is_constant_and_finite():
    c = ctraj(T0, RigidTransform(T0), np.linspace(0.0, 1.0, 11))
    assert np.all(np.isfinite(c.T))
    np.testing.assert_allclose(c.T, np.tile(T0, (11, 1, 1)), atol=1e-15)
    assert np.all(c.velocity == 0.0) and np.all(c.acceleration == 0.0)
    # pure rotation: the position stays put
    Tr = T1.copy()
    Tr[:3, 3] = T0[:3, 3]
    c = ctraj(T0, Tr, np.linspace(0.0, 1.0, 11))
    np.testing.assert_allclose(c.position, np.tile(T0[:3, 3], (11, 1)), atol=1e-15)
    with pytest.raises(ValueError, match="T1 must be a 4x4"):
        ctraj(T0, np.eye(3), np.linspace(0.0, 1.0, 3))


def test_cartesian_line_constant_orientation_and_cruise_speed():
    R = RotationMatrix(RollPitchYaw(0.3, -0.2, 0.1)).matrix()
    p0, p1 = np.array([0.5, 0.0, 0.1]), np.array([0.3, 0.3, 0.5])
    t = np.linspace(0.0, 2.0, 201)
    L = np.linalg.norm(p1 - p0)
    c = cartesian_line(p0, p1, R, t, v=0.7 * L)
    np.testing.assert_allclose(c.rotation, np.tile(R, (201, 1, 1)), atol=0.0)
    assert np.abs(c.velocity[:, 3:]).max() == 0.0
    assert np.linalg.norm(c.velocity[:, :3], axis=1).max() == pytest.approx(0.7 * L, rel=1e-12)
    np.testing.assert_allclose(c.position[-1], p1, atol=1e-15)
    with pytest.raises(ValueError, match="^v must be in"):
        cartesian_line(p0, p1, R, t, v=0.4 * L)
    still = cartesian_line(p0, p0, R, t, v=1.0)
    assert np.all(still.position == p0) and np.all(still.velocity == 0.0)


def test_cartesian_circle_stays_on_the_circle_with_tangent_velocity():
    centre, r, n = np.array([0.4, 0.1, 0.2]), 0.1, np.array([1.0, 1.0, 2.0])
    nh = n / np.linalg.norm(n)
    R = np.eye(3)
    t = np.linspace(0.0, 4.0, 401)
    c = cartesian_circle(centre, r, n, R, t, start_angle=0.5)
    rel = c.position - centre
    np.testing.assert_allclose(np.linalg.norm(rel, axis=1), r, atol=1e-15)
    assert np.abs(rel @ nh).max() < 1e-15
    np.testing.assert_allclose(c.position[-1], c.position[0], atol=1e-15)     # full turn
    # start point at start_angle from u = base x projected on the plane
    u = np.array([1.0, 0.0, 0.0]) - nh * nh[0]
    u /= np.linalg.norm(u)
    w = np.cross(nh, u)
    np.testing.assert_allclose(rel[0], r * (np.cos(0.5) * u + np.sin(0.5) * w), atol=1e-15)
    # velocity tangent, magnitude = arc-length rate, counterclockwise about n
    s, sd, sdd = lspb(0.0, 2 * np.pi * r, t)
    np.testing.assert_allclose(np.linalg.norm(c.velocity[:, :3], axis=1), np.abs(sd), atol=1e-14)
    assert np.abs(np.einsum("ij,ij->i", c.velocity[:, :3], rel)).max() < 1e-15
    assert np.all(np.cross(rel, c.velocity[:, :3])[1:-1] @ nh > 0.0)
    np.testing.assert_allclose(c.rotation, np.tile(R, (401, 1, 1)), atol=0.0)
    # centripetal + tangential acceleration
    radial_acc = np.einsum("ij,ij->i", c.acceleration[:, :3], rel) / r
    np.testing.assert_allclose(radial_acc, -(sd**2) / r, atol=1e-13)


def test_cartesian_circle_follow_orientation_turns_about_the_normal():
    n = np.array([0.0, 0.0, 1.0])
    R = RotationMatrix(RollPitchYaw(np.pi, 0.0, 0.0)).matrix()
    c = cartesian_circle([0.5, 0.0, 0.3], 0.05, n, R, np.linspace(0.0, 2.0, 5), sweep=-np.pi,
                         orientation="follow")
    h = 1e-6
    for tk in (0.2, 0.9, 1.5):
        Tm, _, _ = c.sample(tk - h)
        Tp, _, _ = c.sample(tk + h)
        Tk, V, A = c.sample(tk)
        np.testing.assert_allclose(_omega_fd(Tm[:3, :3], Tp[:3, :3], h), V[3:], atol=1e-8)
        phi = np.arctan2(Tk[1, 3], Tk[0, 3] - 0.5)
        np.testing.assert_allclose(Tk[:3, :3], RotationMatrix.MakeZRotation(phi).matrix() @ R, atol=1e-12)
        assert V[5] < 0.0 and abs(V[3]) < 1e-15 and abs(V[4]) < 1e-15     # clockwise sweep
    np.testing.assert_allclose(c.T[-1][:3, :3], RotationMatrix.MakeZRotation(-np.pi).matrix() @ R,
                               atol=1e-12)


@pytest.mark.parametrize("kwargs, match", [
    (dict(radius=0.0), "radius must be > 0"),
    (dict(normal=[0.0, 0.0, 0.0]), "normal must be a nonzero vector"),
    (dict(sweep=0.0), "sweep must be a finite nonzero angle"),
    (dict(orientation="tangent"), "orientation must be one of constant, follow"),
    (dict(R=2 * np.eye(3)), "R must be a proper rotation matrix"),
])
def test_cartesian_circle_rejects_degenerate_inputs(kwargs, match):
    args = dict(centre=[0.4, 0.0, 0.2], radius=0.1, normal=[0, 0, 1], R=np.eye(3),
                t=np.linspace(0.0, 1.0, 5))
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        cartesian_circle(**args)


def test_sampled_cartesian_trajectory_interpolates_positions_and_slerps_orientation():
    exact = ctraj(T0, T1, np.linspace(0.0, 2.0, 81))
    sampled = CartesianTrajectory(exact.t, exact.T, exact.velocity, exact.acceleration)
    tt = np.linspace(0.0, 2.0, 57)
    Te, Ve, Ae = exact.sample(tt)
    Ts, Vs, As = sampled.sample(tt)
    assert np.abs(Ts[:, :3, 3] - Te[:, :3, 3]).max() < 1e-12     # quintic Hermite of a quadratic
    assert np.abs(Ts[:, :3, :3] - Te[:, :3, :3]).max() < 1e-3   # slerp between samples
    np.testing.assert_allclose(sampled.sample(exact.t)[0], exact.T, atol=1e-12)


# ====================================================================== source systems
def _simulate_logs(source, port_names, t_end, period=0.05):
    builder = DiagramBuilder()
    builder.AddSystem(source)
    sinks = {}
    for name in port_names:
        port = source.GetOutputPort(name)
        sinks[name] = builder.AddSystem(VectorLogSink(port.size(), publish_period=period))
        builder.Connect(port, sinks[name].get_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(t_end)
    context = simulator.get_context()
    return {name: sink.FindLog(context) for name, sink in sinks.items()}, diagram, context


def test_joint_trajectory_source_outputs_match_the_trajectory_and_hold_the_end():
    tr = jtraj(Q0, QF, np.linspace(0.0, 1.0, 11), qd0=0.3 * np.ones(6))
    source = tr.to_source()
    assert isinstance(source, JointTrajectorySource)
    assert source.get_output_port_desired_state().size() == 12
    assert source.get_output_port_desired_acceleration().size() == 6
    assert source.get_output_port_desired_position().size() == 6
    logs, _, _ = _simulate_logs(source, ["desired_state", "desired_acceleration", "desired_position"],
                                1.6)
    times = logs["desired_state"].sample_times()
    assert times[-1] == pytest.approx(1.6) and np.any(times > 1.0)
    q, qd, qdd = tr.sample(times)
    np.testing.assert_allclose(logs["desired_state"].data().T, np.hstack([q, qd]), atol=1e-13)
    np.testing.assert_allclose(logs["desired_acceleration"].data().T, qdd, atol=1e-12)
    np.testing.assert_allclose(logs["desired_position"].data().T, q, atol=1e-13)
    after = times > 1.0 + 1e-9
    np.testing.assert_allclose(logs["desired_position"].data().T[after], np.tile(QF, (after.sum(), 1)),
                               atol=1e-14)
    assert np.all(logs["desired_state"].data().T[after, 6:] == 0.0)
    assert np.all(logs["desired_acceleration"].data().T[after] == 0.0)
    # the quintic's midpoint values come out of the Drake system
    ctx = source.CreateDefaultContext()
    ctx.SetTime(0.5)
    np.testing.assert_allclose(source.get_output_port_desired_position().Eval(ctx),
                               tr.sample(0.5)[0], atol=1e-14)


def test_planner_source_factories_build_drake_systems():
    t = np.linspace(0.0, 1.0, 5)
    src = jtraj_source(Q0, QF, t)
    ctx = src.CreateDefaultContext()
    ctx.SetTime(0.25)
    np.testing.assert_allclose(src.get_output_port_desired_position().Eval(ctx),
                               jtraj(Q0, QF, t).sample(0.25)[0], atol=1e-14)
    src = lspb_joint_source(Q0, QF, t)
    ctx = src.CreateDefaultContext()
    ctx.SetTime(0.8)
    np.testing.assert_allclose(src.get_output_port_desired_acceleration().Eval(ctx),
                               lspb_joint(Q0, QF, t).sample(0.8)[2], atol=1e-12)
    assert isinstance(ctraj_source(T0, T1, t), CartesianTrajectorySource)


def test_cartesian_trajectory_source_outputs_pose_velocity_and_acceleration():
    c = ctraj(T0, T1, np.linspace(0.0, 1.0, 21))
    source = c.to_source()
    assert source.get_output_port_desired_spatial_velocity().size() == 6
    logs, diagram, context = _simulate_logs(
        source, ["desired_spatial_velocity", "desired_spatial_acceleration"], 1.4)
    times = logs["desired_spatial_velocity"].sample_times()
    _, V, A = c.sample(times)
    np.testing.assert_allclose(logs["desired_spatial_velocity"].data().T, V, atol=1e-14)
    np.testing.assert_allclose(logs["desired_spatial_acceleration"].data().T, A, atol=1e-14)
    after = times > 1.0 + 1e-9
    assert np.all(logs["desired_spatial_velocity"].data().T[after] == 0.0)
    ctx = source.CreateDefaultContext()
    for tk in (0.0, 0.37, 0.81, 2.0):
        ctx.SetTime(tk)
        X = source.get_output_port_desired_pose().Eval(ctx)
        assert isinstance(X, RigidTransform)
        np.testing.assert_allclose(X.GetAsMatrix4(), c.sample(tk)[0], atol=1e-14)
    ctx.SetTime(2.0)
    np.testing.assert_allclose(source.get_output_port_desired_pose().Eval(ctx).GetAsMatrix4(), T1,
                               atol=1e-14)


def test_sources_reject_wrong_trajectory_types():
    with pytest.raises(ValueError, match="traj must be a JointTrajectory"):
        JointTrajectorySource(ctraj(T0, T1, np.linspace(0.0, 1.0, 3)))
    with pytest.raises(ValueError, match="cart must be a CartesianTrajectory"):
        CartesianTrajectorySource(jtraj(Q0, QF, np.linspace(0.0, 1.0, 3)))


# ====================================================================== joint-space conversion
D3 = PUMA560_LINKS[2].d
REACH = PUMA560_LINKS[1].a + np.hypot(PUMA560_LINKS[2].a, PUMA560_LINKS[3].d)


def _qn_line(dp, n=101, duration=2.0):
    Tq = kin.fkine(qn)
    p0 = Tq[:3, 3]
    return cartesian_line(p0, p0 + np.asarray(dp), Tq[:3, :3], np.linspace(0.0, duration, n))


def test_joint_trajectory_of_a_line_reproduces_the_path_on_one_branch():
    cart = _qn_line([0.0, 0.3, 0.2])
    jt = to_joint_trajectory(cart, q_start=qn)
    np.testing.assert_allclose(jt.q[0] % (2 * np.pi), qn % (2 * np.pi), atol=1e-12)
    assert np.abs(kin.fkine_many(jt.q) - cart.T).max() < 1e-9
    assert {kin.classify_configuration(q) for q in jt.q} == {"run"}
    assert np.abs(np.diff(jt.q, axis=0)).max() < 0.05
    assert np.all((jt.q >= JOINT_LIMITS[:, 0]) & (jt.q <= JOINT_LIMITS[:, 1]))
    # joint rates map back to the Cartesian rates: J qd = V, J qdd + Jdot qd = A
    for q, qd, qdd, V, A in zip(jt.q, jt.qd, jt.qdd, cart.velocity, cart.acceleration):
        np.testing.assert_allclose(kin.jacob0(q) @ qd, V, atol=1e-12)
        np.testing.assert_allclose(kin.jacob0(q) @ qdd + kin.jacob_dot(q, qd), A, atol=1e-10)
    # between samples the quintic Hermite stays on the path
    tt = np.linspace(0.0, 2.0, 777)
    assert np.abs(kin.fkine_many(jt.sample(tt)[0]) - cart.sample(tt)[0]).max() < 1e-5


def test_joint_trajectory_of_a_circle_keeps_the_requested_branch():
    Tq = kin.fkine(qn)
    centre = Tq[:3, 3] + np.array([0.0, 0.0, 0.1])
    cart = cartesian_circle(centre, 0.1, [1.0, 0.0, 0.0], Tq[:3, :3], np.linspace(0.0, 3.0, 121),
                            start_angle=-np.pi / 2)
    np.testing.assert_allclose(cart.position[0], Tq[:3, 3], atol=1e-15)
    for config in kin.CONFIGURATIONS:                     # all eight branches, limits ignored
        jt = to_joint_trajectory(cart, config=config, velocity="spline", respect_limits=False)
        assert {kin.classify_configuration(q) for q in jt.q} == {config}
        assert np.abs(kin.fkine_many(jt.q) - cart.T).max() < 1e-9
        assert np.abs(np.diff(jt.q, axis=0)).max() < 0.05
    run = to_joint_trajectory(cart, q_start=qn)
    assert {kin.classify_configuration(q) for q in run.q} == {"run"}
    # the lefty arm needs q1 beyond its +160 deg limit part-way round the circle
    free = to_joint_trajectory(cart, config="lun", velocity="spline", respect_limits=False)
    first_out = int(np.argmax(np.any((free.q < JOINT_LIMITS[:, 0]) | (free.q > JOINT_LIMITS[:, 1]), axis=1)))
    assert first_out > 0
    with pytest.raises(UnreachablePathError) as info:
        to_joint_trajectory(cart, config="lun")
    assert info.value.reason == "limits" and info.value.index == first_out
    assert "outside the joint limits" in str(info.value)


def test_unreachable_sample_raises_naming_its_index_time_and_manipulability():
    cart = _qn_line([0.5, 0.0, 0.0])
    p = cart.position
    # independent reach test of the wrist centre (= flange origin for the Puma, d6 = 0)
    reach = np.sqrt(np.maximum(p[:, 0]**2 + p[:, 1]**2 - D3**2, 0.0) + p[:, 2]**2)
    first_bad = int(np.argmax(reach > REACH * (1 + 1e-12)))
    assert first_bad > 0
    with pytest.raises(UnreachablePathError) as info:
        to_joint_trajectory(cart, q_start=qn)
    err = info.value
    assert isinstance(err, ValueError)
    assert err.index == first_bad and err.reason == "unreachable"
    assert err.time == pytest.approx(cart.t[first_bad])
    np.testing.assert_allclose(err.position, p[first_bad])
    assert f"path sample {first_bad} at t = {cart.t[first_bad]:.6g} s" in str(err)
    # manipulability of the last configuration reached, small near the boundary (arm stretched)
    ok = to_joint_trajectory(CartesianTrajectory(cart.t[:first_bad], cart.T[:first_bad]), q_start=qn,
                             velocity="spline")
    assert err.manipulability == pytest.approx(kin.manipulability(ok.q[-1]), rel=1e-12)
    assert err.manipulability < 0.1 * kin.manipulability(qn)


def test_wrist_singular_path_raises_with_jacobian_and_warns_with_spline():
    q_sing = qn.copy()
    q_sing[4] = 0.0                                      # wrist singularity: axes 4 and 6 aligned
    Tq = kin.fkine(q_sing)
    cart = cartesian_line(Tq[:3, 3], Tq[:3, 3] + [0.0, 0.2, 0.0], Tq[:3, :3], np.linspace(0.0, 2.0, 81))
    with pytest.raises(UnreachablePathError) as info:
        to_joint_trajectory(cart, q_start=q_sing)
    assert info.value.reason == "singular" and info.value.index == 0
    assert info.value.manipulability < 1e-12
    with pytest.warns(SingularPathWarning, match="sample 0 at t = 0 s"):
        jt = to_joint_trajectory(cart, q_start=q_sing, velocity="spline")
    assert np.abs(kin.fkine_many(jt.q) - cart.T).max() < 1e-9
    assert np.abs(np.diff(jt.q, axis=0)).max() < 0.05      # q4 chosen by continuity off the singularity
    assert np.all(np.isfinite(jt.qd)) and np.all(np.isfinite(jt.qdd))
    np.testing.assert_allclose(jt.qd[[0, -1]], 0.0, atol=1e-12)   # the path starts and ends at rest


def test_crossing_the_wrist_singularity_loses_the_branch():
    qa, qb = qn.copy(), qn.copy()
    qa[3:5] = 0.2, 0.3
    qb[3:5] = 0.2, -0.3                                    # same pose family, wrist flipped side
    cart = ctraj(kin.fkine(qa), kin.fkine(qb), np.linspace(0.0, 2.0, 101))
    with pytest.raises(UnreachablePathError) as info:
        to_joint_trajectory(cart, q_start=qa, respect_limits=False)
    err = info.value
    assert err.reason == "discontinuity" and 45 <= err.index <= 55
    assert "q5 = 0" in str(err)


def test_to_joint_trajectory_rejects_bad_arguments():
    cart = _qn_line([0.0, 0.1, 0.0], n=11)
    with pytest.raises(ValueError, match="velocity must be one of jacobian, spline"):
        to_joint_trajectory(cart, q_start=qn, velocity="finite-difference")
    with pytest.raises(ValueError, match="config must be a 3-letter string"):
        to_joint_trajectory(cart, config="up")
    with pytest.raises(ValueError, match="disagrees with the configuration 'run' of q_start"):
        to_joint_trajectory(cart, q_start=qn, config="lun")
    with pytest.raises(ValueError, match="cart must carry velocity and acceleration"):
        to_joint_trajectory(CartesianTrajectory(cart.t, cart.T), q_start=qn)
    with pytest.raises(ValueError, match="max_joint_step must be > 0"):
        to_joint_trajectory(cart, q_start=qn, max_joint_step=0.0)


def test_joint_trajectory_from_ik_plays_in_a_drake_source():
    cart = _qn_line([0.0, 0.2, 0.1], n=41)
    jt = to_joint_trajectory(cart, q_start=qn).then_hold(0.5)
    logs, _, _ = _simulate_logs(jt.to_source(), ["desired_position"], 2.5, period=0.1)
    times = logs["desired_position"].sample_times()
    np.testing.assert_allclose(logs["desired_position"].data().T, jt.sample(times)[0], atol=1e-13)
    np.testing.assert_allclose(kin.fkine(logs["desired_position"].data()[:, -1]), cart.T[-1], atol=1e-9)
