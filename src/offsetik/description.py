"""Robot descriptions from Denavit–Hartenberg tables, written out as URDF.

A table file (YAML) states its convention (``modified`` as in Craig, or ``standard``) and
its units; this module converts it to metres and radians at the edge and builds a URDF
through yourdfpy's object model: one revolute joint per row, a ``tool0`` link at the last
frame, and simple visual geometry (a cylinder along every joint axis and rods between frame
origins) so that a viewer shows a recognisable arm.

The table file format::

    name: hsr_br606
    convention: modified          # or: standard
    dh_table:
      units: {length: mm, angle: rad}
      rows:                       # one row per joint, base to tip
        - {a: 0, alpha: 0, d: 0}  # MDH: a_{i-1}, alpha_{i-1}, d_i; optional theta_offset
    limits:
      units: deg
      lower: [-155, 2, ...]
      upper: [155, 178, ...]

Angles may be written as numbers or as simple expressions of ``pi`` (``pi/2``, ``-pi/2``).
"""

from __future__ import annotations

import ast
import math
import operator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import DescriptionError

__all__ = ["DHRow", "DHTable", "load_dh_table"]

_LENGTH = {"m": 1.0, "mm": 1e-3, "cm": 1e-2}
_ANGLE = {"rad": 1.0, "deg": math.pi / 180.0}

# Colours of the generated visuals (RGBA).  The arm colour is a saturated orange so a
# screenshot test can look for it.
ARM_RGBA = (1.0, 0.45, 0.0, 1.0)
JOINT_RGBA = (0.25, 0.25, 0.28, 1.0)
BASE_RGBA = (0.35, 0.35, 0.4, 1.0)

_OPS = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.USub: operator.neg,
    ast.UAdd: operator.pos,
}


def _number(value: object, what: str) -> float:
    """Read a number, or a simple arithmetic expression of ``pi``, from a table cell."""
    if isinstance(value, bool):
        raise DescriptionError(f"{what}: expected a number, got {value!r}")
    if isinstance(value, (int, float)):
        out = float(value)
    elif isinstance(value, str):
        try:
            out = float(_eval_expr(ast.parse(value.strip(), mode="eval").body))
        except (SyntaxError, ValueError, KeyError, ZeroDivisionError) as exc:
            raise DescriptionError(
                f"{what}: cannot read {value!r} as a number (write e.g. 96, -1.5 or pi/2)"
            ) from exc
    else:
        raise DescriptionError(f"{what}: expected a number, got {value!r}")
    if not math.isfinite(out):
        raise DescriptionError(f"{what}: value {value!r} is not finite")
    return out


def _eval_expr(node: ast.AST) -> float:
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
        return float(node.value)
    if isinstance(node, ast.Name) and node.id == "pi":
        return math.pi
    if isinstance(node, ast.BinOp) and type(node.op) in _OPS:
        return _OPS[type(node.op)](_eval_expr(node.left), _eval_expr(node.right))
    if isinstance(node, ast.UnaryOp) and type(node.op) in _OPS:
        return _OPS[type(node.op)](_eval_expr(node.operand))
    raise ValueError("unsupported expression")


def _unit(table: dict, key: str, known: dict, what: str) -> float:
    name = table.get(key)
    if name not in known:
        raise DescriptionError(
            f"{what}: unit {key!r} is {name!r}; declare one of {sorted(known)}"
        )
    return known[name]


@dataclass(frozen=True)
class DHRow:
    """One row of a DH table, in metres and radians.

    For the ``modified`` convention the row of joint *i* holds ``a`` = a_{i-1},
    ``alpha`` = α_{i-1} and ``d`` = d_i; for ``standard`` it holds a_i, α_i, d_i.
    ``theta_offset`` is added to the joint variable: θ_i = q_i + theta_offset.
    """

    a: float
    alpha: float
    d: float
    theta_offset: float = 0.0


@dataclass(frozen=True)
class DHTable:
    """A serial revolute arm described by a DH table (metres, radians).

    Attributes
    ----------
    name : str
        Robot name, used as the URDF robot name.
    convention : {"modified", "standard"}
        Craig's modified DH or the classic (standard) DH convention.
    rows : tuple of DHRow
        One row per joint, base to tip.
    lower, upper : tuple of float
        Joint limits in radians.
    effort, velocity : float
        Values written to the URDF ``<limit>`` tags (N·m and rad/s); the solver ignores them.
    """

    name: str
    convention: str
    rows: tuple[DHRow, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    effort: float = 100.0
    velocity: float = 3.14
    source: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        if self.convention not in ("modified", "standard"):
            raise DescriptionError(
                f"convention is {self.convention!r}; use 'modified' (Craig) or 'standard'"
            )
        n = len(self.rows)
        if n == 0:
            raise DescriptionError("the DH table has no rows")
        if len(self.lower) != n or len(self.upper) != n:
            raise DescriptionError(
                f"the table has {n} rows but {len(self.lower)} lower and "
                f"{len(self.upper)} upper limits; give one limit pair per joint"
            )
        for i, (lo, hi) in enumerate(zip(self.lower, self.upper), start=1):
            if not lo < hi:
                raise DescriptionError(f"joint {i}: lower limit {lo} is not below upper {hi}")

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the generated joints: ``joint1`` … ``jointN``."""
        return tuple(f"joint{i}" for i in range(1, len(self.rows) + 1))

    def link_transforms(self) -> list[np.ndarray]:
        """Constant parts of the chain, one 4×4 per URDF joint plus the tool.

        Returns
        -------
        list of ndarray
            ``len(rows) + 1`` transforms: element *i* is the origin of URDF joint *i+1*
            in its parent link's frame, and the last is ``tool0`` in the last link.
        """
        rows = self.rows
        out = []
        if self.convention == "modified":
            for r in rows:
                out.append(_rot_x(r.alpha) @ _trans(r.a, 0, 0) @ _trans(0, 0, r.d) @ _rot_z(r.theta_offset))
            out.append(np.eye(4))
        else:
            # T_i = RotZ(q_i + off_i) TransZ(d_i) TransX(a_i) RotX(alpha_i): joint i turns
            # about z of frame i-1 (its origin is the identity in link i-1), and the constant
            # rest of row i becomes the origin of joint i+1 (or of the tool).
            out.append(np.eye(4))
            for r in rows:
                out.append(_rot_z(r.theta_offset) @ _trans(0, 0, r.d) @ _trans(r.a, 0, 0) @ _rot_x(r.alpha))
        return out

    def to_urdf(self):
        """Build the robot as a :class:`yourdfpy.URDF` object.

        Returns
        -------
        yourdfpy.URDF
            Links ``base_link``, ``link1`` … ``linkN``, ``tool0``; joints ``joint1`` …
            ``jointN`` (revolute, about z, with the table's limits) and ``tool0_joint``
            (fixed).
        """
        import yourdfpy as yd

        arm = yd.Material(name="arm", color=yd.Color(rgba=np.array(ARM_RGBA)))
        joint_mat = yd.Material(name="joint", color=yd.Color(rgba=np.array(JOINT_RGBA)))
        base_mat = yd.Material(name="base", color=yd.Color(rgba=np.array(BASE_RGBA)))
        origins = self.link_transforms()
        n = len(self.rows)
        link_names = ["base_link"] + [f"link{i}" for i in range(1, n + 1)]
        links, joints = [], []
        scale = round(max(0.05, _reach(origins) / 10.0), 3)
        for k, lname in enumerate(link_names):
            visuals = []
            if k == 0:
                visuals.append(
                    yd.Visual(
                        name="base_plate",
                        origin=_trans(0, 0, -0.2 * scale),
                        geometry=yd.Geometry(box=yd.Box(size=np.round(np.array([2.4, 2.4, 0.4]) * scale, 6))),
                        material=base_mat,
                    )
                )
            else:
                visuals.append(
                    yd.Visual(
                        name=f"{lname}_axis",
                        origin=np.eye(4),
                        geometry=yd.Geometry(
                            cylinder=yd.Cylinder(radius=round(0.45 * scale, 6), length=round(1.3 * scale, 6))
                        ),
                        material=joint_mat,
                    )
                )
            # rods from this link's origin to the next joint origin (or the tool)
            for j, (p0, p1) in enumerate(_rod_path(origins[k], self.convention)):
                seg = _segment(p0, p1, round(0.22 * scale, 6))
                if seg is not None:
                    visuals.append(
                        yd.Visual(
                            name=f"{lname}_rod{j}",
                            origin=seg[0],
                            geometry=yd.Geometry(cylinder=yd.Cylinder(radius=seg[1], length=seg[2])),
                            material=arm,
                        )
                    )
            links.append(yd.Link(name=lname, visuals=visuals,
                                 collisions=[_collision(v, k == 0, scale) for v in visuals
                                             if not v.name.endswith("_axis")]))
        links.append(yd.Link(name="tool0"))
        for i in range(n):
            joints.append(
                yd.Joint(
                    name=f"joint{i + 1}",
                    type="revolute",
                    parent=link_names[i],
                    child=link_names[i + 1],
                    origin=_clean(origins[i]),
                    axis=np.array([0.0, 0.0, 1.0]),
                    limit=yd.Limit(
                        effort=self.effort,
                        velocity=self.velocity,
                        lower=float(self.lower[i]),
                        upper=float(self.upper[i]),
                    ),
                )
            )
        joints.append(
            yd.Joint(
                name="tool0_joint",
                type="fixed",
                parent=link_names[-1],
                child="tool0",
                origin=_clean(origins[n]),
            )
        )
        robot = yd.Robot(
            name=self.name, links=links, joints=joints, materials=[arm, joint_mat, base_mat]
        )
        return yd.URDF(robot=robot, build_scene_graph=False, load_meshes=False)

    def to_urdf_string(self) -> str:
        """The URDF as XML text (what :meth:`write_urdf` writes)."""
        from lxml import etree

        text = etree.tostring(
            self.to_urdf().write_xml(), pretty_print=True, xml_declaration=True, encoding="UTF-8"
        ).decode()
        header = (
            f"<!-- Generated by offsetik from the {self.convention} DH table "
            f"{self.source or self.name}. Do not edit: regenerate with "
            "scripts/generate_urdf.py -->\n"
        )
        if text.startswith("<?xml"):
            first, _, rest = text.partition("\n")
            return first + "\n" + header + rest.rstrip("\n") + "\n"
        return header + text.rstrip("\n") + "\n"

    def write_urdf(self, path: str | Path) -> Path:
        """Write the URDF to ``path`` and return the path."""
        path = Path(path)
        path.write_text(self.to_urdf_string())
        return path


def load_dh_table(path: str | Path) -> DHTable:
    """Read a DH/MDH table file (YAML) and convert it to metres and radians.

    Parameters
    ----------
    path : str or Path
        The YAML file (format in this module's docstring).

    Returns
    -------
    DHTable

    Raises
    ------
    DescriptionError
        When the file is missing, is not YAML, or a field is missing or malformed.
    """
    import yaml

    from . import yamlfile
    from .config import SCENE_MAX_ALIAS_NODES

    path = Path(path)
    try:  # aliases bounded as in a scene file (offsetik.yamlfile)
        doc = yamlfile.load(path.read_text(), max_alias_nodes=SCENE_MAX_ALIAS_NODES,
                            error=lambda msg: DescriptionError(f"{path}: {msg}"))
    except OSError as exc:
        raise DescriptionError(f"cannot read DH table file {path}: {exc}") from exc
    except yaml.YAMLError as exc:
        raise DescriptionError(f"{path} is not valid YAML: {exc}") from exc
    if not isinstance(doc, dict):
        raise DescriptionError(f"{path}: expected a mapping with dh_table and limits")
    where = str(path.name)
    try:
        table = _expect(doc["dh_table"], dict, f"{where}: dh_table")
        units = _expect(table["units"], dict, f"{where}: dh_table units")
        rows_in = _expect(table["rows"], list, f"{where}: dh_table rows")
        limits = _expect(doc["limits"], dict, f"{where}: limits")
    except KeyError as exc:
        raise DescriptionError(f"{where}: missing field {exc}; see offsetik.description") from exc
    length = _unit(units, "length", _LENGTH, f"{where} dh_table")
    angle = _unit(units, "angle", _ANGLE, f"{where} dh_table")
    lim_unit = limits.get("units")
    if lim_unit not in _ANGLE:
        raise DescriptionError(f"{where} limits: units is {lim_unit!r}; declare 'deg' or 'rad'")
    lim = _ANGLE[lim_unit]
    rows = []
    for i, r in enumerate(rows_in, start=1):
        if not isinstance(r, dict):
            raise DescriptionError(f"{where}: row {i} is not a mapping of a, alpha, d")
        unknown = set(r) - {"a", "alpha", "d", "theta_offset", "joint"}
        if unknown:
            raise DescriptionError(f"{where}: row {i} has unknown fields {sorted(unknown)}")
        try:
            rows.append(
                DHRow(
                    a=_length(_number(r["a"], f"{where} row {i} a") * length),
                    alpha=_number(r["alpha"], f"{where} row {i} alpha") * angle,
                    d=_length(_number(r["d"], f"{where} row {i} d") * length),
                    theta_offset=_number(r.get("theta_offset", 0), f"{where} row {i} theta_offset")
                    * angle,
                )
            )
        except KeyError as exc:
            raise DescriptionError(f"{where}: row {i} is missing {exc}") from exc
    lower_in = _expect(limits.get("lower", []), list, f"{where}: limits lower")
    upper_in = _expect(limits.get("upper", []), list, f"{where}: limits upper")
    lower = tuple(_number(v, f"{where} lower limit") * lim for v in lower_in)
    upper = tuple(_number(v, f"{where} upper limit") * lim for v in upper_in)
    return DHTable(
        name=str(doc.get("name", path.stem)),
        convention=str(doc.get("convention", "")),
        rows=tuple(rows),
        lower=lower,
        upper=upper,
        effort=_number(doc.get("effort", 100.0), f"{where} effort"),
        velocity=_number(doc.get("velocity", 3.14), f"{where} velocity"),
        source=path.name,
    )


def _expect(value, kind: type, what: str):
    """``value`` if it is a ``kind`` (dict or list), else a DescriptionError naming ``what``."""
    if not isinstance(value, kind):
        expected = "a mapping" if kind is dict else "a list"
        raise DescriptionError(f"{what} must be {expected}, got {value!r}")
    return value


# --- small geometry helpers ------------------------------------------------------------


def _round(x: float) -> float:
    """Round to 15 significant digits so generated files do not carry float noise."""
    return float(f"{x:.15g}") + 0.0


def _length(x: float) -> float:
    """Round a converted length to the picometre (0.6305 m, not 0.6305000000000001)."""
    return round(x, 12) + 0.0


def _clean(T: np.ndarray) -> np.ndarray:
    out = np.array(T, dtype=float)
    out[np.abs(out) < 1e-15] = 0.0
    return out


def _trans(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def _rot_x(a: float) -> np.ndarray:
    c, s = _cs(a)
    T = np.eye(4)
    T[1:3, 1:3] = [[c, -s], [s, c]]
    return T


def _rot_z(a: float) -> np.ndarray:
    c, s = _cs(a)
    T = np.eye(4)
    T[0:2, 0:2] = [[c, -s], [s, c]]
    return T


def _cs(a: float) -> tuple[float, float]:
    """cos and sin with exact values at multiples of pi/2 (keeps URDF origins clean)."""
    k = a / (math.pi / 2)
    if abs(k - round(k)) < 1e-12:
        return [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)][int(round(k)) % 4]
    return math.cos(a), math.sin(a)


def _reach(origins: list[np.ndarray]) -> float:
    return float(sum(np.linalg.norm(T[:3, 3]) for T in origins))


def _rod_path(T: np.ndarray, convention: str) -> list[tuple[np.ndarray, np.ndarray]]:
    """Points (in the parent link frame) of the L-shaped rod to the next joint origin."""
    p_end = T[:3, 3]
    if convention == "modified":
        # RotX(alpha) TransX(a) TransZ(d): first along x by a, then along the new z by d.
        corner = np.array([p_end @ np.array([1.0, 0, 0]), 0.0, 0.0])
    else:
        # TransZ(d) TransX(a): first along z by d, then along x.
        corner = np.array([0.0, 0.0, p_end[2]])
    return [(np.zeros(3), corner), (corner, p_end)]


def _collision(visual, base: bool, scale: float):
    """The collision element covering one generated visual: the same cylinder, and for the
    base plate the same box lowered below the shoulder's axis cylinder.

    The generated arms put joint 2's axis at the base plate's top face (d1 = 0 in the HSR's
    table), so the plate's visual box always touches the shoulder's; its collision box keeps
    the plate's footprint and thickness but sits just below the axis cylinder's radius, so that
    only an arm folded down onto its base collides with it.
    """
    import yourdfpy as yd

    origin = visual.origin
    if base:
        origin = _trans(0, 0, _round(-(0.45 + _BASE_GAP + 0.2) * scale))
    return yd.Collision(name=visual.name, origin=origin, geometry=visual.geometry)


#: Clearance (in units of the generated model's size scale) between the shoulder axis
#: cylinder and the top of the base plate's collision box.
_BASE_GAP = 0.02


def _segment(p0: np.ndarray, p1: np.ndarray, radius: float):
    """Visual origin, radius and length of a cylinder from p0 to p1 (None if too short)."""
    v = np.asarray(p1, float) - np.asarray(p0, float)
    length = float(np.linalg.norm(v))
    if length < 1e-6:
        return None
    z = v / length
    helper = np.array([1.0, 0, 0]) if abs(z[0]) < 0.9 else np.array([0, 1.0, 0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, y, z])
    T[:3, 3] = (np.asarray(p0) + np.asarray(p1)) / 2
    return _clean(T), _round(radius), _round(length)
