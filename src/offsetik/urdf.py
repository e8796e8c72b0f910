"""Our own strict read of a URDF's kinematic tree, before Pinocchio sees any of it.

:func:`parse_urdf` reads the links and joints with the standard library's XML parser and
checks what Pinocchio (urdfdom) would either reject with a bare "does not contain a valid
URDF model", crash on, or accept silently although it is wrong:

- the tree's shape: one root, no link with two parents, no self-loop, no joint cycle, at
  most :data:`MAX_LINKS` links and a chain at most :data:`MAX_DEPTH` links deep (Pinocchio's
  URDF reader segfaults on fixed chains about 4,000 links deep and its time grows
  quadratically with the link count);
- the numbers: every origin, axis and limit is finite, lengths are at most
  :data:`MAX_LENGTH` metres, an axis is not zero, ``lower <= upper``;
- the specification's rules: a revolute or prismatic joint has a ``<limit>`` with ``effort``
  and ``velocity``; a missing ``lower`` or ``upper`` is 0 (as the URDF specification and
  Pinocchio say); names are unique; the file is not an unexpanded xacro.

Every failure is a :class:`~offsetik.errors.URDFParseError` naming the file, the joint or
link, and the value.  Pinocchio never reads the file itself: :func:`chain_xml` writes the URDF
of the one chain that is used (what the arm's model is built from, so the rest of the tree
costs nothing) and :func:`geometry_xml` the part of the tree that carries collision (or
visual) geometry: the chain, every link with such geometry and the links that hold it up,
each of those within MAX_DEPTH of the root, the geometry's values checked as the joints' are.
Both write the numbers as offsetik read them (an attribute with extra spaces or tabs, such as
``length="0.2 "``, which urdfdom rejects or drops silently, is written ``length="0.2"``), so
the chain, the collision model and the viewer see one tree.

Limits (documented, checked before anything is built)
-----------------------------------------------------
MAX_LINKS = 10,000 links in the file; MAX_DEPTH = 1,000 links from the root to the tip (and
to any link whose geometry is built);
MAX_LENGTH = 1e4 m for any origin coordinate; MAX_ANGLE = 1e3 rad for any rpy angle, and for
the limits of the arm's own joints (checked when the arm is loaded: files such as Gazebo
models write ±1e16 for "unlimited" on joints that are not an arm's).
"""

from __future__ import annotations

import copy
import math
import os
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from .caller import did_you_mean
from .errors import ChainError, LinkNotFoundError, URDFParseError

__all__ = [
    "MAX_ANGLE",
    "MAX_DEPTH",
    "MAX_LENGTH",
    "MAX_LINKS",
    "TipChoice",
    "UrdfJoint",
    "UrdfTree",
    "chain_between",
    "chain_xml",
    "default_tip",
    "geometry_xml",
    "missing_mesh_hint",
    "package_roots",
    "parse_urdf",
    "path_to_root",
    "resolve_mesh",
]


#: Most links a URDF may hold (the tree is walked by our own code; Pinocchio sees one chain).
MAX_LINKS = 10_000
#: Most links on the chain from the root to the tip (Pinocchio crashes around 4,000).
MAX_DEPTH = 1_000
#: Largest origin coordinate accepted, metres (anything larger is a units or export bug).
MAX_LENGTH = 1e4
#: Largest rpy angle or joint limit accepted, radians.
MAX_ANGLE = 1e3

_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
_XACRO_NS = "{http://www.ros.org/wiki/xacro}"
_GRIPPER = re.compile(r"gripper|finger|claw|jaw|hand", re.IGNORECASE)


@dataclass(frozen=True)
class UrdfJoint:
    """One ``<joint>`` as read and checked (lengths in metres, angles in radians).

    Attributes
    ----------
    name, type, parent, child : str
        As in the file.
    lower, upper : float or None
        Limits of revolute/prismatic joints (a missing bound is 0, as the specification says);
        None for joint types without limits.
    has_limit : bool
        Whether the joint has a ``<limit>`` element.
    mimic : str or None
        The joint this one mimics.
    axis : tuple of float
        The axis as written (default ``(1, 0, 0)``).
    element : xml.etree.ElementTree.Element
        The joint's XML, copied as it is into the chain's URDF (:func:`chain_xml`).
    """

    name: str
    type: str
    parent: str
    child: str
    lower: float | None
    upper: float | None
    has_limit: bool
    mimic: str | None
    axis: tuple
    element: ET.Element

    @property
    def movable(self) -> bool:
        """True for every joint type but ``fixed``."""
        return self.type != "fixed"


@dataclass(frozen=True)
class UrdfTree:
    """The checked kinematic tree of a URDF file.

    Attributes
    ----------
    name : str
        Robot name.
    path : Path
        The file.
    links : tuple of str
        Link names in file order.
    joints : tuple of UrdfJoint
        Joints in file order.
    root : str
        The one link that is no joint's child.
    parent_joint : dict
        Link name -> the joint whose child it is (the root has none).
    children : dict
        Link name -> the joints whose parent it is.
    link_elements : dict
        Link name -> its XML element.
    """

    name: str
    path: Path
    links: tuple
    joints: tuple
    root: str
    parent_joint: dict
    children: dict
    link_elements: dict


def _fail(path: Path, msg: str) -> URDFParseError:
    return URDFParseError(f"URDF {path}: {msg}")


def _triple(el, key: str, default, where: str, path: Path, bound: float, unit: str) -> tuple:
    """Three finite numbers from an attribute such as ``xyz="0 0 1"`` (or ``default``)."""
    if el is None or el.get(key) is None:
        return default
    text = el.get(key)
    if "$" in text:
        raise _xacro(path, f"{where} has {key}={text!r}")
    parts = text.split()
    try:
        vals = tuple(float(x) for x in parts)
    except ValueError:
        raise _fail(path, f"{where}: {key}={text!r} is not three numbers") from None
    if len(vals) != 3:
        raise _fail(path, f"{where}: {key}={text!r} has {len(vals)} numbers, not 3")
    for v in vals:
        if not math.isfinite(v):
            raise _fail(path, f"{where}: {key}={text!r} is not finite")
        if abs(v) > bound:
            raise _fail(path, f"{where}: {key}={text!r} exceeds {bound:g} {unit} "
                              f"(offsetik.urdf's limit for a model value: a units or export error?)")
    return vals


def _number(el, key: str, where: str, path: Path):
    text = el.get(key)
    if text is None:
        return None
    if "$" in text:
        raise _xacro(path, f"{where} has {key}={text!r}")
    try:
        v = float(text)
    except ValueError:
        raise _fail(path, f"{where}: {key}={text!r} is not a number") from None
    if not math.isfinite(v):
        raise _fail(path, f"{where}: {key}={text!r} is not finite")
    return v


def _xacro(path: Path, what: str) -> URDFParseError:
    return _fail(path, f"is an unexpanded xacro file ({what}); expand it first: "
                       f"xacro {path.name} > robot.urdf")


def _read_root(path: Path):
    if not path.exists():
        raise URDFParseError(f"URDF file not found: {path}")
    try:
        root = ET.parse(str(path)).getroot()
    except ET.ParseError as exc:
        raise URDFParseError(f"cannot parse URDF {path}: malformed XML: {exc}") from exc
    except (OSError, UnicodeError) as exc:
        raise URDFParseError(f"cannot read URDF {path}: {exc}") from exc
    if root.tag != "robot":
        raise URDFParseError(f"{path} is not a URDF: its root element is <{root.tag}>, not <robot>")
    for el in root.iter():
        if isinstance(el.tag, str) and el.tag.startswith(_XACRO_NS):
            raise _xacro(path, f"it has <xacro:{el.tag[len(_XACRO_NS):]}>")
    return root


def _read_joint(el, path: Path) -> UrdfJoint:
    name = el.get("name")
    kind = el.get("type")
    parent = el.find("parent")
    child = el.find("child")
    where = f"joint {name!r}"
    if name is None or kind is None or parent is None or child is None \
            or parent.get("link") is None or child.get("link") is None:
        raise _fail(path, f"{where}: a joint needs a name, a type, <parent link=...> and <child link=...>")
    for text in (name, kind, parent.get("link"), child.get("link")):
        if "$" in text:
            raise _xacro(path, f"{where} refers to {text!r}")
    if kind not in _TYPES:
        raise _fail(path, f"{where}: type {kind!r} is not a URDF joint type ({', '.join(_TYPES)})")
    origin = el.find("origin")
    _triple(origin, "xyz", (0.0, 0.0, 0.0), f"{where} <origin>", path, MAX_LENGTH, "m")
    _triple(origin, "rpy", (0.0, 0.0, 0.0), f"{where} <origin>", path, MAX_ANGLE, "rad")
    axis = _triple(el.find("axis"), "xyz", (1.0, 0.0, 0.0), f"{where} <axis>", path, MAX_LENGTH, "")
    if kind != "fixed" and math.sqrt(sum(a * a for a in axis)) < 1e-9:
        raise _fail(path, f"{where}: <axis xyz=\"{el.find('axis').get('xyz')}\"> is zero; "
                          "give the joint's axis direction")
    lim = el.find("limit")
    lower = upper = None
    if lim is not None:
        for key in ("effort", "velocity"):
            if _number(lim, key, f"{where} <limit>", path) is None:
                raise _fail(path, f"{where}: <limit> has no {key} (the URDF specification requires "
                                  "effort and velocity)")
    if kind in ("revolute", "prismatic"):
        if lim is None:
            raise _fail(path, f"{where} is {kind} but has no <limit> (the URDF specification "
                              "requires one); add lower/upper/effort/velocity, or make it continuous")
        lo = _number(lim, "lower", f"{where} <limit>", path)
        hi = _number(lim, "upper", f"{where} <limit>", path)
        lower = 0.0 if lo is None else lo  # the URDF specification's default
        upper = 0.0 if hi is None else hi
        if lower > upper:
            raise _fail(path, f"{where}: <limit> lower={lower:g} is above upper={upper:g}")
    mimic = el.find("mimic")
    return UrdfJoint(name=name, type=kind, parent=parent.get("link"), child=child.get("link"),
                     lower=lower, upper=upper, has_limit=lim is not None,
                     mimic=None if mimic is None else mimic.get("joint"), axis=axis, element=el)


def parse_urdf(path: str | Path) -> UrdfTree:
    """Read and check the kinematic tree of a URDF file.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    UrdfTree

    Raises
    ------
    URDFParseError
        Missing or malformed file, or any of the faults listed in this module's docstring
        (the message names the joint or link and the value).
    """
    path = Path(path)
    root = _read_root(path)
    link_els = root.findall("link")
    if not link_els:
        raise _fail(path, "defines no links")
    if len(link_els) > MAX_LINKS:
        raise _fail(path, f"has {len(link_els)} links, more than offsetik's limit of {MAX_LINKS} "
                          "(offsetik.urdf.MAX_LINKS); cut the file down to the arm")
    links, link_elements = [], {}
    for el in link_els:
        name = el.get("name")
        if name is None:
            raise _fail(path, "a <link> has no name")
        if "$" in name:
            raise _xacro(path, f"link name {name!r}")
        if name in link_elements:
            raise _fail(path, f"link name {name!r} is defined twice")
        links.append(name)
        link_elements[name] = el
    joints, names = [], set()
    for el in root.findall("joint"):
        j = _read_joint(el, path)
        if j.name in names:
            raise _fail(path, f"joint name {j.name!r} is defined twice")
        names.add(j.name)
        joints.append(j)
    parent_joint: dict = {}
    children: dict = {name: [] for name in links}
    for j in joints:
        for end in (j.parent, j.child):
            if end not in link_elements:
                raise _fail(path, f"joint {j.name!r} refers to link {end!r}, which is not defined")
        if j.parent == j.child:
            raise _fail(path, f"joint {j.name!r} connects link {j.child!r} to itself (a self-loop)")
        if j.child in parent_joint:
            raise _fail(path, f"link {j.child!r} has two parents: it is the child of joints "
                              f"{parent_joint[j.child].name!r} and {j.name!r}; a URDF is a tree")
        parent_joint[j.child] = j
        children[j.parent].append(j)
    _check_cycles(path, links, parent_joint, children)
    roots = [name for name in links if name not in parent_joint]
    if len(roots) != 1:
        raise URDFParseError(f"URDF must have exactly one root link, found {roots}")
    return UrdfTree(name=root.get("name", path.stem), path=path, links=tuple(links),
                    joints=tuple(joints), root=roots[0], parent_joint=parent_joint,
                    children=children, link_elements=link_elements)


def _check_cycles(path: Path, links, parent_joint, children) -> None:
    """Every link must be reached from a root: the unreached ones sit on a joint cycle."""
    seen = set()
    stack = [name for name in links if name not in parent_joint]
    while stack:
        link = stack.pop()
        seen.add(link)
        stack.extend(j.child for j in children[link])
    if len(seen) == len(links):
        return
    start = next(name for name in links if name not in seen)
    order, link = [], start
    while link not in order:  # each link has one parent: walking up must come round
        order.append(link)
        link = parent_joint[link].parent
    cycle = order[order.index(link):]
    joints = [parent_joint[name].name for name in reversed(cycle)]
    raise _fail(path, f"its joints form a cycle ({' -> '.join(joints)} -> {joints[0]}) through links "
                      f"{', '.join(reversed(cycle))}; a URDF is a tree")


def path_to_root(tree: UrdfTree, link: str) -> list:
    """The links from ``link`` up to the root, ``link`` first."""
    out = [link]
    while link in tree.parent_joint:
        link = tree.parent_joint[link].parent
        out.append(link)
    return out


def chain_xml(tree: UrdfTree, tip: str) -> str:
    """URDF text of the chain from the root to ``tip`` only (what Pinocchio builds), its
    numbers written as they were read (see the module's docstring)."""
    links = path_to_root(tree, tip)
    robot = ET.Element("robot", {"name": tree.name})
    for name in reversed(links):
        robot.append(_plain_numbers(tree.link_elements[name]))
        joint = tree.parent_joint.get(name)
        if joint is not None:
            robot.append(_plain_numbers(joint.element))
    return ET.tostring(robot, encoding="unicode")


#: The URDF attributes that hold numbers (one or several, separated by spaces).
_NUMERIC = frozenset({
    "xyz", "rpy", "lower", "upper", "effort", "velocity", "damping", "friction", "multiplier",
    "offset", "soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity", "rising",
    "falling", "value", "ixx", "ixy", "ixz", "iyy", "iyz", "izz", "size", "radius", "length",
    "scale", "rgba"})
#: The sizes each collision or visual shape takes, metres.
_SHAPE_SIZES = {"box": (("size", 3),), "cylinder": (("radius", 1), ("length", 1)),
                "capsule": (("radius", 1), ("length", 1)), "sphere": (("radius", 1),)}


def _plain_numbers(el: ET.Element) -> ET.Element:
    """A copy of ``el`` whose numeric attributes are written with single spaces, no padding
    (the values our reader took: ``float`` and ``str.split`` ignore the whitespace that
    urdfdom refuses)."""
    out = copy.deepcopy(el)
    for e in out.iter():
        for key, value in e.attrib.items():
            if key in _NUMERIC:
                e.set(key, " ".join(value.split()))
    return out


def package_roots(urdf_path: str | Path, package_dirs=()) -> list:
    """Folders that may hold ``package://NAME/...`` meshes, searched in order: the given ones,
    ``ROS_PACKAGE_PATH``, and the URDF's ancestors (a package usually sits above its
    ``urdf/`` folder).

    Parameters
    ----------
    urdf_path : str or Path
    package_dirs : iterable of str or Path

    Returns
    -------
    list of Path
    """
    urdf_path = Path(urdf_path)
    roots = [Path(d) for d in package_dirs or ()]
    roots += [Path(p) for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    roots += list(urdf_path.parent.parents)
    return roots


def missing_mesh_hint(text: str, searched) -> str:
    """What to add to an error or warning ``text`` about a mesh that was not found: which
    option or variable gives the folder of a ``package://`` mesh ("" if ``text`` names none)."""
    if "package://" not in text:
        return ""
    where = ", ".join(str(p) for p in searched) or "none"
    return ("; a package://NAME/... mesh is looked for in NAME/ under each package folder: give "
            "the folder that holds NAME/ with --package-dir DIR (the offsetik commands), "
            "package_dirs=[DIR] (offsetik.Arm.from_urdf, offsetik.load) or the ROS_PACKAGE_PATH "
            f"variable (folders searched: {where})")


def resolve_mesh(filename: str, urdf_dir: Path, roots) -> Path | None:
    """The file a URDF mesh ``filename`` names (``package://``, ``file://``, absolute, or
    relative to the URDF's folder), or None when it is not found."""
    if filename.startswith("package://"):
        rest = filename[len("package://"):]
        for root in roots:
            if (Path(root) / rest).is_file():
                return (Path(root) / rest).resolve()
        return None
    path = Path(filename[len("file://"):] if filename.startswith("file://") else filename)
    if not path.is_absolute():
        path = Path(urdf_dir) / path
    return path.resolve() if path.is_file() else None


def geometry_xml(tree: UrdfTree, tip: str, kind: str = "collision", roots=()) -> str:
    """URDF text of the part of the tree that Pinocchio needs for the ``kind`` geometry.

    That is the chain from the root to ``tip``, every link with a ``<collision>`` (or
    ``<visual>``) element and the links between it and the root; the other links are left
    out (a side branch of thousands of bare links costs nothing), and so are the other kind's
    elements.  The numbers are written as offsetik read them; mesh files are written as the
    absolute paths they resolve to (see :func:`resolve_mesh`; one not found is left as
    written, for Pinocchio to report).

    Parameters
    ----------
    tree : UrdfTree
    tip : str
        The arm's tip link.
    kind : {"collision", "visual"}
    roots : iterable of Path
        Package folders (:func:`package_roots`).

    Raises
    ------
    URDFParseError
        A link with such geometry more than :data:`MAX_DEPTH` links below the root, or a
        geometry value that is not a finite number within :data:`MAX_LENGTH` (an origin, a
        size, a mesh scale), or a size that is not positive; the message names the link.
    """
    if kind not in ("collision", "visual"):
        raise ValueError(f"kind must be 'collision' or 'visual', got {kind!r}")
    other = "visual" if kind == "collision" else "collision"
    keep = set(path_to_root(tree, tip))
    for name in tree.links:
        if name in keep or tree.link_elements[name].find(kind) is None:
            continue
        path = path_to_root(tree, name)
        if len(path) > MAX_DEPTH:
            raise _fail(tree.path, f"link {name!r} has <{kind}> geometry and is {len(path)} links "
                                   f"deep, more than offsetik's limit of {MAX_DEPTH} "
                                   "(offsetik.urdf.MAX_DEPTH); merge its fixed links")
        keep.update(path)
    robot = ET.Element("robot", {"name": tree.name})
    for name in tree.links:
        if name in keep:
            link = _plain_numbers(tree.link_elements[name])
            for el in link.findall(other):
                link.remove(el)
            for el in link.findall(kind):
                _check_geometry(tree.path, name, kind, el, roots)
            robot.append(link)
    for j in tree.joints:
        if j.child in keep:
            robot.append(_plain_numbers(j.element))
    return ET.tostring(robot, encoding="unicode")


def _check_geometry(path: Path, link: str, kind: str, el: ET.Element, roots) -> None:
    """Check one ``<collision>``/``<visual>`` element's numbers; make its mesh path absolute."""
    where = f"link {link!r} <{kind}>"
    origin = el.find("origin")
    _triple(origin, "xyz", (0.0, 0.0, 0.0), f"{where} <origin>", path, MAX_LENGTH, "m")
    _triple(origin, "rpy", (0.0, 0.0, 0.0), f"{where} <origin>", path, MAX_ANGLE, "rad")
    geometry = el.find("geometry")
    for shape in () if geometry is None else list(geometry):
        for key, n in _SHAPE_SIZES.get(shape.tag, ()):
            text = shape.get(key)
            vals = _numbers(text, n)
            if vals is None or not all(0.0 < v <= MAX_LENGTH for v in vals):
                raise _fail(path, f"{where} <{shape.tag} {key}={text!r}> must be {n} positive "
                                  f"number(s) of at most {MAX_LENGTH:g} m")
        if shape.tag == "mesh":
            scale = shape.get("scale")
            vals = (1.0,) if scale is None else _numbers(scale, 3)
            if vals is None or not all(0.0 < abs(v) <= MAX_LENGTH for v in vals):
                raise _fail(path, f"{where} <mesh scale={scale!r}> must be 3 non-zero numbers "
                                  f"of at most {MAX_LENGTH:g}")
            found = resolve_mesh(shape.get("filename", ""), path.parent, roots)
            if found is not None:
                shape.set("filename", str(found))


def _numbers(text, n: int):
    """``text`` as ``n`` finite floats, or None."""
    if text is None:
        return None
    try:
        vals = tuple(float(x) for x in text.split())
    except ValueError:
        return None
    return vals if len(vals) == n and all(map(math.isfinite, vals)) else None


@dataclass(frozen=True)
class TipChoice:
    """The tip link chosen when none was given.

    Attributes
    ----------
    tip : str
        The link.
    reason : str
        One sentence saying why (printed by ``offsetik info``).
    """

    tip: str
    reason: str


def _gripper_like(j: UrdfJoint) -> bool:
    return j.mimic is not None or j.type == "prismatic" or bool(_GRIPPER.search(j.name)) \
        or bool(_GRIPPER.search(j.child))


def _arm_below(tree: UrdfTree, start: str) -> dict:
    """Link -> whether its subtree holds a revolute joint that is not gripper-like."""
    order, stack = [], [start]
    while stack:
        link = stack.pop()
        order.append(link)
        stack.extend(j.child for j in tree.children[link])
    below: dict = {}
    for link in reversed(order):
        below[link] = any(below[j.child] or (j.type in ("revolute", "continuous") and not _gripper_like(j))
                          for j in tree.children[link])
    return below


def default_tip(tree: UrdfTree, locked=(), base: str | None = None) -> TipChoice:
    """The end of the serial chain: the link reached through the arm's movable joints.

    Walking down from the root, fixed joints (and ``locked`` ones) extend the current
    candidate; a movable joint after at least one arm joint that belongs to a gripper
    (a mimic or prismatic joint, or one whose name or child says gripper, finger, hand, claw
    or jaw, with no other revolute joint below it) ends the arm there.  Among the ends found, those with 6 arm joints are preferred,
    then those with the most; one that is an ancestor of another is dropped.  ``tool0`` (the
    ROS-Industrial tool frame) is taken when it ends the same arm: when the end found lies
    beyond it through fixed joints (a camera on the flange), or to break a tie.

    Parameters
    ----------
    tree : UrdfTree
    locked : iterable of str
        Joints locked by the user (counted as fixed).
    base : str, optional
        Where the walk starts (default: the root).

    Raises
    ------
    ChainError
        When the choice is ambiguous; the message lists the candidates and asks for ``tip``.
    """
    locked = set(locked)
    start = tree.root if base is None or base not in tree.link_elements else base
    below = _arm_below(tree, start)
    # per link: (arm joints above it, candidate end, inside a gripper)
    state = {start: (0, start, False)}
    stack = [start]
    leaves = []
    while stack:
        link = stack.pop()
        count, cand, grip = state[link]
        if not tree.children[link]:
            leaves.append(link)
        for j in tree.children[link]:
            if grip:
                state[j.child] = (count, cand, True)
            elif j.type == "fixed" or j.name in locked:
                state[j.child] = (count, j.child, False)
            elif count > 0 and _gripper_like(j) and not below[j.child]:
                state[j.child] = (count, cand, True)
            else:
                state[j.child] = (count + (j.type in ("revolute", "continuous")), j.child, False)
            stack.append(j.child)
    ends = {}
    for leaf in leaves:
        count, cand, _ = state[leaf]
        if count > 0:
            ends[cand] = count
    if not ends and start != tree.root:  # nothing below the base: let the chain walk say why
        return default_tip(tree, locked)
    if not ends:
        raise ChainError(f"URDF {tree.path} has no revolute joints below {start!r}")
    best = [c for c, n in ends.items() if n == 6] or \
        [c for c, n in ends.items() if n == max(ends.values())]
    ancestors = set()
    for c in best:
        ancestors.update(path_to_root(tree, c)[1:])
    best = sorted(c for c in best if c not in ancestors)
    tool0 = state.get("tool0")
    if tool0 is not None and not tool0[2] and tool0[1] == "tool0" and \
            all(tool0[0] == ends[c] and (c == "tool0" or "tool0" in path_to_root(tree, c)
                                         or len(best) > 1) for c in best):
        best = ["tool0"]  # the ROS-Industrial tool frame, when it ends the same arm
    if len(best) > 1:
        listed = ", ".join(f"{c} ({ends[c]} joints)" for c in best)
        raise ChainError(f"URDF {tree.path}: the end of the arm is ambiguous; choose the tip link "
                         f"with tip=... (--tip): candidates are {listed}")
    tip = best[0]
    n = state[tip][0]
    return TipChoice(tip, f"tip {tip!r} chosen as the end of the serial chain ({n} movable joints "
                          f"from {start!r}); choose another with tip=... (--tip)")


def chain_between(tree: UrdfTree, base: str | None, tip: str) -> tuple[list, str]:
    """The joints from ``base`` to ``tip`` (base first) and the base link's name.

    Raises
    ------
    LinkNotFoundError
        ``tip`` or ``base`` is not a link of the file.
    ChainError
        ``base`` is not an ancestor of ``tip``, or the chain is deeper than :data:`MAX_DEPTH`.
    """
    if base is None:
        base = tree.root
    for role, name in (("tip", tip), ("base", base)):
        if name not in tree.link_elements:
            raise LinkNotFoundError(
                f"{role} link {name!r} is not in the URDF{did_you_mean(str(name), tree.links)}; "
                f"its links are: {', '.join(tree.links)}",
                link=name, available=tree.links)
    depth = path_to_root(tree, tip)
    if len(depth) > MAX_DEPTH:
        raise URDFParseError(
            f"URDF {tree.path}: the chain from the root to {tip!r} is {len(depth)} links deep, more "
            f"than offsetik's limit of {MAX_DEPTH} (offsetik.urdf.MAX_DEPTH); merge its fixed links")
    chain, link = [], tip
    while link != base:
        joint = tree.parent_joint.get(link)
        if joint is None:
            raise ChainError(f"base link {base!r} is not an ancestor of tip link {tip!r}: "
                             f"walking up from {tip!r} reached the root {tree.root!r}")
        chain.append(joint)
        link = joint.parent
    chain.reverse()
    return chain, base
