r"""The joint trajectories the Puma report tracks (document 001, chapters 1-4).

* **Chapter 1** (:func:`chapter1_path`, :func:`chapter1_trajectory`): the flange moves along a
  straight segment or a horizontal circle (:func:`workspace_path`, timed by a trapezoidal
  profile) with the wrist held at :math:`q_4 = q_6 = 0` and a fixed :math:`q_5`.  The flange
  origin is the wrist centre (:math:`d_6 = 0`), so the path fixes :math:`q_1, q_2, q_3` (one
  arm/elbow branch); the tool orientation at each sample is the one of
  :math:`[q_1, q_2, q_3, 0, q_5, 0]` (:func:`wrist_held_poses`).  The pose path is then mapped
  back to joint space by :func:`~drake_robctl.planners.to_joint_trajectory` (all analytic
  solutions, one branch, continuity).  Chapter 2 tracks the segment (or the circle) at
  :math:`q_5 = \pi/4`.
* **Chapters 3-4** (:func:`chapter3_trajectory`): the quintic ``jtraj`` from
  :data:`Q_INIT` to :data:`Q_FINAL`.

The defaults are the report's settings as the experiments ``ch1-*`` use them
(:data:`CHAPTER1_DURATION`, :data:`CHAPTER1_SAMPLES`, :data:`CHAPTER1_LINE`,
:data:`CHAPTER1_CIRCLE`).
"""

from __future__ import annotations

import functools
import warnings
from dataclasses import dataclass

import numpy as np

from drake_robctl.kinematics import puma560 as kin
from drake_robctl.planners.cartesian import SingularPathWarning, to_joint_trajectory
from drake_robctl.planners.joint_space import jtraj, lspb
from drake_robctl.planners.trajectory import CartesianTrajectory, JointTrajectory
from drake_robctl.validation import check_positive

__all__ = [
    "CHAPTER1_DURATION", "CHAPTER1_SAMPLES", "CHAPTER1_LINE", "CHAPTER1_CIRCLE", "Q_START",
    "Q_INIT", "Q_FINAL", "CHAPTER3_SAMPLES", "Chapter1Path", "workspace_path",
    "wrist_held_poses", "chapter1_path", "chapter1_trajectory", "chapter3_trajectory",
]

#: Time to travel a chapter 1 path (s) and its number of samples (the report's n_step).
CHAPTER1_DURATION = 10.0
CHAPTER1_SAMPLES = 101
#: Geometry of the chapter 1 straight segment (m): start and end points of the flange.
CHAPTER1_LINE = {"start": (0.60, -0.30, 0.05), "end": (0.40, 0.30, 0.30)}
#: Geometry of the chapter 1 circle (m): centre (horizontal circle) and radius.
CHAPTER1_CIRCLE = {"centre": (0.55, 0.0, 0.10), "radius": 0.15}
#: The configuration the chapter 1 IK starts from: qn, with q3 inside its limits (rad).
Q_START = (0.0, np.pi / 4, -np.pi, 0.0, np.pi / 4, 0.0)

#: The chapter 3 move's start and end configurations (rad).
Q_INIT = (0.0, 0.1, 0.0, 0.0, 0.1, 0.0)
Q_FINAL = (0.2, 0.3, 0.1, 0.4, 0.25, 0.35)
#: Samples of the chapter 3 jtraj (its interpolant is the exact quintic; samples serve plots
#: and the choice of ρ).
CHAPTER3_SAMPLES = 201

_KINDS = ("line", "circle")


def _check_kind(kind: str) -> str:
    if kind not in _KINDS:
        raise ValueError(f"kind must be 'line' or 'circle', got {kind!r}")
    return kind


def workspace_path(kind: str, t, *, start=CHAPTER1_LINE["start"], end=CHAPTER1_LINE["end"],
                   centre=CHAPTER1_CIRCLE["centre"], radius=CHAPTER1_CIRCLE["radius"]) -> np.ndarray:
    r"""Flange positions (N, 3) along the chapter 1 line or circle, timed by a trapezoidal profile.

    .. math::

        s = \mathrm{lspb}(0, 1, t), \qquad
        p(s) = p_0 + s\,(p_1 - p_0) \ \text{(line)}, \qquad
        p(s) = c + r\,[\cos 2\pi s,\ \sin 2\pi s,\ 0] \ \text{(circle)}

    Parameters
    ----------
    kind : {"line", "circle"}
    t : (N,) array
        Sample times; the profile runs from ``t[0]`` to ``t[-1]``.
    start, end : 3 floats
        Segment end points (m), used for ``"line"``.
    centre, radius : 3 floats, float
        Circle centre (m) and radius (m, > 0), used for ``"circle"``.
    """
    s, _, _ = lspb(0.0, 1.0, np.asarray(t, float))
    if _check_kind(kind) == "line":
        p0, p1 = np.asarray(start), np.asarray(end)
        return p0 + np.outer(s, p1 - p0)
    radius = check_positive("radius", radius)
    phi = 2.0 * np.pi * s
    return np.asarray(centre) + radius * np.column_stack([np.cos(phi), np.sin(phi),
                                                          np.zeros_like(phi)])


def wrist_held_poses(positions: np.ndarray, q5: float, branch: str = "ru"):
    """Poses with the wrist at ``[0, q5, 0]`` and the arm on ``branch`` (2 letters) at each position.

    Returns
    -------
    T : (M, 4, 4) array
        Poses of the samples that have a solution on the branch.
    q : (M, 6) array
        Their configurations.
    failures : list of int
        Sample indices where no solution of the branch exists (out of reach).
    """
    T, Q, failures = [], [], []
    q_prev = np.array(Q_START)
    for k, p in enumerate(positions):
        target = np.eye(4)
        target[:3, 3] = p
        sols = kin.ikine_analytic(target)
        sols = np.array([s for s in sols if kin.classify_configuration(s)[:2] == branch])
        if sols.size == 0:
            failures.append(k)
            continue
        q = kin.closest_solution(sols, q_prev)
        q = np.array([q[0], q[1], q[2], 0.0, q5, 0.0])
        T.append(kin.fkine(q))
        Q.append(q)
        q_prev = q
    return np.array(T), np.array(Q), failures


@dataclass(frozen=True)
class Chapter1Path:
    """A chapter 1 path, in the workspace and in joint space.

    Attributes
    ----------
    t : (N,) array
        Sample times (s).
    positions : (N, 3) array
        Flange positions (m).
    poses : (N, 4, 4) array
        Flange poses (wrist held).
    trajectory : JointTrajectory
        The joint trajectory (one IK branch, spline velocities).
    singular_path_warnings : int
        How many :class:`~drake_robctl.planners.SingularPathWarning` the conversion raised.
    """

    t: np.ndarray
    positions: np.ndarray
    poses: np.ndarray
    trajectory: JointTrajectory
    singular_path_warnings: int


def chapter1_path(kind: str = "line", q5: float = np.pi / 4, *,
                  duration: float = CHAPTER1_DURATION, samples: int = CHAPTER1_SAMPLES,
                  start=CHAPTER1_LINE["start"], end=CHAPTER1_LINE["end"],
                  centre=CHAPTER1_CIRCLE["centre"],
                  radius=CHAPTER1_CIRCLE["radius"]) -> Chapter1Path:
    """The chapter 1 line or circle with the wrist held at ``q5``, converted to joint space.

    Parameters
    ----------
    kind : {"line", "circle"}
    q5 : float
        Wrist angle held along the path (rad; q4 = q6 = 0).
    duration : float
        Time to travel the path (s), > 0.
    samples : int
        Number of path samples, ≥ 3.
    start, end, centre, radius
        Geometry, as :func:`workspace_path`.

    Returns
    -------
    Chapter1Path

    Raises
    ------
    ValueError
        If a sample is out of reach on the arm branch (the message names the first one), or
        for a bad ``kind``, ``duration`` or ``samples``.
    """
    duration = check_positive("duration", duration)
    if int(samples) != samples or samples < 3:
        raise ValueError(f"samples must be an integer >= 3, got {samples!r}")
    t = np.linspace(0.0, duration, int(samples))
    positions = workspace_path(kind, t, start=start, end=end, centre=centre, radius=radius)
    T, Q, failures = wrist_held_poses(positions, q5)
    if failures:
        k = failures[0]
        raise ValueError(f"the {kind} is out of reach from sample {k} (t = {t[k]:.3g} s, "
                         f"position {np.round(positions[k], 4).tolist()}); choose another path")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SingularPathWarning)
        traj = to_joint_trajectory(CartesianTrajectory(t, T), q_start=Q[0], velocity="spline")
    singular = sum(issubclass(w.category, SingularPathWarning) for w in caught)
    return Chapter1Path(t, positions, T, traj, singular)


@functools.lru_cache(maxsize=8)
def _cached_trajectory(kind, q5, duration, samples, start, end, centre, radius):
    return chapter1_path(kind, q5, duration=duration, samples=samples, start=start, end=end,
                         centre=centre, radius=radius).trajectory


def chapter1_trajectory(kind: str = "line", q5: float = np.pi / 4, *,
                        duration: float = CHAPTER1_DURATION, samples: int = CHAPTER1_SAMPLES,
                        start=CHAPTER1_LINE["start"], end=CHAPTER1_LINE["end"],
                        centre=CHAPTER1_CIRCLE["centre"],
                        radius=CHAPTER1_CIRCLE["radius"]) -> JointTrajectory:
    """The joint trajectory of :func:`chapter1_path` (chapters 2-4 track it).

    The IK conversion takes about 1.5 s; :class:`JointTrajectory` is immutable, so the last
    few results are cached (by their arguments).
    """
    return _cached_trajectory(_check_kind(kind), float(q5), float(duration), int(samples),
                              tuple(map(float, start)), tuple(map(float, end)),
                              tuple(map(float, centre)), float(radius))


def chapter3_trajectory(q_init=Q_INIT, q_final=Q_FINAL, trajectory_time: float = 2.0) -> JointTrajectory:
    """The report's ``jtraj`` move from ``q_init`` to ``q_final`` in ``trajectory_time`` s."""
    trajectory_time = check_positive("trajectory_time", trajectory_time)
    return jtraj(np.asarray(q_init, float), np.asarray(q_final, float),
                 np.linspace(0.0, trajectory_time, CHAPTER3_SAMPLES))
