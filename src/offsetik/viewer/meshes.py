"""The arm's visual geometry: the URDF's meshes found (``package://`` folders), made drawable
by meshcat, reduced like the arm's model, and the kinematic skeleton drawn when meshes are
missing."""

from __future__ import annotations

import copy
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..caller import warn
from ..errors import ViewerError
from ..urdf import missing_mesh_hint, package_roots, resolve_mesh
from .style import _ARM_RGBA, _JOINT_RGBA, _rotation_z_to

__all__ = ["MeshNotFoundWarning", "collada_for_meshcat", "missing_mesh_hint"]

class MeshNotFoundWarning(UserWarning):
    """A visual mesh of the URDF could not be found; the arm is drawn as a skeleton."""



# ============================================================================ geometry
# the package folders, the mesh lookup and the missing-mesh hint are the URDF reader's (the
# collision model uses them too): offsetik.urdf.package_roots, resolve_mesh, missing_mesh_hint
_package_roots = package_roots
_resolve_mesh = resolve_mesh


def _visual_urdf(arm) -> tuple[str, list[str], bool]:
    """The URDF text Pinocchio reads for the visuals: the part of the tree that carries them
    (:func:`offsetik.urdf.geometry_xml`: the chain, the links with a ``<visual>`` and those
    between them and the root, so that a side branch of thousands of bare links costs
    nothing), every mesh path absolute and the visuals whose mesh is missing removed; the
    missing meshes (``"link: filename"``); whether any visual is left."""
    from ..urdf import geometry_xml

    roots = package_roots(arm.urdf_path, arm.package_dirs)
    root = ET.fromstring(geometry_xml(arm.urdf_tree, arm.tip, "visual", roots))
    urdf_dir = Path(arm.urdf_path).parent
    missing = []
    kept = 0
    for link in root.iter("link"):
        for visual in list(link.findall("visual")):
            mesh = visual.find("geometry/mesh")
            if mesh is not None:
                found = resolve_mesh(mesh.get("filename", ""), urdf_dir, roots)
                if found is None:
                    missing.append(f"{link.get('name')}: {mesh.get('filename')}")
                    link.remove(visual)
                    continue
                mesh.set("filename", str(found))
            kept += 1
    return ET.tostring(root, encoding="unicode"), missing, kept > 0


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
    text, missing, has_visuals = _visual_urdf(arm)
    full = pin.buildModelFromXML(text)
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
        hint = missing_mesh_hint(listed, _package_roots(path, arm.package_dirs))
        warn(f"{len(missing)} visual mesh(es) of {path.name} not found: {listed}; drawing a "
             f"kinematic skeleton{hint}", MeshNotFoundWarning)
    lock = [full.getJointId(name) for name in arm.locked_joints if full.existJointName(name)]
    q0 = pin.neutral(full)
    for name, value in getattr(arm, "locked_values", {}).items():  # joints locked by the user
        if not full.existJointName(name):
            continue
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



_COLLADA_NS = "http://www.collada.org/2005/11/COLLADASchema"
#: Collada elements that hold a mesh's faces (or lines), each of one material
_PRIMITIVES = frozenset({"triangles", "polylist", "polygons", "trifans", "tristrips", "lines",
                         "linestrips"})


def collada_for_meshcat(path) -> tuple[str, float]:
    """The text of a Collada (``.dae``) mesh made so that meshcat's page draws it as ROS does,
    and the file's unit (metres per unit), which the caller applies as a scale.

    ROS's convention for a URDF's meshes (RViz's and Gazebo's mesh loaders): the vertices, through
    the file's node transforms and times its ``<unit meter>``, are in the link's frame; the
    file's ``<up_axis>`` is not applied.  meshcat's page parses the file with three.js's
    ColladaLoader and merges what it builds into one geometry with one material per mesh; so
    here:

    * ``<up_axis>`` becomes ``Y_UP`` (the loader turns a ``Z_UP`` scene by -90° about x) and
      ``<unit>`` becomes 1 (the merge drops the loader's scale; the unit is returned instead);
    * every instance of a geometry gets a geometry of its own, and a geometry of several
      primitives (faces of several materials, as in the UR arms' meshes) is split into one
      geometry per primitive: the merge gives a mesh of several materials no material (it is
      not drawn), and moves a geometry instanced twice by both instances' transforms.
    """
    ET.register_namespace("", _COLLADA_NS)
    tree = ET.parse(path)
    root = tree.getroot()
    ns = {"c": _COLLADA_NS}
    asset = root.find("c:asset", ns)
    unit = 1.0
    if asset is not None:
        u = asset.find("c:unit", ns)
        if u is not None:
            try:
                unit = float(u.get("meter", "1"))
            except ValueError:
                unit = 1.0
            u.set("meter", "1")
        up = asset.find("c:up_axis", ns)
        if up is not None:
            up.text = "Y_UP"
    geometries = {}  # id -> (library, geometry, its primitives)
    for library in root.iterfind("c:library_geometries", ns):
        for geometry in library.findall("c:geometry", ns):
            mesh = geometry.find("c:mesh", ns)
            if mesh is not None and geometry.get("id"):
                prims = [c for c in mesh if c.tag.split("}")[-1] in _PRIMITIVES]
                geometries[geometry.get("id")] = (library, geometry, prims)
    instances = [(parent, inst) for parent in root.iter()
                 for inst in parent.findall("c:instance_geometry", ns)
                 if (inst.get("url") or "")[1:] in geometries]
    uses: dict[str, int] = {}
    for parent, inst in instances:
        gid = inst.get("url")[1:]
        library, geometry, prims = geometries[gid]
        n = uses.get(gid, 0)
        uses[gid] = n + 1
        if len(prims) <= 1 and n == 0:
            continue  # the file's geometry serves its first instance as it is
        at = list(parent).index(inst)
        parent.remove(inst)
        for k, prim in enumerate(prims):
            part = _geometry_part(geometry, prim, f"-offsetik{n}-{k}", ns)
            library.insert(list(library).index(geometry) + 1, part)
            each = copy.deepcopy(inst)
            each.set("url", "#" + part.get("id"))
            parent.insert(at + k, each)
    for gid, (library, geometry, prims) in geometries.items():
        if len(prims) > 1 and uses.get(gid):
            library.remove(geometry)  # every instance now has its parts
    return ET.tostring(root, encoding="unicode"), unit


def _geometry_part(geometry, prim, suffix: str, ns) -> ET.Element:
    """A copy of ``geometry`` holding only the primitive ``prim``, every id in it suffixed."""
    part = copy.deepcopy(geometry)
    mesh = part.find("c:mesh", ns)
    for child in [c for c in mesh if c.tag.split("}")[-1] in _PRIMITIVES]:
        mesh.remove(child)
    mesh.append(copy.deepcopy(prim))
    ids = {}
    for el in part.iter():
        if el.get("id"):
            ids[el.get("id")] = el.get("id") + suffix
            el.set("id", ids[el.get("id")])
    for el in part.iter():
        ref = el.get("source")
        if ref and ref.startswith("#") and ref[1:] in ids:
            el.set("source", "#" + ids[ref[1:]])
    return part


def _visualizer_class():
    """Pinocchio's MeshcatVisualizer, with Collada meshes sent as :func:`collada_for_meshcat`
    makes them."""
    from pinocchio.visualize import MeshcatVisualizer
    from pinocchio.visualize.meshcat_visualizer import DaeMeshGeometry

    class Visualizer(MeshcatVisualizer):
        def loadMeshFromFile(self, geometry_object):
            if Path(geometry_object.meshPath).suffix.lower() != ".dae":
                return super().loadMeshFromFile(geometry_object)
            obj = DaeMeshGeometry(geometry_object.meshPath)  # reads the textures beside it
            obj.dae_raw, unit = collada_for_meshcat(geometry_object.meshPath)
            obj.intrinsic_transform = np.diag([unit, unit, unit, 1.0])
            return obj

    return Visualizer
