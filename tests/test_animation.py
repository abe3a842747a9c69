"""The Meshcat animation: its content, and the exported page in a real browser.

The browser test opens ``animation.html`` in headless Chromium (Debian's
``chromium`` package; WebGL through SwiftShader, in software), drives it over
the Chrome DevTools Protocol (a few messages over a websocket, with tornado's
client, which dask[distributed] already installs), waits until the robot's
meshes are in the three.js scene, takes a screenshot, and checks that the
page raised no JavaScript error and that the robot's blue pixels are there.
Without a browser it skips with the reason.
"""

from __future__ import annotations

import asyncio
import base64
import io as stdio
import json
import shutil
import subprocess
import time
import urllib.request
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from drake_ff.cli import main
from drake_ff.config import load_config, replace
from drake_ff.errors import ConfigError
from drake_ff.output.animation import HTML_NAME, end_effector_paths, record_animation
from drake_ff.robots.puma560.paths import PUMA560_URDF, model_file
from drake_ff.robots.puma560.plant import make_plant

#: Simulated time [s] of the recorded test run: long enough for the arm to
#: move visibly (theta_d(0.5) = 0.25 rad), short enough to stay fast.
DURATION = 0.5
BROWSERS = ("chromium", "chromium-browser", "google-chrome")
#: Flags of a headless Chromium with software WebGL and no network chatter.
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-dev-shm-usage",
    "--remote-debugging-port=0",
)
WINDOW = (800, 600)
#: Seconds the browser may take to start and to load the scene.
START_TIMEOUT_S = 30.0
LOAD_TIMEOUT_S = 60.0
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
# a2, a3, d3, d4, and the shoulder height of models/puma560.urdf's base.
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
    from drake_ff.output.animation import live_meshcat_extend
    from drake_ff.sim.closed_loop import build_closed_loop, simulate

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


def find_browser() -> str | None:
    for name in BROWSERS:
        path = shutil.which(name)
        if path:
            return path
    return None


class PageReport:
    """What the browser saw: JavaScript errors, scene counts, a screenshot."""

    def __init__(self, errors, scene, png: bytes, load_s: float):
        self.errors = errors
        self.scene = scene
        self.png = png
        self.load_s = load_s


async def _drive(ws_url: str, page_url: str, wait_for_scene: bool) -> PageReport:
    from tornado.websocket import websocket_connect

    conn = await websocket_connect(ws_url, max_message_size=64 << 20)
    events = []
    counter = iter(range(1, 1 << 30))

    async def call(method, **params):
        my_id = next(counter)
        await conn.write_message(
            json.dumps({"id": my_id, "method": method, "params": params})
        )
        while True:
            raw = await asyncio.wait_for(conn.read_message(), LOAD_TIMEOUT_S)
            if raw is None:
                raise RuntimeError(f"DevTools closed the connection during {method}")
            msg = json.loads(raw)
            if msg.get("id") == my_id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            events.append(msg)

    try:
        for domain in ("Runtime", "Log", "Page"):
            await call(f"{domain}.enable")
        await call(
            "Emulation.setDeviceMetricsOverride",
            width=WINDOW[0],
            height=WINDOW[1],
            deviceScaleFactor=1,
            mobile=False,
        )
        start = time.monotonic()
        await call("Page.navigate", url=page_url)
        scene = None
        while time.monotonic() - start < LOAD_TIMEOUT_S:
            result = await call(
                "Runtime.evaluate", expression=SCENE_PROBE, returnByValue=True
            )
            scene = result.get("result", {}).get("value")
            if not wait_for_scene or (scene and scene["meshes"] >= N_VISUALS):
                break
            await asyncio.sleep(0.2)
        load_s = time.monotonic() - start
        # Let the render loop draw a few frames of the loaded scene.
        await asyncio.sleep(1.0)
        shot = await call("Page.captureScreenshot", format="png")
        # Any error the last frames raised arrives before this reply.
        await call("Runtime.evaluate", expression="1")
    finally:
        conn.close()
    return PageReport(_errors(events), scene, base64.b64decode(shot["data"]), load_s)


def _errors(events) -> list[str]:
    out = []
    for e in events:
        method, params = e.get("method"), e.get("params", {})
        if method == "Runtime.exceptionThrown":
            d = params["exceptionDetails"]
            out.append(d.get("exception", {}).get("description") or d.get("text"))
        elif method == "Runtime.consoleAPICalled" and params.get("type") in (
            "error",
            "assert",
        ):
            out.append(
                " ".join(
                    str(a.get("value", a.get("description"))) for a in params["args"]
                )
            )
        elif method == "Log.entryAdded" and params["entry"].get("level") == "error":
            out.append(params["entry"].get("text", ""))
    return out


def open_in_browser(
    browser: str, page: Path, profile: Path, wait_for_scene: bool = True
) -> PageReport:
    """Loads ``page`` in headless Chromium; returns what it saw."""
    pytest.importorskip("tornado", reason="tornado (from dask[distributed]) drives CDP")
    log_file = (profile / "chromium.log").open("wb")
    proc = subprocess.Popen(
        [browser, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", "about:blank"],
        stdout=subprocess.DEVNULL,
        stderr=log_file,
    )
    try:
        # Chromium writes its DevTools port into the profile once it listens.
        port_file = profile / "DevToolsActivePort"
        deadline = time.monotonic() + START_TIMEOUT_S
        while not (port_file.exists() and port_file.read_text().strip()):
            if proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(
                    f"{browser} did not start (status {proc.poll()}); "
                    f"see {log_file.name}"
                )
            time.sleep(0.1)
        port = int(port_file.read_text().split()[0])
        with urllib.request.urlopen(
            f"http://127.0.0.1:{port}/json/list", timeout=10
        ) as r:
            targets = json.load(r)
        ws_url = next(t["webSocketDebuggerUrl"] for t in targets if t["type"] == "page")
        return asyncio.run(_drive(ws_url, page.resolve().as_uri(), wait_for_scene))
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        log_file.close()


def blue_pixels(png: bytes) -> int:
    """Pixels clearly bluer than grey (the arm's links; the background is grey)."""
    from PIL import Image

    rgb = np.asarray(Image.open(stdio.BytesIO(png)).convert("RGB")).astype(int)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return int(np.count_nonzero((b > r + 60) & (b > g + 30)))


@pytest.fixture(scope="module")
def browser():
    path = find_browser()
    if path is None:
        pytest.skip(
            "no headless Chromium on PATH (tried "
            f"{', '.join(BROWSERS)}); install it with 'apt-get install chromium' "
            "(.ci/run does) to run the browser test"
        )
    return path


@pytest.mark.browser
def test_page_renders_the_robot_in_chromium(browser, animation, tmp_path):
    report = open_in_browser(browser, animation.html_path, tmp_path)
    (tmp_path / "screenshot.png").write_bytes(report.png)
    assert report.errors == [], f"JavaScript errors: {report.errors}"
    assert report.scene is not None, "the page never created the Meshcat viewer"
    assert report.scene["meshes"] == N_VISUALS, (
        f"{report.scene['meshes']} robot meshes in the scene after "
        f"{report.load_s:.1f} s; the model has {N_VISUALS} visual geometries"
    )
    assert report.scene["lines"] == 2, f"{report.scene['lines']} end-effector paths"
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
    report = open_in_browser(browser, page, tmp_path, wait_for_scene=False)
    text = " | ".join(report.errors)
    assert len(report.errors) >= 2, f"errors seen: {report.errors}"
    assert "deliberate console error" in text, text
    assert "missingFunction" in text, text
    assert blue_pixels(report.png) == 0, "a grey page has no robot pixels"
