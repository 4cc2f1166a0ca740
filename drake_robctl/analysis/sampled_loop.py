"""The sampled closed loop of discrete controller blocks on a continuous robot, linearized at rest.

Document 003, Figs. 7-9: the bank of P-D controllers
(:class:`~drake_robctl.controllers.discrete_pd_bank.DiscretePDBank`, period :math:`T_s`) and
the bank of disturbance observers
(:class:`~drake_robctl.observers.DiscreteDisturbanceObserver`, period :math:`T_o`) sample the
continuous Puma and hold their outputs until their next sample.  Whether that loop is stable
at 2 ms (the observers only, as in the paper, or everything) is the question of Fig. 9.

Everything is derived from the systems the simulation runs, so the analysis cannot drift
away from them (:func:`lifted_loop_matrix`):

* the robot: Drake's ``Linearize`` of the simulated ``MultibodyPlant`` at rest at
  :math:`q_0`, its gravity balanced by the actuation, :math:`\\dot x = A x + B\\tau`,
  discretized exactly for a torque held over each interval (:func:`zero_order_hold`);
* every discrete block: Drake's first-order Taylor approximation of the block itself (its
  discrete update and outputs), :math:`z_i^+ = A_i z_i + \\sum_p B_{i,p} u_{i,p}`,
  :math:`y_i = C_i z_i + \\sum_p D_{i,p} u_{i,p}`;
* the stateless blocks between them (the final control element :math:`\\hat M`, the
  actuation Adder, feed-forwards of exogenous signals): their own linearizations' feedthrough;
* the wiring: the diagram's own ``connection_map``.

What is written here is only Drake's timing: at an event time the blocks due to update all
update from the pre-update state, then the plant flows under the held torque until the next
event.  Over one hyper-period (the least common multiple of the periods) these compose into
one transition matrix, whose spectral radius is < 1 iff the sampled loop is stable.  For one
rate this is the usual one-period matrix; at :math:`T_s` = 1 ms the P-D bank with observers
acts on :math:`[q; \\dot q; a; v; r]` (30 states; the held copies add poles at 0).
"""

from __future__ import annotations

import functools
import math
import warnings
from collections.abc import Callable
from fractions import Fraction

import numpy as np
import scipy.linalg
from pydrake.systems.framework import (
    InputPortIndex,
    OutputPortIndex,
    OutputPortSelection,
)
from pydrake.systems.primitives import FirstOrderTaylorApproximation, Linearize

from ..validation import check_positive

__all__ = ["rest_linearization", "zero_order_hold", "lifted_loop_matrix", "spectral_radius",
           "max_stable_period"]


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


# ----------------------------------------------------------------------------------------------
# Multirate: the lifted map of a whole scheme over its hyper-period
# ----------------------------------------------------------------------------------------------

def _rate_multiples(periods) -> list[int]:
    """Each period as an integer multiple of a common base (the rates must be commensurate:
    ratios of small integers, to 1e-9)."""
    base = min(periods)
    ratios = [Fraction(p / base).limit_denominator(_MAX_RATE_DENOMINATOR) for p in periods]
    for p, r in zip(periods, ratios):
        if abs(float(r) * base - p) > 1e-9 * p:
            raise ValueError(f"sample periods {sorted(periods)} are not commensurate (ratio of "
                             f"integers up to {_MAX_RATE_DENOMINATOR})")
    den = functools.reduce(math.lcm, (r.denominator for r in ratios))
    return [int(r * den) for r in ratios]


#: Largest denominator of a ratio of two sample periods in :func:`lifted_loop_matrix`.
_MAX_RATE_DENOMINATOR = 64


class _SchemeLinearization:
    """Every block of a flat diagram linearized at the operating point of ``root_context``."""

    def __init__(self, diagram, plant, plant_linearization, root_context, replace):
        self.diagram, self.plant, self.root = diagram, plant, root_context
        self.A, self.B = plant_linearization
        self.connections = diagram.connection_map()
        self.replace = replace
        self.discrete, offset = [], self.A.shape[0]
        self.columns = {}
        for system in diagram.GetSystems():
            if system is plant:
                continue
            if system.num_continuous_states():
                raise ValueError(f"block {system.get_name()!r} has continuous state; only the "
                                 "plant may be continuous here")
            if system.num_discrete_state_groups():
                if system.num_discrete_state_groups() != 1:
                    raise ValueError(f"block {system.get_name()!r} must have one discrete group")
                size = system.CreateDefaultContext().get_discrete_state_vector().size()
                self.columns[system] = slice(offset, offset + size)
                offset += size
                self.discrete.append(system)
        self.size = offset
        self._lin, self._out = {}, {}

    def linearization(self, system, input_index, output_index):
        """Drake's first-order Taylor approximation of ``system`` (possibly resampled).

        With respect to input ``input_index`` (``None``: only ``A``/``C`` are wanted; input 0
        is used, as pydrake 1.x crashes on ``kNoInput`` for some systems).
        """
        key = (system, input_index, output_index)
        if key not in self._lin:
            own = self.replace(system) if system in self.columns else system
            context = own.CreateDefaultContext()
            source = system.GetMyContextFromRoot(self.root)
            for i in range(system.num_input_ports()):
                port = system.get_input_port(i)
                if port.HasValue(source):
                    own.get_input_port(i).FixValue(context, port.Eval(source))
            if system.num_discrete_state_groups():
                context.SetDiscreteState(source.get_discrete_state_vector().CopyToVector())
            self._lin[key] = FirstOrderTaylorApproximation(
                own, context, InputPortIndex(0 if input_index is None else int(input_index)),
                OutputPortSelection.kNoOutput if output_index is None
                else OutputPortIndex(int(output_index)))
        return self._lin[key]

    def input_row(self, system, index) -> np.ndarray:
        """The input port's deviation as a linear map of the loop state."""
        upstream = self.connections.get((system, InputPortIndex(index)))
        if upstream is None:
            return np.zeros((system.get_input_port(index).size(), self.size))
        return self.output_row(*upstream)

    def output_row(self, system, index) -> np.ndarray:
        key = (system, int(index))
        if key in self._out:
            return self._out[key]
        port = system.get_output_port(int(index))
        row = np.zeros((port.size(), self.size))
        if system is self.plant:
            if port.get_index() != self.plant.get_state_output_port().get_index():
                raise ValueError(f"plant output {port.get_name()!r} is not supported here")
            row[:, :self.A.shape[0]] = np.eye(self.A.shape[0])
        else:
            if system in self.columns:
                row[:, self.columns[system]] = self.linearization(system, None, index).C()
            for i in range(system.num_input_ports()):
                upstream = self.input_row(system, i)
                if np.any(upstream):
                    row += self.linearization(system, i, index).D() @ upstream
        self._out[key] = row
        return row

    def jump(self, updating) -> np.ndarray:
        """Simultaneous discrete updates of the blocks ``updating`` (Drake: all from the
        pre-update state)."""
        J = np.eye(self.size)
        for system in updating:
            cols = self.columns[system]
            rows = np.zeros((cols.stop - cols.start, self.size))
            rows[:, cols] = self.linearization(system, None, None).A()
            for i in range(system.num_input_ports()):
                upstream = self.input_row(system, i)
                if np.any(upstream):
                    rows += self.linearization(system, i, None).B() @ upstream
            J[cols] = rows
        return J

    def flow(self, duration: float) -> np.ndarray:
        """The plant over ``duration`` under the held actuation, the blocks' state frozen."""
        n = self.A.shape[0]
        tau = self.input_row(self.plant, self.plant.get_actuation_input_port().get_index())
        if np.any(tau[:, :n]):
            raise ValueError("the plant's actuation depends directly on its state; a sampled "
                             "and held torque must be a state of the controller")
        for i in range(self.plant.num_input_ports()):
            if (i != self.plant.get_actuation_input_port().get_index()
                    and np.any(self.input_row(self.plant, i))):
                raise ValueError(f"plant input {self.plant.get_input_port(i).get_name()!r} "
                                 "depends on the loop state; only the actuation may")
        Ad, Bd = zero_order_hold(self.A, self.B, duration)
        F = np.eye(self.size)
        F[:n] = Bd @ tau
        F[:n, :n] += Ad
        return F


def lifted_loop_matrix(scheme, q0, *, period_scale: float = 1.0) -> np.ndarray:
    """Transition matrix of a sampled scheme over one hyper-period, from its own blocks.

    The scheme's diagram is read as it is wired (``Diagram.connection_map``): its continuous
    plant is Drake's linearization at rest at ``q0`` (:func:`rest_linearization`), every
    discrete block is Drake's first-order Taylor approximation of itself at the operating
    point of the scheme's initial context (all its inputs as evaluated there), and the
    stateless blocks between them (gains, adders, feed-forwards of exogenous signals)
    contribute their own linearizations' feedthrough.  On the loop state
    :math:`X = [x; z_1; z_2; \\dots]` (the plant's, then each discrete block's state), one
    event time :math:`t_e` at which the blocks :math:`S_e` update and the next
    :math:`t_{e+1}` give

    .. math::

        X(t_{e+1}) = F(t_{e+1} - t_e)\\, J_{S_e}\\, X(t_e), \\qquad
        \\Phi = \\prod_e F_e J_{S_e} \\ \\text{over one hyper-period } H = \\mathrm{lcm}(T_i),

    with :math:`J_S` the simultaneous update of the blocks in :math:`S` (each from the
    pre-update state, as Drake does) and :math:`F(h)` the exact zero-order-hold flow of the
    plant under the held torque.  Its spectral radius per hyper-period is < 1 iff the
    sampled loop is stable.

    Parameters
    ----------
    scheme : Scheme
        A flat diagram with one continuous plant (``scheme.plant``) whose actuation is
        driven, through stateless blocks, by discrete blocks with one periodic update each.
    q0 : array_like
        Rest configuration of the linearization.
    period_scale : float, optional
        Resample every discrete block at ``period_scale`` times its period (their
        ``with_period``), keeping the ratios of the rates.

    Returns
    -------
    ndarray
        :math:`\\Phi`, acting on :math:`X`.
    """
    period_scale = check_positive("period_scale", period_scale)
    root = scheme.create_context()
    plant = scheme.plant

    def replace(system):
        if period_scale == 1.0:
            return system
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return system.with_period(
                period_scale * system.GetUniquePeriodicDiscreteUpdateAttribute().period_sec())

    lin = _SchemeLinearization(scheme.diagram, plant, rest_linearization(plant, q0), root,
                               replace)
    timing = {}
    for system in lin.discrete:
        attribute = system.GetUniquePeriodicDiscreteUpdateAttribute()
        if attribute is None:
            raise ValueError(f"block {system.get_name()!r} has no unique periodic update")
        timing[system] = (period_scale * attribute.period_sec(),
                          period_scale * attribute.offset_sec())
    if not timing:
        raise ValueError("the scheme has no discrete block")
    systems = list(timing)
    multiples = _rate_multiples([timing[system][0] for system in systems])
    base = timing[systems[0]][0] / multiples[0]  # the common base period
    hyper = math.lcm(*multiples)
    events: dict[int, list] = {}
    for system, multiple in zip(systems, multiples):
        offset = timing[system][1] / base
        if abs(offset - round(offset)) > 1e-9 * max(1.0, offset):
            raise ValueError(f"block {system.get_name()!r}: offset not a multiple of the base "
                             "period")
        for tick in range(round(offset), hyper, multiple):
            events.setdefault(tick, []).append(system)
    ticks = sorted(events)
    phi = np.eye(lin.size)
    for k, tick in enumerate(ticks):
        end = ticks[k + 1] if k + 1 < len(ticks) else hyper + ticks[0]
        phi = lin.flow((end - tick) * base) @ lin.jump(events[tick]) @ phi
    return phi
