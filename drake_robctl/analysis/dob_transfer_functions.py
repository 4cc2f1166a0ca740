"""Transfer functions of the P-D servomechanism with a disturbance observer (document 003, eqs. 7-9).

Gorez & Galardini (1991), the scheme of Fig. 3 (see :mod:`drake_robctl.analysis.dob_sensitivity`
for the equations): with :math:`G = G_s = 1/s` (eq. 5) the nominal tracking and regulation
transfer functions are (eqs. 7-8)

.. math::

    \\hat F_t(s) = \\frac{\\omega_n^2 + 2\\zeta\\omega_n s}{s^2 + 2\\zeta\\omega_n s + \\omega_n^2},
    \\qquad
    \\hat F_r(s) = \\frac{1}{s^2 + 2\\zeta\\omega_n s + \\omega_n^2}\\,\\frac{s}{s + \\omega_r},

and model mismatch multiplies both by :math:`F_c = (s+\\omega_r)(s^2+2\\zeta\\omega_n s+\\omega_n^2)/P_c(s)`
(eq. 9).  :math:`\\hat F_r` maps the *equivalent input disturbance* :math:`u_p` (an
acceleration, :math:`u_p = -\\tau_L/\\hat M`) to :math:`q`.

Transfer functions are returned as :class:`scipy.signal.TransferFunction` objects (continuous,
coefficients in descending powers of ``s``; scipy scales them to a monic denominator; not
reduced: the cancelling factor :math:`s+\\omega_r` of the nominal case is kept unless stated).
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from ..validation import check_positive
from .dob_sensitivity import characteristic_polynomial, servo_polynomial

__all__ = ["nominal_tracking_tf", "nominal_regulation_tf", "tracking_tf", "regulation_tf"]


def _check_servo(omega_n, zeta):
    return check_positive("omega_n", omega_n), check_positive("zeta", zeta)


def _mismatch_denominator(omega_n, zeta, omega_r, delta, beta, gamma):
    """Checked ``omega_n, zeta, omega_r`` and the coefficients of :math:`P_c(s)` (eq. 10)."""
    omega_n, zeta = _check_servo(omega_n, zeta)
    omega_r = check_positive("omega_r", omega_r)
    return omega_n, zeta, omega_r, characteristic_polynomial(zeta, omega_r / omega_n, delta, beta,
                                                             gamma, omega_n=omega_n)


def _pd_polynomial(omega_n: float, zeta: float, acceleration_feedforward: bool) -> np.ndarray:
    """C(s) = 2ζωn s + ωn², plus s² with desired-acceleration feed-forward."""
    if acceleration_feedforward:
        return servo_polynomial(omega_n, zeta)
    return np.array([0.0, 2.0 * zeta * omega_n, omega_n ** 2])


def nominal_tracking_tf(omega_n: float, zeta: float, *,
                        acceleration_feedforward: bool = False) -> signal.TransferFunction:
    """Nominal tracking transfer function :math:`q/q_d` (eq. 7), observer pole cancelled.

    .. math::

        \\hat F_t(s) = \\frac{2\\zeta\\omega_n s + \\omega_n^2}{s^2 + 2\\zeta\\omega_n s + \\omega_n^2}

    With ``acceleration_feedforward`` (the control also adds :math:`\\ddot q_d`) it is 1.

    Raises
    ------
    ValueError
        If ``omega_n`` or ``zeta`` is not > 0.
    """
    omega_n, zeta = _check_servo(omega_n, zeta)
    num = _pd_polynomial(omega_n, zeta, acceleration_feedforward)
    return signal.TransferFunction(np.trim_zeros(num, "f"), servo_polynomial(omega_n, zeta))


def nominal_regulation_tf(omega_n: float, zeta: float,
                          omega_r: float) -> signal.TransferFunction:
    """Nominal regulation transfer function :math:`q/u_p` (eq. 8).

    .. math::

        \\hat F_r(s) = \\frac{s}{(s^2 + 2\\zeta\\omega_n s + \\omega_n^2)(s + \\omega_r)}

    ``u_p`` is the equivalent disturbance at the input in acceleration units,
    :math:`u_p = -\\tau_L/\\hat M`.  The zero at ``s = 0`` is the disturbance rejection.

    Raises
    ------
    ValueError
        If ``omega_n``, ``zeta`` or ``omega_r`` is not > 0.
    """
    omega_n, zeta = _check_servo(omega_n, zeta)
    omega_r = check_positive("omega_r", omega_r)
    den = np.polymul(servo_polynomial(omega_n, zeta), [1.0, omega_r])
    return signal.TransferFunction([1.0, 0.0], den)


def tracking_tf(omega_n: float, zeta: float, omega_r: float, delta: float = 0.0,
                beta: float = 0.0, gamma: float = 0.0, *,
                acceleration_feedforward: bool = False) -> signal.TransferFunction:
    """Tracking transfer function :math:`q/q_d` with model mismatch (eq. 9 times eq. 7).

    .. math::

        F_t(s) = \\frac{(s + \\omega_r)\\,C(s)}{P_c(s)}, \\qquad
        C(s) = 2\\zeta\\omega_n s + \\omega_n^2\\ \\ (+\\,s^2 \\text{ with feed-forward})

    Not reduced: for δ = β = γ = 0 the factor :math:`s+\\omega_r` cancels and this equals
    :func:`nominal_tracking_tf`.

    Raises
    ------
    ValueError
        If ``omega_n``, ``zeta`` or ``omega_r`` is not > 0.
    """
    omega_n, zeta, omega_r, den = _mismatch_denominator(omega_n, zeta, omega_r, delta, beta, gamma)
    num = np.polymul([1.0, omega_r], _pd_polynomial(omega_n, zeta, acceleration_feedforward))
    return signal.TransferFunction(np.trim_zeros(num, "f"), den)


def regulation_tf(omega_n: float, zeta: float, omega_r: float, delta: float = 0.0,
                  beta: float = 0.0, gamma: float = 0.0) -> signal.TransferFunction:
    """Regulation transfer function :math:`q/u_p` with model mismatch (eq. 9 times eq. 8).

    .. math::

        F_r(s) = \\frac{s}{P_c(s)}, \\qquad u_p = -\\tau_L/\\hat M

    The zero at the origin survives any mismatch: a constant load is always rejected.

    Raises
    ------
    ValueError
        If ``omega_n``, ``zeta`` or ``omega_r`` is not > 0.
    """
    *_, den = _mismatch_denominator(omega_n, zeta, omega_r, delta, beta, gamma)
    return signal.TransferFunction([1.0, 0.0], den)
