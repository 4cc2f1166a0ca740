r"""Block schemes of document 001, chapter 5: control in the workspace, with orientation.

Every scheme here tracks a tool-pose trajectory on the simulated (continuous, nominal) Puma
560 from a configuration :math:`q_0`, the control law sampled at ``period`` (zero-order
hold):

* :func:`workspace_pd_gravity_loop` (001 Fig. 5.1): workspace PD + gravity;
* :func:`workspace_inverse_dynamics_loop` (001 ch. 5): workspace inverse dynamics;
* :func:`joint_via_ik_loop` (001 ch. 5.1): the report's own scheme, IK at a lower
  rate → linear interpolation → joint control
  (:func:`~drake_robctl.schemes.joint_via_ik.joint_via_ik_controller_blocks`).

They share :func:`pose_tracking_loop` (trajectory source → controller → Puma, with
the scopes), and the chapter's settings below, which are the defaults of the experiments
``ch5-*`` and of the pictures: :func:`chapter5_pose_trajectory` is the chapter's move, a
``ctraj`` between two tool poses that differ in position and orientation.
"""

from __future__ import annotations

import numpy as np

from ..controllers.workspace import WorkspaceInverseDynamicsController, WorkspacePDGravityController
from ..kinematics import puma560 as kin
from ..planners.cartesian import ctraj_displaced
from ..planners.trajectory import CartesianTrajectory
from ..plants.puma560 import PumaPerturbation, make_puma560_plant
from ..validation import as_vector, check_positive
from .scheme import Scheme, SchemeAssembly

__all__ = [
    "Q_INITIAL", "TOOL_LENGTH", "DISPLACEMENT", "ROTATION", "MOVE_TIME", "CONTROL_PERIOD",
    "LOG_PERIOD", "KP_POSITION", "KP_ORIENTATION", "KD_POSITION", "KD_ORIENTATION", "OMEGA",
    "ZETA", "TOOL", "PD_KP", "PD_KD", "tool_transform", "pose_gains", "chapter5_pose_trajectory",
    "pose_tracking_loop", "workspace_pd_gravity_loop",
    "workspace_inverse_dynamics_loop",
]

# ---------------------------------------------------------------------- the chapter's settings
#: Initial configuration (rad): ``qn`` with q3 = -π inside the joint limits.
Q_INITIAL: tuple[float, ...] = (0.0, np.pi / 4, -np.pi, 0.0, np.pi / 4, 0.0)
#: Tool frame offset along :math:`z_6` from the flange (m).
TOOL_LENGTH = 0.1
#: Goal position minus start position (m), and rotation vector from start to goal (rad,
#: base frame).
DISPLACEMENT: tuple[float, float, float] = (-0.10, 0.20, 0.15)
ROTATION: tuple[float, float, float] = (0.3, -0.4, 0.5)
#: Duration of the ``ctraj`` move (s); the goal pose is held afterwards.
MOVE_TIME = 2.5
#: Sample period of every control law (s) and period of the scopes (s).
CONTROL_PERIOD = 1e-3
LOG_PERIOD = 1.0 / 200.0
#: Workspace PD + gravity gains: stiffness (N/m, N·m/rad) and damping (N·s/m, N·m·s/rad).
KP_POSITION, KP_ORIENTATION = 4000.0, 150.0
KD_POSITION, KD_ORIENTATION = 600.0, 12.0
#: Inverse-dynamics outer loop: natural frequency (rad/s) and damping ratio.
OMEGA, ZETA = 20.0, 1.0


def tool_transform(tool_length: float = TOOL_LENGTH) -> np.ndarray:
    """Tool transform (4, 4): ``tool_length`` m along the flange's :math:`z_6` axis."""
    T = np.eye(4)
    T[2, 3] = float(tool_length)
    return T


def pose_gains(position: float, orientation: float) -> np.ndarray:
    """Diagonal of a 6×6 workspace gain: ``position`` on [x, y, z], ``orientation`` on the rotation."""
    return np.array([position] * 3 + [orientation] * 3, dtype=float)


def _frozen(arr: np.ndarray) -> np.ndarray:
    arr.setflags(write=False)
    return arr


#: The chapter's tool transform and workspace PD + gravity gains (diagonals).
TOOL = _frozen(tool_transform())
PD_KP = _frozen(pose_gains(KP_POSITION, KP_ORIENTATION))
PD_KD = _frozen(pose_gains(KD_POSITION, KD_ORIENTATION))


def chapter5_pose_trajectory(q_initial=Q_INITIAL, tool_length: float = TOOL_LENGTH,
                             displacement=DISPLACEMENT, rotation=ROTATION,
                             move_time: float = MOVE_TIME) -> CartesianTrajectory:
    r"""The tool-pose move of chapter 5: ``ctraj`` from the start pose; the source then holds the goal.

    Start :math:`T_0 = \operatorname{fkine}(q_{initial}, T_{tool})`; goal
    :math:`p_1 = p_0 + \Delta p` (``displacement``), :math:`R_1 = \exp([r]_\times) R_0`
    (``rotation``, a rotation vector in the base frame), reached after ``move_time`` s
    (:func:`~drake_robctl.planners.cartesian.ctraj_displaced`, 100 samples per second).
    """
    T0 = kin.fkine(as_vector("q_initial", q_initial, 6), tool_transform(tool_length))
    return ctraj_displaced(T0, displacement, rotation, move_time)


# ---------------------------------------------------------------------- the common loop
def pose_tracking_loop(name: str, trajectory: CartesianTrajectory, controller, *,
                               q_initial=Q_INITIAL, log_period: float = LOG_PERIOD,
                               controller_name: str | None = None,
                               feedforward: bool = False, scopes=(), blocks=None,
                               models=()) -> Scheme:
    r"""Tool-pose trajectory source → ``controller`` → Puma 560, with scopes.

    The loop every chapter-5 figure draws: the ``pose_trajectory`` source
    (:class:`~drake_robctl.planners.sources.CartesianTrajectorySource`) feeds the
    controller's ``desired_pose`` (and, with ``feedforward``, its
    ``desired_spatial_velocity`` and ``desired_spatial_acceleration``), the Puma's state
    feeds its ``estimated_state`` and its ``actuation`` drives the Puma.

    Parameters
    ----------
    name : str
        Diagram name (the picture's title).
    trajectory : CartesianTrajectory
        Desired tool pose.
    controller : System
        Inputs ``estimated_state``, ``desired_pose`` (and the feedforward ports); output
        ``actuation``.  Added as block ``controller``.
    q_initial : (6,) array_like
        Initial configuration of the robot (rad), at rest.
    log_period : float
        Period of the scopes (s), > 0.
    controller_name : str, optional
        Name of the controller block (default ``name``).
    feedforward : bool
        Connect the desired spatial velocity and acceleration.
    scopes : sequence of str
        Controller outputs logged beside ``state`` and ``actuation`` (same names).
    blocks : dict, optional
        More named blocks (inside the controller) for :attr:`Scheme.blocks`.
    models : sequence
        The controller's model plants, kept alive with the scheme.

    Returns
    -------
    Scheme
        Blocks ``trajectory``, ``controller``, ``puma560``; scopes ``state``, ``actuation``
        and ``scopes``; ``initialize`` puts the robot at rest at ``q_initial``;
        ``info``: ``trajectory``, ``q_initial``, ``log_period``.
    """
    q_initial = as_vector("q_initial", q_initial, 6).copy()
    log_period = check_positive("log_period", log_period)
    assembly = SchemeAssembly(name)
    source = assembly.add("trajectory", trajectory.to_source(), name="pose_trajectory")
    ctrl = assembly.add("controller", controller, name=controller_name or name)
    plant = assembly.add_plant("puma560", make_puma560_plant())
    assembly.connect(source.get_output_port_desired_pose(), ctrl.GetInputPort("desired_pose"))
    if feedforward:
        assembly.connect(source.get_output_port_desired_spatial_velocity(),
                         ctrl.GetInputPort("desired_spatial_velocity"))
        assembly.connect(source.get_output_port_desired_spatial_acceleration(),
                         ctrl.GetInputPort("desired_spatial_acceleration"))
    assembly.connect(plant.get_state_output_port(), ctrl.GetInputPort("estimated_state"))
    assembly.connect(ctrl.GetOutputPort("actuation"), plant.get_actuation_input_port())
    assembly.scope("state", plant.get_state_output_port(), log_period)
    for signal in ("actuation",) + tuple(scopes):
        assembly.scope(signal, ctrl.GetOutputPort(signal), log_period)
    assembly.blocks.update(blocks or {})
    assembly.keep(*models)

    def initialize(context):
        plant.SetPositions(plant.GetMyMutableContextFromRoot(context), q_initial)

    return assembly.build(initialize=initialize, info={
        "trajectory": trajectory, "q_initial": q_initial, "log_period": log_period})


# ---------------------------------------------------------------------- the two workspace laws
def workspace_pd_gravity_loop(trajectory: CartesianTrajectory, kp=PD_KP, kd=PD_KD, *,
                                      tool=TOOL, orientation: str = "axis_angle",
                                      period: float | None = CONTROL_PERIOD, q_initial=Q_INITIAL,
                                      model_perturbation: PumaPerturbation | None = None,
                                      log_period: float = LOG_PERIOD) -> Scheme:
    r"""Workspace PD + gravity compensation on the Puma 560 (document 001, Fig. 5.1).

    .. math::

        u = J^\mathsf{T}(q)\big(K_p\,e - K_d\,J(q)\dot q\big) + \hat g(q), \qquad
        e = \begin{bmatrix} p_d - p(q) \\ e_O(R_d, R(q)) \end{bmatrix},

    with the tool frame's geometric Jacobian :math:`J` and the orientation error :math:`e_O`
    (:func:`~drake_robctl.rotations.orientation_error`, axis-angle by default), by
    :class:`~drake_robctl.controllers.WorkspacePDGravityController`; the trajectory's pose
    drives :math:`X_d = (p_d, R_d)`.

    Parameters
    ----------
    trajectory : CartesianTrajectory
        Desired tool pose (:func:`chapter5_pose_trajectory` in the report's case).
    kp, kd : float, array_like (6,) or (6, 6)
        Gains on :math:`[e_P; e_O]` (N/m, N·m/rad) and on :math:`J\dot q` (N·s/m, N·m·s/rad).
    tool : RigidTransform or (4, 4) array_like
        Tool pose in the flange frame.
    orientation : {"axis_angle", "quaternion"}
        Orientation-error representation.
    period : float or None
        Control sample period (s), or ``None`` for the continuous law.
    q_initial : (6,) array_like
        Initial configuration (rad), at rest.
    model_perturbation : PumaPerturbation, optional
        Perturbation of the controller's model (default: the nominal Puma, as the plant).
    log_period : float
        Scope period (s).

    Returns
    -------
    Scheme
        Named ``ch5_workspace_pd_gravity``; see :func:`pose_tracking_loop`.
    """
    model = make_puma560_plant(perturbation=model_perturbation)
    controller = WorkspacePDGravityController(model, kp, kd, tool=tool, period=period,
                                              orientation=orientation)
    return pose_tracking_loop("ch5_workspace_pd_gravity", trajectory, controller,
                                      q_initial=q_initial, log_period=log_period,
                                      controller_name="workspace_pd_gravity", models=(model,))


def workspace_inverse_dynamics_loop(trajectory: CartesianTrajectory,
                                            kp=OMEGA ** 2, kd=2.0 * ZETA * OMEGA, *,
                                            tool=TOOL, orientation: str = "axis_angle",
                                            period: float | None = CONTROL_PERIOD,
                                            q_initial=Q_INITIAL,
                                            model_perturbation: PumaPerturbation | None = None,
                                            log_period: float = LOG_PERIOD) -> Scheme:
    r"""Workspace inverse dynamics on the Puma 560 (document 001, ch. 5).

    .. math::

        u = \hat M(q)\,J^{\#}(q)\big(\ddot x_d + K_d\dot e + K_p e - \dot J\dot q\big)
            + \hat n(q, \dot q), \qquad \dot e = V_d - J\dot q,

    by :class:`~drake_robctl.controllers.WorkspaceInverseDynamicsController`, with
    :math:`J^{\#}` the exact inverse away from singularities and a damped least-squares
    inverse near them, reported on the scopes ``min_singular_value`` and
    ``singularity_damping``.  The trajectory source feeds the pose, spatial velocity
    :math:`V_d` and acceleration :math:`\ddot x_d`.

    Parameters
    ----------
    trajectory : CartesianTrajectory
        Desired tool pose.
    kp, kd : float, array_like (6,) or (6, 6)
        Outer-loop gains (1/s², 1/s): ``ω²`` and ``2ζω`` for a critically damped loop.
    tool, orientation, period, q_initial, model_perturbation, log_period
        As :func:`workspace_pd_gravity_loop`.

    Returns
    -------
    Scheme
        Named ``ch5_workspace_inverse_dynamics``; scopes ``state``, ``actuation``,
        ``min_singular_value``, ``singularity_damping``.
    """
    model = make_puma560_plant(perturbation=model_perturbation)
    controller = WorkspaceInverseDynamicsController(model, kp, kd, tool=tool, period=period,
                                                    orientation=orientation)
    return pose_tracking_loop(
        "ch5_workspace_inverse_dynamics", trajectory, controller, q_initial=q_initial,
        log_period=log_period, controller_name="workspace_inverse_dynamics", feedforward=True,
        scopes=("min_singular_value", "singularity_damping"), models=(model,))
