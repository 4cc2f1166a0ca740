"""drake_robctl: classic robot-control block schemes rebuilt as Drake diagrams.

Every controller, planner and observer is a :class:`pydrake.systems.framework.LeafSystem`
wired with :class:`~pydrake.systems.framework.DiagramBuilder` to a
:class:`~pydrake.multibody.plant.MultibodyPlant`, the way a Simulink model wires blocks to a
robot.  See ``README.md`` for the command line and ``notebooks/`` for the report chapters.
"""

__version__ = "0.1.0"
