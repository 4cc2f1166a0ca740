"""The one base of every controller whose belief is a model ``MultibodyPlant``.

A controller in this package does not see the simulated robot: it holds a *separate*,
finalized and fully actuated :class:`~pydrake.multibody.plant.MultibodyPlant` (its model, or
belief), so plant/model mismatch is a one-line choice.  :class:`ModelBasedController` holds
what every such law shares, in joint space (PD + gravity, inverse dynamics, sliding mode,
document 001 ch. 2-4) and in the workspace (workspace PD + gravity and inverse dynamics,
ch. 5):

* validation of the model plant and of the sample period;
* the ports ``estimated_state`` (2n), the law's desired inputs (joint space:
  ``desired_state`` (2n) and the optional ``desired_acceleration`` (n); a workspace law
  declares its own, e.g. ``desired_pose``), ``actuation`` (n) and any further outputs the
  same evaluation of the law produces (e.g. ``pose_error``);
* the model plant's context, kept in a **cache entry** of each context (never on the
  system), so one system serves any number of contexts; see "Evaluation cost" below;
* the continuous (direct feedthrough) and the sampled (zero-order hold: discrete state,
  periodic discrete update, state output ports) realisations of the same law, with one rule
  for the first sample (below);
* the map from generalized forces to the actuation input, ``u = B⁻¹ τ``.

A subclass implements :meth:`ModelBasedController._calc_generalized_force` (a law whose only
output is ``actuation``) or :meth:`ModelBasedController._calc_law` (a law with more outputs).

First sample of a sampled law
-----------------------------
The held outputs start at the law's value at the initial state (a bumpless start): the law
is evaluated by an initialization event when the simulator initializes (``t = t0``, before
any logger publishes), and then at every ``t = k Ts``.  A context that has seen neither (a
fresh ``CreateDefaultContext()``) holds zero.

Evaluation cost
---------------
A Python law pays for the callback from C++ into Python (a few µs: GIL, argument casts,
the interpreter) and for every call from Python into pydrake or numpy (≈ 0.3-1 µs each),
far more than for the arithmetic of a 6-joint law (``benchmarks/bench_joint_controllers.py``
measures it).  So one evaluation of ``actuation`` is exactly **one** Python callback, the
output's own calc, with the fewest pydrake calls the law allows (PD + gravity: read the two
inputs, set the model state, ``CalcGravityGeneralizedForces``, write the output; inverse
dynamics adds ``CalcForceElementsContribution`` and ``CalcInverseDynamics``):

* The cache entry is per-context **scratch storage** (Drake's idiom for it, as in
  ``LeafSystem``'s own scratch or a SceneGraph context held by a wrapper system:
  ``ValueProducer.NoopCalc`` with prerequisite ``{nothing_ticket()}``).  Its value, a
  :class:`ModelWorkspace`, is allocated once per context and never invalidated, so reading
  it runs no Python calc.  The model state is written into it at the start of every
  evaluation of the law, from the ``estimated_state`` input; the cache of the output ports
  (prerequisites: all inputs) is what keeps the law from being re-evaluated when no input
  changed, so the scratch can never be stale when it is read.  (A cache entry that
  *depends on* ``estimated_state`` would need a second Python callback per new state, its
  own calc, which costs more than the evaluation it saves.)
* Vectors the law assembles live in the workspace too (``buffer``, ``tau``): nothing is
  allocated per evaluation except the vectors pydrake returns.
* A law with several outputs writes them all, ``[τ; ...]``, into ``buffer`` in one
  evaluation; each continuous output port evaluates the law (cached by Drake on all inputs),
  and a sampled law stores each in its own discrete-state group.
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
    """Check that ``model_plant`` can serve as a controller's model (its belief).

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

    Parameters
    ----------
    plant : pydrake.multibody.plant.MultibodyPlant
        The model plant (shared, never copied).
    plant_context : pydrake.systems.framework.Context
        A context of ``plant`` owned by this workspace.
    with_forces : bool
        Whether to hold a ``MultibodyForces`` of ``plant``.
    buffer_size : int
        Size of the scratch vector ``buffer`` (0: none needed).

    Attributes
    ----------
    x : numpy.ndarray
        The ``estimated_state`` ``[q; v]`` (2n) the model state was last set to.
    plant_context : pydrake.systems.framework.Context
        The model plant's context, its state set to ``x``.
    forces : pydrake.multibody.tree.MultibodyForces or None
        The model's force-element contribution at ``x`` (gravity, joint damping, any other
        force element) once the law has computed it, or ``None`` if the controller does not
        need it.
    buffer : numpy.ndarray
        Scratch vector (``buffer_size``) in which a law stacks its operands.
    tau : numpy.ndarray
        Scratch vector (n) for the generalized force τ.
    u : numpy.ndarray
        Scratch vector (n) for the actuation input ``B⁻¹ τ`` when ``B ≠ I``.
    """

    __slots__ = ("_plant", "x", "plant_context", "forces", "buffer", "tau", "u")

    def __init__(self, plant, plant_context, with_forces: bool, buffer_size: int = 0):
        self._plant = plant
        self.x = np.zeros(plant.num_multibody_states())
        self.plant_context = plant_context
        self.forces = MultibodyForces(plant) if with_forces else None
        self.buffer = np.zeros(buffer_size)
        self.tau = np.zeros(plant.num_velocities())
        self.u = np.zeros(plant.num_velocities())

    def __deepcopy__(self, memo):
        # Context cloning (Diagram.CreateDefaultContext, Context.Clone) deep-copies abstract
        # values; the model plant itself is shared, never copied.
        copy = ModelWorkspace(self._plant, self.plant_context.Clone(), self.forces is not None,
                              self.buffer.size)
        copy.x = self.x.copy()
        if self.forces is not None:
            self._plant.CalcForceElementsContribution(copy.plant_context, copy.forces)
        return copy


class ModelBasedController(LeafSystem):
    r"""Base of every controller whose belief is a model ``MultibodyPlant``.

    Parameters
    ----------
    model_plant : pydrake.multibody.plant.MultibodyPlant
        Finalized, fully actuated model (``num_positions == num_velocities ==
        num_actuators``).  It must outlive this system.
    period : float or None
        ``None`` for a continuous law (the outputs are direct feedthrough of the inputs), or
        the sample period ``Ts > 0`` [s] of a sampled law: the law is evaluated at the
        simulator's initialization and at ``t = k Ts`` and held (zero-order hold) in discrete
        state, which the output ports output (so they are not direct feedthrough); see the
        module docstring, "First sample of a sampled law".
    use_desired_acceleration : bool
        Whether a joint-space law reads a ``desired_acceleration`` input port (n).
    with_force_elements : bool
        Whether the workspace holds a ``MultibodyForces`` for the model's force-element
        contribution (gravity, joint damping, ...), for ``CalcInverseDynamics``.
    buffer_blocks : int
        Size of the workspace's scratch vector ``buffer``, in blocks of n (0: none).
    desired_inputs : sequence of (str, int or AbstractValue), optional
        The law's desired inputs after ``estimated_state``, in port order: a vector size or
        an abstract model value each.  Default (joint space): ``desired_state`` (2n) and, with
        ``use_desired_acceleration``, ``desired_acceleration`` (n).
    outputs : sequence of (str, int)
        Outputs after ``actuation`` that the same evaluation of the law produces, in port
        order, with their sizes; such a law implements :meth:`_calc_law`.
    buffer_size : int, optional
        Size of ``buffer`` in entries (overrides ``buffer_blocks``); a law with ``outputs``
        needs at least ``n + sum(sizes)``.

    Notes
    -----
    Subclasses implement ``_calc_generalized_force(context, workspace)``, which returns the
    generalized force ``τ`` of the law (shape (n,); it may be ``workspace.tau`` or an array
    pydrake returned), or, with ``outputs``, ``_calc_law(context, workspace)``, which
    returns ``[τ; outputs...]`` (usually ``workspace.buffer``).  When either is called, the
    model state in ``workspace.plant_context`` is already set to ``workspace.x``, the
    ``estimated_state`` input.  This base maps τ to the actuation input, ``u = B⁻¹ τ`` with
    ``B = model_plant.MakeActuationMatrix()``.
    """

    def __init__(self, model_plant, *, period=None, use_desired_acceleration: bool = False,
                 with_force_elements: bool, buffer_blocks: int = 0, desired_inputs=None,
                 outputs=(), buffer_size: int | None = None):
        LeafSystem.__init__(self)
        n = validate_model_plant(model_plant)
        self._plant = model_plant
        self._n = n
        self._period = None if period is None else check_positive("period", period)
        self._with_forces = bool(with_force_elements)
        self._buffer_size = int(buffer_blocks) * n if buffer_size is None else int(buffer_size)
        outputs = (("actuation", n),) + tuple((str(name), int(size)) for name, size in outputs)
        if len(outputs) > 1 and self._buffer_size < sum(size for _, size in outputs):
            raise ValueError(f"buffer_size must be >= {sum(size for _, size in outputs)} for the "
                             f"outputs {[name for name, _ in outputs]}, got {self._buffer_size}")

        B = model_plant.MakeActuationMatrix()
        # The actuation input is in actuator order; τ = B u.  Skip the map when B = I.
        self._B_inv = None if np.array_equal(B, np.eye(n)) else np.linalg.inv(B)

        self._estimated_state_port = self.DeclareVectorInputPort("estimated_state", 2 * n)
        if desired_inputs is None:
            desired_inputs = (("desired_state", 2 * n),) + (
                (("desired_acceleration", n),) if use_desired_acceleration else ())
        self._desired_ports = {}
        for name, model in desired_inputs:
            self._desired_ports[name] = (
                self.DeclareAbstractInputPort(name, model) if isinstance(model, AbstractValue)
                else self.DeclareVectorInputPort(name, int(model)))
        self._desired_state_port = self._desired_ports.get("desired_state")
        self._desired_acceleration_port = self._desired_ports.get("desired_acceleration")

        # Per-context scratch storage (see the module docstring): allocated once per context,
        # never recomputed; the law writes the model state into it on every evaluation.
        self._workspace_cache = self.DeclareCacheEntry(
            "model_plant_context",
            ValueProducer(allocate=self._allocate_workspace, calc=ValueProducer.NoopCalc),
            {self.nothing_ticket()})

        self._declare_outputs(outputs)

    def _declare_outputs(self, outputs) -> None:
        """The output ports ``outputs`` ((name, size), actuation first) of either realisation."""
        self._slices = []
        start = 0
        for _, size in outputs:
            self._slices.append(slice(start, start + size))
            start += size
        self._output_ports = {}
        if self._period is None:
            inputs = {self.all_input_ports_ticket()}
            for (name, size), part in zip(outputs, self._slices):
                calc = self._actuation_calc() if len(outputs) == 1 else self._output_slice(part)
                self._output_ports[name] = self.DeclareVectorOutputPort(name, size, calc, inputs)
        else:
            groups = [self.DeclareDiscreteState(size) for _, size in outputs]
            update = self._update_outputs if len(outputs) > 1 else self._single_update()
            self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, update)
            # The first sample: the held outputs are the law's value from the start (module
            # docstring), evaluated when the simulator initializes, before any logger publishes.
            self.DeclareInitializationDiscreteUpdateEvent(update)
            for (name, _), group in zip(outputs, groups):
                self._output_ports[name] = self.DeclareStateOutputPort(name, group)
        self._actuation_port = self._output_ports["actuation"]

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
        """Input port ``desired_state``: ``[q_d; v_d]`` (2n) of a joint-space law.

        Raises
        ------
        RuntimeError
            If this law has no desired-state input (a workspace law).
        """
        return self._desired_input("desired_state")

    def get_input_port_desired_acceleration(self):
        """Input port ``desired_acceleration``: ``q̈_d`` (n).

        Raises
        ------
        RuntimeError
            If this law has no desired-acceleration input.
        """
        return self._desired_input("desired_acceleration")

    def get_output_port_actuation(self):
        """Output port ``actuation``: the actuation input of the plant, in actuator order (n)."""
        return self._actuation_port

    # ------------------------------------------------------------------ helpers for subclasses
    def _gain(self, name, value):
        return as_gain_matrix(name, value, self._n)

    def _desired_input(self, name: str, hint: str = ""):
        port = self._desired_ports.get(name)
        if port is None:
            raise RuntimeError(f"{type(self).__name__} has no {name} input port{hint}")
        return port

    # ------------------------------------------------------------------ cache entry
    def _allocate_workspace(self):
        return AbstractValue.Make(ModelWorkspace(
            self._plant, self._plant.CreateDefaultContext(), self._with_forces, self._buffer_size))

    # ------------------------------------------------------------------ law evaluation
    def _calc_generalized_force(self, context, workspace: ModelWorkspace) -> np.ndarray:
        """Return the law's generalized force τ (n); the model state is set to ``workspace.x``."""
        raise NotImplementedError  # pragma: no cover  (abstract)

    def _calc_law(self, context, workspace: ModelWorkspace) -> np.ndarray:
        """Return ``[τ; outputs...]``; default: the single output τ of :meth:`_calc_generalized_force`."""
        return self._calc_generalized_force(context, workspace)

    def _evaluate(self, context) -> np.ndarray:
        """Evaluate the law: ``[u; outputs...]`` with the actuation input ``u = B⁻¹ τ``."""
        # This context's workspace (EvalAbstract(...).get_value() costs less than
        # CacheEntry.Eval), its model state set to the estimated_state input.
        workspace = self._workspace_cache.EvalAbstract(context).get_value()
        workspace.x = x = self._estimated_state_port.Eval(context)
        self._plant.SetPositionsAndVelocities(workspace.plant_context, x)
        result = self._calc_law(context, workspace)
        if self._B_inv is None:
            return result
        if result.shape[0] == self._n:
            return self._B_inv.dot(result, out=workspace.u)
        result[:self._n] = self._B_inv @ result[:self._n]
        return result

    def _calc_actuation_output(self, context, output: BasicVector):
        output.SetFromVector(self._evaluate(context))

    def _fast_parts(self):
        """What the inlined evaluation of a single-output law calls, resolved once.

        The bound pydrake methods, instead of attribute lookups in every evaluation (each
        lookup and Python frame is a few percent of a 6-joint law; module docstring,
        "Evaluation cost"), and the law: ``_calc_generalized_force`` directly, without the
        ``_calc_law`` frame, unless the class overrides ``_calc_law``.  The law is looked up
        on the system at each call, so replacing it on an instance still takes effect.
        """
        direct = type(self)._calc_law is ModelBasedController._calc_law
        return (self._workspace_cache.EvalAbstract, self._estimated_state_port.Eval,
                self._plant.SetPositionsAndVelocities, direct, self._B_inv)

    def _actuation_calc(self):
        """The calc of a single-output continuous law: :meth:`_calc_actuation_output` with
        :meth:`_evaluate` inlined (the same calls in the same order)."""
        eval_workspace, eval_state, set_state, direct, B_inv = self._fast_parts()
        if direct and B_inv is None:            # the joint-space laws on a B = I model
            def calc(context, output):
                workspace = eval_workspace(context).get_value()
                workspace.x = x = eval_state(context)
                set_state(workspace.plant_context, x)
                output.SetFromVector(self._calc_generalized_force(context, workspace))
        else:
            def calc(context, output):
                workspace = eval_workspace(context).get_value()
                workspace.x = x = eval_state(context)
                set_state(workspace.plant_context, x)
                result = (self._calc_generalized_force(context, workspace) if direct
                          else self._calc_law(context, workspace))
                output.SetFromVector(result if B_inv is None
                                     else B_inv.dot(result, out=workspace.u))
        return calc

    def _output_slice(self, part: slice):
        # Each output evaluates the law (one Python callback); the outputs are cached by Drake
        # on all inputs, so only a diagnostic output that is also evaluated repeats the work.
        def calc(context, output: BasicVector):
            output.SetFromVector(self._evaluate(context)[part])
        return calc

    def _single_update(self):
        """The discrete update of a single-output sampled law: :meth:`_update_outputs` with
        :meth:`_evaluate` inlined, as :meth:`_actuation_calc` for the continuous law."""
        eval_workspace, eval_state, set_state, direct, B_inv = self._fast_parts()

        def update(context, discrete_state):
            workspace = eval_workspace(context).get_value()
            workspace.x = x = eval_state(context)
            set_state(workspace.plant_context, x)
            result = (self._calc_generalized_force(context, workspace) if direct
                      else self._calc_law(context, workspace))
            if B_inv is not None:
                result = B_inv.dot(result, out=workspace.u)
            discrete_state.set_value(0, result)
        return update

    def _update_outputs(self, context, discrete_state):
        result = self._evaluate(context)
        if len(self._slices) == 1:
            discrete_state.set_value(0, result)
            return
        for group, part in enumerate(self._slices):
            discrete_state.set_value(group, result[part])
