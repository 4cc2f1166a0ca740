r"""The two nonlinear blocks of the sliding-mode scheme (document 001, Fig. 4.2) as Drake systems.

:func:`~drake_robctl.schemes.controller_insides.sliding_mode_controller_blocks` draws
the sliding-mode controller from blocks: Drake's linear primitives for ξ, z and y, Drake's
``InverseDynamics`` for u, and these two, the Simulink "function" blocks of the figure:

* :class:`RobustCompensation`: :math:`w(z) = \rho\, z / \max(\lVert z \rVert, \varepsilon)`;
* :class:`QuadraticForm`: :math:`V(\xi) = \xi^T Q \xi` (the Lyapunov function, for logging;
  a Python leaf system, evaluated only when a scope samples it).

``RobustCompensation`` is evaluated in C++: a Drake ``SymbolicVectorSystem`` of w(z), wrapped in
a diagram that names its ports.  A ``SymbolicVectorSystem`` without state aborts the process
(``DRAKE_DEMAND(dynamics_.size() > 0)`` in ``DoCalcTimeDerivatives``, drake 1.51) as soon as
it sits in a diagram that has continuous state, because ``Diagram`` asks every subsystem for
its derivatives; so it carries one continuous state ``s`` with :math:`\dot s = 0` that
nothing reads (it adds one constant entry to the integrated state and no evaluation).  In a
loop sampled every 20 µs this block is evaluated once per sample, where a Python block costs
a call from C++ into the interpreter (``benchmarks/bench_sampled_loop.py``).
"""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import Expression, MakeVectorVariable, Variable, if_then_else, sqrt
from pydrake.symbolic import max as symbolic_max
from pydrake.systems.framework import BasicVector, Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import SymbolicVectorSystem

from drake_robctl.validation import as_gain_matrix, check_positive

__all__ = ["RobustCompensation", "QuadraticForm"]


class RobustCompensation(Diagram):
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
    :class:`~drake_robctl.controllers.SlidingModeController` (its
    :func:`~drake_robctl.controllers.sliding_mode.robust_gain`), as the symbolic expressions
    :math:`w_i = \rho z_i / \max(\lVert z \rVert, \varepsilon)` (ε > 0) or
    :math:`w_i = \rho z_i / \lVert z \rVert` if :math:`\lVert z \rVert > 0`, else 0 (ε = 0),
    evaluated by Drake in C++ (module docstring: the block's one unread state).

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
        Diagram.__init__(self)
        if int(size) != size or size < 1:
            raise ValueError(f"size must be an integer >= 1, got {size!r}")
        self._rho = check_positive("rho", rho)
        self._epsilon = check_positive("boundary_layer", boundary_layer, allow_zero=True)
        z = MakeVectorVariable(int(size), "z")
        norm = sqrt(sum(zi * zi for zi in z))
        if self._epsilon > 0.0:
            gain = self._rho / symbolic_max(norm, self._epsilon)
        else:   # evaluated lazily: ρ/‖z‖ is not formed at z = 0
            gain = if_then_else(norm > 0.0, self._rho / norm, Expression(0.0))
        law = SymbolicVectorSystem(state=[Variable("s")], input=z, dynamics=[Expression(0.0)],
                                   output=[gain * zi for zi in z])
        builder = DiagramBuilder()
        builder.AddNamedSystem("w_of_z", law)
        builder.ExportInput(law.get_input_port(), "sliding_variable")
        builder.ExportOutput(law.get_output_port(), "robust_acceleration")
        builder.BuildInto(self)

    @property
    def rho(self) -> float:
        """Robust gain ρ."""
        return self._rho

    @property
    def boundary_layer(self) -> float:
        """Boundary-layer width ε (0 = pure switching)."""
        return self._epsilon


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
