"""Discrete-time disturbance observers of Gorez & Galardini (1991), eqs. 16-17 and Fig. 7.

The paper's implementation of the observer of Figs. 2-3 in a digital controller: the model of
each joint is a *numerical integrator* (Fig. 7, "N.I.") driven by the commanded acceleration
:math:`a` of the P-D controller; its velocity is compared with the measured one, and the
residual, amplified by :math:`\\hat M K_r`, is the disturbance-torque estimate added to the
final control element's :math:`\\hat M a`.  The observer is a system of its own with its own
sample period, so it can be sampled slower than the P-D loops (the paper's Fig. 9, dotted:
observers at 2 ms, P-D at 1 ms).
"""

from __future__ import annotations

import warnings

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_robctl.validation import as_vector, check_positive

__all__ = ["DiscreteDisturbanceObserver", "DiscreteDisturbanceObserver_",
           "ObserverStabilityWarning", "OBSERVER_STABILITY_LIMIT"]

#: :math:`K_r T_s` at which the observer pole :math:`1 - K_r T_s` reaches −1.
OBSERVER_STABILITY_LIMIT = 2.0


class ObserverStabilityWarning(UserWarning):
    """An observer gain and period with :math:`K_r T_s \\geq 2` (pole on or outside the unit circle)."""


_DOC = """Bank of discrete integrator-model disturbance observers (one per joint, independent).

    .. pydrake_system::

        name: DiscreteDisturbanceObserver
        input_ports:
        - commanded_acceleration
        - estimated_state
        output_ports:
        - disturbance_estimate
        - observer_velocity
        - residual

    With :math:`T_o` this observer's period, :math:`t_j = jT_o`, ``estimated_state``
    :math:`= [q, \\dot q]` and ``commanded_acceleration`` :math:`= a` (the P-D bank's held
    output), per joint at each sample (eqs. 16-17):

    .. math::

        v_j = v_{j-1} + T_o\\,\\bar a_j, \\qquad r_j = v_j - \\dot q_j, \\qquad
        \\tilde\\tau_j = \\hat M K_r\\, r_j \\quad \\text{(held over } [t_j, t_{j+1})),

    where :math:`\\bar a_j` is the acceleration on the input at :math:`t_j` *before* the P-D
    bank's own update there, i.e. the value it has held over the last P-D interval, and
    :math:`v_{-1} = 0`.  With the P-D bank sampled at the same period this is exactly the
    paper's :math:`v_{k+1} = v_k + T_s a_k`, :math:`r_k = v_k - \\dot q_k` (the integrator
    step that uses :math:`a_k` is taken at :math:`t_{k+1}`, when :math:`a_k` is on the input).
    With P-D at :math:`T_s` and the observer at :math:`T_o = 2T_s` the integrator is driven
    by the acceleration the P-D bank computed :math:`T_s` before the observer's sample.

    The scheme applies :math:`\\tau_{m} = \\hat M a + \\tilde\\tau\\,[+\\,\\hat\\tau_d]`
    (eqs. 17-18).  For a rigid joint with :math:`\\hat M = M` and both sampled at :math:`T_o`,
    :math:`r_{j+1} = (1 - K_r T_o)\\,r_j + \\dots`: the observer pole is
    :math:`1 - K_r T_o`, stable only for :math:`K_r T_o < 2` (the paper's "stability limit of
    the secondary velocity feedback loops").

    Parameters
    ----------
    inertia_estimate : float or array_like
        Diagonal inertia estimate :math:`\\hat M` [kg·m²], scalar or one value per joint,
        each > 0.
    omega_r : float or array_like
        Observer gains :math:`K_r = \\omega_r` [1/s], scalar or one per joint, each > 0.
    period : float
        Sample period :math:`T_o` [s], > 0.
    num_joints : int, optional
        Number of joints ``n`` (default 1).

    Raises
    ------
    ValueError
        If ``num_joints`` < 1, or a parameter has the wrong size or is out of range.

    Warns
    -----
    ObserverStabilityWarning
        If :math:`\\omega_r T_o \\geq 2` on some joint: the observer pole
        :math:`1 - \\omega_r T_o` is on or outside the unit circle.  A warning, not an error:
        the paper itself runs on that limit (ωr = 1000 1/s, :math:`T_o` = 2 ms), and studying
        the unstable side is legitimate; the message gives the numbers.

    Notes
    -----
    A scalar-type template (``DiscreteDisturbanceObserver_[T]``, double and AutoDiffXd).  The
    discrete state is one group :math:`[v; r]` (default 0: the robot starts at rest; see
    :meth:`set_observer_velocity`); no output has direct feedthrough.
    """


@TemplateSystem.define("DiscreteDisturbanceObserver_")
def DiscreteDisturbanceObserver_(T):
    """Scalar-type template of :class:`DiscreteDisturbanceObserver` (double, AutoDiffXd)."""

    class Impl(LeafSystem_[T]):
        __doc__ = _DOC

        def _construct(self, inertia_estimate, omega_r, period: float, num_joints: int = 1,
                       converter=None, _warn: bool = True):
            LeafSystem_[T].__init__(self, converter)
            if int(num_joints) != num_joints or num_joints < 1:
                raise ValueError(f"num_joints must be an integer >= 1, got {num_joints!r}")
            n = self._n = int(num_joints)
            self._inertia_estimate = as_vector("inertia_estimate", inertia_estimate, n)
            self._omega_r = as_vector("omega_r", omega_r, n)
            if np.any(self._inertia_estimate <= 0.0):
                raise ValueError(f"inertia_estimate must be > 0, got {self._inertia_estimate}")
            if np.any(self._omega_r <= 0.0):
                raise ValueError(f"omega_r must be > 0, got {self._omega_r}")
            self._period = check_positive("period", period)
            product = self._omega_r * self._period
            if _warn and np.any(product >= OBSERVER_STABILITY_LIMIT):
                warnings.warn(
                    f"omega_r·period = {product.max():g} (omega_r = {self._omega_r.max():g} 1/s, "
                    f"period = {self._period:g} s) is not below the observer's stability limit "
                    f"{OBSERVER_STABILITY_LIMIT:g}: its pole 1 − omega_r·period = "
                    f"{1.0 - product.max():g} is on or outside the unit circle "
                    f"(stable only for period < {OBSERVER_STABILITY_LIMIT / self._omega_r.max():g} s)",
                    ObserverStabilityWarning, stacklevel=4)
            self._gain = self._inertia_estimate * self._omega_r  # M̂·Kr
            self._commanded_acceleration = self.DeclareVectorInputPort(
                "commanded_acceleration", n)
            self._estimated_state = self.DeclareVectorInputPort("estimated_state", 2 * n)
            self._state_index = self.DeclareDiscreteState(2 * n)
            self._state_group = int(self._state_index)   # converted once, not per sample
            self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)

            def slice_output(name, k, scale):
                def calc(context, output):
                    output.SetFromVector(scale * context.get_discrete_state(
                        self._state_index).CopyToVector()[k * n:(k + 1) * n])
                return self.DeclareVectorOutputPort(name, n, calc,
                                                    prerequisites_of_calc={self.xd_ticket()})

            self._disturbance_estimate = slice_output("disturbance_estimate", 1, self._gain)
            self._observer_velocity = slice_output("observer_velocity", 0, 1.0)
            self._residual = slice_output("residual", 1, 1.0)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._inertia_estimate, other._omega_r, other._period,
                            other._n, converter=converter, _warn=False)

        num_joints = property(lambda self: self._n, doc="Number of joints ``n``.")
        period = property(lambda self: self._period, doc="Sample period :math:`T_o` [s].")
        inertia_estimate = property(lambda self: self._inertia_estimate.copy(),
                                    doc="Diagonal of :math:`\\hat M` (copy).")
        omega_r = property(lambda self: self._omega_r.copy(),
                           doc="Observer gains :math:`K_r` (copy).")

        def with_period(self, period: float):
            """The same observers sampled with another ``period`` [s] (warns as the constructor)."""
            return type(self)(self._inertia_estimate, self._omega_r, period, self._n)

        def get_input_port_commanded_acceleration(self):
            """Input: the P-D bank's held acceleration :math:`a` (n) [rad/s²]."""
            return self._commanded_acceleration

        def get_input_port_estimated_state(self):
            """Input: measured state :math:`[q, \\dot q]` (2n)."""
            return self._estimated_state

        def get_output_port_disturbance_estimate(self):
            """Output: held :math:`\\tilde\\tau_j = \\hat M K_r r_j` (n) [N·m]."""
            return self._disturbance_estimate

        def get_output_port_observer_velocity(self):
            """Output: model velocity :math:`v_j` (n) [rad/s]."""
            return self._observer_velocity

        def get_output_port_residual(self):
            """Output: residual :math:`r_j = v_j - \\dot q_j` (n) [rad/s]."""
            return self._residual

        def set_observer_velocity(self, context, velocity) -> None:
            """Set :math:`v_{-1}` in this system's ``context`` (e.g. the initial q̇)."""
            z = context.get_discrete_state(self._state_index).CopyToVector()
            z[:self._n] = as_vector("velocity", velocity, self._n)
            context.SetDiscreteState(int(self._state_index), z)

        def _update(self, context, discrete_state):
            n = self._n
            if T is float:
                # The same arithmetic in place, on the mutable view of the new state, which
                # Drake pre-initializes to the current one: two pydrake calls and no
                # concatenation fewer per sample (AutoDiffXd has no such view: the general path).
                z = discrete_state.get_mutable_value(self._state_group)
                v = z[:n]
                v += self._period * self._commanded_acceleration.Eval(context)
                np.subtract(v, self._estimated_state.Eval(context)[n:], out=z[n:])
                return
            v = (context.get_discrete_state(self._state_index).CopyToVector()[:n]
                 + self._period * self._commanded_acceleration.Eval(context))
            r = v - self._estimated_state.Eval(context)[n:]
            discrete_state.get_mutable_vector(self._state_index).SetFromVector(
                np.concatenate([v, r]))

    return Impl


#: The double-valued observer bank (``DiscreteDisturbanceObserver_[float]``).
DiscreteDisturbanceObserver = DiscreteDisturbanceObserver_[None]
