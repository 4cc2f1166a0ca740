r"""Independent oracle for the Puma 560 plant: standard-DH kinematics and Corke's ``rne``.

numpy only, no pydrake and no drake_robctl code: everything is computed directly from a
DH link list (objects with attributes ``d, a, alpha, mass, com, inertia, Jm, G, B, Tc``, e.g.
Corke's original ``PUMA560_LINKS`` or ``perturbed_links(...)``).  ``inertia`` may be the three
principal moments about the COM (Corke) or a full (3, 3) matrix about the COM, in the link
frame.

Recursive Newton-Euler (Luh-Walker-Paul, standard DH, as Corke's ``rne_dh``), all vectors in
frame i, moments about the joint-i point :math:`O_{i-1}`:

.. math::

    \omega_i = R_i^\mathsf{T}(\omega_{i-1} + z\dot q_i), \quad
    \dot\omega_i = R_i^\mathsf{T}(\dot\omega_{i-1} + z\ddot q_i
                   + \omega_{i-1}\times z\dot q_i), \\
    \dot v_i = R_i^\mathsf{T}\dot v_{i-1} + \dot\omega_i\times p_i
               + \omega_i\times(\omega_i\times p_i), \quad
    \dot v_{c,i} = \dot v_i + \dot\omega_i\times r_i + \omega_i\times(\omega_i\times r_i), \\
    f_i = m_i\dot v_{c,i} + R_{i+1}f_{i+1}, \quad
    n_i = I_i\dot\omega_i + \omega_i\times I_i\omega_i + (p_i + r_i)\times m_i\dot v_{c,i}
          + R_{i+1}n_{i+1} + p_i\times R_{i+1}f_{i+1}, \\
    \tau_i = n_i\cdot R_i^\mathsf{T}z + J_{m,i}G_i^2\ddot q_i + B_iG_i^2\dot q_i
             + |G_i|\,T_{c,i}^{\pm}

with :math:`R_i = R_z(q_i)R_x(\alpha_i)`, :math:`p_i = (a_i, d_i\sin\alpha_i,
d_i\cos\alpha_i)` and the base accelerating upwards at :math:`\dot v_0 = -g` (gravity
:math:`g = (0, 0, -9.81)`).
"""

from __future__ import annotations

import numpy as np

GRAVITY_UP = np.array([0.0, 0.0, 9.81])
_Z = np.array([0.0, 0.0, 1.0])


def _rot_z(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rot_x(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _inertia_matrix(inertia) -> np.ndarray:
    arr = np.asarray(inertia, dtype=float)
    return np.diag(arr) if arr.shape == (3,) else arr.reshape(3, 3)


def _rigid_bodies(links, payload):
    """(mass, com, 3x3 central inertia) per link, with the payload merged into the last link."""
    bodies = [(float(l.mass), np.asarray(l.com, dtype=float), _inertia_matrix(l.inertia))
              for l in links]
    if payload is not None:
        mp, rp, Ip = payload
        rp = np.asarray(rp, dtype=float)
        Ip = _inertia_matrix(Ip)
        m6, r6, I6 = bodies[-1]
        m = m6 + mp
        r = (m6 * r6 + mp * rp) / m

        def shift(mass, d):
            return mass * (d @ d * np.eye(3) - np.outer(d, d))

        bodies[-1] = (m, r, I6 + shift(m6, r6 - r) + Ip + shift(mp, rp - r))
    return bodies


def rne(links, q, qd, qdd, gravity=GRAVITY_UP, *, payload=None, motor_inertia=True,
        viscous=True, coulomb=False) -> np.ndarray:
    """Joint torques of Corke's ``rne`` for a standard-DH chain.

    Parameters
    ----------
    links : sequence of DH link objects
    q, qd, qdd : array (n,)
    gravity : array (3,)
        Upward base acceleration equivalent to gravity (Corke's ``gravity`` = [0, 0, 9.81]).
    payload : (mass, com (3,), principal inertia (3,)) or None
        Rigid payload in the last link's frame, merged into the last link.
    motor_inertia, viscous, coulomb : bool
        Include :math:`J_m G^2\\ddot q`, :math:`B G^2\\dot q`, :math:`|G|T_c^{\\pm}`
        (sign(0) = 0).
    """
    q, qd, qdd = (np.asarray(x, dtype=float) for x in (q, qd, qdd))
    n = len(links)
    bodies = _rigid_bodies(links, payload)
    R = [_rot_z(q[i]) @ _rot_x(links[i].alpha) for i in range(n)]
    p = [np.array([l.a, l.d * np.sin(l.alpha), l.d * np.cos(l.alpha)]) for l in links]

    w = np.zeros(3)
    wd = np.zeros(3)
    vd = np.asarray(gravity, dtype=float).copy()
    F, N = [], []
    for i in range(n):
        Rt = R[i].T
        wd = Rt @ (wd + _Z * qdd[i] + np.cross(w, _Z * qd[i]))
        w = Rt @ (w + _Z * qd[i])
        vd = Rt @ vd + np.cross(wd, p[i]) + np.cross(w, np.cross(w, p[i]))
        m, r, I = bodies[i]
        vc = vd + np.cross(wd, r) + np.cross(w, np.cross(w, r))
        F.append(m * vc)
        N.append(I @ wd + np.cross(w, I @ w))

    tau = np.zeros(n)
    f_next = np.zeros(3)
    n_next = np.zeros(3)
    for i in reversed(range(n)):
        R_next = R[i + 1] if i + 1 < n else np.eye(3)
        f_child = R_next @ f_next
        m, r, I = bodies[i]
        n_i = N[i] + np.cross(p[i] + r, F[i]) + R_next @ n_next + np.cross(p[i], f_child)
        f_i = F[i] + f_child
        link = links[i]
        tau[i] = n_i @ (R[i].T @ _Z)
        if motor_inertia:
            tau[i] += link.Jm * link.G**2 * qdd[i]
        if viscous:
            tau[i] += link.B * link.G**2 * qd[i]
        if coulomb and qd[i] != 0.0:
            tau[i] += abs(link.G) * (link.Tc[0] if qd[i] > 0.0 else link.Tc[1])
        f_next, n_next = f_i, n_i
    return tau


def inertia_matrix(links, q, *, payload=None, motor_inertia=True) -> np.ndarray:
    """M(q): columns of ``rne`` with unit accelerations, zero velocity and gravity."""
    n = len(links)
    zero = np.zeros(n)
    return np.column_stack([
        rne(links, q, zero, np.eye(n)[j], np.zeros(3), payload=payload,
            motor_inertia=motor_inertia, viscous=False)
        for j in range(n)])


def coriolis_vector(links, q, qd, *, payload=None) -> np.ndarray:
    """C(q, q̇) q̇: ``rne`` with zero acceleration, no gravity, no friction."""
    n = len(links)
    return rne(links, q, qd, np.zeros(n), np.zeros(3), payload=payload, viscous=False)


def gravity_load(links, q, *, payload=None, gravity=GRAVITY_UP) -> np.ndarray:
    """g(q): ``rne`` at rest (Corke's ``gravload``)."""
    n = len(links)
    return rne(links, q, np.zeros(n), np.zeros(n), gravity, payload=payload, viscous=False)


def fkine(links, q) -> np.ndarray:
    """Base-to-frame-n pose, product of :math:`R_z(q)T_z(d)T_x(a)R_x(\\alpha)`, (4, 4)."""
    T = np.eye(4)
    for link, qi in zip(links, q):
        A = np.eye(4)
        A[:3, :3] = _rot_z(qi) @ _rot_x(link.alpha)
        A[:3, 3] = [link.a * np.cos(qi), link.a * np.sin(qi), link.d]
        T = T @ A
    return T


def jacob0(links, q) -> np.ndarray:
    """Geometric Jacobian of frame n's origin in the base frame, rows (v, ω), (6, n)."""
    n = len(links)
    frames = [np.eye(4)]
    for i in range(n):
        frames.append(frames[-1] @ fkine(links[i:i + 1], q[i:i + 1]))
    p_end = frames[-1][:3, 3]
    J = np.zeros((6, n))
    for i in range(n):
        z = frames[i][:3, 2]
        J[:3, i] = np.cross(z, p_end - frames[i][:3, 3])
        J[3:, i] = z
    return J
