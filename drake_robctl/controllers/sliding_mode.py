"""Robust sliding-mode control by Lyapunov redesign (document 001, ch. 4)."""

from __future__ import annotations

import math

import numpy as np
from pydrake.math import RealContinuousLyapunovEquation
from pydrake.multibody.tree import MultibodyForces
from pydrake.systems.framework import BasicVector

from drake_robctl.controllers._model import ModelBasedController, validate_model_plant
from drake_robctl.validation import as_gain_matrix, as_vector, check_positive

__all__ = ["SlidingModeController", "sliding_mode_lyapunov_matrix", "robust_gain", "uncertainty_eta",
           "suggest_rho"]


def robust_gain(z: np.ndarray, rho: float, epsilon: float) -> float:
    r"""The scalar g of the robust term :math:`w = g\,z` of the sliding-mode law.

    .. math::

        g = \begin{cases} \rho / \lVert z \rVert & \lVert z \rVert \ge \varepsilon \\
                          \rho / \varepsilon & \lVert z \rVert < \varepsilon \end{cases}

    and g = 0 for ε = 0 and z = 0 exactly (pure switching has w(0) = 0).

    Parameters
    ----------
    z : numpy.ndarray (n,)
        Sliding variable :math:`z = D^T Q \xi`.
    rho : float
        Robust gain ρ > 0 (not checked here: the callers validate it once).
    epsilon : float
        Boundary-layer width ε ≥ 0.
    """
    norm = math.sqrt(z.dot(z))
    if norm >= epsilon:
        return rho / norm if norm > 0.0 else 0.0   # ε = 0 and z = 0: w = 0
    return rho / epsilon


def sliding_mode_lyapunov_matrix(kp, kd, P) -> np.ndarray:
    r"""Solve the Lyapunov equation of the sliding-mode controller's nominal error dynamics.

    .. math::

        \tilde H^T Q + Q \tilde H = -P, \qquad
        \tilde H = \begin{bmatrix} 0 & I \\ -K_p & -K_d \end{bmatrix}

    with Drake's ``RealContinuousLyapunovEquation``.

    Parameters
    ----------
    kp, kd : numpy.ndarray (n, n)
        Symmetric positive definite gains (so :math:`\tilde H` is Hurwitz).
    P : numpy.ndarray (2n, 2n)
        Symmetric positive definite right-hand side.

    Returns
    -------
    numpy.ndarray (2n, 2n)
        The unique solution Q (symmetric positive definite).

    Raises
    ------
    RuntimeError
        If the residual of the solution is not at round-off level or Q is not SPD.
    """
    n = kp.shape[0]
    H = np.block([[np.zeros((n, n)), np.eye(n)], [-kp, -kd]])
    Q = RealContinuousLyapunovEquation(H, P)
    Q = 0.5 * (Q + Q.T)
    residual = np.abs(H.T @ Q + Q @ H + P).max()
    if residual > 1e-8 * max(1.0, np.abs(P).max(), np.abs(Q).max()):
        raise RuntimeError(f"Lyapunov equation solved with residual {residual:g}")
    if np.linalg.eigvalsh(Q).min() <= 0.0:
        raise RuntimeError("Lyapunov solution Q is not positive definite")
    return Q


class SlidingModeController(ModelBasedController):
    r"""Robust (Lyapunov-redesign) sliding-mode controller on top of inverse dynamics.

    .. pydrake_system::

        name: SlidingModeController
        input_ports:
        - estimated_state
        - desired_state
        - desired_acceleration
        output_ports:
        - actuation
        - sliding_variable
        - lyapunov_value

    The law (document 001, ch. 4) is

    .. math::

        u &= \hat M(q)\, y + \hat n(q, \dot q), \qquad
        y = \ddot q_d + K_d \dot{\tilde q} + K_p \tilde q + w, \\
        \xi &= \begin{bmatrix} \tilde q \\ \dot{\tilde q} \end{bmatrix}, \quad
        \tilde H^T Q + Q \tilde H = -P, \quad
        \tilde H = \begin{bmatrix} 0 & I \\ -K_p & -K_d \end{bmatrix}, \quad
        D = \begin{bmatrix} 0 \\ I \end{bmatrix}, \\
        z &= D^T Q \xi, \qquad
        w = \begin{cases} \rho\, z / \lVert z \rVert & \lVert z \rVert \ge \varepsilon \\
                          \rho\, z / \varepsilon & \lVert z \rVert < \varepsilon \end{cases}

    with :math:`\tilde q = q_d - q`, :math:`\hat M, \hat n` the model's mass matrix and
    Coriolis + joint-damping + gravity terms (one ``CalcInverseDynamics`` pass, as
    :class:`~drake_robctl.controllers.InverseDynamicsController`) and :math:`\varepsilon` the
    boundary layer.  With :math:`\varepsilon = 0` the switching is pure (:math:`w = 0` only at
    :math:`z = 0` exactly) and the torque chatters.  The error obeys
    :math:`\dot\xi = \tilde H \xi + D(\eta - w)`, so :math:`V = \xi^T Q \xi` has
    :math:`\dot V = -\xi^T P \xi + 2 z^T (\eta - w) < 0` outside the boundary layer when
    :math:`\rho \ge \lVert \eta \rVert` along the motion, with
    :math:`\eta = (M^{-1}\hat M - I) y + M^{-1}(\hat n - n)`; see :func:`suggest_rho`.

    ``sliding_variable`` (z, n) and ``lyapunov_value`` (V, 1) are for logging; they are
    evaluated at the current inputs (also for a sampled law).  The actuation input is
    :math:`B^{-1} u`, with :math:`B` the model's actuation matrix.

    Parameters
    ----------
    model_plant : pydrake.multibody.plant.MultibodyPlant
        Finalized, fully actuated model (the controller's belief); must outlive this system.
    kp, kd : float, array_like (n,) or array_like (n, n)
        Outer-loop gains: scalar (``k·I``), vector (diagonal) or SPD matrix.
    rho : float
        Robust gain ρ > 0 [rad/s²], an upper bound of ‖η‖ along the motion.
    P : float, array_like (2n,) or array_like (2n, 2n)
        Right-hand side of the Lyapunov equation: scalar ``p`` means ``p·I_{2n}`` (the report's
        "Z_1" and "Z_10" cases are ``P = 1`` and ``P = 10``), vector diagonal, or SPD matrix.
    boundary_layer : float
        Boundary-layer width ε ≥ 0 on ‖z‖ (0 = pure switching).
    period : float or None
        ``None`` for a continuous law, or the sample period ``Ts > 0`` [s] of a sampled law
        with zero-order hold.

    Raises
    ------
    ValueError
        If ``model_plant`` is not finalized or not fully actuated, ``kp``, ``kd`` or ``P`` is
        not SPD of the right size, ``rho`` is not > 0, ``boundary_layer`` is < 0 or ``period``
        is not > 0.
    """

    def __init__(self, model_plant, kp, kd, *, rho, P=1.0, boundary_layer=0.0, period=None):
        ModelBasedController.__init__(self, model_plant, period=period,
                                      use_desired_acceleration=True, with_force_elements=True,
                                      buffer_blocks=2)
        n = self._n
        self._kp = self._gain("kp", kp)
        self._kd = self._gain("kd", kd)
        self._rho = check_positive("rho", rho)
        self._P = as_gain_matrix("P", P, 2 * n)
        self._epsilon = check_positive("boundary_layer", boundary_layer, allow_zero=True)
        self._Q = sliding_mode_lyapunov_matrix(self._kp, self._kd, self._P)
        self._K_state = np.hstack([self._kp, self._kd])
        self._DtQ = np.ascontiguousarray(self._Q[n:, :])  # z = Dᵀ Q ξ
        # [K_p K_d; Dᵀ Q] ξ = [K_p q̃ + K_d q̃̇; z]: the law's two products of ξ in one.
        self._K_xi = np.vstack([self._K_state, self._DtQ])

        error_tickets = {self._estimated_state_port.ticket(), self._desired_state_port.ticket()}
        self._sliding_variable_port = self.DeclareVectorOutputPort(
            "sliding_variable", n, self._calc_sliding_variable, error_tickets)
        self._lyapunov_value_port = self.DeclareVectorOutputPort(
            "lyapunov_value", 1, self._calc_lyapunov_value, error_tickets)

    # ------------------------------------------------------------------ properties / getters
    @property
    def kp(self) -> np.ndarray:
        """Proportional gain matrix (n, n)."""
        return self._kp.copy()

    @property
    def kd(self) -> np.ndarray:
        """Derivative gain matrix (n, n)."""
        return self._kd.copy()

    @property
    def rho(self) -> float:
        """Robust gain ρ."""
        return self._rho

    @property
    def boundary_layer(self) -> float:
        """Boundary-layer width ε (0 = pure switching)."""
        return self._epsilon

    @property
    def P(self) -> np.ndarray:
        """Right-hand side P (2n, 2n) of the Lyapunov equation."""
        return self._P.copy()

    @property
    def Q(self) -> np.ndarray:
        """Solution Q (2n, 2n) of :math:`\\tilde H^T Q + Q \\tilde H = -P`."""
        return self._Q.copy()

    def get_output_port_sliding_variable(self):
        """Output port ``sliding_variable``: :math:`z = D^T Q \\xi` (n)."""
        return self._sliding_variable_port

    def get_output_port_lyapunov_value(self):
        """Output port ``lyapunov_value``: :math:`V = \\xi^T Q \\xi` (1)."""
        return self._lyapunov_value_port

    # ------------------------------------------------------------------ law
    def robust_term(self, z) -> np.ndarray:
        """The robust acceleration :math:`w(z)` for a sliding variable ``z`` (n)."""
        return self._robust_term(as_vector("z", z, self._n))

    def _robust_term(self, z: np.ndarray) -> np.ndarray:
        return robust_gain(z, self._rho, self._epsilon) * z

    def _calc_generalized_force(self, context, workspace):
        n = self._n
        plant, plant_context, forces = self._plant, workspace.plant_context, workspace.forces
        plant.CalcForceElementsContribution(plant_context, forces)
        xi = self._desired_state_port.Eval(context) - workspace.x
        products = self._K_xi.dot(xi, out=workspace.buffer)      # [K_p q̃ + K_d q̃̇; z]
        y = np.add(self._desired_acceleration_port.Eval(context), products[:n], out=workspace.tau)
        z = products[n:]
        # robust_gain(z, ρ, ε) inlined (one Python frame fewer per evaluation), the same
        # operations: g = ρ/‖z‖ outside the boundary layer, ρ/ε inside, 0 at z = 0 with ε = 0.
        norm = math.sqrt(z.dot(z))
        epsilon = self._epsilon
        if norm >= epsilon:
            if norm > 0.0:
                y += (self._rho / norm) * z
        else:
            y += (self._rho / epsilon) * z
        return plant.CalcInverseDynamics(plant_context, y, forces)

    def _calc_sliding_variable(self, context, output: BasicVector):
        xi = self._desired_state_port.Eval(context) - self._estimated_state_port.Eval(context)
        output.SetFromVector(self._DtQ.dot(xi))

    def _calc_lyapunov_value(self, context, output: BasicVector):
        xi = self._desired_state_port.Eval(context) - self._estimated_state_port.Eval(context)
        output.get_mutable_value()[0] = xi @ self._Q @ xi


# ---------------------------------------------------------------------- choosing rho
class _Dynamics:
    """M(q) and n(q, v) = C v + D v + g(q) (all force elements) of one plant, on one context."""

    def __init__(self, plant, name):
        validate_model_plant(plant, name)
        self.plant = plant
        self.context = plant.CreateDefaultContext()
        self.forces = MultibodyForces(plant)
        self.zero = np.zeros(plant.num_velocities())

    def at(self, q, v):
        self.plant.SetPositions(self.context, q)
        self.plant.SetVelocities(self.context, v)
        self.plant.CalcForceElementsContribution(self.context, self.forces)
        M = self.plant.CalcMassMatrix(self.context)
        n = self.plant.CalcInverseDynamics(self.context, self.zero, self.forces)
        return M, n


def _eta_terms(model, true, q, v):
    """Return (A, b) with η = A y + b: A = M⁻¹M̂ − I, b = M⁻¹(n̂ − n)."""
    M_hat, n_hat = model.at(q, v)
    M, n = true.at(q, v)
    A = np.linalg.solve(M, M_hat) - np.eye(len(q))
    b = np.linalg.solve(M, n_hat - n)
    return A, b


def uncertainty_eta(model_plant, plant, q, v, y) -> np.ndarray:
    r"""The acceleration error η that model mismatch leaves under inverse dynamics.

    With :math:`u = \hat M(q) y + \hat n(q, \dot q)` applied to the robot
    :math:`M \ddot q + n = u`, the acceleration is :math:`\ddot q = y + \eta` with

    .. math::

        \eta = (M^{-1}\hat M - I)\, y + M^{-1} (\hat n - n),

    :math:`n = C \dot q + D \dot q + g` (document 001, ch. 4).

    Parameters
    ----------
    model_plant : pydrake.multibody.plant.MultibodyPlant
        The controller's model (:math:`\hat M, \hat n`).
    plant : pydrake.multibody.plant.MultibodyPlant
        The robot (:math:`M, n`), e.g. the uncertain Puma; same joints as ``model_plant``.
    q, v, y : array_like (n,)
        Configuration, velocity and commanded acceleration.

    Returns
    -------
    numpy.ndarray (n,)
        η.
    """
    model, true = _Dynamics(model_plant, "model_plant"), _Dynamics(plant, "plant")
    n = model_plant.num_velocities()
    if plant.num_velocities() != n:
        raise ValueError(f"plant must have {n} velocities like model_plant, got {plant.num_velocities()}")
    A, b = _eta_terms(model, true, as_vector("q", q, n), as_vector("v", v, n))
    return A @ as_vector("y", y, n) + b


def suggest_rho(model_plant, plant, q_d, v_d, a_d, *, kp, kd, position_error=0.0,
                velocity_error=0.0, num_error_samples=0, margin=1.2, seed=0) -> float:
    r"""Suggest the robust gain ρ of :class:`SlidingModeController` for a trajectory.

    The Lyapunov argument needs :math:`\rho \ge \lVert \eta \rVert` at every state visited,
    where :math:`\eta = (M^{-1}\hat M - I)(y_0 + w) + M^{-1}(\hat n - n)` depends on the robust
    term itself (:math:`\lVert w \rVert \le \rho`).  With
    :math:`\alpha = \lVert M^{-1}\hat M - I \rVert_2 < 1` and
    :math:`\eta_0 = (M^{-1}\hat M - I) y_0 + M^{-1}(\hat n - n)`,
    :math:`y_0 = \ddot q_d + K_d \dot{\tilde q} + K_p \tilde q`, it suffices that

    .. math::

        \rho \ge \frac{\lVert \eta_0 \rVert}{1 - \alpha},

    since then :math:`\lVert \eta \rVert \le \lVert \eta_0 \rVert + \alpha \rho \le \rho`.
    This function evaluates that bound at every sample of the desired trajectory, at zero
    tracking error and, if ``position_error`` / ``velocity_error`` are > 0, at
    ``num_error_samples`` errors drawn uniformly from the box
    :math:`|\tilde q_i| \le e_q`, :math:`|\dot{\tilde q}_i| \le e_v` (state
    :math:`q = q_d - \tilde q`, :math:`\dot q = \dot q_d - \dot{\tilde q}`), and returns
    ``margin`` times the largest value.

    Assumption: the states the closed loop visits are covered by the samples (the
    trajectory, densely sampled, plus the error box); between samples the bound is only as
    good as ``margin``.

    Parameters
    ----------
    model_plant : pydrake.multibody.plant.MultibodyPlant
        The controller's model.
    plant : pydrake.multibody.plant.MultibodyPlant
        The robot the controller will drive (e.g. the uncertain Puma).
    q_d, v_d, a_d : array_like (N, n)
        Desired positions, velocities and accelerations at N samples (e.g. a
        ``JointTrajectory``'s ``q``, ``qd``, ``qdd``).
    kp, kd : float, array_like (n,) or array_like (n, n)
        The controller's outer-loop gains.
    position_error, velocity_error : float
        Half-widths e_q [rad], e_v [rad/s] of the tracking-error box (>= 0).
    num_error_samples : int
        Number of random errors per trajectory sample (>= 0; used when the box is not empty).
    margin : float
        Safety factor >= 1 applied to the bound.
    seed : int
        Seed of the error sampling.

    Returns
    -------
    float
        The suggested ρ [rad/s²].

    Raises
    ------
    ValueError
        If the sizes do not match, a gain is not SPD, ``margin < 1``, or
        :math:`\alpha \ge 1` at some sample (the model is too far from the robot for any
        finite ρ to satisfy the bound).
    """
    model, true = _Dynamics(model_plant, "model_plant"), _Dynamics(plant, "plant")
    n = model_plant.num_velocities()
    if plant.num_velocities() != n:
        raise ValueError(f"plant must have {n} velocities like model_plant, got {plant.num_velocities()}")
    K = np.hstack([as_gain_matrix("kp", kp, n), as_gain_matrix("kd", kd, n)])
    q_d, v_d, a_d = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (q_d, v_d, a_d))
    for name, arr in (("q_d", q_d), ("v_d", v_d), ("a_d", a_d)):
        if arr.shape[1] != n or arr.shape[0] != q_d.shape[0]:
            raise ValueError(f"{name} must have shape ({q_d.shape[0]}, {n}), got {arr.shape}")
    e_q = check_positive("position_error", position_error, allow_zero=True)
    e_v = check_positive("velocity_error", velocity_error, allow_zero=True)
    if int(num_error_samples) != num_error_samples or num_error_samples < 0:
        raise ValueError(f"num_error_samples must be an integer >= 0, got {num_error_samples!r}")
    margin = float(margin)
    if not margin >= 1.0:
        raise ValueError(f"margin must be >= 1, got {margin!r}")

    rng = np.random.default_rng(seed)
    errors = [np.zeros(2 * n)]
    if num_error_samples and (e_q > 0 or e_v > 0):
        box = np.concatenate([np.full(n, e_q), np.full(n, e_v)])
        errors += list(rng.uniform(-1.0, 1.0, size=(int(num_error_samples), 2 * n)) * box)

    bound = 0.0
    for k in range(q_d.shape[0]):
        for xi in errors:
            q, v = q_d[k] - xi[:n], v_d[k] - xi[n:]
            A, b = _eta_terms(model, true, q, v)
            alpha = float(np.linalg.norm(A, 2))
            if alpha >= 1.0:
                raise ValueError(f"model_plant is too far from plant at sample {k}: "
                                 f"||M^-1 M_hat - I|| = {alpha:.3g} >= 1, no finite rho bounds eta")
            eta0 = A @ (a_d[k] + K @ xi) + b
            bound = max(bound, float(np.linalg.norm(eta0)) / (1.0 - alpha))
    return margin * bound
