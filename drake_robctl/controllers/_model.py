"""Shared machinery of the joint-space controllers whose belief is a model ``MultibodyPlant``.

A controller in this package does not see the simulated robot: it holds a *separate*,
finalized and fully actuated :class:`~pydrake.multibody.plant.MultibodyPlant` (its model, or
belief), so plant/model mismatch is a one-line choice.  :class:`ModelBasedController` holds
what the three joint-space laws (PD + gravity, inverse dynamics, sliding mode) share:

* validation of the model plant, of the gains and of the sample period;
* the ports ``estimated_state`` (2n), ``desired_state`` (2n), the optional
  ``desired_acceleration`` (n) and ``actuation`` (n);
* the model plant's context, kept in a **cache entry** that depends only on the
  ``estimated_state`` input (as Drake's ``JointStiffnessController`` does), so one system
  serves any number of contexts and the model's kinematics are computed once per new state;
* the continuous (direct feedthrough) and the sampled (zero-order hold: discrete state,
  periodic discrete update, state output port) realisations of the same law;
* the map from generalized forces to the actuation input, ``u = B⁻¹ τ``.

A subclass only implements :meth:`ModelBasedController._calc_generalized_force`.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import MultibodyForces
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from drake_robctl.validation import as_gain_matrix, check_positive

__all__ = ["ModelBasedController", "ModelWorkspace", "validate_model_plant"]


def validate_model_plant(model_plant, name: str = "model_plant") -> int:
    """Check that ``model_plant`` can serve as a joint-space controller's model.

    Parameters
    ----------
    model_plant : pydrake.multibody.plant.MultibodyPlant
        The controller's belief about the robot.
    name : str
        Name used in error messages.

    Returns
    -------
    int
        The number of degrees of freedom ``n = num_positions = num_velocities = num_actuators``.

    Raises
    ------
    ValueError
        If ``model_plant`` is not a ``MultibodyPlant``, is not finalized, or is not fully
        actuated with ``num_positions == num_velocities == num_actuators``, or if its actuation
        matrix is singular.
    """
    if not isinstance(model_plant, MultibodyPlant):
        raise ValueError(f"{name} must be a pydrake MultibodyPlant, got {type(model_plant).__name__}")
    if not model_plant.is_finalized():
        raise ValueError(f"{name} must be finalized (call {name}.Finalize() first)")
    nq, nv, nu = model_plant.num_positions(), model_plant.num_velocities(), model_plant.num_actuators()
    if not (nq == nv == nu) or nq == 0:
        raise ValueError(f"{name} must be fully actuated with num_positions == num_velocities == "
                         f"num_actuators > 0, got {nq}, {nv}, {nu}")
    if not model_plant.IsVelocityEqualToQDot():
        raise ValueError(f"{name} must have generalized velocities equal to q̇ (no quaternion joints)")
    B = model_plant.MakeActuationMatrix()
    if np.linalg.matrix_rank(B) < nv:
        raise ValueError(f"{name} has a singular actuation matrix B (rank {np.linalg.matrix_rank(B)} < {nv})")
    return nq


class ModelWorkspace:
    """Per-context storage of a model-based controller, held in a cache entry.

    Attributes
    ----------
    x : numpy.ndarray
        The ``estimated_state`` ``[q; v]`` (2n) the entry was computed from.
    plant_context : pydrake.systems.framework.Context
        The model plant's context, its state set to ``x``.
    forces : pydrake.multibody.tree.MultibodyForces or None
        The model's force-element contribution at ``x`` (gravity, joint damping, any other
        force element), or ``None`` if the controller does not need it.
    """

    __slots__ = ("_plant", "x", "plant_context", "forces")

    def __init__(self, plant, plant_context, with_forces: bool):
        self._plant = plant
        self.x = np.zeros(plant.num_multibody_states())
        self.plant_context = plant_context
        self.forces = MultibodyForces(plant) if with_forces else None

    def __deepcopy__(self, memo):
        # Context cloning (Diagram.CreateDefaultContext, Context.Clone) deep-copies abstract
        # values; the model plant itself is shared, never copied.
        copy = ModelWorkspace(self._plant, self.plant_context.Clone(), self.forces is not None)
        copy.x = self.x.copy()
        if self.forces is not None:
            self._plant.CalcForceElementsContribution(copy.plant_context, copy.forces)
        return copy


class ModelBasedController(LeafSystem):
    r"""Base of the joint-space controllers whose belief is a model ``MultibodyPlant``.

    Parameters
    ----------
    model_plant : pydrake.multibody.plant.MultibodyPlant
        Finalized, fully actuated model (``num_positions == num_velocities ==
        num_actuators``).  It must outlive this system.
    period : float or None
        ``None`` for a continuous law (``actuation`` is direct feedthrough of the inputs), or
        the sample period ``Ts > 0`` [s] of a sampled law: the law is evaluated at
        ``t = k Ts`` and held (zero-order hold) in an n-vector of discrete state, which the
        ``actuation`` port outputs (so it is not direct feedthrough).  The state starts at zero.
    use_desired_acceleration : bool
        Whether the law reads a ``desired_acceleration`` input port.
    with_force_elements : bool
        Whether the cache entry also computes the model's force-element contribution
        (gravity, joint damping, ...) for ``CalcInverseDynamics``.

    Notes
    -----
    Subclasses implement ``_calc_generalized_force(context, workspace, tau)``, which writes
    the generalized force ``τ`` of the law into ``tau`` (shape (n,)); this base maps it to the
    actuation input, ``u = B⁻¹ τ`` with ``B = model_plant.MakeActuationMatrix()``.
    """

    def __init__(self, model_plant, *, period=None, use_desired_acceleration: bool,
                 with_force_elements: bool):
        LeafSystem.__init__(self)
        n = validate_model_plant(model_plant)
        self._plant = model_plant
        self._n = n
        self._period = None if period is None else check_positive("period", period)
        self._with_forces = bool(with_force_elements)

        B = model_plant.MakeActuationMatrix()
        # The actuation input is in actuator order; τ = B u.  Skip the map when B = I.
        self._B_inv = None if np.array_equal(B, np.eye(n)) else np.linalg.inv(B)

        self._estimated_state_port = self.DeclareVectorInputPort("estimated_state", 2 * n)
        self._desired_state_port = self.DeclareVectorInputPort("desired_state", 2 * n)
        self._desired_acceleration_port = (
            self.DeclareVectorInputPort("desired_acceleration", n) if use_desired_acceleration else None)

        self._workspace_cache = self.DeclareCacheEntry(
            "model_plant_context",
            ValueProducer(allocate=self._allocate_workspace, calc=self._calc_workspace),
            {self._estimated_state_port.ticket()})

        if self._period is None:
            self._actuation_port = self.DeclareVectorOutputPort(
                "actuation", n, self._calc_actuation_output,
                {self.all_input_ports_ticket()})
        else:
            index = self.DeclareDiscreteState(n)
            self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update_actuation)
            self._actuation_port = self.DeclareStateOutputPort("actuation", index)

    # ------------------------------------------------------------------ typed getters
    @property
    def model_plant(self):
        """The model ``MultibodyPlant`` (the controller's belief)."""
        return self._plant

    @property
    def num_dofs(self) -> int:
        """Number of degrees of freedom n."""
        return self._n

    @property
    def period(self):
        """Sample period [s], or ``None`` for a continuous law."""
        return self._period

    def get_input_port_estimated_state(self):
        """Input port ``estimated_state``: ``[q; v]`` (2n)."""
        return self._estimated_state_port

    def get_input_port_desired_state(self):
        """Input port ``desired_state``: ``[q_d; v_d]`` (2n)."""
        return self._desired_state_port

    def get_input_port_desired_acceleration(self):
        """Input port ``desired_acceleration``: ``q̈_d`` (n).

        Raises
        ------
        RuntimeError
            If this law has no desired-acceleration input.
        """
        if self._desired_acceleration_port is None:
            raise RuntimeError(f"{type(self).__name__} has no desired_acceleration input port")
        return self._desired_acceleration_port

    def get_output_port_actuation(self):
        """Output port ``actuation``: the actuation input of the plant, in actuator order (n)."""
        return self._actuation_port

    # ------------------------------------------------------------------ helpers for subclasses
    def _gain(self, name, value):
        return as_gain_matrix(name, value, self._n)

    # ------------------------------------------------------------------ cache entry
    def _allocate_workspace(self):
        return AbstractValue.Make(
            ModelWorkspace(self._plant, self._plant.CreateDefaultContext(), self._with_forces))

    def _calc_workspace(self, context, abstract_value):
        workspace = abstract_value.get_mutable_value()
        workspace.x = x = self._estimated_state_port.Eval(context)
        self._plant.SetPositionsAndVelocities(workspace.plant_context, x)
        if self._with_forces:
            self._plant.CalcForceElementsContribution(workspace.plant_context, workspace.forces)

    # ------------------------------------------------------------------ law evaluation
    def _calc_generalized_force(self, context, workspace: ModelWorkspace, tau: np.ndarray):
        """Write the law's generalized force into ``tau`` (n); ``workspace.x`` is ``[q; v]``."""
        raise NotImplementedError  # pragma: no cover  (abstract)

    def _calc_actuation(self, context, out: np.ndarray):
        workspace = self._workspace_cache.Eval(context)
        if self._B_inv is None:
            self._calc_generalized_force(context, workspace, out)
        else:
            tau = np.empty(self._n)
            self._calc_generalized_force(context, workspace, tau)
            np.matmul(self._B_inv, tau, out=out)

    def _calc_actuation_output(self, context, output: BasicVector):
        self._calc_actuation(context, output.get_mutable_value())

    def _update_actuation(self, context, discrete_state):
        self._calc_actuation(context, discrete_state.get_mutable_vector(0).get_mutable_value())
