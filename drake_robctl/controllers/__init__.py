"""Controllers as Drake ``LeafSystem``\\ s.

Joint space (document 001, ch. 2-4), each holding a model ``MultibodyPlant`` as its belief:

* :class:`PDGravityController`: PD + (partial) gravity compensation.
* :class:`InverseDynamicsController`: computed torque.
* :class:`SlidingModeController`: robust sliding mode (Lyapunov redesign), with
  :func:`suggest_rho` / :func:`uncertainty_eta` to choose its robust gain.

Disturbance observers (document 003):

* :class:`DecentralizedDOBController`: discrete bank of SISO P-D controllers, each with its
  own disturbance observer (eqs. 15-17).
"""

from drake_robctl.controllers.decentralized_dob import DecentralizedDOBController
from drake_robctl.controllers._model import ModelBasedController, validate_model_plant
from drake_robctl.controllers.inverse_dynamics import InverseDynamicsController
from drake_robctl.controllers.pd_gravity import PDGravityController
from drake_robctl.controllers.sliding_mode import (
    SlidingModeController,
    sliding_mode_lyapunov_matrix,
    suggest_rho,
    uncertainty_eta,
)

__all__ = [
    "ModelBasedController",
    "validate_model_plant",
    "PDGravityController",
    "InverseDynamicsController",
    "SlidingModeController",
    "sliding_mode_lyapunov_matrix",
    "suggest_rho",
    "uncertainty_eta",
    "DecentralizedDOBController",
]
