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
        self._B_list = self._B.tolist()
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
        # omega = a' e_z + b' Rz(a) e_y + g' Rz(a) Ry(b) e_x
        w0 = -dbe * sa + dga * ca * cb
        w1 = dbe * ca + dga * sa * cb
        w2 = dal - dga * sb
        x0, x1, x2, v0, v1, v2 = x[[0, 1, 2, 6, 7, 8]].tolist()
        # per leg, in Python floats (six legs: cheaper than a dozen small numpy operations)
        out = output.get_mutable_value()
        lengths, rates = [], []
        for (X, Y, Z), (bx, by, bz) in zip(Rp.tolist(), self._B_list):
            q0, q1, q2 = X + (x0 - bx), Y + (x1 - by), Z + (x2 - bz)   # q_i, eqs. (5)-(9)
            # |q_i|, summed in the order numpy's einsum("ij,ij->i") used before (numpy 2.4
            # pairs components 0 and 2), so the output is bit-for-bit that of the array code
            li = math.sqrt((q0 * q0 + q2 * q2) + q1 * q1)
            lengths.append(li)
            # q'_i = d' + omega x R p_i
            rates.append((q0 * (v0 + (w1 * Z - w2 * Y)) + q1 * (v1 + (w2 * X - w0 * Z))
                          + q2 * (v2 + (w0 * Y - w1 * X))) / li)
        out[:6] = lengths
        out[6:] = rates
