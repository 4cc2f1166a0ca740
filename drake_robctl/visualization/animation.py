"""Self-contained Meshcat HTML animations of a plant moving along logged positions.

One :class:`~pydrake.geometry.Meshcat` server is shared per thread (each instance holds a
port; Drake requires it to be destroyed in the thread that made it); every animation clears it, replays the positions through a
:class:`~pydrake.geometry.MeshcatVisualizer` into a recording, and exports
``Meshcat.StaticHtml()`` (which embeds the viewer, so the file opens offline).

Drake's Meshcat always serves its page (there is no server-less mode), but nobody connects to
it here: it listens on ``localhost`` only, and its "Meshcat listening for connections at ..."
announcement is silenced, since the user only gets the static HTML files.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from pathlib import Path

import numpy as np
from pydrake.geometry import (
    Meshcat,
    MeshcatParams,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Role,
)
from pydrake.systems.framework import DiagramBuilder

from ..atomic_io import atomic_write_text

__all__ = ["shared_meshcat", "animation_html", "write_animation"]

_SHARED = threading.local()


def shared_meshcat() -> Meshcat:
    """This thread's Meshcat instance (created on first use, on localhost, quietly).

    One per thread, not per process: Drake aborts the process if a Meshcat is destroyed in
    another thread than the one that made it, and a worker of a parallel report or sweep runs
    its experiments in a thread of its own.  A thread's instance goes with the thread.
    """
    meshcat = getattr(_SHARED, "meshcat", None)
    if meshcat is None:
        drake_log = logging.getLogger("drake")  # pydrake routes Drake's log here
        level = drake_log.level
        drake_log.setLevel(logging.WARNING)  # only the "listening at ..." line is INFO
        try:
            meshcat = _SHARED.meshcat = Meshcat(MeshcatParams(host="localhost"))
        finally:
            drake_log.setLevel(level)
    return meshcat


def _frame_times(times: np.ndarray, fps: float) -> np.ndarray:
    t0, t1 = float(times[0]), float(times[-1])
    n = max(2, int(np.ceil((t1 - t0) * fps)) + 1)
    return np.linspace(t0, t1, n)


def animation_html(build_scene: Callable, times, positions, *, fps: float = 30.0,
                   on_frame: Callable | None = None, setup: Callable | None = None,
                   camera: tuple | None = None) -> str:
    """Replay ``positions`` of the plant made by ``build_scene`` and return the HTML.

    Parameters
    ----------
    build_scene : callable
        ``build_scene(builder) -> (plant, scene_graph)``: adds the (finalized) plant with its
        visual geometry to the builder.
    times : array (N,)
        Increasing sample times (s).
    positions : array (N, plant.num_positions())
        Generalized positions at those times (linearly interpolated between samples).
    fps : float
        Frames per second of the recording.
    on_frame : callable, optional
        ``on_frame(meshcat, t, k)`` called at every frame, for extra objects animated with
        ``time_in_recording=t`` (e.g. a lit area growing).
    setup : callable, optional
        ``setup(meshcat)`` called once before recording, to add static objects.
    camera : tuple, optional
        ``(camera_position, target)`` in world coordinates.
    """
    times = np.asarray(times, dtype=float)
    positions = np.atleast_2d(np.asarray(positions, dtype=float))
    if positions.shape[0] != times.shape[0]:
        raise ValueError(f"positions must have one row per time: {positions.shape[0]} rows for "
                         f"{times.shape[0]} times")
    meshcat = shared_meshcat()
    meshcat.Delete()
    meshcat.DeleteRecording()
    builder = DiagramBuilder()
    plant, scene_graph = build_scene(builder)
    visualizer = MeshcatVisualizer.AddToBuilder(
        builder, scene_graph, meshcat,
        MeshcatVisualizerParams(role=Role.kIllustration, publish_period=1.0 / fps))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    if setup is not None:
        setup(meshcat)
    if camera is not None:
        meshcat.SetCameraPose(np.asarray(camera[0], float), np.asarray(camera[1], float))
    visualizer.StartRecording(set_transforms_while_recording=False)
    frame_times = _frame_times(times, fps)
    for k, t in enumerate(frame_times):
        q = np.array([np.interp(t, times, positions[:, j]) for j in range(positions.shape[1])])
        context.SetTime(t - times[0])
        plant.SetPositions(plant_context, q)
        diagram.ForcedPublish(context)
        if on_frame is not None:
            on_frame(meshcat, t - times[0], k)
    visualizer.StopRecording()
    visualizer.PublishRecording()
    html = meshcat.StaticHtml()
    meshcat.DeleteRecording()
    return html


def write_animation(path: str | Path, build_scene: Callable, times, positions, **kwargs) -> Path:
    """:func:`animation_html` written atomically to ``path``."""
    return atomic_write_text(path, animation_html(build_scene, times, positions, **kwargs))
