"""Controllers as Drake ``LeafSystem``\\ s.

Joint space (document 001, ch. 2-4), each holding a model ``MultibodyPlant`` as its belief:

* :class:`PDGravityController`: PD + (partial) gravity compensation.
* :class:`InverseDynamicsController`: computed torque.
* :class:`SlidingModeController`: robust sliding mode (Lyapunov redesign), with
  :func:`suggest_rho` / :func:`uncertainty_eta` to choose its robust gain;
  :class:`RobustCompensation` and :class:`QuadraticForm` are its two nonlinear blocks for the
  block-scheme drawing of Fig. 4.2.

Workspace (document 001, ch. 5):

* :class:`WorkspacePDGravityController`, :class:`WorkspaceInverseDynamicsController` (pose
  error with :func:`orientation_error`), and the report's own scheme
  :class:`JointViaIKController` (workspace trajectory → IK at a lower rate → interpolation →
  joint-space control).

Stewart platform (document 002):

* :class:`LegPDController` (fixed gains, eq. 40) and :class:`MRACLegController` (adaptive PD
  gains, eqs. 76-77) on leg lengths.

Disturbance observers (document 003):

* :class:`DecentralizedDOBController`: discrete bank of SISO P-D controllers, each with its
  own disturbance observer (eqs. 15-17).
"""

from drake_robctl.controllers.decentralized_dob import DecentralizedDOBController
from drake_robctl.controllers._model import ModelBasedController, validate_model_plant
from drake_robctl.controllers.inverse_dynamics import InverseDynamicsController
from drake_robctl.controllers.ik_joint_scheme import (
    InverseKinematicsError,
    JointViaIKController,
    LinearJointInterpolator,
    SampledInverseKinematics,
)
from drake_robctl.controllers.mrac import MRACLegController
from drake_robctl.controllers.pd_gravity import PDGravityController
from drake_robctl.controllers.sliding_mode_blocks import QuadraticForm, RobustCompensation
from drake_robctl.controllers.stewart_pd import LegPDController
from drake_robctl.controllers.sliding_mode import (
    SlidingModeController,
    sliding_mode_lyapunov_matrix,
    suggest_rho,
    uncertainty_eta,
)
from drake_robctl.controllers.workspace import (
    ORIENTATION_REPRESENTATIONS,
    SingularityDampingWarning,
    WorkspaceInverseDynamicsController,
    WorkspacePDGravityController,
    damped_least_squares_inverse,
    orientation_error,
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
    "DecentralizedDOBController",
    "orientation_error",
    "ORIENTATION_REPRESENTATIONS",
    "SingularityDampingWarning",
    "WorkspacePDGravityController",
    "WorkspaceInverseDynamicsController",
    "damped_least_squares_inverse",
    "SampledInverseKinematics",
    "LinearJointInterpolator",
    "JointViaIKController",
    "InverseKinematicsError",
    "LegPDController",
    "MRACLegController",
]
