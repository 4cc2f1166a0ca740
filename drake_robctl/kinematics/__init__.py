"""Kinematics layer: forward / inverse kinematics, Jacobians and singularity measures.

Submodules (import the one you need; nothing is imported eagerly here):

``drake_robctl.kinematics.puma560``
    Puma 560 from its standard-DH table, pure numpy, Robotics Toolbox semantics:
    ``fkine``, ``fkine_all``, ``jacob0``, ``jacob_dot``, ``ikine_analytic`` (all 8 closed-form
    solutions, l/r u/d n/f configurations), ``ikine_numeric`` (Levenberg–Marquardt with a
    failure reason), ``manipulability``, ``singularities``.
"""
