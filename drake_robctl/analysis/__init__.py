"""drake_robctl.analysis"""
