"""Decentralized discrete-time P-D control with disturbance observers (Gorez & Galardini 1991).

Document 003, section "Robot positional control with disturbance observers", eqs. 14-18 and
Fig. 7: one SISO P-D controller with a desired-acceleration feed-forward and one simple
disturbance observer per joint, all sampled with period :math:`T_s`.

This is the *fused, single-rate* realization of the Fig. 7 scheme: P-D bank, final control
element and observers in one system with one period.  The scheme itself
(:func:`drake_robctl.schemes.puma_disturbance_observer.puma_pd_observer_bank_loop`) wires
them as the paper draws them, as separate blocks
(:class:`~drake_robctl.controllers.discrete_pd_bank.DiscretePDBank`,
:class:`~drake_robctl.observers.DiscreteDisturbanceObserver`, a gain and an Adder), each with
its own period; this one is kept as the fast realization of the single-rate case (the
separated scheme costs ~1.3-1.5× its wall time on the rectangle run), tested equal to the
separated scheme to round-off (``tests/test_dob_discrete_observer.py``).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_robctl.controllers.discrete_pd_bank import pd_acceleration
from drake_robctl.validation import as_vector, check_positive

__all__ = ["DecentralizedDOBController", "DecentralizedDOBController_"]


_DOC = """Bank of discrete SISO P-D controllers, each with its own disturbance observer.

    .. pydrake_system::

        name: DecentralizedDOBController
        input_ports:
        - estimated_state
        - desired_state
        - desired_acceleration
        - torque_feedforward (only with torque_estimate=True)
        output_ports:
        - actuation
        - observer_velocity
        - disturbance_estimate

    At each sample :math:`t_k = kT_s` (eqs. 14-17; all matrices diagonal, one entry per joint):

    .. math::

        e_{p,k} &= q_{d,k} - q_k, \\qquad e_{v,k} = \\dot q_{d,k} - \\dot q_k,\\\\
        a_k &= K_p\\,e_{p,k} + K_v\\,e_{v,k} + \\ddot q_{d,k},\\\\
        r_k &= v_k - \\dot q_k, \\qquad v_{k+1} = v_k + T_s\\,a_k,\\\\
        \\tau_{m,k} &= \\hat M\\,(a_k + K_r\\,r_k) + \\hat\\tau_{d,k}
                    = \\hat M a_k + \\hat\\tau_{d,k} + \\tilde\\tau_k,
                    \\qquad \\tilde\\tau_k = \\hat M K_r r_k \\ \\text{(eq. 18)},

    with :math:`v` the model (numerical integrator) velocity of the observer, :math:`r` its
    residual, :math:`K_r = \\omega_r` the observer gain (bandwidth), :math:`\\hat M` the
    diagonal inertia estimate and :math:`\\hat\\tau_d` an optional a-priori torque estimate
    (e.g. exact gravity).  :math:`K_p` and :math:`K_v` are *acceleration* gains
    (:math:`K_p = \\omega_n^2`, :math:`K_v = 2\\zeta\\omega_n` per joint): the torque-level
    stiffness is :math:`\\hat M K_p`.

    Timing: the inputs are sampled at :math:`t_k` and :math:`\\tau_{m,k}` is held on ``actuation``
    over :math:`[t_k, t_{k+1})` (zero-order hold, no computational delay).  After the update at
    :math:`t_k` the discrete state (one group, :math:`z = [v; \\tau_m; \\tilde\\tau]`) holds
    :math:`v_{k+1}` (``observer_velocity``), :math:`\\tau_{m,k}` (``actuation``) and
    :math:`\\tilde\\tau_k` (``disturbance_estimate``).  Before the first
    sample (and in a default context) all three are zero, i.e. :math:`v_0 = 0`: the robot is
    assumed to start at rest (see :meth:`set_observer_velocity` otherwise).  With a discrete
    plant of the same period, Drake evaluates both updates on the pre-update state, so the plant
    then sees :math:`\\tau_{m,k-1}` during step ``k`` (one sample of delay).

    For an exact inertia estimate the sampled secondary velocity loop has the pole
    :math:`1 - K_r T_s`; it is stable only for :math:`K_r T_s < 2` (the paper's "stability
    limit" at :math:`T_s` = 2 ms for :math:`\\omega_r` = 1000 1/s).  This is not enforced
    here; the separated :class:`~drake_robctl.observers.DiscreteDisturbanceObserver` warns.
    On a joint with :math:`K_r = 0` the model velocity :math:`v` is still integrated (and
    exposed) but does not act on the torque.

    Parameters
    ----------
    n : int
        Number of joints, >= 1.
    kp : float or array_like
        Position gains :math:`K_p` [1/s²], scalar or n-vector, each > 0.
    kd : float or array_like
        Velocity gains :math:`K_v` [1/s], scalar or n-vector, each > 0.
    omega_r : float or array_like
        Observer gains :math:`K_r` [1/s], scalar or n-vector, each >= 0.  0 removes the
        observer term on that joint (:math:`\\tilde\\tau = 0`): ``omega_r=0`` everywhere gives
        "P-D alone" (with ``torque_estimate=True`` and exact gravity on ``torque_feedforward``,
        "P-D + exact gravity feed-forward").
    inertia_estimate : float or array_like
        Diagonal of :math:`\\hat M` [kg·m²], scalar or n-vector, each > 0.
    period : float
        Sample period :math:`T_s` [s], > 0.
    torque_estimate : bool, optional
        Declare the ``torque_feedforward`` input (:math:`\\hat\\tau_d`, n); default False
        (:math:`\\hat\\tau_d = 0`).

    Raises
    ------
    ValueError
        If a parameter has the wrong size or is out of range (the message names it).

    Notes
    -----
    The system is a scalar-type template (``DecentralizedDOBController_[T]``, double and
    AutoDiffXd) with its state in one discrete group, so Drake's ``Linearize`` gives its
    update as matrices: :mod:`drake_robctl.analysis.sampled_loop` analyses the sampled loop
    from the very system the simulation runs.
    """


def _declare(self, n, kp, kd, omega_r, inertia_estimate, period, torque_estimate):
    """Validate the parameters and declare ports and state (shared by every scalar type)."""
    if int(n) != n or n < 1:
        raise ValueError(f"n must be an integer >= 1, got {n!r}")
    n = int(n)
    self._n = n
    self._kp = as_vector("kp", kp, n)
    self._kd = as_vector("kd", kd, n)
    self._omega_r = as_vector("omega_r", omega_r, n)
    self._inertia_estimate = as_vector("inertia_estimate", inertia_estimate, n)
    for name, value, low in (("kp", self._kp, "> 0"), ("kd", self._kd, "> 0"),
                             ("inertia_estimate", self._inertia_estimate, "> 0")):
        if np.any(value <= 0.0):
            raise ValueError(f"{name} must be {low} for every joint, got {value}")
    if np.any(self._omega_r < 0.0):
        raise ValueError(f"omega_r must be >= 0 for every joint, got {self._omega_r}")
    self._period = check_positive("period", period)
    self._observer_gain = self._inertia_estimate * self._omega_r  # M̂·Kr

    self._estimated_state = self.DeclareVectorInputPort("estimated_state", 2 * n)
    self._desired_state = self.DeclareVectorInputPort("desired_state", 2 * n)
    self._desired_acceleration = self.DeclareVectorInputPort("desired_acceleration", n)
    self._torque_feedforward = (self.DeclareVectorInputPort("torque_feedforward", n)
                                if torque_estimate else None)

    # One discrete group z = [v; τ_m; τ̃]: model velocity, held motor torque, observer estimate.
    self._state_index = self.DeclareDiscreteState(3 * n)
    self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)

    def slice_output(name, k):
        def calc(context, output):
            output.SetFromVector(context.get_discrete_state(self._state_index)
                                 .CopyToVector()[k * n:(k + 1) * n])
        return self.DeclareVectorOutputPort(name, n, calc,
                                            prerequisites_of_calc={self.xd_ticket()})

    self._actuation = slice_output("actuation", 1)
    self._observer_velocity = slice_output("observer_velocity", 0)
    self._disturbance_estimate = slice_output("disturbance_estimate", 2)


@TemplateSystem.define("DecentralizedDOBController_")
def DecentralizedDOBController_(T):
    """Scalar-type template of :class:`DecentralizedDOBController` (double, AutoDiffXd)."""

    class Impl(LeafSystem_[T]):
        __doc__ = _DOC

        def _construct(self, n: int, kp, kd, omega_r, inertia_estimate, period: float, *,
                       torque_estimate: bool = False, converter=None):
            LeafSystem_[T].__init__(self, converter)
            _declare(self, n, kp, kd, omega_r, inertia_estimate, period, torque_estimate)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._n, other._kp, other._kd, other._omega_r,
                            other._inertia_estimate, other._period,
                            torque_estimate=other._torque_feedforward is not None,
                            converter=converter)

        # -- parameters --------------------------------------------------------------------
        num_joints = property(lambda self: self._n, doc="Number of joints ``n``.")
        period = property(lambda self: self._period, doc="Sample period :math:`T_s` [s].")
        kp = property(lambda self: self._kp.copy(), doc="Position gains :math:`K_p` (copy).")
        kd = property(lambda self: self._kd.copy(), doc="Velocity gains :math:`K_v` (copy).")
        omega_r = property(lambda self: self._omega_r.copy(),
                           doc="Observer gains :math:`K_r` (copy).")
        inertia_estimate = property(lambda self: self._inertia_estimate.copy(),
                                    doc="Diagonal of :math:`\\hat M` (copy).")
        has_observer = property(lambda self: bool(np.any(self._omega_r > 0.0)),
                                doc="False iff every :math:`K_r` is 0 (the block is then P-D "
                                    "alone).")

        def with_period(self, period: float):
            """The same bank (gains, estimate, inputs) sampled with another ``period`` [s]."""
            return type(self)(self._n, self._kp, self._kd, self._omega_r,
                              self._inertia_estimate, period,
                              torque_estimate=self._torque_feedforward is not None)

        # -- ports -------------------------------------------------------------------------
        def get_input_port_estimated_state(self):
            """Input: measured joint state :math:`[q, \\dot q]` (2n)."""
            return self._estimated_state

        def get_input_port_desired_state(self):
            """Input: desired :math:`[q_d, \\dot q_d]` (2n)."""
            return self._desired_state

        def get_input_port_desired_acceleration(self):
            """Input: desired :math:`\\ddot q_d` (n)."""
            return self._desired_acceleration

        def get_input_port_torque_feedforward(self):
            """Input: a-priori torque estimate :math:`\\hat\\tau_d` (n).

            Raises
            ------
            RuntimeError
                If the controller was built without ``torque_estimate=True``.
            """
            if self._torque_feedforward is None:
                raise RuntimeError("this DecentralizedDOBController has no torque_feedforward "
                                   "input (build it with torque_estimate=True)")
            return self._torque_feedforward

        def get_output_port_actuation(self):
            """Output: held motor torque :math:`\\tau_{m,k}` (n) [N·m]."""
            return self._actuation

        def get_output_port_observer_velocity(self):
            """Output: observer model velocity :math:`v_{k+1}` (n) [rad/s]."""
            return self._observer_velocity

        def get_output_port_disturbance_estimate(self):
            """Output: observer torque estimate :math:`\\hat M K_r r_k` (n) [N·m]."""
            return self._disturbance_estimate

        def set_observer_velocity(self, context, velocity) -> None:
            """Set the observer model velocity :math:`v` in ``context`` (e.g. the initial q̇)."""
            z = context.get_discrete_state(self._state_index).CopyToVector()
            z[:self._n] = as_vector("velocity", velocity, self._n)
            context.SetDiscreteState(int(self._state_index), z)

        # -- the recursion (eqs. 14-17) ------------------------------------------------------
        def _update(self, context, discrete_state):
            n = self._n
            x = self._estimated_state.Eval(context)
            a = pd_acceleration(self._kp, self._kd, x, self._desired_state.Eval(context),
                                self._desired_acceleration.Eval(context))
            v = context.get_discrete_state(self._state_index).CopyToVector()[:n]
            estimate = self._observer_gain * (v - x[n:])
            tau = self._inertia_estimate * a + estimate
            if self._torque_feedforward is not None:
                tau = tau + self._torque_feedforward.Eval(context)
            discrete_state.get_mutable_vector(self._state_index).SetFromVector(
                np.concatenate([v + self._period * a, tau, estimate]))

    return Impl


#: The double-valued controller (``DecentralizedDOBController_[float]``).
DecentralizedDOBController = DecentralizedDOBController_[None]
