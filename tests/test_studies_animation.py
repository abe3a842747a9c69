"""The Meshcat animation: its content, and the exported page in a real browser.

The browser test opens ``animation.html`` in headless Chromium (the
``browser`` fixture of conftest.py: Debian's ``chromium`` package, WebGL
through SwiftShader, driven over the Chrome DevTools Protocol), waits until
the robot's meshes are in the three.js scene, takes a screenshot, and checks
that the page raised no JavaScript error and that the robot's blue pixels are
there. Without a browser it skips with the reason.
"""

from __future__ import annotations

import io as stdio
import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from drake_ff.cli import main
from drake_ff.config import load_config, replace
from drake_ff.errors import ConfigError
from drake_ff.robots import make_plant, model_file
from drake_ff.sim.meshcat import end_effector_paths
from drake_ff.studies.animation import HTML_NAME, record_animation

PUMA560_URDF = "puma560.urdf"

#: Simulated time [s] of the recorded test run: long enough for the arm to
#: move visibly (theta_d(0.5) = 0.25 rad), short enough to stay fast.
DURATION = 0.5
#: Counts the robot's meshes (under Meshcat's "visualizer" prefix) and the
#: path lines (under "drake_ff") in the three.js scene; null before the viewer
#: exists.
SCENE_PROBE = """(() => {
  if (typeof viewer === 'undefined') return null;
  const under = (o, name) => { for (let x = o; x; x = x.parent) {
    if (x.name === name) return true; } return false; };
  let meshes = 0, lines = 0;
  viewer.scene.traverse(o => {
    if (o.isMesh && under(o, 'visualizer')) meshes++;
    if (o.isLine && under(o, 'drake_ff')) lines++;
  });
  return {meshes: meshes, lines: lines};
})()"""
#: The robot's visual geometries, one three.js mesh each once loaded.
N_VISUALS = sum(1 for _ in ET.parse(model_file(PUMA560_URDF)).iter("visual"))
#: Blue-enough pixels (the arm's links are blue) the screenshot must hold: the
#: links cover about 2 % of the 800 x 600 window (~10^4 pixels) at the
#: default camera; a blank or grey page has none.
MIN_BLUE_PIXELS = 2000

# Standard DH data of the PUMA 560 (Corke & Armstrong-Helouvry 1994) [m]:
# a2, a3, d3, d4, and the shoulder height of models/puma560/puma560.urdf's base.
A2, A3, D3, D4 = 0.4318, 0.0203, 0.15005, 0.4318
SHOULDER_HEIGHT = 0.67183


@pytest.fixture(scope="module")
def animation(tmp_path_factory):
    cfg = replace(load_config(), **{"simulation.duration": DURATION})
    return record_animation(cfg, tmp_path_factory.mktemp("anim"))


def test_end_effector_at_zero_matches_dh_data():
    plant = make_plant(kind="bare")
    desired, actual = end_effector_paths(plant, np.zeros((1, 6)), np.zeros((1, 6)))
    expected = [A2 + A3, -D3, SHOULDER_HEIGHT + D4]
    np.testing.assert_allclose(
        desired[:, 0], expected, atol=1e-6, err_msg="FK of q = 0 vs DH data [m]"
    )
    np.testing.assert_allclose(actual, desired, err_msg="same q, same position")


def test_paths_follow_the_run(animation):
    res = animation.results
    d, a = animation.desired_path, animation.actual_path
    assert d.shape == a.shape == (3, res.t.size), f"path shapes {d.shape}, {a.shape}"
    gap = np.linalg.norm(d - a, axis=0)
    # The arm tracks within ~1e-4 rad, so its hand within ~1e-4 m; a nonzero
    # gap shows the actual path comes from the logged q, not from q_desired.
    assert 0 < gap.max() < 1e-3, f"max |p_desired - p_actual| = {gap.max()} m"
    travel = np.linalg.norm(d[:, -1] - d[:, 0])
    assert travel > 0.05, f"the hand moved only {travel} m in {DURATION} s"


def test_page_is_standalone(animation):
    html = animation.html_path.read_text()
    assert animation.html_path.name == HTML_NAME, animation.html_path
    # The viewer's JavaScript is inlined (about 2 MB), so it plays offline.
    assert animation.html_bytes > 1_000_000, f"{animation.html_bytes} bytes"
    assert "<script src=" not in html.replace(" ", ""), "page loads an external script"


def test_live_view_hook_keeps_the_run(animation):
    from drake_ff.sim.closed_loop import build_closed_loop, simulate
    from drake_ff.sim.meshcat import live_meshcat_extend

    cfg = replace(load_config(), **{"simulation.duration": DURATION})
    meshcat, extend = live_meshcat_extend()
    loop = build_closed_loop(cfg, extend=extend)
    names = [s.get_name() for s in loop.diagram.GetSystems()]
    assert sum("meshcat_visualizer" in n for n in names) == 1, names
    assert meshcat.web_url().startswith("http://localhost:"), meshcat.web_url()
    live = simulate(cfg, loop=loop)
    plain = simulate(cfg)
    # The visualizer's publish events change the integrator's steps, not the
    # trajectory beyond the integration accuracy.
    q_live = np.array([np.interp(plain.t, live.t, c) for c in live.q.T]).T
    gap = np.abs(q_live - plain.q).max()
    assert gap < 1e-5, f"live-view run differs from the plain run by {gap} rad"


def test_no_load_scenario_is_refused(tmp_path):
    cfg = replace(load_config(), scenario="no-load")
    with pytest.raises(ConfigError, match="no-load") as err:
        record_animation(cfg, tmp_path)
    assert "'paper'" in str(err.value), f"message names no alternative: {err.value}"


def test_animate_command_writes_page_and_metadata(tmp_path, capsys):
    cfg_file = tmp_path / "short.yaml"
    cfg_file.write_text(f"simulation:\n  duration: {DURATION / 5}\n")
    out = tmp_path / "new" / "folder"
    assert main(["animate", "--config", str(cfg_file), "--out", str(out)]) == 0
    meta = json.loads((out / "animation.json").read_text())
    duration = meta["metadata"]["config"]["simulation"]["duration"]
    assert duration == DURATION / 5, f"metadata duration {duration}"
    assert (out / HTML_NAME).stat().st_size > 1_000_000, "page too small"
    assert "package_versions" in meta["metadata"], sorted(meta["metadata"])
    err = max(meta["summary"]["max_abs_tracking_error"])
    assert err < 1.4e-3, f"max tracking error {err} rad above the paper's bound"
    # A second run into the same folder replaces the files, leaving no temp.
    assert main(["animate", "--config", str(cfg_file), "--out", str(out)]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == ["animation.html", "animation.json"], names


# --- the browser ---------------------------------------------------------


def blue_pixels(png: bytes) -> int:
    """Pixels clearly bluer than grey (the arm's links; the background is grey)."""
    from PIL import Image

    rgb = np.asarray(Image.open(stdio.BytesIO(png)).convert("RGB")).astype(int)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return int(np.count_nonzero((b > r + 60) & (b > g + 30)))


@pytest.mark.browser
def test_page_renders_the_robot_in_chromium(browser, animation, tmp_path):
    report = browser.open(
        animation.html_path,
        tmp_path,
        probe=SCENE_PROBE,
        ready=lambda scene: bool(scene) and scene["meshes"] >= N_VISUALS,
    )
    (tmp_path / "screenshot.png").write_bytes(report.png)
    assert report.errors == [], f"JavaScript errors: {report.errors}"
    assert report.value is not None, "the page never created the Meshcat viewer"
    assert report.value["meshes"] == N_VISUALS, (
        f"{report.value['meshes']} robot meshes in the scene after "
        f"{report.load_s:.1f} s; the model has {N_VISUALS} visual geometries"
    )
    assert report.value["lines"] == 2, f"{report.value['lines']} end-effector paths"
    n_blue = blue_pixels(report.png)
    assert n_blue > MIN_BLUE_PIXELS, (
        f"only {n_blue} robot-blue pixels in the screenshot ({tmp_path}/screenshot.png)"
    )


@pytest.mark.browser
def test_browser_harness_catches_errors_and_blank_pages(browser, tmp_path):
    # The harness must see what it is meant to catch: an uncaught exception,
    # console.error, and a page with no robot in it.
    page = tmp_path / "broken.html"
    page.write_text(
        "<html><body style='background:#888'><script>"
        "console.error('deliberate console error');"
        "setTimeout(() => missingFunction(), 10);"
        "</script></body></html>"
    )
    report = browser.open(page, tmp_path, probe=SCENE_PROBE)
    text = " | ".join(report.errors)
    assert len(report.errors) >= 2, f"errors seen: {report.errors}"
    assert "deliberate console error" in text, text
    assert "missingFunction" in text, text
    assert blue_pixels(report.png) == 0, "a grey page has no robot pixels"
