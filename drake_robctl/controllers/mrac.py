"""Joint-space MRAC adaptive PD of the SPBM (document 002, §4, eqs. 40, 76, 77).

Reading of the paper
--------------------
The control law is the PD of eq. (40), :math:`\\tau = K_p(t) q_e + K_d(t)\\dot q_e`, with
:math:`q_e = q_d - q`; there is no auxiliary/feed-forward signal in eq. (40).  The matrices
:math:`A_3, A_4` of eqs. (46), (68) belong to the plant side of the error system; the paper
removes their adaptation by choosing :math:`H_3, H_4` "very large" (eq. 72), so nothing of
them appears in the controller.  Eqs. (74)-(75) (with :math:`H_i = M/\\alpha_i`, eq. 73, and
:math:`\\rho = -P_2 q_e - P_3 \\dot q_e`, eq. 57) integrate to eqs. (76)-(77):

.. math::

    K_p(t) = K_p(0) + \\alpha_1\\int_0^t (P_2 q_e + P_3\\dot q_e)\\, q_e^T\\, dt, \\qquad
    K_d(t) = K_d(0) + \\alpha_2\\int_0^t (P_2 q_e + P_3\\dot q_e)\\, \\dot q_e^T\\, dt .

These are full 6×6 matrices (outer products), adapted entry by entry as printed.  The gains
are the controller's state (continuous, or discrete with forward-Euler integration of the
integrands when a ``period`` is given).

As printed, the law has no projection or leakage: the diagonal of :math:`K_p` only grows
while an error persists (:math:`P_2 q_{ei}^2 \\ge 0`), while the cross terms
:math:`P_3\\dot q_e q_e^T` and all of :math:`K_d`'s increments are sign-indefinite.  The
paper prints no values of :math:`\\alpha_1, \\alpha_2`; :func:`adaptation_rates` states the
rule used for our defaults.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_robctl.controllers.mrac_design import MRACWeights, mrac_weights
from drake_robctl.validation import as_gain_matrix, check_positive

__all__ = ["MRACLegController", "adaptation_rates"]


def adaptation_rates(kp0: float, kd0: float, weights: MRACWeights | None = None, *,
                     error_scale: float = 1e-3, time_scale: float = 1.0,
                     omega: float = 10.0) -> tuple[float, float]:
    """Default adaptation rates :math:`\\alpha_1, \\alpha_2` (the paper prints none).

    Our rule: a sustained length error :math:`e_s` (``error_scale``) raises :math:`K_p` by
    :math:`K_p(0)` in ``time_scale`` :math:`t_s`; a sustained rate error :math:`\\omega e_s`
    (the reference model's time scale) raises :math:`K_d` by :math:`K_d(0)` in :math:`t_s`:

    .. math::

        \\alpha_1 = \\frac{K_p(0)}{\\bar P_2\\, e_s^2\\, t_s}, \\qquad
        \\alpha_2 = \\frac{K_d(0)}{\\bar P_3\\, (\\omega e_s)^2\\, t_s}

    with :math:`\\bar P_2, \\bar P_3` the mean diagonal entries of :math:`P_2, P_3`.

    Parameters
    ----------
    kp0, kd0 : float
        Scalar initial gains [N/m], [N·s/m], > 0.
    weights : MRACWeights, optional
        Defaults to :func:`~drake_robctl.controllers.mrac_design.mrac_weights` ().
    error_scale : float
        :math:`e_s` [m], > 0 (default 1 mm).
    time_scale : float
        :math:`t_s` [s], > 0.
    omega : float
        Reference-model natural frequency [rad/s], > 0.

    Returns
    -------
    alpha1 : float  [N/(m³·s)]
    alpha2 : float  [N·s/m³]
    """
    w = mrac_weights() if weights is None else weights
    kp0 = check_positive("kp0", kp0)
    kd0 = check_positive("kd0", kd0)
    es = check_positive("error_scale", error_scale)
    ts = check_positive("time_scale", time_scale)
    om = check_positive("omega", omega)
    p2 = float(np.mean(np.diag(w.P2)))
    p3 = float(np.mean(np.diag(w.P3)))
    return kp0 / (p2 * es**2 * ts), kd0 / (p3 * (om * es) ** 2 * ts)


def _square(name, value) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (6, 6):
        raise ValueError(f"{name} must be a 6x6 matrix, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


class MRACLegController(LeafSystem):
    """Adaptive PD on the leg lengths: eq. (40) with the gains of eqs. (76)-(77).

    .. pydrake_system::

        name: MRACLegController
        input_ports:
        - estimated_leg_state
        - desired_leg_state
        output_ports:
        - leg_forces
        - kp_gains
        - kd_gains

    .. math::

        \\tau = K_p(t) q_e + K_d(t) \\dot q_e, \\quad
        \\dot K_p = \\alpha_1 (P_2 q_e + P_3 \\dot q_e) q_e^T, \\quad
        \\dot K_d = \\alpha_2 (P_2 q_e + P_3 \\dot q_e) \\dot q_e^T

    :math:`P_2, P_3` are the blocks of the solution of :math:`PD + D^TP = -Q` for the
    reference model (eqs. 48-49, 59), computed at construction by
    :func:`~drake_robctl.controllers.mrac_design.mrac_weights`.

    Parameters
    ----------
    kp0 : float, array_like (6,) or (6, 6)
        :math:`K_p(0)` [N/m], symmetric positive definite (the tuned fixed gains).
    kd0 : float, array_like (6,) or (6, 6)
        :math:`K_d(0)` [N·s/m], symmetric positive semidefinite.
    alpha1, alpha2 : float
        Adaptation rates, > 0 (see :func:`adaptation_rates`).
    omega, zeta : float or array_like (6,)
        Reference model, default 10 rad/s and 0.7 (eq. 79).
    Q : float, array_like (12,) or (12, 12)
        Lyapunov weight, default :math:`2 I_{12}`.
    period : float, optional
        If given (> 0), the gains are discrete state updated every ``period`` seconds by
        :math:`K \\leftarrow K + T\\,\\dot K`; otherwise they are continuous state.

    Notes
    -----
    ``kp_gains`` and ``kd_gains`` are the 36 entries of :math:`K_p`, :math:`K_d` in row-major
    order (``reshape(6, 6)`` recovers the matrix).  The state vector is
    :math:`(\\mathrm{vec}\\,K_p, \\mathrm{vec}\\,K_d)` (72) when continuous, two discrete
    groups of 36 (``kp_gains``, ``kd_gains`` are then state output ports) when sampled.
    """

    def __init__(self, kp0, kd0, alpha1: float, alpha2: float, *, omega=10.0, zeta=0.7,
                 Q=2.0, period: float | None = None):
        super().__init__()
        self._kp0 = as_gain_matrix("kp0", kp0, 6)
        self._kd0 = as_gain_matrix("kd0", kd0, 6, allow_semidefinite=True)
        self._alpha1 = check_positive("alpha1", alpha1)
        self._alpha2 = check_positive("alpha2", alpha2)
        self.weights = mrac_weights(omega, zeta, Q, 6)
        self._P23 = np.hstack([self.weights.P2, self.weights.P3])
        self._alpha12 = np.repeat([self._alpha1, self._alpha2], 6)
        x0 = np.concatenate([self._kp0.ravel(), self._kd0.ravel()])
        self._est = self.DeclareVectorInputPort("estimated_leg_state", 12)
        self._des = self.DeclareVectorInputPort("desired_leg_state", 12)
        self._period = None
        self._forces = self.DeclareVectorOutputPort("leg_forces", 6, self._calc_forces)
        if period is None:
            self.DeclareContinuousState(BasicVector(x0))
            self._gains = self._continuous_gains
            deps = {self.all_state_ticket()}
            self._kp_out = self.DeclareVectorOutputPort("kp_gains", 36, self._calc_kp,
                                                        prerequisites_of_calc=deps)
            self._kd_out = self.DeclareVectorOutputPort("kd_gains", 36, self._calc_kd,
                                                        prerequisites_of_calc=deps)
        else:
            self._period = check_positive("period", period)
            self._kp_index = self.DeclareDiscreteState(x0[:36])
            self._kd_index = self.DeclareDiscreteState(x0[36:])
            self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
            self._gains = self._discrete_gains
            self._kp_out = self.DeclareStateOutputPort("kp_gains", self._kp_index)
            self._kd_out = self.DeclareStateOutputPort("kd_gains", self._kd_index)

    # ------------------------------------------------------------------ accessors
    @property
    def alpha1(self) -> float:
        return self._alpha1

    @property
    def alpha2(self) -> float:
        return self._alpha2

    @property
    def period(self) -> float | None:
        """Gain-update period [s], or None for continuous gains."""
        return self._period

    @property
    def P2(self) -> np.ndarray:
        return self.weights.P2.copy()

    @property
    def P3(self) -> np.ndarray:
        return self.weights.P3.copy()

    def get_input_port_estimated_leg_state(self):
        return self._est

    def get_input_port_desired_leg_state(self):
        return self._des

    def get_output_port_leg_forces(self):
        return self._forces

    def get_output_port_kp_gains(self):
        return self._kp_out

    def get_output_port_kd_gains(self):
        return self._kd_out

    def set_gains(self, context, kp, kd) -> None:
        """Overwrite the gain state in this system's ``context`` (any finite 6×6 matrices:
        the adapted gains need not be symmetric)."""
        x = np.concatenate([_square("kp", kp).ravel(), _square("kd", kd).ravel()])
        if self._period is None:
            context.SetContinuousState(x)
        else:
            context.SetDiscreteState(self._kp_index, x[:36])
            context.SetDiscreteState(self._kd_index, x[36:])

    def gains(self, context) -> tuple[np.ndarray, np.ndarray]:
        """Current :math:`(K_p, K_d)` as (6, 6) matrices."""
        x = self._gains(context)
        return x[:36].reshape(6, 6).copy(), x[36:].reshape(6, 6).copy()

    # ------------------------------------------------------------------ internals
    def _continuous_gains(self, context):
        return context.get_continuous_state_vector().value()

    def _discrete_gains(self, context):
        return np.concatenate([context.get_discrete_state(self._kp_index).value(),
                               context.get_discrete_state(self._kd_index).value()])

    def _errors(self, context):
        e = self._des.Eval(context) - self._est.Eval(context)
        return e[:6], e[6:], self._P23 @ e

    def _gain_rates(self, context, out):
        qe, qed, s = self._errors(context)
        out[:36] = (self._alpha1 * np.outer(s, qe)).ravel()
        out[36:] = (self._alpha2 * np.outer(s, qed)).ravel()

    def DoCalcTimeDerivatives(self, context, derivatives):
        xdot = np.empty(72)
        self._gain_rates(context, xdot)
        derivatives.get_mutable_vector().SetFromVector(xdot)

    def _update(self, context, discrete_state):
        # K <- K + T (alpha (P2 qe + P3 qed) e^T): the arithmetic of _gain_rates and
        # K + T * rate, done in place on discrete_state (Drake fills it with the context's
        # values before the update) with one outer product for both gains
        e = self._des.Eval(context) - self._est.Eval(context)
        inc = (self._P23 @ e)[:, None] * e          # (6, 12): [s qe^T | s qed^T]
        inc *= self._alpha12                        # alpha1, alpha2 (as in _gain_rates)
        inc *= self._period                         # T * rate
        discrete_state.get_mutable_value(self._kp_index).reshape(6, 6)[:] += inc[:, :6]
        discrete_state.get_mutable_value(self._kd_index).reshape(6, 6)[:] += inc[:, 6:]

    def _calc_forces(self, context, output: BasicVector):
        e = self._des.Eval(context) - self._est.Eval(context)
        if self._period is None:
            x = context.get_continuous_state_vector().value()
            kp, kd = x[:36], x[36:]
        else:
            kp = context.get_discrete_state(self._kp_index).value()
            kd = context.get_discrete_state(self._kd_index).value()
        out = output.get_mutable_value()
        np.matmul(kp.reshape(6, 6), e[:6], out=out)
        out += kd.reshape(6, 6) @ e[6:]

    def _calc_kp(self, context, output: BasicVector):
        output.SetFromVector(self._gains(context)[:36])

    def _calc_kd(self, context, output: BasicVector):
        output.SetFromVector(self._gains(context)[36:])
