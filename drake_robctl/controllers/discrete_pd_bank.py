"""Decentralized discrete P-D controllers with acceleration feed-forward (document 003, eq. 15).

Gorez & Galardini (1991), Fig. 7: the main controller of each joint is a discrete SISO P-D
controller whose output is the *basic control variable* :math:`a_k`, an acceleration.  The
final control element (gain :math:`\\hat M`) and the disturbance observer
(:class:`~drake_robctl.observers.DiscreteDisturbanceObserver`) are separate blocks of the
scheme (:mod:`drake_robctl.schemes.puma_disturbance_observer`).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_robctl.validation import as_vector, check_positive

__all__ = ["DiscretePDBank", "DiscretePDBank_", "pd_acceleration"]


def pd_acceleration(kp, kd, estimated_state, desired_state, desired_acceleration):
    """The basic control variable of eq. 15, per joint (any scalar type).

    .. math:: a = K_p (q_d - q) + K_v (\\dot q_d - \\dot q) + \\ddot q_d

    ``estimated_state`` and ``desired_state`` are :math:`[q, \\dot q]` (2n).
    """
    n = len(kp)
    return (kp * (desired_state[:n] - estimated_state[:n])
            + kd * (desired_state[n:] - estimated_state[n:]) + desired_acceleration)


_DOC = """Bank of discrete SISO P-D controllers, one per joint, sampled with period :math:`T_s`.

    .. pydrake_system::

        name: DiscretePDBank
        input_ports:
        - estimated_state
        - desired_state
        - desired_acceleration
        output_ports:
        - commanded_acceleration

    At each sample :math:`t_k = kT_s` (eqs. 14-15, all gains diagonal, one entry per joint):

    .. math::

        e_{p,k} = q_{d,k} - q_k, \\qquad e_{v,k} = \\dot q_{d,k} - \\dot q_k, \\qquad
        a_k = K_p\\,e_{p,k} + K_v\\,e_{v,k} + \\ddot q_{d,k},

    and :math:`a_k` is held on ``commanded_acceleration`` over :math:`[t_k, t_{k+1})`
    (zero-order hold, no computational delay).  The discrete state (one group) is the held
    :math:`a`; before the first sample (and in a default context) it is 0.  :math:`K_p` and
    :math:`K_v` are *acceleration* gains (:math:`K_p = \\omega_n^2`,
    :math:`K_v = 2\\zeta\\omega_n`); the torque is :math:`\\hat M a_k` plus the observers'
    estimate, formed downstream.

    Parameters
    ----------
    n : int
        Number of joints, >= 1.
    kp : float or array_like
        Position gains :math:`K_p` [1/s²], scalar or n-vector, each > 0.
    kd : float or array_like
        Velocity gains :math:`K_v` [1/s], scalar or n-vector, each > 0.
    period : float
        Sample period :math:`T_s` [s], > 0.

    Raises
    ------
    ValueError
        If a parameter has the wrong size or is out of range (the message names it).

    Notes
    -----
    A scalar-type template (``DiscretePDBank_[T]``, double and AutoDiffXd) with its state in
    one discrete group: :mod:`drake_robctl.analysis.sampled_loop` takes its update from
    Drake's linearization of this very system.
    """


@TemplateSystem.define("DiscretePDBank_")
def DiscretePDBank_(T):
    """Scalar-type template of :class:`DiscretePDBank` (double, AutoDiffXd)."""

    class Impl(LeafSystem_[T]):
        __doc__ = _DOC

        def _construct(self, n: int, kp, kd, period: float, converter=None):
            LeafSystem_[T].__init__(self, converter)
            if int(n) != n or n < 1:
                raise ValueError(f"n must be an integer >= 1, got {n!r}")
            n = int(n)
            self._n = n
            self._kp = as_vector("kp", kp, n)
            self._kd = as_vector("kd", kd, n)
            for name, value in (("kp", self._kp), ("kd", self._kd)):
                if np.any(value <= 0.0):
                    raise ValueError(f"{name} must be > 0 for every joint, got {value}")
            self._period = check_positive("period", period)
            self._estimated_state = self.DeclareVectorInputPort("estimated_state", 2 * n)
            self._desired_state = self.DeclareVectorInputPort("desired_state", 2 * n)
            self._desired_acceleration = self.DeclareVectorInputPort("desired_acceleration", n)
            state = self.DeclareDiscreteState(n)
            self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
            self._commanded_acceleration = self.DeclareStateOutputPort(
                "commanded_acceleration", state)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._n, other._kp, other._kd, other._period,
                            converter=converter)

        num_joints = property(lambda self: self._n, doc="Number of joints ``n``.")
        period = property(lambda self: self._period, doc="Sample period :math:`T_s` [s].")
        kp = property(lambda self: self._kp.copy(), doc="Position gains :math:`K_p` (copy).")
        kd = property(lambda self: self._kd.copy(), doc="Velocity gains :math:`K_v` (copy).")

        def with_period(self, period: float):
            """The same bank sampled with another ``period`` [s]."""
            return type(self)(self._n, self._kp, self._kd, period)

        def get_input_port_estimated_state(self):
            """Input: measured joint state :math:`[q, \\dot q]` (2n)."""
            return self._estimated_state

        def get_input_port_desired_state(self):
            """Input: desired :math:`[q_d, \\dot q_d]` (2n)."""
            return self._desired_state

        def get_input_port_desired_acceleration(self):
            """Input: desired :math:`\\ddot q_d` (n)."""
            return self._desired_acceleration

        def get_output_port_commanded_acceleration(self):
            """Output: held basic control variable :math:`a_k` (n) [rad/s²]."""
            return self._commanded_acceleration

        def _update(self, context, discrete_state):
            if T is float:
                # One pydrake call fewer per sample than the general path below (set_value
                # instead of get_mutable_vector + SetFromVector); the same arithmetic.
                discrete_state.set_value(0, pd_acceleration(
                    self._kp, self._kd, self._estimated_state.Eval(context),
                    self._desired_state.Eval(context), self._desired_acceleration.Eval(context)))
                return
            discrete_state.get_mutable_vector(0).SetFromVector(pd_acceleration(
                self._kp, self._kd, self._estimated_state.Eval(context),
                self._desired_state.Eval(context), self._desired_acceleration.Eval(context)))

    return Impl


#: The double-valued bank (``DiscretePDBank_[float]``).
DiscretePDBank = DiscretePDBank_[None]
