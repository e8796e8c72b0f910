"""Scenes: obstacles around an arm, built in Python or read from a scene file.

A :class:`Scene` holds obstacles (boxes, spheres, cylinders, capsules, meshes) placed in the
arm's base frame; pass it as ``scene=`` to ``arm.ik``, ``arm.ik_all``, ``arm.track``,
``arm.collides`` and friends (the checks themselves are :mod:`offsetik.collision`'s).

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
"bomb" is refused at once, before anything is built: :mod:`offsetik.yamlfile`); positions
and sizes at most SCENE_MAX_LENGTH (1e4 m), rpy angles at most SCENE_MAX_ANGLE (1e3 rad).
A value quoted in an error message is abridged to MESSAGE_VALUE_CHARS characters.
"""

from __future__ import annotations

import hashlib
import json
import math
import reprlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .checks import RepairPolicy, check_poses, real_array
from .config import SCENE_ORTHO_TOL
from .errors import InvalidInputError, SceneError

__all__ = ["Obstacle", "POSE_ORTHO_TOL", "SCENE", "SHAPES", "Scene"]

#: Obstacle shapes and the sizes each one takes (metres).
SHAPES = {
    "box": ("x", "y", "z"),
    "sphere": ("radius",),
    "cylinder": ("radius", "length"),
    "capsule": ("radius", "length"),
    "mesh": (),
}

#: Max |RᵀR − I| of an obstacle's rotation (``offsetik.config.SCENE_ORTHO_TOL``).
POSE_ORTHO_TOL = SCENE_ORTHO_TOL
#: An obstacle's pose: its rotation used as given, up to POSE_ORTHO_TOL from orthonormal.
SCENE = RepairPolicy(exact=SCENE_ORTHO_TOL, repair=SCENE_ORTHO_TOL)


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
        from .yamlfile import gc_paused

        with gc_paused():  # tens of thousands of small objects, no cycle among them
            return cls._from_items(items, Path(base_dir) if base_dir is not None else Path.cwd())

    @classmethod
    def _from_items(cls, items: list, base: Path) -> "Scene":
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
#: How many sizes each primitive shape takes.
_PRIMITIVE_SIZES = {k: len(v) for k, v in SHAPES.items() if v}


def _fields(name, shape, size, mesh, where: str) -> tuple:
    """(name, shape, size as a tuple of floats, mesh path or None), checked."""
    SCENE_MAX_LENGTH = _limits()[0]
    n = _PRIMITIVE_SIZES.get(shape) if type(shape) is str else None
    if n is not None and type(name) is str and name:  # the common case, in a few comparisons
        t = type(size)
        if (t is list or t is tuple) and len(size) == n \
                and all(type(x) in _PLAIN and 0 < x <= SCENE_MAX_LENGTH for x in size):
            return name, shape, tuple(map(float, size)), None
        if n == 1 and t in _PLAIN and 0 < size <= SCENE_MAX_LENGTH:
            return name, shape, (float(size),), None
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
    more than SCENE_MAX_ALIAS_NODES nodes or refer to themselves (:mod:`offsetik.yamlfile`)."""
    from . import yamlfile
    from .config import SCENE_MAX_ALIAS_NODES

    return yamlfile.load(text, max_alias_nodes=SCENE_MAX_ALIAS_NODES,
                         error=lambda msg: SceneError(msg, key="path"))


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
    return check_poses(T[None], SCENE, f"{where}: pose",
                       error=lambda msg: SceneError(msg, key=key, value=T.tolist()))[0]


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
