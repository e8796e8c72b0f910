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

import offsetik  # noqa: E402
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


class Page:
    """One headless Chromium showing ``url``, driven over DevTools while the test goes on
    drawing into the scene: :meth:`wait_complete` waits until the page holds the whole scene
    the server holds (the viewer's ``scene_paths()`` parsed, every command received),
    :meth:`evaluate` runs JavaScript in it, :meth:`screenshot` saves a PNG.

    A start that fails or hangs is retried (up to :data:`ATTEMPTS` runs, each with a fresh
    profile); the test fails with every run's reason.
    """

    def __init__(self, url: str, profile, timeout: float = 90.0):
        self.url, self.profile, self.timeout = url, profile, timeout
        self.loop = asyncio.new_event_loop()
        self.proc = None
        self.ws = None

    def __enter__(self) -> "Page":
        log = []
        for attempt in range(ATTEMPTS):
            why = self._start(f"{self.profile}-{attempt}")
            if not why:
                return self
            log.append(f"attempt {attempt + 1}: {why}")
            self._stop()
        self.loop.close()
        pytest.fail("headless Chromium never opened the page: " + "; ".join(log))

    def __exit__(self, *exc) -> None:
        self._stop()
        self.loop.close()

    def _start(self, profile) -> str:
        args = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--disable-quic", "--no-first-run", f"--user-data-dir={profile}",
                f"--window-size={SIZE[0]},{SIZE[1]}", "--remote-debugging-address=127.0.0.1",
                "--remote-debugging-port=0", self.url]
        self.proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                     start_new_session=True)
        lines: queue.Queue = queue.Queue()  # stderr, drained by a thread until chromium exits
        proc = self.proc
        self.reader = threading.Thread(
            target=lambda: [lines.put(x) for x in iter(proc.stderr.readline, b"")], daemon=True)
        self.reader.start()
        try:
            port = _devtools_port(proc, lines, timeout=30)
            self._run(self._connect(port), 30)
            self.call("Emulation.setDeviceMetricsOverride", width=SIZE[0], height=SIZE[1],
                      deviceScaleFactor=1, mobile=False)
            return ""
        except (TimeoutError, asyncio.TimeoutError, RuntimeError, OSError, StopIteration) as exc:
            return f"{type(exc).__name__}: {exc}"

    async def _connect(self, port: int) -> None:
        from tornado.websocket import websocket_connect

        with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10) as r:
            page = next(t for t in json.load(r) if t["type"] == "page")
        self.ws = await websocket_connect(page["webSocketDebuggerUrl"], max_message_size=1 << 28)
        self.devtools = _DevTools(self.ws)

    def _run(self, coro, timeout: float):
        return self.loop.run_until_complete(asyncio.wait_for(coro, timeout))

    def _stop(self) -> None:
        if self.ws is not None:
            stream = self.ws.protocol.stream
            self.ws.close()
            stream.close()  # the socket itself, before the loop closes
            self.ws = None
        if self.proc is not None:
            try:
                os.killpg(self.proc.pid, signal.SIGKILL)  # chromium and its helpers: our own group
            except ProcessLookupError:
                pass
            self.proc.wait(timeout=10)
            self.reader.join(timeout=10)
            self.proc.stderr.close()
            self.proc = None

    def call(self, method: str, **params):
        return self._run(self.devtools.call(method, **params), self.timeout)

    def evaluate(self, expression: str):
        """The value of a JavaScript expression in the page (JSON-able)."""
        res = self.call("Runtime.evaluate", expression=expression, returnByValue=True,
                        awaitPromise=True)
        if "exceptionDetails" in res:
            raise RuntimeError(f"the page's JavaScript failed: {res['exceptionDetails']}")
        return res["result"].get("value")

    def wait_complete(self, viewer) -> None:
        """Until the page holds every object of ``viewer``'s scene and every command the
        server replays, then two animation frames (the renderer has drawn what arrived)."""
        paths = viewer.scene_paths("set_object")
        count = len(viewer.scene())
        expr = _COMPLETE_JS.replace("PATHS", json.dumps(list(paths))).replace("COUNT", str(count))
        deadline = time.monotonic() + self.timeout
        state = "not asked"
        while time.monotonic() < deadline:
            state = self.evaluate(expr)
            if state is True:
                break
            time.sleep(0.25)
        else:
            pytest.fail(f"the page never held the complete scene within {self.timeout:.0f} s: {state}")
        self.evaluate("new Promise(r => requestAnimationFrame(() => requestAnimationFrame(() => r(1))))")

    def screenshot(self, out) -> np.ndarray:
        """Save the page as a PNG to ``out`` and return it as (H, W, 3) uint8."""
        shot = self.call("Page.captureScreenshot", format="png")
        out.write_bytes(base64.b64decode(shot["data"]))
        return np.asarray(Image.open(out).convert("RGB"))


def screenshot(viewer, out, profile, timeout: float = 90.0) -> np.ndarray:
    """Load ``viewer``'s page in headless Chromium, wait until it holds the whole scene, save a
    PNG to ``out`` and return it as (H, W, 3) uint8."""
    with Page(viewer.url, profile, timeout) as page:
        page.wait_complete(viewer)
        return page.screenshot(out)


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


# ----------------------------------------------------------------------------- what is drawn
#: A configuration per bundled robot, away from the zero pose (UR: a usual working pose)
DRAWN_Q = {"hsr_br606": Q_MOVED, "ur3": np.array([0.3, -1.2, 1.4, -0.6, 1.2, 0.0]),
           "ur5": np.array([0.3, -1.2, 1.4, -0.6, 1.2, 0.0]),
           "ur10": np.array([-0.4, -1.9, 1.8, -1.2, -1.3, 0.5])}
#: Drawn box of a visual against the one computed from its file (metres): three.js tessellates
#: cylinders with a few dozen segments
BOX_TOL = 2e-3

#: Evaluated in the page: for every node under VISUALS (a scene path), in the frame of
#: meshcat's "/meshcat" root (the URDF's world): the node's matrix (column-major), the box of
#: its drawn vertices, how many vertices there are and how many belong to triangles without a
#: material the renderer can draw.  And the camera's matrix in that frame.
_DRAWN_JS = """
(() => {
  viewer.scene.updateMatrixWorld(true);
  const find = (path) => {
    let node = viewer.scene_tree;
    for (const name of path.split("/").filter(s => s.length > 0)) node = node.children[name];
    return node;
  };
  const inv = find("/meshcat").object.matrixWorld.clone().invert();
  const out = {visuals: {}};
  const visuals = find(VISUALS);
  for (const [name, child] of Object.entries(visuals.children)) {
    const holder = child.children["<object>"];
    if (!holder || !holder.object || !holder.object.geometry) continue;
    const obj = holder.object;
    const M = inv.clone().multiply(obj.matrixWorld).elements;
    const pos = obj.geometry.attributes.position;
    const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    for (let i = 0; i < pos.count; i++) {
      const x = pos.getX(i), y = pos.getY(i), z = pos.getZ(i);
      const w = [M[0] * x + M[4] * y + M[8] * z + M[12], M[1] * x + M[5] * y + M[9] * z + M[13],
                 M[2] * x + M[6] * y + M[10] * z + M[14]];
      for (let k = 0; k < 3; k++) { lo[k] = Math.min(lo[k], w[k]); hi[k] = Math.max(hi[k], w[k]); }
    }
    const n = obj.geometry.index ? obj.geometry.index.count : pos.count;
    // one material draws every triangle; an array draws each group with its own
    const multi = Array.isArray(obj.material);
    const mats = multi ? obj.material : [obj.material];
    const groups = multi && obj.geometry.groups.length ? obj.geometry.groups
                                                       : [{start: 0, count: n, materialIndex: 0}];
    let undrawn = 0;
    for (const g of groups) {
      const m = mats[g.materialIndex];
      if (!(m && m.isMaterial && m.visible)) undrawn += Math.min(g.count, n - g.start);
    }
    out.visuals[name] = {node: Array.from(inv.clone().multiply(child.object.matrixWorld).elements),
                         lo: lo, hi: hi, vertices: n, undrawn: undrawn};
  }
  out.camera = Array.from(inv.clone().multiply(viewer.camera.matrixWorld).elements);
  return out;
})()
"""

_NS = {"c": "http://www.collada.org/2005/11/COLLADASchema"}


def collada_points(path) -> np.ndarray:
    """The vertices of a Collada file as a URDF link holds them (ROS's convention, RViz's and
    Gazebo's): each instanced geometry's positions through its node chain, times the file's
    ``<unit meter>``, and the file's ``<up_axis>`` not applied."""
    import xml.etree.ElementTree as ET

    root = ET.parse(path).getroot()
    unit = root.find("c:asset/c:unit", _NS)
    scale = float(unit.get("meter", "1")) if unit is not None else 1.0
    positions = {}
    for g in root.iterfind(".//c:library_geometries/c:geometry", _NS):
        mesh = g.find("c:mesh", _NS)
        src = mesh.find("c:vertices/c:input[@semantic='POSITION']", _NS).get("source")[1:]
        arr = mesh.find(f"c:source[@id='{src}']/c:float_array", _NS)
        positions[g.get("id")] = np.array(arr.text.split(), float).reshape(-1, 3)

    def node_matrix(node) -> np.ndarray:
        M = np.eye(4)
        for el in node:
            tag = el.tag.split("}")[1]
            v = np.array(el.text.split(), float) if el.text else None
            if tag == "matrix":
                M = M @ v.reshape(4, 4)
            elif tag == "translate":
                T = np.eye(4)
                T[:3, 3] = v
                M = M @ T
            elif tag == "scale":
                M = M @ np.diag([*v, 1.0])
            elif tag == "rotate":
                axis, ang = v[:3] / np.linalg.norm(v[:3]), np.radians(v[3])
                K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
                R = np.eye(4)
                R[:3, :3] = np.eye(3) + np.sin(ang) * K + (1 - np.cos(ang)) * K @ K
                M = M @ R
        return M

    out = []

    def walk(node, M):
        M = M @ node_matrix(node)
        for inst in node.findall("c:instance_geometry", _NS):
            P = positions[inst.get("url")[1:]]
            out.append(P @ M[:3, :3].T + M[:3, 3])
        for child in node.findall("c:node", _NS):
            walk(child, M)

    for scene in root.iterfind(".//c:library_visual_scenes/c:visual_scene", _NS):
        for node in scene.findall("c:node", _NS):
            walk(node, np.eye(4))
    return scale * np.vstack(out)


def stl_points(path) -> np.ndarray:
    data = path.read_bytes()
    if data[:5] == b"solid" and b"facet" in data[:400]:
        return np.array([[float(x) for x in line.split()[1:4]] for line in data.decode().splitlines()
                         if line.strip().startswith("vertex")])
    n = int.from_bytes(data[80:84], "little")
    tri = np.frombuffer(data[84:84 + 50 * n], dtype=np.dtype(
        [("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]))
    return tri["v"].reshape(-1, 3).astype(float)


def geometry_points(obj) -> np.ndarray:
    """Points of a Pinocchio visual whose box is the shape's box: the mesh file's vertices
    (read here), or the surface of a primitive."""
    import coal
    from pathlib import Path

    g = obj.geometry
    if isinstance(g, coal.Cylinder):
        a = np.linspace(0, 2 * np.pi, 720, endpoint=False)
        ring = np.column_stack([g.radius * np.cos(a), g.radius * np.sin(a), np.zeros_like(a)])
        return np.vstack([ring + [0, 0, g.halfLength], ring - [0, 0, g.halfLength]])
    if isinstance(g, coal.Sphere):
        return np.vstack([g.radius * np.eye(3), -g.radius * np.eye(3)])
    if isinstance(g, coal.Box):
        h = np.asarray(g.halfSide)
        return np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
    path = Path(obj.meshPath)
    pts = collada_points(path) if path.suffix.lower() == ".dae" else stl_points(path)
    return pts * np.asarray(obj.meshScale)


def pinocchio_visuals(arm, q):
    """{node name: (Pinocchio's placement (4, 4), points of the visual placed)} of ``arm`` at
    ``q``, computed here from the URDF with Pinocchio alone."""
    import pinocchio as pin

    from offsetik.viewer import _package_roots

    model = pin.buildModelFromUrdf(str(arm.urdf_path))
    geom = pin.buildGeomFromUrdf(model, str(arm.urdf_path), pin.GeometryType.VISUAL,
                                 package_dirs=[str(p) for p in _package_roots(arm.urdf_path, arm.package_dirs)])
    qp = pin.neutral(model)
    for name, angle in zip(arm.joint_names, q):
        j = model.joints[model.getJointId(name)]
        if j.nq == 2:
            qp[j.idx_q:j.idx_q + 2] = np.cos(angle), np.sin(angle)
        else:
            qp[j.idx_q] = angle
    data, gdata = model.createData(), geom.createData()
    pin.forwardKinematics(model, data, qp)
    pin.updateGeometryPlacements(model, data, geom, gdata)
    out = {}
    for obj, M in zip(geom.geometryObjects, gdata.oMg):
        P = geometry_points(obj)
        out[obj.name] = (M.homogeneous, P @ M.rotation.T + M.translation)
    return out


def check_drawn(drawn: dict, expected: dict, what: str) -> None:
    """Every visual of ``expected`` is drawn at its placement, over its box, with every vertex
    drawn."""
    assert set(drawn) >= set(expected), f"{what}: visuals not drawn: {set(expected) - set(drawn)}"
    for name, (M, pts) in expected.items():
        d = drawn[name]
        N = np.array(d["node"]).reshape(4, 4).T
        np.testing.assert_allclose(N[:3, 3], M[:3, 3], atol=1e-6, err_msg=f"{what} {name}: origin")
        R = N[:3, :3] / np.linalg.norm(N[:3, :3], axis=0)  # meshScale scales the columns
        np.testing.assert_allclose(R, M[:3, :3], atol=1e-6, err_msg=f"{what} {name}: orientation")
        assert d["undrawn"] == 0, (f"{what} {name}: {d['undrawn']} of {d['vertices']} vertices "
                                   "have no material and are not drawn")
        np.testing.assert_allclose(d["lo"], pts.min(axis=0), atol=BOX_TOL, err_msg=f"{what} {name}: box")
        np.testing.assert_allclose(d["hi"], pts.max(axis=0), atol=BOX_TOL, err_msg=f"{what} {name}: box")


def arm_extent(with_arm: np.ndarray, without: np.ndarray) -> tuple[int, int, int, int]:
    """Bounding box (x0, y0, x1, y1) of the pixels that change when the arm is hidden."""
    diff = np.abs(with_arm.astype(int) - without.astype(int)).sum(axis=-1) > 24
    ys, xs = np.nonzero(diff)
    assert len(xs) > 500, f"only {len(xs)} pixels show the arm"
    return int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())


@pytest.mark.parametrize("robot", ["hsr_br606", "ur3", "ur5", "ur10"])
def test_every_link_is_drawn_at_pinocchios_placement_and_the_arm_fills_the_page(robot, server, tmp_path):
    """Item 1: each link's mesh node sits at Pinocchio's placement, its drawn vertices span the
    box of its file's vertices (Collada: node chain and unit applied, up axis not, as RViz does),
    every vertex has a material; and the default camera frames the arm: it covers a good part of
    the page and is not cut off."""
    ARTIFACTS.mkdir(exist_ok=True)
    arm = offsetik.load(robot)
    q = DRAWN_Q[robot]
    with viewer_mod.Viewer(arm, server=server) as viewer, Page(viewer.url, tmp_path / "p") as page:
        viewer.show(q)
        page.wait_complete(viewer)
        drawn = page.evaluate(_DRAWN_JS.replace("VISUALS", json.dumps(f"/meshcat/{viewer_mod.ROOT}/robot/visuals")))
        check_drawn(drawn["visuals"], pinocchio_visuals(arm, q), robot)
        shown = page.screenshot(ARTIFACTS / f"browser-drawn-{robot}.png")
        assert_rendered(shown, robot)
        viewer.vis[f"{viewer_mod.ROOT}/robot"].set_property("visible", False)
        page.wait_complete(viewer)
        hidden = page.screenshot(tmp_path / "hidden.png")
    x0, y0, x1, y1 = arm_extent(shown, hidden)
    w, h = x1 - x0 + 1, y1 - y0 + 1
    assert x0 > 0 and y0 > 0 and x1 < SIZE[0] - 1 and y1 < SIZE[1] - 1, \
        f"{robot}: the arm is cut off by the page's edge ({x0}, {y0}) - ({x1}, {y1})"
    assert max(w / SIZE[0], h / SIZE[1]) > 0.3 and w * h > 0.05 * SIZE[0] * SIZE[1], \
        f"{robot}: the arm covers only {w} x {h} pixels of {SIZE[0]} x {SIZE[1]}"


def _box_dae(path, unit: float, up: str) -> None:
    """A Collada box (100 x 40 x 20 units) of two primitives of two materials (its +x and -x
    halves), instanced under a node translated by (10, 5, 0) and turned 30° about z, and
    again 30 units above (meshcat merges two meshes of several materials wrongly)."""
    def half(x0, x1):
        v = [(x, y, z) for x in (x0, x1) for y in (-20, 20) for z in (-10, 10)]
        # 12 triangles of the half box (corner indices of v)
        tris = [0, 1, 3, 0, 3, 2, 4, 6, 7, 4, 7, 5, 0, 4, 5, 0, 5, 1, 2, 3, 7, 2, 7, 6,
                0, 2, 6, 0, 6, 4, 1, 5, 7, 1, 7, 3]
        return v, tris

    va, ta = half(-50, 0)
    vb, tb = half(0, 50)
    verts = va + vb
    tb = [i + len(va) for i in tb]
    floats = " ".join(f"{c:g}" for p in verts for c in p)

    def prim(material, tris):
        return (f'<triangles material="{material}" count="{len(tris) // 3}">'
                '<input semantic="VERTEX" source="#box-vertices" offset="0"/>'
                f'<p>{" ".join(map(str, tris))}</p></triangles>')

    def effect(name, rgb):
        return (f'<effect id="{name}-effect"><profile_COMMON><technique sid="common"><phong>'
                f'<diffuse><color>{rgb} 1</color></diffuse></phong></technique></profile_COMMON></effect>')

    path.write_text(f"""<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="u" meter="{unit}"/><up_axis>{up}</up_axis></asset>
  <library_effects>{effect("red", "0.8 0.1 0.1")}{effect("blue", "0.1 0.1 0.8")}</library_effects>
  <library_materials>
    <material id="red-material"><instance_effect url="#red-effect"/></material>
    <material id="blue-material"><instance_effect url="#blue-effect"/></material>
  </library_materials>
  <library_geometries><geometry id="box-mesh"><mesh>
    <source id="box-positions"><float_array id="box-positions-array" count="{3 * len(verts)}">{floats}</float_array>
      <technique_common><accessor source="#box-positions-array" count="{len(verts)}" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
      </accessor></technique_common></source>
    <vertices id="box-vertices"><input semantic="POSITION" source="#box-positions"/></vertices>
    {prim("red", ta)}{prim("blue", tb)}
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="Scene"><node id="box" name="box">
    <translate>10 5 0</translate><rotate>0 0 1 30</rotate>
    <instance_geometry url="#box-mesh"><bind_material><technique_common>
      <instance_material symbol="red" target="#red-material"/>
      <instance_material symbol="blue" target="#blue-material"/>
    </technique_common></bind_material></instance_geometry>
  </node><node id="box2" name="box2"><translate>0 0 30</translate>
    <instance_geometry url="#box-mesh"><bind_material><technique_common>
      <instance_material symbol="red" target="#red-material"/>
      <instance_material symbol="blue" target="#blue-material"/>
    </technique_common></bind_material></instance_geometry>
  </node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#Scene"/></scene>
</COLLADA>
""")


@pytest.mark.parametrize("unit, up", [(0.001, "Z_UP"), (1.0, "Y_UP")])
def test_a_collada_mesh_is_drawn_as_ros_draws_it(unit, up, server, tmp_path):
    """Item 1, the Collada cases: a mesh in millimetres (``<unit meter="0.001">``) or metres,
    Z_UP or Y_UP, of two materials under a node transform, drawn where RViz draws it: node
    transform and unit applied, the up axis not, both materials' triangles drawn."""
    from conftest import serial_urdf

    mesh = tmp_path / "box.dae"
    _box_dae(mesh, unit, up)
    text = serial_urdf(["revolute"] * 6).replace(
        '<link name="link3"/>',
        f'<link name="link3"><visual><origin xyz="0.05 0 0.02" rpy="0.3 0 0.2"/><geometry>'
        f'<mesh filename="{mesh}" scale="1 2 1"/></geometry></visual></link>')
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(text)
    arm = offsetik.Arm.from_urdf(urdf)
    q = np.array([0.4, -0.3, 0.8, 0.2, -0.5, 0.1])
    with viewer_mod.Viewer(arm, server=server) as viewer, Page(viewer.url, tmp_path / "p") as page:
        viewer.show(q)
        page.wait_complete(viewer)
        drawn = page.evaluate(_DRAWN_JS.replace("VISUALS", json.dumps(f"/meshcat/{viewer_mod.ROOT}/robot/visuals")))
    expected = pinocchio_visuals(arm, q)
    assert list(expected) == ["link3_0"]
    size = np.ptp(expected["link3_0"][1], axis=0)
    assert 0.05 * unit * 1000 < size.max() < 0.3 * unit * 1000  # the unit is in the expectation
    check_drawn(drawn["visuals"], expected, f"box.dae ({up}, unit {unit} m)")


def _camera(page) -> tuple[np.ndarray, np.ndarray]:
    """The page's camera: its position and viewing direction, in the URDF's world frame."""
    M = np.array(page.evaluate(_DRAWN_JS.replace("VISUALS", json.dumps(f"/meshcat/{viewer_mod.ROOT}")))
                 ["camera"]).reshape(4, 4).T
    return M[:3, 3], -M[:3, 2] / np.linalg.norm(M[:3, 2])


def test_set_camera_moves_the_camera_of_an_open_page(hsr, server, tmp_path):
    """Item 1: ``set_camera(position, target=)`` puts the page's camera at ``position`` looking
    at ``target`` (here the tool), and the picture changes; the default camera looks at the
    centre of the ball the tool reaches (computed here from FK of random configurations)."""
    q = Q_MOVED
    with viewer_mod.Viewer(hsr, server=server) as viewer, Page(viewer.url, tmp_path / "p") as page:
        viewer.show(q)
        page.wait_complete(viewer)
        before = page.screenshot(tmp_path / "before.png")
        pos, view = _camera(page)
        tips = np.array([hsr.fk(x)[:3, 3] for x in hsr.random_q(2000, rng=np.random.default_rng(5))])
        centre = 0.5 * (np.vstack([tips, np.zeros(3)]).min(axis=0) + np.vstack([tips, np.zeros(3)]).max(axis=0))
        to_centre = (centre - pos) / np.linalg.norm(centre - pos)
        assert np.degrees(np.arccos(np.clip(view @ to_centre, -1, 1))) < 3.0
        tool = hsr.fk(q)[:3, 3]
        want = tool + np.array([0.9, -0.6, 0.4])
        viewer.set_camera(want, target=tool)
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            pos, view = _camera(page)
            if np.allclose(pos, want, atol=1e-6):
                break
            time.sleep(0.2)
        np.testing.assert_allclose(pos, want, atol=1e-6)
        page.evaluate("new Promise(r => requestAnimationFrame(() => requestAnimationFrame(() => r(1))))")
        pos, view = _camera(page)  # the renderer aims the camera when it draws
        np.testing.assert_allclose(view, (tool - want) / np.linalg.norm(tool - want), atol=1e-6)
        after = page.screenshot(ARTIFACTS / "browser-camera.png")
    changed = (np.abs(after.astype(int) - before.astype(int)).sum(axis=-1) > 24).mean()
    assert changed > 0.05, f"only {100 * changed:.1f} % of the page changed"
