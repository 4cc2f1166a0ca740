"""Chapters 2-4 of the Puma report: the block-scheme builders, their metrics and the physics.

PD + gravity (regulation from a nearby start, so that even case I settles in a short run),
inverse dynamics on the nominal and the uncertain Puma, sliding mode sampled at 1 ms (its
error reduction against the sampled-relay prediction, its chattering and the boundary layer),
the Lyapunov functions of both, and every registered experiment run briefly.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from drake_robctl.analysis import joint_stability as stability
from drake_robctl.analysis import joint_tracking as tracking
from drake_robctl.controllers import InverseDynamicsController, SlidingModeController
from drake_robctl.experiments import ch3_inverse_dynamics as ch3
from drake_robctl.experiments import ch4_sliding_mode as ch4
from drake_robctl.experiments.registry import claims, get_experiment
from drake_robctl.experiments.runner import run_experiment
from drake_robctl.planners import JointTrajectory
from drake_robctl.planners.puma_report_paths import Q_FINAL, Q_INIT, chapter3_trajectory
from drake_robctl.plants.puma560 import link2_perturbation, make_puma560_plant
from drake_robctl.schemes import simulate_scheme
from drake_robctl.schemes import controller_insides as insides
from drake_robctl.schemes import joint_space as js
from drake_robctl.schemes.catalog import SCHEMES

Q_HOLD = np.array(Q_FINAL)
IDS = ([f"ch2-pd-gravity-{s}" for s in ("case1", "case2", "case3", "90pct")]
       + ["ch3-inverse-dynamics-nominal", "ch3-inverse-dynamics-uncertain"]
       + [f"ch4-sliding-mode-{s}" for s in ("z1", "z1-bl", "z10", "z10-bl")])


def hold(q, duration=1.0) -> JointTrajectory:
    """A constant desired configuration (regulation)."""
    q = np.vstack([q, q])
    return JointTrajectory(np.array([0.0, duration]), q, np.zeros_like(q), np.zeros_like(q))


def simulate(scheme, duration, initial_state=None):
    """Joint signals of ``scheme`` simulated from ``initial_state`` (default: on the trajectory)."""
    logs = simulate_scheme(scheme, duration, context=js.initial_context(scheme, initial_state))
    return js.joint_signals(logs)


def regulate(kp, kd, duration, gamma=1.0, offset=0.01):
    """PD + gravity from q_d − offset at rest to the constant q_d."""
    scheme = js.pd_gravity_loop(hold(Q_HOLD), kp, kd, gravity_compensation=gamma, log_period=0.01)
    return scheme, simulate(scheme, duration, np.r_[Q_HOLD - offset, np.zeros(6)])


def connections(diagram) -> set:
    """The diagram's wires as ``((source block, output port), (destination block, input port))``."""
    return {((src.get_name(), src.get_output_port(int(o)).get_name()),
             (dst.get_name(), dst.get_input_port(int(i)).get_name()))
            for (dst, i), (src, o) in diagram.connection_map().items()}


# ---------------------------------------------------------------------- builders
def test_loop_blocks_are_named_and_wired_like_the_report_figure():
    """Fig. 4.1: trajectory → controller → Puma, the Puma's state fed back, five scopes."""
    scheme = js.sliding_mode_loop(chapter3_trajectory(), 400.0, 20.0, rho=1.0, period=1e-3)
    names = {s.get_name() for s in scheme.diagram.GetSystems()}
    assert names == {"joint_trajectory", "sliding_mode_controller", "puma560", "state_log",
                     "desired_state_log", "actuation_log", "sliding_variable_log",
                     "lyapunov_value_log"}
    plant_state = scheme.plant.get_state_output_port().get_name()
    wires = connections(scheme.diagram)
    controller = "sliding_mode_controller"
    assert {(("joint_trajectory", "desired_state"), (controller, "desired_state")),
            (("joint_trajectory", "desired_acceleration"), (controller, "desired_acceleration")),
            ((controller, "actuation"), ("puma560", "actuation")),
            (("puma560", plant_state), (controller, "estimated_state")),          # feedback
            (("puma560", plant_state), ("state_log", "data")),
            ((controller, "sliding_variable"), ("sliding_variable_log", "data")),
            ((controller, "lyapunov_value"), ("lyapunov_value_log", "data"))} <= wires
    assert len(wires) == 9
    assert set(scheme.scopes) == {"state", "desired_state", "actuation", "sliding_variable",
                                  "lyapunov_value"}
    pd = js.pd_gravity_loop(chapter3_trajectory(), 100.0, 40.0)
    assert set(pd.scopes) == {"state", "desired_state", "actuation"}
    assert pd.blocks["controller"].get_name() == "pd_gravity_controller"
    # PD + gravity has no desired-acceleration input: the source's q̈_d stays unconnected
    assert not any(src == ("joint_trajectory", "desired_acceleration")
                   for src, _ in connections(pd.diagram))


def test_simulated_robot_is_perturbed_while_the_controller_model_stays_nominal():
    scheme = js.inverse_dynamics_loop(chapter3_trajectory(), 400.0, 20.0,
                                      perturbation=link2_perturbation(1.5, 0.5))
    nominal = make_puma560_plant().GetBodyByName("link2").default_mass()
    model = scheme.blocks["controller"].model_plant
    assert model in scheme.models
    assert model.GetBodyByName("link2").default_mass() == pytest.approx(nominal)
    assert scheme.plant.GetBodyByName("link2").default_mass() == pytest.approx(1.5 * nominal)
    assert link2_perturbation(1.0, 1.0) is None
    with pytest.raises(ValueError, match="mass_scale"):
        link2_perturbation(0.0, 1.0)
    for exp_id in IDS:
        exp = get_experiment(exp_id)
        for name in ("link2_mass_scale", "link2_inertia_scale", "kp", "kd", "duration", "period"):
            assert isinstance(exp.parameter(name).default, float), (exp_id, name)
    uncertain = get_experiment("ch3-inverse-dynamics-uncertain").defaults()
    assert (uncertain["link2_mass_scale"], uncertain["link2_inertia_scale"]) == (1.2, 1.3)


def test_loop_starts_on_the_trajectory_and_a_sampled_hold_at_the_law():
    """Bumpless start: at t = 0 the held torque of a 1 ms controller is its law's value."""
    traj = chapter3_trajectory()
    scheme = js.inverse_dynamics_loop(traj, 400.0, 20.0, period=1e-3)
    context = scheme.create_context()
    q0, v0, a0 = traj.sample(0.0)
    x = scheme.plant.GetPositionsAndVelocities(scheme.plant.GetMyContextFromRoot(context))
    np.testing.assert_array_equal(x, np.r_[q0, v0])
    # on the trajectory the law is u = M̂(q0) q̈_d(0) + n̂(q0, q̇0); at rest that is ĝ(q0) + M̂ q̈_d
    model = make_puma560_plant()
    model_context = model.CreateDefaultContext()
    model.SetPositionsAndVelocities(model_context, np.r_[q0, v0])
    expected = (model.CalcMassMatrix(model_context) @ a0
                - model.CalcGravityGeneralizedForces(model_context))
    held = scheme.blocks["controller"].get_output_port_actuation().Eval(
        scheme.blocks["controller"].GetMyContextFromRoot(context))
    np.testing.assert_allclose(held, expected, rtol=1e-10, atol=1e-9)
    assert np.abs(held).max() > 1.0                     # gravity: the hold is not zero
    with pytest.raises(ValueError, match="initial_state"):
        js.initial_context(scheme, np.zeros(5))


@pytest.mark.parametrize("eps", [0.0, 1e-4, 10.0])
def test_controller_block_diagrams_compute_the_library_laws(eps):
    """Figs. 3.2 and 4.2 drawn from Drake primitives equal the leaf controllers."""
    model = make_puma560_plant()
    rng = np.random.default_rng(3)
    kd = [20.0, 21, 22, 23, 24, 25]
    pairs = [(InverseDynamicsController(model, 400.0, kd),
              insides.inverse_dynamics_controller_blocks(model, 400.0, kd).diagram,
              ("actuation",)),
             (SlidingModeController(model, 400.0, 20.0, rho=2.0, P=3.0, boundary_layer=eps),
              insides.sliding_mode_controller_blocks(model, 400.0, 20.0, rho=2.0, P=3.0,
                                                     boundary_layer=eps).diagram,
              ("actuation", "sliding_variable", "lyapunov_value"))]
    inputs = {"estimated_state": np.r_[Q_HOLD, 0.3 * rng.normal(size=6)],
              "desired_state": np.r_[Q_HOLD + 0.01 * rng.normal(size=6), 0.3 * rng.normal(size=6)],
              "desired_acceleration": rng.normal(size=6)}
    for leaf, diagram, outputs in pairs:
        values = []
        for system in (leaf, diagram):
            context = system.CreateDefaultContext()
            for name, value in inputs.items():
                system.GetInputPort(name).FixValue(context, value)
            values.append([system.GetOutputPort(p).Eval(context).copy() for p in outputs])
        for a, b in zip(*values):
            np.testing.assert_allclose(b, a, rtol=1e-10, atol=1e-10)
    z = values[0][1]
    assert (np.linalg.norm(z) < eps) == (eps == 10.0)      # inside / outside the layer both tested


def test_sliding_mode_blocks_are_wired_like_fig_4_2():
    """z = DᵀQξ feeds w(z), which enters the outer-loop sum with [Kp Kd]ξ and q̈_d."""
    scheme = insides.sliding_mode_controller_blocks(make_puma560_plant(), 400.0, 20.0, rho=1.0)
    assert scheme.plants == {} and len(scheme.models) == 1
    wires = {(src[0], dst[0]) for src, dst in connections(scheme.diagram)}
    assert {("negate_state", "state_error"), ("state_error", "pd_gains"),
            ("state_error", "sliding_variable"), ("state_error", "lyapunov_function"),
            ("sliding_variable", "robust_compensation"), ("robust_compensation", "outer_loop_sum"),
            ("pd_gains", "outer_loop_sum"), ("outer_loop_sum", "inverse_dynamics")} == wires
    ports = {scheme.diagram.get_input_port(i).get_name()
             for i in range(scheme.diagram.num_input_ports())}
    assert ports == {"estimated_state", "desired_state", "desired_acceleration"}


def test_controller_block_diagrams_close_the_loop_like_the_leaf_controllers():
    """Figs. 3.2 and 4.2 simulated beside the continuous, uncertain Puma move it like the leaves.

    The run starts 0.01 rad off the trajectory, so ‖z‖ is first outside the boundary layer
    and then inside it: both branches of w(z) act.  (A stateless ``SymbolicVectorSystem`` in
    the sliding-mode scheme used to abort the process here.)
    """
    model = make_puma560_plant()
    trajectory = chapter3_trajectory()
    x0 = np.r_[np.array(Q_INIT) - 0.01, np.zeros(6)]
    gains = dict(kp=400.0, kd=20.0)
    smc = dict(rho=5.0, P=1.0, boundary_layer=1e-3)
    pairs = [(InverseDynamicsController(model, **gains),
              insides.inverse_dynamics_controller_blocks(model, **gains).diagram),
             (SlidingModeController(model, **gains, **smc),
              insides.sliding_mode_controller_blocks(model, **gains, **smc).diagram)]
    for leaf, blocks in pairs:
        leaf_run, blocks_run = (
            simulate(js.joint_control_loop(trajectory, controller, model_plant=model,
                                           perturbation=link2_perturbation(1.2, 1.3),
                                           controller_name="controller"), 0.3, x0)
            for controller in (leaf, blocks))
        np.testing.assert_allclose(blocks_run["q"], leaf_run["q"], atol=1e-9)
        np.testing.assert_allclose(blocks_run["actuation"], leaf_run["actuation"], rtol=1e-6,
                                   atol=1e-6)
        if "sliding_variable" in leaf_run:
            z_norm = np.linalg.norm(leaf_run["sliding_variable"], axis=1)
            assert (z_norm > smc["boundary_layer"]).any() and (z_norm < smc["boundary_layer"]).any()
            np.testing.assert_allclose(blocks_run["lyapunov_value"], leaf_run["lyapunov_value"],
                                       rtol=1e-6, atol=1e-12)


@pytest.mark.parametrize("eps", [0.0, 1e-4])
def test_sampled_fig_4_2_blocks_run_like_the_sampled_leaf(eps):
    """The chapter 4 experiments' loop: the blocks of Fig. 4.2 behind their zero-order hold,
    sampled at 20 µs, against the sampled leaf controller, from a start 1e-12 rad off the
    trajectory (the relay's kick): the same run to round-off, with the held torque at the
    law's value at t = 0 (bumpless start)."""
    trajectory = chapter3_trajectory()
    q0, v0, _ = trajectory.sample(0.0)
    runs = {}
    for realization in ("leaf", "blocks"):
        scheme = js.sliding_mode_loop(trajectory, 400.0, 20.0, rho=20.0, P=1.0,
                                      boundary_layer=eps, perturbation=link2_perturbation(1.2, 1.3),
                                      period=2e-5, log_period=1e-4, realization=realization)
        runs[realization] = simulate(scheme, 0.02, np.r_[np.array(q0) + 1e-12, v0])
    leaf, blocks = runs["leaf"], runs["blocks"]
    np.testing.assert_allclose(blocks["q"], leaf["q"], rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(blocks["actuation"], leaf["actuation"], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(blocks["sliding_variable"], leaf["sliding_variable"], rtol=1e-9,
                               atol=1e-15)
    # the first held torque is the law's value at the start, not zero
    model = make_puma560_plant()
    law = SlidingModeController(model, 400.0, 20.0, rho=20.0, P=1.0, boundary_layer=eps)
    context = law.CreateDefaultContext()
    x_d, a_d = np.r_[q0, v0], trajectory.sample(0.0)[2]
    for name, value in (("estimated_state", np.r_[np.array(q0) + 1e-12, v0]),
                        ("desired_state", x_d), ("desired_acceleration", a_d)):
        law.GetInputPort(name).FixValue(context, value)
    np.testing.assert_allclose(blocks["actuation"][0], law.get_output_port(0).Eval(context),
                               rtol=1e-12, atol=1e-9)
    with pytest.raises(ValueError, match="realization"):
        js.sliding_mode_loop(trajectory, 400.0, 20.0, rho=20.0, realization="simulink")


def test_every_scheme_of_chapters_2_to_4_is_in_the_catalog_with_its_figure():
    expected = {"pd_gravity_linear": "001 §2.2", "pd_gravity_circular": "001 §2.3",
                "inverse_dynamics": "001 Fig. 3.1", "inverse_dynamics_controller": "001 Fig. 3.2",
                "sliding_mode": "001 Fig. 4.1", "sliding_mode_compensation": "001 Fig. 4.2"}
    assert {k: f"{SCHEMES.get(k).document} {SCHEMES.get(k).figure}" for k in expected} == expected
    compensation = SCHEMES.get("sliding_mode_compensation").build()
    names = {s.get_name() for s in compensation.diagram.GetSystems()}
    assert {"state_error", "sliding_variable", "robust_compensation", "outer_loop_sum",
            "inverse_dynamics"} <= names
    loop = SCHEMES.get("inverse_dynamics").build()
    assert loop.plant.GetBodyByName("link2").default_mass() == pytest.approx(
        1.2 * make_puma560_plant().GetBodyByName("link2").default_mass())


# ---------------------------------------------------------------------- metrics
def test_tracking_metrics_on_known_signals():
    t = np.linspace(0.0, 2.0, 201)
    error = np.zeros((201, 6))
    error[:, 1] = 0.01 * np.exp(-5.0 * t)             # crosses 1e-3 at t = ln(10)/5
    error[:, 3] = -2e-4
    q_desired = np.ones((201, 6))
    u = np.zeros((201, 6))
    u[::2, 0] = 1.0                                   # a ±1 square wave: |Δu| = 1 per step
    m = tracking.tracking_metrics(t, q_desired, q_desired - error, u)
    assert m["max_error"] == pytest.approx(0.01)
    assert m["settling_time"] == pytest.approx(np.log(10) / 5, abs=0.01)
    assert m["steady_state_error_j4"] == pytest.approx(-2e-4)
    assert m["final_error_norm"] == pytest.approx(np.hypot(0.01 * np.exp(-10.0), 2e-4))
    assert m["max_torque"] == 1.0
    assert m["torque_total_variation"] == pytest.approx(200 / 2.0)
    assert set(m) == set(tracking.JOINT_METRICS)
    assert np.isnan(tracking.settling_time(t, 2e-3 * np.ones((201, 6))))
    assert tracking.settling_time(t, np.zeros((201, 6))) == 0.0


# ---------------------------------------------------------------------- chapter 2
def test_pd_gravity_zero_steady_state_error_for_all_three_gain_cases():
    """Report cases I-III, exact gravity: q → q_d for any SPD gains; higher gains settle faster."""
    settle = {}
    for case, (kp, kd, duration) in {"I": (1.0, 2.0, 70.0), "II": (100.0, 20.0, 4.0),
                                     "III": (100.0, 40.0, 4.0)}.items():
        scheme, run = regulate(kp, kd, duration)
        assert np.abs(run["error"][-1]).max() < 1e-4, case
        settle[case] = tracking.settling_time(run["t"], run["error"], 1e-3)
        V = stability.pd_gravity_lyapunov(scheme.plant, run["q"], run["v"], run["q_desired"], kp)
        assert stability.lyapunov_max_increase(V) < 1e-9, case     # V̇ = -q̇ᵀ(D + Kd)q̇ ≤ 0
        assert V[-1] < 1e-4 * V[0], case
    assert settle["I"] > 10.0 * max(settle["II"], settle["III"])
    assert settle["I"] > 20.0                         # friction B G² makes case I slow


def test_pd_gravity_90_percent_steady_state_error_is_the_gravity_fixed_point():
    scheme, run = regulate(100.0, 40.0, 5.0, gamma=0.9)
    model = scheme.blocks["controller"].model_plant
    fixed_point = stability.gravity_fixed_point(model, Q_HOLD, 100.0, 0.9)
    assert np.linalg.norm(fixed_point) > 1e-2
    assert np.linalg.norm(run["error"][-1] - fixed_point) < 0.01 * np.linalg.norm(fixed_point)
    # exact compensation has no fixed-point error; the robot's gravity enters when it differs
    assert np.abs(stability.gravity_fixed_point(model, Q_HOLD, 100.0, 1.0)).max() < 1e-12
    heavy = make_puma560_plant(perturbation=link2_perturbation(1.2, 1.0))
    assert np.abs(stability.gravity_fixed_point(model, Q_HOLD, 100.0, 1.0, plant=heavy))[1] > 1e-3


# ---------------------------------------------------------------------- chapter 3
def test_inverse_dynamics_error_vanishes_on_nominal_model_and_not_on_uncertain(tmp_path):
    over = {"duration": 3.0}
    nominal = run_experiment("ch3-inverse-dynamics-nominal", over, tmp_path, animate=True).metrics
    uncertain = run_experiment("ch3-inverse-dynamics-uncertain", over, tmp_path, animate=False).metrics
    assert nominal["max_error"] < 1e-3
    assert nominal["final_error_norm"] < 1e-6
    for j in (1, 2, 3):                               # coupling: joints 1 and 3 too
        assert abs(uncertain[f"steady_state_error_j{j}"]) > max(1e-5, 10 * nominal["final_error_norm"])
    assert uncertain["final_error_norm"] == pytest.approx(
        uncertain["predicted_steady_state_error_norm"], rel=0.02)
    html = (tmp_path / "ch3-inverse-dynamics-nominal" / "animation.html").read_text()
    assert "<script" in html


# ---------------------------------------------------------------------- chapter 4
def _study(exp_id, **over):
    params = get_experiment(exp_id).resolve({"reaching_velocity_error": 0.0} | over)
    return ch4.sliding_mode_metrics(ch4.sliding_mode_study(params), params)


def _inverse_dynamics_error(duration):
    params = get_experiment("ch3-inverse-dynamics-uncertain").resolve({"duration": duration})
    return ch3.inverse_dynamics_metrics(ch3.inverse_dynamics_study(params))["final_error_norm"]


def test_sampled_sliding_mode_reduces_the_error_by_the_relay_prediction_not_10x():
    """Measured: at Ts = 1 ms the switching law divides the uncertain-model error of inverse
    dynamics by r = 1 + 2Kd/((Kp + 1) Kp Ts) ≈ 1.25 (the report's ≥ 10× needs Ts ≲ 28 µs);
    with the relative boundary layer ε = ρ Ts Q22 by 1.125 (the absolute ε = 1e-4 of the
    experiments is thinner than the relay's own chattering at 1 ms, so it divides by 1.25 too).
    Steady state (the slow mode has τ ≈ 4 s)."""
    id_error = _inverse_dynamics_error(22.0)
    relative_layer = {"boundary_layer": 0.0, "boundary_layer_scale": 1.0}
    for exp_id, expected, over in (
            ("ch4-sliding-mode-z1", 1.0 + 2 * 20 / (401 * 400 * 1e-3), {}),
            ("ch4-sliding-mode-z1-bl", 1.0 + 20 / (401 * 400 * 1e-3), relative_layer),
            ("ch4-sliding-mode-z1-bl", 1.0 + 2 * 20 / (401 * 400 * 1e-3), {})):
        m = _study(exp_id, duration=22.0, period=1e-3, **over)
        assert m["predicted_error_reduction"] == pytest.approx(expected, rel=1e-6)
        assert id_error / m["final_error_norm"] == pytest.approx(expected, rel=0.03), exp_id


def test_sliding_mode_removes_the_uncertain_model_error_at_the_default_period():
    """At the default 20 µs the sampled relay acts like the continuous law: the residual error
    of inverse dynamics on the uncertain Puma is divided by at least 10 (the median error over
    the second half of a 1 s hold)."""
    id_error = _inverse_dynamics_error(3.0)
    m = _study("ch4-sliding-mode-z1", duration=3.0)
    assert m["sample_period"] == ch4.DEFAULT_PERIOD and m["predicted_error_reduction"] > 10.0
    assert id_error / m["hold_error_median"] >= 10.0


def test_p_scale_changes_the_loop_only_through_an_absolute_boundary_layer():
    """z scales with P = pI, so w = ρ z/‖z‖ and a layer proportional to it do not: with the
    relative rule Z_1 ≡ Z_10.  With the experiments' one absolute ε the layer is ten times
    wider for Z_1's smaller z, a weaker linear law: Z_10 leaves the smaller error (here at
    1 ms with ε = 1e-2, above one sample's switching step for both, 5e-4 and 5e-3)."""
    relative = {"boundary_layer": 0.0, "boundary_layer_scale": 1.0}
    z1, z10 = (_study(i, duration=2.5, period=1e-3, **relative)
               for i in ("ch4-sliding-mode-z1-bl", "ch4-sliding-mode-z10-bl"))
    assert z10["boundary_layer"] == pytest.approx(10 * z1["boundary_layer"])
    assert z10["final_error_norm"] == pytest.approx(z1["final_error_norm"], rel=1e-6)
    z1, z10 = (_study(i, duration=2.5, period=1e-3, boundary_layer=1e-2)
               for i in ("ch4-sliding-mode-z1-bl", "ch4-sliding-mode-z10-bl"))
    assert z1["boundary_layer"] == z10["boundary_layer"] == 1e-2
    # the layer law is Lipschitz here (ρ Q22/ε = 500 1/s < 2/Ts for Z_10): deterministic;
    # measured 0.83 (its added damping ρ Q22/ε is 500 1/s against Z_1's 50)
    assert z10["final_error_norm"] < 0.9 * z1["final_error_norm"]


def test_boundary_layer_rule_needs_a_sample_period():
    params = get_experiment("ch4-sliding-mode-z1-bl").resolve(
        {"period": 0.0, "duration": 0.1, "boundary_layer": 0.0, "boundary_layer_scale": 1.0})
    with pytest.raises(ValueError, match="boundary_layer_scale"):
        ch4.sliding_mode_study(params)


# ---------------------------------------------------------------------- every experiment, briefly
SHORT = {"ch2": {"duration": 1.5, "trajectory_time": 1.0}, "ch3": {"duration": 2.5},
         "ch4": {"duration": 2.5, "reaching_duration": 0.3, "period": 1e-3}}


PLOTTED = ("ch2-pd-gravity-case2", "ch3-inverse-dynamics-uncertain", "ch4-sliding-mode-z1-bl")


@pytest.fixture(scope="module")
def short_runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("joint_control")
    return {i: run_experiment(i, SHORT[i[:3]], out, animate=False, plots=i in PLOTTED) for i in IDS}


def test_every_joint_control_experiment_writes_the_required_metrics(short_runs):
    for exp_id, res in short_runs.items():
        exp = get_experiment(exp_id)
        saved = json.loads((res.out_dir / "metrics.json").read_text())
        assert set(tracking.JOINT_METRICS) | set(exp.metrics) <= set(saved), exp_id
        for key in ("final_error_norm", "max_error", "max_torque", "torque_total_variation"):
            assert saved[key] is not None and np.isfinite(saved[key]), (exp_id, key)
        assert (res.out_dir / "signals.npz").exists()
        if exp_id in PLOTTED:
            files = {f["file"] for f in res.figures}
            assert {"joints.png", "error.png", "torque.png"} <= files, exp_id
            assert all((res.out_dir / f).exists() for f in files)


def test_chattering_without_boundary_layer_and_smoothing_with_it(short_runs):
    tv = {s: short_runs[f"ch4-sliding-mode-{s}"].metrics["torque_total_variation"]
          for s in ("z1", "z1-bl", "z10", "z10-bl")}
    tv_id = short_runs["ch3-inverse-dynamics-uncertain"].metrics["torque_total_variation"]
    assert tv["z1"] > 50 * tv_id and tv["z10"] > 50 * tv_id
    # at the short runs' 1 ms the experiments' absolute ε = 1e-4 is thinner than one sample's
    # switching step (5e-4, 5e-3): inside it the linear law's gain ρQ22/ε exceeds 2/Ts, so it
    # chatters like the relay (measured: 1.8× the relay's variation); at 20 µs it smooths
    # (tests/test_sliding_mode_claims.py, the report's full runs)
    for s in ("z1", "z10"):
        m = short_runs[f"ch4-sliding-mode-{s}-bl"].metrics
        assert m["boundary_layer"] < m["switching_band"]
        assert tv[f"{s}-bl"] > 0.5 * tv[s], s


def test_sliding_mode_lyapunov_decreases_outside_the_layer(short_runs):
    for s in ("z1", "z1-bl", "z10", "z10-bl"):
        m = short_runs[f"ch4-sliding-mode-{s}"].metrics
        assert m["lyapunov_increase_outside_layer"] < 0.0, s
        assert m["lyapunov_reaching_ratio"] < 0.1, s        # V fell 10× before reaching the layer


def test_pd_gravity_lyapunov_metric_during_the_hold(short_runs):
    for s in ("case1", "case2", "case3"):
        m = short_runs[f"ch2-pd-gravity-{s}"].metrics
        assert m["lyapunov_max_increase"] < 1e-9, s
    assert short_runs["ch2-pd-gravity-90pct"].metrics["fixed_point_error_norm"] > 1e-2


def test_claims_of_chapters_2_to_4_are_registered():
    ids = {c.id for c in claims()}
    assert {"ch2-pd-gravity", "ch2-pd-gravity-lyapunov", "ch3-inverse-dynamics",
            "ch4-sliding-mode-removes-error", "ch4-boundary-layer-smooths-chattering",
            "ch4-sliding-mode-lyapunov"} <= ids
