"""Observers: estimators of disturbances and states, and the diagrams built around them.

- :class:`DisturbanceObserver` (:mod:`.disturbance_observer`): continuous integrator-model
  disturbance observer (Gorez & Galardini 1991, Figs. 2-3).
- :func:`build_siso_dob_diagram`, :func:`run_siso_step_load` (:mod:`.dob_schemes`): the P-D
  servomechanism with disturbance observer of Fig. 3 as a Drake diagram.
- :class:`ForwardKinematicsObserver` (:mod:`.stewart_fk`): discrete, warm-started
  Newton-Raphson estimate of the Stewart platform pose from its leg lengths (document 002).
"""

from drake_robctl.observers.disturbance_observer import DisturbanceObserver
from drake_robctl.observers.stewart_fk import ForwardKinematicsObserver
from drake_robctl.observers.dob_schemes import (
    SisoDobDiagram,
    build_siso_dob_diagram,
    rest_to_rest_trajectory,
    run_siso_step_load,
    simulate_siso_dob,
)

__all__ = [
    "ForwardKinematicsObserver",
    "DisturbanceObserver",
    "SisoDobDiagram",
    "build_siso_dob_diagram",
    "rest_to_rest_trajectory",
    "run_siso_step_load",
    "simulate_siso_dob",
]
