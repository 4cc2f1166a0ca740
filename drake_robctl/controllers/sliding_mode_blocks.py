r"""The two nonlinear blocks of the sliding-mode scheme (document 001, Fig. 4.2) as leaf systems.

:func:`~drake_robctl.schemes.controller_insides.sliding_mode_controller_blocks` draws
the sliding-mode controller from blocks: Drake's linear primitives for ξ, z and y, Drake's
``InverseDynamics`` for u, and these two, the Simulink "function" blocks of the figure:

* :class:`RobustCompensation`: :math:`w(z) = \rho\, z / \max(\lVert z \rVert, \varepsilon)`;
* :class:`QuadraticForm`: :math:`V(\xi) = \xi^T Q \xi` (the Lyapunov function, for logging).

Why not ``SymbolicVectorSystem``: a ``SymbolicVectorSystem`` without state aborts the
process (``DRAKE_DEMAND(dynamics_.size() > 0)`` in ``DoCalcTimeDerivatives``, drake 1.51)
as soon as it sits in a diagram that has continuous state, because ``Diagram`` asks every
subsystem for its derivatives.  So a scheme built with it could be drawn and evaluated
(``FixValue``) but never simulated beside a continuous plant.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_robctl.controllers.sliding_mode import robust_gain
from drake_robctl.validation import as_gain_matrix, check_positive

__all__ = ["RobustCompensation", "QuadraticForm"]


class RobustCompensation(LeafSystem):
    r"""The robust acceleration of the sliding-mode law, a block of Fig. 4.2.

    .. pydrake_system::

        name: RobustCompensation
        input_ports:
        - sliding_variable
        output_ports:
        - robust_acceleration

    .. math::

        w = \begin{cases} \rho\, z / \lVert z \rVert & \lVert z \rVert \ge \varepsilon \\
                          \rho\, z / \varepsilon & \lVert z \rVert < \varepsilon \end{cases}

    (w = 0 at z = 0 when ε = 0), the law of
    :class:`~drake_robctl.controllers.SlidingModeController` through
    :func:`~drake_robctl.controllers.sliding_mode.robust_gain`.

    Parameters
    ----------
    size : int
        Number of joints n ≥ 1.
    rho : float
        Robust gain ρ > 0 [rad/s²].
    boundary_layer : float
        Boundary-layer width ε ≥ 0 (0 = pure switching).

    Raises
    ------
    ValueError
        If ``size`` < 1, ``rho`` is not > 0 or ``boundary_layer`` is < 0.
    """

    def __init__(self, size: int, rho: float, boundary_layer: float = 0.0):
        LeafSystem.__init__(self)
        if int(size) != size or size < 1:
            raise ValueError(f"size must be an integer >= 1, got {size!r}")
        self._rho = check_positive("rho", rho)
        self._epsilon = check_positive("boundary_layer", boundary_layer, allow_zero=True)
        self._z = self.DeclareVectorInputPort("sliding_variable", int(size))
        self.DeclareVectorOutputPort("robust_acceleration", int(size), self._calc,
                                     {self._z.ticket()})

    def _calc(self, context, output: BasicVector):
        z = self._z.Eval(context)
        output.SetFromVector(robust_gain(z, self._rho, self._epsilon) * z)


class QuadraticForm(LeafSystem):
    r"""The scalar :math:`V = x^T Q x` of its input, a block of Fig. 4.2 (V = ξᵀQξ there).

    .. pydrake_system::

        name: QuadraticForm
        input_ports:
        - x
        output_ports:
        - value

    Parameters
    ----------
    Q : array_like (m, m)
        Symmetric positive definite matrix; its size m is the size of the input ``x``.

    Raises
    ------
    ValueError
        If ``Q`` is not a symmetric positive definite square matrix.
    """

    def __init__(self, Q):
        LeafSystem.__init__(self)
        Q = np.asarray(Q, dtype=float)
        if Q.ndim != 2 or Q.shape[0] != Q.shape[1] or Q.shape[0] == 0:
            raise ValueError(f"Q must be a square matrix, got shape {Q.shape}")
        self._Q = as_gain_matrix("Q", Q, Q.shape[0])
        self._x = self.DeclareVectorInputPort("x", Q.shape[0])
        self.DeclareVectorOutputPort("value", 1, self._calc, {self._x.ticket()})

    def _calc(self, context, output: BasicVector):
        x = self._x.Eval(context)
        output.get_mutable_value()[0] = x @ self._Q @ x
