"""Shared test setup: a headless plot backend, seeds, cached fixtures, a browser."""

from __future__ import annotations

import asyncio
import base64
import json
import shutil
import subprocess
import time
import urllib.request
from dataclasses import dataclass
from pathlib import Path

import matplotlib

# Tests must never open a window, and the backend has to be chosen before any
# module imports pyplot.
matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from drake_ff.design import design_all  # noqa: E402
from drake_ff.robots import load_motors  # noqa: E402

#: Seed of numpy's global generator for every test (tests that need their own
#: streams build ``np.random.default_rng`` from a fixed seed instead).
SEED = 560


@pytest.fixture(autouse=True)
def _seed_numpy():
    np.random.seed(SEED)


@pytest.fixture(scope="session")
def motors():
    """The shipped motor set (models/puma560/motors.yaml)."""
    return load_motors()


@pytest.fixture(scope="session")
def default_design(motors):
    """The default p = 1 design of the shipped motors (read-only: do not mutate)."""
    return design_all(motors)


@pytest.fixture(scope="session")
def default_run():
    """``simulate(load_config())``: the default paper run, 2 s (read-only: do not
    mutate). Simulated once for every test that checks a claim on it."""
    from drake_ff.config import load_config
    from drake_ff.sim.closed_loop import simulate

    return simulate(load_config())


def make_toolbox_puma560():
    """Corke's toolbox Puma560, made comparable with models/puma560/puma560.urdf.

    Rotor inertia Jm = 0 and no friction (the URDF is the bare arm), plus the
    two documented changes of the URDF: link 1 m = 1 kg, I = (0.18, 0.35,
    0.18) kg m^2 and link 3 Izz = 0.020 kg m^2 (see the comments in
    models/puma560/puma560.urdf).
    """
    rtb = pytest.importorskip("roboticstoolbox")
    r = rtb.models.DH.Puma560().nofriction(coulomb=True, viscous=True)
    for link in r.links:
        link.Jm = 0.0
    r.links[0].m = 1.0
    r.links[0].I = np.diag([0.18, 0.35, 0.18])
    r.links[2].I = np.diag([0.066, 0.086, 0.020])
    return r


@pytest.fixture(scope="session")
def puma_toolbox():
    """The toolbox Puma560 of :func:`make_toolbox_puma560` (skips without it)."""
    return make_toolbox_puma560()


# --- headless Chromium ---------------------------------------------------
#
# Pages the project writes (animation.html, report.html) are opened in
# headless Chromium (Debian's ``chromium`` package; WebGL through SwiftShader,
# in software) and driven over the Chrome DevTools Protocol: a few messages
# over a websocket, with tornado's client, which dask[distributed] already
# installs. Without a browser the ``browser`` fixture skips with the reason.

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
#: Viewport [px] of the pages.
WINDOW = (800, 600)
#: Seconds the browser may take to start and to load a page.
START_TIMEOUT_S = 30.0
LOAD_TIMEOUT_S = 60.0


def find_browser() -> str | None:
    for name in BROWSERS:
        path = shutil.which(name)
        if path:
            return path
    return None


@dataclass
class PageReport:
    """What the browser saw: JavaScript errors, the probe's value, a screenshot."""

    errors: list
    value: object
    png: bytes
    load_s: float


async def _drive(ws_url, page_url, probe, ready, window, full_page) -> PageReport:
    from tornado.websocket import websocket_connect

    conn = await websocket_connect(ws_url, max_message_size=256 << 20)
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

    async def evaluate(expression):
        result = await call(
            "Runtime.evaluate", expression=expression, returnByValue=True
        )
        return result.get("result", {}).get("value")

    try:
        for domain in ("Runtime", "Log", "Page"):
            await call(f"{domain}.enable")
        await call(
            "Emulation.setDeviceMetricsOverride",
            width=window[0],
            height=window[1],
            deviceScaleFactor=1,
            mobile=False,
        )
        start = time.monotonic()
        await call("Page.navigate", url=page_url)
        value = None
        while time.monotonic() - start < LOAD_TIMEOUT_S:
            loaded = await evaluate("document.readyState")
            value = await evaluate(probe) if probe else None
            if loaded == "complete" and (ready is None or ready(value)):
                break
            await asyncio.sleep(0.2)
        load_s = time.monotonic() - start
        # Let the page draw a few frames of what it loaded.
        await asyncio.sleep(1.0)
        shot_params = {"format": "png"}
        if full_page:
            size = await evaluate(
                "[document.documentElement.scrollWidth, "
                "document.documentElement.scrollHeight]"
            )
            shot_params |= {
                "captureBeyondViewport": True,
                "clip": {
                    "x": 0,
                    "y": 0,
                    "width": size[0],
                    "height": size[1],
                    "scale": 1,
                },
            }
        shot = await call("Page.captureScreenshot", **shot_params)
        # Any error the last frames raised arrives before this reply.
        await call("Runtime.evaluate", expression="1")
    finally:
        conn.close()
    return PageReport(_errors(events), value, base64.b64decode(shot["data"]), load_s)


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
    browser: str,
    page: Path,
    profile: Path,
    *,
    probe: str | None = None,
    ready=None,
    window=WINDOW,
    full_page: bool = False,
) -> PageReport:
    """Loads ``page`` in headless Chromium; returns what it saw.

    Args:
        browser: the Chromium executable.
        page: the HTML file.
        profile: an empty folder for the browser's profile.
        probe: a JavaScript expression evaluated until ``ready(value)``
            (its last value is returned); None: wait for the page's load.
        ready: ``f(value) -> bool``; None: the first value.
        window: the viewport [px].
        full_page: screenshot the whole page, not only the viewport.
    """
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
        return asyncio.run(
            _drive(ws_url, page.resolve().as_uri(), probe, ready, window, full_page)
        )
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        log_file.close()


class Browser:
    """The ``browser`` fixture: a Chromium executable and :func:`open_in_browser`."""

    def __init__(self, path: str):
        self.path = path

    def open(self, page: Path, profile: Path, **kwargs) -> PageReport:
        return open_in_browser(self.path, page, profile, **kwargs)


@pytest.fixture(scope="session")
def browser():
    path = find_browser()
    if path is None:
        pytest.skip(
            "no headless Chromium on PATH (tried "
            f"{', '.join(BROWSERS)}); install it with 'apt-get install chromium' "
            "(.ci/run does) to run the browser tests"
        )
    return Browser(path)
