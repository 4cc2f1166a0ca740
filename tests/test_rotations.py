"""Rotations and orientation errors (drake_robctl.rotations), against closed forms and scipy's
independent implementation, and the rotation/transform validators (drake_robctl.validation)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix
from scipy.spatial.transform import Rotation

from drake_robctl.kinematics import puma560 as kin
from drake_robctl.rotations import (orientation_error, quaternion_wxyz, rotation_from_vector,
                                    rotation_vector)
from drake_robctl.validation import as_rotation_matrix, as_transform_matrix

AXES = np.eye(3)


def axis_angle_cases(rng, n=200):
    """(unit axis, angle) pairs over (0, π): generic, tiny and near-π angles."""
    cases = []
    for k in range(n):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = (rng.uniform(0.0, np.pi), 10 ** rng.uniform(-9, -3), np.pi - 10 ** rng.uniform(-7, -2))[k % 3]
        cases.append((axis, angle))
    return cases


def rot(axis, angle) -> np.ndarray:
    """exp([axis·angle]×) by Rodrigues' formula (closed form, independent of the package)."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def random_rotation(rng) -> np.ndarray:
    return Rotation.random(random_state=rng).as_matrix()


# ---------------------------------------------------------------------- log, exp, quaternion
def test_rotation_vector_is_the_axis_times_the_angle_at_every_angle():
    """θ k̂ of Rodrigues' exp([θ k̂]×), to a few ulps, including θ → 0 and θ → π."""
    for axis, angle in axis_angle_cases(np.random.default_rng(0)):
        r = rotation_vector(rot(axis, angle))
        np.testing.assert_allclose(r, angle * axis, rtol=0, atol=4e-15 * max(1.0, angle))


def test_rotation_vector_agrees_with_scipy():
    rng = np.random.default_rng(1)
    for _ in range(200):
        R = random_rotation(rng)
        np.testing.assert_allclose(rotation_vector(R), Rotation.from_matrix(R).as_rotvec(), atol=1e-13)


def test_quaternion_is_scipys_with_nonnegative_scalar_part():
    rng = np.random.default_rng(2)
    for _ in range(100):
        R = random_rotation(rng)
        x, y, z, w = Rotation.from_matrix(R).as_quat()        # scipy: scalar last
        expected = np.array([w, x, y, z]) * (1.0 if w >= 0 else -1.0)
        q = quaternion_wxyz(RotationMatrix(R))
        np.testing.assert_allclose(q, expected, atol=1e-14)
        assert q[0] >= 0.0 and np.linalg.norm(q) == pytest.approx(1.0, abs=1e-15)


def test_exp_map_is_rodrigues_and_inverts_the_log():
    rng = np.random.default_rng(3)
    for axis, angle in axis_angle_cases(rng, 60):
        R = rotation_from_vector(angle * axis)
        np.testing.assert_allclose(R, rot(axis, angle), atol=1e-15)
        np.testing.assert_allclose(rotation_vector(R), angle * axis, atol=4e-15)
    np.testing.assert_array_equal(rotation_from_vector(np.zeros(3)), np.eye(3))


# ---------------------------------------------------------------------- orientation error
@pytest.mark.parametrize("representation", ["axis_angle", "quaternion"])
def test_orientation_error_is_the_rotation_still_to_be_made(representation):
    """R_d = exp([θ k̂]×) R gives θ k̂ (axis-angle) or 2 sin(θ/2) k̂ (quaternion), in the base frame."""
    rng = np.random.default_rng(4)
    for axis, angle in axis_angle_cases(rng, 90):
        R = random_rotation(rng)
        e = orientation_error(rot(axis, angle) @ R, R, representation)
        size = angle if representation == "axis_angle" else 2.0 * math.sin(angle / 2)
        np.testing.assert_allclose(e, size * axis, atol=1e-14)
        assert np.abs(orientation_error(R, R, representation)).max() < 1e-15


def test_orientation_error_has_no_wraparound_near_pi():
    eps = 1e-3
    # yaw angles π - ε and -π + ε are 2ε apart; an Euler-angle difference would say 2π - 2ε
    e = orientation_error(rot(AXES[2], np.pi - eps), rot(AXES[2], -np.pi + eps))
    np.testing.assert_allclose(e, [0.0, 0.0, -2 * eps], atol=1e-14)
    # the size is continuous through a relative rotation of π
    R = random_rotation(np.random.default_rng(5))
    k = np.array([0.3, -0.5, 0.8])
    sizes = [np.linalg.norm(orientation_error(rot(k, a) @ R, R)) for a in (np.pi - eps, np.pi, np.pi + eps)]
    np.testing.assert_allclose(sizes, [np.pi - eps, np.pi, np.pi - eps], atol=1e-13)


@pytest.mark.parametrize("representation, lyapunov", [
    ("axis_angle", lambda R_d, R: 0.5 * np.linalg.norm(rotation_vector(R_d @ R.T)) ** 2),
    ("quaternion", lambda R_d, R: 4.0 * (1.0 - quaternion_wxyz(R_d @ R.T)[0])),
])
def test_orientation_error_is_minus_the_gradient_of_its_lyapunov_term(representation, lyapunov):
    """For a constant R_d and Ṙ = [ω]× R: d/dt ½θ² = -e_Oᵀω (axis-angle), d/dt 4(1 - w) = -e_Oᵀω."""
    rng = np.random.default_rng(6)
    h = 1e-6
    for _ in range(10):
        R_d, R0 = random_rotation(rng), random_rotation(rng)
        omega = rng.normal(size=3)
        V = [lyapunov(R_d, rot(omega, s * np.linalg.norm(omega)) @ R0) for s in (-h, h)]
        dV = (V[1] - V[0]) / (2 * h)
        assert dV == pytest.approx(-orientation_error(R_d, R0, representation) @ omega, abs=1e-7)


def test_orientation_error_rejects_bad_input():
    with pytest.raises(ValueError, match="R_desired"):
        orientation_error(np.ones((3, 3)), np.eye(3))
    with pytest.raises(ValueError, match="representation"):
        orientation_error(np.eye(3), np.eye(3), "euler")
    with pytest.raises(ValueError, match="R must be a proper rotation"):
        rotation_vector(np.diag([1.0, 1.0, -1.0]))                # a reflection


def test_numerical_ik_pose_error_uses_the_same_orientation_error():
    rng = np.random.default_rng(7)
    for _ in range(5):
        T_goal, T = kin.fkine(rng.uniform(-1, 1, 6)), kin.fkine(rng.uniform(-1, 1, 6))
        e = kin.pose_error(T_goal, T)
        np.testing.assert_allclose(e[:3], T_goal[:3, 3] - T[:3, 3])
        np.testing.assert_allclose(e[3:], Rotation.from_matrix(T_goal[:3, :3] @ T[:3, :3].T).as_rotvec(),
                                   atol=1e-13)


# ---------------------------------------------------------------------- validators
def test_rotation_and_transform_validators_accept_drake_types_and_name_the_parameter():
    R = random_rotation(np.random.default_rng(8))
    np.testing.assert_array_equal(as_rotation_matrix("R", RotationMatrix(R)), RotationMatrix(R).matrix())
    X = RigidTransform(RotationMatrix(R), [0.1, 0.2, 0.3])
    np.testing.assert_array_equal(as_transform_matrix("X", X), X.GetAsMatrix4())
    np.testing.assert_array_equal(as_transform_matrix("X", None, allow_none=True), np.eye(4))
    with pytest.raises(ValueError, match="R_goal must be a 3x3"):
        as_rotation_matrix("R_goal", np.eye(4))
    with pytest.raises(ValueError, match="R_goal must be a proper rotation"):
        as_rotation_matrix("R_goal", 1.01 * np.eye(3))
    bad = np.eye(4)
    bad[3, 0] = 1.0
    with pytest.raises(ValueError, match=r"tool must have last row \[0, 0, 0, 1\]"):
        as_transform_matrix("tool", bad)
    bad = np.eye(4)
    bad[:3, :3] = np.diag([1.0, -1.0, 1.0])
    with pytest.raises(ValueError, match=r"tool\[:3, :3\] must be a proper rotation"):
        as_transform_matrix("tool", bad)
    with pytest.raises(ValueError, match="tool must be finite"):
        as_transform_matrix("tool", np.full((4, 4), np.nan))
