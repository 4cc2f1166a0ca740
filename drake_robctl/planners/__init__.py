"""drake_robctl.planners"""
