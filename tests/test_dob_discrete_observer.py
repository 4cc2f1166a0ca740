"""The separated discrete blocks of document 003 (P-D bank, observer bank) and the lifted analysis."""

import warnings

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import LeafSystem

from drake_robctl.analysis import sampled_loop as sl
from drake_robctl.observers import DiscreteDisturbanceObserver
from drake_robctl.observers.discrete_disturbance_observer import (
    ObserverStabilityWarning,
)
from drake_robctl.planners.rectangle import puma_rectangle
from drake_robctl.plants.puma560 import make_puma560_plant
from drake_robctl.schemes.joint_space import add_joint_loop
from drake_robctl.schemes.puma_disturbance_observer import (
    puma_pd_observer_bank_loop,
    simulate_bank,
    start_inertia_estimate,
)
from drake_robctl.schemes.scheme import SchemeAssembly
from drake_robctl.schemes.servo_disturbance_observer import servo_pd_observer_loop


class _FusedReference(LeafSystem):
    """Eqs. 14-17 written out in one system, one period: the independent reference.

    At t_k: a_k = Kp(q_d − q) + Kv(q̇_d − q̇) + q̈_d, τ_k = M̂ a_k + M̂ Kr (v_k − q̇_k) held,
    v_{k+1} = v_k + Ts a_k; state [v; τ].
    """

    def __init__(self, kp, kv, kr, m_hat, period):
        super().__init__()
        self.kp, self.kv, self.kr, self.m_hat, self.ts = kp, kv, kr, np.asarray(m_hat), period
        self.x = self.DeclareVectorInputPort("estimated_state", 12)
        self.xd = self.DeclareVectorInputPort("desired_state", 12)
        self.qdd = self.DeclareVectorInputPort("desired_acceleration", 6)
        self.DeclareDiscreteState(12)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareVectorOutputPort(
            "actuation", 6, lambda c, out: out.SetFromVector(
                c.get_discrete_state_vector().CopyToVector()[6:]),
            prerequisites_of_calc={self.xd_ticket()})

    def _update(self, context, state):
        x, xd = self.x.Eval(context), self.xd.Eval(context)
        v = context.get_discrete_state_vector().CopyToVector()[:6]
        a = self.kp * (xd[:6] - x[:6]) + self.kv * (xd[6:] - x[6:]) + self.qdd.Eval(context)
        tau = self.m_hat * a + self.m_hat * self.kr * (v - x[6:])
        state.get_mutable_vector().SetFromVector(np.concatenate([v + self.ts * a, tau]))


def _fused_scheme(trajectory, m_hat, period):
    """The reference on the same robot, wired by the one joint-loop builder."""
    asm = SchemeAssembly("fused")
    _, _, plant = add_joint_loop(
        asm, trajectory, _FusedReference(400.0, 40.0, 1000.0, m_hat, period),
        make_puma560_plant(0.0), log_period=1e-3, controller_name="fused_bank")
    q0 = trajectory.q[0].copy()

    def initialize(context):
        plant.SetPositions(plant.GetMyMutableContextFromRoot(context), q0)

    return asm.build(initialize=initialize, info={"period": period, "observer_period": period})


def test_separated_blocks_reproduce_the_fused_recursion_on_the_puma_at_1ms():
    trajectory = puma_rectangle()[1]
    m_hat = start_inertia_estimate(trajectory.q[0])
    fused = simulate_bank(_fused_scheme(trajectory, m_hat, 1e-3), 0.1).logs
    blocks = simulate_bank(puma_pd_observer_bank_loop(trajectory, omega_r=1000.0, period=1e-3,
                                                      inertia_estimate=m_hat), 0.1).logs
    assert fused["state"].shape == blocks["state"].shape == (101, 12)
    np.testing.assert_allclose(blocks["state"][:, :6], fused["state"][:, :6], rtol=0, atol=1e-12)
    np.testing.assert_allclose(blocks["actuation"], fused["actuation"], rtol=0, atol=1e-12)
    assert np.abs(fused["actuation"]).max() > 10.0  # the arm is held against gravity


def _observer_on_rigid_joint(omega_r, period, load=2.0, inertia=0.5, steps=20):
    """Observer in the loop of a rigid joint M q̈ = τ̃ − τ_L (a = 0), exact ZOH by hand."""
    observer = DiscreteDisturbanceObserver(inertia, omega_r, period)
    context = observer.CreateDefaultContext()
    simulator = Simulator(observer, context)
    observer.get_input_port_commanded_acceleration().FixValue(context, [0.0])
    qdot, errors = 0.0, []
    for k in range(steps):
        observer.get_input_port_estimated_state().FixValue(context, [0.0, qdot])
        simulator.AdvanceTo((k + 0.5) * period)
        estimate = observer.get_output_port_disturbance_estimate().Eval(context)[0]
        errors.append(estimate - load)
        qdot += period * (estimate - load) / inertia
    return np.array(errors)


@pytest.mark.parametrize("product", [0.3, 1.5])
def test_estimate_converges_to_a_constant_disturbance_with_pole_one_minus_omega_r_ts(product):
    e = _observer_on_rigid_joint(omega_r=product / 1e-3, period=1e-3)
    np.testing.assert_allclose(e[1:] / e[:-1], 1.0 - product, rtol=1e-9)
    assert abs(e[-1]) < 1e-2 * abs(e[0])


def test_observer_warns_at_and_past_its_stability_limit_and_not_below():
    with pytest.warns(ObserverStabilityWarning, match=r"omega_r.*period.*limit 2"):
        DiscreteDisturbanceObserver(1.0, 1000.0, 2e-3)
    with pytest.warns(ObserverStabilityWarning, match="-2"):
        DiscreteDisturbanceObserver(1.0, 1000.0, 3e-3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        DiscreteDisturbanceObserver(1.0, 1000.0, 1.9e-3)


def test_observer_past_the_limit_diverges_with_the_same_pole():
    with pytest.warns(ObserverStabilityWarning):
        e = _observer_on_rigid_joint(omega_r=1000.0, period=2.2e-3, steps=8)
    np.testing.assert_allclose(e[1:] / e[:-1], 1.0 - 2.2, rtol=1e-9)


def test_observer_validates_parameters():
    with pytest.raises(ValueError, match="omega_r"):
        DiscreteDisturbanceObserver(1.0, 0.0, 1e-3)
    with pytest.raises(ValueError, match="period"):
        DiscreteDisturbanceObserver(1.0, 10.0, 0.0)
    with pytest.raises(ValueError, match="inertia_estimate"):
        DiscreteDisturbanceObserver([1.0, -1.0], 10.0, 1e-3, num_joints=2)


def _servo_lifted(omega_r, period):
    scheme = servo_pd_observer_loop(0.05, 20.0, 1.0, omega_r, sample_period=period)
    return sl.lifted_loop_matrix(scheme, [0.0])


def test_lifted_servo_loop_has_the_closed_form_poles():
    # Exact inertia: the residual obeys r+ = (1 − Kr·Ts) r and the robot the sampled P-D
    # loop of a held acceleration (written from the plant's exact ZOH model); the held a and
    # r copies add poles at 0.
    kp, kv, ts, kr = 400.0, 40.0, 1e-3, 700.0
    loop = _servo_lifted(kr, ts)
    pd = np.array([[1.0 - kp * ts ** 2 / 2, ts - kv * ts ** 2 / 2], [-kp * ts, 1.0 - kv * ts]])
    expected = np.sort_complex(np.concatenate([np.linalg.eigvals(pd), [1.0 - kr * ts, 0, 0]]))
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(loop)), expected, atol=1e-9)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ObserverStabilityWarning)
        assert sl.spectral_radius(_servo_lifted(kr, 1.9 / kr)) < 1.0
        assert sl.spectral_radius(_servo_lifted(kr, 2.1 / kr)) == pytest.approx(1.1, rel=1e-9)


def test_lifted_map_at_a_single_rate_is_the_hand_written_one_period_matrix():
    # On [x; v] (x = [q − q0; q̇]) the recursion of eqs. 14-17 linearized by hand:
    # τ_k = M̂(−Kp q − Kv q̇) + M̂Kr(v − q̇) held over [t_k, t_k+1), v+ = v + Ts(−Kp q − Kv q̇),
    # with the robot's exact ZOH model; the lifted map adds only poles at 0 (held copies).
    trajectory = puma_rectangle()[1]
    q0 = trajectory.q[0]
    m_hat = start_inertia_estimate(q0)
    M, eye = np.diag(m_hat), np.eye(6)
    for ts in (1e-3, 1.5e-3):
        scheme = puma_pd_observer_bank_loop(trajectory, omega_r=1000.0, period=ts,
                                            inertia_estimate=m_hat)
        Ad, Bd = sl.zero_order_hold(*sl.rest_linearization(scheme.plant, q0), ts)
        gain_x = np.hstack([-400.0 * M, -(40.0 + 1000.0) * M])
        a_x = np.hstack([-400.0 * eye, -40.0 * eye])
        hand = np.block([[Ad + Bd @ gain_x, 1000.0 * Bd @ M], [ts * a_x, eye]])
        rho = sl.spectral_radius(sl.lifted_loop_matrix(scheme, q0))
        assert rho == pytest.approx(sl.spectral_radius(hand), rel=1e-10)
        ev = np.linalg.eigvals(sl.lifted_loop_matrix(scheme, q0))
        for pole in np.linalg.eigvals(hand):
            assert np.min(np.abs(ev - pole)) < 1e-8


def test_two_rate_lifted_map_is_the_product_of_the_two_one_ms_steps():
    # Observers at 2 ms, P-D at 1 ms: over the 2 ms hyper-period the map is the 1 ms step with
    # both blocks updating, then the 1 ms step with the P-D alone: the radius is not the
    # single-rate one at either period.
    trajectory = puma_rectangle()[1]
    q0 = trajectory.q[0]
    with pytest.warns(ObserverStabilityWarning):
        two = puma_pd_observer_bank_loop(trajectory, omega_r=1000.0, period=1e-3,
                                         observer_period=2e-3)
    assert two.info["observer_period"] == 2e-3
    rho_two = sl.spectral_radius(sl.lifted_loop_matrix(two, q0))
    rho_one = sl.spectral_radius(sl.lifted_loop_matrix(
        puma_pd_observer_bank_loop(trajectory, omega_r=1000.0, period=1e-3), q0))
    assert rho_one < 1.0 < rho_two
    # Halving both rates (scale 0.5) gives P-D at 0.5 ms, observers at 1 ms: stable.
    assert sl.spectral_radius(sl.lifted_loop_matrix(two, q0, period_scale=0.5)) < 1.0


def test_discrete_siso_step_load_rejects_the_load_and_finds_the_observer_pole(tmp_path):
    from drake_robctl.experiments.runner import run_experiment

    m = run_experiment("dob-siso-step-load-discrete", {}, tmp_path, animate=False,
                       plots=False).metrics
    # The integrator-model observer removes the load's steady-state error, P-D alone keeps
    # τ_L/(M̂ωn²) = 1/(0.05·400).
    assert m["steady_state_error_with_observer"] < 1e-6
    assert m["steady_state_error_without_observer"] == pytest.approx(0.05, rel=1e-3)
    assert m["disturbance_estimate_final"] == pytest.approx(1.0, rel=1e-6)
    # Exact model: the residual pole 1 − ωr·Ts = 1 − 40·1e-3 is an eigenvalue of the lifted map.
    assert m["observer_pole"] == pytest.approx(0.96)
    assert m["observer_pole_in_loop_spectrum"] < 1e-9
    assert m["sampled_loop_spectral_radius"] < 1.0
