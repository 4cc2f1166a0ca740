"""Inverse dynamics (computed torque) control in joint space (document 001, ch. 3)."""

from __future__ import annotations

import numpy as np

from drake_robctl.controllers._model import ModelBasedController

__all__ = ["InverseDynamicsController"]


class InverseDynamicsController(ModelBasedController):
    r"""Computed-torque controller: feedback linearisation through a model plant plus PD.

    .. pydrake_system::

        name: InverseDynamicsController
        input_ports:
        - estimated_state
        - desired_state
        - desired_acceleration
        output_ports:
        - actuation

    The law (document 001, ch. 3) is

    .. math::

        u &= \hat M(q)\, y + \hat n(q, \dot q), \\
        y &= \ddot q_d + K_d (\dot q_d - \dot q) + K_p (q_d - q),

    where :math:`\hat M` and :math:`\hat n = \hat C(q, \dot q)\dot q + \hat D \dot q +
    \hat g(q)` are the model's mass matrix and its Coriolis, joint-damping and gravity
    terms.  Both are evaluated in one recursive Newton-Euler pass,
    ``CalcInverseDynamics(context, y, forces)``, with ``forces`` the model's force-element
    contribution (``CalcForceElementsContribution``: gravity and joint damping), so
    :math:`u = \hat M y + \hat C \dot q - \tau_g - \tau_{damping}`.  If the model equals the
    robot, the closed loop is :math:`\ddot{\tilde q} + K_d \dot{\tilde q} + K_p \tilde q = 0`.
    The actuation input is :math:`B^{-1} u`, with :math:`B` the model's actuation matrix.

    Parameters
    ----------
    model_plant : pydrake.multibody.plant.MultibodyPlant
        Finalized, fully actuated model (the controller's belief); must outlive this system.
    kp, kd : float, array_like (n,) or array_like (n, n)
        Outer-loop gains: scalar (``k·I``), vector (diagonal) or SPD matrix.
    period : float or None
        ``None`` for a continuous law, or the sample period ``Ts > 0`` [s] of a sampled law
        with zero-order hold.

    Raises
    ------
    ValueError
        If ``model_plant`` is not finalized or not fully actuated, a gain is not SPD of size
        n, or ``period`` is not > 0.
    """

    def __init__(self, model_plant, kp, kd, *, period=None):
        ModelBasedController.__init__(self, model_plant, period=period,
                                      use_desired_acceleration=True, with_force_elements=True,
                                      buffer_blocks=5)
        self._kp = self._gain("kp", kp)
        self._kd = self._gain("kd", kd)
        # y = [I, Kp, Kd, -Kp, -Kd] [q̈_d; q_d; v_d; q; v]: one matrix-vector product.
        n = self._n
        self._K_law = np.hstack([np.eye(n), self._kp, self._kd, -self._kp, -self._kd])

    @property
    def kp(self) -> np.ndarray:
        """Proportional gain matrix (n, n)."""
        return self._kp.copy()

    @property
    def kd(self) -> np.ndarray:
        """Derivative gain matrix (n, n)."""
        return self._kd.copy()

    def _calc_generalized_force(self, context, workspace):
        plant, plant_context, forces = self._plant, workspace.plant_context, workspace.forces
        plant.CalcForceElementsContribution(plant_context, forces)
        # y = K_law [q̈_d; q_d; v_d; q; v] (into workspace.tau), then one Newton-Euler pass.
        stacked = np.concatenate((self._desired_acceleration_port.Eval(context),
                                  self._desired_state_port.Eval(context), workspace.x),
                                 out=workspace.buffer)
        y = self._K_law.dot(stacked, out=workspace.tau)
        return plant.CalcInverseDynamics(plant_context, y, forces)
