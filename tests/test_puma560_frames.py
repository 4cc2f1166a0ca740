"""The plant's Drake frames and the DH kinematics module describe the same robot."""

from __future__ import annotations

import numpy as np
import pytest

from drake_robctl.kinematics import puma560 as kin
from drake_robctl.plants.puma560 import fkine_plant, jacob0_plant, make_puma560_plant
from drake_robctl.robot_data.puma560 import JOINT_LIMITS


@pytest.fixture(scope="module")
def plant():
    return make_puma560_plant()


def _random_q(rng, n):
    return rng.uniform(JOINT_LIMITS[:, 0], JOINT_LIMITS[:, 1], size=(n, 6))


def test_plant_flange_pose_equals_dh_fkine(plant):
    for q in _random_q(np.random.default_rng(1), 50):
        np.testing.assert_allclose(fkine_plant(plant, q), kin.fkine(q), atol=1e-12)


def test_plant_jacobian_equals_dh_jacobian(plant):
    for q in _random_q(np.random.default_rng(2), 50):
        np.testing.assert_allclose(jacob0_plant(plant, q), kin.jacob0(q), atol=1e-12)


def test_plant_manipulability_vanishes_at_wrist_singularity(plant):
    q = np.array([0.3, 0.7, -1.2, 0.4, 0.0, -0.2])
    J = jacob0_plant(plant, q)
    assert np.linalg.svd(J, compute_uv=False).min() < 1e-12  # sqrt(det JJᵀ) is round-off limited
    assert kin.manipulability(q) < 1e-12
