"""Robot data: the tables the models are built from (the bottom layer; imports nothing above
validation).

:mod:`~drake_robctl.robot_data.puma560`
    Corke's ``mdl_puma560``: DH table, masses, inertias, drive parameters, joint limits and
    named poses.
"""
