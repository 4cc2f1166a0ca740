"""Controllers as Drake ``LeafSystem``\\ s.

Every controller whose belief is a model ``MultibodyPlant`` derives from
:class:`ModelBasedController` (its model context in a per-context cache entry, continuous
or sampled realisation, one rule for the first sample).

Joint space (document 001, ch. 2-4):

* :class:`PDGravityController`: PD + (partial) gravity compensation.
* :class:`InverseDynamicsController`: computed torque.
* :class:`SlidingModeController`: robust sliding mode (Lyapunov redesign), with
  :func:`suggest_rho` / :func:`uncertainty_eta` to choose its robust gain;
  :class:`RobustCompensation` and :class:`QuadraticForm` are its two nonlinear blocks for the
  block-scheme drawing of Fig. 4.2.

Workspace (document 001, ch. 5):

* :class:`WorkspacePDGravityController`, :class:`WorkspaceInverseDynamicsController` (pose
  error with :func:`drake_robctl.rotations.orientation_error`);
* :class:`SampledInverseKinematics` and :class:`LinearJointInterpolator`, the blocks of the
  report's own scheme (workspace trajectory → IK at a lower rate → interpolation →
  joint-space control, assembled by :mod:`drake_robctl.schemes.joint_via_ik`).

Stewart platform (document 002):

* :class:`LegPDController` (fixed gains, eq. 40) and :class:`MRACLegController` (adaptive PD
  gains, eqs. 76-77) on leg lengths.

Disturbance observers (document 003):

* :class:`DiscretePDBank`: the bank of discrete SISO P-D controllers (eqs. 14-15), a block of
  the Fig. 7 scheme beside the observers
  (:class:`drake_robctl.observers.DiscreteDisturbanceObserver`), each with its own period.
"""

from drake_robctl.controllers.discrete_pd_bank import DiscretePDBank
from drake_robctl.controllers._model import ModelBasedController, validate_model_plant
from drake_robctl.controllers.inverse_dynamics import InverseDynamicsController
from drake_robctl.controllers.mrac import MRACLegController
from drake_robctl.controllers.pd_gravity import PDGravityController
from drake_robctl.controllers.sampled_ik import (
    InverseKinematicsError,
    LinearJointInterpolator,
    SampledInverseKinematics,
)
from drake_robctl.controllers.sliding_mode_blocks import QuadraticForm, RobustCompensation
from drake_robctl.controllers.stewart_pd import LegPDController
from drake_robctl.controllers.sliding_mode import (
    SlidingModeController,
    sliding_mode_lyapunov_matrix,
    suggest_rho,
    uncertainty_eta,
)
from drake_robctl.controllers.workspace import (
    SingularityDampingWarning,
    WorkspaceInverseDynamicsController,
    WorkspacePDGravityController,
    damped_least_squares_inverse,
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
    "RobustCompensation",
    "QuadraticForm",
    "DiscretePDBank",
    "SingularityDampingWarning",
    "WorkspacePDGravityController",
    "WorkspaceInverseDynamicsController",
    "damped_least_squares_inverse",
    "SampledInverseKinematics",
    "LinearJointInterpolator",
    "InverseKinematicsError",
    "LegPDController",
    "MRACLegController",
]
