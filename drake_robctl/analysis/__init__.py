"""Analysis: closed-form and numerical studies of the control schemes.

Import the module you need; this package imports none of them (so that importing one
analysis does not pull in SciPy's signal processing or matplotlib):

- :mod:`~drake_robctl.analysis.dob_sensitivity`: transfer functions, characteristic polynomial,
  Routh-Hurwitz bounds, root loci and envelopes of the P-D servo with disturbance observer
  (Gorez & Galardini 1991, eqs. 5-12, Figs. 5-6).
"""
