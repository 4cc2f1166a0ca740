"""The registered robustness studies are well-formed, and their claims judge real tables."""

from __future__ import annotations

import pandas as pd

from drake_robctl.sweeps import robustness_studies as rs
from drake_robctl.report import judge_claims
from drake_robctl.sweeps.engine import plan_sweep


def test_robust_link2_plans_200_samples_per_arm_on_identical_perturbations():
    plan = plan_sweep("robust-link2")
    assert len(plan.rows) == 3 * 200
    by_arm = {}
    for row in plan.rows:
        by_arm.setdefault(row.labels["arm"], []).append((row.params["link2_mass_scale"],
                                               row.params["link2_inertia_scale"]))
    values = list(by_arm.values())
    assert values[0] == values[1] == values[2]
    masses = [m for m, _ in values[0]]
    assert 0.5 <= min(masses) < 0.6 and 1.4 < max(masses) <= 1.5


def test_robust_dob_is_a_two_key_grid_per_arm():
    plan = plan_sweep("robust-dob")
    assert len(plan.rows) == 2 * 25
    loads = sorted({row.params["payload_mass"] for row in plan.rows})
    assert loads[0] == 0.0 and loads[-1] == 10.0


def _table(arms_errors, metric):
    rows = [{"arm": arm, metric: e, "status": "ok"} for arm, errs in arms_errors.items() for e in errs]
    return pd.DataFrame(rows)


def test_study_claims_judge_the_tables():
    link2 = _table({"inverse dynamics": [1e-3, 2e-3, 3e-3], "sliding mode": [1e-5, 2e-5, 3e-5],
                    "sliding mode + boundary layer": [2e-5, 3e-5, 4e-5]}, "final_error_norm")
    dob = _table({"P-D + gravity": [1e-3, 1.2e-3], "P-D + observer": [1e-4, 3e-4]},
                 "max_cartesian_error")
    rows = {r["id"]: r for r in judge_claims({"robust-link2": link2, "robust-dob": dob})}
    assert rows["robust-link2"]["holds"] is True and "median" in rows["robust-link2"]["measured"]
    assert rows["robust-dob"]["holds"] is True
    worse = _table({"inverse dynamics": [1e-3], "sliding mode": [5e-4],
                    "sliding mode + boundary layer": [5e-4]}, "final_error_norm")
    rows = {r["id"]: r for r in judge_claims({"robust-link2": worse, "robust-dob": dob})}
    assert rows["robust-link2"]["holds"] is False
    assert rs.summarize_study(link2, "final_error_norm")["sliding mode"]["n"] == 3
