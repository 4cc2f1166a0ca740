"""Real-time pose of the SPBM payload platform from the LDT leg lengths (document 002, §3.2)."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_robctl.kinematics.stewart import SPBM_GEOMETRY, StewartGeometry, _newton_raphson
from drake_robctl.validation import as_vector, check_positive

__all__ = ["ForwardKinematicsObserver"]


class ForwardKinematicsObserver(LeafSystem):
    """Sampled Newton-Raphson forward kinematics, warm-started from the previous estimate.

    .. pydrake_system::

        name: ForwardKinematicsObserver
        input_ports:
        - leg_lengths
        output_ports:
        - estimated_pose
        - iterations
        - converged

    Every ``period`` seconds the system solves eq. (18),
    :math:`f_i(a) = \\lVert d + Rp_i - b_i\\rVert^2 - l_i^2 = 0`, by the paper's Newton-Raphson
    algorithm (analytic partials of eqs. 24-29, LU solves) starting from the estimate of the
    previous sample, as the IRIS workstation of the SPBM did ("the current guess is based on
    the previous actual pose"):

    .. math:: \\hat a_k = \\mathrm{FK}(l(t_k);\\ \\text{guess } \\hat a_{k-1})

    The estimate, the number of Newton updates and a converged flag (1.0/0.0) are discrete
    state and output through state output ports.  If a solve fails, the previous estimate is
    kept and ``converged`` is 0.

    Parameters
    ----------
    geometry : StewartGeometry
    period : float
        Sample period [s], > 0.
    initial_pose : array_like (6,)
        :math:`\\hat a_0`, the estimate before the first sample and the first guess.
    tol_residual, tol_step : float
        Newton tolerances (see :func:`~drake_robctl.kinematics.stewart.forward_kinematics`).
    max_iter : int
        Newton iteration cap per sample, >= 1.
    """

    def __init__(self, geometry: StewartGeometry = SPBM_GEOMETRY, period: float = 1e-3,
                 initial_pose=(0.0, 0.0, 0.5, 0.0, 0.0, 0.0), *, tol_residual: float = 1e-12,
                 tol_step: float = 1e-12, max_iter: int = 50):
        super().__init__()
        if not isinstance(geometry, StewartGeometry):
            raise ValueError(f"geometry must be a StewartGeometry, got {type(geometry).__name__}")
        self._geometry = geometry
        self._period = check_positive("period", period)
        a0 = as_vector("initial_pose", initial_pose, 6)
        self._tol_residual = check_positive("tol_residual", tol_residual)
        self._tol_step = check_positive("tol_step", tol_step)
        if int(max_iter) < 1:
            raise ValueError(f"max_iter must be >= 1, got {max_iter!r}")
        self._max_iter = int(max_iter)
        self._in = self.DeclareVectorInputPort("leg_lengths", 6)
        self._pose_index = self.DeclareDiscreteState(a0)
        self._iter_index = self.DeclareDiscreteState(1)
        self._conv_index = self.DeclareDiscreteState(np.ones(1))
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        self._pose_out = self.DeclareStateOutputPort("estimated_pose", self._pose_index)
        self._iter_out = self.DeclareStateOutputPort("iterations", self._iter_index)
        self._conv_out = self.DeclareStateOutputPort("converged", self._conv_index)

    @property
    def period(self) -> float:
        return self._period

    def get_input_port_leg_lengths(self):
        return self._in

    def get_output_port_estimated_pose(self):
        return self._pose_out

    def get_output_port_iterations(self):
        return self._iter_out

    def get_output_port_converged(self):
        return self._conv_out

    def set_estimate(self, context, pose) -> None:
        """Set the current estimate (the next sample's guess) in this system's ``context``."""
        context.SetDiscreteState(self._pose_index, as_vector("pose", pose, 6))

    def _update(self, context, discrete_state):
        guess = context.get_discrete_state(self._pose_index).value().copy()
        # the algorithm of forward_kinematics(), without re-validating its arguments
        pose, iterations, converged, _ = _newton_raphson(
            self._in.Eval(context), guess, self._geometry, self._tol_residual, self._tol_step,
            self._max_iter)
        # discrete_state holds the current values on entry: write only what changes
        if converged and iterations:
            discrete_state.get_mutable_value(self._pose_index)[:] = pose
        discrete_state.get_mutable_value(self._iter_index)[0] = iterations
        discrete_state.get_mutable_value(self._conv_index)[0] = float(converged)
