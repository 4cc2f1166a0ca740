"""drake_robctl.experiments"""
