"""Collision checks of an arm's configurations: against itself and against a :class:`Scene`.

The arm's collision geometry is Pinocchio's ``GeometryModel`` built from the URDF's
``<collision>`` elements (meshes resolved the way the viewer resolves them), reduced like the
:class:`~offsetik.Arm` (locked joints folded in).  Pinocchio builds it from the part of the
tree that carries collision geometry (:func:`offsetik.urdf.geometry_xml`: the chain, every
link with a ``<collision>`` and the links that hold them up, the numbers as offsetik read
them), under the same tree limits as the chain.  Its self-collision pairs are every pair of
links except those on the same or adjacent joints and those an SRDF disables
(``Arm.from_urdf(..., srdf=PATH)``).  A :class:`~offsetik.scene.Scene` adds obstacles
(boxes, spheres, cylinders, capsules, meshes) placed in the arm's base frame; every link is
checked against every obstacle.  The narrow phase is coal's (exact on primitives and on the
meshes' triangles).  The broad phase is two dynamic AABB trees (coal's
``DynamicAABBTreeCollisionManager``): the arm's few bodies (Pinocchio's broad-phase manager,
refitted at each configuration) and the scene's obstacles (built once per scene, at its first
query, in about n log n); a query collides one tree with the other, so its cost depends on
the obstacles near the arm, not on how many there are.

The model is built once per arm and then only read: each thread that queries it gets its own
workspace (Pinocchio ``Data`` and ``GeometryData``, the arm's broad phase, coal's callback),
so one arm may be checked from several threads.

The IK solvers use this as a filter on the solutions the kernel returns
(:mod:`offsetik.collide_ik`: ``arm.ik(T, q_ref, scene=...)``, ``arm.ik_all(T, scene=...)``):
the kernel stays the only IK numerics, and a solve without ``scene`` costs what it did.

Scenes and their file format: :mod:`offsetik.scene` (``Scene``, ``Obstacle`` and ``SHAPES``
are importable from here too).
"""

from __future__ import annotations

import math
import threading
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InvalidInputError, URDFParseError
from .scene import POSE_ORTHO_TOL, SHAPES, Obstacle, Scene

__all__ = ["ArmCollisionModel", "Collision", "CollisionGeometryWarning", "Obstacle", "POSE_ORTHO_TOL",
           "SHAPES", "Scene", "check_margin"]


class CollisionGeometryWarning(UserWarning):
    """The URDF has no collision geometry: self-collisions are not checked."""


@dataclass(frozen=True)
class Collision:
    """Two bodies in collision (or nearer than the margin asked for).

    Attributes
    ----------
    first, second : str
        The link names (URDF), or an obstacle's name for a scene obstacle.
    distance : float
        Signed distance in metres: negative is the penetration depth, positive (below the
        margin) the gap; 0 for two overlapping meshes (coal computes no penetration depth
        between triangle meshes).
    """

    first: str
    second: str
    distance: float

    @property
    def pair(self) -> str:
        """``"first-second"``, as the messages write it."""
        return f"{self.first}-{self.second}"

    def __str__(self) -> str:
        if self.distance == 0.0:  # coal gives overlapping meshes no penetration depth
            return f"{self.pair} (in contact)"
        what = "penetration" if self.distance < 0 else "gap"
        return f"{self.pair} ({what} {abs(self.distance):.4g} m)"


# ============================================================================ the arm's side
class _Obstacles:
    """A scene's obstacles as coal collision objects, placed once in the URDF root's frame, in
    one dynamic AABB tree (coal's ``DynamicAABBTreeCollisionManager``), built once and then
    only read (the queries' callbacks are the threads' own: :class:`_Workspace`).

    The tree is built from all the obstacles at once, given in a fixed pseudo-random order
    (coal's bulk build; inserted one by one in file order, a row of obstacles along a line
    would cost n²).  A query costs the depth of the tree plus the
    obstacles whose boxes overlap the arm's: distant obstacles cost nothing.

    Attributes
    ----------
    names : tuple of str
    objects : list of coal.CollisionObject
    lo, hi : ndarray (n, 3)
        The obstacles' axis-aligned boxes (for the reports, which list every pair; made on
        first use, under a lock).
    manager : coal.DynamicAABBTreeCollisionManager or None
        None for a scene without obstacles.
    """

    def __init__(self, scene, world_base: np.ndarray):
        import coal

        obstacles = scene.obstacles
        n = len(obstacles)
        self.names = tuple(o.name for o in obstacles)
        self.objects = []
        self._boxes = None
        self._lock = threading.Lock()
        self.manager = None
        if not n:
            return
        W = np.einsum("ij,njk->nik", world_base, np.stack([o.pose for o in obstacles]))
        R = np.ascontiguousarray(W[:, :3, :3])
        p = np.ascontiguousarray(W[:, :3, 3])
        from .yamlfile import gc_paused

        with gc_paused():  # one collision object per obstacle, no cycle among them
            for j, o in enumerate(obstacles):
                obj = coal.CollisionObject(o.geometry())
                obj.setRotation(R[j])
                obj.setTranslation(p[j])
                obj.computeAABB()
                self.objects.append(obj)
            self.manager = coal.DynamicAABBTreeCollisionManager()
            self.manager.registerObjects([self.objects[j] for j in np.random.default_rng(0).permutation(n)])
            self.manager.setup()

    @property
    def lo(self) -> np.ndarray:
        return self._aabbs()[0]

    @property
    def hi(self) -> np.ndarray:
        return self._aabbs()[1]

    def _aabbs(self):
        with self._lock:
            if self._boxes is None:
                boxes = [o.getAABB() for o in self.objects]
                self._boxes = (np.array([b.min_ for b in boxes]).reshape(-1, 3),
                               np.array([b.max_ for b in boxes]).reshape(-1, 3))
            return self._boxes

    def near(self, box, margin: float) -> np.ndarray:
        """Indices of the obstacles whose boxes come within ``margin`` of ``box`` (a coal AABB)."""
        lo, hi = np.asarray(box.min_) - margin, np.asarray(box.max_) + margin
        return np.flatnonzero(((self.lo <= hi) & (self.hi >= lo)).all(axis=1))


class _Workspace(threading.local):
    """One thread's scratch space for an :class:`ArmCollisionModel`: Pinocchio ``Data`` and
    ``GeometryData``, the arm's broad phase (a dynamic AABB tree of its bodies, refitted at
    each query) and coal's callback for the obstacles (``threading.local`` runs
    ``__init__`` once in each thread that asks)."""

    def __init__(self, cm):
        import coal
        import pinocchio as pin

        with cm._build_lock:  # coal fills each shape's local box when an object is made
            self.data = cm.model.createData()
            self.gdata = pin.GeometryData(cm.robot)
            _no_warm_start(self.gdata)
            self.margin = 0.0  # the self pairs' security margin in gdata
            self.bp = None
            self.bodies = ()
            if cm.has_geometry:
                self.bp = pin.BroadPhaseManager_DynamicAABBTreeCollisionManager(cm.model, cm.robot,
                                                                                 self.gdata)
                # the arm's bodies follow the placements (same order as the geometry
                # objects); they are what the obstacles meet
                self.bodies = self.bp.getCollisionObjects()
                self.tree = self.bp.getManager()
            self.callback = coal.CollisionCallBackDefault()
            data = self.callback.data
            self.request, self.result = data.request, data.result
            self.callback_margin = 0.0


def _no_warm_start(gdata) -> None:
    """Every pair's GJK starts from coal's default guess, not from the previous query's answer
    (Pinocchio's default), so that an answer depends on its configuration alone: the same
    bits whatever was asked before, in this thread or another."""
    import coal

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # the flag coal is retiring
        for req in (*gdata.collisionRequests, *gdata.distanceRequests):
            if hasattr(req, "enable_cached_gjk_guess"):
                req.enable_cached_gjk_guess = False
            req.gjk_initial_guess = coal.GJKInitialGuess.DefaultGuess


class ArmCollisionModel:
    """An arm's collision geometry (built once per arm, see ``Arm.collision_model``).

    The arm's own bodies are Pinocchio's geometry model with its self pairs and a broad phase of
    their own (a dynamic AABB tree of the arm's few bodies, refitted at each query); a scene's
    obstacles are a second, static tree (:class:`_Obstacles`), built once per scene (and
    rebuilt only when the scene changes).  A query places the arm (forward kinematics), checks
    the self pairs, then collides the arm's tree with the obstacles' tree in coal: the cost is
    that of the arm's bodies and of the obstacles near them, whatever the size of the scene.
    The model is read-only after construction; each thread's queries use that thread's
    :class:`_Workspace`.

    Parameters
    ----------
    arm : Arm
    srdf : str or Path, optional
        SRDF whose ``disable_collisions`` entries are removed from the self pairs.

    Raises
    ------
    URDFParseError
        The collision geometry cannot be built: a mesh that cannot be read, a collision value
        out of range, or a link with collision geometry deeper than the tree limit
        (:func:`offsetik.urdf.geometry_xml`).
    """

    def __init__(self, arm, srdf=None):
        import pinocchio as pin

        from .urdf import geometry_xml, missing_mesh_hint, package_roots

        self.arm = arm
        path = Path(arm.urdf_path)
        roots = package_roots(path, arm.package_dirs)
        xml = geometry_xml(arm.urdf_tree, arm.tip, "collision", roots)
        try:
            full = pin.buildModelFromXML(xml)
            geom = pin.buildGeomFromUrdfString(full, xml, pin.GeometryType.COLLISION,
                                               package_dirs=[str(r) for r in roots])
        except Exception as exc:
            raise URDFParseError(f"cannot load the collision geometry of {path}: {exc}"
                                 f"{missing_mesh_hint(str(exc), roots)}") from exc
        lock = [full.getJointId(n) for n in arm.locked_joints if full.existJointName(n)]
        if lock:
            model, geom = pin.buildReducedModel(full, geom, lock, pin.neutral(full))
        else:
            model = full
        self.model = model
        self.robot = geom
        self.links = tuple(model.frames[o.parentFrame].name for o in geom.geometryObjects)
        self.has_geometry = len(geom.geometryObjects) > 0
        if not self.has_geometry:
            warnings.warn(f"{path.name} has no <collision> geometry: self-collisions are not "
                          "checked, and a scene's obstacles have nothing to hit",
                          CollisionGeometryWarning, stacklevel=5)
        # self pairs: all links but those on the same or adjacent joints, minus the SRDF's
        objs = geom.geometryObjects
        for i in range(len(objs)):
            for j in range(i + 1, len(objs)):
                a, b = objs[i].parentJoint, objs[j].parentJoint
                if a != b and model.parents[a] != b and model.parents[b] != a:
                    geom.addCollisionPair(pin.CollisionPair(i, j))
        if srdf is not None:
            if not Path(srdf).is_file():
                raise URDFParseError(f"SRDF file not found: {srdf}")
            pin.removeCollisionPairs(model, geom, str(srdf))
        self.self_pairs = tuple((self.links[c.first], self.links[c.second])
                                for c in geom.collisionPairs)
        self._world_base = np.asarray(arm.base_pose)
        self._build_lock = threading.Lock()
        self._local = _Workspace(self)
        self._scenes_lock = threading.Lock()
        self._scenes: dict = {}

    def check_q(self, q) -> np.ndarray:
        """``q`` as a float (6,) array (the arm's ``check_q``, with a fast path for one)."""
        if type(q) is np.ndarray and q.dtype == np.float64 and q.shape == (6,) \
                and all(map(math.isfinite, q.tolist())):
            return q
        return self.arm.check_q(q)

    def _obstacles(self, scene):
        """The :class:`_Obstacles` of ``scene`` (None without one), built once per scene
        revision (under a lock: threads asking together build it once)."""
        if scene is None:
            return None
        if not isinstance(scene, Scene):
            raise InvalidInputError(f"scene must be an offsetik.Scene, got {type(scene).__name__}")
        with self._scenes_lock:
            hit = self._scenes.get(id(scene))
            if hit is not None and hit[0] is scene and hit[1] == scene.revision:
                return hit[2]
            built = _Obstacles(scene, self._world_base)
            if len(self._scenes) > 8:
                self._scenes.clear()
            self._scenes[id(scene)] = (scene, scene.revision, built)
            return built

    @staticmethod
    def _set_margin(ws, margin: float) -> None:
        if ws.margin != margin:
            for req in ws.gdata.collisionRequests:
                req.security_margin = margin
            ws.margin = margin

    def place(self, q):
        """Forward kinematics, the bodies' placements and their broad phase for ``q`` (checked
        (6,) radians), in this thread's workspace; returns the workspace."""
        import pinocchio as pin

        ws = self._local
        pin.forwardKinematics(self.model, ws.data, self.arm.to_pinocchio(q))
        pin.updateGeometryPlacements(self.model, ws.data, self.robot, ws.gdata)
        if ws.bp is not None:
            ws.bp.update(False)
        return ws

    @staticmethod
    def _inflate(ws, margin: float) -> None:
        """Every body's box grown by ``margin`` (the obstacles' boxes are not), tree refitted."""
        grow = np.full(3, margin)
        for body in ws.bodies:
            body.computeAABB()
            body.getAABB().expand(grow)
        ws.tree.update()

    def _hits_obstacle(self, ws, obst, margin: float) -> bool:
        """Whether a placed body comes within ``margin`` of an obstacle (the two trees)."""
        if margin > 0.0:
            self._inflate(ws, margin)
        ws.callback.data.clear()
        if ws.callback_margin != margin:
            ws.request.security_margin = margin
            ws.callback_margin = margin
        obst.manager.collide(ws.tree, ws.callback)
        return ws.result.isCollision()

    def collides(self, q, scene=None, margin: float = 0.0) -> bool:
        """Whether ``q`` (checked (6,) radians) collides (or comes within ``margin`` m)."""
        import pinocchio as pin

        obst = None if scene is None else self._obstacles(scene)
        if not self.has_geometry:
            return False
        ws = self._local
        self._set_margin(ws, margin)
        if margin == 0.0 and self.self_pairs:  # FK, placements, tree and self pairs: one call
            if pin.computeCollisions(self.model, ws.data, ws.bp, self.arm.to_pinocchio(q), True):
                return True
        else:
            self.place(q)
            if self.self_pairs and pin.computeCollisions(self.robot, ws.gdata, True):
                return True  # every self pair, the margin inflating each
        return obst is not None and obst.manager is not None and self._hits_obstacle(ws, obst, margin)

    def _obstacle_pairs(self, ws, obst, margin: float):
        """(body index, obstacle index, signed distance) of every body-obstacle pair in
        collision or within ``margin``, the arm placed."""
        import coal

        out = []
        if obst is None or obst.manager is None:
            return out
        req = coal.CollisionRequest()
        req.security_margin = margin
        for k, body in enumerate(ws.bodies):
            body.computeAABB()
            for j in obst.near(body.getAABB(), margin):
                res = coal.CollisionResult()
                if coal.collide(body, obst.objects[j], req, res) and res.isCollision():
                    d = coal.distance(body, obst.objects[j], coal.DistanceRequest(),
                                      coal.DistanceResult())
                    out.append((k, int(j), float(d)))
        return out

    def collisions(self, q, scene=None, margin: float = 0.0) -> tuple[Collision, ...]:
        """Every pair in collision or within ``margin`` m, with its signed distance, nearest first."""
        import pinocchio as pin

        obst = self._obstacles(scene)
        if not self.has_geometry:
            return ()
        ws = self._local
        self._set_margin(ws, margin)
        self.place(q)
        deepest: dict = {}  # a link may have several geometries: its deepest one

        def keep(key, d):
            if key not in deepest or d < deepest[key]:
                deepest[key] = d

        if self.self_pairs:
            pin.computeCollisions(self.robot, ws.gdata, False)
            for k, cp in enumerate(self.robot.collisionPairs):
                if ws.gdata.collisionResults[k].isCollision():
                    d = float(pin.computeDistance(self.robot, ws.gdata, k).min_distance)
                    keep((self.links[cp.first], self.links[cp.second]), d)
        for k, j, d in self._obstacle_pairs(ws, obst, margin):
            keep((self.links[k], obst.names[j]), d)
        return tuple(sorted((Collision(a, b, d) for (a, b), d in deepest.items()),
                            key=lambda c: c.distance))

    def clearance(self, q, scene=None) -> tuple[float, Collision | None]:
        """The smallest signed distance over all pairs and that pair (inf, None when none)."""
        import coal
        import pinocchio as pin

        obst = self._obstacles(scene)
        if not self.has_geometry:
            return math.inf, None
        ws = self._local
        self._set_margin(ws, 0.0)
        self.place(q)
        best = (math.inf, None)
        if self.self_pairs:
            k = int(pin.computeDistances(self.robot, ws.gdata))
            cp = self.robot.collisionPairs[k]
            d = float(ws.gdata.distanceResults[k].min_distance)
            best = (d, (self.links[cp.first], self.links[cp.second]))
        if obst is not None and obst.manager is not None:
            for k, body in enumerate(ws.bodies):
                cb = coal.DistanceCallBackDefault()
                obst.manager.distance(body, cb)
                reach = max(float(cb.data.result.min_distance), 0.0)
                # the nearest obstacle (the tree stops at the first that touches: the
                # deepest of those is found among the boxes within reach)
                body.computeAABB()
                for j in obst.near(body.getAABB(), reach + 1e-9):
                    d = coal.distance(body, obst.objects[j], coal.DistanceRequest(),
                                      coal.DistanceResult())
                    if d < best[0]:
                        best = (float(d), (self.links[k], obst.names[int(j)]))
        if best[1] is None:
            return math.inf, None
        return best[0], Collision(best[1][0], best[1][1], best[0])

    def contact_point(self, q, scene=None):
        """Where the deepest colliding pair of ``q`` touches: the midpoint of its two nearest
        points, in the URDF root's frame (metres); None when nothing collides."""
        import coal
        import pinocchio as pin

        obst = self._obstacles(scene)
        if not self.has_geometry:
            return None
        ws = self._local
        self._set_margin(ws, 0.0)
        self.place(q)
        best = None
        if self.self_pairs:
            pin.computeCollisions(self.robot, ws.gdata, False)
            for k in range(len(self.robot.collisionPairs)):
                if ws.gdata.collisionResults[k].isCollision():
                    res = pin.computeDistance(self.robot, ws.gdata, k)
                    if best is None or res.min_distance < best.min_distance:
                        best = res
        for k, j, d in self._obstacle_pairs(ws, obst, 0.0):
            if best is None or d < best.min_distance:
                res = coal.DistanceResult()
                coal.distance(ws.bodies[k], obst.objects[j], coal.DistanceRequest(), res)
                best = res
        if best is None:
            return None
        return 0.5 * (np.asarray(best.getNearestPoint1()) + np.asarray(best.getNearestPoint2()))


def check_margin(margin) -> float:
    """Return ``margin`` as a float ≥ 0 (metres), or raise :class:`InvalidInputError`."""
    if type(margin) is float and 0.0 <= margin < math.inf:
        return margin
    if isinstance(margin, bool) or not isinstance(margin, (int, float, np.floating)) \
            or not math.isfinite(margin) or margin < 0:
        raise InvalidInputError(f"margin must be a distance >= 0 in metres, got {margin!r}")
    return float(margin)
