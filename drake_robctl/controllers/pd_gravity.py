"""PD control with (partial) gravity compensation in joint space (document 001, ch. 2)."""

from __future__ import annotations

import numpy as np

from drake_robctl.controllers._model import ModelBasedController
from drake_robctl.validation import check_in_range

__all__ = ["PDGravityController"]


class PDGravityController(ModelBasedController):
    r"""Joint-space PD controller with gravity compensation from a model plant.

    .. pydrake_system::

        name: PDGravityController
        input_ports:
        - estimated_state
        - desired_state
        output_ports:
        - actuation

    The law (document 001, ch. 2) is

    .. math::

        u = \gamma\,\hat g(q) + K_p \tilde q - K_d \dot q, \qquad \tilde q = q_d - q,

    where :math:`\hat g(q) = -\tau_g(q)` is the model's gravity torque
    (``CalcGravityGeneralizedForces`` returns :math:`\tau_g`, the generalized force *of*
    gravity, which the actuators must cancel) and :math:`\gamma` the compensated fraction
    (1 = exact, 0.9 = the report's 90 % case).  With :math:`\gamma = 1`, an exact model and a
    constant :math:`q_d`, :math:`V = \tfrac12 \dot q^T M \dot q + \tfrac12 \tilde q^T K_p \tilde q`
    gives :math:`\dot V = -\dot q^T (D + K_d) \dot q \le 0`, and :math:`q \to q_d` for any
    SPD :math:`K_p, K_d`.  The derivative acts on :math:`\dot q`, not on
    :math:`\dot{\tilde q}`, as in the report: the velocity half of ``desired_state`` is
    ignored (the port is 2n wide so that trajectory sources plug in directly).  With
    :math:`v_d = 0` and no force elements other than gravity in the model this is the law of
    Drake's ``JointStiffnessController`` (which also cancels the model's joint damping).
    The actuation input is :math:`B^{-1} u`, with :math:`B` the model's actuation matrix.

    Parameters
    ----------
    model_plant : pydrake.multibody.plant.MultibodyPlant
        Finalized, fully actuated model (the controller's belief); must outlive this system.
    kp, kd : float, array_like (n,) or array_like (n, n)
        Proportional and derivative gains: scalar (``k·I``), vector (diagonal) or symmetric
        positive definite matrix.  The report's choice is ``kp = ω²``, ``kd = 2ζω``.
    gravity_compensation : float
        Fraction :math:`\gamma \in [0, 2]` of the model's gravity torque that is compensated.
    period : float or None
        ``None`` for a continuous law, or the sample period ``Ts > 0`` [s] of a sampled law
        with zero-order hold (then ``actuation`` is the discrete state, updated at ``k Ts``).

    Raises
    ------
    ValueError
        If ``model_plant`` is not finalized or not fully actuated, a gain is not SPD of size
        n, ``gravity_compensation`` is outside [0, 2] or ``period`` is not > 0.
    """

    def __init__(self, model_plant, kp, kd, *, gravity_compensation=1.0, period=None):
        ModelBasedController.__init__(self, model_plant, period=period,
                                      use_desired_acceleration=False, with_force_elements=False,
                                      buffer_blocks=5)
        n = self._n
        self._kp = self._gain("kp", kp)
        self._kd = self._gain("kd", kd)
        self._gamma = check_in_range("gravity_compensation", gravity_compensation, 0.0, 2.0)
        # u = [Kp, 0, -Kp, -Kd, -γ I] [q_d; v_d; q; v; τ_g]: one matrix-vector product.
        self._K_law = np.hstack([self._kp, np.zeros((n, n)), -self._kp, -self._kd,
                                 -self._gamma * np.eye(n)])

    @property
    def kp(self) -> np.ndarray:
        """Proportional gain matrix (n, n)."""
        return self._kp.copy()

    @property
    def kd(self) -> np.ndarray:
        """Derivative gain matrix (n, n)."""
        return self._kd.copy()

    @property
    def gravity_compensation(self) -> float:
        """Compensated fraction γ of the model's gravity torque."""
        return self._gamma

    def _calc_generalized_force(self, context, workspace):
        # u = K_law [q_d; v_d; q; v; τ_g]: two numpy calls, no allocation.
        stacked = np.concatenate(
            (self._desired_state_port.Eval(context), workspace.x,
             self._plant.CalcGravityGeneralizedForces(workspace.plant_context)),
            out=workspace.buffer)
        return self._K_law.dot(stacked, out=workspace.tau)
