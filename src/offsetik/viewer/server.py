"""The meshcat server (a subprocess serving the page and the command socket) and the window
that sends it commands."""

from __future__ import annotations

import atexit
import base64
import queue
import re
import socket
import subprocess
import sys
import tempfile
import threading
import time
import warnings

from ..caller import warn
from ..errors import MissingDependencyError, ViewerError

__all__ = ["ExposedServerWarning", "MeshcatServer", "start_server"]

_INSTALL_HINT = "pip install meshcat (or: pip install offsetik, which depends on it)"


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


def request_web_url(zmq_url: str, timeout: float) -> str:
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



def _scene_commands(window) -> list[dict]:
    """Decode the commands that meshcat's ``get_scene`` page replays (see :meth:`Viewer.scene`)."""
    import umsgpack

    html = window.get_scene()
    blobs = re.findall(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)', html)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


