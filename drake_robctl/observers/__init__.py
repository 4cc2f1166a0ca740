"""Observers: estimators of disturbances and states.

- :class:`DisturbanceObserver` (:mod:`.disturbance_observer`): continuous integrator-model
  disturbance observer (Gorez & Galardini 1991, Figs. 2-3); the servomechanism built around
  it is :func:`drake_robctl.schemes.servo_disturbance_observer.servo_pd_observer_loop`.
- :class:`DiscreteDisturbanceObserver` (:mod:`.discrete_disturbance_observer`): the paper's
  discrete-time observer bank (eqs. 16-17, Fig. 7), a block with its own sample period.
- :class:`ForwardKinematicsObserver` (:mod:`.stewart_fk`): discrete, warm-started
  Newton-Raphson estimate of the Stewart platform pose from its leg lengths (document 002).
"""

from drake_robctl.observers.discrete_disturbance_observer import (
    DiscreteDisturbanceObserver,
)
from drake_robctl.observers.disturbance_observer import DisturbanceObserver
from drake_robctl.observers.stewart_fk import ForwardKinematicsObserver

__all__ = [
    "ForwardKinematicsObserver",
    "DisturbanceObserver",
    "DiscreteDisturbanceObserver",
]
