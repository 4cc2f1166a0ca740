"""The chapter 4 claims: judged both ways, and robust to the round-off a sampled relay amplifies.

The judgements are tested on metrics built here (a result that must pass, results that must
fail each condition); the robustness on two short runs of the switching law whose initial
positions differ by 1e-12 rad.
"""

from __future__ import annotations

import numpy as np
import pytest

from drake_robctl.experiments import ch3_inverse_dynamics as ch3
from drake_robctl.experiments import ch4_sliding_mode as ch4
from drake_robctl.experiments.registry import claims, get_experiment

CASES = tuple(ch4.SLIDING_MODE_CASES)


def _metrics(reduction: dict, *, tv=None, level=None, id_error=1e-3) -> dict:
    """Metrics of the five experiments whose hold errors' upper quartiles give ``reduction``."""
    tv = tv or {"z1": 1e4, "z1-bl": 10.0, "z10": 1e4, "z10-bl": 10.0}
    level = level or {"z1": 1.0, "z10": 1.0}
    m = {"ch3-inverse-dynamics-uncertain": {"final_error_norm": id_error}}
    for s in CASES:
        band = 1e-5 if s.startswith("z1") and not s.startswith("z10") else 1e-4
        q75 = id_error / reduction[s]
        m[f"ch4-sliding-mode-{s}"] = {
            "hold_error_median": 0.8 * q75, "hold_error_q25": 0.6 * q75, "hold_error_q75": q75,
            "hold_error_start_spread": 1.5, "starts": 1 if s.endswith("-bl") else 3,
            "predicted_error_reduction": 2.0,
            "boundary_layer": 1e-4 if s.endswith("-bl") else 0.0, "switching_band": band,
            "rho": 20.0, "rho_uncertainty_bound": 1.0, "sample_period": 2e-5,
            "torque_total_variation_hold": tv[s],
            "sliding_variable_hold_level": level.get(s, 0.01) * 0.5 * band}
    return m


def _judge(claim_id, m):
    claim = next(c for c in claims() if c.id == claim_id)
    return claim.evaluate({e: m[e] for e in claim.experiments})


ALL_20X = dict.fromkeys(CASES, 20.0)


def test_removes_error_holds_only_when_every_case_is_10x_below_inverse_dynamics():
    assert _judge("ch4-sliding-mode-removes-error", _metrics(ALL_20X)).holds
    for case in CASES:
        res = _judge("ch4-sliding-mode-removes-error", _metrics(ALL_20X | {case: 5.0}))
        assert not res.holds, case
        assert f"{case} 5×" in res.measured
    # a boundary-layer case that fails says which ε its steady state would need
    res = _judge("ch4-sliding-mode-removes-error", _metrics(ALL_20X | {"z1-bl": 2.0}))
    assert "needs ε ≤" in res.measured


def test_chattering_claim_needs_the_smoothing_and_the_relays_chattering_level():
    assert _judge("ch4-boundary-layer-smooths-chattering", _metrics(ALL_20X)).holds
    weak = {"z1": 30.0, "z1-bl": 10.0, "z10": 1e4, "z10-bl": 10.0}   # Z_1 only 3× smoother
    assert not _judge("ch4-boundary-layer-smooths-chattering", _metrics(ALL_20X, tv=weak)).holds
    for level in (0.1, 10.0):   # ‖z‖ far below / above the relay's chattering level
        m = _metrics(ALL_20X, level={"z1": 1.0, "z10": level})
        assert not _judge("ch4-boundary-layer-smooths-chattering", m).holds, level


SHORT = {"trajectory_time": 0.5, "duration": 1.0, "reaching_velocity_error": 0.0}


def _short(exp_id, **over):
    params = get_experiment(exp_id).resolve(SHORT | over)
    return ch4.sliding_mode_metrics(ch4.sliding_mode_study(params), params)


@pytest.fixture(scope="module")
def perturbed_claim_metrics():
    """The five experiments on a short move, twice: the runs without boundary layer from two
    different starts 1e-12 rad off the trajectory (seeds 0 and 1; one start each, to keep the
    test short)."""
    id_params = get_experiment("ch3-inverse-dynamics-uncertain").resolve(
        {k: SHORT[k] for k in ("trajectory_time", "duration")})
    common = {"ch3-inverse-dynamics-uncertain": ch3.inverse_dynamics_metrics(
        ch3.inverse_dynamics_study(id_params))}
    common |= {f"ch4-sliding-mode-{s}": _short(f"ch4-sliding-mode-{s}") for s in ("z1-bl", "z10-bl")}
    return [common | {f"ch4-sliding-mode-{s}": _short(f"ch4-sliding-mode-{s}", start_seed=seed, starts=1)
                      for s in ("z1", "z10")} for seed in (0, 1)]


def test_verdicts_and_chattering_statistics_do_not_follow_a_1e_12_change_of_the_start(
        perturbed_claim_metrics):
    a, b = perturbed_claim_metrics
    z1a, z1b = a["ch4-sliding-mode-z1"], b["ch4-sliding-mode-z1"]
    assert z1a["sample_period"] == ch4.DEFAULT_PERIOD and z1a["rho"] == ch4.DEFAULT_RHO
    # the starts are different runs: the relay amplifies a 1e-12 difference ...
    assert z1a["final_error_norm"] != z1b["final_error_norm"]
    # ... but ‖z‖ stays at the relay's chattering level ρ Ts λmax(Q22)/2 (the theory's
    # quantity), and the torque's variation, which the 1 ms scope aliases (the relay switches
    # at up to 50 kHz) and so moves by up to 2× between starts, stays well above (here ≥ 20×,
    # ≥ 1000× in the full runs) the boundary-layer run's: the margins the verdicts rest on
    assert z1b["sliding_variable_hold_level"] == pytest.approx(z1a["sliding_variable_hold_level"],
                                                               rel=0.2)
    for z in (z1a, z1b):
        assert 0.25 <= z["sliding_variable_hold_level"] / (0.5 * z["switching_band"]) <= 4.0
        assert z["torque_total_variation_hold"] > 20.0 * a["ch4-sliding-mode-z1-bl"][
            "torque_total_variation_hold"]
    # ... and so do the verdicts of both claims
    for claim_id in ("ch4-sliding-mode-removes-error", "ch4-boundary-layer-smooths-chattering"):
        assert _judge(claim_id, a).holds == _judge(claim_id, b).holds, claim_id


def test_a_layer_run_does_not_depend_on_a_1e_12_start():
    m = [_short("ch4-sliding-mode-z10-bl", **over)
         for over in ({"duration": 0.7}, {"duration": 0.7, "start_offset": 1e-12})]
    assert m[1]["hold_error_median"] == pytest.approx(m[0]["hold_error_median"], rel=1e-6)


def test_start_offsets_have_the_given_norm_and_seeded_directions():
    params = {"start_offset": 1e-12, "starts": 3, "start_seed": 0}
    offsets = ch4.start_offsets(params, 6)
    assert len(offsets) == 3 and all(np.linalg.norm(o) == pytest.approx(1e-12) for o in offsets)
    assert np.array_equal(offsets[0], ch4.start_offsets(params, 6)[0])
    assert not np.allclose(offsets[0] / 1e-12, offsets[1] / 1e-12)
    assert not ch4.start_offsets(params | {"start_offset": 0.0}, 6)[0].any()


def test_hold_error_statistics_are_quartiles_of_the_error_over_the_late_hold():
    t = np.linspace(0.0, 4.0, 401)
    q_d = np.zeros((t.size, 6))
    q = np.zeros_like(q_d)
    q[:, 0] = np.where(t >= 3.0, np.linspace(0.0, 1.0, t.size), 5.0)   # late window: t ≥ 3
    s = ch4.hold_error_statistics(t, q_d, q, hold_start=2.0)
    late = np.linspace(0.0, 1.0, t.size)[t >= 3.0]
    assert s["hold_error_median"] == pytest.approx(np.median(late))
    assert s["hold_error_q25"] < s["hold_error_median"] < s["hold_error_q75"]
    assert np.isnan(ch4.hold_error_statistics(t, q_d, q, hold_start=4.0)["hold_error_median"])


def test_converged_period_is_where_the_layer_law_stops_changing_not_a_relay_plateau():
    from drake_robctl.experiments import ch4_sample_period as sp

    periods = [1e-3, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5]

    def result(layer):
        runs = {"z1": [{"hold_error_median": 1e-3 / 3.0}] * 6,
                "z10-bl": [{"hold_error_median": 1e-3 / v} for v in layer]}
        return {"id_error": 1e-3, "periods": periods, "runs": runs}

    # measured shape: a relay plateau at 200-100 µs, the layer law's limit from 20 µs on
    m = sp.period_convergence_metrics(result([1.5, 3.28, 3.29, 3.87, 22.97, 22.97]),
                                      {"tolerance": 0.05})
    assert m["converged_period"] == 2e-5
    assert m[sp.metric_name("z10-bl", 2e-5)] == pytest.approx(22.97)
    assert sp.metric_name("z10-bl", 2e-5) == "error_reduction_z10_bl_20us"
    # still changing at the shortest period: not converged
    m = sp.period_convergence_metrics(result([1.5, 3.0, 5.0, 8.0, 12.0, 20.0]), {"tolerance": 0.05})
    assert np.isnan(m["converged_period"])
