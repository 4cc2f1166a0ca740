"""The sampled closed loop of a discrete controller on a continuous robot, linearized at rest.

Document 003, Figs. 7-9: the bank of P-D controllers with disturbance observers
(:class:`~drake_robctl.controllers.decentralized_dob.DecentralizedDOBController`) samples the
continuous Puma at :math:`T_s` and holds its torque until the next sample.  Whether that loop
is stable at :math:`T_s` = 2 ms is the question of Fig. 9.

Everything is derived from the systems the simulation runs, so the analysis cannot drift
away from them:

* the robot: Drake's ``Linearize`` of the simulated ``MultibodyPlant`` at rest at
  :math:`q_0`, its gravity balanced by the actuation, :math:`\\dot x = A x + B\\tau`,
  discretized exactly for a torque held over :math:`T_s` (:func:`zero_order_hold`);
* the controller: Drake's first-order Taylor approximation of the controller system itself
  (its discrete update), :math:`z_{k+1} = A_c z_k + B_c x_k`, torque output
  :math:`y = C_c z` (a held state: no feedthrough).

The only thing written here is how the two are connected (the controller's timing: the
inputs are sampled at :math:`t_k`, and the torque computed then, the ``actuation`` output
after the update, is held over :math:`[t_k, t_{k+1})`):

.. math::

    \\tau_k = C_c z_{k+1} = C_c A_c z_k + C_c B_c x_k, \\qquad
    \\begin{bmatrix} x_{k+1} \\\\ z_{k+1} \\end{bmatrix} =
    \\begin{bmatrix} A_d + B_d C_c B_c & B_d C_c A_c \\\\ B_c & A_c \\end{bmatrix}
    \\begin{bmatrix} x_k \\\\ z_k \\end{bmatrix} .

Controller states that never reach the torque (a held copy of the output, the estimate
logged for the plots, the model velocity of a joint without observer) are left out of the
loop: their modes (0, or 1 for an unused integrator) say nothing about the robot.  For the
bank with observers the loop acts on :math:`[q; \\dot q; v]` (18 states); for P-D alone on
:math:`[q; \\dot q]` (12).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
import scipy.linalg
from pydrake.systems.primitives import FirstOrderTaylorApproximation, Linearize

from ..validation import check_positive

__all__ = ["rest_linearization", "zero_order_hold", "controller_linearization",
           "sampled_loop_matrix", "spectral_radius", "max_stable_period"]


def rest_linearization(plant, q0) -> tuple[np.ndarray, np.ndarray]:
    """Drake's linearization of a continuous ``MultibodyPlant`` at rest at ``q0``.

    The actuation is fixed to the torque that balances gravity at ``q0``
    (:math:`\\tau = -\\tau_g(q_0)`, one actuator per joint), so the rest state is an
    equilibrium: :math:`\\dot x = A x + B\\,\\delta\\tau` on :math:`x = [q - q_0; \\dot q]`.

    Parameters
    ----------
    plant : MultibodyPlant
        Finalized, continuous, one actuator per velocity (actuation = generalized force).
    q0 : array_like
        Configuration.

    Returns
    -------
    A : (2n, 2n) ndarray
    B : (2n, n) ndarray

    Raises
    ------
    ValueError
        If the plant is discrete or its actuation matrix is not the identity.
    """
    if plant.time_step() != 0.0:
        raise ValueError("plant must be continuous (time_step = 0) to be linearized here")
    actuation = plant.MakeActuationMatrix()
    if actuation.shape[0] != actuation.shape[1] or not np.array_equal(
            actuation, np.eye(actuation.shape[0])):
        raise ValueError("plant must have one actuator per joint, in joint order")
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, np.asarray(q0, dtype=float))
    plant.get_actuation_input_port().FixValue(context,
                                              -plant.CalcGravityGeneralizedForces(context))
    lin = Linearize(plant, context, plant.get_actuation_input_port().get_index(),
                    plant.get_state_output_port().get_index())
    return lin.A().copy(), lin.B().copy()


def zero_order_hold(A, B, period: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretization of :math:`\\dot x = Ax + Bu` for an input held over ``period``.

    .. math::

        A_d = e^{AT_s}, \\qquad B_d = \\int_0^{T_s} e^{As}B\\,ds, \\qquad
        \\exp\\left(\\begin{bmatrix} A & B \\\\ 0 & 0 \\end{bmatrix} T_s\\right) =
        \\begin{bmatrix} A_d & B_d \\\\ 0 & I \\end{bmatrix}.
    """
    period = check_positive("period", period)
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    n, m = B.shape
    E = scipy.linalg.expm(np.block([[A, B], [np.zeros((m, n + m))]]) * period)
    return E[:n, :n], E[:n, n:]


def controller_linearization(controller, *, state_input: str = "estimated_state",
                             torque_output: str = "actuation",
                             operating_inputs: Mapping[str, np.ndarray] | None = None):
    """Drake's first-order Taylor approximation of a discrete controller's update.

    Parameters
    ----------
    controller : System
        A discrete system with one periodic update and its state in one group (as
        :class:`~drake_robctl.controllers.decentralized_dob.DecentralizedDOBController`),
        convertible to AutoDiffXd.
    state_input, torque_output : str
        Names of its measured-state input and of its (held) torque output.
    operating_inputs : mapping, optional
        Values of its inputs at the operating point, by port name; the others are 0.

    Returns
    -------
    AffineSystem
        Discrete (``time_period()`` = the controller's period): ``A()``, ``B()`` (with
        respect to ``state_input``), ``C()``, ``D()`` of the torque output.
    """
    context = controller.CreateDefaultContext()
    given = dict(operating_inputs or {})
    for i in range(controller.num_input_ports()):
        port = controller.get_input_port(i)
        port.FixValue(context, np.asarray(given.pop(port.get_name(), np.zeros(port.size())),
                                          dtype=float))
    if given:
        raise ValueError(f"operating_inputs names no input of the controller: {sorted(given)}")
    return FirstOrderTaylorApproximation(
        controller, context, controller.GetInputPort(state_input).get_index(),
        controller.GetOutputPort(torque_output).get_index())


def sampled_loop_matrix(plant_linearization: tuple[np.ndarray, np.ndarray], controller,
                        **kwargs) -> np.ndarray:
    """One-period transition matrix of the sampled loop (see the module docstring).

    Parameters
    ----------
    plant_linearization : (A, B)
        The continuous robot linearized at rest (:func:`rest_linearization`).
    controller : System
        The discrete controller the simulation runs (its period is the sample period).
    **kwargs
        Passed to :func:`controller_linearization`.

    Returns
    -------
    ndarray
        Acting on :math:`[x; z_{used}]`: the robot's state, then the controller states that
        reach the torque, in their order.

    Raises
    ------
    ValueError
        If the controller's torque has direct feedthrough from the measured state (it must
        be held between samples), or the sizes do not match.
    """
    ctl = controller_linearization(controller, **kwargs)
    Ac, Bc, Cc, Dc = ctl.A(), ctl.B(), ctl.C(), ctl.D()
    if np.any(Dc != 0.0):
        raise ValueError("the controller's torque output depends directly on the measured "
                         "state; a sampled-and-held torque is a state of the controller")
    A, B = plant_linearization
    if B.shape[1] != Cc.shape[0] or A.shape[0] != Bc.shape[1]:
        raise ValueError(f"plant linearization {A.shape}/{B.shape} does not match the "
                         f"controller (torque {Cc.shape[0]}, measured state {Bc.shape[1]})")
    Ad, Bd = zero_order_hold(A, B, ctl.time_period())
    reads, held = Cc @ Ac, Cc @ Bc         # torque held over [t_k, t_k+1) from z_k and x_k
    used = _states_reaching(reads, Ac)
    top = np.hstack([Ad + Bd @ held, Bd @ reads[:, used]])
    bottom = np.hstack([Bc[used], Ac[np.ix_(used, used)]])
    return np.vstack([top, bottom])


def _states_reaching(reads: np.ndarray, Ac: np.ndarray) -> np.ndarray:
    """Indices of the controller states the torque depends on, directly or through others."""
    used = np.any(reads != 0.0, axis=0)
    while True:
        more = used | np.any(Ac[used] != 0.0, axis=0)
        if np.array_equal(more, used):
            return np.flatnonzero(used)
        used = more


def spectral_radius(matrix) -> float:
    """Largest eigenvalue modulus (< 1: the sampled loop is stable)."""
    return float(np.abs(np.linalg.eigvals(np.asarray(matrix))).max())


def max_stable_period(spectral_radius_at: Callable[[float], float], *, low: float = 1e-5,
                      high: float = 2e-2) -> float:
    """Largest sample period for which the sampled loop is stable.

    Scans 120 log-spaced periods in [``low``, ``high``] for the first unstable one
    (``spectral_radius_at(period) >= 1``) and bisects to 0.1 % between it and the last stable
    one.  Returns ``high`` if every period is stable and ``nan`` if even ``low`` is unstable.

    Parameters
    ----------
    spectral_radius_at : callable
        ``period -> spectral radius`` of the loop sampled at that period.
    low, high : float
        Scan range (s), 0 < ``low`` < ``high``.
    """
    low = check_positive("low", low)
    high = check_positive("high", high)
    if not high > low:
        raise ValueError(f"high must be > low = {low:g}, got {high!r}")
    grid = np.geomspace(low, high, 120)
    stable = [spectral_radius_at(ts) < 1.0 for ts in grid]
    if not stable[0]:
        return float("nan")
    if all(stable):
        return float(high)
    k = stable.index(False)
    a, b = grid[k - 1], grid[k]
    while b - a > 1e-3 * a:
        mid = 0.5 * (a + b)
        a, b = (mid, b) if spectral_radius_at(mid) < 1.0 else (a, mid)
    return float(a)
