r"""Puma 560 kinematics in pure numpy, from the standard-DH table ``PUMA560_LINKS``.

Conventions follow Peter Corke's Robotics Toolbox (``mdl_puma560``, ``SerialLink.fkine``,
``jacob0``, ``ikine6s``): standard Denavit–Hartenberg link transforms

.. math::

    {}^{i-1}T_i(\theta_i) = R_z(\theta_i)\,T_z(d_i)\,T_x(a_i)\,R_x(\alpha_i),
    \qquad
    {}^{0}T_6(q) = \prod_{i=1}^{6} {}^{i-1}T_i(q_i),
    \qquad T(q) = {}^{0}T_6(q)\,T_{tool},

base height 0 (the base frame is the shoulder frame), an optional ``tool`` transform applied
after frame 6 (identity by default).  Frames 4, 5 and 6 share one origin, the **wrist
centre** :math:`p_w`, so that (with the identity tool) the flange position depends on
:math:`q_1, q_2, q_3` only:

.. math::

    \rho &= a_2 c_2 + a_3 c_{23} - d_4 s_{23}, \qquad
    p_{w,z} = a_2 s_2 + a_3 s_{23} + d_4 c_{23}, \\
    p_{w,x} &= c_1 \rho + s_1 d_3, \qquad p_{w,y} = s_1 \rho - c_1 d_3 ,

with :math:`d_3` = 0.15005 m (shoulder offset), :math:`a_2` = 0.4318 m, :math:`a_3` = 0.0203 m
(forearm offset) and :math:`d_4` = 0.4318 m.  :math:`\rho` is the signed horizontal reach of
the wrist centre in the arm plane, measured along :math:`(c_1, s_1, 0)`.  The wrist is
spherical: :math:`{}^3R_6 = R_z(q_4)\,R_y(-q_5)\,R_z(q_6)` (ZYZ Euler angles with the middle
angle negated, because :math:`\alpha_4 = +\pi/2`).

The determinant of the geometric Jacobian factorises into the three classical singularities
(checked in the tests),

.. math::

    \det J = a_2\, L\sin(q_3 + \beta)\; \rho \; \sin q_5 ,
    \qquad L = \sqrt{a_3^2 + d_4^2},\ \beta = \operatorname{atan2}(d_4, a_3)

(for any tool: moving the reference point does not change the determinant).
**Shoulder** (:math:`\rho = 0`: the wrist centre on the vertical line through the shoulder
offset, i.e. at horizontal distance :math:`d_3` from :math:`z_0`), **elbow**
(:math:`\sin(q_3+\beta) = 0`: elbow, shoulder and wrist centre collinear, arm stretched or
folded) and **wrist** (:math:`\sin q_5 = 0`: axes 4 and 6 aligned).

Configuration letters (``classify_configuration``, ``ikine_analytic(config=...)``), as in
Corke's MATLAB ``ikine6s`` (and the book *Robotics, Vision and Control*, where
``ikine6s(fkine(qn), 'ru')`` returns ``qn``):

``l`` / ``r``
    lefty / righty arm: ``r`` when :math:`\rho \ge 0` (the wrist centre is in front of the
    shoulder, the arm hangs on the shoulder offset's side, as ``qz``, ``qr``, ``qn``),
    ``l`` when :math:`\rho < 0` (joint 1 turned by about :math:`\pi` and the arm reaching
    back over the shoulder).  ``r`` is :math:`q_1 = \phi + \arcsin(d_3/r)`, ``l`` is
    :math:`q_1 = \phi + \pi - \arcsin(d_3/r)` with :math:`\phi = \operatorname{atan2}(p_y,p_x)`,
    :math:`r = \sqrt{p_x^2+p_y^2}`.
``u`` / ``d``
    elbow up / down: ``u`` when the elbow (origin of frame 2) lies above the straight line
    from the shoulder to the wrist centre, in the world's vertical sense.  For a righty arm
    that is :math:`\sin(q_3+\beta) < 0`, for a lefty arm :math:`\sin(q_3+\beta) > 0`.
    ``qn`` is ``u``; ``qz`` (upper arm horizontal, forearm vertical) is ``d``.
``n`` / ``f``
    wrist not flipped / flipped: ``n`` when :math:`q_5 \ge 0`, ``f`` when :math:`q_5 < 0`,
    with :math:`q_5` wrapped to :math:`(-\pi, \pi]`.  The two differ by
    :math:`(q_4, q_5, q_6) \to (q_4 + \pi, -q_5, q_6 + \pi)`.  This is MATLAB ``ikine6s``'s
    labelling.  (roboticstoolbox-python 1.5's ``Puma560.ikine_a`` swaps n and f: its ``n``
    returns :math:`q_5 \le 0`; its l/r and u/d agree with ours.)

``qn`` is ``run``, ``qz`` is ``rdn``.
"""

from .forward import (
    CONFIGURATIONS, MANIPULABILITY_METHODS, SINGULARITY_KINDS, fkine, fkine_all, fkine_many,
    jacob0, jacob0_dot, jacob_dot, manipulability, singularities, singularity_measures,
    wrap_to_pi, wrist_centre,
)
from .inverse import (
    IKResult, classify_configuration, closest_solution, ikine_analytic, ikine_numeric,
    pose_error,
)

__all__ = [
    "CONFIGURATIONS",
    "IKResult",
    "MANIPULABILITY_METHODS",
    "SINGULARITY_KINDS",
    "classify_configuration",
    "closest_solution",
    "fkine",
    "fkine_all",
    "fkine_many",
    "ikine_analytic",
    "ikine_numeric",
    "jacob0",
    "jacob0_dot",
    "jacob_dot",
    "manipulability",
    "pose_error",
    "singularities",
    "singularity_measures",
    "wrap_to_pi",
    "wrist_centre",
]
