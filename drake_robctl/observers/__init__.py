"""drake_robctl.observers"""
