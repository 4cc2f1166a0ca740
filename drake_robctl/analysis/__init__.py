"""Analysis: closed-form and numerical studies of the control schemes (no simulation).

- :mod:`~drake_robctl.analysis.dob_sensitivity`: transfer functions, characteristic polynomial,
  Routh-Hurwitz bounds, root loci and envelopes of the P-D servo with disturbance observer
  (Gorez & Galardini 1991, eqs. 5-12, Figs. 5-6).
- :mod:`~drake_robctl.analysis.mrac_design`: the MRAC reference model and the Lyapunov weights
  P2, P3 of the adaptive PD law (document 002, eqs. 61-63).
"""

from drake_robctl.analysis.mrac_design import (
    mrac_weights,
    mrac_weights_closed_form,
    reference_model_matrix,
)
from drake_robctl.analysis.dob_sensitivity import (
    PAPER_BANDWIDTH_RATIO_RANGE,
    PAPER_BETA_RANGE,
    PAPER_DELTA_RANGE,
    PAPER_GAMMA,
    PAPER_ZETA,
    MismatchCoefficients,
    SensitivityGrid,
    StabilityBounds,
    characteristic_polynomial,
    characteristic_roots,
    damping_ratios,
    is_stable_by_bounds,
    max_time_constant_ratio,
    min_damping,
    mismatch_coefficients,
    nominal_regulation_tf,
    nominal_tracking_tf,
    plot_root_loci,
    plot_root_locus_envelopes,
    plot_stability_region,
    regulation_tf,
    root_loci,
    routh_hurwitz_stable,
    routh_table,
    sensitivity_grid,
    stability_bounds,
    time_constants,
    tracking_tf,
)

__all__ = [
    "mrac_weights",
    "mrac_weights_closed_form",
    "reference_model_matrix",
    "PAPER_BANDWIDTH_RATIO_RANGE",
    "PAPER_BETA_RANGE",
    "PAPER_DELTA_RANGE",
    "PAPER_GAMMA",
    "PAPER_ZETA",
    "MismatchCoefficients",
    "SensitivityGrid",
    "StabilityBounds",
    "characteristic_polynomial",
    "characteristic_roots",
    "damping_ratios",
    "is_stable_by_bounds",
    "max_time_constant_ratio",
    "min_damping",
    "mismatch_coefficients",
    "nominal_regulation_tf",
    "nominal_tracking_tf",
    "plot_root_loci",
    "plot_root_locus_envelopes",
    "plot_stability_region",
    "regulation_tf",
    "root_loci",
    "routh_hurwitz_stable",
    "routh_table",
    "sensitivity_grid",
    "stability_bounds",
    "time_constants",
    "tracking_tf",
]
