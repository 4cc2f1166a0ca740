"""drake_robctl.controllers"""
