"""``offsetik view ROBOT``: show an arm, a pose or a solved trajectory in the browser.

Starts a meshcat server (or uses the one at ``--zmq-url``), prints the page's URL on its own
line as soon as it serves, draws the scene and keeps serving until Ctrl-C.  The page is served
on 127.0.0.1 only, unless ``--host`` names another address (``0.0.0.0``: every interface,
with a warning).  ``--once`` (or the environment variable ``OFFSETIK_VIEW_ONCE=1``) draws and
exits, stopping the server, and prints no URL (it would be dead); with ``--zmq-url`` the
command prints that server's URL and returns after drawing, the scene staying on that server.

* ``--trajectory result.npz``: a :class:`~offsetik.trajectory.TrajectoryResult` saved by
  ``offsetik track --out``: target path, tool points reached and the animated arm.
* ``--traj traj.json``: a timed trajectory (``offsetik track --timed --out``, ``.csv``,
  ``.json`` or ``.npz``), played at real speed (``--rate R``: R times faster) with a time
  readout.
* ``--pose X Y Z R P Y``: a target pose (metres; roll, pitch, yaw about fixed x, y, z,
  ``R = Rz(Y)·Ry(P)·Rx(R)`` as in URDF); the arm is shown at its IK solution, or with
  ``--all`` at every solution side by side.
* ``--q Q1 .. Q6``: the arm at these joint angles.
* ``--map MAP.zarr``: a capability map written by ``offsetik reach --voxel``, its voxels
  coloured by reachability index, with a legend.

Angles are radians unless ``--deg``.
"""

from __future__ import annotations

import contextlib
import math
import os
import signal
import sys

import numpy as np

from ..errors import InvalidInputError
from . import (add_pose_arguments, add_robot_argument, add_scene_argument, check_radians, load_robot,
               load_scene, pose_from_args, refuse_unused)

#: Set to 1 to make ``offsetik view`` draw and exit (as ``--once``), e.g. in tests.
ONCE_ENV = "OFFSETIK_VIEW_ONCE"


def register(parser) -> None:
    """Add the arguments of ``offsetik view``."""
    add_robot_argument(parser)
    what = parser.add_mutually_exclusive_group()
    what.add_argument("--trajectory", metavar="RESULT.npz", default=None,
                      help="a solved trajectory saved by `offsetik track --out`")
    what.add_argument("--traj", metavar="TRAJ", default=None,
                      help="a timed trajectory (`offsetik track --timed --out`: .csv, .json, .npz), "
                           "played at real speed with a time readout")
    what.add_argument("--pose", nargs=6, type=float, metavar=("X", "Y", "Z", "R", "P", "Y"),
                      default=None, help="a target pose: metres, then roll pitch yaw (the same "
                                         "as --xyz X Y Z --rpy R P Y)")
    what.add_argument("--q", nargs=6, type=float, metavar="Q", default=None,
                      help="show the arm at these joint angles")
    what.add_argument("--map", metavar="MAP.zarr", default=None,
                      help="a capability map (`offsetik reach --voxel`): voxels coloured by reachability index")
    add_pose_arguments(parser.add_argument_group("target pose, as `offsetik solve` takes it"),
                       required=False)
    parser.add_argument("--deg", action="store_true", help="angles of --pose/--rpy/--q are in degrees")
    parser.add_argument("--all", action="store_true",
                        help="with --pose: every IK solution, side by side")
    parser.add_argument("--fps", type=float, default=None,
                        help="--trajectory: animation samples per second (default 30)")
    parser.add_argument("--rate", type=float, default=None,
                        help="--traj: playback speed, 1 = real time (default 1)")
    add_scene_argument(parser, help="obstacles (YAML/JSON scene file, base frame) to draw; the "
                                    "arm's IK solution is the nearest collision-free one, and with "
                                    "--all every solution is shown, the colliding ones in red")
    parser.add_argument("--skeleton", action="store_true",
                        help="also draw the kinematic skeleton (always drawn when meshes are missing)")
    srv = parser.add_argument_group("server")
    srv.add_argument("--zmq-url", default=None,
                     help="use the meshcat server at this ZMQ URL instead of starting one")
    srv.add_argument("--port", type=int, default=None,
                     help="web port of the server started here (default: first free from 7000)")
    srv.add_argument("--host", default="127.0.0.1",
                     help="address the page is served on (default 127.0.0.1: this machine only; "
                          "0.0.0.0 exposes it to the network, with a warning)")
    srv.add_argument("--open", action="store_true", help="open the page in the web browser")
    srv.add_argument("--once", action="store_true",
                     help=f"draw and exit instead of serving until Ctrl-C (also: {ONCE_ENV}=1)")


def pose_from_xyzrpy(values, degrees: bool = False) -> np.ndarray:
    """4x4 pose from ``x y z roll pitch yaw`` (metres, radians): ``Rz(yaw)·Ry(pitch)·Rx(roll)``."""
    from .solve import rpy_matrix  # the convention of `offsetik solve --rpy`

    x, y, z, *rpy = (float(v) for v in values)
    T = np.eye(4)
    T[:3, :3] = rpy_matrix(*(np.radians(rpy) if degrees else rpy))
    T[:3, 3] = (x, y, z)
    return T


def _draw(viewer, arm, args, out) -> None:
    """Put the requested content into ``viewer``."""
    from ..viewer import load_trajectory

    scene = load_scene(args)
    if scene is not None:
        viewer.show_scene(scene)
    if args.trajectory is not None:
        q, poses, success = load_trajectory(args.trajectory)
        viewer.show_trajectory(q, poses, success, fps=args.fps)
        solved = f", {int(success.sum())} solved" if success is not None else ""
        print(f"trajectory: {len(q)} points{solved}", file=out)
        return
    if args.traj is not None:
        viewer.play(args.traj_loaded, rate=args.rate)
        t = args.traj_loaded
        print(f"timed trajectory: {len(t)} samples, {t.duration:.3f} s at dt {1e3 * t.dt:g} ms, "
              f"played at {args.rate:g}x", file=out)
        return
    if args.map is not None:
        from ..reach import load_map

        cmap = load_map(args.map)
        n = viewer.show_map(cmap)
        state = "" if cmap.complete else f" (incomplete: {int(cmap.done.sum())} of {cmap.done.size} chunks)"
        print(f"map: {n} reachable voxels of {cmap.grid.size}{state}; colour = reachability index, "
              "viridis from dark purple (0) to yellow (1)", file=out)
        return
    if args.q is not None:
        q = np.radians(args.q) if args.deg else np.array(args.q, dtype=float)
        viewer.show(arm.check_q(q, "--q"))
        viewer.show_target(arm.fk(q), name="tool")
        return
    T = _target(args)
    if T is None:
        if args.all:
            raise InvalidInputError("--all needs --pose X Y Z R P Y (or --xyz X Y Z --rpy R P Y)")
        return  # the arm at its default configuration, drawn by the Viewer
    viewer.show_target(T)
    if args.all:
        if not hasattr(arm, "ik_all"):
            print("this offsetik has no solver (arm.ik_all): showing the target only", file=out)
            return
        sols = arm.ik_all(T)
        print(f"{len(sols)} IK solution(s) within the joint limits", file=out)
        if scene is not None:
            free = arm.ik_all(T, scene=scene, margin=args.margin)
            print(f"{len(free)} of them collision-free; colliding ones are red", file=out)
        if sols:
            viewer.show_solutions([s.q for s in sols], T, scene=scene)
        return
    if not hasattr(arm, "ik"):
        print("this offsetik has no solver (arm.ik): showing the target only", file=out)
        return
    res = arm.ik(T) if scene is None else arm.ik(T, scene=scene, margin=args.margin)
    if res.success:
        viewer.show(res.q)
    else:
        print(f"pose not solved: {res.reason}; showing the target only", file=out)


@contextlib.contextmanager
def _sigterm_as_interrupt():
    """Treat SIGTERM like Ctrl-C while serving, so the server is stopped cleanly."""
    def interrupt(signum, frame):
        raise KeyboardInterrupt

    try:
        previous = signal.signal(signal.SIGTERM, interrupt)
    except ValueError:  # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _target(args):
    """The target pose of ``--pose`` or ``--xyz``/``--rpy``/``--quat``, or None."""
    if args.pose is not None:
        if not np.isfinite(args.pose).all():
            raise InvalidInputError(f"--pose values must be finite numbers, got {args.pose}")
        return pose_from_xyzrpy(args.pose, degrees=args.deg)
    if args.xyz is not None:
        return pose_from_args(args, degrees=args.deg)
    return None


def _check_args(args, arm) -> None:
    """Everything the command can refuse before a server starts or a URL is printed."""
    given = [f for f in ("trajectory", "traj", "pose", "q") if getattr(args, f) is not None]
    if args.xyz is not None:
        given.append("xyz")
    elif args.rpy is not None or args.quat is not None:
        raise InvalidInputError("--rpy/--quat need --xyz X Y Z")
    if len(given) > 1:
        raise InvalidInputError(f"give one of --trajectory, --traj, --pose, --xyz and --q, not {', '.join('--' + g for g in given)}")
    if args.port is not None and not 1 <= args.port <= 65535:
        raise InvalidInputError(f"--port must be in [1, 65535], got {args.port}")
    if args.zmq_url is None:
        _check_host(args.host)
    refuse_unused(args, {"--fps": args.fps is not None and args.trajectory is None},
                  "with --trajectory (the animation of a solved trajectory)")
    refuse_unused(args, {"--rate": args.rate is not None and args.traj is None},
                  "with --traj (the playback of a timed trajectory)")
    refuse_unused(args, {"--deg": args.deg and args.pose is None and args.rpy is None and args.q is None},
                  "to the angles of --pose, --rpy and --q")
    args.fps = 30.0 if args.fps is None else args.fps
    args.rate = 1.0 if args.rate is None else args.rate
    if args.pose is not None:
        check_radians(args.pose[3:], "--pose's roll pitch yaw", args.deg)
    if args.q is not None and np.isfinite(args.q).all():
        check_radians(args.q, "--q", args.deg, arm)
    if not (math.isfinite(args.fps) and 0 < args.fps <= 1000):
        raise InvalidInputError(f"--fps must be a number in (0, 1000] (samples per second), got {args.fps}")
    if args.q is not None and not np.isfinite(args.q).all():
        raise InvalidInputError(f"--q values must be finite numbers, got {args.q}")
    if _target(args) is None and args.all:
        raise InvalidInputError("--all needs --pose X Y Z R P Y (or --xyz X Y Z --rpy R P Y)")
    if args.trajectory is not None:
        _check_trajectory(args.trajectory, arm)
    args.traj_loaded = None
    if args.traj is not None:
        from ..timing import TimedTrajectory

        if not (math.isfinite(args.rate) and args.rate > 0):
            raise InvalidInputError(f"--rate must be a positive number (1 = real time), got {args.rate}")
        args.traj_loaded = TimedTrajectory.load(args.traj)
        names = tuple(args.traj_loaded.joint_names)
        if names != tuple(arm.joint_names):
            raise InvalidInputError(f"{args.traj} holds joints {', '.join(names)}, not "
                                    f"{arm.name}'s: view it with its own robot")


def _check_host(host: str) -> None:
    """``--host`` names this machine (an address it can listen on), or every interface; else
    a one-line error now, instead of a server that tries port after port and fails."""
    import socket

    if host in ("0.0.0.0", "::", ""):
        return
    try:
        infos = socket.getaddrinfo(host, None, type=socket.SOCK_STREAM)
    except (socket.gaierror, UnicodeError) as exc:
        raise InvalidInputError(f"--host {host}: not an address or a name this machine resolves "
                                f"({getattr(exc, 'strerror', None) or exc}); use 127.0.0.1 (this "
                                "machine only) or 0.0.0.0 (every interface)") from None
    why = "no address"
    for family, kind, proto, _, addr in infos:
        try:
            with socket.socket(family, kind, proto) as s:
                s.bind((addr[0], 0))
            return
        except OSError as exc:
            why = exc.strerror or str(exc)
    raise InvalidInputError(f"--host {host}: not an address of this machine ({why}); the page can "
                            "only be served on one of its own addresses: 127.0.0.1 (this machine "
                            "only), 0.0.0.0 (every interface) or the address of one interface")


def _check_trajectory(path, arm) -> None:
    """A readable trajectory file of this arm, or a one-line error saying what it is."""
    import zipfile
    from pathlib import Path

    from ..errors import PoseFileError
    from ..viewer import load_trajectory

    p = Path(path)
    if not p.is_file():
        raise PoseFileError(f"trajectory file not found: {p}")
    if not zipfile.is_zipfile(p):
        what = "an array (of poses?)" if p.read_bytes()[:6] == b"\x93NUMPY" else "not an .npz archive"
        raise PoseFileError(f"{p}: {what}, not a solved trajectory: solve a pose file first with "
                            f"`offsetik track {arm.name} --poses FILE --out result.npz`")
    try:
        q, _, _ = load_trajectory(p)
        with np.load(p, allow_pickle=False) as data:
            robot = str(data["robot"]) if "robot" in data.files else ""
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
        raise PoseFileError(f"{p}: cannot read as a trajectory (truncated or damaged?): {exc}") from exc
    if q.ndim != 2 or q.shape[1] != 6 or not np.isfinite(q).all():
        raise PoseFileError(f"{p}: q must be finite (N, 6) joint angles, got shape {q.shape}")
    if robot and robot != arm.name:
        raise InvalidInputError(f"{p} was solved for robot {robot!r}, not {arm.name!r}: "
                                f"view it with `offsetik view {robot} --trajectory {p}`")


def run(args) -> int:
    """Serve the scene until Ctrl-C (or draw and exit with ``--once``)."""
    from ..viewer import Viewer, request_web_url, start_server

    once = args.once or os.environ.get(ONCE_ENV, "") not in ("", "0")
    if args.zmq_url is not None and args.port is not None:
        raise InvalidInputError("--port sets the server started here; it cannot be used with --zmq-url")
    arm = load_robot(args)
    _check_args(args, arm)
    out = sys.stderr
    server = None
    viewer = None
    try:
        if args.zmq_url is None:
            server = start_server(host=args.host, web_port=args.port)
            if not once:  # --once stops the server: its URL would be dead
                print(server.web_url, flush=True)
        else:
            print(request_web_url(args.zmq_url, timeout=10.0), flush=True)
        viewer = Viewer(arm, zmq_url=args.zmq_url, server=server,
                        skeleton=True if args.skeleton else None)
        _draw(viewer, arm, args, out)
        if args.open:
            viewer.open()
        if server is None:
            return 0
        if once:
            print("drawn; --once stops the server, so there is no page to open (leave out "
                  "--once to serve it)", file=out)
            return 0
        print("serving the scene; press Ctrl-C to stop", file=out, flush=True)
        with _sigterm_as_interrupt():
            viewer.serve_forever()
        if not server.running:
            print("the meshcat server stopped", file=out)
            return 1
        return 0
    finally:
        if viewer is not None:
            viewer.close()
        if server is not None:
            server.stop()
