r"""Workspace (operational-space) controllers of the Puma report, chapter 5.

Both controllers regulate or track the pose of an end-effector frame ``T`` (the flange
frame of the model plant, or a ``tool`` frame rigidly attached to it) given as a
:class:`~pydrake.math.RigidTransform` trajectory, with the position **and orientation**
error

.. math::

    e = \begin{bmatrix} e_P \\ e_O \end{bmatrix}
      = \begin{bmatrix} p_d - p(q) \\ \operatorname{orientation\_error}(R_d, R(q)) \end{bmatrix},

where :func:`~drake_robctl.rotations.orientation_error` is the rotation vector (axis-angle,
default) or the quaternion vector part of :math:`R_d R^\mathsf{T}`, both in the base frame,
free of the wrap-around flaw of Euler-angle differences.  The Jacobian is the geometric one
of the controlled frame, rows :math:`[v; \omega]` in the base frame (as ``jacob0``), and
:math:`\dot J \dot q` its velocity-product term, both from the model plant
(``CalcJacobianSpatialVelocity`` and ``CalcBiasSpatialAcceleration``).

* :class:`WorkspacePDGravityController` (report Fig. 5.1):
  :math:`u = J^\mathsf{T}(K_p e - K_d J\dot q) + \hat g(q)`.
* :class:`WorkspaceInverseDynamicsController`:
  :math:`u = \hat M J^{-1}(\ddot x_d + K_d \dot e + K_p e - \dot J\dot q) + \hat n`, with a
  damped least-squares inverse near singularities that is *reported* on output ports.

Both derive from :class:`~drake_robctl.controllers.ModelBasedController`, the base of every
controller whose belief is a model plant: the separate model ``MultibodyPlant``, its context
held per context in a scratch cache entry (one evaluation is one Python callback), SPD gains
(scalar, 6-vector or 6×6 matrix), and either a continuous law (direct feedthrough) or a
sampled one (``period``: discrete state, periodic update, state output ports, zero-order
hold, held outputs at the law's value from the simulator's initialization).  Their desired
inputs are the tool's pose, spatial velocity and acceleration instead of the joint-space
``desired_state``, and their law has more outputs than ``actuation`` (``pose_error``, and
the singularity diagnostics).
"""

from __future__ import annotations

import warnings

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.tree import Frame, JacobianWrtVariable

from drake_robctl.controllers._model import ModelBasedController, validate_model_plant
from drake_robctl.rotations import ORIENTATION_REPRESENTATIONS, orientation_error_into
from drake_robctl.validation import (
    as_gain_matrix,
    as_transform_matrix,
    check_finite,
    check_positive,
)

__all__ = [
    "damped_least_squares_inverse",
    "SingularityDampingWarning",
    "WorkspacePDGravityController",
    "WorkspaceInverseDynamicsController",
]

# Rows of Drake's spatial quantities are [ω; v]; ours are [v; ω].
_VW = np.array([3, 4, 5, 0, 1, 2])


class SingularityDampingWarning(RuntimeWarning):
    """A workspace inverse-dynamics controller switched to its damped least-squares inverse."""


# ============================================================================ damped inverse
def _damped_gains(s: np.ndarray, eps: float, lam_max: float) -> tuple[np.ndarray, float]:
    """Gains σᵢ/(σᵢ² + λ²) of the damped inverse for singular values ``s`` (descending), and λ²."""
    smin = s[-1]
    if smin >= eps:
        return 1.0 / s, 0.0
    lam2 = (1.0 - (smin / eps) ** 2) * lam_max ** 2
    return s / (s * s + lam2), lam2


def damped_least_squares_inverse(J, singular_value_threshold: float = 0.04,
                                 max_damping: float = 0.04):
    r"""Inverse of a square Jacobian, damped near singularities (Nakamura / Chiaverini).

    With the SVD :math:`J = U \Sigma V^\mathsf{T}` and :math:`\sigma_{\min}` its smallest
    singular value,

    .. math::

        J^{\#} = V\,\operatorname{diag}\!\Big(\frac{\sigma_i}{\sigma_i^2 + \lambda^2}\Big)U^\mathsf{T}
               = J^\mathsf{T}(J J^\mathsf{T} + \lambda^2 I)^{-1}, \qquad
        \lambda^2 = \begin{cases} 0 & \sigma_{\min} \ge \varepsilon \\
            \big(1 - (\sigma_{\min}/\varepsilon)^2\big)\,\lambda_{\max}^2 & \sigma_{\min} < \varepsilon
        \end{cases}

    so :math:`J^{\#} = J^{-1}` exactly away from singularities (:math:`\sigma_{\min} \ge
    \varepsilon`) and the damping grows continuously to :math:`\lambda_{\max}^2` at a
    singularity, where the largest gain of :math:`J^{\#}` is bounded by
    :math:`1/(2\lambda_{\max})`.

    Parameters
    ----------
    J : (m, m) array_like
        Square Jacobian.
    singular_value_threshold : float
        :math:`\varepsilon > 0`, in the units of J's singular values (for the Puma's
        ``jacob0`` [v; ω] rows: m/rad and dimensionless mixed; its σ_min is about 0.2 at
        ``qn`` and 0.0045 at :math:`q_5` = 0.01 rad).
    max_damping : float
        :math:`\lambda_{\max} > 0`, same units.

    Returns
    -------
    J_inv : (m, m) ndarray
    sigma_min : float
    damping : float
        :math:`\lambda^2` (0 when the plain inverse was used).
    """
    eps = check_positive("singular_value_threshold", singular_value_threshold)
    lam_max = check_positive("max_damping", max_damping)
    J = np.asarray(J, dtype=float)
    if J.ndim != 2 or J.shape[0] != J.shape[1]:
        raise ValueError(f"J must be a square matrix, got shape {J.shape}")
    check_finite("J (the Jacobian)", J)  # the SVD would fail with LinAlgError, naming nothing
    U, s, Vt = np.linalg.svd(J)
    gains, lam2 = _damped_gains(s, eps, lam_max)
    return (Vt.T * gains) @ U.T, float(s[-1]), lam2


# ============================================================================ shared machinery
def _as_tool(tool) -> RigidTransform:
    X = as_transform_matrix("tool", tool, allow_none=True)
    return RigidTransform(RotationMatrix(X[:3, :3]), X[:3, 3])


def _end_effector_frame(model_plant, frame) -> Frame:
    if frame is None:
        if not model_plant.HasBodyNamed("link6"):
            raise ValueError("frame must be given: model_plant has no body 'link6' (the Puma 560 flange)")
        return model_plant.GetBodyByName("link6").body_frame()
    if not isinstance(frame, Frame):
        raise ValueError(f"frame must be a pydrake Frame of model_plant, got {type(frame).__name__}")
    if frame.GetParentPlant() is not model_plant:
        raise ValueError(f"frame {frame.name()!r} must belong to model_plant (the controller's model)")
    return frame


class _WorkspaceController(ModelBasedController):
    """The tool frame, gains, desired inputs and kinematics shared by the two workspace laws.

    The law's outputs are ``actuation`` (n), ``pose_error`` (6) and, for the inverse-dynamics
    law, ``min_singular_value`` and ``singularity_damping`` (1 each); subclasses implement
    ``_calc_law(context, workspace)`` writing them, in that order, into ``workspace.buffer``.
    """

    def __init__(self, model_plant, kp, kd, *, frame, tool, period, orientation,
                 use_desired_velocity: bool, use_desired_acceleration: bool,
                 with_force_elements: bool, with_singularity_outputs: bool):
        n = validate_model_plant(model_plant)
        frame = _end_effector_frame(model_plant, frame)
        tool = _as_tool(tool)
        if period is not None:
            check_positive("period", period)
        if orientation not in ORIENTATION_REPRESENTATIONS:
            raise ValueError(f"orientation must be one of {ORIENTATION_REPRESENTATIONS}, got {orientation!r}")
        kp = as_gain_matrix("kp", kp, 6)
        kd = as_gain_matrix("kd", kd, 6)
        desired = [("desired_pose", AbstractValue.Make(RigidTransform()))]
        if use_desired_velocity:
            desired.append(("desired_spatial_velocity", 6))
        if use_desired_acceleration:
            desired.append(("desired_spatial_acceleration", 6))
        outputs = [("pose_error", 6)]
        if with_singularity_outputs:
            outputs += [("min_singular_value", 1), ("singularity_damping", 1)]
        ModelBasedController.__init__(
            self, model_plant, period=period, with_force_elements=with_force_elements,
            desired_inputs=desired, outputs=outputs,
            buffer_size=n + sum(size for _, size in outputs))
        self._kp, self._kd = kp, kd
        self._frame = frame
        self._tool = tool
        self._p_FT = tool.translation().copy()
        self._R_FT = tool.rotation().matrix().copy()
        self._tool_is_identity = bool(np.array_equal(tool.GetAsMatrix4(), np.eye(4)))
        self._orientation = orientation
        self._quaternion = orientation == "quaternion"
        self._world = model_plant.world_frame()
        self._desired_pose_port = self._desired_ports["desired_pose"]
        self._desired_velocity_port = self._desired_ports.get("desired_spatial_velocity")
        self._desired_acceleration_port = self._desired_ports.get("desired_spatial_acceleration")

    # ------------------------------------------------------------------ properties, getters
    @property
    def frame(self) -> Frame:
        """The model plant's frame the tool is attached to (default: the flange, ``link6``)."""
        return self._frame

    @property
    def tool(self) -> RigidTransform:
        """Pose :math:`X_{FT}` of the controlled (tool) frame in :attr:`frame`."""
        return RigidTransform(self._tool)

    @property
    def orientation(self) -> str:
        """Orientation-error representation (``"axis_angle"`` or ``"quaternion"``)."""
        return self._orientation

    @property
    def kp(self) -> np.ndarray:
        """Proportional gain matrix (6, 6), rows/columns [position; orientation]."""
        return self._kp.copy()

    @property
    def kd(self) -> np.ndarray:
        """Derivative gain matrix (6, 6)."""
        return self._kd.copy()

    def get_input_port_desired_pose(self):
        """Input port ``desired_pose``: abstract :class:`RigidTransform` of the tool frame in the base."""
        return self._desired_pose_port

    def get_input_port_desired_spatial_velocity(self):
        """Input port ``desired_spatial_velocity``: :math:`[v_d; \\omega_d]` (6).

        Raises
        ------
        RuntimeError
            If this controller has no such input.
        """
        return self._desired_input("desired_spatial_velocity",
                                   " (construct it with velocity_feedforward=True)")

    def get_input_port_desired_spatial_acceleration(self):
        """Input port ``desired_spatial_acceleration``: :math:`[a_d; \\alpha_d]` (6).

        Raises
        ------
        RuntimeError
            If this controller has no such input.
        """
        return self._desired_input("desired_spatial_acceleration")

    def get_output_port_pose_error(self):
        """Output port ``pose_error``: :math:`e = [p_d - p;\\ e_O]` (6) used by the law."""
        return self._output_ports["pose_error"]

    # ------------------------------------------------------------------ model kinematics
    def _kinematics(self, plant_context, X_d: RigidTransform, pose_error: np.ndarray) -> np.ndarray:
        """Write e into ``pose_error``; return J (6, n), rows [v; ω], of the tool frame."""
        plant = self._plant
        X_WF = plant.CalcRelativeTransform(plant_context, self._world, self._frame).GetAsMatrix34()
        X_d = X_d.GetAsMatrix34()
        R = X_WF[:, :3]
        if self._tool_is_identity:
            p = X_WF[:, 3]
        else:
            p = X_WF[:, 3] + R @ self._p_FT
            R = R @ self._R_FT
        pose_error[:3] = X_d[:, 3] - p
        orientation_error_into(X_d[:, :3], R, pose_error[3:], quaternion=self._quaternion)
        J = plant.CalcJacobianSpatialVelocity(plant_context, JacobianWrtVariable.kV, self._frame,
                                              self._p_FT, self._world, self._world)
        return J[_VW]


# ============================================================================ PD + gravity
class WorkspacePDGravityController(_WorkspaceController):
    r"""Workspace PD control with gravity compensation (document 001, ch. 5, Fig. 5.1).

    .. pydrake_system::

        name: WorkspacePDGravityController
        input_ports:
        - estimated_state
        - desired_pose
        - desired_spatial_velocity (optional)
        output_ports:
        - actuation
        - pose_error

    The law is

    .. math::

        u = J^\mathsf{T}(q)\big(K_p\,e - K_d\,J(q)\dot q\big) + \hat g(q), \qquad
        e = \begin{bmatrix} p_d - p(q) \\ e_O(R_d, R(q)) \end{bmatrix},

    with :math:`J` the geometric Jacobian of the tool frame (rows :math:`[v;\omega]`, base
    frame), :math:`e_O` from :func:`~drake_robctl.rotations.orientation_error` and
    :math:`\hat g = -\tau_g` the model's gravity torque.  The derivative acts on the
    end-effector velocity :math:`J\dot q` (the report's regulation law); with
    ``velocity_feedforward=True`` it acts on the velocity error instead,
    :math:`K_d(V_d - J\dot q)`, with :math:`V_d` from the ``desired_spatial_velocity`` port.

    Stability (constant :math:`X_d`, exact model): with
    :math:`K_p = \operatorname{blkdiag}(K_P, k_O I_3)` (any SPD :math:`K_P`, a scalar
    orientation gain) and the axis-angle error,
    :math:`V = \tfrac12\dot q^\mathsf{T}M\dot q + \tfrac12 e_P^\mathsf{T}K_P e_P + \tfrac12 k_O\theta^2`
    has :math:`\dot V = -\dot q^\mathsf{T}(D + J^\mathsf{T}K_d J)\dot q \le 0` (D the joint
    damping), because :math:`\dot e_P = -v` and :math:`\tfrac{d}{dt}\tfrac12\theta^2 =
    -e_O^\mathsf{T}\omega`; with the quaternion error the same holds with
    :math:`4k_O(1 - w)` in place of :math:`\tfrac12 k_O\theta^2`.  By LaSalle the pose
    converges to :math:`X_d` wherever :math:`J` has full rank at the equilibrium.  A
    general 6×6 :math:`K_p` mixing the orientation rows is only locally covered by this
    argument.  The actuation input is :math:`B^{-1}u`.

    Parameters
    ----------
    model_plant : pydrake.multibody.plant.MultibodyPlant
        Finalized, fully actuated model (the controller's belief); must outlive this system.
    kp, kd : float, array_like (6,) or array_like (6, 6)
        Gains on :math:`[e_P; e_O]` (N/m and N·m/rad) and on :math:`J\dot q` (N·s/m,
        N·m·s/rad): scalar (k·I), 6-vector (diagonal) or SPD matrix.
    frame : pydrake Frame, optional
        Frame of ``model_plant`` carrying the tool; default the Puma flange (``link6``).
    tool : RigidTransform or (4, 4) array_like, optional
        Pose :math:`X_{FT}` of the controlled tool frame in ``frame`` (default identity).
    velocity_feedforward : bool
        Damp the velocity error :math:`V_d - J\dot q` (adds the ``desired_spatial_velocity``
        port) instead of :math:`J\dot q`.
    orientation : {"axis_angle", "quaternion"}
        Orientation-error representation, see :func:`~drake_robctl.rotations.orientation_error`.
    period : float or None
        ``None`` for a continuous law, or the sample period ``Ts > 0`` [s] of a sampled law
        (zero-order hold: ``actuation`` and ``pose_error`` are discrete state updated at
        ``k Ts`` and at the simulator's initialization; zero in a context that has seen
        neither).

    Raises
    ------
    ValueError
        If ``model_plant`` is not finalized or not fully actuated, a gain is not SPD 6×6,
        ``frame``/``tool`` are invalid, ``orientation`` is unknown or ``period`` is not > 0.
    """

    def __init__(self, model_plant, kp, kd, *, frame=None, tool=None,
                 velocity_feedforward: bool = False, orientation: str = "axis_angle", period=None):
        _WorkspaceController.__init__(
            self, model_plant, kp, kd, frame=frame, tool=tool, period=period,
            orientation=orientation, use_desired_velocity=bool(velocity_feedforward),
            use_desired_acceleration=False, with_force_elements=False,
            with_singularity_outputs=False)
        self._velocity_feedforward = bool(velocity_feedforward)

    @property
    def velocity_feedforward(self) -> bool:
        """Whether the derivative term acts on :math:`V_d - J\\dot q`."""
        return self._velocity_feedforward

    def _calc_law(self, context, workspace):
        n, buf = self._n, workspace.buffer
        e = buf[n:n + 6]
        J = self._kinematics(workspace.plant_context, self._desired_pose_port.Eval(context), e)
        velocity_error = J @ workspace.x[n:]
        if self._velocity_feedforward:
            velocity_error = self._desired_velocity_port.Eval(context) - velocity_error
        else:
            velocity_error = -velocity_error
        wrench = self._kp @ e + self._kd @ velocity_error
        buf[:n] = J.T @ wrench - self._plant.CalcGravityGeneralizedForces(workspace.plant_context)
        return buf


# ============================================================================ inverse dynamics
class WorkspaceInverseDynamicsController(_WorkspaceController):
    r"""Workspace inverse dynamics (resolved-acceleration computed torque), document 001, ch. 5.

    .. pydrake_system::

        name: WorkspaceInverseDynamicsController
        input_ports:
        - estimated_state
        - desired_pose
        - desired_spatial_velocity
        - desired_spatial_acceleration
        output_ports:
        - actuation
        - pose_error
        - min_singular_value
        - singularity_damping

    The law is

    .. math::

        u &= \hat M(q)\,J^{\#}(q)\big(\ddot x_d + K_d\dot e + K_p e - \dot J\dot q\big)
             + \hat n(q, \dot q), \\
        e &= \begin{bmatrix} p_d - p \\ e_O(R_d, R) \end{bmatrix}, \qquad
        \dot e = V_d - J\dot q = \begin{bmatrix} v_d - v \\ \omega_d - \omega \end{bmatrix},

    with :math:`\ddot x_d = [a_d; \alpha_d]` the ``desired_spatial_acceleration``,
    :math:`\dot J\dot q` the model's bias spatial acceleration of the tool frame
    (``CalcBiasSpatialAcceleration``, reordered [a; α]) and :math:`\hat M \ddot q^* + \hat n`
    evaluated in one recursive Newton-Euler pass, ``CalcInverseDynamics(context, q̈*,
    forces)`` with the model's force elements (gravity, joint damping), as the joint-space
    :class:`~drake_robctl.controllers.InverseDynamicsController`.  With an exact model and
    :math:`J^{\#} = J^{-1}`, the closed loop is :math:`\ddot e_P + K_d\dot e_P + K_p e_P = 0`
    for the position and, for the orientation, the same linear dynamics in
    :math:`(e_O, \omega_d - \omega)`, which is the orientation error dynamics to first
    order in :math:`e_O` (exactly, :math:`\dot e_O \ne \omega_d - \omega` for large errors).

    **Singularities.**  :math:`J^{\#}` is :func:`damped_least_squares_inverse`: the exact
    inverse while :math:`\sigma_{\min}(J) \ge` ``singular_value_threshold`` (ε), and
    :math:`J^\mathsf{T}(JJ^\mathsf{T} + \lambda^2 I)^{-1}` with
    :math:`\lambda^2 = (1 - (\sigma_{\min}/\varepsilon)^2)\lambda_{\max}^2` below it.  This is
    reported, never silent: the outputs ``min_singular_value`` (σ_min) and
    ``singularity_damping`` (λ², 0 when the exact inverse is used) carry it at every
    evaluation (log them to count damped steps), and the first damped evaluation of each
    controller object issues a :class:`SingularityDampingWarning`.  While damped, the
    tracking law is not exact (the task-space error dynamics are no longer linear).

    Parameters
    ----------
    model_plant : pydrake.multibody.plant.MultibodyPlant
        Finalized, fully actuated model with 6 degrees of freedom (J square).
    kp, kd : float, array_like (6,) or array_like (6, 6)
        Outer-loop gains (1/s², 1/s): scalar, 6-vector or SPD matrix; ``kp = ω²``,
        ``kd = 2ζω`` gives a critically damped loop for ζ = 1.
    frame, tool, orientation, period
        As :class:`WorkspacePDGravityController`.
    singular_value_threshold : float
        ε > 0 (see above); default 0.04.
    max_damping : float
        :math:`\lambda_{\max} > 0`; default 0.04.

    Raises
    ------
    ValueError
        If ``model_plant`` is invalid or has not 6 degrees of freedom, a gain is not SPD
        6×6, ``frame``/``tool``/``orientation`` are invalid, or ``period``,
        ``singular_value_threshold`` or ``max_damping`` are not > 0.
    """

    def __init__(self, model_plant, kp, kd, *, frame=None, tool=None,
                 orientation: str = "axis_angle", period=None,
                 singular_value_threshold: float = 0.04, max_damping: float = 0.04):
        n = validate_model_plant(model_plant)
        if n != 6:
            raise ValueError(f"model_plant must have 6 degrees of freedom for a square Jacobian, got {n}")
        eps = check_positive("singular_value_threshold", singular_value_threshold)
        lam_max = check_positive("max_damping", max_damping)
        _WorkspaceController.__init__(
            self, model_plant, kp, kd, frame=frame, tool=tool, period=period,
            orientation=orientation, use_desired_velocity=True, use_desired_acceleration=True,
            with_force_elements=True, with_singularity_outputs=True)
        self._eps, self._lam_max = eps, lam_max
        self._warned = False        # one SingularityDampingWarning per controller object

    @property
    def singular_value_threshold(self) -> float:
        """ε: σ_min(J) below which the inverse is damped."""
        return self._eps

    @property
    def max_damping(self) -> float:
        """:math:`\\lambda_{\\max}`."""
        return self._lam_max

    def get_output_port_min_singular_value(self):
        """Output port ``min_singular_value``: :math:`\\sigma_{\\min}(J)` (1)."""
        return self._output_ports["min_singular_value"]

    def get_output_port_singularity_damping(self):
        """Output port ``singularity_damping``: λ² of the damped inverse, 0 if exact (1)."""
        return self._output_ports["singularity_damping"]

    def _calc_law(self, context, workspace):
        n, buf = self._n, workspace.buffer
        plant, pc = self._plant, workspace.plant_context
        e = buf[n:n + 6]
        J = self._kinematics(pc, self._desired_pose_port.Eval(context), e)
        bias = plant.CalcBiasSpatialAcceleration(pc, JacobianWrtVariable.kV, self._frame, self._p_FT,
                                                 self._world, self._world).get_coeffs()[_VW]
        y = (self._desired_acceleration_port.Eval(context)
             + self._kd @ (self._desired_velocity_port.Eval(context) - J @ workspace.x[n:])
             + self._kp @ e - bias)
        U, s, Vt = np.linalg.svd(J)
        smin = s[-1]
        gains, lam2 = _damped_gains(s, self._eps, self._lam_max)
        if lam2 > 0.0 and not self._warned:
            self._warned = True
            warnings.warn(
                f"{self.get_name() or type(self).__name__}: σ_min(J) = {smin:.3g} < "
                f"singular_value_threshold = {self._eps:g} at t = {context.get_time():.6g} s; "
                f"using the damped least-squares inverse (λ² = {lam2:.3g}). Further damped "
                "steps are reported on the singularity_damping output port only.",
                SingularityDampingWarning, stacklevel=2)
        qdd = Vt.T @ (gains * (U.T @ y))
        plant.CalcForceElementsContribution(pc, workspace.forces)
        buf[:n] = plant.CalcInverseDynamics(pc, qdd, workspace.forces)
        buf[n + 6] = smin
        buf[n + 7] = lam2
        return buf
