"""Experiments: registered ids with parameters, metrics, figures and the claims they judge.

Every chapter module follows :mod:`~drake_robctl.experiments.skeleton` (parameters, a study
built through :mod:`drake_robctl.schemes`, metrics, figures, claims);
:mod:`~drake_robctl.experiments.catalog` lists the modules, :mod:`~drake_robctl.experiments.runner`
runs one experiment into an output folder.
"""
