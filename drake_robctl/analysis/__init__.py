"""Analysis: closed-form and numerical studies of the control schemes (no plots).

Import the module you need; this package imports none of them, so that importing one analysis
does not pull in SciPy's signal processing or matplotlib.

Document 001 (Puma 560)
    :mod:`~drake_robctl.analysis.joint_tracking` (tracking metrics, settling, torque total
    variation), :mod:`~drake_robctl.analysis.joint_stability` (Lyapunov functions, the
    partial-gravity fixed point, the inverse-dynamics steady error),
    :mod:`~drake_robctl.analysis.sliding_mode_sampling` (the switching band of a sampled
    sliding-mode law), :mod:`~drake_robctl.analysis.step_timing` (computation per control step).
Document 002 (Stewart platform)
    :mod:`~drake_robctl.analysis.stewart_tables` (the Tables 1-2 errors),
    :mod:`~drake_robctl.analysis.stewart_gains` (the fixed leg-gain rule).
Document 003 (disturbance observers)
    :mod:`~drake_robctl.analysis.dob_transfer_functions` (eqs. 7-9),
    :mod:`~drake_robctl.analysis.dob_sensitivity` (characteristic polynomial, Routh-Hurwitz
    bounds, root loci, Figs. 5-6), :mod:`~drake_robctl.analysis.sampled_loop` (the sampled
    observer-bank loop, linearized from the systems the simulation runs),
    :mod:`~drake_robctl.analysis.rectangle_tracking` (Figs. 8-9 errors).
"""
