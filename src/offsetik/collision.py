"""Collision checks of an arm's configurations: against itself and against a :class:`Scene`.

The arm's collision geometry is Pinocchio's ``GeometryModel`` built from the URDF's
``<collision>`` elements (meshes resolved the way the viewer resolves them), reduced like the
:class:`~offsetik.Arm` (locked joints folded in).  Its self-collision pairs are every pair of
links except those on the same or adjacent joints and those an SRDF disables
(``Arm.from_urdf(..., srdf=PATH)``).  A :class:`Scene` adds obstacles (boxes, spheres,
cylinders, capsules, meshes) placed in the arm's base frame; every link is checked against
every obstacle.  The narrow phase is coal's (exact on primitives and on the meshes' triangles);
Pinocchio's AABB-tree broad phase skips the pairs that are far apart.

The IK solvers use this as a filter on the solutions the kernel returns
(``arm.ik(T, q_ref, scene=...)``, ``arm.ik_all(T, scene=...)``): the kernel stays the only
IK numerics, and a solve without ``scene`` costs what it did.

The scene file format (YAML or JSON)::

    obstacles:
      - name: table
        box: [1.2, 0.8, 0.05]            # edge lengths x y z, metres
        pose: {xyz: [0.6, 0.0, -0.03], rpy: [0, 0, 0]}   # metres, radians, base frame
      - name: post
        cylinder: [0.05, 1.0]             # radius, length (along z)
        pose: {xyz: [0.5, 0.4, 0.5]}
      - {name: ball, sphere: 0.1, pose: {xyz: [0.3, 0, 0.8]}}
      - {name: bar, capsule: [0.03, 0.4]}  # radius, length of the segment (along z)
      - {name: part, mesh: part.stl, scale: 0.001}   # path relative to the scene file

``pose`` may also be a 4×4 matrix (a list of 4 rows); it defaults to the identity.
"""

from __future__ import annotations

import hashlib
import json
import math
import threading
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InvalidInputError, SceneError, URDFParseError

__all__ = ["Collision", "CollisionGeometryWarning", "Obstacle", "Scene", "SHAPES"]

#: Obstacle shapes and the sizes each one takes (metres).
SHAPES = {
    "box": ("x", "y", "z"),
    "sphere": ("radius",),
    "cylinder": ("radius", "length"),
    "capsule": ("radius", "length"),
    "mesh": (),
}

#: Max |RᵀR − I| of an obstacle's rotation.
POSE_ORTHO_TOL = 1e-6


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


@dataclass(frozen=True)
class Obstacle:
    """One obstacle of a :class:`Scene`.

    Attributes
    ----------
    name : str
    shape : {"box", "sphere", "cylinder", "capsule", "mesh"}
    size : tuple of float
        Box: edge lengths (x, y, z); sphere: (radius,); cylinder and capsule: (radius,
        length) with the axis along z; mesh: (scale,).  Metres.
    pose : ndarray, shape (4, 4)
        Placement in the arm's base frame.
    mesh : Path or None
        The mesh file (STL, DAE, OBJ: whatever coal's loader reads).
    """

    name: str
    shape: str
    size: tuple
    pose: np.ndarray
    mesh: Path | None = None

    def geometry(self):
        """The coal collision geometry."""
        import coal

        if self.shape == "box":
            return coal.Box(*self.size)
        if self.shape == "sphere":
            return coal.Sphere(self.size[0])
        if self.shape == "cylinder":
            return coal.Cylinder(*self.size)
        if self.shape == "capsule":
            return coal.Capsule(self.size[0], self.size[1])
        loader = coal.MeshLoader()
        try:
            return loader.load(str(self.mesh), np.full(3, self.size[0]))
        except Exception as exc:
            raise SceneError(f"obstacle {self.name!r}: cannot read mesh {self.mesh}: {exc}",
                             key=f"{self.name}.mesh", value=str(self.mesh)) from exc


class Scene:
    """Obstacles around the arm, placed in its base frame (metres, radians).

    Build one in Python (``Scene().add_box("table", [1.2, 0.8, 0.05], pose)``) or read a
    YAML or JSON file with :meth:`load` (format: :mod:`offsetik.collision`).  Pass it as
    ``scene=`` to ``arm.ik``, ``arm.ik_all``, ``arm.track``, ``arm.collides`` and friends.

    Parameters
    ----------
    obstacles : iterable of Obstacle, optional
    """

    def __init__(self, obstacles=()):
        self._obstacles: list[Obstacle] = []
        self.revision = 0
        for o in obstacles:
            self._append(o)

    # ---------------------------------------------------------------- building
    def _append(self, obstacle: Obstacle) -> "Scene":
        if not isinstance(obstacle, Obstacle):
            raise InvalidInputError(f"a scene holds Obstacle objects, got {type(obstacle).__name__}")
        if any(o.name == obstacle.name for o in self._obstacles):
            raise SceneError(f"two obstacles are named {obstacle.name!r}: names must be unique",
                             key="name", value=obstacle.name)
        self._obstacles.append(obstacle)
        self.revision += 1
        return self

    def add(self, name: str, shape: str, size, pose=None, *, mesh=None) -> "Scene":
        """Add an obstacle; returns the scene (calls chain).

        Parameters
        ----------
        name : str
            Unique name, used in collision reports.
        shape : {"box", "sphere", "cylinder", "capsule", "mesh"}
        size : float or sequence of float
            See :class:`Obstacle` (metres; for a mesh, its scale factor).
        pose : array_like (4, 4) or dict, optional
            Placement in the base frame: a rigid transform, or ``{"xyz": [...], "rpy": [...]}``.
        mesh : str or Path, optional
            The mesh file, for ``shape="mesh"``.

        Raises
        ------
        SceneError
            Unknown shape, a size that is not positive, a pose that is not a rigid transform, a
            missing mesh file; the error carries the offending ``key`` and ``value``.
        """
        return self._append(_obstacle(name, shape, size, pose, mesh, where=str(name)))

    def add_box(self, name: str, size, pose=None) -> "Scene":
        """Add a box of edge lengths ``size`` = (x, y, z) metres, centred at ``pose``."""
        return self.add(name, "box", size, pose)

    def add_sphere(self, name: str, radius: float, pose=None) -> "Scene":
        """Add a sphere of ``radius`` metres centred at ``pose``."""
        return self.add(name, "sphere", radius, pose)

    def add_cylinder(self, name: str, radius: float, length: float, pose=None) -> "Scene":
        """Add a cylinder (axis along the pose's z, centred at its origin), metres."""
        return self.add(name, "cylinder", (radius, length), pose)

    def add_capsule(self, name: str, radius: float, length: float, pose=None) -> "Scene":
        """Add a capsule: the points within ``radius`` of a z segment of ``length``, metres."""
        return self.add(name, "capsule", (radius, length), pose)

    def add_mesh(self, name: str, path, pose=None, scale: float = 1.0) -> "Scene":
        """Add a mesh obstacle read from ``path`` (scaled by ``scale``)."""
        return self.add(name, "mesh", scale, pose, mesh=path)

    @classmethod
    def load(cls, path) -> "Scene":
        """Read a scene file (YAML, or JSON by its ``.json`` suffix).

        Parameters
        ----------
        path : str or Path

        Returns
        -------
        Scene

        Raises
        ------
        SceneError
            The file is missing or malformed; the message names the file, the obstacle and the
            key at fault (also as the error's ``key`` and ``value``).
        """
        p = Path(path)
        if not p.is_file():
            raise SceneError(f"scene file not found: {p}", key="path", value=str(p), path=p)
        try:
            text = p.read_text()
            if p.suffix.lower() == ".json":
                data = json.loads(text)
            else:
                import yaml

                data = yaml.safe_load(text)
        except Exception as exc:
            raise SceneError(f"cannot parse scene file {p}: {exc}", key="path", value=str(p),
                             path=p) from exc
        try:
            return cls.from_dict(data, base_dir=p.parent)
        except SceneError as exc:
            raise SceneError(f"{p}: {exc}", key=exc.key, value=exc.value, path=p) from None

    @classmethod
    def from_dict(cls, data, base_dir=None) -> "Scene":
        """A scene from the parsed contents of a scene file (see :meth:`load`).

        Parameters
        ----------
        data : dict
            ``{"obstacles": [...]}``.
        base_dir : str or Path, optional
            Folder that relative mesh paths are read from (default: the working directory).
        """
        if not isinstance(data, dict) or "obstacles" not in data:
            raise SceneError("a scene needs a top-level 'obstacles' list", key="obstacles",
                             value=None if not isinstance(data, dict) else sorted(data))
        unknown = sorted(set(data) - {"obstacles", "name", "units"})
        if unknown:
            raise SceneError(f"unknown top-level key {unknown[0]!r} (known: obstacles, name)",
                             key=unknown[0], value=data[unknown[0]])
        items = data["obstacles"] or []
        if not isinstance(items, list):
            raise SceneError("'obstacles' must be a list", key="obstacles", value=items)
        base = Path(base_dir) if base_dir is not None else Path.cwd()
        scene = cls()
        for i, item in enumerate(items):
            where = f"obstacles[{i}]"
            if not isinstance(item, dict):
                raise SceneError(f"{where} must be a mapping, got {item!r}", key=where, value=item)
            name = item.get("name", f"obstacle{i}")
            where = f"obstacle {name!r}"
            shapes = [k for k in SHAPES if k in item]
            unknown = sorted(set(item) - set(SHAPES) - {"name", "pose", "scale"})
            if unknown:
                raise SceneError(
                    f"{where}: unknown key {unknown[0]!r}; a shape is one of "
                    f"{', '.join(SHAPES)}, besides name, pose (and scale for a mesh)",
                    key=f"{name}.{unknown[0]}", value=item[unknown[0]])
            if len(shapes) != 1:
                raise SceneError(f"{where}: needs exactly one shape key of {', '.join(SHAPES)}, "
                                 f"got {shapes or 'none'}", key=f"{name}.shape", value=shapes)
            shape = shapes[0]
            if shape == "mesh":
                mesh = Path(str(item["mesh"]))
                mesh = mesh if mesh.is_absolute() else base / mesh
                scene._append(_obstacle(name, "mesh", item.get("scale", 1.0), item.get("pose"),
                                        mesh, where))
            else:
                scene._append(_obstacle(name, shape, item[shape], item.get("pose"), None, where))
        return scene

    # ---------------------------------------------------------------- reading
    @property
    def obstacles(self) -> tuple[Obstacle, ...]:
        """The obstacles, in the order they were added."""
        return tuple(self._obstacles)

    def __len__(self) -> int:
        return len(self._obstacles)

    def __iter__(self):
        return iter(self._obstacles)

    def __repr__(self) -> str:
        return f"Scene({', '.join(f'{o.name}:{o.shape}' for o in self._obstacles)})"

    def sha256(self) -> str:
        """A content hash of the scene's geometry (hex SHA-256).

        Two scenes have the same hash when they hold the same obstacles: the same shapes,
        sizes and poses (bit for bit) and, for meshes, the same scale and file contents (not
        the same path).  Names and the order of the obstacles do not count, since they change
        no collision check.  Capability maps record it (``scene_sha256``) so that a map is
        only resumed with the scene it was started with.

        Returns
        -------
        str
            64 hex digits; an empty scene has the hash of no obstacles.

        Raises
        ------
        SceneError
            A mesh file can no longer be read.
        """
        parts = []
        for o in self._obstacles:
            h = hashlib.sha256(o.shape.encode())
            h.update(np.asarray(o.size, dtype="<f8").tobytes())
            h.update(np.ascontiguousarray(o.pose, dtype="<f8").tobytes())
            if o.mesh is not None:
                try:
                    h.update(Path(o.mesh).read_bytes())
                except OSError as exc:
                    raise SceneError(f"obstacle {o.name!r}: cannot read mesh {o.mesh}: {exc}",
                                     key=f"{o.name}.mesh", value=str(o.mesh)) from exc
            parts.append(h.digest())
        return hashlib.sha256(b"offsetik.scene/1" + b"".join(sorted(parts))).hexdigest()


def _obstacle(name, shape, size, pose, mesh, where: str) -> Obstacle:
    """Validate one obstacle's fields (SceneError naming ``where`` and the key)."""
    if not isinstance(name, str) or not name:
        raise SceneError(f"{where}: name must be a non-empty string, got {name!r}", key="name",
                         value=name)
    if shape not in SHAPES:
        raise SceneError(f"{where}: unknown shape {shape!r}; known: {', '.join(SHAPES)}",
                         key=f"{name}.shape", value=shape)
    want = SHAPES[shape] or ("scale",)
    key = f"{name}.{'scale' if shape == 'mesh' else shape}"
    vals = size if isinstance(size, (list, tuple, np.ndarray)) else [size]
    try:
        vals = [float(v) for v in vals if not isinstance(v, bool)]
    except (TypeError, ValueError):
        vals = []
    if len(vals) != len(want) or not all(math.isfinite(v) and v > 0 for v in vals):
        raise SceneError(f"{where}: {shape} takes {len(want)} positive size(s) in metres "
                         f"({', '.join(want)}), got {size!r}", key=key, value=size)
    path = None
    if shape == "mesh":
        path = Path(str(mesh)) if mesh is not None else None
        if path is None or not path.is_file():
            raise SceneError(f"{where}: mesh file not found: {path}", key=f"{name}.mesh",
                             value=None if path is None else str(path))
    T = _pose(pose, name, where)
    return Obstacle(name=name, shape=shape, size=tuple(vals), pose=T, mesh=path)


def _pose(pose, name: str, where: str) -> np.ndarray:
    key = f"{name}.pose"
    if pose is None:
        T = np.eye(4)
    elif isinstance(pose, dict):
        unknown = sorted(set(pose) - {"xyz", "rpy"})
        if unknown:
            raise SceneError(f"{where}: pose takes xyz (metres) and rpy (radians), not "
                             f"{unknown[0]!r}", key=f"{key}.{unknown[0]}", value=pose[unknown[0]])
        xyz = _vec3(pose.get("xyz", (0, 0, 0)), f"{key}.xyz", where)
        rpy = _vec3(pose.get("rpy", (0, 0, 0)), f"{key}.rpy", where)
        import pinocchio as pin

        T = np.eye(4)
        T[:3, :3] = pin.rpy.rpyToMatrix(*rpy)
        T[:3, 3] = xyz
    else:
        try:
            T = np.array(pose, dtype=float)
        except (TypeError, ValueError):
            T = np.zeros(0)
        if T.shape != (4, 4) or not np.isfinite(T).all():
            raise SceneError(f"{where}: pose must be {{xyz: [...], rpy: [...]}} or a 4x4 "
                             f"matrix, got {pose!r}", key=key, value=pose)
        R = T[:3, :3]
        dev = float(np.abs(R.T @ R - np.eye(3)).max())
        if dev > POSE_ORTHO_TOL or np.linalg.det(R) < 0 or np.abs(T[3] - (0, 0, 0, 1)).max() > 1e-9:
            raise SceneError(f"{where}: pose is not a rigid transform (max |RᵀR − I| = {dev:.3g}, "
                             f"det R = {np.linalg.det(R):.6g}, last row {T[3].tolist()})",
                             key=key, value=T.tolist())
    T.setflags(write=False)
    return T


def _vec3(v, key: str, where: str) -> np.ndarray:
    try:
        a = np.array(v, dtype=float)
    except (TypeError, ValueError):
        a = np.zeros(0)
    if a.shape != (3,) or not np.isfinite(a).all():
        raise SceneError(f"{where}: {key.rsplit('.', 1)[-1]} must be 3 numbers, got {v!r}",
                         key=key, value=v)
    return a


# ============================================================================ the arm's side
class ArmCollisionModel:
    """An arm's collision geometry and its workspaces (built once per arm, see ``Arm.collisions``).

    Parameters
    ----------
    arm : Arm
    srdf : str or Path, optional
        SRDF whose ``disable_collisions`` entries are removed from the self pairs.
    """

    def __init__(self, arm, srdf=None):
        import pinocchio as pin

        from .viewer import _package_roots

        self.arm = arm
        path = Path(arm.urdf_path)
        full = pin.buildModelFromUrdf(str(path))
        roots = [str(r) for r in _package_roots(path, arm.package_dirs)]
        try:
            geom = pin.buildGeomFromUrdf(full, str(path), pin.GeometryType.COLLISION,
                                         package_dirs=roots)
        except Exception as exc:
            raise URDFParseError(f"cannot load the collision geometry of {path}: {exc}") from exc
        lock = [full.getJointId(n) for n in arm.locked_joints]
        if lock:
            model, geom = pin.buildReducedModel(full, geom, lock, pin.neutral(full))
        else:
            model = full
        self.model = model
        self.data = model.createData()
        self.robot = geom
        self.links = tuple(model.frames[o.parentFrame].name for o in geom.geometryObjects)
        self.has_geometry = len(geom.geometryObjects) > 0
        if not self.has_geometry:
            warnings.warn(f"{path.name} has no <collision> geometry: self-collisions are not "
                          "checked, and a scene's obstacles have nothing to hit",
                          CollisionGeometryWarning, stacklevel=4)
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
        T = pin.SE3(arm._base_inv.inverse())
        self._world_base = T
        self._lock = threading.Lock()
        self._cache: dict = {}

    def check_q(self, q) -> np.ndarray:
        """``q`` as a float (6,) array (the arm's ``check_q``, with a fast path for one)."""
        if type(q) is np.ndarray and q.dtype == np.float64 and q.shape == (6,) \
                and all(map(math.isfinite, q.tolist())):
            return q
        return self.arm.check_q(q)

    def _workspace(self, scene):
        """(geometry model, geometry data, broad phase, names) for ``scene`` (None: self only)."""
        import pinocchio as pin

        key = None if scene is None else id(scene)
        rev = None if scene is None else scene.revision
        hit = self._cache.get(key)
        if hit is not None and hit[0] is (scene) and hit[1] == rev:
            return hit[2]
        geom = self.robot.copy()
        names = list(self.links)
        nrob = len(names)
        if scene is not None:
            if not isinstance(scene, Scene):
                raise InvalidInputError(f"scene must be an offsetik.Scene, got {type(scene).__name__}")
            for o in scene:
                obj = pin.GeometryObject(f"obstacle:{o.name}", 0, 0,
                                         self._world_base * pin.SE3(np.array(o.pose)), o.geometry())
                gid = geom.addGeometryObject(obj)
                names.append(o.name)
                for r in range(nrob):
                    geom.addCollisionPair(pin.CollisionPair(r, gid))
        gdata = pin.GeometryData(geom)
        bp = pin.BroadPhaseManager_DynamicAABBTreeCollisionManager(self.model, geom, gdata)
        ws = [geom, gdata, bp, tuple(names), 0.0, len(geom.collisionPairs)]
        if len(self._cache) > 8:
            self._cache.clear()
        self._cache[key] = (scene, rev, ws)
        return ws

    def _place(self, q, ws) -> None:
        import pinocchio as pin

        pin.forwardKinematics(self.model, self.data, self.arm._to_pin(q))
        pin.updateGeometryPlacements(self.model, self.data, ws[0], ws[1])

    def _set_margin(self, ws, margin: float) -> None:
        if ws[4] != margin:
            for req in ws[1].collisionRequests:
                req.security_margin = margin
            ws[4] = margin

    def collides(self, q, scene=None, margin: float = 0.0) -> bool:
        """Whether ``q`` (checked (6,) radians) collides (or comes within ``margin`` m)."""
        import pinocchio as pin

        with self._lock:
            ws = self._workspace(scene)
            if not ws[5]:  # nothing to check
                return False
            self._set_margin(ws, margin)
            if margin == 0.0:  # FK, placements, AABB tree and narrow phase in one call
                return bool(pin.computeCollisions(self.model, self.data, ws[2],
                                                  self.arm._to_pin(q), True))
            # the broad phase's boxes do not grow by the margin: every pair, margin inflated
            self._place(q, ws)
            return bool(pin.computeCollisions(ws[0], ws[1], True))

    def collisions(self, q, scene=None, margin: float = 0.0) -> tuple[Collision, ...]:
        """Every pair in collision or within ``margin`` m, with its signed distance, nearest first."""
        import pinocchio as pin

        with self._lock:
            ws = self._workspace(scene)
            geom, gdata, _, names = ws[:4]
            if not ws[5]:
                return ()
            self._set_margin(ws, margin)
            self._place(q, ws)
            pin.computeCollisions(geom, gdata, False)
            deepest: dict = {}  # a link may have several geometries: its deepest one
            for k, cp in enumerate(geom.collisionPairs):
                if gdata.collisionResults[k].isCollision():
                    d = float(pin.computeDistance(geom, gdata, k).min_distance)
                    key = (names[cp.first], names[cp.second])
                    if key not in deepest or d < deepest[key]:
                        deepest[key] = d
        return tuple(sorted((Collision(a, b, d) for (a, b), d in deepest.items()),
                            key=lambda c: c.distance))

    def clearance(self, q, scene=None) -> tuple[float, Collision | None]:
        """The smallest signed distance over all pairs and that pair (inf, None when none)."""
        import pinocchio as pin

        with self._lock:
            ws = self._workspace(scene)
            geom, gdata, _, names = ws[:4]
            if not ws[5]:
                return math.inf, None
            self._place(q, ws)
            k = int(pin.computeDistances(geom, gdata))
            cp = geom.collisionPairs[k]
            d = float(gdata.distanceResults[k].min_distance)
        return d, Collision(names[cp.first], names[cp.second], d)


def check_margin(margin) -> float:
    """Return ``margin`` as a float ≥ 0 (metres), or raise :class:`InvalidInputError`."""
    if type(margin) is float and 0.0 <= margin < math.inf:
        return margin
    if isinstance(margin, bool) or not isinstance(margin, (int, float, np.floating)) \
            or not math.isfinite(margin) or margin < 0:
        raise InvalidInputError(f"margin must be a distance >= 0 in metres, got {margin!r}")
    return float(margin)


# ============================================================================ IK filters
def _mark(r, pairs):
    """``r`` as a colliding solution: success False, reason COLLISION, the pairs named."""
    from dataclasses import replace

    from .results import Reason

    return replace(r, success=False, reason=Reason.COLLISION, collision=pairs,
                   detail=f"collides: {', '.join(str(c) for c in pairs[:3])}")


def filter_solutions(arm, results, scene, margin, colliding: bool = False) -> list:
    """The collision-free ones of ``results`` (every solution, colliding ones marked, with
    ``colliding``), order kept.  See :meth:`offsetik.Arm.ik_all`."""
    margin = check_margin(margin)
    if not isinstance(scene, Scene):
        raise InvalidInputError(f"scene must be an offsetik.Scene, got {type(scene).__name__}")
    cm = arm._collision_model()
    out = []
    for r in results:
        if not cm.collides(r.q, scene, margin):
            out.append(r)
        elif colliding:
            out.append(_mark(r, cm.collisions(r.q, scene, margin)))
    return out


def ik_free(arm, T, q_ref, scene, margin, **options):
    """The nearest (or first, without ``q_ref``) collision-free in-limit solution.

    The kernel's answer is kept when it is free; otherwise every solution of the pose (turns
    expanded, nearest ``q_ref`` first) is checked.  See :meth:`offsetik.Arm.ik`.
    """
    from dataclasses import replace

    from .results import Reason

    margin = check_margin(margin)
    if not isinstance(scene, Scene):
        raise InvalidInputError(f"scene must be an offsetik.Scene, got {type(scene).__name__}")
    solver = arm._solver()
    r = solver.ik(T, q_ref, **options)
    cm = arm._collision_model()
    if not r.success or not cm.collides(r.q, scene, margin):
        return r
    sols = solver.ik_all(T, q_ref, tol=options["tol"], max_iter=options["max_iter"],
                         seed=options["seed"], expand_turns=q_ref is not None)
    if q_ref is not None:
        qr = arm.check_q(q_ref, "q_ref")
        sols.sort(key=lambda s: float(np.linalg.norm(s.q - qr)))
    for s in sols:
        if not cm.collides(s.q, scene, margin):
            return s
    pairs = cm.collisions(r.q, scene, margin)
    n = len({tuple(np.round(s.q, 9)) for s in sols})
    return replace(r, success=False, reason=Reason.COLLISION, collision=pairs,
                   detail=f"all {n} in-limit solutions collide; the "
                          f"{'nearest' if q_ref is not None else 'first'} one: "
                          f"{', '.join(str(c) for c in pairs[:3])}")


def filter_batch_all(arm, result, scene, margin):
    """An :class:`~offsetik.batch.BatchAllResult` with only its collision-free solutions
    (pose by pose what ``arm.ik_all(T, scene=scene)`` keeps).  See ``Arm.ik_all_batch``."""
    from dataclasses import replace

    margin = check_margin(margin)
    if not isinstance(scene, Scene):
        raise InvalidInputError(f"scene must be an offsetik.Scene, got {type(scene).__name__}")
    cm = arm._collision_model()
    keep = np.array([not cm.collides(q, scene, margin) for q in result.solutions], dtype=bool)
    pose = np.repeat(np.arange(len(result.counts)), result.counts)
    counts = np.bincount(pose[keep], minlength=len(result.counts)).astype(result.counts.dtype)
    offsets = np.zeros_like(result.offsets)
    offsets[1:] = np.cumsum(counts)
    new_row = np.cumsum(keep) - 1
    others = {int(new_row[k]): v for k, v in result.other_branches.items() if keep[k]}
    return replace(result, solutions=result.solutions[keep], counts=counts, offsets=offsets,
                   iterations=result.iterations[keep], position_error=result.position_error[keep],
                   orientation_error=result.orientation_error[keep], branch=result.branch[keep],
                   reason=result.reason[keep], singular=result.singular[keep],
                   complete=result.complete[keep], other_branches=others)


def filter_batch_ik(arm, result, poses, q_ref, scene, margin, options):
    """A :class:`~offsetik.batch.BatchIKResult` whose colliding answers are replaced by what
    ``arm.ik(T, q_ref, scene=scene)`` returns for that pose.  See ``Arm.ik_batch``."""
    from dataclasses import replace

    from .batch import _store

    margin = check_margin(margin)
    if not isinstance(scene, Scene):
        raise InvalidInputError(f"scene must be an offsetik.Scene, got {type(scene).__name__}")
    cm = arm._collision_model()
    opts = {"tol": options.get("tol", 1e-10), "max_iter": options.get("max_iter", 30),
            "seed": options.get("seed", "exact"), "best_effort": options.get("best_effort", False),
            "nearest": options.get("nearest", True)}
    T_all = np.asarray(poses, dtype=float)
    Qr = None if q_ref is None else np.broadcast_to(np.asarray(q_ref, dtype=float), (len(T_all), 6))
    arrays = {k: getattr(result, k).copy() for k in ("q", "success", "iterations", "position_error",
                                                    "orientation_error", "reason", "branch",
                                                    "singular", "complete", "per_pose")}
    details, others = dict(result.details), dict(result.other_branches)
    for i in np.flatnonzero(result.success):
        if not cm.collides(result.q[i], scene, margin):
            continue
        r = ik_free(arm, T_all[i], None if Qr is None else Qr[i], scene, margin, **opts)
        details.pop(int(i), None)
        _store(arrays, details, others, int(i), r)
    return replace(result, details=details, other_branches=others, **arrays)
