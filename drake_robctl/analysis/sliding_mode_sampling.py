r"""What sampling does to the sliding-mode law of document 001, chapter 4.

The report's law :math:`w = \rho\, z / \max(\lVert z \rVert, \varepsilon)` is continuous-time;
the experiments sample it with a zero-order hold of period :math:`T_s`.  Two numbers follow
from the sampling:

* :func:`switching_band`: the change of the sliding variable that one sample of the full
  switching term causes, :math:`\delta z = \rho\,T_s\,\lambda_{max}(Q_{22})`
  (:math:`\Delta\dot{\tilde q} \approx \rho T_s`, :math:`z \approx Q_{21}\tilde q +
  Q_{22}\dot{\tilde q}`).  It is twice the ‖z‖ level at which the switching run chatters, and
  it is the thinnest boundary layer inside which the sampled linear law does not oscillate:
  inside, :math:`w = (\rho/\varepsilon) z` adds the velocity gain
  :math:`\rho Q_{22}/\varepsilon = 1/T_s` (one sample to cancel a velocity error; the ZOH loop
  oscillates above 1/Ts and is unstable above 2/Ts).
* :func:`predicted_error_reduction`: how much the sampled law divides the steady-state error
  that inverse dynamics leaves on a wrong model.

With :math:`K_p = k_p I`, :math:`K_d = k_d I`, :math:`P = p I`, the blocks of Q are scalar:
:math:`Q_{21} = p/(2k_p)`, :math:`Q_{22} = p(1 + 1/k_p)/(2k_d)`; the sliding surface z = 0
is :math:`\dot{\tilde q} = -\tfrac{k_d}{k_p + 1}\tilde q` (time constant
:math:`(k_p + 1)/k_d \approx 20` s for the report's gains, the same for any p).  Sampled,
the relay chatters with :math:`\lVert z \rVert \approx \rho T_s Q_{22}/2` and acts on the
slow part of z like the linear gain :math:`2/(T_s Q_{22})`, which adds the stiffness
:math:`2 Q_{21}/(T_s Q_{22}) = 2k_d/((k_p + 1) T_s)` to :math:`k_p`.  The steady-state error
left by the model mismatch (:math:`-K_p^{-1}\eta` under inverse dynamics) is therefore only
divided by

.. math::

    r = 1 + \frac{\rho\, Q_{21}}{\varepsilon_{eff}\, k_p}, \qquad
    \varepsilon_{eff} = \max(\varepsilon, \rho T_s Q_{22}/2)

(1.25 for :math:`k_p = 400`, :math:`k_d = 20`, :math:`T_s = 1` ms, whatever ρ and p; the
≥ 10× of the continuous law needs :math:`T_s \lesssim` 28 µs).  Since z scales with p,
:math:`w = \rho z/\lVert z\rVert` and a boundary layer proportional to the band are
invariant under P = pI.
"""

from __future__ import annotations

import numpy as np

__all__ = ["switching_band", "predicted_error_reduction"]


def switching_band(rho: float, period: float, Q: np.ndarray) -> float:
    r"""Change of the sliding variable caused by one sample of the switching term.

    .. math::

        \delta z = \rho\, T_s\, \lambda_{max}(Q_{22}), \qquad Q_{22} = D^T Q D

    0 for a continuous law (``period = 0``).

    Parameters
    ----------
    rho : float
        Robust gain ρ (rad/s²).
    period : float
        Sample period T_s (s), 0 for a continuous law.
    Q : (2n, 2n) array
        Solution of the Lyapunov equation
        (:func:`~drake_robctl.controllers.sliding_mode_lyapunov_matrix`).
    """
    n = Q.shape[0] // 2
    return float(rho * period * np.linalg.eigvalsh(Q[n:, n:]).max())


def predicted_error_reduction(kp: float, Q: np.ndarray, rho: float, period: float,
                              boundary_layer: float) -> float:
    r"""Predicted steady-state error of inverse dynamics divided by that of sliding mode.

    .. math::

        r = 1 + \frac{\rho\, Q_{21}}{\varepsilon_{eff}\, k_p}, \qquad
        \varepsilon_{eff} = \max(\varepsilon, \tfrac12 \rho\, T_s Q_{22})

    for scalar gains (``Q21``, ``Q22`` are then multiples of I; their first diagonal entry is
    used).  Infinite (no residual error) for a continuous switching law.

    Parameters
    ----------
    kp : float
        Scalar proportional gain k_p (1/s²).
    Q : (2n, 2n) array
        Lyapunov matrix.
    rho, period : float
        As :func:`switching_band`.
    boundary_layer : float
        ε ≥ 0.
    """
    n = Q.shape[0] // 2
    eps_eff = max(boundary_layer, 0.5 * rho * period * Q[n, n])
    return float("inf") if eps_eff == 0.0 else 1.0 + rho * Q[n, 0] / (eps_eff * kp)
