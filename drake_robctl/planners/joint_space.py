"""Joint-space planners with Robotics Toolbox semantics: ``jtraj`` (quintic) and ``lspb``.

Every planner takes the sample times ``t`` as an array (no "int means a number of steps"
variant) and returns a value object with an exact Drake :class:`PiecewisePolynomial`, so the
same trajectory is also a Drake source system (:func:`jtraj_source`, :func:`lspb_joint_source`
or :meth:`JointTrajectory.to_source`).
"""

from __future__ import annotations

import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from drake_robctl.planners.trajectory import JointTrajectory, check_times, polynomial_from_coefficients
from drake_robctl.validation import as_vector, check_finite

__all__ = ["jtraj", "lspb", "lspb_joint", "lspb_polynomial", "jtraj_source", "lspb_joint_source"]


def _quintic_abc(q0, qf, qd0, qd1, T):
    """Coefficients A, B, C of the jtraj quintic in normalised time."""
    dq = qf - q0
    A = 6.0 * dq - 3.0 * (qd1 + qd0) * T
    B = -15.0 * dq + (8.0 * qd0 + 7.0 * qd1) * T
    C = 10.0 * dq - (6.0 * qd0 + 4.0 * qd1) * T
    return A, B, C


def jtraj(q0, qf, t, *, qd0=None, qd1=None) -> JointTrajectory:
    r"""Quintic joint-space trajectory from ``q0`` to ``qf`` (Robotics Toolbox ``jtraj``).

    In normalised time :math:`s = (t - t_0)/T`, :math:`T = t_{N-1} - t_0`, each joint follows

    .. math::

        q(s) = A s^5 + B s^4 + C s^3 + E s + F, \qquad
        \begin{aligned}
        A &= 6(q_f - q_0) - 3(\dot q_1 + \dot q_0)T,\\
        B &= -15(q_f - q_0) + (8\dot q_0 + 7\dot q_1)T,\\
        C &= 10(q_f - q_0) - (6\dot q_0 + 4\dot q_1)T,\\
        E &= \dot q_0 T, \quad F = q_0,
        \end{aligned}

    which meets :math:`q(t_0) = q_0`, :math:`q(t_{N-1}) = q_f`, the boundary velocities
    :math:`\dot q_0, \dot q_1` and zero boundary accelerations.

    Parameters
    ----------
    q0, qf : (n,) array_like
        Start and end configurations.
    t : (N,) array_like
        Strictly increasing sample times, N >= 2; the trajectory spans ``[t[0], t[-1]]``.
    qd0, qd1 : (n,) array_like, optional
        Start and end joint velocities (default zero).

    Returns
    -------
    JointTrajectory
        Samples at ``t`` and the exact quintic as interpolant.  ``q0 == qf`` with zero
        boundary velocities gives a constant trajectory.

    Raises
    ------
    ValueError
        If ``t`` spans zero duration or is not strictly increasing, or a vector has the
        wrong size or holds NaN/inf (the message names the argument).
    """
    t = check_times("t", t)
    q0 = as_vector("q0", q0)
    n = q0.shape[0]
    qf = as_vector("qf", qf, n)
    qd0 = np.zeros(n) if qd0 is None else as_vector("qd0", qd0, n)
    qd1 = np.zeros(n) if qd1 is None else as_vector("qd1", qd1, n)
    T = float(t[-1] - t[0])
    A, B, C = _quintic_abc(q0, qf, qd0, qd1, T)
    E = qd0 * T
    # Exact polynomial in local time tau = t - t0 (s = tau / T).
    coeffs = np.stack([q0, qd0, np.zeros(n), C / T**3, B / T**4, A / T**5], axis=-1)
    pp = polynomial_from_coefficients(np.array([t[0], t[-1]]), coeffs[None])
    # Samples from the closed form (exact at both ends: s = 0 and s = 1 exactly).
    s = (t - t[0]) / T
    s[-1] = 1.0
    S = s[:, None]
    q = ((((A * S + B) * S + C) * S) * S + E) * S + q0
    qd = (((5.0 * A * S + 4.0 * B) * S + 3.0 * C) * S * S + E) / T
    qdd = ((20.0 * A * S + 12.0 * B) * S + 6.0 * C) * S / T**2
    q[0], q[-1] = q0, qf
    return JointTrajectory(t, q, qd, qdd, interpolant=pp)


def _lspb_check(s0: float, s1: float, T: float, v) -> float:
    """Signed cruise velocity of an lspb from s0 to s1 in time T (s0 != s1)."""
    dist = abs(s1 - s0)
    if v is None:
        return 1.5 * (s1 - s0) / T
    v = float(v)
    if not np.isfinite(v) or v <= 0.0:
        raise ValueError(f"v must be a positive cruise speed, got {v!r}")
    low, high = dist / T, 2.0 * dist / T
    if not (low < v <= high):
        raise ValueError(f"v must be in (|s1 - s0|/T, 2|s1 - s0|/T] = ({low:g}, {high:g}] "
                         f"for |s1 - s0| = {dist:g} over T = {T:g} s, got {v:g}")
    return float(np.copysign(v, s1 - s0))


def _lspb_pieces(s0: float, s1: float, T: float, v):
    """Blend time tb and signed acceleration a, cruise velocity V (None for a constant)."""
    if s1 == s0:
        return None
    V = _lspb_check(s0, s1, T, v)
    tb = (s0 - s1 + V * T) / V
    return tb, V / tb, V


def _lspb_eval(s0, s1, T, pieces, tau):
    """Closed-form lspb at local times tau in [0, T]."""
    s = np.full_like(tau, s0)
    sd = np.zeros_like(tau)
    sdd = np.zeros_like(tau)
    if pieces is None:
        return s, sd, sdd
    tb, a, V = pieces
    blend0 = tau <= tb
    blend1 = tau >= T - tb
    cruise = ~(blend0 | blend1)
    tt = tau[blend0]
    s[blend0], sd[blend0], sdd[blend0] = s0 + 0.5 * a * tt**2, a * tt, a
    tt = tau[cruise]
    s[cruise], sd[cruise] = 0.5 * (s1 + s0 - V * T) + V * tt, V
    tt = T - tau[blend1]
    s[blend1], sd[blend1], sdd[blend1] = s1 - 0.5 * a * tt**2, a * tt, -a
    return s, sd, sdd


def lspb_polynomial(s0: float, s1: float, t0: float, tf: float, *, v=None) -> PiecewisePolynomial:
    """The lspb profile of :func:`lspb` on ``[t0, tf]`` as an exact piecewise quadratic (1 x 1)."""
    T = float(tf - t0)
    if not T > 0.0:
        raise ValueError(f"tf must be > t0, got t0 = {t0!r}, tf = {tf!r}")
    pieces = _lspb_pieces(float(s0), float(s1), T, v)
    if pieces is None:
        return PiecewisePolynomial.ZeroOrderHold([t0, tf], np.array([[s0, s0]], dtype=float))
    tb, a, V = pieces
    s_b = s0 + 0.5 * a * tb**2
    if tb < 0.5 * T:
        breaks = [t0, t0 + tb, tf - tb, tf]
        coeffs = [[s0, 0.0, 0.5 * a], [s_b, V, 0.0], [s1 - 0.5 * a * tb**2, V, -0.5 * a]]
    else:  # triangular profile, v = 2|s1 - s0|/T
        breaks = [t0, t0 + tb, tf]
        coeffs = [[s0, 0.0, 0.5 * a], [s_b, a * tb, -0.5 * a]]
    return polynomial_from_coefficients(np.array(breaks), np.array(coeffs)[:, None, :])


def lspb(s0: float, s1: float, t, *, v=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""Trapezoidal velocity profile: linear segment with parabolic blends (RTB ``lspb``).

    With :math:`\tau = t - t_0`, duration :math:`T`, cruise velocity :math:`V` (signed as
    :math:`s_1 - s_0`), blend time :math:`t_b = (s_0 - s_1 + VT)/V` and
    :math:`a = V/t_b`:

    .. math::

        s(\tau) = \begin{cases}
          s_0 + \tfrac12 a\tau^2 & 0 \le \tau \le t_b\\
          \tfrac12(s_0 + s_1 - VT) + V\tau & t_b < \tau < T - t_b\\
          s_1 - \tfrac12 a (T - \tau)^2 & T - t_b \le \tau \le T
        \end{cases}

    Parameters
    ----------
    s0, s1 : float
        Start and end values.
    t : (N,) array_like
        Strictly increasing sample times, N >= 2.
    v : float, optional
        Cruise speed :math:`|V|` in units of ``s`` per second; default
        :math:`1.5|s_1 - s_0|/T` (blends of T/3).  Must lie in
        :math:`(|s_1 - s_0|/T,\ 2|s_1 - s_0|/T]`; the upper bound is the triangular profile.
        Ignored when ``s0 == s1`` (the result is constant).

    Returns
    -------
    s, sd, sdd : (N,) arrays
        Value, velocity and acceleration at ``t``.

    Raises
    ------
    ValueError
        If ``t`` is bad (names ``t``) or ``v`` is outside the valid range (names ``v``).
    """
    t = check_times("t", t)
    s0, s1 = float(s0), float(s1)
    check_finite("s0", s0)
    check_finite("s1", s1)
    T = float(t[-1] - t[0])
    tau = t - t[0]
    tau[-1] = T
    return _lspb_eval(s0, s1, T, _lspb_pieces(s0, s1, T, v), tau)


def lspb_joint(q0, qf, t, *, v=None) -> JointTrajectory:
    """Multi-axis lspb (RTB ``mtraj(@lspb, ...)``): each joint its own trapezoidal profile.

    Parameters
    ----------
    q0, qf : (n,) array_like
        Start and end configurations.
    t : (N,) array_like
        Strictly increasing sample times.
    v : float or (n,) array_like, optional
        Cruise speed of each joint (rad/s), each within the range of :func:`lspb`; default
        :math:`1.5|q_f - q_0|/T` per joint, so all joints blend for T/3 and arrive together.
        Joints with ``q0 == qf`` stay constant (their ``v`` is ignored).

    Returns
    -------
    JointTrajectory
        Samples at ``t`` and the exact piecewise-quadratic interpolant.
    """
    t = check_times("t", t)
    q0 = as_vector("q0", q0)
    n = q0.shape[0]
    qf = as_vector("qf", qf, n)
    vs = [None] * n if v is None else list(as_vector("v", v, n))
    T = float(t[-1] - t[0])
    tau = t - t[0]
    tau[-1] = T
    pieces, cols = [], []
    for j in range(n):
        try:
            pc = _lspb_pieces(q0[j], qf[j], T, vs[j])
        except ValueError as err:
            raise ValueError(f"joint {j}: {err}") from None
        pieces.append(pc)
        cols.append(_lspb_eval(q0[j], qf[j], T, pc, tau))
    q, qd, qdd = (np.stack([c[i] for c in cols], axis=1) for i in range(3))
    # Exact interpolant on the union of all joints' blend breaks.
    rel = {0.0, T}
    for pc in pieces:
        if pc is not None:
            rel.update((pc[0], T - pc[0]))
    rel = np.array(sorted(rel))
    rel = rel[np.concatenate([[True], np.diff(rel) > 1e-12 * T])]
    rel[-1] = T
    starts, mids = rel[:-1], 0.5 * (rel[:-1] + rel[1:])
    coeffs = np.empty((len(starts), n, 3))
    for j in range(n):
        s_a, sd_a, _ = _lspb_eval(q0[j], qf[j], T, pieces[j], starts.copy())
        _, _, sdd_m = _lspb_eval(q0[j], qf[j], T, pieces[j], mids.copy())
        coeffs[:, j] = np.stack([s_a, sd_a, 0.5 * sdd_m], axis=1)
    pp = polynomial_from_coefficients(rel + t[0], coeffs)
    return JointTrajectory(t, q, qd, qdd, interpolant=pp)


def jtraj_source(q0, qf, t, *, qd0=None, qd1=None):
    """:func:`jtraj` as a Drake source system (a
    :class:`~drake_robctl.planners.sources.JointTrajectorySource`)."""
    return jtraj(q0, qf, t, qd0=qd0, qd1=qd1).to_source()


def lspb_joint_source(q0, qf, t, *, v=None):
    """:func:`lspb_joint` as a Drake source system."""
    return lspb_joint(q0, qf, t, v=v).to_source()
