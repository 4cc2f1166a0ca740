r"""Inside the joint-space controllers of the Puma report (document 001, Figs. 3.2 and 4.2).

:func:`inverse_dynamics_controller_blocks` (Fig. 3.2) and
:func:`sliding_mode_controller_blocks` (Fig. 4.2) draw the controllers from Drake primitives
(``Adder``, ``Gain``, ``MatrixGain`` and Drake's ``InverseDynamics``) plus, for sliding mode,
the two nonlinear blocks of :mod:`drake_robctl.controllers.sliding_mode_blocks`.  They compute
the same laws as the library's leaf systems, and their closed loops give the same trajectories
(the tests check both).  With a ``period`` Ts the law is sampled like a leaf's: a zero-order
hold (``sample_and_hold``) latches u every Ts from the inputs at that instant.  The block
schemes run faster: neither has Python at run time except the logged V(ξ)
(``benchmarks/bench_joint_controllers.py``, variant ``ours_blocks``;
``benchmarks/bench_sampled_loop.py``), so the chapter 4 experiments, sampled every 20 µs,
run the sliding-mode blocks (:func:`~drake_robctl.schemes.joint_space.sliding_mode_loop`,
``realization="blocks"``).

Each returns a :class:`~drake_robctl.schemes.Scheme` of **the controller alone**, as the
report's figures draw it (the subsystem of the loop): its diagram has the controller's ports
(inputs ``estimated_state``, ``desired_state``, ``desired_acceleration``; output
``actuation``, and for sliding mode ``sliding_variable`` and ``lyapunov_value``), no plant and
no scopes.  Close the loop with
:func:`~drake_robctl.schemes.joint_space.joint_control_loop` (``controller=scheme.diagram``).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.primitives import Adder, Gain, MatrixGain, ZeroOrderHold

from ..controllers import (
    QuadraticForm,
    RobustCompensation,
    sliding_mode_lyapunov_matrix,
    validate_model_plant,
)
from ..plants.puma560 import make_puma560_plant
from ..validation import as_gain_matrix, check_positive
from .scheme import Scheme, SchemeAssembly

__all__ = ["inverse_dynamics_controller_blocks", "sliding_mode_controller_blocks",
           "default_inverse_dynamics_controller", "default_sliding_mode_compensation"]


def _outer_loop(scheme: SchemeAssembly, n, kp, kd, extra_inputs: int = 0):
    """ξ = x_d − x (``state_error``), y = q̈_d + [Kp Kd] ξ (+ more terms) (``outer_loop_sum``)."""
    negate = scheme.add("negate_state", Gain(-1.0, 2 * n))
    error = scheme.add("state_error", Adder(2, 2 * n))
    scheme.connect(negate.get_output_port(), error.get_input_port(1))
    pd = scheme.add("pd_gains", MatrixGain(np.hstack([kp, kd])))
    scheme.connect(error.get_output_port(), pd.get_input_port())
    y = scheme.add("outer_loop_sum", Adder(2 + extra_inputs, n))
    scheme.connect(pd.get_output_port(), y.get_input_port(1))
    scheme.builder.ExportInput(error.get_input_port(0), "desired_state")
    scheme.builder.ExportInput(y.get_input_port(0), "desired_acceleration")
    return negate, error, y


def _inner_loop(scheme: SchemeAssembly, model_plant, y, negate, period) -> None:
    """u = M̂(q) y + n̂(q, q̇): Drake's InverseDynamics on the model, then B⁻¹, then (with a
    ``period``) the zero-order hold ``sample_and_hold``."""
    inverse_dynamics = scheme.add("inverse_dynamics", InverseDynamics(model_plant))
    scheme.keep(model_plant)
    scheme.connect(y.get_output_port(), inverse_dynamics.get_input_port_desired_acceleration())
    scheme.builder.ExportInput(inverse_dynamics.get_input_port_estimated_state(), "estimated_state")
    scheme.builder.ConnectInput("estimated_state", negate.get_input_port())
    B = model_plant.MakeActuationMatrix()
    tau = inverse_dynamics.get_output_port_generalized_force()
    if not np.array_equal(B, np.eye(B.shape[0])):
        to_actuation = scheme.add("actuation_map", MatrixGain(np.linalg.inv(B)))
        scheme.connect(tau, to_actuation.get_input_port())
        tau = to_actuation.get_output_port()
    if period is not None:
        hold = scheme.add("sample_and_hold", ZeroOrderHold(check_positive("period", period),
                                                           B.shape[1]))
        scheme.connect(tau, hold.get_input_port())
        tau = hold.get_output_port()
    scheme.builder.ExportOutput(tau, "actuation")


def _build(scheme: SchemeAssembly, model_plant, info: dict) -> Scheme:
    built = scheme.build(info=info)
    # Drake's InverseDynamics does not keep its plant alive; the bare diagram (used as the
    # controller of a loop once the Scheme is dropped) must, too.
    built.diagram._model_plant = model_plant
    return built


def inverse_dynamics_controller_blocks(model_plant, kp, kd, *, period=None) -> Scheme:
    r"""The inverse-dynamics controller drawn as its blocks (document 001, Fig. 3.2).

    .. math::

        \xi = x_d - x, \qquad y = \ddot q_d + [K_p\ K_d]\,\xi, \qquad
        u = \hat M(q)\,y + \hat n(q, \dot q)

    Blocks: ``negate_state`` and ``state_error`` (the Simulink sum x_d − x), ``pd_gains``
    (``MatrixGain`` [Kp Kd]), ``outer_loop_sum`` (+ q̈_d), ``inverse_dynamics`` (Drake's
    ``InverseDynamics`` of the model: one Newton-Euler pass with gravity and joint damping).
    Same law and ports as :class:`~drake_robctl.controllers.InverseDynamicsController`.

    Parameters
    ----------
    model_plant : MultibodyPlant
        Finalized, fully actuated model (kept alive by the scheme and by its diagram).
    kp, kd : float or array_like
        Outer-loop gains (scalar, diagonal or SPD matrix).
    period : float or None
        ``None`` for the continuous law, or the sample period Ts > 0 [s]: u is latched every
        Ts by the zero-order hold ``sample_and_hold`` (its value at t0 is set by the loop's
        bumpless start, :func:`~drake_robctl.schemes.joint_space.initial_context`).

    Returns
    -------
    Scheme
        The controller alone (diagram ``inverse_dynamics_controller``): inputs
        ``estimated_state``, ``desired_state``, ``desired_acceleration``; output ``actuation``.
    """
    n = validate_model_plant(model_plant)
    kp, kd = as_gain_matrix("kp", kp, n), as_gain_matrix("kd", kd, n)
    scheme = SchemeAssembly("inverse_dynamics_controller")
    negate, _, y = _outer_loop(scheme, n, kp, kd)
    _inner_loop(scheme, model_plant, y, negate, period)
    return _build(scheme, model_plant, {"kp": kp, "kd": kd, "period": period})


def sliding_mode_controller_blocks(model_plant, kp, kd, *, rho: float, P=1.0,
                                   boundary_layer: float = 0.0, period=None) -> Scheme:
    r"""The sliding-mode controller drawn as its blocks, robust compensation included (Fig. 4.2).

    .. math::

        \xi = x_d - x,\quad z = D^T Q \xi,\quad
        w = \begin{cases} \rho\, z/\lVert z \rVert & \lVert z \rVert \ge \varepsilon \\
                          \rho\, z/\varepsilon & \lVert z \rVert < \varepsilon \end{cases},\quad
        y = \ddot q_d + [K_p\ K_d]\,\xi + w,\quad u = \hat M(q)\,y + \hat n(q, \dot q)

    Blocks: the inverse-dynamics blocks of :func:`inverse_dynamics_controller_blocks`
    plus ``sliding_variable`` (``MatrixGain`` DᵀQ, Q from
    :func:`~drake_robctl.controllers.sliding_mode_lyapunov_matrix`), ``robust_compensation``
    (:class:`~drake_robctl.controllers.RobustCompensation`, w(z); w = 0 at z = 0 when ε = 0)
    and ``lyapunov_function`` (:class:`~drake_robctl.controllers.QuadraticForm`, V = ξᵀQξ).
    Same law and ports as :class:`~drake_robctl.controllers.SlidingModeController`, also
    sampled (``period``; z and V are then, as there, evaluated at the current inputs).

    Parameters
    ----------
    model_plant, kp, kd
        As :func:`inverse_dynamics_controller_blocks`.
    rho : float
        Robust gain ρ > 0.
    P : float or array_like
        Lyapunov right-hand side (scalar ``p`` = ``p·I``).
    boundary_layer : float
        ε ≥ 0.
    period : float or None
        As :func:`inverse_dynamics_controller_blocks`.

    Returns
    -------
    Scheme
        The controller alone (diagram ``sliding_mode_controller``): inputs
        ``estimated_state``, ``desired_state``, ``desired_acceleration``; outputs
        ``actuation``, ``sliding_variable``, ``lyapunov_value``.
    """
    n = validate_model_plant(model_plant)
    kp, kd = as_gain_matrix("kp", kp, n), as_gain_matrix("kd", kd, n)
    Q = sliding_mode_lyapunov_matrix(kp, kd, as_gain_matrix("P", P, 2 * n))

    scheme = SchemeAssembly("sliding_mode_controller")
    negate, error, y = _outer_loop(scheme, n, kp, kd, extra_inputs=1)
    sliding = scheme.add("sliding_variable", MatrixGain(Q[n:, :]))
    scheme.connect(error.get_output_port(), sliding.get_input_port())
    robust = scheme.add("robust_compensation", RobustCompensation(n, rho, boundary_layer))
    scheme.connect(sliding.get_output_port(), robust.get_input_port())
    scheme.connect(robust.get_output_port(), y.get_input_port(2))
    lyapunov = scheme.add("lyapunov_function", QuadraticForm(Q))
    scheme.connect(error.get_output_port(), lyapunov.get_input_port())
    _inner_loop(scheme, model_plant, y, negate, period)
    scheme.builder.ExportOutput(sliding.get_output_port(), "sliding_variable")
    scheme.builder.ExportOutput(lyapunov.get_output_port(), "lyapunov_value")
    return _build(scheme, model_plant, {"kp": kp, "kd": kd, "rho": rho, "P": P,
                                        "boundary_layer": boundary_layer, "Q": Q,
                                        "period": period})


# ---------------------------------------------------------------------- the report's settings
def default_inverse_dynamics_controller() -> Scheme:
    """Document 001 Fig. 3.2: the inverse-dynamics controller (Kp = 400 I, Kd = 20 I) on the
    nominal Puma model."""
    return inverse_dynamics_controller_blocks(make_puma560_plant(), 400.0, 20.0)


def default_sliding_mode_compensation() -> Scheme:
    """Document 001 Fig. 4.2: the sliding-mode controller (Kp = 400 I, Kd = 20 I, ρ = 1, P = I,
    ε = 1e-5) on the nominal Puma model."""
    return sliding_mode_controller_blocks(make_puma560_plant(), 400.0, 20.0, rho=1.0, P=1.0,
                                          boundary_layer=1e-5)
