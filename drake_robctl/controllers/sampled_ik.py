r"""The sampled blocks of the report's own workspace scheme (document 001, ch. 5.1).

"Often it is convenient to express the trajectories in the workspace [...] we have to work
with the inverse kinematics of our model to translate the motion specification in the joint
space.  Usually the computation frequency of the trajectory is lower than the one of the
control system, we have to interpolate it.  Note that this interpolation implies a delay
[...] for this reason we will use linear interpolating function."

The scheme, as three blocks drawn left to right (assembled by
:func:`drake_robctl.schemes.joint_via_ik.joint_via_ik_controller_blocks`):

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

From the point of view of the workspace variables the scheme is open loop: any kinematic
model error becomes a pose error (the report's remark).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_robctl.kinematics import puma560 as kin
from drake_robctl.validation import as_transform_matrix, as_vector, check_positive

__all__ = [
    "InverseKinematicsError",
    "SampledInverseKinematics",
    "LinearJointInterpolator",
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
        self._tool = as_transform_matrix("tool", tool, allow_none=True)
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
