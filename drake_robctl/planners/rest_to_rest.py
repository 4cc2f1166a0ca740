"""A quintic rest-to-rest move of one joint, held before and after (document 003, Fig. 3 runs).

The move that the servomechanism of Gorez & Galardini's Figs. 1-3 makes before the step load
(``dob-siso-step-load``): a single :class:`~pydrake.trajectories.PiecewisePolynomial` that
:class:`~pydrake.systems.primitives.TrajectorySource` differentiates exactly.
"""

from __future__ import annotations

from pydrake.polynomial import Polynomial
from pydrake.trajectories import PiecewisePolynomial

from drake_robctl.validation import check_finite, check_positive

__all__ = ["rest_to_rest_trajectory"]


def rest_to_rest_trajectory(q_start: float, q_end: float, t_start: float, duration: float,
                            t_final: float) -> PiecewisePolynomial:
    """Quintic rest-to-rest move (zero velocity and acceleration at both ends).

    .. math::

        q_d(t) = q_0 + (q_1 - q_0)(10\\tau^3 - 15\\tau^4 + 6\\tau^5),\\quad
        \\tau = (t - t_0)/T \\in [0, 1],

    constant before :math:`t_0` and after :math:`t_0 + T` up to ``t_final``.

    Parameters
    ----------
    q_start, q_end : float
        Start and end positions :math:`q_0, q_1`.
    t_start : float
        Start of the move :math:`t_0` (s), >= 0.
    duration : float
        Duration of the move :math:`T` (s), > 0.
    t_final : float
        End of the trajectory (s), > ``t_start + duration``.

    Returns
    -------
    PiecewisePolynomial
        1x1, on ``[0, t_final]`` (``[t_start, t_final]`` when ``t_start`` is 0).

    Raises
    ------
    ValueError
        If ``t_start`` < 0, ``duration`` <= 0 or ``t_final`` <= ``t_start + duration``.
    """
    check_finite("q_start", q_start)
    check_finite("q_end", q_end)
    t_start = check_positive("t_start", t_start, allow_zero=True)
    duration = check_positive("duration", duration)
    if not t_final > t_start + duration:
        raise ValueError(f"t_final must be > t_start + duration = {t_start + duration:g}, "
                         f"got {t_final!r}")
    d, T = float(q_end) - float(q_start), duration
    move = Polynomial([float(q_start), 0.0, 0.0, 10.0 * d / T ** 3, -15.0 * d / T ** 4,
                       6.0 * d / T ** 5])
    segments, breaks = [move, Polynomial([float(q_end)])], [t_start, t_start + T, t_final]
    if t_start > 0.0:
        segments.insert(0, Polynomial([float(q_start)]))
        breaks.insert(0, 0.0)
    return PiecewisePolynomial(segments, breaks)
