"""Show an arm, target poses, IK solutions and solved trajectories in the browser (meshcat).

The scene is drawn by Pinocchio's :class:`~pinocchio.visualize.MeshcatVisualizer` from the
URDF's visual geometry (meshes or primitives), reduced the same way as the :class:`~offsetik.Arm`
(locked joints folded in).  A meshcat server runs in a subprocess; the page it serves shows
the scene and its animation controls (Open Controls → Animations: play, pause, time scrubber).

::

    import offsetik
    from offsetik.viewer import Viewer

    viewer = Viewer(offsetik.load("hsr_br606"))   # starts a meshcat server
    print(viewer.url)                             # open it in a browser
    viewer.show([0.3, 1.2, -0.5, 0.0, 0.8, 0.0])

Scene layout (paths under meshcat's ``/meshcat`` root):

``offsetik/robot/visuals/<geometry>``
    the arm (one node per URDF visual, plus ``skeleton_*`` nodes when the skeleton is drawn)
``offsetik/targets/<name>``
    target poses, as red/green/blue axes triads
``offsetik/trajectory/{planned,achieved,failed,tool}``
    the target path (a line), the tool points reached (FK of the solved q), the samples that
    failed, and a triad that follows the tool in the animation
``offsetik/solutions/<k>``
    side-by-side robot instances of :meth:`Viewer.show_solutions`

Nothing here imports meshcat until a :class:`Viewer` (or :func:`start_server`) is created, and
a missing meshcat raises :class:`~offsetik.errors.MissingDependencyError` naming the package.
Meshes that cannot be found are left out with a :class:`MeshNotFoundWarning` naming them, and
the arm is also drawn as a kinematic skeleton (cylinders between the joint origins), so a
URDF without its mesh package still shows something that moves correctly.
"""

from __future__ import annotations

import atexit
import base64
import math
import os
import queue
import re
import socket
import subprocess
import sys
import tempfile
import threading
import time
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from .caller import keyword_options, warn
from .errors import InvalidInputError, MissingDependencyError, ViewerError

__all__ = [
    "ExposedServerWarning",
    "MeshNotFoundWarning",
    "MeshcatServer",
    "Viewer",
    "load_trajectory",
    "start_server",
    "view_trajectory",
]

#: Root of everything offsetik draws, under meshcat's ``/meshcat``.
ROOT = "offsetik"

_ARM_RGBA = (1.0, 0.45, 0.0, 1.0)  # orange: skeleton segments (same as the HSR's rods)
_JOINT_RGBA = (0.25, 0.25, 0.28, 1.0)  # dark grey: skeleton joints
_PLANNED_COLOR = 0xFFD400  # yellow line: the target path
_ACHIEVED_RGB = (0.0, 0.78, 0.33)  # green points: tool positions reached
_FAILED_RGB = (0.9, 0.1, 0.15)  # red points: samples that failed
_AXIS_RGB = ((0.9, 0.1, 0.1), (0.1, 0.75, 0.1), (0.1, 0.25, 0.95))
_OBSTACLE_COLOR = 0x8899AA  # blue-grey: scene obstacles
_COLLIDING_RGBA = (0.9, 0.1, 0.15, 1.0)  # red: a solution that collides
_CAMERA_DIRECTION = np.array([1.04, 0.75, 0.43])  # camera position / arm reach: three-quarter view

_INSTALL_HINT = "pip install meshcat (or: pip install offsetik, which depends on it)"


class MeshNotFoundWarning(UserWarning):
    """A visual mesh of the URDF could not be found; the arm is drawn as a skeleton."""


class ExposedServerWarning(UserWarning):
    """The meshcat page is served beyond this machine (``host`` other than loopback)."""


_LOOPBACK = ("127.0.0.1", "localhost", "::1")


def _require_meshcat():
    """Import meshcat (and Pinocchio's visualiser), or say what to install."""
    try:
        with warnings.catch_warnings():  # meshcat imports pyzmq's deprecated ioloop module
            warnings.simplefilter("ignore", DeprecationWarning)
            import meshcat  # noqa: F401
            import meshcat.geometry  # noqa: F401
            from pinocchio.visualize import MeshcatVisualizer  # noqa: F401
    except ImportError as exc:
        raise MissingDependencyError(
            f"the viewer needs meshcat, which cannot be imported ({exc}): {_INSTALL_HINT}"
        ) from exc
    if not getattr(sys.modules["pinocchio.visualize.meshcat_visualizer"],
                   "import_meshcat_succeed", True):
        raise MissingDependencyError(f"Pinocchio cannot import meshcat: {_INSTALL_HINT}")
    import meshcat

    return meshcat


# ============================================================================ the server
class MeshcatServer:
    """A meshcat server (ZMQ command socket + web page) running in a subprocess.

    Made by :func:`start_server`.  Use it as a context manager, or call :meth:`stop`; it is
    also stopped when the Python process exits.

    Attributes
    ----------
    zmq_url : str
        Where viewers send commands (``tcp://127.0.0.1:6000``).
    web_url : str
        The page to open in a browser (``http://127.0.0.1:7000/static/``).
    process : subprocess.Popen
        The server process.
    """

    def __init__(self, process: subprocess.Popen, zmq_url: str, web_url: str, stderr, pump):
        self.process = process
        self.zmq_url = zmq_url
        self.web_url = web_url
        self._stderr = stderr
        self._pump = pump
        atexit.register(self.stop)

    @property
    def running(self) -> bool:
        """Whether the server process is still alive."""
        return self.process.poll() is None

    def stop(self, timeout: float = 5.0) -> None:
        """Stop the server process (terminate, then kill after ``timeout`` seconds)."""
        _end(self.process, self._pump, self._stderr, timeout)
        atexit.unregister(self.stop)

    def __enter__(self) -> "MeshcatServer":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def __repr__(self) -> str:
        state = "running" if self.running else "stopped"
        return f"MeshcatServer({self.web_url!r}, zmq_url={self.zmq_url!r}, {state})"


# Runs in the server subprocess: meshcat's own bridge, with the web port selectable (its
# command line only takes the ZMQ URL).  Prints the two URLs the way meshcat-server does.
# It exits when its stdin reaches end-of-file, i.e. when the Python process that started it
# ends, however it ends (even killed), so no server outlives its viewer.
_SERVER_CODE = """\
import os, sys, threading
def _orphan_watch():
    sys.stdin.buffer.read()
    os._exit(0)
threading.Thread(target=_orphan_watch, daemon=True).start()
from meshcat.servers.zmqserver import ZMQWebSocketBridge
host, zmq_url, port, shown = sys.argv[1], sys.argv[2] or None, sys.argv[3], sys.argv[4]
class Bridge(ZMQWebSocketBridge):  # meshcat's web server listens on every interface: not here
    def make_app(self):
        app = super().make_app()
        listen = app.listen
        app.listen = lambda port, **kw: listen(port, address=host, **kw)
        return app
# the command socket stays on loopback: only this machine draws
bridge = Bridge(zmq_url=zmq_url, host="127.0.0.1", port=int(port) if port else None)
bridge.web_url = bridge.web_url.replace("//127.0.0.1:", "//" + shown + ":", 1)
print("zmq_url=" + bridge.zmq_url, flush=True)
print("web_url=" + bridge.web_url, flush=True)
try:
    bridge.run()
except KeyboardInterrupt:
    pass
"""


def start_server(host: str = "127.0.0.1", zmq_port: int | None = None,
                 web_port: int | None = None, timeout: float = 20.0) -> MeshcatServer:
    """Start a meshcat server in a subprocess and wait until it serves.

    Parameters
    ----------
    host : str
        Address the web page is served on: ``"127.0.0.1"`` (default) serves this machine
        only; another address of the machine, or ``"0.0.0.0"`` (every interface), exposes
        the page to the network, with an :class:`ExposedServerWarning`.  The command socket
        always listens on 127.0.0.1.
    zmq_port, web_port : int, optional
        Ports for the command socket and the web page.  By default meshcat takes the first
        free port from 6000 and from 7000 up.
    timeout : float
        Seconds to wait for the server to report its URLs.

    Returns
    -------
    MeshcatServer

    Raises
    ------
    MissingDependencyError
        meshcat is not installed.
    ViewerError
        The server exited or did not start within ``timeout`` (the message holds its stderr).
    """
    _require_meshcat()
    zmq_url = f"tcp://127.0.0.1:{int(zmq_port)}" if zmq_port is not None else ""
    host = str(host)
    shown = socket.gethostname() if host in ("0.0.0.0", "::", "") else host
    if host not in _LOOPBACK:
        warn(f"the viewer's page is served on {host or 'every interface'}: anyone who can reach "
             f"this machine can open it (and watch the scene); serve on 127.0.0.1 to keep it "
             "local", ExposedServerWarning)
    args = [sys.executable, "-u", "-c", _SERVER_CODE, host, zmq_url,
            "" if web_port is None else str(int(web_port)), shown]
    stderr = tempfile.TemporaryFile()
    # a new session: Ctrl-C in a terminal reaches the caller, which stops the server itself
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=stderr, stdin=subprocess.PIPE,
                            start_new_session=True)
    lines: queue.Queue = queue.Queue()

    def pump():  # reads the two URL lines, then keeps the pipe drained
        for raw in proc.stdout:
            lines.put(raw.decode("utf-8", "replace").strip())
        lines.put(None)

    pump_thread = threading.Thread(target=pump, name="meshcat-server-stdout", daemon=True)
    pump_thread.start()
    urls: dict[str, str] = {}
    deadline = time.monotonic() + timeout
    try:
        while len(urls) < 2:
            left = deadline - time.monotonic()
            if left <= 0:
                raise ViewerError(f"the meshcat server did not start within {timeout:g} s"
                                  + _tail(stderr))
            try:
                line = lines.get(timeout=left)
            except queue.Empty:
                continue
            if line is None:
                proc.wait(timeout=5)
                pump_thread.join(timeout=5)
                ports = " or ".join(str(p) for p in (web_port, zmq_port) if p is not None)
                raise ViewerError(
                    f"the meshcat server exited with code {proc.returncode} before serving"
                    + (f" (is port {ports} in use?)" if ports else "") + _tail(stderr)
                )
            key, _, value = line.partition("=")
            if key in ("zmq_url", "web_url"):
                urls[key] = value
    except BaseException:
        _end(proc, pump_thread, stderr)
        raise
    return MeshcatServer(proc, urls["zmq_url"], urls["web_url"], stderr, pump_thread)


def _end(proc: subprocess.Popen, pump: threading.Thread, stderr, timeout: float = 5.0) -> None:
    """Terminate ``proc`` (kill after ``timeout``), let its stdout reader finish, close pipes."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=timeout)
    pump.join(timeout=timeout)  # it ends at the pipe's end-of-file
    for stream in (proc.stdin, proc.stdout, stderr):
        if stream is not None and not stream.closed:
            stream.close()


def _tail(stream, n: int = 1500) -> str:
    try:
        stream.seek(0)
        text = stream.read().decode("utf-8", "replace").strip()
    except (OSError, ValueError):
        return ""
    return f"; its stderr ends with:\n{text[-n:]}" if text else ""


def _request_web_url(zmq_url: str, timeout: float) -> str:
    """Ask the server at ``zmq_url`` for its page URL, or raise :class:`ViewerError`."""
    import zmq

    sock = zmq.Context.instance().socket(zmq.REQ)
    sock.setsockopt(zmq.LINGER, 0)
    try:
        sock.connect(zmq_url)
        sock.send(b"url")
        if not sock.poll(int(timeout * 1000)):
            raise ViewerError(f"no meshcat server answers at {zmq_url} (waited {timeout:g} s); "
                              "start one with `meshcat-server` or leave out the ZMQ URL")
        return sock.recv().decode("utf-8")
    except zmq.ZMQError as exc:
        raise ViewerError(f"cannot reach a meshcat server at {zmq_url}: {exc}") from exc
    finally:
        sock.close()


def _make_window(zmq_url: str, web_url: str, timeout: float):
    """A meshcat ``ViewerWindow`` bound to a running server, with send timeouts.

    meshcat's own window blocks forever when the server does not answer and prints the URL
    to stdout; this subclass connects quietly and turns a silent server into a ViewerError.
    """
    import zmq
    from meshcat.visualizer import ViewerWindow

    class _Window(ViewerWindow):
        def __init__(self):  # the base's __init__ would start a server or block asking one
            self.server_proc = None
            self.zmq_url = zmq_url
            self.web_url = web_url
            self.zmq_socket = None
            self.connect_zmq()

        def connect_zmq(self):
            if self.zmq_socket is not None:
                self.zmq_socket.close()
            sock = self.context.socket(zmq.REQ)
            ms = int(timeout * 1000)
            sock.setsockopt(zmq.LINGER, 0)
            sock.setsockopt(zmq.RCVTIMEO, ms)
            sock.setsockopt(zmq.SNDTIMEO, ms)
            sock.connect(self.zmq_url)
            self.zmq_socket = sock

        def _call(self, fn, *args):
            try:
                return fn(*args)
            except zmq.Again as exc:
                self.connect_zmq()  # a REQ socket that timed out cannot be reused
                raise ViewerError(f"the meshcat server at {self.zmq_url} did not answer "
                                  f"within {timeout:g} s (has it stopped?)") from exc

        def send(self, command):
            return self._call(super().send, command)

        def get_scene(self):
            return self._call(super().get_scene)

        def close(self):
            if self.zmq_socket is not None:
                self.zmq_socket.close()
                self.zmq_socket = None

    return _Window()


# ============================================================================ geometry
def _package_roots(urdf_path: Path, package_dirs) -> list[Path]:
    """Folders that may hold ``package://NAME/...``: the given ones, ROS_PACKAGE_PATH, and the
    URDF's ancestors (a package usually sits above its ``urdf/`` folder)."""
    roots = [Path(d) for d in package_dirs or ()]
    roots += [Path(p) for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    roots += list(urdf_path.parent.parents)
    return roots


def _resolve_mesh(filename: str, urdf_dir: Path, roots: list[Path]) -> Path | None:
    if filename.startswith("package://"):
        rest = filename[len("package://"):]
        for root in roots:
            if (root / rest).is_file():
                return (root / rest).resolve()
        return None
    path = Path(filename[len("file://"):] if filename.startswith("file://") else filename)
    if not path.is_absolute():
        path = urdf_dir / path
    return path.resolve() if path.is_file() else None


def _visual_urdf(urdf_path: Path, package_dirs) -> tuple[str, list[str], bool]:
    """The URDF text with every mesh path made absolute and visuals whose mesh is missing
    removed; the missing meshes (``"link: filename"``); whether any visual is left."""
    tree = ET.parse(urdf_path)
    roots = _package_roots(urdf_path, package_dirs)
    missing = []
    kept = 0
    for link in tree.getroot().iter("link"):
        for visual in list(link.findall("visual")):
            mesh = visual.find("geometry/mesh")
            if mesh is not None:
                found = _resolve_mesh(mesh.get("filename", ""), urdf_path.parent, roots)
                if found is None:
                    missing.append(f"{link.get('name')}: {mesh.get('filename')}")
                    link.remove(visual)
                    continue
                mesh.set("filename", str(found))
            kept += 1
    return ET.tostring(tree.getroot(), encoding="unicode"), missing, kept > 0


def _rotation_z_to(d: np.ndarray) -> np.ndarray:
    """A rotation whose z axis is the unit vector ``d``."""
    z = d / np.linalg.norm(d)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _add_skeleton(model, geom, tip_frame: int, radius: float) -> None:
    """Cylinders from each joint's origin to its children's, spheres at the joints and tool."""
    import coal
    import pinocchio as pin

    def add(name, joint, frame, placement, shape, rgba):
        obj = pin.GeometryObject(name, joint, frame, placement, shape)
        obj.meshColor = np.array(rgba)
        geom.addGeometryObject(obj)

    def segment(name, joint, frame, end):
        length = float(np.linalg.norm(end))
        if length < 1e-6:
            return
        M = pin.SE3(_rotation_z_to(end), end / 2.0)
        add(name, joint, frame, M, coal.Cylinder(radius, length), _ARM_RGBA)

    frame_of_joint = {}
    for fid, f in enumerate(model.frames):
        if f.type == pin.FrameType.JOINT:
            frame_of_joint[f.parentJoint] = fid
    frame_of_joint.setdefault(0, 0)
    for j in range(1, model.njoints):
        parent = model.parents[j]
        end = np.array(model.jointPlacements[j].translation)
        segment(f"skeleton_link_{model.names[j]}", parent, frame_of_joint.get(parent, 0), end)
        add(f"skeleton_joint_{model.names[j]}", j, frame_of_joint.get(j, 0), pin.SE3.Identity(),
            coal.Sphere(1.6 * radius), _JOINT_RGBA)
    tip = model.frames[tip_frame]
    segment("skeleton_tool", tip.parentJoint, frame_of_joint.get(tip.parentJoint, 0),
            np.array(tip.placement.translation))
    add("skeleton_tool_point", tip.parentJoint, frame_of_joint.get(tip.parentJoint, 0),
        pin.SE3(np.eye(3), np.array(tip.placement.translation)), coal.Sphere(1.2 * radius),
        _JOINT_RGBA)


def _build_visuals(arm, skeleton: bool | None):
    """The reduced model and visual GeometryModel for ``arm`` (see :class:`Viewer`)."""
    import pinocchio as pin

    path = Path(arm.urdf_path)
    full = pin.buildModelFromUrdf(str(path))
    text, missing, has_visuals = _visual_urdf(path, arm.package_dirs)
    try:
        geom = pin.buildGeomFromUrdfString(full, text, pin.GeometryType.VISUAL,
                                           package_dirs=[str(p) for p in arm.package_dirs])
    except Exception as exc:  # an unreadable mesh file: show the skeleton alone
        warn(f"cannot load the visuals of {path}: {exc}; showing a kinematic skeleton",
             MeshNotFoundWarning)
        geom = pin.GeometryModel()
        has_visuals = False
    if missing:
        listed = "; ".join(missing)
        warn(
            f"{len(missing)} visual mesh(es) of {path.name} not found: {listed} "
            f"(searched package_dirs [{', '.join(str(p) for p in arm.package_dirs)}], "
            "ROS_PACKAGE_PATH and the URDF's parent folders); drawing a kinematic skeleton",
            MeshNotFoundWarning,
        )
    lock = [full.getJointId(name) for name in arm.locked_joints]
    q0 = pin.neutral(full)
    for name, value in getattr(arm, "locked_values", {}).items():  # joints locked by the user
        jm = full.joints[full.getJointId(name)]
        q0[jm.idx_q:jm.idx_q + jm.nq] = (np.cos(value), np.sin(value)) if jm.nq == 2 else value
    if lock:
        model, geom = pin.buildReducedModel(full, geom, lock, q0)
    else:
        model = full
    if list(model.names) != list(arm.model.names) or model.nq != arm.model.nq:
        raise ViewerError(f"the visual model of {path.name} does not match the arm's model")
    if skeleton is None:
        skeleton = bool(missing) or not has_visuals
    if skeleton:
        tip = model.getFrameId(arm.tip, pin.BODY)
        _add_skeleton(model, geom, tip, radius=0.018 * _reach(model, tip))
    return model, geom


def _reach(model, tip_frame: int) -> float:
    """Length of the chain: the joint offsets plus the tool's (metres), the scene's size scale."""
    total = sum(float(np.linalg.norm(model.jointPlacements[j].translation))
                for j in range(1, model.njoints))
    total += float(np.linalg.norm(model.frames[tip_frame].placement.translation))
    return max(total, 0.3)


# ============================================================================ inputs
def _as_q_array(q, name="q") -> np.ndarray:
    from .checks import real_array

    Q = real_array(q, name, "an (N, 6) array of joint angles (radians)")
    if Q.ndim == 1 and Q.shape == (6,):
        Q = Q[None]
    if Q.ndim != 2 or Q.shape[1] != 6 or Q.shape[0] == 0:
        raise InvalidInputError(
            f"{name} must have shape (N, 6) with N >= 1 (one row per sample), got {Q.shape}"
        )
    return Q


def _as_poses(T, name="T") -> np.ndarray:
    from .checks import real_array

    P = real_array(getattr(T, "homogeneous", T), name, "4x4 homogeneous pose(s)")
    if P.shape[-2:] != (4, 4) or not np.isfinite(P).all():
        raise InvalidInputError(f"{name} must be finite 4x4 pose(s), got shape {P.shape}")
    return P


def load_trajectory(source):
    """Joint vectors, target poses and success flags of a solved trajectory.

    Parameters
    ----------
    source : path, mapping, TrajectoryResult-like or array_like
        An ``.npz`` file (as saved from :class:`offsetik.trajectory.TrajectoryResult`) or a
        mapping with key ``q`` (N, 6, radians) and optionally ``poses`` (N, 4, 4, metres)
        and ``success`` (N,); an object with those attributes; or an (N, 6) array of q.

    Returns
    -------
    q : ndarray, shape (N, 6)
    poses : ndarray, shape (N, 4, 4), or None
    success : ndarray of bool, shape (N,), or None
    """
    if isinstance(source, (str, os.PathLike)):
        path = Path(source)
        if not path.is_file():
            raise InvalidInputError(f"trajectory file not found: {path}")
        try:
            with np.load(path, allow_pickle=False) as data:
                fields = {k: np.array(data[k]) for k in data.files}
        except (OSError, ValueError) as exc:
            raise InvalidInputError(f"cannot read trajectory file {path}: {exc}") from exc
        if "q" not in fields:
            raise InvalidInputError(
                f"trajectory file {path} has no 'q' array (it has: {', '.join(fields) or 'none'})"
            )
        source = fields
    if isinstance(source, dict) or hasattr(source, "files"):
        get = source.get if isinstance(source, dict) else (
            lambda k: source[k] if k in source.files else None)
        q, poses, success = get("q"), get("poses"), get("success")
    elif hasattr(source, "q"):
        q = source.q
        poses = getattr(source, "poses", None)
        success = getattr(source, "success", None)
    else:
        q, poses, success = source, None, None
    from .checks import real_array

    q = real_array(q, "trajectory q", "an (N, 6) array of radians")
    if q.ndim != 2 or q.shape[1] != 6 or q.shape[0] == 0:
        raise InvalidInputError(f"trajectory q must have shape (N, 6), N >= 1; got {q.shape}")
    n = q.shape[0]
    if poses is not None:
        poses = _as_poses(poses, "trajectory poses")
        if poses.shape != (n, 4, 4):
            raise InvalidInputError(f"trajectory poses must have shape ({n}, 4, 4), got {poses.shape}")
    if success is not None:
        success = np.asarray(success).astype(bool).reshape(-1)
        if success.shape != (n,):
            raise InvalidInputError(f"trajectory success must have shape ({n},), got {success.shape}")
    return q, poses, success


# ============================================================================ the viewer
class Viewer:
    """A meshcat scene of one arm.

    Parameters
    ----------
    arm : Arm
        The arm to draw (its URDF's visuals, reduced like ``arm.model``).
    zmq_url : str, optional
        Connect to a running meshcat server (``tcp://127.0.0.1:6000``).  By default a new
        server is started in a subprocess and stopped by :meth:`close`.
    open : bool
        Open the page in the default web browser.
    server : MeshcatServer, optional
        Use this server (from :func:`start_server`); the caller stops it.
    skeleton : bool, optional
        Also draw the kinematic skeleton.  Default: only when a mesh is missing or the URDF
        has no visuals.
    web_port : int, optional
        Web port of the server started here (default: the first free port from 7000).
    host : str
        Address the server started here serves the page on (default ``"127.0.0.1"``: this
        machine only; see :func:`start_server`).
    timeout : float
        Seconds to wait for the server to start and to answer each command.

    Attributes
    ----------
    arm : Arm
    visualizer : pinocchio.visualize.MeshcatVisualizer
        The robot at ``offsetik/robot``.
    vis : meshcat.Visualizer
        The scene root (``/meshcat``), for drawing anything else.
    server : MeshcatServer or None
        The server this viewer uses, when it was started by offsetik.
    """

    @keyword_options
    def __init__(self, arm, zmq_url: str | None = None, open: bool = False, *,
                 server: MeshcatServer | None = None, skeleton: bool | None = None,
                 web_port: int | None = None, host: str = "127.0.0.1", timeout: float = 10.0):
        meshcat = _require_meshcat()
        import pinocchio as pin

        if zmq_url is not None and server is not None:
            raise InvalidInputError("give either zmq_url or server, not both")
        self.arm = arm
        self._timeout = float(timeout)
        self._owns_server = server is None and zmq_url is None
        if self._owns_server:
            server = start_server(host=host, web_port=web_port, timeout=max(timeout, 20.0))
        self.server = server
        try:
            if server is not None:
                zmq_url, web_url = server.zmq_url, server.web_url
            else:
                web_url = _request_web_url(zmq_url, self._timeout)
            self._window = _make_window(zmq_url, web_url, self._timeout)
            self.vis = meshcat.Visualizer(window=self._window)
            self._clear_server_scene()
            self._model, self._geom = _build_visuals(arm, skeleton)
            self._reach = _reach(self._model, self._model.getFrameId(arm.tip))
            self.set_camera()  # first, so that a page opened later applies it before the meshes
            self._robot_path = f"{ROOT}/robot"
            self.visualizer = self._new_instance(self._robot_path)
            self._instances: list = []  # visualisers of show_solutions' side-by-side arms
            self._animation = None  # (meshcat Animation, repetitions) of the last trajectory
            self._playing = False
            self._q_map = self._chain_map()
            # scene coordinates are the URDF root's; poses are in the arm's base frame
            data = self.visualizer.data
            pin.framesForwardKinematics(self._model, data, pin.neutral(self._model))
            self._T_world_base = data.oMf[self._model.getFrameId(arm.base)].homogeneous.copy()
            self.show(np.clip(np.zeros(6), arm.lower, arm.upper))
        except BaseException:
            self.close()
            raise
        if open:
            self.open()

    # ------------------------------------------------------------------ plumbing
    def _clear_server_scene(self) -> None:
        """Remove what an earlier viewer left on the server under ``offsetik/``."""
        from meshcat.animation import Animation

        self.vis[ROOT].delete()
        if any(c.get("type") == "set_animation" and c.get("animations") for c in self.scene()):
            self.vis.set_animation(Animation(), play=False)

    def _new_instance(self, root: str, rgba=None):
        from pinocchio.visualize import MeshcatVisualizer

        geom = self._geom
        if rgba is not None:  # one colour for every body (a colliding solution)
            geom = geom.copy()
            for obj in geom.geometryObjects:
                obj.meshColor = np.array(rgba)
                obj.overrideMaterial = True
        viz = MeshcatVisualizer(self._model, None, geom)
        viz.initViewer(viewer=self.vis)
        viz.loadViewerModel(rootNodeName=root)
        return viz

    def _chain_map(self):
        model = self._model
        out = []
        for name in self.arm.joint_names:
            j = model.joints[model.getJointId(name)]
            out.append((j.idx_q, j.nq == 2))
        return out

    def _to_pin(self, q: np.ndarray) -> np.ndarray:
        import pinocchio as pin

        qp = pin.neutral(self._model)
        for (k, cossin), angle in zip(self._q_map, q):
            if cossin:
                qp[k], qp[k + 1] = math.cos(angle), math.sin(angle)
            else:
                qp[k] = angle
        return qp

    def _world(self, T: np.ndarray) -> np.ndarray:
        return self._T_world_base @ T

    @property
    def url(self) -> str:
        """The page to open in a browser."""
        return self._window.web_url

    @property
    def zmq_url(self) -> str:
        """The server's command socket."""
        return self._window.zmq_url

    def open(self) -> "Viewer":
        """Open the page in the default web browser."""
        import webbrowser

        webbrowser.open(self.url, new=2)
        return self

    # ------------------------------------------------------------------ drawing
    @keyword_options
    def set_camera(self, position=None) -> None:
        """Put the camera at ``position`` (world frame, metres), looking at the world origin.

        The camera orbits about the origin when dragged (meshcat's orbit controls centre
        there whatever the camera's parent transform).  Default: a three-quarter view from
        about the arm's reach away.
        """
        if position is None:
            position = self._reach * _CAMERA_DIRECTION
        from .checks import real_array

        p = real_array(position, "position", "3 coordinates (metres)")
        if p.shape != (3,) or not np.isfinite(p).all():
            raise InvalidInputError(f"position must be 3 finite coordinates (metres), got {position!r}")
        # the camera lives in a Y-up frame: world (x, y, z) is (x, z, -y) there
        self.vis["/Cameras/default/rotated/<object>"].set_property(
            "position", [float(p[0]), float(p[2]), float(-p[1])])

    def show(self, q) -> None:
        """Put the arm at joint angles ``q`` (radians, shape (6,)).

        A trajectory animation that is playing is paused (its controls stay), and the
        side-by-side solutions of :meth:`show_solutions` are removed.
        """
        q = self.arm.check_q(q)
        if self._animation is not None and self._playing:
            anim, reps = self._animation
            self.vis.set_animation(anim, play=False, repetitions=reps)
            self._playing = False
        if self._instances:
            self.vis[f"{ROOT}/solutions"].delete()
            self._instances = []
            self.vis[self._robot_path].set_property("visible", True)
            self.set_camera()
        self.visualizer.display(self._to_pin(q))

    @keyword_options
    def show_target(self, T, name: str = "target", scale: float | None = None) -> str:
        """Draw pose ``T`` (4x4, base frame, metres) as an axes triad (x red, y green, z blue).

        Returns the triad's scene path; a second call with the same ``name`` moves it.
        """
        T = _as_poses(T)
        if T.shape != (4, 4):
            raise InvalidInputError(f"T must be one 4x4 pose, got shape {T.shape}")
        path = f"{ROOT}/targets/{name}"
        self._triad(path, scale or 0.12 * self._reach)
        self.vis[path].set_transform(self._world(T))
        return path

    def _triad(self, path: str, length: float) -> None:
        import meshcat.geometry as mg

        radius = length / 25.0
        rot = (  # meshcat cylinders run along y: turn them onto x, y and z
            np.array([[0, 1, 0, 0], [-1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]]),
            np.eye(4),
            np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1.0]]),
        )
        for axis, (name, rgb, R) in enumerate(zip("xyz", _AXIS_RGB, rot)):
            node = self.vis[f"{path}/{name}"]
            node.set_object(mg.Cylinder(length, radius), mg.MeshLambertMaterial(color=_hex(rgb)))
            M = R.copy()
            M[axis, 3] = length / 2.0
            node.set_transform(M)
        self.vis[f"{path}/origin"].set_object(
            mg.Sphere(1.8 * radius), mg.MeshLambertMaterial(color=0xFFFFFF))

    @keyword_options
    def show_scene(self, scene, root: str | None = None) -> None:
        """Draw a :class:`~offsetik.Scene`'s obstacles (at ``offsetik/scene/<name>``).

        Parameters
        ----------
        scene : Scene
            Obstacles in the arm's base frame.
        root : str, optional
            Meshcat path to draw under (default ``offsetik/scene``).
        """
        import meshcat.geometry as mg

        root = root or f"{ROOT}/scene"
        self.vis[root].delete()
        mat = mg.MeshLambertMaterial(color=_OBSTACLE_COLOR, opacity=0.85, transparent=True)
        # meshcat's cylinder runs along its y axis; the scene's along z
        y_to_z = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1.0]])
        for o in scene:
            node = self.vis[f"{root}/{o.name}"]
            M = self._world(o.pose)
            if o.shape == "box":
                node.set_object(mg.Box(list(o.size)), mat)
            elif o.shape == "sphere":
                node.set_object(mg.Sphere(o.size[0]), mat)
            elif o.shape in ("cylinder", "capsule"):
                r, length = o.size
                node["body"].set_object(mg.Cylinder(length, r), mat)
                node["body"].set_transform(y_to_z)
                if o.shape == "capsule":
                    for end, z in (("top", length / 2), ("bottom", -length / 2)):
                        node[end].set_object(mg.Sphere(r), mat)
                        E = np.eye(4)
                        E[2, 3] = z
                        node[end].set_transform(E)
            else:
                loader = {".stl": mg.StlMeshGeometry, ".obj": mg.ObjMeshGeometry,
                          ".dae": mg.DaeMeshGeometry}.get(o.mesh.suffix.lower())
                if loader is None:
                    warn(f"cannot draw mesh {o.mesh} of obstacle {o.name!r}: meshcat "
                         "reads .stl, .obj and .dae", MeshNotFoundWarning)
                    continue
                node.set_object(loader.from_file(str(o.mesh)), mat)
                M = M @ np.diag([o.size[0]] * 3 + [1.0])
            node.set_transform(M)

    @keyword_options
    def show_solutions(self, qs, T=None, *, layout: str = "side", spacing: float | None = None,
                       period: float = 1.5, scene=None) -> None:
        """Show several joint vectors for one pose (e.g. every IK solution).

        Parameters
        ----------
        qs : sequence of array_like (6,), or of results with ``.q``
            The configurations (radians).
        T : array_like (4, 4), optional
            The pose they reach (base frame); drawn as a triad with each instance.
        layout : {"side", "cycle"}
            ``"side"``: one robot per solution in a row along the world y axis, ``spacing``
            metres apart (default: about the arm's reach).  ``"cycle"``: the one robot steps
            through the solutions, ``period`` seconds each, looping (an animation).
        scene : Scene, optional
            Draw its obstacles with every instance (layout ``"side"``), colour the solutions
            that collide (with the scene or themselves) red, and name the colliding pair in the
            scene tree: a red marker ``collides <link>-<obstacle>`` at the contact.
        """
        Q = _as_q_array([getattr(q, "q", q) for q in qs], "qs")
        if layout not in ("side", "cycle"):
            raise InvalidInputError(f"layout must be 'side' or 'cycle', got {layout!r}")
        for q in Q:
            self.arm.check_q(q, "each solution")
        if T is not None:
            T = _as_poses(T)
        if layout == "cycle":
            self.show(Q[0])
            if T is not None:
                self.show_target(T)
            times = []
            frames = []
            for k, q in enumerate(Q):
                times += [k * period, (k + 1) * period - 1e-3]
                frames += [q, q]
            self._animate(np.array(times), np.array(frames), fps=1.0, play=True,
                          repetitions=math.inf)
            return
        self.show(Q[0])
        self.vis[self._robot_path].set_property("visible", False)
        spacing = float(spacing) if spacing is not None else 1.1 * self._reach
        n = len(Q)
        for k, q in enumerate(Q):
            root = f"{ROOT}/solutions/{k}"
            hits = () if scene is None else self.arm.collisions(q, scene)
            viz = self._new_instance(f"{root}/robot", _COLLIDING_RGBA if hits else None)
            viz.display(self._to_pin(q))
            if scene is not None:
                self.show_scene(scene, f"{root}/scene")
            if hits:
                self._collision_marker(f"{root}/collides {hits[0].pair}", q, scene)
            M = np.eye(4)
            M[1, 3] = (k - (n - 1) / 2.0) * spacing
            self.vis[root].set_transform(M)
            if T is not None:
                self._triad(f"{root}/target", 0.12 * self._reach)
                self.vis[f"{root}/target"].set_transform(self._world(T))
            self._instances.append(viz)
        self.set_camera((1.0 + 0.45 * (n - 1)) * self._reach * _CAMERA_DIRECTION)

    def _collision_marker(self, path: str, q, scene) -> None:
        """A red sphere where the deepest colliding pair of ``q`` touches."""
        import meshcat.geometry as mg

        p = self.arm._collision_model().contact_point(q, scene)
        p = np.zeros(3) if p is None else p
        self.vis[path].set_object(mg.Sphere(0.03 * self._reach),
                                  mg.MeshLambertMaterial(color=_hex(_COLLIDING_RGBA)))
        M = np.eye(4)
        M[:3, 3] = p  # collision geometry lives in the URDF root's frame, as the scene does
        self.vis[path].set_transform(M)

    @keyword_options
    def show_trajectory(self, q, poses=None, success=None, *, fps: float = 30.0,
                        play: bool = True, repetitions: int = 1) -> None:
        """Draw a solved path and animate the arm along it.

        Parameters
        ----------
        q : array_like, shape (N, 6)
            Joint angles per sample (radians).  Rows with NaN are skipped (the arm holds the
            previous sample).
        poses : array_like, shape (N, 4, 4), optional
            The target poses (base frame, metres): drawn as a yellow line.  Without them the
            line follows the tool positions reached.
        success : array_like of bool, shape (N,), optional
            Per-sample success; failed samples' tool points are red, the others green.
        fps : float
            Animation samples per second.
        play : bool
            Start playing at once (the page's Animations controls play, pause and scrub).
        repetitions : int
            How many times the animation plays.
        """
        import meshcat.geometry as mg

        Q, poses, success = load_trajectory(
            {"q": q, "poses": poses, "success": success})
        valid = np.isfinite(Q).all(axis=1)
        if not valid.any():
            raise InvalidInputError("the trajectory has no finite joint vector to show")
        if success is None:
            success = valid
        if fps <= 0:
            raise InvalidInputError(f"fps must be positive, got {fps}")
        tool = np.full((len(Q), 3), np.nan)
        for i in np.flatnonzero(valid):
            tool[i] = self._world(self.arm.fk(Q[i]))[:3, 3]
        base = f"{ROOT}/trajectory"
        self.vis[base].delete()
        planned = (np.einsum("ij,njk->nik", self._T_world_base, poses)[:, :3, 3]
                   if poses is not None else tool[valid])
        self.vis[f"{base}/planned"].set_object(mg.Line(
            mg.PointsGeometry(np.ascontiguousarray(planned.T, dtype=np.float32)),
            mg.LineBasicMaterial(color=_PLANNED_COLOR, linewidth=2)))
        size = 0.007 * self._reach
        for name, mask, rgb in (("achieved", valid & success, _ACHIEVED_RGB),
                                ("failed", valid & ~success, _FAILED_RGB)):
            if mask.any():
                pts = np.ascontiguousarray(tool[mask].T, dtype=np.float32)
                colors = np.tile(np.array(rgb, dtype=np.float32)[:, None], (1, pts.shape[1]))
                self.vis[f"{base}/{name}"].set_object(
                    mg.Points(mg.PointsGeometry(pts, color=colors), mg.PointsMaterial(size=size)))
        # hold the previous valid sample where a row is NaN
        idx = np.maximum.accumulate(np.where(valid, np.arange(len(Q)), -1))
        idx[idx < 0] = np.flatnonzero(valid)[0]
        frames = Q[idx]
        self._triad(f"{base}/tool", 0.08 * self._reach)
        self.vis[f"{base}/tool"].set_transform(self._world(self.arm.fk(frames[0])))
        self._animation = None  # replaced below: no need to pause the previous one
        self.show(frames[0])
        self._animate(np.arange(len(Q), dtype=float), frames, fps=float(fps), play=play,
                      repetitions=repetitions, tool_path=f"{base}/tool")

    @keyword_options
    def play(self, timed, *, rate: float = 1.0, play: bool = True, repetitions: int = 1,
             readout: bool = True) -> None:
        """Play a timed trajectory at real speed (times ``rate``), with a time readout.

        Parameters
        ----------
        timed : TimedTrajectory, or a path to one (``.csv``, ``.json``, ``.npz``)
            From :meth:`offsetik.TrajectoryResult.timed` or ``offsetik track --timed --out``.
        rate : float
            Playback speed: 1 is real time, 0.5 half speed, 2 twice as fast.
        play : bool
            Start playing at once (the page's Animations controls play, pause and scrub).
        repetitions : int
            How many times the animation plays.
        readout : bool
            Show the trajectory's time (seconds, two decimals) as a seven-segment display
            above the arm, animated with it (it follows the scrubber too).

        Raises
        ------
        InvalidInputError
            ``rate`` is not positive, or the trajectory's joints are not this arm's.
        """
        import meshcat.geometry as mg

        from .timing import TimedTrajectory

        traj = timed if isinstance(timed, TimedTrajectory) else TimedTrajectory.load(timed)
        if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0):
            raise InvalidInputError(f"rate must be a positive number (1 = real time), got {rate!r}")
        if tuple(traj.joint_names) != tuple(self.arm.joint_names):
            raise InvalidInputError(f"the trajectory's joints {list(traj.joint_names)} are not "
                                    f"{self.arm.name}'s {list(self.arm.joint_names)}")
        step = max(1, int(round(PLAY_FRAME / traj.dt)))  # keyframes at most every PLAY_FRAME s
        idx = np.unique(np.append(np.arange(0, len(traj.t), step), len(traj.t) - 1))
        frames, times = np.asarray(traj.q)[idx], np.asarray(traj.t)[idx]
        base = f"{ROOT}/trajectory"
        self.vis[base].delete()
        tool = np.array([self._world(T)[:3, 3] for T in self.arm.fk_batch(frames)])
        self.vis[f"{base}/planned"].set_object(mg.Line(
            mg.PointsGeometry(np.ascontiguousarray(tool.T, dtype=np.float32)),
            mg.LineBasicMaterial(color=_PLANNED_COLOR, linewidth=2)))
        self._triad(f"{base}/tool", 0.08 * self._reach)
        self.vis[f"{base}/tool"].set_transform(self._world(self.arm.fk(frames[0])))
        extra = {}
        if readout:
            extra = _clock(self.vis[f"{base}/clock"], traj.duration, self._reach, float(rate))
        self._animation = None
        self.show(frames[0])
        self._animate(times, frames, fps=float(rate), play=play, repetitions=repetitions,
                      tool_path=f"{base}/tool", extra=extra)

    def _animate(self, times, frames, fps, play, repetitions, tool_path=None, extra=None) -> None:
        """Send an animation of the robot (and a tool triad) through ``frames`` at ``times``."""
        import pinocchio as pin
        from meshcat.animation import Animation, AnimationClip, AnimationTrack

        viz = self.visualizer
        model, data, geom, gdata = viz.model, viz.data, viz.visual_model, viz.visual_data
        nodes = [self.vis[viz.getViewerNodeName(g, pin.GeometryType.VISUAL)].path
                 for g in geom.geometryObjects]
        pos = [[] for _ in nodes]
        quat = [[] for _ in nodes]
        tool_pos, tool_quat = [], []
        for q in frames:
            pin.forwardKinematics(model, data, self._to_pin(q))
            pin.updateGeometryPlacements(model, data, geom, gdata)
            for k, M in enumerate(gdata.oMg):
                pos[k].append(M.translation.tolist())
                quat[k].append(pin.Quaternion(M.rotation).coeffs().tolist())  # x, y, z, w
            if tool_path is not None:
                Tw = self._world(self.arm.fk(q))
                tool_pos.append(Tw[:3, 3].tolist())
                tool_quat.append(pin.Quaternion(Tw[:3, :3]).coeffs().tolist())
        t = [float(x) for x in times]

        def clip(p, qt):
            return AnimationClip(tracks={
                "position": AnimationTrack("position", "vector3", list(t), p),
                "quaternion": AnimationTrack("quaternion", "quaternion", list(t), qt),
            }, fps=fps)

        anim = Animation(default_framerate=fps)
        for path, p, qt in zip(nodes, pos, quat):
            anim.clips[path] = clip(p, qt)
        if tool_path is not None:
            anim.clips[self.vis[tool_path].path] = clip(tool_pos, tool_quat)
        for path, c in (extra or {}).items():
            anim.clips[path] = c
        self.vis.set_animation(anim, play=play, repetitions=repetitions)
        self._animation = (anim, repetitions)
        self._playing = bool(play)

    # ------------------------------------------------------------------ capability maps
    @keyword_options
    def show_map(self, cmap, column: str = "index", *, legend: bool = True) -> int:
        """Draw a capability map (:class:`offsetik.reach.CapabilityMap`) as voxels coloured by
        ``column`` (the reachability index by default), with a colour legend beside it.

        The computed voxels whose value is above 0 are drawn as cubes-sized points at
        ``offsetik/map/voxels``, coloured with viridis on 0 … 1 (the index; other columns
        are scaled by their maximum); the legend at ``offsetik/map/legend`` is a column of
        :data:`MAP_LEGEND_BINS` boxes of the colours of 0.1 … 1.0, with a labelled board
        when matplotlib is installed.

        Returns
        -------
        int
            The number of voxels drawn.
        """
        import meshcat.geometry as mg

        values = cmap.column(column)
        top = 1.0 if column == "index" else max(float(values.max()), 1e-12)
        keep = cmap.voxel_done() & (values > 0)
        P = cmap.centres()[keep]
        node = self.vis[f"{ROOT}/map"]
        node.delete()
        colours = map_colours(values[keep] / top)
        node["voxels"].set_object(mg.PointCloud(P.T.astype(np.float32), colours.T.astype(np.float32),
                                                size=MAP_POINT_SIZE * float(cmap.grid.voxel)))
        node.set_transform(self._T_world_base)
        # step back so the whole grid is in view (the orbit centre stays the world origin)
        g = cmap.grid
        corners = np.abs(np.stack([np.asarray(g.origin), np.asarray(g.origin) + g.voxel * (np.asarray(g.shape) - 1)]))
        radius = float(np.linalg.norm(corners.max(axis=0))) + g.voxel
        d = _CAMERA_DIRECTION / np.linalg.norm(_CAMERA_DIRECTION)
        self.set_camera(max(self._reach * float(np.linalg.norm(_CAMERA_DIRECTION)), 2.2 * radius) * d)
        if legend:
            self._map_legend(node["legend"], cmap, column, top)
        return int(keep.sum())

    def _map_legend(self, node, cmap, column: str, top: float) -> None:
        """Boxes of the colours of 0.1 … 1.0 stacked beside the grid, as tall as it, and (with
        matplotlib) a labelled colour bar facing the default camera."""
        import meshcat.geometry as mg

        g = cmap.grid
        height = max(g.shape[2] * g.voxel, 0.2)
        edge = height / MAP_LEGEND_BINS
        x = g.origin[0] + g.shape[0] * g.voxel + edge
        y = g.origin[1] + g.shape[1] * g.voxel
        z0 = g.origin[2] - 0.5 * g.voxel + 0.5 * edge
        for b in range(MAP_LEGEND_BINS):
            v = (b + 1) / MAP_LEGEND_BINS
            box = node[f"bin{b}"]
            box.set_object(mg.Box([edge, edge, edge]),
                           mg.MeshLambertMaterial(color=_hex(map_colours(np.array([v]))[0])))
            box.set_transform(_translation(x, y, z0 + b * edge))
        board = _legend_png(column, top)
        if board is not None:
            # a thin opaque box whose +z face (where three.js draws the texture upright) faces
            # the default camera, "up" along the world's z, just right of the boxes on screen
            phi = math.atan2(_CAMERA_DIRECTION[1], _CAMERA_DIRECTION[0])
            right = np.array([-math.sin(phi), math.cos(phi), 0.0])
            width = 0.6 * height
            T = np.eye(4)
            T[:3, 0] = right
            T[:3, 1] = (0.0, 0.0, 1.0)
            T[:3, 2] = (math.cos(phi), math.sin(phi), 0.0)
            T[:3, 3] = np.array([x, y, z0 - 0.5 * edge + 0.5 * height]) + (0.5 * width + edge) * right
            mat = mg.MeshBasicMaterial(map=mg.ImageTexture(image=mg.PngImage(board)))
            node["labels"].set_object(mg.Box([width, height, 1e-3]), mat)
            node["labels"].set_transform(T)

    # ------------------------------------------------------------------ state
    def scene(self) -> list[dict]:
        """The commands the server holds for a newly opened page, decoded.

        Each item is a dict with ``"type"`` (``set_object``, ``set_transform``,
        ``set_property``, ``set_animation``) and ``"path"``: the scene as the browser gets it.
        """
        return _scene_commands(self._window)

    @keyword_options
    def scene_paths(self, kind: str = "set_object") -> list[str]:
        """Sorted scene paths (``/meshcat/offsetik/...``) that the server holds a ``kind`` for."""
        return sorted({c["path"] for c in self.scene() if c.get("type") == kind})

    @keyword_options
    def serve_forever(self, poll: float = 0.5) -> None:
        """Block until Ctrl-C (or until the server started here exits), then :meth:`close`."""
        try:
            while self.server is None or self.server.running:
                time.sleep(poll)
        except KeyboardInterrupt:
            pass
        finally:
            self.close()

    def close(self) -> None:
        """Disconnect, and stop the server if this viewer started it."""
        window = getattr(self, "_window", None)
        if window is not None:
            window.close()
        if self._owns_server and self.server is not None:
            self.server.stop()

    def __enter__(self) -> "Viewer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        url = getattr(getattr(self, "_window", None), "web_url", "?")
        return f"Viewer({self.arm.name!r}, url={url!r})"


def _scene_commands(window) -> list[dict]:
    """Decode the commands that meshcat's ``get_scene`` page replays (see :meth:`Viewer.scene`)."""
    import umsgpack

    html = window.get_scene()
    blobs = re.findall(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)', html)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


#: Boxes of the capability map's legend (values 0.1, 0.2, ..., 1.0).
MAP_LEGEND_BINS = 10
#: Drawn size of a map voxel, as a fraction of its edge (gaps let the eye see the layers).
MAP_POINT_SIZE = 0.5
#: viridis at 0, 0.05, ..., 1 (matplotlib's table), so that the map needs no matplotlib.
_VIRIDIS = np.array([
    (0.267004, 0.004874, 0.329415), (0.280267, 0.073417, 0.397163), (0.282623, 0.140926, 0.457517),
    (0.273006, 0.204520, 0.501721), (0.253935, 0.265254, 0.529983), (0.229739, 0.322361, 0.545706),
    (0.206756, 0.371758, 0.553117), (0.183898, 0.422383, 0.556944), (0.163625, 0.471133, 0.558148),
    (0.144759, 0.519093, 0.556572), (0.127568, 0.566949, 0.550556), (0.119423, 0.611141, 0.538982),
    (0.134692, 0.658636, 0.517649), (0.185783, 0.704891, 0.485273), (0.266941, 0.748751, 0.440573),
    (0.369214, 0.788888, 0.382914), (0.477504, 0.821444, 0.318195), (0.606045, 0.850733, 0.236712),
    (0.741388, 0.873449, 0.149561), (0.876168, 0.891125, 0.095250), (0.993248, 0.906157, 0.143936)])


def map_colours(values) -> np.ndarray:
    """RGB (N, 3) in 0 … 1 of ``values`` on 0 … 1 (viridis, linear between 21 stops)."""
    v = np.clip(np.asarray(values, dtype=float), 0.0, 1.0)
    grid = np.linspace(0.0, 1.0, _VIRIDIS.shape[0])
    return np.column_stack([np.interp(v, grid, _VIRIDIS[:, c]) for c in range(3)])


def _translation(x, y, z) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def _legend_png(column: str, top: float) -> bytes | None:
    """A small labelled colour bar (PNG bytes), or None without matplotlib."""
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.colorbar import ColorbarBase
        from matplotlib.colors import Normalize
        from matplotlib.figure import Figure
    except ImportError:
        return None
    import io

    import matplotlib

    fig = Figure(figsize=(1.2, 2.0), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.1, 0.05, 0.25, 0.9))
    ColorbarBase(ax, cmap=matplotlib.colormaps["viridis"], norm=Normalize(0.0, top),
                 label="reachability index" if column == "index" else column)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", facecolor="white")
    return buf.getvalue()


#: Viewer.play: keyframes of the arm at most this often (s); three.js interpolates between.
PLAY_FRAME = 0.01
#: The time readout's resolution (s) and segments of each digit 0-9 (a top, b top right,
#: c bottom right, d bottom, e bottom left, f top left, g middle).
CLOCK_STEP = 0.01
SEVEN_SEGMENTS = ("abcdef", "bc", "abdeg", "abcdg", "bcfg", "acdfg", "acdefg", "abc", "abcdefg",
                  "abcdfg")


def _clock(node, duration: float, reach: float, fps: float) -> dict:
    """A seven-segment time readout under ``node`` (boxes facing the default camera, above the
    arm) and its animation: {path: AnimationClip} toggling each segment's ``visible``."""
    import meshcat.geometry as mg
    from meshcat.animation import AnimationClip, AnimationTrack

    k = np.arange(int(math.floor(duration / CLOCK_STEP + 1e-9)) + 1)
    hundredths = k * int(round(CLOCK_STEP * 100))
    n_int = max(1, len(str(int(hundredths[-1]) // 100)))
    h = 0.08 * reach  # digit height
    w, th = 0.55 * h, 0.12 * h
    seg = {"a": (0, h / 2, w, th), "d": (0, -h / 2, w, th), "g": (0, 0, w, th),
           "b": (w / 2, h / 4, th, h / 2), "c": (w / 2, -h / 4, th, h / 2),
           "f": (-w / 2, h / 4, th, h / 2), "e": (-w / 2, -h / 4, th, h / 2)}
    phi = math.atan2(_CAMERA_DIRECTION[1], _CAMERA_DIRECTION[0])
    T = np.eye(4)
    T[:3, 0] = (-math.sin(phi), math.cos(phi), 0.0)
    T[:3, 1] = (0.0, 0.0, 1.0)
    T[:3, 2] = (math.cos(phi), math.sin(phi), 0.0)
    T[:3, 3] = (0.0, 0.0, 1.25 * reach)
    node.set_transform(T)
    mat = mg.MeshLambertMaterial(color=0x202020)
    clips = {}
    digits = [(f"i{p}", 10 ** (p + 2)) for p in range(n_int - 1, -1, -1)] + [("f0", 10), ("f1", 1)]
    pitch = 1.6 * w
    for col, (name, div) in enumerate(digits):
        x0 = (col + (0.5 if name.startswith("f") else 0.0)) * pitch
        value = (hundredths // div) % 10
        # leading zeros of the integer part are blank, except the units digit
        blank = (hundredths < div) & (div > 100) if name.startswith("i") else np.zeros(len(k), bool)
        for letter, (x, y, sx, sy) in seg.items():
            on = np.isin(value, [d for d in range(10) if letter in SEVEN_SEGMENTS[d]]) & ~blank
            part = node[f"{name}/{letter}"]
            part.set_object(mg.Box([sx, sy, th / 2]), mat)
            part.set_transform(_translation(x0 + x, y, 0.0))
            change = np.flatnonzero(np.diff(on.astype(int))) + 1
            keys = np.concatenate([[0], change])
            times = (k[keys] * CLOCK_STEP).tolist()
            values = [bool(v) for v in on[keys]]
            if times[-1] < duration:
                times.append(float(duration))
                values.append(values[-1])
            clips[part.path] = AnimationClip(
                tracks={"visible": AnimationTrack("visible", "boolean", times, values)}, fps=fps)
    point = node["point"]
    point.set_object(mg.Box([th, th, th / 2]), mat)
    point.set_transform(_translation((n_int - 0.5 + 0.25) * pitch, -h / 2, 0.0))
    return clips


def _hex(rgb) -> int:
    r, g, b = (int(round(255 * float(c))) for c in rgb[:3])
    return (r << 16) | (g << 8) | b


@keyword_options
def view_trajectory(arm, trajectory, *, poses=None, success=None, fps: float = 30.0,
                    viewer: Viewer | None = None, zmq_url: str | None = None,
                    open: bool = False, block: bool = False, file=None) -> Viewer:
    """Show a solved trajectory of ``arm`` in the browser, animated.

    Parameters
    ----------
    arm : Arm
    trajectory : TrajectoryResult, path to .npz, mapping or array_like (N, 6)
        Anything :func:`load_trajectory` reads.  ``poses``/``success`` given here override
        the ones it holds.
    poses, success : optional
        Target poses (N, 4, 4) and success flags (N,).
    fps : float
        Animation samples per second.
    viewer : Viewer, optional
        Draw into this viewer; by default a new one (and server) is made.
    zmq_url : str, optional
        For a new viewer: connect to this meshcat server instead of starting one.
    open : bool
        Open the page in the web browser.
    block : bool
        Print the page URL, then serve until Ctrl-C and close the viewer.
    file : file-like, optional
        Where ``block`` prints the URL (default: stdout).

    Returns
    -------
    Viewer
    """
    q, p, s = load_trajectory(trajectory)
    poses = p if poses is None else poses
    success = s if success is None else success
    if viewer is None:
        viewer = Viewer(arm, zmq_url=zmq_url)
    viewer.show_trajectory(q, poses, success, fps=fps)
    if open:
        viewer.open()
    if block:
        print(viewer.url, file=file or sys.stdout, flush=True)
        viewer.serve_forever()
    return viewer
