"""3D views of a run with Meshcat: the visualizer hook, the end-effector paths.

Meshcat is Drake's browser visualizer; it serves the scene from a local web
server (``http://localhost:7000`` or the next free port) and needs no network.
``Meshcat.StaticHtml()`` inlines the viewer's JavaScript and the recorded
animation in one page, so the exported file plays back offline.

The visualizer is added to the closed loop through the ``extend=`` hook of
:func:`drake_ff.sim.closed_loop.build_closed_loop`. Its periodic publish events
(every ``publish_period`` seconds of simulated time) make the error-controlled
integrator stop at those instants, so a visualized run takes slightly
different steps from a plain one; its logs match the plain run to the
integrator's accuracy, not bit for bit.

The standalone HTML replay of a run is
:func:`drake_ff.studies.animation.record_animation`.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Rgba

from drake_ff.sim.closed_loop import ClosedLoop, Results

#: Meshcat scene paths of the two end-effector paths.
DESIRED_PATH = "/drake_ff/ee_desired"
ACTUAL_PATH = "/drake_ff/ee_actual"
#: Colours: desired path green, actual path orange-red.
DESIRED_RGBA = Rgba(0.1, 0.7, 0.2, 1.0)
ACTUAL_RGBA = Rgba(0.9, 0.3, 0.1, 1.0)
#: Most vertices drawn per path; longer logs are thinned evenly (the page
#: carries every vertex, and a few thousand already trace the path smoothly).
MAX_PATH_POINTS = 2000
#: Visualizer publish period [s] of simulated time (64 frames per second).
PUBLISH_PERIOD = 1.0 / 64.0
#: Camera position [m] in Drake's z-up world frame: in front of the arm and
#: above the shoulder, looking at the origin (Meshcat's orbit target), so the
#: whole arm and its paths fit the default window.
CAMERA_POSITION = (1.4, -1.5, 1.2)


def _add_visualizer(meshcat: Meshcat, holder: dict):
    """An ``extend`` hook adding a MeshcatVisualizer; ``holder`` gets its handle."""

    def extend(builder, plant, scene_graph):
        params = MeshcatVisualizerParams(publish_period=PUBLISH_PERIOD)
        holder["visualizer"] = MeshcatVisualizer.AddToBuilder(
            builder, scene_graph, meshcat, params
        )

    return extend


def live_meshcat_extend(meshcat: Meshcat | None = None):
    """A Meshcat server and the ``extend`` hook that shows a run in it live.

    For ``drake-ff simulate --meshcat``::

        meshcat, extend = live_meshcat_extend()
        print(f"Meshcat: {meshcat.web_url()}")
        loop = build_closed_loop(cfg, extend=extend)
        res = simulate(cfg, loop=loop)
        draw_paths(meshcat, loop, res)  # optional: the end-effector paths

    Without a realtime rate the run is over in a fraction of a second; set
    ``simulator.set_target_realtime_rate(1.0)`` (or record and replay with
    :func:`record_animation`) to watch it.

    Args:
        meshcat: an existing Meshcat; default a new one on localhost (port
            7000 or the next free one).

    Returns:
        ``(meshcat, extend)``: ``extend(builder, plant, scene_graph)`` adds a
        MeshcatVisualizer publishing every ``PUBLISH_PERIOD`` s of simulated
        time; pass it as ``build_closed_loop(cfg, extend=extend)``.
    """
    meshcat = Meshcat() if meshcat is None else meshcat
    return meshcat, _add_visualizer(meshcat, {})


def end_effector_paths(plant, q: np.ndarray, q_desired: np.ndarray, frame=None):
    """World positions [m] of the end-effector frame along two joint paths.

    Args:
        plant: a finalized arm plant (kind "actuated" or "bare").
        q: actual joint angles [rad], N x nq.
        q_desired: desired joint angles [rad], N x nq.
        frame: the end-effector frame of ``plant`` (default: the default
            robot's, found by name).

    Returns:
        ``(desired, actual)``, each 3 x N [m] (Meshcat's vertex layout).

    Raises:
        ConfigError: the plant has no end-effector frame.
    """
    if frame is None:
        from drake_ff.robots import get_robot

        frame = get_robot().end_effector_frame(plant)
    context = plant.CreateDefaultContext()

    def positions(path):
        out = np.empty((3, len(path)))
        for k, qk in enumerate(path):
            plant.SetPositions(context, qk)
            out[:, k] = frame.CalcPoseInWorld(context).translation()
        return out

    return positions(np.asarray(q_desired)), positions(np.asarray(q))


def _thin(n: int, most: int) -> np.ndarray:
    """Indices of at most ``most`` evenly spread samples, first and last kept."""
    if n <= most:
        return np.arange(n)
    return np.unique(np.linspace(0, n - 1, most).round().astype(int))


def draw_paths(meshcat: Meshcat, loop: ClosedLoop, results: Results, frame=None):
    """Draws the desired and actual end-effector paths as lines in ``meshcat``.

    Args:
        meshcat: the Meshcat to draw in.
        loop: the closed loop that produced ``results`` (its plant gives the
            forward kinematics).
        results: the run's logs (q and q_desired [rad]).
        frame: the plant's end-effector frame (as for
            :func:`end_effector_paths`).

    Returns:
        ``(desired, actual)`` end-effector positions [m], 3 x M each, as drawn.
    """
    keep = _thin(results.t.size, MAX_PATH_POINTS)
    desired, actual = end_effector_paths(
        loop.plant, results.q[keep], results.q_desired[keep], frame
    )
    meshcat.SetLine(DESIRED_PATH, desired, line_width=3.0, rgba=DESIRED_RGBA)
    meshcat.SetLine(ACTUAL_PATH, actual, line_width=3.0, rgba=ACTUAL_RGBA)
    return desired, actual


def set_camera(meshcat: Meshcat, position=CAMERA_POSITION) -> None:
    """Places the viewer's camera at ``position`` [m] (Drake world frame).

    ``SetCameraPose`` would be simpler, but it is a message to open browsers
    only: ``StaticHtml()`` replays the scene tree, so the camera is set as a
    property of the scene's default camera instead. Its ``position`` is in
    three.js's y-up frame, hence the axis swap.
    """
    x, y, z = position
    meshcat.SetProperty("/Cameras/default/rotated/<object>", "position", [x, z, -y])
