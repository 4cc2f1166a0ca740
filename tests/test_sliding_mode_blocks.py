"""The nonlinear blocks of the sliding-mode scheme (Fig. 4.2): closed-form outputs, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from drake_robctl.controllers import QuadraticForm, RobustCompensation


def _output(system, value):
    context = system.CreateDefaultContext()
    system.get_input_port().FixValue(context, value)
    return system.get_output_port().Eval(context).copy()


@pytest.mark.parametrize("z, expected", [
    ([3e-3, -4e-3, 0.0], 2.0 * np.array([0.6, -0.8, 0.0])),      # ‖z‖ = 5e-3 ≥ ε: ρ z/‖z‖
    ([3e-4, -4e-4, 0.0], 2.0 * np.array([0.3, -0.4, 0.0])),      # ‖z‖ < ε = 1e-3: ρ z/ε
    ([0.0, 0.0, 0.0], np.zeros(3)),
])
def test_robust_compensation_is_rho_z_over_max_of_norm_and_layer(z, expected):
    np.testing.assert_allclose(_output(RobustCompensation(3, 2.0, 1e-3), z), expected, rtol=1e-14)


def test_pure_switching_is_unit_length_times_rho_and_zero_at_zero():
    block = RobustCompensation(2, 3.0)
    assert np.linalg.norm(_output(block, [1e-9, -2e-9])) == pytest.approx(3.0)
    np.testing.assert_array_equal(_output(block, [0.0, 0.0]), [0.0, 0.0])


def test_quadratic_form_value():
    Q = np.array([[2.0, 0.5], [0.5, 1.0]])
    x = np.array([0.3, -1.2])
    assert _output(QuadraticForm(Q), x)[0] == pytest.approx(x @ Q @ x, rel=1e-14)


@pytest.mark.parametrize("args, match", [
    ((0, 1.0), "size"), ((2, 0.0), "rho"), ((2, 1.0, -1e-3), "boundary_layer")])
def test_robust_compensation_rejects_bad_parameters(args, match):
    with pytest.raises(ValueError, match=match):
        RobustCompensation(*args)


@pytest.mark.parametrize("Q", [np.ones(3), np.ones((2, 3)), np.array([[1.0, 2.0], [2.0, 1.0]])])
def test_quadratic_form_rejects_non_spd_matrices(Q):
    with pytest.raises(ValueError, match="Q"):
        QuadraticForm(Q)
