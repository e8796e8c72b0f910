"""End to end in a real browser: the HSR-BR606 tracking a rectangle, and the UR5's meshes,
rendered by headless Chromium.

A meshcat server is started on free loopback ports, the solved rectangle is saved to ``.npz``
and shown through :func:`offsetik.viewer.view_trajectory` (the file path the CLI and the demo
use), and Chromium takes screenshots of the page.  The screenshots are kept in
``test-artifacts/`` at the repository root.

Chromium runs headless with a fresh profile and is driven over its DevTools protocol (a
websocket, through tornado, which meshcat already needs): the screenshot is taken only once the
page holds the complete scene, i.e. every object the server holds (``Viewer.scene_paths()``)
has arrived and been parsed into a three.js object with geometry, and every command the server
replays to a new page has been received.  Meshes arrive seconds after the page loads (a UR5's
DAE files are megabytes), so a fixed virtual-time budget photographed half a robot.  A run
that hangs is killed with its whole process group and retried with a fresh profile.  Do not
add ``--use-gl=swiftshader``: it renders a blank page here.
"""

from __future__ import annotations

import asyncio
import base64
import json
import os
import queue
import re
import shutil
import signal
import subprocess
import threading
import time
import urllib.request

import numpy as np
import pytest

from conftest import REPO

pytestmark = pytest.mark.browser

CHROMIUM = shutil.which("chromium")
if CHROMIUM is None:
    pytest.skip("headless Chromium not installed (apt-get install chromium)",
                allow_module_level=True)

import offsetik.viewer as viewer_mod  # noqa: E402
Image = pytest.importorskip("PIL.Image")

ARTIFACTS = REPO / "test-artifacts"
SIZE = (1024, 768)
#: the paper's rectangle start (Section 3.2; docs/errata.md item 6: joint 6 taken as 0)
Q_RECT_START = np.radians([0.0, 90.0, 0.0, 0.0, -90.0, 0.0])
Q_MOVED = np.array([1.1, 1.3, -0.3, 0.0, 0.6, 0.0])

#: headless Chromium occasionally never answers on a loaded 2-core machine (seen once in CI,
#: at 60 s, with the page already served): a run that hangs is retried with a fresh profile
ATTEMPTS = 3

#: Evaluated in the page: true once every path of PATHS holds a parsed object with geometry
#: and at least COUNT commands arrived; else what is still missing.
_COMPLETE_JS = """
(() => {
  if (typeof viewer === "undefined" || !viewer.scene_tree) return "no meshcat viewer yet";
  const missing = [];
  for (const path of PATHS) {
    let node = viewer.scene_tree;
    for (const name of path.split("/").filter(s => s.length > 0)) {
      node = node.children[name];
      if (node === undefined) break;
    }
    const obj = node && node.children["<object>"] && node.children["<object>"].object;
    const loaded = obj && obj.type !== "Group" && (!obj.geometry ||
      (obj.geometry.attributes && obj.geometry.attributes.position &&
       obj.geometry.attributes.position.count > 0) || obj.geometry.parameters);
    if (!loaded) missing.push(path);
  }
  if (missing.length) return missing.length + " object(s) missing, e.g. " + missing[0];
  if (viewer.num_messages_received < COUNT)
    return viewer.num_messages_received + " of COUNT commands received";
  return true;
})()
"""


class _DevTools:
    """A minimal client of one page's DevTools websocket (request/response by id)."""

    def __init__(self, ws):
        self.ws = ws
        self.n = 0

    async def call(self, method: str, **params):
        self.n += 1
        await self.ws.write_message(json.dumps({"id": self.n, "method": method, "params": params}))
        while True:
            msg = await self.ws.read_message()
            if msg is None:
                raise RuntimeError("the DevTools connection closed")
            reply = json.loads(msg)
            if reply.get("id") == self.n:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply["result"]


def _devtools_port(proc, lines: queue.Queue, timeout: float) -> int:
    """Chromium prints "DevTools listening on ws://127.0.0.1:PORT/..." on stderr."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            line = lines.get(timeout=0.5).decode(errors="replace")
        except queue.Empty:
            if proc.poll() is not None:
                raise RuntimeError(f"chromium exited with code {proc.returncode}")
            continue
        m = re.search(r"DevTools listening on ws://[^:]+:(\d+)/", line)
        if m:
            return int(m.group(1))
    raise TimeoutError("chromium did not open its DevTools port")


async def _shoot(port: int, out, paths, count: int, timeout: float) -> str:
    from tornado.websocket import websocket_connect

    deadline = time.monotonic() + timeout
    with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10) as r:
        page = next(t for t in json.load(r) if t["type"] == "page")
    ws = await websocket_connect(page["webSocketDebuggerUrl"], max_message_size=1 << 28)
    stream = ws.protocol.stream
    try:
        dt = _DevTools(ws)
        await dt.call("Emulation.setDeviceMetricsOverride", width=SIZE[0], height=SIZE[1],
                      deviceScaleFactor=1, mobile=False)
        expr = _COMPLETE_JS.replace("PATHS", json.dumps(list(paths))).replace("COUNT", str(count))
        state = "not asked"
        while time.monotonic() < deadline:
            res = await dt.call("Runtime.evaluate", expression=expr, returnByValue=True)
            state = res["result"].get("value")
            if state is True:
                break
            await asyncio.sleep(0.25)
        else:
            return f"the page never held the complete scene within {timeout:.0f} s: {state}"
        # two animation frames: the renderer has drawn what arrived
        await dt.call("Runtime.evaluate", awaitPromise=True, expression=(
            "new Promise(r => requestAnimationFrame(() => requestAnimationFrame(() => r(1))))"))
        shot = await dt.call("Page.captureScreenshot", format="png")
        out.write_bytes(base64.b64decode(shot["data"]))
        return ""
    finally:
        ws.close()
        stream.close()  # the socket itself, before asyncio.run closes the loop


def _chromium_once(url: str, out, profile, viewer, timeout: float):
    """One headless Chromium run; returns "" on success, else what went wrong."""
    paths = viewer.scene_paths("set_object")
    count = len(viewer.scene())
    args = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
            "--disable-background-networking", "--disable-component-update", "--disable-sync",
            "--disable-quic", "--no-first-run", f"--user-data-dir={profile}",
            f"--window-size={SIZE[0]},{SIZE[1]}", "--remote-debugging-address=127.0.0.1",
            "--remote-debugging-port=0", url]
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)
    lines: queue.Queue = queue.Queue()  # stderr, drained by a thread until chromium exits
    reader = threading.Thread(target=lambda: [lines.put(x) for x in iter(proc.stderr.readline, b"")],
                              daemon=True)
    reader.start()
    try:
        port = _devtools_port(proc, lines, timeout=30)
        return asyncio.run(asyncio.wait_for(_shoot(port, out, paths, count, timeout), timeout + 10))
    except (TimeoutError, asyncio.TimeoutError, RuntimeError, OSError) as exc:
        return f"{type(exc).__name__}: {exc}"
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # chromium and its helpers: our own group
        except ProcessLookupError:
            pass
        proc.wait(timeout=10)
        reader.join(timeout=10)
        proc.stderr.close()


def screenshot(viewer, out, profile, timeout: float = 90.0) -> np.ndarray:
    """Load ``viewer``'s page in headless Chromium, wait until it holds the whole scene, save a
    PNG to ``out`` and return it as (H, W, 3) uint8.

    A run that fails or hangs is retried (up to :data:`ATTEMPTS` runs, each with a fresh
    profile); the test fails with every run's reason.
    """
    log = []
    for attempt in range(ATTEMPTS):
        if out.exists():
            out.unlink()
        why = _chromium_once(viewer.url, out, f"{profile}-{attempt}", viewer, timeout)
        if not why and out.exists():
            return np.asarray(Image.open(out).convert("RGB"))
        log.append(f"attempt {attempt + 1}: {why}")
    pytest.fail("headless Chromium never showed the complete scene: " + "; ".join(log))


def orange_mask(img: np.ndarray) -> np.ndarray:
    """Pixels of the arm's rods: URDF rgba (1.0, 0.45, 0.0), shaded by meshcat's lights."""
    r, g, b = (img[..., i].astype(float) for i in range(3))
    return (r > 120) & (g > 0.25 * r) & (g < 0.65 * r) & (b < 0.25 * r)


def assert_rendered(img: np.ndarray, what: str) -> None:
    assert img.shape[:2] == (SIZE[1], SIZE[0]), f"{what}: size {img.shape}"
    flat = img.reshape(-1, 3)
    colours = len(np.unique(flat[:: 7], axis=0))
    assert flat.std(axis=0).max() > 10 and colours > 100, f"{what}: the page looks blank"




def test_rectangle_renders_in_chromium_and_follows_show(hsr, server, tmp_path):
    from offsetik import paths

    ARTIFACTS.mkdir(exist_ok=True)
    # the paper's 80-point rectangle (Section 3.2), solved point by point
    start = hsr.fk(Q_RECT_START)
    result = hsr.track(paths.rectangle(start, 0.3, 0.2, 20, plane="yz"), q_start=Q_RECT_START)
    assert np.isfinite(result.q).all()
    saved = result.save(tmp_path / "rectangle.npz")

    with viewer_mod.Viewer(hsr, server=server) as viewer:
        assert viewer_mod.view_trajectory(hsr, saved, viewer=viewer) is viewer
        first = screenshot(viewer, ARTIFACTS / "browser-trajectory.png", tmp_path / "p1")
        assert_rendered(first, "trajectory page")
        orange1 = orange_mask(first)
        assert orange1.sum() > 1000, f"only {orange1.sum()} orange pixels: no arm on the page"

        viewer.show(Q_MOVED)
        second = screenshot(viewer, ARTIFACTS / "browser-moved.png", tmp_path / "p2")
        assert_rendered(second, "page after show()")
        orange2 = orange_mask(second)
        assert orange2.sum() > 1000, f"only {orange2.sum()} orange pixels after show()"
        moved = (orange1 ^ orange2).sum()
        assert moved > 1000, f"the arm did not move on the page ({moved} pixels changed)"


def test_ur5_meshes_are_all_on_the_page_before_the_screenshot(ur5, server, tmp_path):
    """Item 12: the UR5's DAE meshes arrive seconds after the page loads; the screenshot waits
    until every link's mesh is parsed on the page (checked in the page by _COMPLETE_JS)."""
    ARTIFACTS.mkdir(exist_ok=True)
    with viewer_mod.Viewer(ur5, server=server) as viewer:
        viewer.show([0.3, -1.2, 1.4, -0.6, 1.2, 0.0])
        visuals = [p for p in viewer.scene_paths() if "/robot/visuals/" in p]
        assert len(visuals) >= 7, visuals  # base and six links, from the URDF's meshes
        img = screenshot(viewer, ARTIFACTS / "browser-ur5.png", tmp_path / "u")
        assert_rendered(img, "UR5 page")
