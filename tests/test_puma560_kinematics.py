"""Puma 560 kinematics: FK from the DH table, Jacobians, analytic/numerical IK, singularities."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drake_robctl.kinematics import puma560 as kin
from drake_robctl.robot_data.puma560 import JOINT_LIMITS, PUMA560_LINKS, qn, qr, qs, qz

A2, A3 = PUMA560_LINKS[1].a, PUMA560_LINKS[2].a
D3, D4 = PUMA560_LINKS[2].d, PUMA560_LINKS[3].d
BETA = math.atan2(D4, A3)
SQRT1_2 = math.sqrt(0.5)
R_Y90 = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])


def _random_q(rng, n):
    return rng.uniform(JOINT_LIMITS[:, 0], JOINT_LIMITS[:, 1], size=(n, 6))


def _tool():
    """A tool 0.1 m along z6 and 0.03 m along x6, rotated 30 deg about y6."""
    c, s = math.cos(math.pi / 6), math.sin(math.pi / 6)
    T = np.eye(4)
    T[:3, :3] = [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    T[:3, 3] = [0.03, 0.0, 0.1]
    return T


def _angle_diff(a, b):
    return np.abs(kin.wrap_to_pi(np.asarray(a) - np.asarray(b)))


# --------------------------------------------------------------------------- forward kinematics

def test_fkine_named_poses_match_hand_computed_dh():
    # qz: upper arm along x0, forearm up; all frames aligned with the base.
    T = kin.fkine(qz)
    np.testing.assert_allclose(T[:3, :3], np.eye(3), atol=1e-15)
    np.testing.assert_allclose(T[:3, 3], [0.4521, -0.15005, 0.4318], atol=1e-12)
    # qr: arm straight up, p = (a3, -d3, a2 + d4).
    T = kin.fkine(qr)
    np.testing.assert_allclose(T[:3, :3], np.eye(3), atol=1e-15)
    np.testing.assert_allclose(T[:3, 3], [0.0203, -0.15005, 0.8636], atol=1e-12)
    # qs: stretched horizontally, R = Ry(pi/2), p = (a2 + d4, -d3, -a3).
    T = kin.fkine(qs)
    np.testing.assert_allclose(T[:3, :3], R_Y90, atol=1e-15)
    np.testing.assert_allclose(T[:3, 3], [0.8636, -0.15005, -0.0203], atol=1e-12)
    # qn: R03 = Ry(-5pi/4), R36 = Ry(-pi/4) -> R = Ry(pi/2);
    # rho = (a2 - a3 + d4)/sqrt2, z = (a2 - a3 - d4)/sqrt2 = -a3/sqrt2.
    T = kin.fkine(qn)
    np.testing.assert_allclose(T[:3, :3], R_Y90, atol=1e-15)
    np.testing.assert_allclose(T[:3, 3], [(A2 - A3 + D4) * SQRT1_2, -D3, -A3 * SQRT1_2],
                               atol=1e-12)
    np.testing.assert_allclose(T[:3, 3], [0.5963, -0.1501, -0.01435], atol=5e-5)  # Corke's print
    np.testing.assert_array_equal(T[3], [0.0, 0.0, 0.0, 1.0])


def test_fkine_matches_robotics_toolbox_at_a_generic_configuration():
    # roboticstoolbox-python 1.5.0, Puma560() with links[0].d = 0 (base height 0).
    q = np.array([0.3, -0.4, 0.5, 1.0, -0.7, 2.0])
    expected = np.array([[-0.982398568792, 0.159197662014, 0.097719785331, 0.402407367796],
                         [-0.069977561688, -0.79868820047, 0.597662362283, -0.032585891841],
                         [0.173194090245, 0.580304457022, 0.795770409267, 0.263518576716],
                         [0.0, 0.0, 0.0, 1.0]])
    np.testing.assert_allclose(kin.fkine(q), expected, atol=1e-11)


def test_fkine_all_chains_frames_and_wrist_is_spherical():
    rng = np.random.default_rng(3)
    for q in _random_q(rng, 10):
        F = kin.fkine_all(q)
        assert F.shape == (7, 4, 4)
        np.testing.assert_array_equal(F[0], np.eye(4))
        np.testing.assert_allclose(F[6], kin.fkine(q), atol=1e-15)
        # frames 4, 5, 6 share the wrist centre; the elbow-wrist distance is sqrt(a3^2 + d4^2)
        np.testing.assert_allclose(F[4, :3, 3], F[6, :3, 3], atol=1e-15)
        np.testing.assert_allclose(F[5, :3, 3], F[6, :3, 3], atol=1e-15)
        assert np.linalg.norm(F[4, :3, 3] - F[2, :3, 3] - D3 * F[2, :3, 2]) == pytest.approx(
            math.hypot(A3, D4), abs=1e-12)
        for Fi in F:
            np.testing.assert_allclose(Fi[:3, :3].T @ Fi[:3, :3], np.eye(3), atol=1e-14)


def test_fkine_many_equals_fkine_row_by_row_with_tool():
    rng = np.random.default_rng(4)
    Q = _random_q(rng, 25)
    tool = _tool()
    Ts = kin.fkine_many(Q, tool)
    assert Ts.shape == (25, 4, 4)
    for q, T in zip(Q, Ts, strict=True):
        np.testing.assert_allclose(T, kin.fkine(q, tool), atol=1e-14)
    np.testing.assert_allclose(kin.fkine(qn, tool), kin.fkine(qn) @ tool, atol=1e-15)


# --------------------------------------------------------------------------- Jacobians

def _numeric_jacobian(q, tool=None, h=1e-6):
    J = np.zeros((6, 6))
    R = kin.fkine(q, tool)[:3, :3]
    for i in range(6):
        dq = np.zeros(6)
        dq[i] = h
        Tp, Tm = kin.fkine(q + dq, tool), kin.fkine(q - dq, tool)
        J[:3, i] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ R.T      # skew(omega) = Rdot R^T
        J[3:, i] = [W[2, 1], W[0, 2], W[1, 0]]
    return J


@pytest.mark.parametrize("use_tool", [False, True])
def test_jacob0_equals_finite_differences_of_fkine(use_tool):
    tool = _tool() if use_tool else None
    rng = np.random.default_rng(5)
    for q in np.vstack([qn, qz, _random_q(rng, 8)]):
        np.testing.assert_allclose(kin.jacob0(q, tool), _numeric_jacobian(q, tool), atol=2e-9)


def test_jacob0_and_manipulability_match_robotics_toolbox_at_qn():
    # roboticstoolbox-python 1.5.0 (Puma560, base height 0): jacob0(qn), manipulability(qn, ...)
    J_rtb = np.array([
        [0.15005, 0.0143542677, 0.3196829758, 0, 0, 0],
        [0.5963031486, 0, 0, 0, 0, 0],
        [0, 0.5963031486, 0.2909744405, 0, 0, 0],
        [0, 0, 0, 0.7071067812, 0, 1],
        [0, -1, -1, 0, -1, 0],
        [1, 0, 0, -0.7071067812, 0, 0]])
    np.testing.assert_allclose(kin.jacob0(qn), J_rtb, atol=1e-10)
    assert kin.manipulability(qn) == pytest.approx(0.078617165346, rel=1e-9)
    assert kin.manipulability(qn, "minsingular") == pytest.approx(0.230969139233, rel=1e-9)
    assert kin.manipulability(qn, "invcondition") == pytest.approx(0.126838652761, rel=1e-9)


def test_jacobian_determinant_factorises_into_shoulder_elbow_wrist_terms():
    rng = np.random.default_rng(6)
    for q in _random_q(rng, 20):
        c2, c23, s23 = math.cos(q[1]), math.cos(q[1] + q[2]), math.sin(q[1] + q[2])
        rho = A2 * c2 + A3 * c23 - D4 * s23
        expected = A2 * math.hypot(A3, D4) * math.sin(q[2] + BETA) * rho * math.sin(q[4])
        assert np.linalg.det(kin.jacob0(q)) == pytest.approx(expected, rel=1e-9, abs=1e-14)
        # the determinant does not depend on the reference point (tool)
        assert np.linalg.det(kin.jacob0(q, _tool())) == pytest.approx(expected, rel=1e-9,
                                                                       abs=1e-14)


@pytest.mark.parametrize("use_tool", [False, True])
def test_jacob_dot_equals_derivative_of_jacobian_along_motion(use_tool):
    tool = _tool() if use_tool else None
    rng = np.random.default_rng(7)
    h = 1e-6
    for q in _random_q(rng, 10):
        qd = rng.uniform(-2.0, 2.0, 6)
        Jd_num = (kin.jacob0(q + h * qd, tool) - kin.jacob0(q - h * qd, tool)) / (2 * h)
        np.testing.assert_allclose(kin.jacob0_dot(q, qd, tool), Jd_num, atol=1e-8)
        np.testing.assert_allclose(kin.jacob_dot(q, qd, tool), Jd_num @ qd, atol=1e-8)
    # a generic value from roboticstoolbox-python 1.5.0 (jacob0_dot(q, qd) @ qd)
    q = np.array([0.3, -0.4, 0.5, 1.0, -0.7, 2.0])
    qd = np.array([0.5, -1.0, 0.7, 0.2, 1.5, -0.3])
    np.testing.assert_allclose(kin.jacob_dot(q, qd), [-0.467161045002, -0.14570054141,
                                                      0.129300592686, 0.410977072259,
                                                      1.277137586228, -0.59693770607],
                               atol=1e-11)


def test_jacob_dot_gives_end_effector_acceleration_of_a_joint_trajectory():
    # q(t) = q0 + v t + a t^2/2: xdd = J qdd + Jdot qd; compare with twice-differentiated FK
    q0, v, a = np.array([0.2, 0.5, -2.5, 0.4, 0.8, -0.3]), np.array(
        [0.3, -0.6, 0.9, 1.1, -0.4, 0.7]), np.array([0.5, 0.2, -0.3, 0.1, 0.6, -0.8])
    t, h = 0.3, 1e-4
    p = [kin.fkine(q0 + v * s + 0.5 * a * s * s)[:3, 3] for s in (t - h, t, t + h)]
    acc_num = (p[0] - 2 * p[1] + p[2]) / h**2
    q, qd = q0 + v * t + 0.5 * a * t * t, v + a * t
    acc = kin.jacob0(q) @ a + kin.jacob_dot(q, qd)
    np.testing.assert_allclose(acc[:3], acc_num, atol=1e-5)


# --------------------------------------------------------------------------- analytic IK

def test_ikine_analytic_returns_all_eight_exact_solutions_including_the_generating_one():
    rng = np.random.default_rng(8)
    n_generic = 0
    for q in _random_q(rng, 120):
        T = kin.fkine(q)
        sols = kin.ikine_analytic(T)
        assert sols.shape == (8, 6)
        n_generic += 1
        for s in sols:
            np.testing.assert_allclose(kin.fkine(s), T, atol=1e-9)
            # wrapped to (-pi, pi], except q2/q3 moved by 2 pi into their limits
            w = kin.wrap_to_pi(s)
            moved = ~np.isclose(s, w, rtol=0.0, atol=1e-15)
            assert not np.any(moved[[0, 3, 4, 5]])
            for j in np.flatnonzero(moved):
                assert JOINT_LIMITS[j, 0] <= s[j] <= JOINT_LIMITS[j, 1]
                assert not JOINT_LIMITS[j, 0] <= w[j] <= JOINT_LIMITS[j, 1]
        assert [kin.classify_configuration(s) for s in sols] == list(kin.CONFIGURATIONS)
        assert np.min(_angle_diff(sols, q).max(axis=1)) < 1e-8
    assert n_generic == 120


def test_ikine_analytic_with_tool_inverts_fkine_with_tool():
    rng = np.random.default_rng(9)
    tool = _tool()
    for q in _random_q(rng, 20):
        T = kin.fkine(q, tool)
        sols = kin.ikine_analytic(T, tool=tool)
        assert sols.shape == (8, 6)
        for s in sols:
            np.testing.assert_allclose(kin.fkine(s, tool), T, atol=1e-9)
        assert np.min(_angle_diff(sols, q).max(axis=1)) < 1e-8


def test_named_pose_configurations_follow_corke():
    # RVC: ikine6s(fkine(qn), 'ru') returns qn; qn is righty, elbow up, wrist not flipped.
    assert kin.classify_configuration(qn) == "run"
    assert kin.classify_configuration(qz) == "rdn"
    q = kin.ikine_analytic(kin.fkine(qn), config="run")
    assert q.shape == (1, 6)
    np.testing.assert_allclose(_angle_diff(q[0], qn), 0.0, atol=1e-12)
    flipped = kin.ikine_analytic(kin.fkine(qn), config="ruf")[0]
    np.testing.assert_allclose(_angle_diff(flipped, qn + [0, 0, 0, np.pi, -2 * qn[4], np.pi]),
                               0.0, atol=1e-12)


def test_configuration_letters_have_their_geometric_meaning():
    rng = np.random.default_rng(10)
    checked = 0
    for q in _random_q(rng, 60):
        for s in kin.ikine_analytic(kin.fkine(q)):
            label = kin.classify_configuration(s)
            c1, s1 = math.cos(s[0]), math.sin(s[0])
            F = kin.fkine_all(s)
            elbow, wc = F[2, :3, 3], F[6, :3, 3]
            rho = c1 * wc[0] + s1 * wc[1]                  # arm-plane horizontal coordinate
            assert (label[0] == "r") == (rho >= 0.0)
            if abs(rho) < 0.05:
                continue
            elbow_h = c1 * elbow[0] + s1 * elbow[1]
            line_z = wc[2] * elbow_h / rho                 # shoulder -> wrist line at the elbow
            assert (label[1] == "u") == (elbow[2] > line_z)
            assert (label[2] == "n") == (s[4] >= 0.0)
            checked += 1
    assert checked > 300


def test_config_selection_round_trips_every_solution():
    rng = np.random.default_rng(11)
    for q in _random_q(rng, 30):
        T = kin.fkine(q)
        for s in kin.ikine_analytic(T):
            one = kin.ikine_analytic(T, config=kin.classify_configuration(s))
            assert one.shape == (1, 6)
            np.testing.assert_allclose(one[0], s, atol=1e-14)
        assert kin.ikine_analytic(T, config="r").shape == (4, 6)
        assert kin.ikine_analytic(T, config="LD").shape == (2, 6)


def test_respect_limits_keeps_exactly_the_solutions_inside_joint_limits():
    rng = np.random.default_rng(12)
    dropped = 0
    for q in _random_q(rng, 60):
        T = kin.fkine(q)
        all_sols = kin.ikine_analytic(T)
        inside = kin.ikine_analytic(T, respect_limits=True)
        lo, hi = JOINT_LIMITS[:, 0] - 1e-12, JOINT_LIMITS[:, 1] + 1e-12
        mask = np.all((all_sols >= lo) & (all_sols <= hi), axis=1)
        np.testing.assert_array_equal(inside, all_sols[mask])
        assert np.min(_angle_diff(inside, q).max(axis=1)) < 1e-8   # q itself is inside limits
        dropped += 8 - len(inside)
    assert dropped > 0


def test_representation_moves_q2_q3_into_limits():
    # q2 = 200 deg and q3 = -200 deg are inside the limits only in that representation
    q = np.deg2rad([10.0, 200.0, -200.0, 20.0, 30.0, 250.0])
    sols = kin.ikine_analytic(kin.fkine(q), respect_limits=True)
    match = sols[np.argmin(_angle_diff(sols, q).max(axis=1))]
    np.testing.assert_allclose(match[:5], q[:5], atol=1e-9)
    assert match[5] == pytest.approx(q[5] - 2 * np.pi, abs=1e-9)     # q6 kept in (-pi, pi]


def test_ikine_analytic_out_of_reach_returns_no_solution():
    for p in ([2.0, 0.0, 0.0], [0.5, 0.5, 0.8], [0.0, 0.0, 0.4], [0.1, 0.05, -0.3]):
        T = np.eye(4)
        T[:3, 3] = p
        for config in (None, "run", "l"):
            assert kin.ikine_analytic(T, config=config).shape == (0, 6)
    # just inside the outer reach sphere there are solutions
    T = kin.fkine(qs)
    assert kin.ikine_analytic(T).shape[0] >= 4


def test_wrist_singularity_gives_consistent_q4_hint_and_merged_flip():
    q = np.array([0.4, 0.6, -2.6, 0.9, 0.0, -0.5])        # "ru", q5 = 0
    T = kin.fkine(q)
    for hint in (0.0, 0.9, -1.2):
        sols = kin.ikine_analytic(T, q4_hint=hint)
        # only the "ru" branch is singular (the other arm/elbow branches have another
        # forearm direction): its n and f coincide, so 7 solutions instead of 8
        assert sols.shape == (7, 6)
        for s in sols:
            np.testing.assert_allclose(kin.fkine(s), T, atol=1e-12)
        labels = [kin.classify_configuration(s) for s in sols]
        singular = [s for s in sols if abs(s[4]) < 1e-12]
        assert len(singular) == 1 and all(abs(s[4]) > 0.1 for s in sols if abs(s[4]) >= 1e-12)
        s = singular[0]
        assert s[3] == pytest.approx(kin.wrap_to_pi(hint), abs=1e-15)   # q4 from the hint
        np.testing.assert_allclose(s[:3], q[:3], atol=1e-12)             # q: same arm ...
        assert _angle_diff(s[3] + s[5], q[3] + q[5]) < 1e-12              # ... and q4 + q6
        assert labels.count("run") + labels.count("ruf") == 1
        for config in ("run", "ruf", "ru"):                  # both wrist letters give it
            np.testing.assert_allclose(kin.ikine_analytic(T, config=config, q4_hint=hint),
                                       [s], atol=1e-14)
        for other in sols:
            np.testing.assert_allclose(kin.ikine_analytic(
                T, config=kin.classify_configuration(other), q4_hint=hint), [other], atol=1e-14)


def test_closest_solution_picks_neighbour_and_unwraps_q6():
    q = np.deg2rad([20.0, 50.0, -160.0, 30.0, 40.0, 250.0])
    sols = kin.ikine_analytic(kin.fkine(q))
    best = kin.closest_solution(sols, q + 0.05)
    np.testing.assert_allclose(best, q, atol=1e-9)         # q6 = 250 deg, not -110 deg
    assert best[5] > np.pi
    # without unwrapping the rows are compared as returned (q6 in (-pi, pi])
    wrapped = kin.closest_solution(sols, q + 0.05, unwrap=False)
    assert any(np.array_equal(wrapped, s) for s in sols)
    with pytest.raises(ValueError, match="solutions"):
        kin.closest_solution(np.zeros((0, 6)), q)


# --------------------------------------------------------------------------- numerical IK

def test_ikine_numeric_converges_from_nearby_guess_to_the_exact_pose():
    rng = np.random.default_rng(13)
    for q in _random_q(rng, 40):
        T = kin.fkine(q)
        res = kin.ikine_numeric(T, q + rng.normal(0.0, 0.15, 6))
        assert res.success and res.reason == "converged"
        assert res.residual <= 1e-10
        np.testing.assert_allclose(kin.fkine(res.q), T, atol=1e-10)
        assert 0 < res.iterations < 50
        assert res.manipulability > 0.0


def test_ikine_numeric_with_position_mask_ignores_orientation():
    T = kin.fkine(qn)
    T_goal = T.copy()
    T_goal[:3, :3] = np.eye(3)                             # a different orientation, masked out
    res = kin.ikine_numeric(T_goal, qn + 0.1, mask=[1, 1, 1, 0, 0, 0])
    assert res.success
    np.testing.assert_allclose(kin.fkine(res.q)[:3, 3], T[:3, 3], atol=1e-10)


def test_ikine_numeric_stopped_early_reports_iteration_limit():
    target = np.array([-0.5, 1.2, -1.8, 1.0, -0.6, 2.0])
    res = kin.ikine_numeric(kin.fkine(target), qn, max_iter=2)
    assert not res.success and res.reason == "iteration limit" and res.iterations == 2
    assert res.residual > 1e-3 and res.min_singular_value > 1e-3
    full = kin.ikine_numeric(kin.fkine(target), qn)
    assert full.success and full.iterations > 2


@pytest.mark.parametrize("p", [[2.0, 0.0, 0.0], [0.0, 0.0, 2.0], [0.6, 0.6, 0.7],
                               [0.0, 0.0, 0.3], [0.05, 0.0, 0.1]])
def test_ikine_numeric_reports_out_of_reach_never_a_wrong_answer(p):
    T = np.eye(4)
    T[:3, 3] = p
    res = kin.ikine_numeric(T, qn)
    assert not res.success
    assert res.reason == "out of reach"
    assert res.residual > 0.1
    assert np.linalg.norm(kin.fkine(res.q)[:3, 3] - p) > 0.1
    assert kin.ikine_analytic(T).shape == (0, 6)          # analytic IK agrees


def test_ikine_numeric_stuck_at_wrist_singularity_reports_singular():
    # From qz (q5 = 0, axes 4 and 6 vertical) a rotation about x0 is the lost direction: the
    # gradient J^T e is exactly zero, so LM cannot move although the pose is reachable.
    Rx = np.array([[1, 0, 0], [0, math.cos(0.3), -math.sin(0.3)],
                   [0, math.sin(0.3), math.cos(0.3)]])
    T = kin.fkine(qz)
    T[:3, :3] = Rx @ T[:3, :3]
    assert kin.ikine_analytic(T).shape[0] == 8
    res = kin.ikine_numeric(T, qz)
    assert not res.success
    assert res.reason == "singular"
    assert res.min_singular_value < 1e-9 and res.manipulability < 1e-12
    assert res.residual == pytest.approx(0.3, rel=1e-9)
    # the same target from a guess off the singularity converges
    good = kin.ikine_numeric(T, qn)
    assert good.success
    np.testing.assert_allclose(kin.fkine(good.q), T, atol=1e-10)


def test_ikine_numeric_near_wrist_singularity_reports_are_consistent():
    rng = np.random.default_rng(14)
    for _ in range(15):
        q = _random_q(rng, 1)[0]
        q[4] = rng.choice([0.0, 1e-9, -1e-6])
        T = kin.fkine(q)
        res = kin.ikine_numeric(T, q + rng.normal(0.0, 0.05, 6))
        err = kin.pose_error(T, kin.fkine(res.q))
        assert res.residual == pytest.approx(np.linalg.norm(err), rel=1e-9, abs=1e-15)
        if res.success:
            assert res.reason == "converged" and res.residual <= 1e-10
        else:
            assert res.reason in ("singular", "iteration limit")
            assert res.min_singular_value < 1e-4


# --------------------------------------------------------------------------- measures

def test_manipulability_vanishes_at_wrist_singularity_and_is_positive_at_qn():
    q = qn.copy()
    q[4] = 0.0
    for method in kin.MANIPULABILITY_METHODS:
        assert kin.manipulability(q, method) < 1e-12
        assert kin.manipulability(qn, method) > 0.05
    # the wrist singularity does not affect positioning of the wrist centre
    assert kin.manipulability(q, "minsingular", axes="trans") > 0.05
    # nor orientation alone: z0, z1 (= z2) and z4 still span R^3; the rank is lost in the
    # coupling of the two blocks
    assert kin.manipulability(q, "minsingular", axes="rot") > 0.5
    with pytest.raises(ValueError, match="yoshikawa.*minsingular.*invcondition"):
        kin.manipulability(qn, "asada")
    with pytest.raises(ValueError, match="axes"):
        kin.manipulability(qn, axes="xyz")


def _q_shoulder_singular():
    q3 = -1.0
    # rho = a2 c2 + a3 c23 - d4 s23 = 0 -> solve for q2 by bisection-free closed form
    u, w = A2 + A3 * math.cos(q3) - D4 * math.sin(q3), A3 * math.sin(q3) + D4 * math.cos(q3)
    q2 = math.atan2(u, w)                  # u c2 - w s2 = 0
    return np.array([0.3, q2, q3, 0.5, 0.7, 0.2])


@pytest.mark.parametrize("kind, q", [
    ("wrist", np.array([0.3, 0.8, -2.4, 0.7, 0.0, -0.4])),
    ("elbow", np.array([0.3, 0.5, -BETA, 0.7, 0.9, -0.4])),           # stretched
    ("elbow", np.array([0.3, 0.5, np.pi - BETA, 0.7, 0.9, -0.4])),    # folded
    ("shoulder", _q_shoulder_singular()),
])
def test_singularity_classification_and_rank_loss(kind, q):
    assert kin.singularities(q) == (kind,)
    assert kin.singularity_measures(q)[kind] < 1e-12
    assert np.linalg.svd(kin.jacob0(q), compute_uv=False)[-1] < 1e-9
    if kind == "shoulder":     # the wrist centre is at horizontal distance d3 from z0
        assert math.hypot(*kin.fkine(q)[:2, 3]) == pytest.approx(D3, abs=1e-12)
    if kind == "elbow":        # shoulder-to-wrist distance is a2 + L or |a2 - L|
        F = kin.fkine_all(q)
        d = np.linalg.norm(F[6, :3, 3] - F[1, :3, 3] - D3 * F[2, :3, 2])
        L = math.hypot(A3, D4)
        assert min(abs(d - (A2 + L)), abs(d - abs(A2 - L))) < 1e-12


def test_no_singularity_reported_at_qn_and_generic_poses():
    assert kin.singularities(qn) == ()
    m = kin.singularity_measures(qn)
    assert min(m.values()) > 0.5
    rng = np.random.default_rng(15)
    for q in _random_q(rng, 20):
        m = kin.singularity_measures(q)
        smin = np.linalg.svd(kin.jacob0(q), compute_uv=False)[-1]
        if min(m.values()) > 1e-2:
            assert kin.singularities(q) == ()
            assert smin > 1e-4


# --------------------------------------------------------------------------- input checks

@pytest.mark.parametrize("bad", [np.zeros(5), np.zeros((6, 1)), 0.3, [0, 0, 0, np.nan, 0, 0],
                                 "abcdef"])
def test_bad_joint_vector_raises_naming_q(bad):
    for fn in (kin.fkine, kin.fkine_all, kin.jacob0, kin.classify_configuration,
               kin.singularity_measures, kin.manipulability):
        with pytest.raises(ValueError, match=r"^q "):
            fn(bad)
    with pytest.raises(ValueError, match=r"^qd "):
        kin.jacob_dot(qn, bad)
    with pytest.raises(ValueError, match=r"^q0 "):
        kin.ikine_numeric(kin.fkine(qn), bad)


def test_bad_transform_raises_naming_T_or_tool():
    T = kin.fkine(qn)
    skewed = T.copy()
    skewed[0, 0] += 1e-3
    bottom = T.copy()
    bottom[3, 0] = 0.5
    reflect = T.copy()
    reflect[:3, 0] *= -1.0
    for bad in (skewed, bottom, reflect, T[:3], np.full((4, 4), np.nan)):
        with pytest.raises(ValueError, match=r"^T "):
            kin.ikine_analytic(bad)
        with pytest.raises(ValueError, match=r"^T "):
            kin.ikine_numeric(bad, qn)
        with pytest.raises(ValueError, match=r"^tool "):
            kin.fkine(qn, tool=bad)
    with pytest.raises(ValueError, match=r"^Q "):
        kin.fkine_many(np.zeros((3, 5)))


def test_bad_options_raise_naming_the_parameter():
    T = kin.fkine(qn)
    for config in ("lux", "lrn", "uud", 3):
        with pytest.raises(ValueError, match="config"):
            kin.ikine_analytic(T, config=config)
    with pytest.raises(ValueError, match="mask"):
        kin.ikine_numeric(T, qn, mask=[0, 0, 0, 0, 0, 0])
    with pytest.raises(ValueError, match="tol"):
        kin.ikine_numeric(T, qn, tol=0.0)
    with pytest.raises(ValueError, match="max_iter"):
        kin.ikine_numeric(T, qn, max_iter=0)
    with pytest.raises(ValueError, match="tol"):
        kin.singularities(qn, tol=-1.0)
