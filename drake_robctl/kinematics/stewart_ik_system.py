"""The SPBM inverse kinematics as a Drake system: the "SPBM inverse kinematics" block of
document 002, Fig. 5 (the formulas are in :mod:`drake_robctl.kinematics.stewart`)."""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_robctl.kinematics.stewart import SPBM_GEOMETRY, StewartGeometry

__all__ = ["StewartInverseKinematicsSystem"]


class StewartInverseKinematicsSystem(LeafSystem):
    """The "SPBM inverse kinematics" block of Fig. 5: desired pose state → desired leg state.

    .. pydrake_system::

        name: StewartInverseKinematicsSystem
        input_ports:
        - desired_pose_state
        output_ports:
        - desired_leg_state

    .. math::

        l_d = \\mathrm{IK}(a_d) \\;\\text{(eq. 16)}, \\qquad
        \\dot l_d = J_M^{-1}(a_d)\\,\\dot a_d \\;\\text{(eq. 33)}

    (evaluated as :math:`l_i = \\lVert q_i \\rVert`, :math:`\\dot l_i = q_i\\cdot\\dot q_i / l_i`,
    the same quantities; the tests check them against eq. 16 and eq. 38).

    Parameters
    ----------
    geometry : StewartGeometry

    Notes
    -----
    ``desired_pose_state`` is 12-dimensional: :math:`(a_d, \\dot a_d)`;
    ``desired_leg_state`` is :math:`(l_d, \\dot l_d)` [m, m/s].  Direct feedthrough, no state.
    """

    def __init__(self, geometry: StewartGeometry = SPBM_GEOMETRY):
        super().__init__()
        if not isinstance(geometry, StewartGeometry):
            raise ValueError(f"geometry must be a StewartGeometry, got {type(geometry).__name__}")
        self._geometry = geometry
        self._P2 = np.array(geometry.payload_points[:, :2])
        self._B = np.array(geometry.base_points)
        self._in = self.DeclareVectorInputPort("desired_pose_state", 12)
        self._out = self.DeclareVectorOutputPort("desired_leg_state", 12, self._calc)

    def get_input_port_desired_pose_state(self):
        """Input :math:`(a_d, \\dot a_d)`, 12."""
        return self._in

    def get_output_port_desired_leg_state(self):
        """Output :math:`(l_d, \\dot l_d)`, 12."""
        return self._out

    def _calc(self, context, output: BasicVector):
        x = self._in.Eval(context)
        al, be, ga = x[3:6].tolist()
        dal, dbe, dga = x[9:12].tolist()
        ca, sa = math.cos(al), math.sin(al)
        cb, sb = math.cos(be), math.sin(be)
        cg, sg = math.cos(ga), math.sin(ga)
        R2 = np.array([[ca * cb, sa * cb, -sb],                      # first two columns of R,
                       [ca * sb * sg - sa * cg, sa * sb * sg + ca * cg, cb * sg]])  # transposed
        Rp = self._P2 @ R2                       # rows R p_i (p_iz = 0)
        q = Rp + (x[:3] - self._B)               # rows q_i, eqs. (5)-(9)
        # omega = a' e_z + b' Rz(a) e_y + g' Rz(a) Ry(b) e_x
        w0 = -dbe * sa + dga * ca * cb
        w1 = dbe * ca + dga * sa * cb
        w2 = dal - dga * sb
        X, Y, Z = Rp[:, 0], Rp[:, 1], Rp[:, 2]
        qd0 = x[6] + (w1 * Z - w2 * Y)
        qd1 = x[7] + (w2 * X - w0 * Z)
        qd2 = x[8] + (w0 * Y - w1 * X)
        l = np.sqrt(np.einsum("ij,ij->i", q, q))
        out = output.get_mutable_value()
        out[:6] = l
        out[6:] = (q[:, 0] * qd0 + q[:, 1] * qd1 + q[:, 2] * qd2) / l
