"""offsetik.collision: scenes, scene files, the arm's collision checks and the collision-aware IK.

The references here are independent of coal and Pinocchio: closed-form distances between
primitives, a point-sampled brute force of the HSR-BR606's collision cylinders (read from the
URDF with ElementTree and placed by yourdfpy's forward kinematics), and the UR5's collision
meshes read and placed the same way.
"""

from __future__ import annotations

import json
import math
import warnings
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import offsetik
from offsetik import Scene, SceneError
from offsetik.bundled import resolve_robot
from offsetik.results import Reason

from conftest import ROBOTS


def demo_scene() -> Scene:
    return Scene.load(ROBOTS / "scenes" / "hsr_br606_demo.yaml")


# ----------------------------------------------------------------------------- brute force
def _rpy(r, p, y):
    cr, sr, cp, sp, cy, sy = map(float, (np.cos(r), np.sin(r), np.cos(p), np.sin(p),
                                         np.cos(y), np.sin(y)))
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _origin(el) -> np.ndarray:
    T = np.eye(4)
    o = el.find("origin")
    if o is not None:
        T[:3, :3] = _rpy(*map(float, o.get("rpy", "0 0 0").split()))
        T[:3, 3] = list(map(float, o.get("xyz", "0 0 0").split()))
    return T


class Cylinders:
    """The HSR's collision cylinders, sampled on their surfaces (numpy and yourdfpy only)."""

    def __init__(self, urdf_path, step=0.002):
        import yourdfpy

        self.urdf = yourdfpy.URDF.load(str(urdf_path), load_meshes=False,
                                       build_collision_scene_graph=False)
        self.shapes = []  # (link, T_link_geom, radius, length, local surface points)
        for link in ET.parse(urdf_path).getroot().iter("link"):
            for col in link.findall("collision"):
                cyl = col.find("geometry/cylinder")
                if cyl is None:
                    box = col.find("geometry/box")
                    self.shapes.append((link.get("name"), _origin(col), "box",
                                        np.array(list(map(float, box.get("size").split())))))
                    continue
                r, L = float(cyl.get("radius")), float(cyl.get("length"))
                self.shapes.append((link.get("name"), _origin(col), "cylinder", (r, L)))
        self.step = step

    def posed(self, q):
        self.urdf.update_cfg(np.asarray(q))
        return [(name, self.urdf.get_transform(name, "base_link") @ T, kind, size)
                for name, T, kind, size in self.shapes]

    def surface(self, kind, size, T) -> np.ndarray:
        """Points on the surface of a cylinder (side and caps) or a box, in the base frame."""
        h = self.step
        if kind == "cylinder":
            r, L = size
            n_a = max(24, int(2 * math.pi * r / h))
            a = np.linspace(0, 2 * math.pi, n_a, endpoint=False)
            z = np.linspace(-L / 2, L / 2, max(2, int(L / h) + 1))
            side = np.stack(np.broadcast_arrays(r * np.cos(a)[:, None], r * np.sin(a)[:, None],
                                                z[None, :]), -1).reshape(-1, 3)
            rr = np.linspace(0, r, max(2, int(r / h) + 1))
            cap = np.stack(np.broadcast_arrays(rr[:, None] * np.cos(a), rr[:, None] * np.sin(a),
                                               0 * a), -1).reshape(-1, 3)
            pts = np.vstack([side, cap + (0, 0, L / 2), cap - (0, 0, L / 2)])
        else:
            e = np.asarray(size) / 2
            faces = []
            for ax in range(3):
                u, v = [k for k in range(3) if k != ax]
                gu = np.linspace(-e[u], e[u], max(2, int(2 * e[u] / h) + 1))
                gv = np.linspace(-e[v], e[v], max(2, int(2 * e[v] / h) + 1))
                U, V = np.meshgrid(gu, gv)
                for s in (-1, 1):
                    P = np.zeros((U.size, 3))
                    P[:, u], P[:, v], P[:, ax] = U.ravel(), V.ravel(), s * e[ax]
                    faces.append(P)
            pts = np.vstack(faces)
        return pts @ T[:3, :3].T + T[:3, 3]

    @staticmethod
    def inside(kind, size, T, pts, tol=1e-3) -> np.ndarray:
        """Which points lie deeper than ``tol`` inside the shape."""
        local = (pts - T[:3, 3]) @ T[:3, :3]
        if kind == "cylinder":
            r, L = size
            return (np.hypot(local[:, 0], local[:, 1]) < r - tol) & (np.abs(local[:, 2]) < L / 2 - tol)
        return np.all(np.abs(local) < np.asarray(size) / 2 - tol, axis=1)

    def penetrating(self, q, obstacles=(), pairs=None) -> set:
        """Pairs of link (or link and obstacle) names whose shapes interpenetrate by more than
        1 mm: a surface point of one inside the other (an obstacle is tested against the
        links' surface points only: none of them fits inside a link)."""
        posed = self.posed(q)
        surf = [self.surface(k, s, T) for _, T, k, s in posed]
        found = set()

        def wanted(key):
            return pairs is None or key in pairs or key[::-1] in pairs
        for i, (na, Ta, ka, sa) in enumerate(posed):
            for j, (nb, Tb, kb, sb) in enumerate(posed):
                if j > i and na != nb and wanted((na, nb)) and (
                        self.inside(kb, sb, Tb, surf[i]).any()
                        or self.inside(ka, sa, Ta, surf[j]).any()):
                    found.add((na, nb))
            for o in obstacles:
                if wanted((na, o.name)) and self.inside(o.shape, o.size, o.pose, surf[i]).any():
                    found.add((na, o.name))
        return found


@pytest.fixture(scope="module")
def cylinders(hsr):
    return Cylinders(hsr.urdf_path)


def _pairs(cs) -> set:
    return {(c.first, c.second) for c in cs}


# ----------------------------------------------------------------------------- primitives
def _distance(a, b) -> float:
    import coal

    def obj(o):
        return coal.CollisionObject(o.geometry(), coal.Transform3s(o.pose[:3, :3].copy(),
                                                                   o.pose[:3, 3].copy()))
    res = coal.DistanceResult()
    return coal.distance(obj(a), obj(b), coal.DistanceRequest(), res)


def _tf(xyz, rpy=(0, 0, 0)):
    T = np.eye(4)
    T[:3, :3] = _rpy(*rpy)
    T[:3, 3] = xyz
    return T


def _segment_distance(p0, p1, q0, q1, n=4001) -> float:
    """Distance between two segments by dense sampling of one and the closed-form point–
    segment distance to the other."""
    s = np.linspace(0, 1, n)[:, None]
    P = p0 + s * (p1 - p0)
    d = q1 - q0
    t = np.clip(((P - q0) @ d) / (d @ d), 0, 1)[:, None]
    return float(np.min(np.linalg.norm(P - (q0 + t * d), axis=1)))


def test_primitive_distances_match_closed_forms():
    s = Scene()
    s.add_sphere("a", 0.1, _tf([0, 0, 0]))
    s.add_sphere("b", 0.25, _tf([0.3, 0.4, 1.2]))
    # sphere-sphere: |c1 - c2| - r1 - r2
    expect = math.sqrt(0.3**2 + 0.4**2 + 1.2**2) - 0.35
    a, b = s.obstacles
    assert _distance(a, b) == pytest.approx(expect, abs=1e-9)
    # sphere-box: distance from the centre to the box (clamped point) minus r
    box = Scene().add_box("box", [0.4, 0.6, 0.2], _tf([1, 0, 0], (0, 0, 0.3))).obstacles[0]
    c = np.array([1.5, 0.7, 0.4])
    local = box.pose[:3, :3].T @ (c - box.pose[:3, 3])
    closest = np.clip(local, -np.array([0.2, 0.3, 0.1]), [0.2, 0.3, 0.1])
    ball = Scene().add_sphere("ball", 0.05, _tf(c)).obstacles[0]
    assert _distance(box, ball) == pytest.approx(np.linalg.norm(local - closest) - 0.05, abs=1e-7)
    # capsule-capsule: segment distance minus both radii (a capsule's length is its segment's)
    c1 = Scene().add_capsule("c1", 0.05, 0.8, _tf([0, 0, 0], (0.3, 0.2, 0))).obstacles[0]
    c2 = Scene().add_capsule("c2", 0.02, 0.5, _tf([0.3, 0.2, 0.1], (1.2, 0, 0.5))).obstacles[0]

    def seg(o):
        z = o.pose[:3, 2] * o.size[1] / 2
        return o.pose[:3, 3] - z, o.pose[:3, 3] + z
    expect = _segment_distance(*seg(c1), *seg(c2)) - 0.07
    assert _distance(c1, c2) == pytest.approx(expect, abs=1e-6)


def test_link_distances_match_a_point_sampled_brute_force(hsr, cylinders):
    q = np.radians([10, 80, -70, 20, 30, 0])
    rng = np.random.default_rng(3)
    for _ in range(3):
        c = rng.uniform([-0.2, -0.6, 0.2], [1.0, 0.6, 1.2])
        scene = Scene().add_sphere("ball", 0.08, _tf(c))
        got = {col.first: col.distance for col in hsr.collisions(q, scene, margin=10.0)
               if col.second == "ball"}
        brute = {}
        for name, T, kind, size in cylinders.posed(q):
            d = float(np.min(np.linalg.norm(cylinders.surface(kind, size, T) - c, axis=1))) - 0.08
            brute[name] = min(brute.get(name, math.inf), d)
        assert set(got) == set(brute)
        for name, d in brute.items():
            if d > 0:  # the brute force is a distance, not a signed one
                assert got[name] == pytest.approx(d, abs=1e-3), name


# ----------------------------------------------------------------------------- self collision
#: The HSR-BR606 with its wrist folded onto the upper arm, its forearm down into the base;
#: and upright.
HSR_FOLDED = np.radians([-73, 18, -101, -82, 68, 121])
HSR_INTO_BASE = np.radians([111, 4, -82, 2, 26, -140])
HSR_CLEAR = np.radians([0, 90, -90, 0, 0, 0])
#: A target whose solution nearest HSR_CLEAR puts the forearm through the demo scene's post.
HSR_DEMO_TARGET_Q = np.array([1.96, 2.87, 0.38, 0.28, 0.01, -2.91])


@pytest.mark.parametrize("q", [HSR_FOLDED, HSR_INTO_BASE], ids=["wrist-on-arm", "into-base"])
def test_hsr_self_collision_names_the_pair_the_brute_force_finds(hsr, cylinders, q):
    cm = hsr.collision_model
    brute = cylinders.penetrating(q, pairs=set(cm.self_pairs))
    assert brute, "the folded configuration should interpenetrate"
    got = _pairs(hsr.collisions(q))
    assert got == brute
    assert hsr.collides(q)
    assert all(c.distance < 0 for c in hsr.collisions(q))


def test_hsr_clear_configuration_is_clean(hsr, cylinders):
    assert not hsr.collides(HSR_CLEAR)
    assert hsr.collisions(HSR_CLEAR) == ()
    d, pair = hsr.clearance(HSR_CLEAR)
    assert d > 0 and pair is not None
    assert cylinders.penetrating(HSR_CLEAR, pairs=set(hsr.collision_model.self_pairs)) == set()


def _adjacent_links(urdf_path) -> set:
    """Link pairs joined by one joint (read from the URDF's XML), and the same link."""
    root = ET.parse(urdf_path).getroot()
    joints = [(j.find("parent").get("link"), j.find("child").get("link"), j.get("type"))
              for j in root.findall("joint")]
    adj = set()
    # fixed joints merge bodies: follow them to the moving parent
    fixed = {c: p for p, c, t in joints if t == "fixed"}

    def body(link):
        while link in fixed:
            link = fixed[link]
        return link
    for p, c, t in joints:
        if t != "fixed":
            adj.add((body(p), c))
    return adj


@pytest.mark.parametrize("name", ["hsr_br606", "ur5"])
def test_adjacent_links_are_never_checked(name, request):
    arm = request.getfixturevalue("hsr" if name == "hsr_br606" else "ur5")
    cm = arm.collision_model
    adj = _adjacent_links(arm.urdf_path)
    assert cm.self_pairs
    for a, b in cm.self_pairs:
        assert a != b
        assert (a, b) not in adj and (b, a) not in adj, (a, b)


def test_hsr_adjacent_links_touch_but_do_not_count(hsr, cylinders):
    # every rod of link k starts at joint k's origin, where link k-1's rod ends
    posed = cylinders.posed(HSR_CLEAR)
    touching = set()
    for i, (na, Ta, ka, sa) in enumerate(posed):
        for nb, Tb, kb, sb in posed[i + 1:]:
            if na != nb and cylinders.inside(kb, sb, Tb, cylinders.surface(ka, sa, Ta)).any():
                touching.add((na, nb))
    assert touching and touching <= _adjacent_links(hsr.urdf_path)
    assert not hsr.collides(HSR_CLEAR)


def test_ur5_zero_is_clean_and_folded_forearm_hits_the_base(ur5):
    import trimesh
    import yourdfpy

    assert not ur5.collides(np.zeros(6))
    assert ur5.collisions(np.zeros(6)) == ()
    q = np.array([0.0, 0.0, 2.8, 0.0, 0.0, 0.0])  # upper arm level, forearm folded down
    got = ur5.collisions(q)
    assert ("base_link", "forearm_link") in _pairs(got), got
    # the meshes, placed by yourdfpy: the vertices of each reported pair come close
    path, _, pkg = resolve_robot("ur5")
    robot = yourdfpy.URDF.load(str(path), load_meshes=False, build_collision_scene_graph=False)
    robot.update_cfg(q)
    verts = {}
    for link in ET.parse(path).getroot().iter("link"):
        m = link.find("collision/geometry/mesh")
        if m is None:
            continue
        f = m.get("filename").replace("package://", pkg[0] + "/")
        mesh = trimesh.load(f, force="mesh")
        T = robot.get_transform(link.get("name"), "base_link") @ _origin(link.find("collision"))
        verts[link.get("name")] = mesh.vertices @ T[:3, :3].T + T[:3, 3]
    for c in got:
        if c.first in verts and c.second in verts:
            a, b = verts[c.first], verts[c.second]
            d = np.min(np.linalg.norm(a[:, None] - b[None], axis=2))
            assert d < 0.03, (c, d)


def test_urdf_without_collision_geometry_warns(tmp_path):
    text = (ROBOTS / "hsr_br606.urdf").read_text()
    root = ET.fromstring(text.split("\n", 1)[1])
    for link in root.iter("link"):
        for col in link.findall("collision"):
            link.remove(col)
    path = tmp_path / "bare.urdf"
    path.write_text(ET.tostring(root, encoding="unicode"))
    arm = offsetik.Arm.from_urdf(path)
    with pytest.warns(offsetik.CollisionGeometryWarning, match="no <collision>"):
        assert arm.collisions(HSR_FOLDED) == ()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not arm.collides(HSR_FOLDED)  # warned once per arm


# ----------------------------------------------------------------------------- IK with a scene
def _poses(arm, n, seed):
    return arm.fk_batch(arm.random_q(n, rng=seed))


def test_ik_all_keeps_exactly_the_collision_free_solutions(hsr, cylinders):
    scene = demo_scene()
    pairs = set(hsr.collision_model.self_pairs) | {
        (link, o.name) for link in {s[0] for s in cylinders.shapes} for o in scene}
    checked = dropped = 0
    for T in [hsr.fk(HSR_DEMO_TARGET_Q), *_poses(hsr, 8, 5)]:
        every = hsr.ik_all(T)
        free = hsr.ik_all(T, scene=scene)
        marked = hsr.ik_all(T, scene=scene, colliding=True)
        assert len(marked) == len(every)
        free_q = [tuple(r.q) for r in free]
        for r in marked:
            is_free = tuple(r.q) in free_q
            assert is_free == (r.reason is not Reason.COLLISION) == (not r.collision)
            brute = cylinders.penetrating(r.q, scene, pairs)
            d, _ = hsr.clearance(r.q, scene)
            if abs(d) < 2e-3:
                continue  # touching within the brute force's resolution
            checked += 1
            assert (not brute) == is_free, (r.q, brute, r.collision)
            dropped += not is_free
    assert checked > 15 and dropped > 3


def test_ik_returns_the_nearest_collision_free_solution(hsr):
    scene = demo_scene()
    q_ref = HSR_CLEAR
    seen_swap = 0
    for T in [hsr.fk(HSR_DEMO_TARGET_Q), *_poses(hsr, 30, 11)]:
        r = hsr.ik(T, q_ref, scene=scene)
        plain = hsr.ik(T, q_ref)
        allq = [s.q for s in hsr.ik_all(T, q_ref, expand_turns=True)]
        free = [q for q in allq if not hsr.collisions(q, scene)]
        if not allq:
            assert not r.success and r.reason == plain.reason
            continue
        if not free:
            assert not r.success and r.reason is Reason.COLLISION
            assert r.collision and "collide" in r.message()
            continue
        assert r.success and not hsr.collisions(r.q, scene)
        best = min(float(np.linalg.norm(q - q_ref)) for q in free)
        assert float(np.linalg.norm(r.q - q_ref)) == pytest.approx(best, abs=1e-9)
        seen_swap += not np.allclose(r.q, plain.q)
    assert seen_swap >= 1


def test_ik_scene_every_solution_colliding_names_the_pair(hsr):
    T = hsr.fk(HSR_CLEAR)
    wall = Scene().add_box("wall", [3, 3, 3], _tf([0, 0, 0]))  # the arm is inside it
    r = hsr.ik(T, HSR_CLEAR, scene=wall)
    assert not r.success and r.reason is Reason.COLLISION
    assert any(c.second == "wall" for c in r.collision)
    assert "wall" in r.detail
    assert hsr.ik_all(T, scene=wall) == []


def test_margin_counts_near_misses(hsr):
    d, pair = hsr.clearance(HSR_CLEAR, demo_scene())
    assert d > 0.01
    assert not hsr.collides(HSR_CLEAR, demo_scene(), margin=0.5 * d)
    assert hsr.collides(HSR_CLEAR, demo_scene(), margin=1.5 * d)
    near = hsr.collisions(HSR_CLEAR, demo_scene(), margin=1.5 * d)
    assert near[0].distance == pytest.approx(d, abs=1e-6)
    with pytest.raises(offsetik.InvalidInputError, match="margin"):
        hsr.collides(HSR_CLEAR, margin=-1)


def test_track_keeps_to_collision_free_solutions(hsr):
    scene = demo_scene()
    path = offsetik.paths.line(hsr.fk(HSR_CLEAR), hsr.fk(np.radians([40, 60, -60, 10, 20, 0])), 25)
    res = hsr.track(path, HSR_CLEAR, scene=scene)
    assert res.success.any()
    for q, ok in zip(res.q, res.success):
        if ok:
            assert not hsr.collides(q, scene)


# ----------------------------------------------------------------------------- scene files
def test_scene_file_round_trip_yaml_and_json(tmp_path):
    s = demo_scene()
    assert [o.name for o in s] == ["table", "post"]
    table = s.obstacles[0]
    assert table.shape == "box" and table.size == (0.8, 1.2, 0.05)
    data = {"obstacles": [{"name": "ball", "sphere": 0.1, "pose": {"xyz": [1, 2, 3],
                                                                   "rpy": [0, 0, math.pi / 2]}},
                          {"name": "bar", "capsule": [0.02, 0.5], "pose": _tf([0, 0, 1]).tolist()}]}
    p = tmp_path / "s.json"
    p.write_text(json.dumps(data))
    s2 = Scene.load(p)
    assert s2.obstacles[0].pose[:3, 3].tolist() == [1, 2, 3]
    assert np.allclose(s2.obstacles[0].pose[:3, :3], [[0, -1, 0], [1, 0, 0], [0, 0, 1]])
    assert s2.obstacles[1].size == (0.02, 0.5)


@pytest.mark.parametrize("entry, key, match", [
    ({"name": "x", "cone": [1, 2]}, "x.cone", "unknown key 'cone'"),
    ({"name": "x", "box": [1, -2, 3]}, "x.box", "positive"),
    ({"name": "x", "sphere": 0}, "x.sphere", "positive"),
    ({"name": "x", "cylinder": [0.1]}, "x.cylinder", "2 positive"),
    ({"name": "x", "sphere": 0.1, "pose": [[1, 0.1, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]},
     "x.pose", "pose: its rotation is not a rotation matrix"),
    ({"name": "x", "sphere": 0.1, "pose": {"xyz": [1, 2]}}, "x.pose.xyz", "3 numbers"),
    ({"name": "x", "mesh": "missing.stl"}, "x.mesh", "mesh file not found"),
    ({"name": "x"}, "x.shape", "exactly one shape"),
])
def test_bad_scene_files_name_the_key(tmp_path, entry, key, match):
    p = tmp_path / "bad.yaml"
    import yaml

    p.write_text(yaml.safe_dump({"obstacles": [entry]}))
    with pytest.raises(SceneError, match=match) as info:
        Scene.load(p)
    assert info.value.key == key
    assert str(p) in str(info.value)
    assert isinstance(info.value, offsetik.OffsetIKError)


def test_scene_file_missing_or_malformed(tmp_path):
    with pytest.raises(SceneError, match="not found"):
        Scene.load(tmp_path / "nope.yaml")
    p = tmp_path / "bad.yaml"
    p.write_text("obstacles: [unclosed")
    with pytest.raises(SceneError, match="cannot parse"):
        Scene.load(p)
    p.write_text("things: []")
    with pytest.raises(SceneError, match="'obstacles'"):
        Scene.load(p)
    with pytest.raises(SceneError, match="unique"):
        Scene().add_sphere("a", 0.1).add_sphere("a", 0.2)


def test_broad_phase_agrees_with_every_pair(ur5, monkeypatch):
    """collides (AABB tree, stops at the first hit) says what the all-pairs check says."""
    monkeypatch.syspath_prepend(str(ROBOTS.parent / "scripts"))
    from bench_collision import ur5_scene  # the benchmark's 10-obstacle scene

    scene = ur5_scene()
    hits = 0
    for q in ur5.random_q(300, rng=4):
        full = ur5.collisions(q, scene)
        assert ur5.collides(q, scene) == bool(full)
        hits += bool(full)
    assert 20 < hits < 280


def test_mesh_obstacle(hsr, cylinders):
    import trimesh

    path, _, pkg = resolve_robot("ur5")
    stl = path.parents[1] / "meshes" / "ur5" / "collision" / "base.stl"
    lo, hi = trimesh.load(str(stl), force="mesh").bounds
    # centre the mesh's box on the middle of the upright arm's upper arm (link2's first rod)
    name, T, kind, size = [s for s in cylinders.posed(HSR_CLEAR) if s[0] == "link2"][0]
    at = _tf(T[:3, 3] - (lo + hi) / 2)
    hit = Scene().add_mesh("part", stl, at)
    assert ("link2", "part") in _pairs(hsr.collisions(HSR_CLEAR, hit))
    away = _tf([2.0, 2.0, 2.0] - (lo + hi) / 2)
    assert not hsr.collides(HSR_CLEAR, Scene().add_mesh("part", stl, away))


def test_ik_all_batch_with_a_scene_matches_ik_all(hsr):
    scene = demo_scene()
    poses = np.array([hsr.fk(HSR_DEMO_TARGET_Q), *_poses(hsr, 15, 8)])
    batch = hsr.ik_all_batch(poses, scene=scene)
    plain = hsr.ik_all_batch(poses)
    assert batch.total < plain.total
    for i, T in enumerate(poses):
        want = hsr.ik_all(T, scene=scene)
        got = batch.results_for(i)
        assert [r.branch for r in got] == [r.branch for r in want]
        np.testing.assert_array_equal(batch.solutions_for(i), np.array([r.q for r in want]).reshape(-1, 6))


def test_ik_batch_with_a_scene_matches_ik(hsr):
    scene = demo_scene()
    poses = np.array([hsr.fk(HSR_DEMO_TARGET_Q), *_poses(hsr, 15, 9)])
    batch = hsr.ik_batch(poses, HSR_CLEAR, scene=scene)
    for i, T in enumerate(poses):
        want = hsr.ik(T, HSR_CLEAR, scene=scene)
        got = batch.result(i)
        np.testing.assert_array_equal(got.q, want.q)
        assert (got.success, got.reason, got.branch, got.detail) == \
            (want.success, want.reason, want.branch, want.detail)
    assert not np.array_equal(batch.q[0], hsr.ik_batch(poses, HSR_CLEAR).q[0])


def test_scene_hash_follows_the_geometry_not_names_order_or_mesh_paths(tmp_path):
    demo = demo_scene()
    same = Scene().add_cylinder("pillar", 0.06, 1.2, {"xyz": [0.55, -0.45, 0.45]}) \
        .add_box("bench", [0.8, 1.2, 0.05], {"xyz": [0.95, 0.0, -0.125]})
    assert demo.sha256() == same.sha256() == demo_scene().sha256()
    assert len(demo.sha256()) == 64 and Scene().sha256() != demo.sha256()
    moved = Scene().add_box("table", [0.8, 1.2, 0.05], {"xyz": [0.95, 0.0, -0.125]}) \
        .add_cylinder("post", 0.06, 1.2, {"xyz": [0.55, -0.45, 0.45 + 1e-9]})
    capsule = Scene().add_box("table", [0.8, 1.2, 0.05], {"xyz": [0.95, 0.0, -0.125]}) \
        .add_capsule("post", 0.06, 1.2, {"xyz": [0.55, -0.45, 0.45]})  # same sizes, another shape
    assert len({demo.sha256(), moved.sha256(), capsule.sha256()}) == 3
    # a mesh counts by its contents: a copy elsewhere is the same, an edited file is not
    stl = resolve_robot("ur5")[0].parents[1] / "meshes" / "ur5" / "collision" / "base.stl"
    copy = tmp_path / "copy.stl"
    copy.write_bytes(stl.read_bytes())
    a, b = Scene().add_mesh("m", stl), Scene().add_mesh("m", copy)
    assert a.sha256() == b.sha256() != Scene().add_mesh("m", copy, scale=0.5).sha256()
    copy.write_bytes(stl.read_bytes()[:-50] + b"\0" * 50)
    assert b.sha256() != a.sha256()


# ----------------------------------------------------------------------------- scenes at scale
def _coal_obstacles(arm, scene):
    """(name, coal object) of every obstacle, placed as the arm's collision model sees them."""
    import coal

    base = np.asarray(arm.base_pose)
    out = []
    for o in scene:
        T = base @ o.pose
        obj = coal.CollisionObject(o.geometry())
        obj.setTransform(coal.Transform3s(np.ascontiguousarray(T[:3, :3]), T[:3, 3].copy()))
        out.append((o.name, obj))
    return out


def _coal_bodies(arm, q):
    """(link, coal object) of every collision body of ``arm`` at ``q`` (Pinocchio's placements)."""
    import coal
    import pinocchio as pin

    cm = arm.collision_model
    gdata, data = pin.GeometryData(cm.robot), cm.model.createData()
    pin.forwardKinematics(cm.model, data, arm.to_pinocchio(q))
    pin.updateGeometryPlacements(cm.model, data, cm.robot, gdata)
    out = []
    for k, g in enumerate(cm.robot.geometryObjects):
        body = coal.CollisionObject(g.geometry)
        M = gdata.oMg[k]
        body.setTransform(coal.Transform3s(M.rotation, M.translation))
        out.append((cm.links[k], body))
    return out


def _brute_force(bodies, obstacles, margin):
    """{(link, obstacle)} in collision or within ``margin``, pair by pair with coal: no broad
    phase, every body against every obstacle."""
    import coal

    req = coal.CollisionRequest()
    req.security_margin = margin
    return {(link, name) for link, body in bodies for name, obj in obstacles
            if coal.collide(body, obj, req, coal.CollisionResult())}


@pytest.fixture(scope="module")
def hall(ur5):
    """The benchmark's hall: its 10 obstacles near the UR5 and 990 more 2 to 50 m away, and a
    wall of 300 thin boxes in one row beside the arm (a row is the worst insertion order of
    an AABB tree); with the obstacles as coal objects for the brute force."""
    import sys

    sys.path.insert(0, str(ROBOTS.parent / "scripts"))
    try:
        from bench_collision import hall as make_hall
    finally:
        sys.path.pop(0)
    scene = Scene.from_dict(make_hall(1000))
    for i in range(300):  # x from -0.75 to 0.75 m, 0.5 m in front of the base
        scene.add_box(f"row{i}", [0.004, 0.05, 0.3], {"xyz": [-0.75 + 0.005 * i, 0.5, 0.3]})
    return scene, _coal_obstacles(ur5, scene)


def test_a_large_scene_answers_pair_for_pair_as_the_brute_force(ur5, hall):
    """1,300 obstacles: collides, and collisions (the pairs) with and without a margin, as
    checking every body against every obstacle says; the far ones never count."""
    scene, obstacles = hall
    names = {o.name for o in scene}
    counts = {0.0: 0, 0.03: 0}
    for q in ur5.random_q(24, rng=11):
        bodies = _coal_bodies(ur5, q)
        for margin in counts:
            want = _brute_force(bodies, obstacles, margin)
            got = {p for p in _pairs(ur5.collisions(q, scene, margin)) if p[1] in names}
            assert got == want, (q, margin)
            self_hit = bool(ur5.collisions(q, margin=margin))
            assert ur5.collides(q, scene, margin) == (bool(want) or self_hit)
            assert not any(name.startswith("far") for _, name in got)
            counts[margin] += bool(want)
    assert 0 < counts[0.0] < counts[0.03] < 24  # the margin catches more, not all


def test_a_large_scene_clearance_is_the_nearest_pair(ur5, hall):
    """clearance: the smallest signed distance over every pair (each body against each
    obstacle with coal, no tree) and the pair that has it."""
    import coal

    scene, obstacles = hall
    for q in ur5.random_q(2, rng=12):
        best = ur5.clearance(q)  # self pairs only
        best = (best[0], None if best[1] is None else (best[1].first, best[1].second))
        for link, body in _coal_bodies(ur5, q):
            for name, obj in obstacles:
                d = coal.distance(body, obj, coal.DistanceRequest(), coal.DistanceResult())
                if d < best[0]:
                    best = (d, (link, name))
        d, pair = ur5.clearance(q, scene)
        assert d == pytest.approx(best[0], abs=1e-9)
        assert (pair.first, pair.second) == best[1]


def test_the_obstacles_tree_is_built_once_per_scene(ur5, monkeypatch):
    import offsetik.collision as col

    builds = []
    real = col._Obstacles.__init__

    def counting(self, scene, base):
        builds.append(len(scene))
        real(self, scene, base)

    monkeypatch.setattr(col._Obstacles, "__init__", counting)
    scene = Scene().add_box("a", [0.1, 0.1, 0.1], {"xyz": [5, 0, 0]})
    for q in ur5.random_q(30, rng=3):
        ur5.collides(q, scene)
        ur5.collisions(q, scene, margin=0.01)
    assert builds == [1]
    scene.add_sphere("b", 0.2, {"xyz": [0, 5, 0]})  # a changed scene is rebuilt, once
    for q in ur5.random_q(5, rng=4):
        ur5.collides(q, scene)
    assert builds == [1, 2]


# ----------------------------------------------------------------------------- hostile scene files
def _bomb(levels: int, where: str) -> str:
    """A scene whose ``where`` (box, pose, name) is a YAML alias bomb: 9 aliases per level."""
    defs = ["&a0 [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]"]
    defs += [f"&a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, levels)]
    value = "[" + ", ".join(defs) + "]"
    return {"box": f"obstacles:\n  - name: b\n    box: {value}\n",
            "pose": f"obstacles:\n  - name: b\n    box: [0.1, 0.1, 0.1]\n    pose: {{xyz: {value}}}\n",
            "name": f"obstacles:\n  - name: {value}\n    box: [0.1, 0.1, 0.1]\n"}[where]


@pytest.mark.parametrize("levels, where", [(6, "box"), (9, "box"), (9, "pose"), (9, "name")])
def test_an_alias_bomb_is_refused_at_once_with_a_short_message(tmp_path, levels, where):
    """The 340-byte bomb (it made a 3 MB message) and the 0.5 KB ones (they hung
    Scene.load): a SceneError naming the limit, in a child process given 60 s."""
    import subprocess
    import sys

    p = tmp_path / "bomb.yaml"
    p.write_text(_bomb(levels, where))
    assert p.stat().st_size < 600
    code = ("import offsetik, sys\n"
            "try:\n    offsetik.Scene.load(sys.argv[1])\n"
            "except offsetik.SceneError as e:\n    print(e.key, len(str(e)), str(e))\n")
    out = subprocess.run([sys.executable, "-c", code, str(p)], capture_output=True, text=True,
                         timeout=60)
    key, n, msg = out.stdout.split(" ", 2)
    assert out.returncode == 0 and key == "path" and int(n) < 400, out
    assert "SCENE_MAX_ALIAS_NODES" in msg and "\n" not in msg.strip()


def test_aliases_within_the_bound_load_and_long_values_are_abridged(tmp_path):
    p = tmp_path / "reuse.yaml"
    lines = ["obstacles:", "  - {name: b0, box: &size [0.1, 0.2, 0.3], pose: &at {xyz: [2, 0, 0]}}"]
    lines += [f"  - {{name: b{i}, box: *size, pose: *at}}" for i in range(1, 500)]
    p.write_text("\n".join(lines) + "\n")
    s = Scene.load(p)
    assert len(s) == 500 and all(o.size == (0.1, 0.2, 0.3) for o in s)
    assert all(o.pose[:3, 3].tolist() == [2.0, 0.0, 0.0] for o in s)
    p.write_text(_bomb(5, "name"))  # 59,049 repeated nodes: within the bound, a bad name
    with pytest.raises(SceneError, match="name must be a non-empty string") as err:
        Scene.load(p)
    assert len(str(err.value)) < 400
    p.write_text("obstacles:\n  - &o [*o]\n")  # an alias inside itself
    with pytest.raises(SceneError, match="recursive"):
        Scene.load(p)


@pytest.mark.parametrize("entry, key, match", [
    ({"name": "x", "box": [0.1, 0.1, 0.1], "pose": {"xyz": [1.0e308, 0.0, 0.0]}}, "x.pose.xyz",
     "beyond 10000 m"),
    ({"name": "x", "box": [0.1, 0.1, 0.1], "pose": {"rpy": [0.0, 1.0e5, 0.0]}}, "x.pose.rpy",
     "beyond 1000 rad"),
    ({"name": "x", "box": [0.1, 0.1, 0.1],
      "pose": [[1, 0, 0, 1.0e308], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}, "x.pose", "beyond 10000 m"),
    ({"name": "x", "box": [1.0e300, 0.1, 0.1]}, "x.box", "at most 10000"),
    ({"name": "x", "sphere": True}, "x.sphere", "positive"),
    ({"name": "x", "sphere": "0.1"}, "x.sphere", "positive"),
    ({"name": "x", "box": [0.1, 0.1, 0.1], "pose": {"xyz": ["1", 0, 0]}}, "x.pose.xyz", "3 numbers"),
    ({"name": ["not", "a", "name"], "sphere": 0.1}, "name", "non-empty string"),
])
def test_out_of_range_scene_values_are_scene_errors(tmp_path, entry, key, match):
    """Values out of range (a pose at 1e308 m once reached coal's broad phase and came back
    as its generic ValueError) or of the wrong type: SceneError naming the key."""
    for suffix in (".json", ".yaml"):
        p = tmp_path / f"s{suffix}"
        import yaml

        p.write_text(json.dumps({"obstacles": [entry]}) if suffix == ".json"
                     else yaml.safe_dump({"obstacles": [entry]}))
        with pytest.raises(SceneError, match=match) as err:
            Scene.load(p)
        assert err.value.key == key


def test_a_scene_file_beyond_the_size_limit_is_refused_unread(tmp_path):
    from offsetik.config import SCENE_MAX_BYTES

    p = tmp_path / "huge.yaml"
    with open(p, "wb") as fh:  # sparse: nothing is written, the size is what counts
        fh.truncate(SCENE_MAX_BYTES + 1)
    with pytest.raises(SceneError, match="SCENE_MAX_BYTES"):
        Scene.load(p)
