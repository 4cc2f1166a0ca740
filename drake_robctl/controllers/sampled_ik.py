r"""The report's own workspace scheme (document 001, ch. 5.1): IK at a low rate, then joint control.

"Often it is convenient to express the trajectories in the workspace [...] we have to work
with the inverse kinematics of our model to translate the motion specification in the joint
space.  Usually the computation frequency of the trajectory is lower than the one of the
control system, we have to interpolate it.  Note that this interpolation implies a delay
[...] for this reason we will use linear interpolating function."

The scheme, as three blocks drawn left to right:

.. math::

    X_d(t) \xrightarrow{\ \text{IK every } T_{ik}\ } q_k = \operatorname{IK}(X_d(kT_{ik}))
    \xrightarrow{\ \text{linear interpolation}\ } q_r(t), \dot q_r(t)
    \xrightarrow{\ \text{joint controller}\ } u

* :class:`SampledInverseKinematics`: a discrete system that, every :math:`T_{ik}`, solves the
  Puma 560's analytic inverse kinematics of the desired tool pose on one configuration
  branch (arm and elbow letters fixed; the wrist solution nearest the previous sample,
  2π-unwrapped), and keeps the last two solutions.
* :class:`LinearJointInterpolator`: between samples,

  .. math::

      q_r(t) = q_{k-1} + \frac{t - t_k}{T_{ik}}\,(q_k - q_{k-1}), \qquad
      \dot q_r = \frac{q_k - q_{k-1}}{T_{ik}}, \qquad \ddot q_r = 0,
      \qquad t \in [t_k, t_k + T_{ik}),

  which is causal only because it interpolates *towards the latest sample*: :math:`q_r`
  reaches :math:`q_k = \operatorname{IK}(X_d(t_k))` at :math:`t_k + T_{ik}`, i.e. the joint
  reference is the IK of the trajectory **delayed by one IK period** :math:`T_{ik}` (exactly,
  for a trajectory linear in joint space; the error of the linear interpolant adds
  :math:`O(T_{ik}^2\ddot q)`).  A higher-order interpolant would need more past samples and
  delay more, which is the report's reason for the linear one.
* the joint controller, one of this package's joint-space controllers
  (:class:`~drake_robctl.controllers.PDGravityController` or
  :class:`~drake_robctl.controllers.InverseDynamicsController`), fed with
  :math:`[q_r; \dot q_r]` and :math:`\ddot q_r = 0`.

:class:`JointViaIKController` is the small Diagram of the three.  From the point of view of
the workspace variables the scheme is open loop: any kinematic model error becomes a pose
error (the report's remark).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, Diagram, DiagramBuilder, LeafSystem

from drake_robctl.controllers._model import ModelBasedController
from drake_robctl.kinematics import puma560 as kin
from drake_robctl.validation import as_vector, check_finite, check_positive

__all__ = [
    "InverseKinematicsError",
    "SampledInverseKinematics",
    "LinearJointInterpolator",
    "JointViaIKController",
]

_N = 6


class InverseKinematicsError(RuntimeError):
    """The sampled IK found no solution on its branch (or the branch jumped).

    Attributes
    ----------
    time : float
        Sample time (s).
    position : (3,) ndarray
        Desired tool position (m) at that time.
    reason : str
        ``"unreachable"`` (no solution on the branch) or ``"discontinuity"``.
    """

    def __init__(self, message: str, *, time: float, position, reason: str):
        super().__init__(message)
        self.time = float(time)
        self.position = np.asarray(position, dtype=float).copy()
        self.reason = reason


def _as_transform_matrix(name: str, T) -> np.ndarray:
    if T is None:
        return np.eye(4)
    if isinstance(T, RigidTransform):
        return T.GetAsMatrix4()
    arr = np.asarray(T, dtype=float)
    if arr.shape != (4, 4):
        raise ValueError(f"{name} must be a RigidTransform or a 4x4 homogeneous transform, got shape {arr.shape}")
    check_finite(name, arr)
    R = arr[:3, :3]
    if (np.abs(arr[3] - [0.0, 0.0, 0.0, 1.0]).max() > 1e-12 or np.abs(R.T @ R - np.eye(3)).max() > 1e-9
            or np.linalg.det(R) <= 0.0):
        raise ValueError(f"{name} must be a homogeneous transform with a proper rotation")
    return arr.copy()


class SampledInverseKinematics(LeafSystem):
    r"""Analytic Puma 560 inverse kinematics of a desired tool pose, sampled every ``period``.

    .. pydrake_system::

        name: SampledInverseKinematics
        input_ports:
        - desired_pose
        output_ports:
        - ik_samples

    At :math:`t_k = k\,T_{ik}` the discrete state :math:`[t_k;\ q_{k-1};\ q_k]` (13) is
    updated with

    .. math::

        q_k = \arg\min_{q \in S_k} \lVert q - q_{k-1} \rVert, \qquad
        S_k = \{\operatorname{ikine\_analytic}(X_d(t_k)\,T_{tool}^{-1}) \text{ on the branch}\},

    the branch being the arm/elbow letters of ``q_initial``
    (:func:`~drake_robctl.kinematics.puma560.classify_configuration`); both wrist solutions
    are candidates, each moved by multiples of 2π to the representation nearest
    :math:`q_{k-1}` inside the joint limits
    (:func:`~drake_robctl.kinematics.puma560.closest_solution`), and q4 of the previous
    sample is the hint at a wrist singularity.  The state starts at
    :math:`[0;\ q_{initial};\ q_{initial}]`.

    Parameters
    ----------
    period : float
        :math:`T_{ik} > 0` (s), e.g. 0.02 for 50 Hz.
    q_initial : (6,) array_like
        Initial joint configuration (rad); fixes the arm/elbow branch.
    tool : RigidTransform or (4, 4) array_like, optional
        Tool pose in the flange frame; ``desired_pose`` is the tool's pose (default identity:
        the flange).
    max_joint_step : float
        Largest joint change between two samples (rad, > 0); a larger one raises (the
        branch was lost, e.g. through a singularity, or the period is too long).

    Raises
    ------
    ValueError
        Bad ``period``, ``q_initial``, ``tool`` or ``max_joint_step``.
    InverseKinematicsError
        During simulation, from the update, when the pose has no solution on the branch or
        the solution jumps by more than ``max_joint_step`` (Drake's simulator reports it as a
        ``RuntimeError``).
    """

    def __init__(self, period: float, q_initial, *, tool=None, max_joint_step: float = np.pi / 4):
        LeafSystem.__init__(self)
        self._period = check_positive("period", period)
        self._q_initial = as_vector("q_initial", q_initial, _N).copy()
        self._branch = kin.classify_configuration(self._q_initial)[:2]
        self._tool = _as_transform_matrix("tool", tool)
        self._tool_inv = np.linalg.inv(self._tool)
        self._max_step = check_positive("max_joint_step", max_joint_step)
        self._pose_port = self.DeclareAbstractInputPort("desired_pose", AbstractValue.Make(RigidTransform()))
        self._state_index = self.DeclareDiscreteState(
            np.concatenate(([0.0], self._q_initial, self._q_initial)))
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        self._samples_port = self.DeclareStateOutputPort("ik_samples", self._state_index)

    @property
    def period(self) -> float:
        """IK sample period :math:`T_{ik}` (s)."""
        return self._period

    @property
    def branch(self) -> str:
        """Arm and elbow letters kept (e.g. ``"ru"``)."""
        return self._branch

    @property
    def tool(self) -> np.ndarray:
        """Tool transform (4, 4) in the flange frame."""
        return self._tool.copy()

    def get_input_port_desired_pose(self):
        """Input ``desired_pose``: abstract :class:`RigidTransform` of the tool in the base frame."""
        return self._pose_port

    def get_output_port_ik_samples(self):
        """Output ``ik_samples``: :math:`[t_k;\\ q_{k-1};\\ q_k]` (13)."""
        return self._samples_port

    def set_initial_configuration(self, context, q) -> None:
        """Set the state of ``context`` (this system's) to :math:`[0;\\ q;\\ q]`.

        Raises
        ------
        ValueError
            If ``q`` is not 6 finite values or is on another arm/elbow branch.
        """
        q = as_vector("q", q, _N)
        if kin.classify_configuration(q)[:2] != self._branch:
            raise ValueError(f"q must be on the {self._branch!r} branch of q_initial, "
                             f"got {kin.classify_configuration(q)!r}")
        context.SetDiscreteState(self._state_index, np.concatenate(([0.0], q, q)))

    def solve(self, X_desired, q_previous, time: float = float("nan")) -> np.ndarray:
        """The branch solution for a tool pose nearest ``q_previous`` (what the update does).

        Raises
        ------
        InverseKinematicsError
            No solution on the branch, or a jump larger than ``max_joint_step``.
        """
        T = X_desired.GetAsMatrix4() if isinstance(X_desired, RigidTransform) else np.asarray(X_desired)
        T_flange = T @ self._tool_inv
        sols = kin.ikine_analytic(T_flange, config=self._branch, q4_hint=float(q_previous[3]))
        if sols.shape[0] == 0:
            p = T[:3, 3]
            raise InverseKinematicsError(
                f"sampled IK at t = {time:.6g} s: the desired tool position "
                f"[{p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f}] m has no inverse-kinematics solution on the "
                f"{self._branch!r} branch", time=time, position=p, reason="unreachable")
        q = kin.closest_solution(sols, q_previous)
        step = float(np.abs(q - q_previous).max())
        if step > self._max_step:
            p = T[:3, 3]
            raise InverseKinematicsError(
                f"sampled IK at t = {time:.6g} s, tool position [{p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f}] m: "
                f"the {self._branch!r} solution jumps by {step:.3g} rad > max_joint_step = "
                f"{self._max_step:.3g} (singularity crossed, or period too long)",
                time=time, position=p, reason="discontinuity")
        return q

    def _update(self, context, discrete_state):
        x = context.get_discrete_state(self._state_index).get_value()
        q_prev = x[1 + _N:]
        t = context.get_time()
        q = self.solve(self._pose_port.Eval(context), q_prev, t)
        out = discrete_state.get_mutable_vector(self._state_index).get_mutable_value()
        out[0] = t
        out[1:1 + _N] = q_prev
        out[1 + _N:] = q


class LinearJointInterpolator(LeafSystem):
    r"""Linear interpolation between the last two IK samples: joint reference with one period of delay.

    .. pydrake_system::

        name: LinearJointInterpolator
        input_ports:
        - ik_samples
        output_ports:
        - desired_state
        - desired_acceleration

    With ``ik_samples`` :math:`= [t_k;\ q_{k-1};\ q_k]` and :math:`s = (t - t_k)/T_{ik}`
    clipped to [0, 1]:

    .. math::

        q_r = q_{k-1} + s\,(q_k - q_{k-1}), \qquad
        \dot q_r = (q_k - q_{k-1})/T_{ik}, \qquad \ddot q_r = 0 .

    Parameters
    ----------
    period : float
        :math:`T_{ik} > 0` (s), the period of the IK samples.
    num_joints : int
        n (default 6).
    """

    def __init__(self, period: float, num_joints: int = _N):
        LeafSystem.__init__(self)
        self._period = check_positive("period", period)
        if int(num_joints) != num_joints or num_joints < 1:
            raise ValueError(f"num_joints must be an integer >= 1, got {num_joints!r}")
        n = self._n = int(num_joints)
        self._samples_port = self.DeclareVectorInputPort("ik_samples", 1 + 2 * n)
        deps = {self.time_ticket(), self._samples_port.ticket()}
        self._state_port = self.DeclareVectorOutputPort("desired_state", 2 * n, self._calc_state, deps)
        self._acceleration_port = self.DeclareVectorOutputPort(
            "desired_acceleration", n, lambda context, output: output.SetZero(), {self.nothing_ticket()})

    @property
    def period(self) -> float:
        """IK sample period :math:`T_{ik}` (s)."""
        return self._period

    def get_input_port_ik_samples(self):
        """Input ``ik_samples`` :math:`[t_k;\\ q_{k-1};\\ q_k]` (1 + 2n)."""
        return self._samples_port

    def get_output_port_desired_state(self):
        """Output ``desired_state`` :math:`[q_r; \\dot q_r]` (2n)."""
        return self._state_port

    def get_output_port_desired_acceleration(self):
        """Output ``desired_acceleration`` :math:`\\ddot q_r = 0` (n)."""
        return self._acceleration_port

    def _calc_state(self, context, output: BasicVector):
        x = self._samples_port.Eval(context)
        n = self._n
        q_prev, q = x[1:1 + n], x[1 + n:]
        delta = q - q_prev
        s = min(max((context.get_time() - x[0]) / self._period, 0.0), 1.0)
        out = output.get_mutable_value()
        out[:n] = q_prev + s * delta
        out[n:] = delta / self._period


class JointViaIKController(Diagram):
    r"""Workspace trajectory → IK at a low rate → linear interpolation → joint-space control.

    .. pydrake_system::

        name: JointViaIKController
        input_ports:
        - estimated_state
        - desired_pose
        output_ports:
        - actuation
        - joint_reference
        - ik_samples

    A Diagram of :class:`SampledInverseKinematics` (period :math:`T_{ik}`),
    :class:`LinearJointInterpolator` and ``joint_controller`` (see the module docstring):
    the joint controller's ``desired_state`` is the interpolated :math:`[q_r; \dot q_r]`
    (exported as ``joint_reference``) and, if it has one, its ``desired_acceleration`` is
    :math:`\ddot q_r = 0`.  The joint reference lags the IK of the trajectory by one IK
    period :math:`T_{ik}`.

    Parameters
    ----------
    joint_controller : ModelBasedController
        A joint-space controller of this package for the 6-joint Puma
        (:class:`~drake_robctl.controllers.PDGravityController`,
        :class:`~drake_robctl.controllers.InverseDynamicsController`, ...); the diagram
        takes ownership of it.
    ik_period : float
        :math:`T_{ik} > 0` (s); the report suggests a lower rate than the control loop
        (e.g. 0.01-0.02 s for 100-50 Hz).
    q_initial : (6,) array_like
        Initial configuration (rad): initial IK state and branch.
    tool : RigidTransform or (4, 4) array_like, optional
        Tool pose in the flange frame (``desired_pose`` is the tool's pose).
    max_joint_step : float
        See :class:`SampledInverseKinematics`.

    Raises
    ------
    ValueError
        If ``joint_controller`` is not a 6-joint :class:`ModelBasedController`, or on bad
        ``ik_period``, ``q_initial``, ``tool``, ``max_joint_step``.
    """

    def __init__(self, joint_controller, *, ik_period: float, q_initial, tool=None,
                 max_joint_step: float = np.pi / 4):
        Diagram.__init__(self)
        if not isinstance(joint_controller, ModelBasedController):
            raise ValueError("joint_controller must be a joint-space ModelBasedController "
                             f"(PDGravityController, InverseDynamicsController, ...), got "
                             f"{type(joint_controller).__name__}")
        if joint_controller.num_dofs != _N:
            raise ValueError(f"joint_controller must control 6 joints, got {joint_controller.num_dofs}")
        builder = DiagramBuilder()
        ik = builder.AddNamedSystem("sampled_ik", SampledInverseKinematics(
            ik_period, q_initial, tool=tool, max_joint_step=max_joint_step))
        interpolator = builder.AddNamedSystem("linear_interpolation",
                                              LinearJointInterpolator(ik_period, _N))
        if not joint_controller.get_name():
            joint_controller.set_name("joint_controller")
        controller = builder.AddSystem(joint_controller)
        builder.Connect(ik.get_output_port_ik_samples(), interpolator.get_input_port_ik_samples())
        builder.Connect(interpolator.get_output_port_desired_state(),
                        controller.get_input_port_desired_state())
        try:
            accel_port = controller.get_input_port_desired_acceleration()
        except RuntimeError:
            accel_port = None
        if accel_port is not None:
            builder.Connect(interpolator.get_output_port_desired_acceleration(), accel_port)
        builder.ExportInput(controller.get_input_port_estimated_state(), "estimated_state")
        builder.ExportInput(ik.get_input_port_desired_pose(), "desired_pose")
        builder.ExportOutput(controller.get_output_port_actuation(), "actuation")
        builder.ExportOutput(interpolator.get_output_port_desired_state(), "joint_reference")
        builder.ExportOutput(ik.get_output_port_ik_samples(), "ik_samples")
        builder.BuildInto(self)
        self._ik, self._interpolator, self._controller = ik, interpolator, controller

    @property
    def inverse_kinematics(self) -> SampledInverseKinematics:
        """The sampled IK subsystem."""
        return self._ik

    @property
    def interpolator(self) -> LinearJointInterpolator:
        """The linear interpolation subsystem."""
        return self._interpolator

    @property
    def joint_controller(self) -> ModelBasedController:
        """The joint-space controller subsystem."""
        return self._controller

    @property
    def ik_period(self) -> float:
        """IK sample period (s)."""
        return self._ik.period

    def get_input_port_estimated_state(self):
        """Input ``estimated_state`` :math:`[q; \\dot q]` (12)."""
        return self.GetInputPort("estimated_state")

    def get_input_port_desired_pose(self):
        """Input ``desired_pose``: abstract :class:`RigidTransform` of the tool."""
        return self.GetInputPort("desired_pose")

    def get_output_port_actuation(self):
        """Output ``actuation`` (6)."""
        return self.GetOutputPort("actuation")

    def get_output_port_joint_reference(self):
        """Output ``joint_reference``: the interpolated :math:`[q_r; \\dot q_r]` (12)."""
        return self.GetOutputPort("joint_reference")

    def get_output_port_ik_samples(self):
        """Output ``ik_samples`` :math:`[t_k;\\ q_{k-1};\\ q_k]` (13)."""
        return self.GetOutputPort("ik_samples")

    def set_initial_configuration(self, context, q) -> None:
        """Set the IK state :math:`[0; q; q]` in the root ``context`` holding this diagram."""
        self._ik.set_initial_configuration(self._ik.GetMyMutableContextFromRoot(context), q)
