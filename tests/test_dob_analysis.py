"""Sensitivity analysis of the P-D servo with disturbance observer (Gorez & Galardini 1991)."""

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from scipy import signal

from drake_robctl.analysis import dob_sensitivity as ds
from drake_robctl.analysis import dob_transfer_functions as tf
from drake_robctl.experiments import dob_figures


def _random_parameters(rng, n):
    return dict(
        zeta=rng.uniform(0.1, 2.0, n),
        w=np.exp(rng.uniform(np.log(0.1), np.log(10.0), n)),
        delta=rng.uniform(-1.5, 12.0, n),
        beta=rng.uniform(-1.0, 2.0, n),
        gamma=rng.uniform(-4.0, 3.0, n),
    )


def test_routh_hurwitz_bounds_agree_with_roots_and_routh_table():
    rng = np.random.default_rng(20240603)
    p = _random_parameters(rng, 4000)
    checked = stable_count = 0
    for zeta, w, delta, beta, gamma in zip(p["zeta"], p["w"], p["delta"], p["beta"], p["gamma"]):
        b = ds.stability_bounds(zeta, w, beta, gamma)
        # Skip the thin band at a boundary where the root test is ill-conditioned.
        tol = 1e-3
        if (abs(delta - b.delta_min) < tol or abs(delta - b.delta_max) < tol * max(1.0, abs(b.delta_max))
                or abs(gamma - b.gamma_min) < tol * max(1.0, abs(b.gamma_min))):
            continue
        coeffs = ds.characteristic_polynomial(zeta, w, delta, beta, gamma)
        by_roots = bool(np.all(np.roots(coeffs).real < 0.0))
        by_table = ds.routh_hurwitz_stable(coeffs)
        by_bounds = ds.is_stable_by_bounds(zeta, w, delta, beta, gamma)
        assert by_roots == by_bounds == by_table, (zeta, w, delta, beta, gamma)
        checked += 1
        stable_count += by_roots
    # Both outcomes well represented, so the comparison means something.
    assert checked > 3900
    assert 0.2 * checked < stable_count < 0.8 * checked


def test_last_routh_bound_is_the_a2a1_minus_a3a0_condition():
    # Polynomial identity a2·a1 − a3·a0 = W·(δ_max − δ), checked at random points.
    rng = np.random.default_rng(7)
    p = _random_parameters(rng, 200)
    for zeta, w, delta, beta, gamma in zip(p["zeta"], p["w"], p["delta"], p["beta"], p["gamma"]):
        a3, a2, a1, a0 = ds.characteristic_polynomial(zeta, w, delta, beta, gamma)
        delta_max = ds.stability_bounds(zeta, w, beta, gamma).delta_max
        assert a2 * a1 - a3 * a0 == pytest.approx(w * (delta_max - delta), rel=1e-10, abs=1e-10)
        table = ds.routh_table([a3, a2, a1, a0])
        np.testing.assert_allclose(table[:, 0], [a3, a2, (a2 * a1 - a3 * a0) / a2, a0], rtol=1e-12)


def test_routh_table_of_a_known_unstable_quartic():
    # (s − 1)(s + 2)(s² + s + 1) has one right-half-plane root: one sign change.
    coeffs = np.polymul(np.polymul([1.0, -1.0], [1.0, 2.0]), [1.0, 1.0, 1.0])
    first = ds.routh_table(coeffs)[:, 0]
    assert np.sum(np.diff(np.sign(first)) != 0) == 1
    assert not ds.routh_hurwitz_stable(coeffs)
    assert ds.routh_hurwitz_stable(np.polymul([1.0, 3.0], [1.0, 2.0, 5.0]))


@pytest.mark.parametrize("zeta, w, omega_n", [(1.0, 2.0, 10.0), (0.7, 0.5, 3.0), (1.5, 4.0, 50.0)])
def test_nominal_characteristic_polynomial_factors_into_observer_and_servo(zeta, w, omega_n):
    pc = ds.characteristic_polynomial(zeta, w, omega_n=omega_n)
    expected = np.polymul([1.0, w * omega_n], [1.0, 2.0 * zeta * omega_n, omega_n ** 2])
    np.testing.assert_allclose(pc, expected, rtol=1e-14)
    roots = np.sort_complex(ds.characteristic_roots(zeta, w, omega_n=omega_n))
    expected_roots = np.sort_complex(np.append(np.roots([1.0, 2 * zeta * omega_n, omega_n ** 2]),
                                               -w * omega_n))
    np.testing.assert_allclose(roots, expected_roots, rtol=1e-6)


def test_nominal_tracking_is_as_without_observer_and_regulation_gains_a_zero():
    omega_n, zeta, omega_r = 10.0, 1.0, 25.0
    freqs = np.array([0.3, 3.0, 10.0, 40.0])
    _, full = signal.freqresp(tf.tracking_tf(omega_n, zeta, omega_r), freqs)
    _, reduced = signal.freqresp(tf.nominal_tracking_tf(omega_n, zeta), freqs)
    np.testing.assert_allclose(full, reduced, rtol=1e-12)
    s = 1j * freqs
    np.testing.assert_allclose(reduced, (2 * zeta * omega_n * s + omega_n ** 2)
                               / (s ** 2 + 2 * zeta * omega_n * s + omega_n ** 2), rtol=1e-12)
    _, reg = signal.freqresp(tf.regulation_tf(omega_n, zeta, omega_r), freqs)
    _, reg_nominal = signal.freqresp(tf.nominal_regulation_tf(omega_n, zeta, omega_r), freqs)
    np.testing.assert_allclose(reg, reg_nominal, rtol=1e-12)
    # With feed-forward of the desired acceleration the nominal tracking is exactly 1.
    _, ff = signal.freqresp(tf.tracking_tf(omega_n, zeta, omega_r, acceleration_feedforward=True),
                            freqs)
    np.testing.assert_allclose(ff, 1.0, rtol=1e-12)


@pytest.mark.parametrize("delta, beta, gamma", [(0.5, 0.3, 0.0), (-0.4, 0.0, 0.2), (1.0, 1.0, 0.5)])
def test_mismatch_keeps_unit_tracking_gain_and_rejects_constant_load(delta, beta, gamma):
    omega_n, zeta, omega_r = 10.0, 1.0, 20.0
    ft = tf.tracking_tf(omega_n, zeta, omega_r, delta, beta, gamma)
    fr = tf.regulation_tf(omega_n, zeta, omega_r, delta, beta, gamma)
    assert np.polyval(ft.num, 0.0) / np.polyval(ft.den, 0.0) == pytest.approx(1.0, rel=1e-12)
    assert np.polyval(fr.num, 0.0) == 0.0
    # F_t = F_c · F̂_t (eq. 9): the mismatch only multiplies by a common factor.
    s = 2.0j
    pc = ds.characteristic_polynomial(zeta, omega_r / omega_n, delta, beta, gamma, omega_n=omega_n)
    fc = (s + omega_r) * (s ** 2 + 2 * zeta * omega_n * s + omega_n ** 2) / np.polyval(pc, s)
    ft_hat = tf.nominal_tracking_tf(omega_n, zeta)
    assert np.polyval(ft.num, s) / np.polyval(ft.den, s) == pytest.approx(
        fc * np.polyval(ft_hat.num, s) / np.polyval(ft_hat.den, s), rel=1e-12)


def test_mismatch_coefficients_follow_eqs_11_12():
    c = ds.mismatch_coefficients(inertia=0.3, inertia_estimate=0.2, omega_n=10.0, damping=0.4,
                                 stiffness=5.0)
    assert c.delta == pytest.approx(0.5)
    assert c.beta == pytest.approx(0.4 / (0.2 * 10.0))
    assert c.gamma == pytest.approx(5.0 / (0.2 * 100.0))
    with pytest.raises(ValueError, match="inertia_estimate"):
        ds.mismatch_coefficients(0.3, 0.0, 10.0)


def test_doubled_inertia_at_w_one_gives_damping_one_half():
    # δ = 1, W = 1, ζ = 1: Pc/ωn³ = 2σ³ + 3σ² + 3σ + 1 = (2σ + 1)(σ² + σ + 1).
    roots = np.sort_complex(ds.characteristic_roots(1.0, 1.0, 1.0))
    expected = np.sort_complex(np.array([-0.5, -0.5 + 0.5j * np.sqrt(3), -0.5 - 0.5j * np.sqrt(3)]))
    np.testing.assert_allclose(roots, expected, atol=1e-12)
    assert ds.damping_ratios(roots).min() == pytest.approx(0.5, abs=1e-12)
    assert ds.time_constants(roots).max() == pytest.approx(2.0, abs=1e-12)


def test_min_damping_over_paper_grid_is_one_half():
    # Paper: "the actual damping factor is always better than 0.5" (ζ = 1, γ = 0).
    # Measured: exactly 0.5, at the grid corner W = 1, δ = 1 (β = 0).
    grid = ds.sensitivity_grid()
    assert grid.stable.all()
    zmap = grid.min_damping_map
    assert zmap.min() == pytest.approx(0.5, abs=1e-9)
    i, j = np.unravel_index(np.argmin(zmap), zmap.shape)
    assert grid.bandwidth_ratios[i] == pytest.approx(1.0) and grid.delta_values[j] == 1.0
    assert ds.min_damping() == pytest.approx(0.5, abs=1e-9)
    # Friction β ∈ [0, 1] (our reading of Fig. 6) does not lower it.
    assert ds.min_damping(beta_values=np.linspace(0.0, 1.0, 11)) == pytest.approx(0.5, abs=1e-9)
    # Overestimating the inertia (δ < 0) is the robust side: damping >= 0.75 there.
    assert zmap[:, grid.delta_values <= 0.0].min() > 0.75


def _slowest_time_constant(coefficients):
    """−1/max Re(s) over the roots of a polynomial (descending coefficients), by numpy.roots."""
    return -1.0 / np.roots(coefficients).real.max()


def _pc_in_sigma(zeta, w, delta, beta, gamma):
    """Eq. 10 in σ = s/ωn, written out: (1+δ)σ³ + (2ζ + W + β)σ² + (1 + 2ζW + γ)σ + W."""
    return [1.0 + delta, 2.0 * zeta + w + beta, 1.0 + 2.0 * zeta * w + gamma, w]


def test_max_time_constant_ratio_over_paper_grid():
    # Paper: "the response time better than twice its nominal value".
    # β = 0: the largest ratio to the nominal Pc is at W = 1, δ = 1, where
    # Pc = (2σ + 1)(σ² + σ + 1) (slowest root −1/2) against (σ + 1)³: exactly 2.
    assert ds.max_time_constant_ratio() == pytest.approx(2.0, rel=1e-9)
    # Against the servo alone (s² + 2ζs + 1, time constant 1) the slow observer root at
    # W = 0.5, δ = 1 counts: eq. 10 there is 2σ³ + 2.5σ² + 2σ + 0.5.
    servo = _slowest_time_constant(_pc_in_sigma(1.0, 0.5, 1.0, 0.0, 0.0))
    assert ds.max_time_constant_ratio(reference="servo") == pytest.approx(servo, rel=1e-9)
    # With friction β ∈ [0, 1] (our reading of Fig. 6) the ratio exceeds 2: at W = 1,
    # δ = −0.5, β = 1, Pc = 0.5σ³ + 4σ² + 3σ + 1 against (σ + 1)³ (time constant 1).
    beta01 = _slowest_time_constant(_pc_in_sigma(1.0, 1.0, -0.5, 1.0, 0.0))
    assert beta01 > 2.5
    assert ds.max_time_constant_ratio(beta_values=np.linspace(0.0, 1.0, 21)) == pytest.approx(
        beta01, rel=1e-9)
    with pytest.raises(ValueError, match="reference"):
        ds.sensitivity_grid().time_constant_ratio_map("slowest")


def test_time_constant_ratio_grid_agrees_with_numpy_roots_point_by_point():
    # The vectorized grid (companion eigenvalues, closed-form nominal roots) against
    # numpy.roots of eq. 10 written out, on a sub-grid with friction.
    ws, deltas, betas = np.linspace(0.5, 4.0, 8), np.linspace(-0.5, 1.0, 7), [0.0, 0.5, 1.0]
    grid = ds.sensitivity_grid(deltas, ws, betas)
    ratio = grid.time_constant_ratio_map("nominal")
    zmap = grid.min_damping_map
    for i, w in enumerate(ws):
        nominal = max(1.0, 1.0 / w)  # (σ + W)(σ + 1)²: roots −W and −1 (double)
        for j, d in enumerate(deltas):
            roots = [np.roots(_pc_in_sigma(1.0, w, d, b, 0.0)) for b in betas]
            expected = max(_slowest_time_constant(_pc_in_sigma(1.0, w, d, b, 0.0))
                           for b in betas) / nominal
            assert ratio[i, j] == pytest.approx(expected, rel=1e-7)
            assert zmap[i, j] == pytest.approx(min((-r.real / np.abs(r)).min() for r in roots),
                                               rel=1e-7)


def test_root_loci_branches_are_continuous_in_delta():
    loci = ds.root_loci(np.linspace(-0.5, 1.0, 301), [0.5, 2.0, 4.0])
    steps = np.abs(np.diff(loci, axis=1)).max()
    assert steps < 0.2
    assert np.all(loci.real < 0.0)


def test_plots_return_figures_drawn_from_the_analysis():
    from matplotlib.figure import Figure

    fig = dob_figures.plot_stability_region(bandwidth_ratios=[0.5, 1.0, 2.0])
    assert isinstance(fig, Figure)
    curve = fig.axes[0].get_lines()[0].get_ydata()
    np.testing.assert_allclose(curve, [ds.stability_bounds(1.0, w).delta_max for w in (0.5, 1.0, 2.0)])
    assert isinstance(dob_figures.plot_root_loci(np.linspace(-0.5, 1, 11),
                                                 np.linspace(0.5, 4, 11)), Figure)
    grid = ds.sensitivity_grid(np.linspace(-0.5, 1, 11), [0.5, 2.0], [0.0, 1.0])
    assert len(dob_figures.plot_root_locus_envelopes(grid).axes) == 3


def test_root_loci_along_either_parameter_hold_the_same_roots():
    deltas, ws = np.linspace(-0.5, 1.0, 5), np.linspace(0.5, 4.0, 4)
    by_delta = ds.root_loci(deltas, ws)
    by_w = ds.root_loci(deltas, ws, along="bandwidth_ratio")
    assert by_delta.shape == (4, 5, 3) and by_w.shape == (5, 4, 3)
    for i in range(4):
        for j in range(5):
            np.testing.assert_allclose(np.sort_complex(by_delta[i, j]),
                                       np.sort_complex(by_w[j, i]), rtol=1e-12)
    with pytest.raises(ValueError, match="along"):
        ds.root_loci(deltas, ws, along="beta")


def test_routh_hurwitz_margin_is_the_smallest_distance_to_the_bound():
    grid = ds.sensitivity_grid([-0.5, 0.25, 1.0], [0.5, 1.0], [0.0, 1.0])
    # δ_max = 2ζW + 2ζ(2ζ + β) + γ + (1 + γ)(2ζ + β)/W (ζ = 1, γ = 0) at each (W, β); the
    # margin is the smallest bound minus the largest δ.
    bounds = [2 * w + 2 * (2 + b) + (2 + b) / w for w in (0.5, 1.0) for b in (0.0, 1.0)]
    assert grid.routh_hurwitz_margin() == pytest.approx(min(bounds) - 1.0, rel=1e-12)


def test_invalid_parameters_raise_value_error_naming_them():
    with pytest.raises(ValueError, match="zeta"):
        ds.characteristic_polynomial(0.0, 1.0)
    with pytest.raises(ValueError, match="bandwidth_ratio"):
        ds.stability_bounds(1.0, -1.0)
    with pytest.raises(ValueError, match="omega_r"):
        tf.tracking_tf(10.0, 1.0, 0.0)
