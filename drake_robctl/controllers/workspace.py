r"""Workspace (operational-space) controllers of the Puma report, chapter 5.

Both controllers regulate or track the pose of an end-effector frame ``T`` (the flange
frame of the model plant, or a ``tool`` frame rigidly attached to it) given as a
:class:`~pydrake.math.RigidTransform` trajectory, with the position **and orientation**
error

.. math::

    e = \begin{bmatrix} e_P \\ e_O \end{bmatrix}
      = \begin{bmatrix} p_d - p(q) \\ \operatorname{orientation\_error}(R_d, R(q)) \end{bmatrix},

where :func:`orientation_error` is the rotation vector (axis-angle, default) or the
quaternion vector part of :math:`R_d R^\mathsf{T}`, both in the base frame, free of the
wrap-around flaw of Euler-angle differences.  The Jacobian is the geometric one of the
controlled frame, rows :math:`[v; \omega]` in the base frame (as ``jacob0``), and
:math:`\dot J \dot q` its velocity-product term, both from the model plant
(``CalcJacobianSpatialVelocity`` and ``CalcBiasSpatialAcceleration``).

* :class:`WorkspacePDGravityController` (report Fig. 5.1):
  :math:`u = J^\mathsf{T}(K_p e - K_d J\dot q) + \hat g(q)`.
* :class:`WorkspaceInverseDynamicsController`:
  :math:`u = \hat M J^{-1}(\ddot x_d + K_d \dot e + K_p e - \dot J \dot q) + \hat n`, with a
  damped least-squares inverse near singularities that is *reported* on output ports.

The controllers follow the joint-space ones of this package: a separate model
``MultibodyPlant`` as belief (validated by
:func:`~drake_robctl.controllers.validate_model_plant`), its context held per context in a
scratch cache entry (allocated once, the model state written from ``estimated_state`` at
each evaluation, so one evaluation is one Python callback), SPD gains (scalar, 6-vector or
6×6 matrix), and either a continuous law (direct feedthrough) or a sampled one
(``period``: discrete state, periodic update, state output ports, zero-order hold).  Their
desired inputs differ from the joint-space ``desired_state``, so they do not derive from
:class:`~drake_robctl.controllers.ModelBasedController`.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.tree import Frame, JacobianWrtVariable, MultibodyForces
from pydrake.systems.framework import LeafSystem, ValueProducer

from drake_robctl.controllers._model import validate_model_plant
from drake_robctl.validation import as_gain_matrix, check_finite, check_positive

__all__ = [
    "ORIENTATION_REPRESENTATIONS",
    "orientation_error",
    "damped_least_squares_inverse",
    "SingularityDampingWarning",
    "WorkspacePDGravityController",
    "WorkspaceInverseDynamicsController",
]

#: Valid ``representation`` names of :func:`orientation_error`.
ORIENTATION_REPRESENTATIONS: tuple[str, ...] = ("axis_angle", "quaternion")

# Rows of Drake's spatial quantities are [ω; v]; ours are [v; ω].
_VW = np.array([3, 4, 5, 0, 1, 2])


class SingularityDampingWarning(RuntimeWarning):
    """A workspace inverse-dynamics controller switched to its damped least-squares inverse."""


# ============================================================================ orientation error
def _quaternion_wxyz(m) -> tuple[float, float, float, float]:
    """Unit quaternion (w ≥ 0) of a rotation matrix given as 9 row-major floats (Shepperd)."""
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = m
    tr = m00 + m11 + m22
    if tr >= max(m00, m11, m22):
        r = math.sqrt(max(1.0 + tr, 0.0))
        s = 0.5 / r
        w, x, y, z = 0.5 * r, (m21 - m12) * s, (m02 - m20) * s, (m10 - m01) * s
    elif m00 >= m11 and m00 >= m22:
        r = math.sqrt(max(1.0 + m00 - m11 - m22, 0.0))
        s = 0.5 / r
        w, x, y, z = (m21 - m12) * s, 0.5 * r, (m01 + m10) * s, (m02 + m20) * s
    elif m11 >= m22:
        r = math.sqrt(max(1.0 - m00 + m11 - m22, 0.0))
        s = 0.5 / r
        w, x, y, z = (m02 - m20) * s, (m01 + m10) * s, 0.5 * r, (m12 + m21) * s
    else:
        r = math.sqrt(max(1.0 - m00 - m11 + m22, 0.0))
        s = 0.5 / r
        w, x, y, z = (m10 - m01) * s, (m02 + m20) * s, (m12 + m21) * s, 0.5 * r
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    return w / norm, x / norm, y / norm, z / norm


def _orientation_error(R_desired: np.ndarray, R: np.ndarray, quaternion: bool, out: np.ndarray) -> None:
    """Write the orientation error of ``R_desired R^T`` into ``out`` (3,); no input checks."""
    w, x, y, z = _quaternion_wxyz((R_desired @ R.T).ravel().tolist())
    if quaternion:
        scale = 2.0
    else:
        s = math.sqrt(x * x + y * y + z * z)
        # θ = 2 atan2(|v|, w) ∈ [0, π]; e = θ v / |v|, and θ/|v| → 2 as θ → 0.
        scale = 2.0 * math.atan2(s, w) / s if s > 1e-12 else 2.0 / w
    out[0], out[1], out[2] = scale * x, scale * y, scale * z


def _as_rotation_matrix(name: str, R) -> np.ndarray:
    if isinstance(R, RotationMatrix):
        return R.matrix()
    arr = np.asarray(R, dtype=float)
    if arr.shape != (3, 3):
        raise ValueError(f"{name} must be a 3x3 rotation matrix or a RotationMatrix, got shape {arr.shape}")
    check_finite(name, arr)
    if np.abs(arr.T @ arr - np.eye(3)).max() > 1e-9 or np.linalg.det(arr) <= 0.0:
        raise ValueError(f"{name} must be a proper rotation matrix (R^T R = I, det R = +1)")
    return arr


def orientation_error(R_desired, R, representation: str = "axis_angle") -> np.ndarray:
    r"""Orientation error of ``R`` with respect to ``R_desired``, in the base frame.

    With :math:`R_e = R_d R^\mathsf{T} = \operatorname{Rot}(\hat k, \theta)`,
    :math:`\theta \in [0, \pi]`, and its unit quaternion :math:`(w, \mathbf{v})`,
    :math:`w = \cos(\theta/2) \ge 0`, :math:`\mathbf{v} = \sin(\theta/2)\hat k`:

    .. math::

        e_O^{\text{axis-angle}} = \theta\,\hat k, \qquad
        e_O^{\text{quaternion}} = 2\,\operatorname{sign}(w)\,\mathbf{v} = 2\sin(\theta/2)\,\hat k .

    :math:`e_O` is the rotation, expressed in the base frame, that takes ``R`` to
    ``R_desired``: :math:`R_d = \exp([e_O]_\times) R` for the axis-angle form.  It is zero
    if and only if the orientations agree, and it depends only on the relative rotation, not
    on how the two orientations are parameterised, so it has no wrap-around flaw: two
    orientations a small angle apart have a small error even where Euler angles jump by 2π.
    At :math:`\theta = \pi` the axis sign is arbitrary (both are the same rotation) but the
    size is continuous (π, or 2 for the quaternion form).

    Small-angle behaviour: for :math:`R_d = \exp([\delta\phi]_\times) R`,
    :math:`e_O = \delta\phi` exactly (axis-angle, :math:`|\delta\phi| \le \pi`) and
    :math:`e_O = \delta\phi\,(1 - |\delta\phi|^2/24 + \dots)` (quaternion); both have the
    sign of the rotation still to be made, and, for a constant :math:`R_d`,
    :math:`\tfrac{d}{dt}\tfrac12\theta^2 = -e_O^{\text{axis-angle}\,\mathsf{T}}\omega` and
    :math:`\tfrac{d}{dt}\,4(1 - w) = -e_O^{\text{quaternion}\,\mathsf{T}}\omega` exactly (the
    Lyapunov terms behind :class:`WorkspacePDGravityController`).

    Parameters
    ----------
    R_desired, R : (3, 3) array_like or RotationMatrix
        Desired and actual orientation (proper rotation matrices).
    representation : {"axis_angle", "quaternion"}
        Which error vector.

    Returns
    -------
    ndarray, shape (3,)

    Raises
    ------
    ValueError
        If a rotation is not a proper 3×3 rotation matrix or ``representation`` is unknown.
    """
    if representation not in ORIENTATION_REPRESENTATIONS:
        raise ValueError(f"representation must be one of {ORIENTATION_REPRESENTATIONS}, "
                         f"got {representation!r}")
    out = np.empty(3)
    _orientation_error(_as_rotation_matrix("R_desired", R_desired), _as_rotation_matrix("R", R),
                       representation == "quaternion", out)
    return out


# ============================================================================ damped inverse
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
    U, s, Vt = np.linalg.svd(J)
    smin = float(s[-1])
    lam2 = 0.0 if smin >= eps else (1.0 - (smin / eps) ** 2) * lam_max ** 2
    gains = s / (s * s + lam2) if lam2 > 0.0 else 1.0 / s
    return (Vt.T * gains) @ U.T, smin, lam2


# ============================================================================ shared machinery
def _as_tool(tool) -> RigidTransform:
    if tool is None:
        return RigidTransform()
    if isinstance(tool, RigidTransform):
        return RigidTransform(tool)
    arr = np.asarray(tool, dtype=float)
    if arr.shape != (4, 4):
        raise ValueError(f"tool must be a RigidTransform or a 4x4 homogeneous transform, got shape {arr.shape}")
    check_finite("tool", arr)
    if np.abs(arr[3] - [0.0, 0.0, 0.0, 1.0]).max() > 1e-12:
        raise ValueError(f"tool must have last row [0, 0, 0, 1], got {arr[3]}")
    return RigidTransform(RotationMatrix(_as_rotation_matrix("tool[:3, :3]", arr[:3, :3])), arr[:3, 3])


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


class _Scratch:
    """Per-context storage of a workspace controller (the value of its scratch cache entry).

    Attributes
    ----------
    x : numpy.ndarray
        The ``estimated_state`` ``[q; v]`` (2n) the model state was last set to.
    plant_context : pydrake.systems.framework.Context
        The model plant's context.
    forces : pydrake.multibody.tree.MultibodyForces or None
        The model's force elements (inverse dynamics only).
    buffer : numpy.ndarray
        ``[u (n); e (6); σ_min; λ²]`` of the last evaluation.
    """

    __slots__ = ("_plant", "x", "plant_context", "forces", "buffer")

    def __init__(self, plant, plant_context, with_forces: bool, size: int):
        self._plant = plant
        self.x = np.zeros(plant.num_multibody_states())
        self.plant_context = plant_context
        self.forces = MultibodyForces(plant) if with_forces else None
        self.buffer = np.zeros(size)

    def __deepcopy__(self, memo):
        # Context cloning deep-copies abstract values; the model plant is shared, never copied.
        copy = _Scratch(self._plant, self.plant_context.Clone(), self.forces is not None,
                        self.buffer.size)
        copy.x = self.x.copy()
        copy.buffer[:] = self.buffer
        return copy


class _WorkspaceController(LeafSystem):
    """Ports, caches and realisations shared by the two workspace laws.

    Subclasses implement ``_calc_law(context, workspace, X_d, buf)`` writing, into the flat buffer
    ``buf``, the generalized force τ (n), the pose error e (6) and, for the inverse-dynamics
    law, σ_min(J) and the damping λ² used.
    """

    def __init__(self, model_plant, kp, kd, *, frame, tool, period, orientation,
                 use_desired_velocity: bool, use_desired_acceleration: bool,
                 with_force_elements: bool, with_singularity_outputs: bool):
        LeafSystem.__init__(self)
        n = validate_model_plant(model_plant)
        self._plant = model_plant
        self._n = n
        self._frame = _end_effector_frame(model_plant, frame)
        self._tool = _as_tool(tool)
        self._p_FT = self._tool.translation().copy()
        self._R_FT = self._tool.rotation().matrix().copy()
        self._tool_is_identity = bool(np.array_equal(self._tool.GetAsMatrix4(), np.eye(4)))
        self._period = None if period is None else check_positive("period", period)
        if orientation not in ORIENTATION_REPRESENTATIONS:
            raise ValueError(f"orientation must be one of {ORIENTATION_REPRESENTATIONS}, got {orientation!r}")
        self._orientation = orientation
        self._quaternion = orientation == "quaternion"
        self._kp = as_gain_matrix("kp", kp, 6)
        self._kd = as_gain_matrix("kd", kd, 6)
        self._with_forces = bool(with_force_elements)
        self._world = model_plant.world_frame()
        B = model_plant.MakeActuationMatrix()
        self._B_inv = None if np.array_equal(B, np.eye(n)) else np.linalg.inv(B)
        self._num_diag = 2 if with_singularity_outputs else 0
        self._size = n + 6 + self._num_diag

        self._estimated_state_port = self.DeclareVectorInputPort("estimated_state", 2 * n)
        self._desired_pose_port = self.DeclareAbstractInputPort(
            "desired_pose", AbstractValue.Make(RigidTransform()))
        self._desired_velocity_port = (
            self.DeclareVectorInputPort("desired_spatial_velocity", 6) if use_desired_velocity else None)
        self._desired_acceleration_port = (
            self.DeclareVectorInputPort("desired_spatial_acceleration", 6)
            if use_desired_acceleration else None)

        # Per-context scratch storage, as the joint-space controllers: allocated once per
        # context, never recomputed (NoopCalc, no prerequisite); every evaluation of the law
        # writes the model state into it from the estimated_state input, so one evaluation is
        # one Python callback.
        self._workspace_cache = self.DeclareCacheEntry(
            "model_plant_context",
            ValueProducer(allocate=self._allocate_workspace, calc=ValueProducer.NoopCalc),
            {self.nothing_ticket()})

        self._singular_ports = (None, None)
        if self._period is None:
            inputs = {self.all_input_ports_ticket()}
            self._actuation_port = self.DeclareVectorOutputPort(
                "actuation", n, self._output_slice(0, n), inputs)
            self._pose_error_port = self.DeclareVectorOutputPort(
                "pose_error", 6, self._output_slice(n, n + 6), inputs)
            if with_singularity_outputs:
                self._singular_ports = (
                    self.DeclareVectorOutputPort("min_singular_value", 1,
                                                 self._output_slice(n + 6, n + 7), inputs),
                    self.DeclareVectorOutputPort("singularity_damping", 1,
                                                 self._output_slice(n + 7, n + 8), inputs))
        else:
            groups = [self.DeclareDiscreteState(n), self.DeclareDiscreteState(6)]
            if with_singularity_outputs:
                groups += [self.DeclareDiscreteState(1), self.DeclareDiscreteState(1)]
            self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
            # The held outputs are valid from the start: the law is also evaluated when the
            # simulator initializes (t = t0), before any logger publishes.
            self.DeclareInitializationDiscreteUpdateEvent(self._update)
            self._actuation_port = self.DeclareStateOutputPort("actuation", groups[0])
            self._pose_error_port = self.DeclareStateOutputPort("pose_error", groups[1])
            if with_singularity_outputs:
                self._singular_ports = (self.DeclareStateOutputPort("min_singular_value", groups[2]),
                                        self.DeclareStateOutputPort("singularity_damping", groups[3]))

    # ------------------------------------------------------------------ properties, getters
    @property
    def model_plant(self):
        """The model ``MultibodyPlant`` (the controller's belief)."""
        return self._plant

    @property
    def num_dofs(self) -> int:
        """Number of degrees of freedom n."""
        return self._n

    @property
    def period(self):
        """Sample period [s], or ``None`` for a continuous law."""
        return self._period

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

    def get_input_port_estimated_state(self):
        """Input port ``estimated_state``: ``[q; v]`` (2n)."""
        return self._estimated_state_port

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
        if self._desired_velocity_port is None:
            raise RuntimeError(f"{type(self).__name__} has no desired_spatial_velocity input port "
                               "(construct it with velocity_feedforward=True)")
        return self._desired_velocity_port

    def get_input_port_desired_spatial_acceleration(self):
        """Input port ``desired_spatial_acceleration``: :math:`[a_d; \\alpha_d]` (6).

        Raises
        ------
        RuntimeError
            If this controller has no such input.
        """
        if self._desired_acceleration_port is None:
            raise RuntimeError(f"{type(self).__name__} has no desired_spatial_acceleration input port")
        return self._desired_acceleration_port

    def get_output_port_actuation(self):
        """Output port ``actuation``: the plant's actuation input, in actuator order (n)."""
        return self._actuation_port

    def get_output_port_pose_error(self):
        """Output port ``pose_error``: :math:`e = [p_d - p;\\ e_O]` (6) used by the law."""
        return self._pose_error_port

    # ------------------------------------------------------------------ model kinematics
    def _allocate_workspace(self):
        return AbstractValue.Make(_Scratch(
            self._plant, self._plant.CreateDefaultContext(), self._with_forces, self._size))

    def _workspace(self, context) -> _Scratch:
        """This context's workspace, its model state set to the ``estimated_state`` input."""
        workspace = self._workspace_cache.EvalAbstract(context).get_value()
        workspace.x = x = self._estimated_state_port.Eval(context)
        self._plant.SetPositionsAndVelocities(workspace.plant_context, x)
        return workspace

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
        _orientation_error(X_d[:, :3], R, self._quaternion, pose_error[3:])
        J = plant.CalcJacobianSpatialVelocity(plant_context, JacobianWrtVariable.kV, self._frame,
                                              self._p_FT, self._world, self._world)
        return J[_VW]

    # ------------------------------------------------------------------ realisations
    def _evaluate(self, context) -> np.ndarray:
        """Evaluate the law; return the workspace buffer [u (n); e (6); σ_min, λ²]."""
        workspace = self._workspace(context)
        buf = workspace.buffer
        self._calc_law(context, workspace, self._desired_pose_port.Eval(context), buf)
        if self._B_inv is not None:
            buf[:self._n] = self._B_inv @ buf[:self._n]
        return buf

    def _output_slice(self, start: int, stop: int):
        # Each output evaluates the law (one Python callback); the outputs are cached by Drake
        # on all inputs, so only a diagnostic output that is also evaluated repeats the work.
        def calc(context, output):
            output.SetFromVector(self._evaluate(context)[start:stop])
        return calc

    def _update(self, context, discrete_state):
        buf = self._evaluate(context)
        n = self._n
        discrete_state.set_value(0, buf[:n])
        discrete_state.set_value(1, buf[n:n + 6])
        if self._num_diag:
            discrete_state.set_value(2, buf[n + 6:n + 7])
            discrete_state.set_value(3, buf[n + 7:n + 8])

    def _calc_law(self, context, workspace: _Scratch, X_d: RigidTransform,
                  buf: np.ndarray) -> None:
        raise NotImplementedError  # pragma: no cover  (abstract)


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
    frame), :math:`e_O` from :func:`orientation_error` and :math:`\hat g = -\tau_g` the
    model's gravity torque.  The derivative acts on the end-effector velocity :math:`J\dot q`
    (the report's regulation law); with ``velocity_feedforward=True`` it acts on the
    velocity error instead, :math:`K_d(V_d - J\dot q)`, with :math:`V_d` from the
    ``desired_spatial_velocity`` port.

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
        Orientation-error representation, see :func:`orientation_error`.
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

    def _calc_law(self, context, workspace, X_d, buf):
        n = self._n
        e = buf[n:n + 6]
        J = self._kinematics(workspace.plant_context, X_d, e)
        velocity_error = J @ workspace.x[n:]
        if self._velocity_feedforward:
            velocity_error = self._desired_velocity_port.Eval(context) - velocity_error
        else:
            velocity_error = -velocity_error
        wrench = self._kp @ e + self._kd @ velocity_error
        buf[:n] = J.T @ wrench - self._plant.CalcGravityGeneralizedForces(workspace.plant_context)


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
        return self._singular_ports[0]

    def get_output_port_singularity_damping(self):
        """Output port ``singularity_damping``: λ² of the damped inverse, 0 if exact (1)."""
        return self._singular_ports[1]

    def _calc_law(self, context, workspace, X_d, buf):
        n = self._n
        plant, pc = self._plant, workspace.plant_context
        e = buf[n:n + 6]
        J = self._kinematics(pc, X_d, e)
        bias = plant.CalcBiasSpatialAcceleration(pc, JacobianWrtVariable.kV, self._frame, self._p_FT,
                                                 self._world, self._world).get_coeffs()[_VW]
        y = (self._desired_acceleration_port.Eval(context)
             + self._kd @ (self._desired_velocity_port.Eval(context) - J @ workspace.x[n:])
             + self._kp @ e - bias)
        U, s, Vt = np.linalg.svd(J)
        smin = s[-1]
        if smin >= self._eps:
            lam2 = 0.0
            gains = 1.0 / s
        else:
            lam2 = (1.0 - (smin / self._eps) ** 2) * self._lam_max ** 2
            gains = s / (s * s + lam2)
            if not self._warned:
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
