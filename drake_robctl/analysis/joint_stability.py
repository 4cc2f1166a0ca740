r"""Lyapunov functions and equilibria of the joint-space laws (document 001, chapters 2-4).

* PD + gravity (§2.1, §2.4): :func:`pd_gravity_lyapunov` evaluates
  :math:`V = \tfrac12 \dot q^T M \dot q + \tfrac12 \tilde q^T K_p \tilde q` along logged states,
  :func:`lyapunov_max_increase` measures how much it ever increases; with partial gravity
  compensation the robot settles at :func:`gravity_fixed_point` (§2.5.4).
* Inverse dynamics on a wrong model (§3.3.2): :func:`inverse_dynamics_steady_state_error`,
  the first-order residual error.
* Sliding mode (§4.1): :func:`lyapunov_increase_outside_layer` checks that
  :math:`V = \xi^T Q \xi` decreases outside the boundary layer.
"""

from __future__ import annotations

import numpy as np

from ..controllers import validate_model_plant
from ..validation import as_gain_matrix, as_vector, check_in_range, check_positive

__all__ = ["pd_gravity_lyapunov", "lyapunov_max_increase", "lyapunov_increase_outside_layer",
           "gravity_fixed_point", "inverse_dynamics_steady_state_error"]


def pd_gravity_lyapunov(plant, q, v, q_desired, kp) -> np.ndarray:
    r"""The PD + gravity Lyapunov function along logged states (document 001, §2.1).

    .. math::

        V = \tfrac12 \dot q^T M(q)\, \dot q + \tfrac12 \tilde q^T K_p \tilde q,
        \qquad \dot V = -\dot q^T (D + K_d)\, \dot q \le 0 \ \text{for constant } q_d

    Parameters
    ----------
    plant : MultibodyPlant
        The robot whose mass matrix M(q) is used (the simulated one).
    q, v, q_desired : (N, n) arrays
        Logged positions, velocities and desired positions.
    kp : float or array_like
        The controller's proportional gain.

    Returns
    -------
    (N,) array
        V at each sample (J).
    """
    n = plant.num_positions()
    kp = as_gain_matrix("kp", kp, n)
    context = plant.CreateDefaultContext()
    V = np.empty(len(q))
    for k, (qk, vk, qdk) in enumerate(zip(q, v, q_desired)):
        plant.SetPositions(context, qk)
        e = qdk - qk
        V[k] = 0.5 * vk @ plant.CalcMassMatrix(context) @ vk + 0.5 * e @ kp @ e
    return V


def lyapunov_max_increase(V) -> float:
    r"""Largest step increase of V relative to its first value: :math:`\max_k (V_{k+1} - V_k) / V_0`.

    Negative when V decreases at every step.  NaN for fewer than two samples or V_0 = 0.
    """
    V = np.asarray(V, dtype=float)
    if V.size < 2 or V[0] == 0.0:
        return float("nan")
    return float(np.diff(V).max() / V[0])


def lyapunov_increase_outside_layer(V, z_norm, threshold: float) -> float:
    r"""Largest step increase of V over steps that stay outside a layer, relative to V_0.

    .. math::

        \max \{\, (V_{k+1} - V_k)/V_0 \;:\; \lVert z_k \rVert > \theta,\ \lVert z_{k+1} \rVert > \theta \,\}

    Negative when V decreases at every step outside the layer; NaN if no step is outside.

    Parameters
    ----------
    V : (N,) array
        Lyapunov values ξᵀQξ.
    z_norm : (N,) array
        ‖z‖ at the same samples.
    threshold : float
        Layer width θ ≥ 0 (the boundary layer ε, or the sampled law's switching band).
    """
    V, z_norm = np.asarray(V, dtype=float), np.asarray(z_norm, dtype=float)
    threshold = check_positive("threshold", threshold, allow_zero=True)
    outside = (z_norm[:-1] > threshold) & (z_norm[1:] > threshold)
    if not outside.any() or V[0] == 0.0:
        return float("nan")
    return float(np.diff(V)[outside].max() / V[0])


def gravity_fixed_point(model_plant, q_desired, kp, gravity_compensation: float, *,
                        plant=None) -> np.ndarray:
    r"""Steady-state error of PD + partial gravity compensation (document 001, §2.5.4).

    At rest (q̇ = 0, so no friction) the law :math:`u = \gamma \hat g(q) + K_p \tilde q`
    balances the robot's gravity, :math:`u = g(q)`; with :math:`q = q_d - \tilde q`

    .. math::

        K_p \tilde q = g(q_d - \tilde q) - \gamma\, \hat g(q_d - \tilde q),

    which for a robot equal to its model is :math:`K_p \tilde q = (1 - \gamma)\, g(q_d - \tilde q)`.
    Solved with ``scipy.optimize.fsolve`` from :math:`\tilde q = 0`.

    Parameters
    ----------
    model_plant : MultibodyPlant
        The controller's model (:math:`\hat g`).
    q_desired : array_like (n,)
        Desired (held) configuration.
    kp : float or array_like
        Proportional gain.
    gravity_compensation : float
        Compensated fraction γ in [0, 2].
    plant : MultibodyPlant, optional
        The robot (:math:`g`); default ``model_plant``.

    Returns
    -------
    (n,) array
        q̃ at the fixed point (rad).

    Raises
    ------
    RuntimeError
        If ``fsolve`` does not converge.
    """
    from scipy.optimize import fsolve

    n = validate_model_plant(model_plant)
    q_desired = as_vector("q_desired", q_desired, n)
    kp = as_gain_matrix("kp", kp, n)
    gamma = check_in_range("gravity_compensation", gravity_compensation, 0.0, 2.0)
    robot = model_plant if plant is None else plant
    validate_model_plant(robot, "plant")
    model_context, robot_context = model_plant.CreateDefaultContext(), robot.CreateDefaultContext()

    def holding_torque(system, context, q):                      # g(q) = -τ_g(q)
        system.SetPositions(context, q)
        return -system.CalcGravityGeneralizedForces(context)

    def residual(e):
        q = q_desired - e
        return kp @ e - holding_torque(robot, robot_context, q) + gamma * holding_torque(
            model_plant, model_context, q)

    e, _, ier, message = fsolve(residual, np.zeros(n), xtol=1e-13, full_output=True)
    if ier != 1 and np.abs(residual(e)).max() > 1e-9 * max(1.0, np.abs(kp).max()):
        raise RuntimeError(f"gravity fixed point not found: {message}")
    return e


def inverse_dynamics_steady_state_error(model_plant, plant, q_desired, kp) -> np.ndarray:
    r"""Steady-state error of inverse dynamics with a model mismatch, to first order (§3.3.2).

    At rest on a held :math:`q_d` the robot needs :math:`u = g(q)` and the controller gives
    :math:`u = \hat M(q) K_p \tilde q + \hat g(q)`, so

    .. math::

        \tilde q_\infty \approx K_p^{-1} \hat M(q_d)^{-1} \big(g(q_d) - \hat g(q_d)\big)

    (evaluated at :math:`q_d` instead of :math:`q_d - \tilde q_\infty`).

    Parameters
    ----------
    model_plant, plant : MultibodyPlant
        The controller's model (:math:`\hat M, \hat g`) and the robot (:math:`g`).
    q_desired : array_like (n,)
        Held configuration.
    kp : float or array_like
        Outer-loop proportional gain.

    Returns
    -------
    (n,) array
        The predicted q̃∞ (rad).
    """
    n = plant.num_positions()
    q = np.asarray(q_desired, float)
    model_context, robot_context = model_plant.CreateDefaultContext(), plant.CreateDefaultContext()
    model_plant.SetPositions(model_context, q)
    plant.SetPositions(robot_context, q)
    mismatch = (model_plant.CalcGravityGeneralizedForces(model_context)
                - plant.CalcGravityGeneralizedForces(robot_context))          # g - ĝ
    kp = as_gain_matrix("kp", kp, n)
    return np.linalg.solve(kp, np.linalg.solve(model_plant.CalcMassMatrix(model_context), mismatch))
