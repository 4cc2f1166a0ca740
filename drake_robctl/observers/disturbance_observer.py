"""Continuous-time disturbance observer of Gorez & Galardini (1991), Figs. 2-3.

The observer is a *model* of the servomechanism reduced to a plain integrator (the inertia is
compensated by the gain :math:`\\hat M` of the final control element), driven by the same
basic control variable :math:`a` (an acceleration) as the actual system.  Its output, the model
velocity :math:`v`, is compared with the measured velocity; the residual, amplified by the
observer bandwidth :math:`\\omega_r` and by :math:`\\hat M`, is the estimate of the equivalent
input disturbance torque that is added at the actual system's input.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_robctl.validation import as_vector

__all__ = ["DisturbanceObserver", "DisturbanceObserver_"]


_DOC = """Integrator-model disturbance observer (one per joint, all joints independent).

    .. pydrake_system::

        name: DisturbanceObserver
        input_ports:
        - commanded_acceleration
        - estimated_state
        output_ports:
        - disturbance_estimate
        - observer_velocity
        - residual

    With ``estimated_state`` :math:`= [q, \\dot q]` and ``commanded_acceleration`` :math:`= a`
    (the P-D controller's basic control variable), per joint:

    .. math::

        \\dot v = a, \\qquad r = v - \\dot q, \\qquad
        \\hat\\tau_{dist} = \\hat M\\,\\omega_r\\,r ,

    and the scheme applies :math:`\\tau = \\hat M a + \\hat\\tau_{dist}` to the plant.  For a
    servo :math:`M\\ddot q = \\tau - \\tau_L` with :math:`M = \\hat M` this gives
    :math:`\\dot r = -\\omega_r r + \\tau_L/\\hat M`: the residual obeys a first-order loop of
    bandwidth :math:`\\omega_r`, and :math:`\\hat\\tau_{dist} \\to \\tau_L` for a constant load.

    Parameters
    ----------
    inertia_estimate : float or array_like
        Diagonal inertia estimate :math:`\\hat M` [kg·m²], scalar (same for all joints) or one
        value per joint, each > 0.
    omega_r : float or array_like
        Observer bandwidth :math:`\\omega_r` [1/s] (the paper's gain :math:`K_r`), each > 0.
    num_joints : int, optional
        Number of independent joints ``n`` (default 1, the SISO servomechanism).

    Raises
    ------
    ValueError
        If ``num_joints`` < 1, or ``inertia_estimate`` / ``omega_r`` has the wrong size, a
        non-positive or non-finite entry.

    Notes
    -----
    The continuous state is the model velocity :math:`v` (default 0: the machine starts at
    rest; use :meth:`set_observer_velocity` to start it elsewhere).  ``disturbance_estimate``
    and ``residual`` have direct feedthrough from ``estimated_state``; nothing depends on
    ``commanded_acceleration`` except the state derivative.
"""


def _declare(self, inertia_estimate, omega_r, num_joints):
    """Validate the parameters and declare ports and state (shared by all scalar types)."""
    if int(num_joints) != num_joints or num_joints < 1:
        raise ValueError(f"num_joints must be an integer >= 1, got {num_joints!r}")
    n = int(num_joints)
    self._n = n
    self._inertia_estimate = as_vector("inertia_estimate", inertia_estimate, n)
    self._omega_r = as_vector("omega_r", omega_r, n)
    if np.any(self._inertia_estimate <= 0.0):
        raise ValueError(f"inertia_estimate must be > 0, got {self._inertia_estimate}")
    if np.any(self._omega_r <= 0.0):
        raise ValueError(f"omega_r must be > 0, got {self._omega_r}")
    self._gain = self._inertia_estimate * self._omega_r  # M̂·Kr, torque per (rad/s)

    self._commanded_acceleration = self.DeclareVectorInputPort("commanded_acceleration", n)
    self._estimated_state = self.DeclareVectorInputPort("estimated_state", 2 * n)
    state_index = self.DeclareContinuousState(n)
    self._disturbance_estimate = self.DeclareVectorOutputPort(
        "disturbance_estimate", n, self._calc_disturbance_estimate,
        prerequisites_of_calc={self.xc_ticket(),
                               self._estimated_state.ticket()})
    self._observer_velocity = self.DeclareStateOutputPort("observer_velocity", state_index)
    self._residual = self.DeclareVectorOutputPort(
        "residual", n, self._calc_residual,
        prerequisites_of_calc={self.xc_ticket(), self._estimated_state.ticket()})


@TemplateSystem.define("DisturbanceObserver_")
def DisturbanceObserver_(T):
    """Scalar-type template of :class:`DisturbanceObserver` (double, AutoDiffXd, Expression)."""

    class Impl(LeafSystem_[T]):
        __doc__ = _DOC

        def _construct(self, inertia_estimate, omega_r, num_joints: int = 1, converter=None):
            LeafSystem_[T].__init__(self, converter)
            _declare(self, inertia_estimate, omega_r, num_joints)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._inertia_estimate, other._omega_r, other._n,
                            converter=converter)

        num_joints = property(lambda self: self._n, doc="Number of joints ``n``.")
        inertia_estimate = property(lambda self: self._inertia_estimate.copy(),
                                    doc="Diagonal of :math:`\\hat M` (copy).")
        omega_r = property(lambda self: self._omega_r.copy(),
                           doc="Observer bandwidths :math:`\\omega_r` (copy).")

        def get_input_port_commanded_acceleration(self):
            """Input: basic control variable :math:`a` (n) [rad/s²]."""
            return self._commanded_acceleration

        def get_input_port_estimated_state(self):
            """Input: measured state :math:`[q, \\dot q]` (2n)."""
            return self._estimated_state

        def get_output_port_disturbance_estimate(self):
            """Output: :math:`\\hat M\\omega_r r` (n) [N·m], to be added to :math:`\\hat M a`."""
            return self._disturbance_estimate

        def get_output_port_observer_velocity(self):
            """Output: model velocity :math:`v` (n) [rad/s] (the continuous state)."""
            return self._observer_velocity

        def get_output_port_residual(self):
            """Output: residual :math:`r = v - \\dot q` (n) [rad/s]."""
            return self._residual

        def set_observer_velocity(self, context, velocity) -> None:
            """Set the model velocity :math:`v` in this system's ``context`` (e.g. to q̇(0))."""
            context.SetContinuousState(as_vector("velocity", velocity, self._n))

        def DoCalcTimeDerivatives(self, context, derivatives):
            derivatives.get_mutable_vector().SetFromVector(
                self._commanded_acceleration.Eval(context))

        def _residual_value(self, context):
            v = context.get_continuous_state_vector().CopyToVector()
            return v - self._estimated_state.Eval(context)[self._n:]

        def _calc_residual(self, context, output):
            output.SetFromVector(self._residual_value(context))

        def _calc_disturbance_estimate(self, context, output):
            output.SetFromVector(self._gain * self._residual_value(context))

    return Impl


#: The double-valued disturbance observer (``DisturbanceObserver_[float]``).
DisturbanceObserver = DisturbanceObserver_[None]
