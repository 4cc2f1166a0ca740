"""Drake source systems that play a planned trajectory: joint space and workspace.

Both evaluate the trajectory's exact interpolant at the context time and hold the end point
(zero velocity and acceleration) after the last time, and the start point before the first.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem, ValueProducer
from pydrake.systems.primitives import Demultiplexer, Multiplexer, TrajectorySource

__all__ = ["JointTrajectorySource", "CartesianTrajectorySource"]


class JointTrajectorySource(Diagram):
    r"""Plays a :class:`JointTrajectory` as desired state, acceleration and position.

    .. pydrake_system::

        name: JointTrajectorySource
        output_ports:
        - desired_state
        - desired_acceleration
        - desired_position

    A small Diagram around Drake's :class:`TrajectorySource` of the trajectory's
    interpolant with ``output_derivative_order = 2`` and
    ``zero_derivatives_beyond_limits = True``:

    .. math::

        x_d(t) = \begin{bmatrix} q_d(t) \\ \dot q_d(t) \end{bmatrix},\quad
        \ddot q_d(t), \qquad
        q_d(t) = q_d(t_{N-1}),\ \dot q_d = \ddot q_d = 0 \ \text{for } t > t_{N-1}

    (and the start point is held before :math:`t_0`).

    Parameters
    ----------
    traj : JointTrajectory
        The trajectory; its interpolant (exact for analytic planners) is evaluated.

    Notes
    -----
    Output ports:

    desired_state : 2n vector
        :math:`[q_d; \dot q_d]`.
    desired_acceleration : n vector
        :math:`\ddot q_d`.
    desired_position : n vector
        :math:`q_d`.
    """

    def __init__(self, traj):
        super().__init__()
        # Checked by what the system uses, so that this module need not import the value
        # types (planners.trajectory builds its sources from here: one direction).
        if not (hasattr(traj, "to_piecewise_polynomial") and hasattr(traj, "n")):
            raise ValueError(f"traj must be a JointTrajectory, got {type(traj).__name__}")
        n = traj.n
        self._traj = traj
        builder = DiagramBuilder()
        source = builder.AddNamedSystem(
            "trajectory", TrajectorySource(traj.to_piecewise_polynomial(), 2, True))
        split = builder.AddNamedSystem("split", Demultiplexer([n, n, n]))
        state = builder.AddNamedSystem("state", Multiplexer([n, n]))
        builder.Connect(source.get_output_port(), split.get_input_port())
        builder.Connect(split.get_output_port(0), state.get_input_port(0))
        builder.Connect(split.get_output_port(1), state.get_input_port(1))
        builder.ExportOutput(state.get_output_port(), "desired_state")
        builder.ExportOutput(split.get_output_port(2), "desired_acceleration")
        builder.ExportOutput(split.get_output_port(0), "desired_position")
        builder.BuildInto(self)
        self.set_name("joint_trajectory_source")

    @property
    def trajectory(self):
        """The trajectory this system plays."""
        return self._traj

    def get_output_port_desired_state(self):
        return self.GetOutputPort("desired_state")

    def get_output_port_desired_acceleration(self):
        return self.GetOutputPort("desired_acceleration")

    def get_output_port_desired_position(self):
        return self.GetOutputPort("desired_position")


class CartesianTrajectorySource(LeafSystem):
    r"""Plays a :class:`CartesianTrajectory`: desired pose, spatial velocity and acceleration.

    .. pydrake_system::

        name: CartesianTrajectorySource
        output_ports:
        - desired_pose
        - desired_spatial_velocity
        - desired_spatial_acceleration

    .. math::

        X_d(t) = (R_d(t), p_d(t)),\quad
        V_d(t) = \begin{bmatrix} v_d \\ \omega_d \end{bmatrix},\quad
        A_d(t) = \begin{bmatrix} \dot v_d \\ \dot\omega_d \end{bmatrix},
        \qquad V_d = A_d = 0 \ \text{outside } [t_0, t_{N-1}]

    Parameters
    ----------
    cart : CartesianTrajectory
        The trajectory; its evaluator (exact for the planners of
        :mod:`~drake_robctl.planners.cartesian`) is called once per context time, the
        result is cached and shared by the three ports.

    Notes
    -----
    Output ports:

    desired_pose : AbstractValue[RigidTransform]
        Pose of the end-effector frame in the base frame.
    desired_spatial_velocity : 6 vector
        [v; ω] in the base frame (linear first, as the rows of ``jacob0``; note that
        Drake's ``SpatialVelocity`` is ordered [ω; v]).
    desired_spatial_acceleration : 6 vector
        [a; α], the time derivative of ``desired_spatial_velocity``.
    """

    def __init__(self, cart):
        super().__init__()
        if not (hasattr(cart, "evaluate") and hasattr(cart, "T")):
            raise ValueError(f"cart must be a CartesianTrajectory, got {type(cart).__name__}")
        self._cart = cart
        self._cache = self.DeclareCacheEntry(
            "desired pose, spatial velocity and acceleration",
            ValueProducer(allocate=lambda: AbstractValue.Make(np.zeros(24)), calc=self._calc_cache),
            prerequisites_of_calc={self.time_ticket()},
        )
        ticket = {self._cache.ticket()}
        self.DeclareAbstractOutputPort(
            "desired_pose", lambda: AbstractValue.Make(RigidTransform()), self._calc_pose,
            prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("desired_spatial_velocity", 6, self._calc_velocity,
                                     prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("desired_spatial_acceleration", 6, self._calc_acceleration,
                                     prerequisites_of_calc=ticket)

    @property
    def trajectory(self):
        """The trajectory this system plays."""
        return self._cart

    def get_output_port_desired_pose(self):
        return self.GetOutputPort("desired_pose")

    def get_output_port_desired_spatial_velocity(self):
        return self.GetOutputPort("desired_spatial_velocity")

    def get_output_port_desired_spatial_acceleration(self):
        return self.GetOutputPort("desired_spatial_acceleration")

    # Cache: one flat (24,) array [p (3), R row-major (9), V (6), A (6)], filled in place.
    def _calc_cache(self, context, value):
        p, R, V, A = self._cart.evaluate(context.get_time())
        buf = value.get_mutable_value()
        buf[0:3] = p
        buf[3:12] = R.reshape(-1)
        buf[12:18] = V
        buf[18:24] = A

    def _calc_pose(self, context, output):
        buf = self._cache.Eval(context)
        output.set_value(RigidTransform(RotationMatrix(buf[3:12].reshape(3, 3)), buf[0:3]))

    def _calc_velocity(self, context, output):
        output.SetFromVector(self._cache.Eval(context)[12:18])

    def _calc_acceleration(self, context, output):
        output.SetFromVector(self._cache.Eval(context)[18:24])
