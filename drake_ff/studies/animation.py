"""A run recorded in Meshcat and written as one standalone HTML page.

``Meshcat.StaticHtml()`` inlines the viewer's JavaScript and the recorded
animation in one page, so the exported file plays back offline (the
visualizer hook and the paths: :mod:`drake_ff.sim.meshcat`).

Typical use::

    from drake_ff.studies.animation import record_animation
    out = record_animation(cfg, "results/anim")   # writes animation.html
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat

from drake_ff import files as io
from drake_ff.config import LoopSpec
from drake_ff.errors import ConfigError
from drake_ff.sim.closed_loop import Results, build_closed_loop, simulate
from drake_ff.sim.meshcat import _add_visualizer, draw_paths, set_camera

log = logging.getLogger(__name__)

#: File name of the exported page inside the output folder.
HTML_NAME = "animation.html"


def _check_scenario(cfg: LoopSpec) -> None:
    if cfg.scenario != "paper":
        raise ConfigError(
            f"scenario = {cfg.scenario!r} has no arm to show (the rotors have no "
            "visual geometry); allowed: 'paper'"
        )


@dataclass
class Animation:
    """What :func:`record_animation` made."""

    #: The written page.
    html_path: Path
    #: The run's logs.
    results: Results
    #: End-effector paths [m], 3 x M each, as drawn.
    desired_path: np.ndarray
    actual_path: np.ndarray
    #: Size of the page [bytes].
    html_bytes: int


def record_animation(
    cfg: LoopSpec,
    out_dir,
    *,
    meshcat: Meshcat | None = None,
    monitors=(),
) -> Animation:
    """Simulates ``cfg`` with Meshcat recording and writes ``animation.html``.

    The page shows the arm's visual geometry moving as simulated, plus
    the desired (green) and actual (orange) end-effector paths as lines. It
    is written atomically, replacing an earlier ``animation.html`` in
    ``out_dir``.

    Args:
        cfg: the configuration (scenario "paper": the arm must be there).
        out_dir: the output folder, created as needed.
        meshcat: an existing Meshcat to record into; default a new one.
        monitors: simulator monitors (e.g. a progress bar), as for
            :func:`drake_ff.sim.closed_loop.simulate`.

    Raises:
        ConfigError: a scenario without the arm, or an unusable folder.
    """
    _check_scenario(cfg)
    out_dir = io.ensure_dir(out_dir)
    meshcat = Meshcat() if meshcat is None else meshcat
    holder: dict = {}
    loop = build_closed_loop(cfg, extend=_add_visualizer(meshcat, holder))
    visualizer = holder["visualizer"]
    visualizer.StartRecording()
    results = simulate(cfg, loop=loop, monitors=monitors)
    visualizer.StopRecording()
    visualizer.PublishRecording()
    # The recording holds only the bodies' poses; the paths and the camera
    # are static scene objects, which StaticHtml() carries as well.
    frame = cfg.robot.resolve().end_effector_frame(loop.plant)
    desired, actual = draw_paths(meshcat, loop, results, frame)
    set_camera(meshcat)
    html = meshcat.StaticHtml()
    path = io.atomic_write_text(out_dir / HTML_NAME, html)
    # The caller (drake-ff animate) reports the file once; this is for -v.
    log.debug("wrote %s (%.1f MB)", path, len(html) / 1e6)
    return Animation(
        html_path=path,
        results=results,
        desired_path=desired,
        actual_path=actual,
        html_bytes=len(html.encode()),
    )
