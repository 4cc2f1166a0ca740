"""Plants: the simulated robots (Drake ``MultibodyPlant`` builders); their data is in ``robot_data``."""
