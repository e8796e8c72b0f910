"""Collision checks of an arm's configurations: against itself and against a :class:`Scene`.

The arm's collision geometry is Pinocchio's ``GeometryModel`` built from the URDF's
``<collision>`` elements (meshes resolved the way the viewer resolves them), reduced like the
:class:`~offsetik.Arm` (locked joints folded in).  Its self-collision pairs are every pair of
links except those on the same or adjacent joints and those an SRDF disables
(``Arm.from_urdf(..., srdf=PATH)``).  A :class:`Scene` adds obstacles (boxes, spheres,
cylinders, capsules, meshes) placed in the arm's base frame; every link is checked against
every obstacle.  The narrow phase is coal's (exact on primitives and on the meshes' triangles).
The broad phase is two dynamic AABB trees (coal's ``DynamicAABBTreeCollisionManager``): the
arm's few bodies (Pinocchio's broad-phase manager, refitted at each configuration) and the
scene's obstacles (built once per scene, at its first query, in about n log n); a query
collides one tree with the other, so its cost depends on the obstacles near the arm, not on
how many there are.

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

Limits of a scene file (``offsetik.config``): at most SCENE_MAX_BYTES (64 MiB); YAML aliases
may repeat at most SCENE_MAX_ALIAS_NODES (100,000) nodes beyond the document's own (an alias
"bomb" is refused at once, before anything is built); positions and sizes at most
SCENE_MAX_LENGTH (1e4 m), rpy angles at most SCENE_MAX_ANGLE (1e3 rad).  A value quoted in
an error message is abridged to MESSAGE_VALUE_CHARS characters.
"""

from __future__ import annotations

import hashlib
import json
import math
import reprlib
import threading
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .checks import real_array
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
        self._names: set = set()
        self.revision = 0
        for o in obstacles:
            self._append(o)

    # ---------------------------------------------------------------- building
    def _append(self, obstacle: Obstacle) -> "Scene":
        if not isinstance(obstacle, Obstacle):
            raise InvalidInputError(f"a scene holds Obstacle objects, got {type(obstacle).__name__}")
        if obstacle.name in self._names:
            raise SceneError(f"two obstacles are named {_brief(obstacle.name)}: names must be "
                             "unique", key="name", value=obstacle.name)
        self._names.add(obstacle.name)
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
            The file is missing, malformed or beyond the limits (its size, YAML alias
            expansion, out-of-range values: see :mod:`offsetik.collision`); the message names
            the file, the obstacle and the key at fault (also as the error's ``key`` and
            ``value``).
        """
        from .config import SCENE_MAX_BYTES

        p = Path(path)
        if not p.is_file():
            raise SceneError(f"scene file not found: {p}", key="path", value=str(p), path=p)
        size = p.stat().st_size
        if size > SCENE_MAX_BYTES:
            raise SceneError(f"scene file {p} holds {size} bytes, more than the {SCENE_MAX_BYTES} "
                             "a scene may (offsetik.config.SCENE_MAX_BYTES)", key="path",
                             value=str(p), path=p)
        try:
            text = p.read_text()
            data = json.loads(text) if p.suffix.lower() == ".json" else _load_yaml(text)
        except SceneError as exc:
            raise SceneError(f"{p}: {exc}", key="path", value=str(p), path=p) from None
        except Exception as exc:
            raise SceneError(f"cannot parse scene file {p}: {_brief_text(str(exc))}", key="path",
                             value=str(p), path=p) from exc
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
            raise SceneError(f"unknown top-level key {_brief(unknown[0])} (known: obstacles, name)",
                             key=unknown[0], value=data[unknown[0]])
        items = data["obstacles"] or []
        if not isinstance(items, list):
            raise SceneError("'obstacles' must be a list", key="obstacles", value=items)
        base = Path(base_dir) if base_dir is not None else Path.cwd()
        fields, specs = [], []  # checked item by item; the poses made in one pass after
        for i, item in enumerate(items):
            where = f"obstacles[{i}]"
            if not isinstance(item, dict):
                raise SceneError(f"{where} must be a mapping, got {_brief(item)}", key=where,
                                 value=item)
            name = item.get("name", f"obstacle{i}")
            if not isinstance(name, str) or not name:
                raise SceneError(f"{where}: name must be a non-empty string, got {_brief(name)}",
                                 key="name", value=name)
            where = f"obstacle {name!r}" if len(name) <= 80 else f"obstacle {_brief(name)}"
            keys = item.keys()
            shapes = keys & _SHAPE_KEYS
            unknown = keys - _ITEM_KEYS
            if unknown:
                first = sorted(map(str, unknown))[0]
                raise SceneError(
                    f"{where}: unknown key {_brief(first)}; a shape is one of "
                    f"{', '.join(SHAPES)}, besides name, pose (and scale for a mesh)",
                    key=f"{name}.{first}", value=first)
            if len(shapes) != 1:
                shapes = [k for k in SHAPES if k in shapes]
                raise SceneError(f"{where}: needs exactly one shape key of {', '.join(SHAPES)}, "
                                 f"got {shapes or 'none'}", key=f"{name}.shape", value=shapes)
            (shape,) = shapes
            mesh = None
            if shape == "mesh":
                if not isinstance(item["mesh"], str):
                    raise SceneError(f"{where}: mesh must be a file name, got {_brief(item['mesh'])}",
                                     key=f"{name}.mesh", value=item["mesh"])
                mesh = Path(item["mesh"])
                mesh = mesh if mesh.is_absolute() else base / mesh
            size = item.get("scale", 1.0) if shape == "mesh" else item[shape]
            fields.append(_fields(name, shape, size, mesh, where))
            specs.append(_pose_spec(item.get("pose"), name, where))
        scene = cls()
        for (name, shape, size, mesh), T in zip(fields, _poses(specs)):
            scene._append(Obstacle(name=name, shape=shape, size=size, pose=T, mesh=mesh))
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


#: The keys of an obstacle in a scene file.
_SHAPE_KEYS = frozenset(SHAPES)
_ITEM_KEYS = _SHAPE_KEYS | {"name", "pose", "scale"}


def _obstacle(name, shape, size, pose, mesh, where: str) -> Obstacle:
    """Validate one obstacle's fields (SceneError naming ``where`` and the key)."""
    name, shape, size, mesh = _fields(name, shape, size, mesh, where)
    return Obstacle(name=name, shape=shape, size=size, pose=_pose(pose, name, where), mesh=mesh)


def _limits() -> tuple:
    """(SCENE_MAX_LENGTH, SCENE_MAX_ANGLE) of offsetik.config, read once."""
    global _LIMITS
    if _LIMITS is None:
        from .config import SCENE_MAX_ANGLE, SCENE_MAX_LENGTH

        _LIMITS = (SCENE_MAX_LENGTH, SCENE_MAX_ANGLE)
    return _LIMITS


_LIMITS = None
#: The Python number types a scene file's values come as (bool excluded: it is an int).
_PLAIN = (float, int)


def _fields(name, shape, size, mesh, where: str) -> tuple:
    """(name, shape, size as a tuple of floats, mesh path or None), checked."""
    SCENE_MAX_LENGTH = _limits()[0]

    if not isinstance(name, str) or not name:
        raise SceneError(f"{where}: name must be a non-empty string, got {_brief(name)}", key="name",
                         value=name)
    if not isinstance(shape, str) or shape not in SHAPES:
        raise SceneError(f"{where}: unknown shape {_brief(shape)}; known: {', '.join(SHAPES)}",
                         key=f"{name}.shape", value=shape)
    want = SHAPES[shape] or ("scale",)
    key = f"{name}.{'scale' if shape == 'mesh' else shape}"
    vals = _numbers(size, len(want))
    if vals is None or not all(0 < v <= SCENE_MAX_LENGTH for v in vals):
        raise SceneError(f"{where}: {shape} takes {len(want)} positive size(s) in metres "
                         f"({', '.join(want)}, at most {SCENE_MAX_LENGTH:g}), got {_brief(size)}",
                         key=key, value=size)
    path = None
    if shape == "mesh":
        path = Path(str(mesh)) if mesh is not None else None
        if path is None or not path.is_file():
            raise SceneError(f"{where}: mesh file not found: {path}", key=f"{name}.mesh",
                             value=None if path is None else str(path))
    return name, shape, tuple(vals), path


def _numbers(v, n: int):
    """``v`` (one number, or a sequence or array of them) as ``n`` finite floats, else None
    (booleans, strings, complex and other kinds included)."""
    if type(v) in (list, tuple) and len(v) == n and all(type(x) in (float, int) for x in v):
        out = [float(x) for x in v]  # the common case, as a scene file gives it
        return out if all(map(math.isfinite, out)) else None
    if type(v) in (float, int) and n == 1:
        return [float(v)] if math.isfinite(v) else None
    if isinstance(v, (list, tuple)) and any(isinstance(x, (bool, np.bool_)) for x in v):
        return None
    try:
        a = np.atleast_1d(real_array(v, "value", "numbers"))
    except InvalidInputError:
        return None
    if a.shape != (n,) or not np.isfinite(a).all():
        return None
    return [float(x) for x in a]


def _brief(value) -> str:
    """``repr(value)``, abridged (nested or long values; a YAML alias bomb stays short)."""
    r = reprlib.Repr()
    r.maxlevel, r.maxlist, r.maxtuple, r.maxdict, r.maxset = 3, 8, 8, 8, 8
    r.maxstring = r.maxother = r.maxlong = 80
    return _brief_text(r.repr(value))


def _brief_text(text: str) -> str:
    from .config import MESSAGE_VALUE_CHARS

    n = MESSAGE_VALUE_CHARS
    text = " ".join(text[: 4 * n].split())  # one line
    return text if len(text) <= n else text[: n - 3] + "..."


def _load_yaml(text: str):
    """The YAML document in ``text``, refused (SceneError) when its aliases would repeat
    more than SCENE_MAX_ALIAS_NODES nodes or refer to themselves.  The node graph is
    measured before anything is built (aliases share their node: the graph is small even
    when its expansion is not)."""
    import yaml

    from .config import SCENE_MAX_ALIAS_NODES

    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        expanded, distinct = _node_counts(node)
        if expanded - distinct > SCENE_MAX_ALIAS_NODES:
            raise SceneError(
                f"its YAML aliases repeat {expanded - distinct} nodes (the document has {distinct}), "
                f"more than the {SCENE_MAX_ALIAS_NODES} a scene may "
                "(offsetik.config.SCENE_MAX_ALIAS_NODES): write the values out", key="path")
        return loader.construct_document(node)
    finally:
        getattr(loader, "dispose", lambda: None)()


def _node_counts(root) -> tuple[int, int]:
    """(nodes once every alias is expanded, distinct nodes) of a YAML node graph; SceneError
    for an alias that contains itself.  Iterative, each node visited once."""
    import yaml

    def children(node):
        if isinstance(node, yaml.SequenceNode):
            return node.value
        if isinstance(node, yaml.MappingNode):
            return [x for pair in node.value for x in pair]
        return ()

    size: dict = {}
    open_: set = set()
    stack = [(root, False)]
    while stack:
        node, leaving = stack.pop()
        key = id(node)
        if leaving:
            open_.discard(key)
            size[key] = 1 + sum(size[id(c)] for c in children(node))
            continue
        if key in size:
            continue
        open_.add(key)
        stack.append((node, True))
        for c in children(node):
            if id(c) in open_:
                raise SceneError("a YAML alias refers to a node that contains it (a recursive "
                                 "structure): refused", key="path")
            if id(c) not in size:
                stack.append((c, False))
    return size[id(root)], len(size)


def _pose(pose, name: str, where: str) -> np.ndarray:
    """One pose (4, 4), read-only, made as :func:`_poses` makes those of a file."""
    return _poses([_pose_spec(pose, name, where)])[0]


def _poses(specs: list) -> np.ndarray:
    """The poses (n, 4, 4) of checked specs (None: identity; (xyz, rpy); a (4, 4) matrix),
    in one read-only array."""
    import pinocchio as pin

    T = np.zeros((len(specs), 4, 4))
    T[:, [0, 1, 2, 3], [0, 1, 2, 3]] = 1.0
    for j, spec in enumerate(specs):
        if spec is None:
            continue
        if isinstance(spec, np.ndarray):
            T[j] = spec
        else:
            T[j, :3, :3] = pin.rpy.rpyToMatrix(*spec[1])
            T[j, :3, 3] = spec[0]
    T.setflags(write=False)
    return T


def _pose_spec(pose, name: str, where: str):
    """``pose`` checked: None (identity), ``(xyz, rpy)`` lists, or a (4, 4) rigid transform."""
    SCENE_MAX_LENGTH, SCENE_MAX_ANGLE = _limits()
    if pose is None:
        return None
    if isinstance(pose, dict):
        if pose.keys() - {"xyz", "rpy"}:
            first = sorted(map(str, pose.keys() - {"xyz", "rpy"}))[0]
            raise SceneError(f"{where}: pose takes xyz (metres) and rpy (radians), not "
                             f"{_brief(first)}", key=f"{name}.pose.{first}", value=first)
        xyz = _vec3(pose.get("xyz", (0, 0, 0)), name, "xyz", where, SCENE_MAX_LENGTH, "m")
        rpy = _vec3(pose.get("rpy", (0, 0, 0)), name, "rpy", where, SCENE_MAX_ANGLE, "rad")
        return xyz, rpy
    key = f"{name}.pose"
    rows = _numbers(np.ravel(pose) if isinstance(pose, np.ndarray) else
                    [x for row in pose for x in row] if _is_rows(pose) else None, 16)
    if rows is None:
        raise SceneError(f"{where}: pose must be {{xyz: [...], rpy: [...]}} or a 4x4 "
                         f"matrix, got {_brief(pose)}", key=key, value=pose)
    T = np.array(rows).reshape(4, 4)
    if np.abs(T[:3, 3]).max() > SCENE_MAX_LENGTH:
        raise SceneError(f"{where}: pose translation {T[:3, 3].tolist()} is beyond "
                         f"{SCENE_MAX_LENGTH:g} m (offsetik.config.SCENE_MAX_LENGTH): the "
                         "scene is in metres", key=key, value=T.tolist())
    R = T[:3, :3]
    dev = float(np.abs(R.T @ R - np.eye(3)).max())
    if dev > POSE_ORTHO_TOL or np.linalg.det(R) < 0 or np.abs(T[3] - (0, 0, 0, 1)).max() > 1e-9:
        raise SceneError(f"{where}: pose is not a rigid transform (max |RᵀR − I| = {dev:.3g}, "
                         f"det R = {np.linalg.det(R):.6g}, last row {T[3].tolist()})",
                         key=key, value=T.tolist())
    return T


def _is_rows(pose) -> bool:
    """A list (or tuple) of 4 lists of numbers: a 4x4 matrix written out."""
    return isinstance(pose, (list, tuple)) and len(pose) == 4 and all(
        isinstance(r, (list, tuple)) and len(r) == 4 for r in pose)


def _vec3(v, name: str, what: str, where: str, bound: float, unit: str) -> list:
    """``v`` as 3 floats within ±``bound``; SceneError (key ``NAME.pose.WHAT``) otherwise."""
    if type(v) in (list, tuple) and len(v) == 3:  # the common case, fast
        a, b, c = v
        if type(a) in _PLAIN and type(b) in _PLAIN and type(c) in _PLAIN \
                and -bound <= a <= bound and -bound <= b <= bound and -bound <= c <= bound:
            return [float(a), float(b), float(c)]
    key = f"{name}.pose.{what}"
    a = _numbers(v, 3)
    if a is None:
        raise SceneError(f"{where}: {what} must be 3 numbers ({unit}), got {_brief(v)}",
                         key=key, value=v)
    if max(map(abs, a)) > bound:
        raise SceneError(f"{where}: {what} {a} is beyond {bound:g} {unit} (offsetik.config."
                         f"SCENE_MAX_{'LENGTH' if unit == 'm' else 'ANGLE'}): the scene is in "
                         "metres and radians", key=key, value=v)
    return a


# ============================================================================ the arm's side
class _Obstacles:
    """A scene's obstacles as coal collision objects, placed once in the URDF root's frame, in
    one dynamic AABB tree (coal's ``DynamicAABBTreeCollisionManager``), built once.

    The tree is built by inserting the obstacles in a fixed pseudo-random order (the insertion
    is then balanced in expectation, about n log n, even for obstacles laid out along a line;
    in file order such a row costs n²).  A query costs the depth of the tree plus the
    obstacles whose boxes overlap the arm's: distant obstacles cost nothing.

    Attributes
    ----------
    names : tuple of str
    objects : list of coal.CollisionObject
    lo, hi : ndarray (n, 3)
        The obstacles' axis-aligned boxes (for the reports, which list every pair; made on
        first use).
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
        self.manager = None
        # one callback, reused under the arm model's lock (its data are references into it)
        self.callback = coal.CollisionCallBackDefault()
        self._data = self.callback.data
        self._request, self._result = self._data.request, self._data.result
        self._margin = 0.0
        if not n:
            return
        W = np.einsum("ij,njk->nik", world_base, np.stack([o.pose for o in obstacles]))
        R = np.ascontiguousarray(W[:, :3, :3])
        p = np.ascontiguousarray(W[:, :3, 3])
        for j, o in enumerate(obstacles):
            obj = coal.CollisionObject(o.geometry())
            obj.setRotation(R[j])
            obj.setTranslation(p[j])
            obj.computeAABB()
            self.objects.append(obj)
        self.manager = coal.DynamicAABBTreeCollisionManager()
        for j in np.random.default_rng(0).permutation(n):
            self.manager.registerObject(self.objects[j])
        self.manager.setup()

    @property
    def lo(self) -> np.ndarray:
        return self._aabbs()[0]

    @property
    def hi(self) -> np.ndarray:
        return self._aabbs()[1]

    def _aabbs(self):
        if self._boxes is None:
            boxes = [o.getAABB() for o in self.objects]
            self._boxes = (np.array([b.min_ for b in boxes]).reshape(-1, 3),
                           np.array([b.max_ for b in boxes]).reshape(-1, 3))
        return self._boxes

    def near(self, box, margin: float) -> np.ndarray:
        """Indices of the obstacles whose boxes come within ``margin`` of ``box`` (a coal AABB)."""
        lo, hi = np.asarray(box.min_) - margin, np.asarray(box.max_) + margin
        return np.flatnonzero(((self.lo <= hi) & (self.hi >= lo)).all(axis=1))


class ArmCollisionModel:
    """An arm's collision geometry and its workspaces (built once per arm, see ``Arm.collisions``).

    The arm's own bodies are Pinocchio's geometry model with its self pairs and a broad phase of
    their own (a dynamic AABB tree of the arm's few bodies, refitted at each query); a scene's
    obstacles are a second, static tree (:class:`_Obstacles`), built once per scene (and
    rebuilt only when the scene changes).  A query places the arm (forward kinematics), checks
    the self pairs, then collides the arm's tree with the obstacles' tree in coal: the cost is
    that of the arm's bodies and of the obstacles near them, whatever the size of the scene.

    Parameters
    ----------
    arm : Arm
    srdf : str or Path, optional
        SRDF whose ``disable_collisions`` entries are removed from the self pairs.
    """

    def __init__(self, arm, srdf=None):
        import pinocchio as pin

        from .viewer import _package_roots, missing_mesh_hint

        self.arm = arm
        path = Path(arm.urdf_path)
        full = pin.buildModelFromUrdf(str(path))
        roots = [str(r) for r in _package_roots(path, arm.package_dirs)]
        try:
            geom = pin.buildGeomFromUrdf(full, str(path), pin.GeometryType.COLLISION,
                                         package_dirs=roots)
        except Exception as exc:
            raise URDFParseError(f"cannot load the collision geometry of {path}: {exc}"
                                 f"{missing_mesh_hint(str(exc), roots)}") from exc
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
        self.gdata = pin.GeometryData(geom)
        # the arm's bodies in a broad phase of their own; its collision objects follow the
        # placements (same order as the geometry objects) and are what the obstacles meet
        self.bp = None
        self.bodies = ()
        if self.has_geometry:
            self.bp = pin.BroadPhaseManager_DynamicAABBTreeCollisionManager(model, geom, self.gdata)
            self.bodies = self.bp.getCollisionObjects()
            self._tree = self.bp.getManager()
        self._world_base = np.asarray(arm._base_inv.inverse().homogeneous)
        self._margin = None
        self._lock = threading.Lock()
        self._cache: dict = {}

    def check_q(self, q) -> np.ndarray:
        """``q`` as a float (6,) array (the arm's ``check_q``, with a fast path for one)."""
        if type(q) is np.ndarray and q.dtype == np.float64 and q.shape == (6,) \
                and all(map(math.isfinite, q.tolist())):
            return q
        return self.arm.check_q(q)

    def _obstacles(self, scene):
        """The :class:`_Obstacles` of ``scene`` (None without one), built once per scene."""
        if scene is None:
            return None
        if not isinstance(scene, Scene):
            raise InvalidInputError(f"scene must be an offsetik.Scene, got {type(scene).__name__}")
        hit = self._cache.get(id(scene))
        if hit is not None and hit[0] is scene and hit[1] == scene.revision:
            return hit[2]
        built = _Obstacles(scene, self._world_base)
        if len(self._cache) > 8:
            self._cache.clear()
        self._cache[id(scene)] = (scene, scene.revision, built)
        return built

    def _set_margin(self, margin: float) -> None:
        if self._margin != margin:
            for req in self.gdata.collisionRequests:
                req.security_margin = margin
            self._margin = margin

    def _place(self, q) -> None:
        """Forward kinematics, the bodies' placements and their broad phase, for ``q``."""
        import pinocchio as pin

        pin.forwardKinematics(self.model, self.data, self.arm._to_pin(q))
        pin.updateGeometryPlacements(self.model, self.data, self.robot, self.gdata)
        self.bp.update(False)

    def _inflate(self, margin: float) -> None:
        """Every body's box grown by ``margin`` (the obstacles' boxes are not), tree refitted."""
        grow = np.full(3, margin)
        for body in self.bodies:
            body.computeAABB()
            body.getAABB().expand(grow)
        self._tree.update()

    def _hits_obstacle(self, obst, margin: float) -> bool:
        """Whether a placed body comes within ``margin`` of an obstacle (the two trees)."""
        if margin > 0.0:
            self._inflate(margin)
        obst._data.clear()
        if obst._margin != margin:
            obst._request.security_margin = margin
            obst._margin = margin
        obst.manager.collide(self._tree, obst.callback)
        return obst._result.isCollision()

    def collides(self, q, scene=None, margin: float = 0.0) -> bool:
        """Whether ``q`` (checked (6,) radians) collides (or comes within ``margin`` m)."""
        import pinocchio as pin

        with self._lock:
            obst = None if scene is None else self._obstacles(scene)
            if not self.has_geometry:
                return False
            if self._margin != margin:
                self._set_margin(margin)
            if margin == 0.0 and self.self_pairs:  # FK, placements, tree and self pairs: one call
                if pin.computeCollisions(self.model, self.data, self.bp, self.arm._to_pin(q), True):
                    return True
            else:
                self._place(q)
                if self.self_pairs and pin.computeCollisions(self.robot, self.gdata, True):
                    return True  # every self pair, the margin inflating each
            return obst is not None and obst.manager is not None and self._hits_obstacle(obst, margin)

    def _obstacle_pairs(self, obst, margin: float):
        """(body index, obstacle index, signed distance) of every body-obstacle pair in
        collision or within ``margin``, the arm placed."""
        import coal

        out = []
        if obst is None or obst.manager is None:
            return out
        req = coal.CollisionRequest()
        req.security_margin = margin
        for k, body in enumerate(self.bodies):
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

        with self._lock:
            obst = self._obstacles(scene)
            if not self.has_geometry:
                return ()
            self._set_margin(margin)
            self._place(q)
            deepest: dict = {}  # a link may have several geometries: its deepest one

            def keep(key, d):
                if key not in deepest or d < deepest[key]:
                    deepest[key] = d

            if self.self_pairs:
                pin.computeCollisions(self.robot, self.gdata, False)
                for k, cp in enumerate(self.robot.collisionPairs):
                    if self.gdata.collisionResults[k].isCollision():
                        d = float(pin.computeDistance(self.robot, self.gdata, k).min_distance)
                        keep((self.links[cp.first], self.links[cp.second]), d)
            for k, j, d in self._obstacle_pairs(obst, margin):
                keep((self.links[k], obst.names[j]), d)
        return tuple(sorted((Collision(a, b, d) for (a, b), d in deepest.items()),
                            key=lambda c: c.distance))

    def clearance(self, q, scene=None) -> tuple[float, Collision | None]:
        """The smallest signed distance over all pairs and that pair (inf, None when none)."""
        import coal
        import pinocchio as pin

        with self._lock:
            obst = self._obstacles(scene)
            if not self.has_geometry:
                return math.inf, None
            self._set_margin(0.0)
            self._place(q)
            best = (math.inf, None)
            if self.self_pairs:
                k = int(pin.computeDistances(self.robot, self.gdata))
                cp = self.robot.collisionPairs[k]
                d = float(self.gdata.distanceResults[k].min_distance)
                best = (d, (self.links[cp.first], self.links[cp.second]))
            if obst is not None and obst.manager is not None:
                for k, body in enumerate(self.bodies):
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

        with self._lock:
            obst = self._obstacles(scene)
            if not self.has_geometry:
                return None
            self._set_margin(0.0)
            self._place(q)
            best = None
            if self.self_pairs:
                pin.computeCollisions(self.robot, self.gdata, False)
                for k in range(len(self.robot.collisionPairs)):
                    if self.gdata.collisionResults[k].isCollision():
                        res = pin.computeDistance(self.robot, self.gdata, k)
                        if best is None or res.min_distance < best.min_distance:
                            best = res
            for k, j, d in self._obstacle_pairs(obst, 0.0):
                if best is None or d < best.min_distance:
                    res = coal.DistanceResult()
                    coal.distance(self.bodies[k], obst.objects[j], coal.DistanceRequest(), res)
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
