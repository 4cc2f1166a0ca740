"""Reference model and Lyapunov weights of the SPBM joint-space MRAC (document 002, eqs. 48-63).

The tracking errors of the six actuators are asked to follow the decoupled reference model
(eqs. 48-49)

.. math::

    \\ddot q_{ei} + 2\\zeta_i\\omega_i \\dot q_{ei} + \\omega_i^2 q_{ei} = 0, \\qquad
    \\dot z_m = D z_m, \\quad
    D = \\begin{bmatrix} 0_6 & I_6 \\\\ -D_1 & -D_2 \\end{bmatrix},
    \\; D_1 = \\mathrm{diag}(\\omega_i^2),\\; D_2 = \\mathrm{diag}(2\\zeta_i\\omega_i).

The Lyapunov matrix :math:`P = \\begin{bmatrix} P_1 & P_2 \\\\ P_2 & P_3\\end{bmatrix}` solves
eq. (59), :math:`PD + D^TP = -Q`, with :math:`Q = \\mathrm{diag}(2Q_1, 2Q_2)` (eq. 60).  Its
blocks :math:`P_2` and :math:`P_3` weight the adaptation laws (76)-(77).  With the paper's
:math:`\\omega = 10` rad/s, :math:`\\zeta = 0.7`, :math:`Q = 2 I_{12}` this gives
:math:`P_2 = 0.01 I_6` and :math:`P_3 = 0.0721 I_6` (eq. 80).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.math import RealContinuousLyapunovEquation

from drake_robctl.validation import as_gain_matrix, as_vector

__all__ = ["MRACWeights", "reference_model_matrix", "mrac_weights", "mrac_weights_closed_form"]


def _freq_damping(omega, zeta, n):
    w = as_vector("omega", omega, n)
    z = as_vector("zeta", zeta, n)
    if np.any(w <= 0.0):
        raise ValueError(f"omega must be > 0 rad/s, got {w!r}")
    if np.any(z <= 0.0):
        raise ValueError(f"zeta must be > 0 (a Hurwitz reference model), got {z!r}")
    return w, z


def reference_model_matrix(omega=10.0, zeta=0.7, n: int = 6) -> np.ndarray:
    """The ``(2n, 2n)`` reference-model matrix :math:`D` of eq. (49).

    Parameters
    ----------
    omega, zeta : float or array_like (n,)
        Natural frequencies [rad/s] (> 0) and damping ratios (> 0) of eq. (48).
    n : int
        Number of actuators.
    """
    w, z = _freq_damping(omega, zeta, n)
    D = np.zeros((2 * n, 2 * n))
    D[:n, n:] = np.eye(n)
    D[n:, :n] = -np.diag(w**2)
    D[n:, n:] = -np.diag(2.0 * z * w)
    return D


@dataclass(frozen=True)
class MRACWeights:
    """Solution of the Lyapunov equation (59) split into the blocks of eq. (58).

    Attributes
    ----------
    P : ndarray (2n, 2n)
    P1, P2, P3 : ndarray (n, n)
    D : ndarray (2n, 2n)
        The reference-model matrix used.
    Q : ndarray (2n, 2n)
    """

    P: np.ndarray
    P1: np.ndarray
    P2: np.ndarray
    P3: np.ndarray
    D: np.ndarray
    Q: np.ndarray


def mrac_weights(omega=10.0, zeta=0.7, Q=2.0, n: int = 6) -> MRACWeights:
    """Solve :math:`PD + D^T P = -Q` (eq. 59) with Drake's ``RealContinuousLyapunovEquation``.

    .. math:: D^T P + P D + Q = 0

    Parameters
    ----------
    omega, zeta : float or array_like (n,)
        Reference model of eq. (48); the paper uses 10 rad/s and 0.7 (eq. 79).
    Q : float, array_like (2n,) or (2n, 2n)
        Symmetric positive definite weight; the paper uses :math:`2 I_{12}`.
    n : int

    Returns
    -------
    MRACWeights
    """
    D = reference_model_matrix(omega, zeta, n)
    Qm = as_gain_matrix("Q", Q, 2 * n)
    P = np.asarray(RealContinuousLyapunovEquation(D, Qm))
    P = 0.5 * (P + P.T)
    return MRACWeights(P=P, P1=P[:n, :n].copy(), P2=P[:n, n:].copy(), P3=P[n:, n:].copy(),
                       D=D, Q=Qm)


def mrac_weights_closed_form(omega=10.0, zeta=0.7, q1=1.0, q2=1.0, n: int = 6):
    """The paper's closed-form blocks, eqs. (61)-(63), for :math:`Q = \\mathrm{diag}(2Q_1, 2Q_2)`.

    .. math::

        P_1 = Q_1 D_2^{-1} + Q_1 D_1^{-1} D_2 + Q_2 D_2^{-1} D_1, \\quad
        P_2 = Q_1 D_1^{-1}, \\quad
        P_3 = Q_2 D_2^{-1} + Q_1 D_1^{-1} D_2^{-1}

    (valid for diagonal :math:`D_1, D_2, Q_1, Q_2`).

    Returns
    -------
    P1, P2, P3 : ndarray (n, n)
    """
    w, z = _freq_damping(omega, zeta, n)
    Q1 = np.diag(as_vector("q1", q1, n))
    Q2 = np.diag(as_vector("q2", q2, n))
    D1 = np.diag(w**2)
    D2 = np.diag(2.0 * z * w)
    D1i, D2i = np.linalg.inv(D1), np.linalg.inv(D2)
    P1 = Q1 @ D2i + Q1 @ D1i @ D2 + Q2 @ D2i @ D1
    P2 = Q1 @ D1i
    P3 = Q2 @ D2i + Q1 @ D1i @ D2i
    return P1, P2, P3
