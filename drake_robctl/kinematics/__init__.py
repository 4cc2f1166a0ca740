"""drake_robctl.kinematics"""
