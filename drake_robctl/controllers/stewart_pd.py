"""Fixed-gain PD control of the SPBM actuator lengths (document 002, eq. 40 with constant gains)."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_robctl.validation import as_gain_matrix

__all__ = ["LegPDController"]


class LegPDController(LeafSystem):
    """Joint-space PD on the six leg lengths, eq. (40) with constant :math:`K_p, K_d`.

    .. pydrake_system::

        name: LegPDController
        input_ports:
        - estimated_leg_state
        - desired_leg_state
        output_ports:
        - leg_forces

    .. math::

        \\tau = K_p\\, q_e + K_d\\, \\dot q_e, \\qquad q_e = q_d - q \\;\\text{(eq. 41)}

    with :math:`q` the measured leg lengths (the LDTs).  As in the paper there is no gravity
    or feed-forward term.  Stateless and direct-feedthrough; the discrete plant samples it at
    its own period.

    Parameters
    ----------
    kp : float, array_like (6,) or (6, 6)
        Proportional gain [N/m], symmetric positive definite.
    kd : float, array_like (6,) or (6, 6)
        Derivative gain [N·s/m], symmetric positive semidefinite.

    Notes
    -----
    ``estimated_leg_state`` and ``desired_leg_state`` are :math:`(q, \\dot q)` and
    :math:`(q_d, \\dot q_d)`, 12 each [m, m/s]; ``leg_forces`` [N] (positive extends a leg).
    """

    def __init__(self, kp, kd):
        super().__init__()
        self._kp = as_gain_matrix("kp", kp, 6)
        self._kd = as_gain_matrix("kd", kd, 6, allow_semidefinite=True)
        self._K = np.hstack([self._kp, self._kd])
        self._est = self.DeclareVectorInputPort("estimated_leg_state", 12)
        self._des = self.DeclareVectorInputPort("desired_leg_state", 12)
        self._out = self.DeclareVectorOutputPort("leg_forces", 6, self._calc)

    @property
    def kp(self) -> np.ndarray:
        """:math:`K_p` (6, 6) [N/m]."""
        return self._kp.copy()

    @property
    def kd(self) -> np.ndarray:
        """:math:`K_d` (6, 6) [N·s/m]."""
        return self._kd.copy()

    def get_input_port_estimated_leg_state(self):
        return self._est

    def get_input_port_desired_leg_state(self):
        return self._des

    def get_output_port_leg_forces(self):
        return self._out

    def _calc(self, context, output: BasicVector):
        output.SetFromVector(self._K @ (self._des.Eval(context) - self._est.Eval(context)))
