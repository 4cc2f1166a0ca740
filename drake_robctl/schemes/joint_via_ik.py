r"""The report's own workspace scheme (document 001, ch. 5.1): IK at a lower rate, then joint control.

.. math::

    X_d(t) \xrightarrow{\ \text{IK every } T_{ik}\ } q_k = \operatorname{IK}(X_d(kT_{ik}))
    \xrightarrow{\ \text{linear interpolation}\ } q_r(t), \dot q_r(t)
    \xrightarrow{\ \text{joint controller}\ } u

* :func:`joint_via_ik_controller_blocks`: the controller as a subsystem, the three blocks
  :class:`~drake_robctl.controllers.SampledInverseKinematics`,
  :class:`~drake_robctl.controllers.LinearJointInterpolator` and a joint-space controller
  (see :mod:`drake_robctl.controllers.sampled_ik` for the delay of one IK period);
* :func:`joint_via_ik_loop`: that subsystem in the chapter-5 loop, pose trajectory →
  controller → Puma 560 (:func:`~drake_robctl.schemes.workspace.pose_tracking_loop`);
* :func:`make_joint_controller`: the joint-space law by name (``"pd_gravity"`` or
  ``"inverse_dynamics"``), shared with the UV-scan loop of chapter 6.
"""

from __future__ import annotations

import numpy as np

from ..controllers import (InverseDynamicsController, LinearJointInterpolator, ModelBasedController,
                           PDGravityController, SampledInverseKinematics)
from ..planners.trajectory import CartesianTrajectory
from ..plants.puma560 import PumaPerturbation, make_puma560_plant
from .scheme import Scheme, SchemeAssembly
from .workspace import CONTROL_PERIOD, LOG_PERIOD, Q_INITIAL, TOOL, pose_tracking_loop

__all__ = ["JOINT_LAWS", "JOINT_KP", "JOINT_KD", "IK_RATE", "make_joint_controller",
           "joint_via_ik_controller_blocks", "joint_via_ik_loop"]

#: Names of the joint-space laws :func:`make_joint_controller` makes.
JOINT_LAWS: tuple[str, ...] = ("pd_gravity", "inverse_dynamics")
#: Joint PD + gravity gains of chapters 5-6 (N·m/rad, N·m·s/rad).
JOINT_KP: tuple[float, ...] = (1500.0, 1500.0, 1500.0, 100.0, 100.0, 100.0)
JOINT_KD: tuple[float, ...] = (150.0, 150.0, 150.0, 6.0, 6.0, 6.0)
#: Rate of the sampled inverse kinematics (Hz).
IK_RATE = 50.0


def make_joint_controller(law: str, model_plant, kp, kd, *, period=None) -> ModelBasedController:
    r"""The joint-space controller ``law`` on ``model_plant``.

    ``"pd_gravity"``: :math:`u = \hat g(q) + K_p\tilde q + K_d\dot{\tilde q}`
    (:class:`~drake_robctl.controllers.PDGravityController`); ``"inverse_dynamics"``:
    :math:`u = \hat M(q)(\ddot q_d + K_d\dot{\tilde q} + K_p\tilde q) + \hat n(q, \dot q)`
    (:class:`~drake_robctl.controllers.InverseDynamicsController`).

    Raises
    ------
    ValueError
        If ``law`` is not one of :data:`JOINT_LAWS` (or the controller rejects a parameter).
    """
    if law == "pd_gravity":
        return PDGravityController(model_plant, kp, kd, period=period)
    if law == "inverse_dynamics":
        return InverseDynamicsController(model_plant, kp, kd, period=period)
    raise ValueError(f"law must be one of {JOINT_LAWS}, got {law!r}")


def joint_via_ik_controller_blocks(joint_controller: ModelBasedController, *, ik_period: float,
                                  q_initial, tool=None, max_joint_step: float = np.pi / 4) -> Scheme:
    r"""Inside the report's scheme (001 ch. 5.1): sampled IK → linear interpolation → joint control.

    .. math::

        q_k = \operatorname{IK}(X_d(k T_{ik})), \qquad
        q_r(t) = q_{k-1} + \frac{t - t_k}{T_{ik}}(q_k - q_{k-1}), \quad
        \dot q_r = \frac{q_k - q_{k-1}}{T_{ik}}, \quad \ddot q_r = 0,

    and ``joint_controller`` tracks :math:`[q_r; \dot q_r]` (and :math:`\ddot q_r = 0` if it
    has a ``desired_acceleration`` input): a joint reference one IK period behind the IK of
    the trajectory.

    Parameters
    ----------
    joint_controller : ModelBasedController
        A 6-joint joint-space controller of this package (with a ``desired_state`` input);
        the diagram takes ownership of it.
    ik_period : float
        :math:`T_{ik} > 0` (s); the report suggests a lower rate than the control loop.
    q_initial : (6,) array_like
        Initial configuration (rad): initial IK state and branch.
    tool : RigidTransform or (4, 4) array_like, optional
        Tool pose in the flange frame (``desired_pose`` is the tool's pose; default: the
        flange).
    max_joint_step : float
        See :class:`~drake_robctl.controllers.SampledInverseKinematics`.

    Returns
    -------
    Scheme
        The controller diagram ``joint_via_ik``: inputs ``estimated_state``, ``desired_pose``;
        outputs ``actuation``, ``joint_reference`` (:math:`[q_r; \dot q_r]`) and
        ``ik_samples``; blocks ``inverse_kinematics``, ``interpolation``,
        ``joint_controller``; no scopes.

    Raises
    ------
    ValueError
        If ``joint_controller`` is not a 6-joint joint-space :class:`ModelBasedController`,
        or on bad ``ik_period``, ``q_initial``, ``tool``, ``max_joint_step``.
    """
    if not (isinstance(joint_controller, ModelBasedController)
            and joint_controller.HasInputPort("desired_state")):
        raise ValueError("joint_controller must be a joint-space ModelBasedController "
                         f"(PDGravityController, InverseDynamicsController, ...), got "
                         f"{type(joint_controller).__name__}")
    if joint_controller.num_dofs != 6:
        raise ValueError(f"joint_controller must control 6 joints, got {joint_controller.num_dofs}")
    assembly = SchemeAssembly("joint_via_ik")
    ik = assembly.add("inverse_kinematics", SampledInverseKinematics(
        ik_period, q_initial, tool=tool, max_joint_step=max_joint_step), name="sampled_ik")
    interpolator = assembly.add("interpolation", LinearJointInterpolator(ik_period, 6),
                                name="linear_interpolation")
    controller = assembly.add("joint_controller", joint_controller,
                              name=joint_controller.get_name() or "joint_controller")
    assembly.connect(ik.get_output_port_ik_samples(), interpolator.get_input_port_ik_samples())
    assembly.connect(interpolator.get_output_port_desired_state(),
                     controller.get_input_port_desired_state())
    if controller.HasInputPort("desired_acceleration"):
        assembly.connect(interpolator.get_output_port_desired_acceleration(),
                         controller.get_input_port_desired_acceleration())
    builder = assembly.builder
    builder.ExportInput(controller.get_input_port_estimated_state(), "estimated_state")
    builder.ExportInput(ik.get_input_port_desired_pose(), "desired_pose")
    builder.ExportOutput(controller.get_output_port_actuation(), "actuation")
    builder.ExportOutput(interpolator.get_output_port_desired_state(), "joint_reference")
    builder.ExportOutput(ik.get_output_port_ik_samples(), "ik_samples")
    assembly.keep(joint_controller.model_plant)
    return assembly.build(info={"ik_period": ik.period})


def joint_via_ik_loop(trajectory: CartesianTrajectory, *, joint_law: str = "pd_gravity",
                              kp=JOINT_KP, kd=JOINT_KD, ik_period: float = 1.0 / IK_RATE,
                              tool=TOOL, period: float | None = CONTROL_PERIOD, q_initial=Q_INITIAL,
                              model_perturbation: PumaPerturbation | None = None,
                              log_period: float = LOG_PERIOD) -> Scheme:
    r"""The report's scheme on the Puma 560 (document 001, ch. 5.1): workspace trajectory → IK → joints.

    The tool-pose trajectory goes through the analytic IK every :math:`T_{ik}`, is linearly
    interpolated (one IK period of delay) and tracked by a joint-space law sampled at
    ``period`` (:func:`joint_via_ik_controller_blocks`):

    .. math::

        u = \hat g(q) + K_p(q_r - q) + K_d(\dot q_r - \dot q) \quad (\texttt{pd\_gravity}),
        \qquad
        u = \hat M(q)\big(K_d(\dot q_r - \dot q) + K_p(q_r - q)\big) + \hat n(q, \dot q)
        \quad (\texttt{inverse\_dynamics}).

    Parameters
    ----------
    trajectory : CartesianTrajectory
        Desired tool pose.
    joint_law : {"pd_gravity", "inverse_dynamics"}
        The joint-space law (:func:`make_joint_controller`).
    kp, kd : float, array_like (6,) or (6, 6)
        Its gains (PD + gravity: N·m/rad, N·m·s/rad; inverse dynamics: ω², 2ζω).
    ik_period : float
        :math:`T_{ik}` (s).
    tool, period, q_initial, model_perturbation, log_period
        As :func:`~drake_robctl.schemes.workspace.workspace_pd_gravity_loop`.

    Returns
    -------
    Scheme
        Named ``ch5_joint_via_ik``; blocks ``trajectory``, ``controller`` (the
        ``joint_via_ik`` subsystem), ``puma560`` and, inside the controller,
        ``inverse_kinematics``, ``interpolation``, ``joint_controller``; scopes ``state``,
        ``actuation``, ``joint_reference``, ``ik_samples``.
    """
    model = make_puma560_plant(perturbation=model_perturbation)
    joint = make_joint_controller(joint_law, model, kp, kd, period=period)
    inside = joint_via_ik_controller_blocks(joint, ik_period=ik_period, q_initial=q_initial, tool=tool)
    scheme = pose_tracking_loop(
        "ch5_joint_via_ik", trajectory, inside.diagram, q_initial=q_initial, log_period=log_period,
        controller_name="joint_via_ik", scopes=("joint_reference", "ik_samples"),
        blocks=inside.blocks, models=inside.models)
    scheme.info["ik_period"] = inside.info["ik_period"]
    return scheme
