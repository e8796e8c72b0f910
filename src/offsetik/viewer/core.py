"""The :class:`Viewer`: one arm's meshcat scene, the arm posed, targets, obstacles and
solutions drawn into it."""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from ..caller import keyword_options, warn
from ..errors import InvalidInputError
from . import maps, trajectories
from .meshes import MeshNotFoundWarning, _build_visuals, _reach, _visualizer_class, collada_for_meshcat
from .server import MeshcatServer, _make_window, request_web_url, _require_meshcat, _scene_commands, start_server
from .style import (FRAME_DISTANCE, FRAME_SAMPLES, _AXIS_RGB, _CAMERA_DIRECTION, _COLLIDING_RGBA,
                    _OBSTACLE_COLOR, ROOT, _hex, _translation)
from .trajectories import _as_poses, _as_q_array, load_trajectory

__all__ = ["Viewer", "view_trajectory"]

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
                web_url = request_web_url(zmq_url, self._timeout)
            self._window = _make_window(zmq_url, web_url, self._timeout)
            self.vis = meshcat.Visualizer(window=self._window)
            self._clear_server_scene()
            self._model, self._geom = _build_visuals(arm, skeleton)
            self._reach = _reach(self._model, self._model.getFrameId(arm.tip, pin.BODY))
            # scene coordinates are the URDF root's; poses are in the arm's base frame
            data = self._model.createData()
            pin.framesForwardKinematics(self._model, data, pin.neutral(self._model))
            self._T_world_base = data.oMf[self._model.getFrameId(arm.base, pin.BODY)].homogeneous.copy()
            self._centre, self._radius = self._workspace()
            self.set_camera()  # first, so that a page opened later applies it before the meshes
            self._robot_path = f"{ROOT}/robot"
            self.visualizer = self._new_instance(self._robot_path)
            self._instances: list = []  # visualisers of show_solutions' side-by-side arms
            self._animation = None  # (meshcat Animation, repetitions) of the last trajectory
            self._playing = False
            self._q_map = self._chain_map()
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
        geom = self._geom
        if rgba is not None:  # one colour for every body (a colliding solution)
            geom = geom.copy()
            for obj in geom.geometryObjects:
                obj.meshColor = np.array(rgba)
                obj.overrideMaterial = True
        viz = _visualizer_class()(self._model, None, geom)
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
    def _workspace(self) -> tuple[np.ndarray, float]:
        """Centre and radius (world frame, metres) of the ball the tool reaches: the box of the
        tool's positions over :data:`~offsetik.viewer.style.FRAME_SAMPLES` configurations drawn
        within the limits (a fixed seed) and of the base's origin."""
        q = self.arm.random_q(FRAME_SAMPLES, rng=np.random.default_rng(0))
        pts = np.einsum("ij,njk->nik", self._T_world_base, self.arm.fk_batch(q))[:, :3, 3]
        pts = np.vstack([pts, self._T_world_base[:3, 3]])
        centre = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
        return centre, max(float(np.linalg.norm(pts - centre, axis=1).max()), 0.1)

    @keyword_options
    def set_camera(self, position=None, *, target=None) -> None:
        """Put the camera at ``position``, looking at ``target`` (world frame: the URDF root's,
        metres).

        The default frames the arm: ``target`` is the centre of the ball its tool reaches
        (within the joint limits, with its base) and the camera looks at it in a
        three-quarter view from :data:`~offsetik.viewer.style.FRAME_DISTANCE` times that
        ball's radius away.  Dragging in the page orbits about ``target`` (the scene is moved
        so that ``target`` is at meshcat's origin, where its orbit controls centre).

        Parameters
        ----------
        position : array_like (3,), optional
            Where the camera is (metres).  Default: the three-quarter view of ``target``.
        target : array_like (3,), optional
            The point it looks at and orbits about (metres).  Default: the arm's workspace
            centre.

        Raises
        ------
        InvalidInputError
            A point is not 3 finite coordinates, or the two are the same point.
        """
        from ..checks import real_array

        def point(value, name):
            p = real_array(value, name, "3 coordinates (metres)")
            if p.shape != (3,) or not np.isfinite(p).all():
                raise InvalidInputError(f"{name} must be 3 finite coordinates (metres), got {value!r}")
            return p

        c = self._centre if target is None else point(target, "target")
        if position is None:
            d = _CAMERA_DIRECTION / np.linalg.norm(_CAMERA_DIRECTION)
            position = c + FRAME_DISTANCE * self._radius * d
        p = point(position, "position") - c
        if not np.linalg.norm(p) > 0:
            raise InvalidInputError("the camera's position and its target are the same point")
        shift = _translation(*(-c))
        self.vis.set_transform(shift)  # everything offsetik draws, under /meshcat
        for helper in ("/Grid", "/Axes"):  # meshcat's floor and axes stay under the arm
            self.vis[helper].set_transform(shift)
        # the camera lives in a Y-up frame: world (x, y, z) is (x, z, -y) there
        self.vis["/Cameras/default/rotated/<object>"].set_property(
            "position", [float(p[0]), float(p[2]), float(-p[1])])
        self._camera = (c + p, c)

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
                unit = 1.0
                if loader is mg.DaeMeshGeometry:  # as the arm's meshes: ROS's convention
                    text, unit = collada_for_meshcat(o.mesh)
                    node.set_object(mg.DaeMeshGeometry(text), mat)
                else:
                    node.set_object(loader.from_file(str(o.mesh)), mat)
                M = M @ np.diag([unit * o.size[0]] * 3 + [1.0])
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
        d = _CAMERA_DIRECTION / np.linalg.norm(_CAMERA_DIRECTION)
        self.set_camera(self._centre + (1.0 + 0.45 * (n - 1)) * FRAME_DISTANCE * self._radius * d)

    def _collision_marker(self, path: str, q, scene) -> None:
        """A red sphere where the deepest colliding pair of ``q`` touches."""
        import meshcat.geometry as mg

        p = self.arm.collision_model.contact_point(q, scene)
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
        trajectories.show_trajectory(self, q, poses, success, fps=fps, play=play,
                                     repetitions=repetitions)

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
        trajectories.play(self, timed, rate=rate, play=play, repetitions=repetitions, readout=readout)

    def _animate(self, times, frames, fps, play, repetitions, tool_path=None, extra=None) -> None:
        trajectories._animate(self, times, frames, fps, play, repetitions, tool_path, extra)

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
        return maps.show_map(self, cmap, column, legend=legend)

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
