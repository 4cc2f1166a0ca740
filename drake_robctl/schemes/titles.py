"""What each block of the documents' figures is called, and the signals of unnamed ports.

The builders name their blocks by content (``puma560``, ``pd_gravity_controller``,
``state_error``); a figure titles them by role ("Puma 560", "PD + gravity", "x_d − x").
:data:`TITLES` is the default title of a block by its name, used by
:meth:`~drake_robctl.schemes.SchemeAssembly.add` when a builder gives no ``title=``;
a block in neither gets its name with spaces.  :data:`SIGNALS` adds to the port vocabulary
of :data:`drake_robctl.visualization.block_scheme.SIGNALS` the signals of blocks whose ports
are Drake's generic ``y0`` / ``sum`` (a ``Gain``, an ``Adder``, a ``TrajectorySource``).

:func:`scheme_titles` collects the titles of a built diagram, nested diagrams included, by
system path, as the renderer wants them.
"""

from __future__ import annotations

from pydrake.systems.framework import Diagram

from ..visualization.block_scheme import SIGNALS as PORT_SIGNALS

__all__ = ["TITLES", "SIGNALS", "default_title", "scheme_titles"]

#: Block title by block name.
TITLES: dict[str, str] = {
    # plants
    "puma560": "Puma 560",
    "servo": "servomechanism",
    "plant": "SPBM (Stewart platform)",
    "scene_graph": "scene graph",
    # trajectory generators
    "joint_trajectory": "joint trajectory",
    "rectangle_trajectory": "rectangle trajectory",
    "pose_trajectory": "pose trajectory",
    "desired_trajectory": "reference",
    "cartesian_trajectory_planner": "Cartesian trajectory planner",
    "load_torque": "load",
    # document 001 controllers
    "pd_gravity_controller": "PD + gravity",
    "inverse_dynamics_controller": "inverse dynamics",
    "inverse_dynamics": "inverse dynamics",
    "sliding_mode_controller": "sliding mode (robust)",
    "workspace_pd_gravity": "workspace PD + gravity",
    "workspace_inverse_dynamics": "workspace inverse dynamics",
    "joint_via_ik": "IK-based joint control",
    "sampled_ik": "inverse kinematics (sampled)",
    "linear_interpolation": "linear interpolation",
    "joint_controller": "joint controller",
    # inside the controllers (Figs. 3.2, 4.2): gains show their matrix, sums their result
    "negate_state": "−1",
    "state_error": "x_d − x",
    "pd_gains": "[Kp Kd]",
    "outer_loop_sum": "y",
    "sliding_variable": "DᵀQ",
    "robust_compensation": "robust compensation",
    "lyapunov_function": "V = ξᵀQξ",
    "actuation_map": "B⁻¹",
    # document 003
    "pd_controller": "P-D controller",
    "final_control_element": "M̂",
    "disturbance_observer": "disturbance observer",
    "actuation_sum": "u = M̂v + d̂",
    "acceleration_sum": "v + q̈_d",
    "pd_controller_bank": "P-D controller bank",
    "gravity_feedforward": "gravity feed-forward g(q_d)",
    # document 002
    "spbm_inverse_kinematics": "inverse kinematics",
    "adaptive_pd": "adaptive PD",
    "fixed_gain_pd": "fixed-gain PD",
    "payload": "payload",
    "ldt_sensors": "LDTs",
    "forward_kinematics": "forward kinematics",
    "true_pose": "true pose",
}

#: The port vocabulary plus the signals of blocks with generic port names.
SIGNALS: dict[str, str] = PORT_SIGNALS | {
    "state_error": "x̃",
    "negate_state": "−x",
    "pd_gains": "K<SUB>p</SUB>q̃ + K<SUB>d</SUB>q̃̇",
    "outer_loop_sum": "y",
    "lyapunov_function": "V",
    "actuation_map": "u",
    "desired_trajectory": "q<SUB>d</SUB>, q̇<SUB>d</SUB>",
    "cartesian_trajectory_planner": "X<SUB>d</SUB>, Ẋ<SUB>d</SUB>",
    "final_control_element": "M̂v",
    "actuation_sum": "u",
    "acceleration_sum": "v",
    "load_torque": "d",
}

#: Attribute of a diagram built by a SchemeAssembly that holds its blocks' titles.
TITLES_ATTRIBUTE = "_block_titles"


def default_title(name: str) -> str:
    """The title of a block named ``name``: :data:`TITLES`, else the name with spaces."""
    return TITLES.get(name, name.replace("_", " "))


def scheme_titles(diagram: Diagram) -> dict[str, str]:
    """Every block's title by system path below ``diagram`` (``"a"``, ``"a/b"``): the titles
    the diagram's :class:`~drake_robctl.schemes.SchemeAssembly` recorded, else
    :func:`default_title`."""
    titles: dict[str, str] = {}

    def walk(d: Diagram, prefix: str) -> None:
        own = getattr(d, TITLES_ATTRIBUTE, {})
        for system in d.GetSystems():
            name = system.get_name()
            path = f"{prefix}/{name}" if prefix else name
            titles[path] = own.get(name, default_title(name))
            if isinstance(system, Diagram):
                walk(system, path)

    walk(diagram, "")
    return titles
