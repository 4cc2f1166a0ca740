"""Ready-made robustness studies (registered sweeps) and the claims they judge.

* ``robust-link2`` (document 001, ch. 3-4): inverse dynamics vs sliding mode, with and without
  boundary layer, on the Puma whose link 2 mass and inertia are off by up to ±50 % (uniform,
  200 samples), the controllers keeping the nominal model.  Runs are the chapter 3/4
  experiments shortened to the 2 s move plus a 0.5 s hold (the sliding-mode error settles
  within it at the 20 µs sample period) and without the reaching run.
* ``robust-dob`` (document 003): P-D + exact gravity feed-forward vs P-D + observers
  (ωr = 1000 1/s, Ts = 1 ms) on the rectangle, over a 5 × 5 grid of inertia-estimate errors
  (±20 %) and unknown flange loads (0-10 kg).

``robctl sweep robust-link2`` runs one; ``robctl report`` runs both and shows their plots.
"""

from __future__ import annotations

import numpy as np

from ..experiments.registry import Claim, ClaimResult, register_claim
from .studies import Arm, Study, register_study

__all__ = ["ROBUST_LINK2", "ROBUST_DOB", "summarize_study"]

_SHORT_MOVE = {"duration": 2.5}
# one start per run (the switching law's 1e-12 offset kept): the 200 samples are the statistics
_NO_REACHING = {"reaching_velocity_error": 0.0, "starts": 1}

ROBUST_LINK2 = register_study(Study(
    id="robust-link2",
    description="inverse dynamics vs sliding mode (with / without boundary layer) over link-2 "
                "mass and inertia errors of ±50 % (controllers keep the nominal model)",
    arms=(Arm("inverse dynamics", "ch3-inverse-dynamics-uncertain", _SHORT_MOVE),
          Arm("sliding mode", "ch4-sliding-mode-z1", _SHORT_MOVE | _NO_REACHING),
          Arm("sliding mode + boundary layer", "ch4-sliding-mode-z1-bl",
              _SHORT_MOVE | _NO_REACHING)),
    samples={"link2_mass_scale": "uniform:0.5:1.5", "link2_inertia_scale": "uniform:0.5:1.5"},
    n_samples=200, seed=0,
    metrics=("final_error_norm", "max_error", "torque_total_variation", "max_torque")))

ROBUST_DOB = register_study(Study(
    id="robust-dob",
    description="P-D + exact gravity feed-forward vs P-D + disturbance observers "
                "(ωr = 1000 1/s, Ts = 1 ms) on the rectangle, over inertia-estimate errors "
                "±20 % and unknown flange loads 0-10 kg",
    arms=(Arm("P-D + gravity", "dob-rect-pd-gravity"),
          Arm("P-D + observer", "dob-rect-dob-1000-1ms")),
    grid={"inertia_estimate_scale": tuple(np.round(np.linspace(0.8, 1.2, 5), 3)),
          "payload_mass": tuple(np.linspace(0.0, 10.0, 5))},
    metrics=("max_cartesian_error", "rms_cartesian_error")))


def summarize_study(df, metric: str) -> dict:
    """Per-arm median, 95th percentile and worst value of ``metric`` over the ok runs."""
    ok = df[df["status"] == "ok"]
    out = {}
    for arm, rows in ok.groupby("arm"):
        values = rows[metric].astype(float).to_numpy()
        out[arm] = {"median": float(np.median(values)), "p95": float(np.percentile(values, 95)),
                    "max": float(values.max()), "n": int(values.size),
                    "failed": int((df[(df["arm"] == arm)]["status"] != "ok").sum())}
    return out


def _judge_link2(tables) -> ClaimResult:
    s = summarize_study(tables["robust-link2"], "final_error_norm")
    idm, smc = s["inverse dynamics"], s["sliding mode"]
    bl = s["sliding mode + boundary layer"]
    text = "; ".join(f"{arm}: median {v['median']:.3g} rad, 95th pct {v['p95']:.3g}, worst "
                     f"{v['max']:.3g} ({v['n']} ok, {v['failed']} failed)" for arm, v in s.items())
    return ClaimResult(text, smc["p95"] < 0.1 * idm["p95"] and bl["p95"] < 0.1 * idm["p95"])


def _judge_dob(tables) -> ClaimResult:
    s = summarize_study(tables["robust-dob"], "max_cartesian_error")
    g, o = s["P-D + gravity"], s["P-D + observer"]
    text = "; ".join(f"{arm}: max Cartesian error median {v['median'] * 1e3:.3g} mm, worst "
                     f"{v['max'] * 1e3:.3g} mm ({v['n']} ok, {v['failed']} failed)"
                     for arm, v in s.items())
    return ClaimResult(text, o["max"] <= g["median"])


#: Claims judged from study tables (``{study_id: DataFrame}``), not from single experiments.
STUDY_CLAIMS = (
    Claim(id="robust-link2", source="001 ch. 3-4 (study)",
          text="over ±50 % link-2 mass/inertia errors, sliding mode keeps the final error ≥ 10× "
               "below inverse dynamics (95th percentile over the 200 samples, a statistic over "
               "perturbed robots that the relay's round-off does not decide), with and without "
               "boundary layer.  The arms are the Z_1 experiments as we read the report: ρ = 20 "
               "and one absolute ε = 1e-4, whose layer is a weak linear law for Z_1's small z "
               "(steady-state reduction 1.6× on the nominal uncertain robot; see "
               "ch4-sliding-mode-removes-error)",
          paper_value="(robustness argument of ch. 4)", experiments=("robust-link2",),
          evaluate=_judge_link2),
    Claim(id="robust-dob", source="003 (study)",
          text="over ±20 % inertia-estimate errors and 0-10 kg loads, the observer's worst "
               "error stays below the typical error of exact gravity feed-forward",
          paper_value="the observer is robust to inertia errors and loads (Figs. 8-9 discussion)",
          experiments=("robust-dob",), evaluate=_judge_dob),
)

for _claim in STUDY_CLAIMS:
    register_claim(_claim)
