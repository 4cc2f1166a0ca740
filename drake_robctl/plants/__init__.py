"""Plants: the simulated robots (Drake ``MultibodyPlant`` builders) and their data."""
