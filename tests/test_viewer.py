"""The meshcat viewer: what the server's scene tree holds after each drawing call.

Every check reads the scene back from a real meshcat server (``Viewer.scene()`` decodes
the commands the server replays to a newly opened page), so it tests what a browser would
get, not just that no exception was raised.  Servers run on free loopback ports and are
stopped in fixtures' teardown; subprocesses have timeouts and are killed in ``finally``.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
import urllib.request
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import offsetik
from offsetik.errors import InvalidInputError, MissingDependencyError, OffsetIKError, ViewerError

from conftest import ODD_FRAMES_URDF, ROBOTS, assert_transforms_close, free_port, serial_urdf

import offsetik.viewer as viewer_mod  # noqa: E402
Viewer = viewer_mod.Viewer

M = "/meshcat/offsetik"
Q_A = np.array([0.3, 1.2, -0.5, 0.2, 0.8, 0.1])
Q_B = np.array([-0.4, 0.9, -1.1, -0.3, -0.6, 1.0])


def quintic(a, b, n):
    s = np.linspace(0.0, 1.0, n)[:, None]
    return a + (b - a) * (10 * s**3 - 15 * s**4 + 6 * s**5)


def transform_of(scene, path) -> np.ndarray:
    """The 4x4 transform the server holds for ``path`` (meshcat sends it column-major)."""
    mats = [c["matrix"] for c in scene if c["type"] == "set_transform" and c["path"] == path]
    assert mats, f"no transform for {path}"
    return np.array(mats[-1], dtype=float).reshape(4, 4).T


def last_property(scene, path, prop):
    vals = [c["value"] for c in scene
            if c["type"] == "set_property" and c["path"] == path and c["property"] == prop]
    assert vals, f"no property {prop} at {path}"
    return vals[-1]


def object_of(scene, path) -> dict:
    objs = [c["object"] for c in scene if c["type"] == "set_object" and c["path"] == path]
    assert objs, f"no object at {path}"
    return objs[-1]


def positions_of(obj) -> np.ndarray:
    """The (N, 3) vertex positions of a meshcat Line/Points object."""
    arr = obj["geometries"][0]["data"]["attributes"]["position"]["array"]
    return np.frombuffer(arr.data, dtype=np.float32).reshape(-1, 3)


def animation_of(scene) -> dict:
    anims = [c for c in scene if c["type"] == "set_animation"]
    assert anims, "no animation"
    return anims[-1]


def urdf_visual_nodes(urdf_path) -> set[str]:
    """Pinocchio names visuals ``<link>_<k>``; counted here from the URDF independently."""
    names = set()
    for link in ET.parse(urdf_path).getroot().iter("link"):
        for k, _ in enumerate(link.findall("visual")):
            names.add(f"{M}/robot/visuals/{link.get('name')}_{k}")
    return names


# ----------------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def viewer(hsr, server):
    v = Viewer(hsr, server=server)
    try:
        yield v
    finally:
        v.close()


@pytest.fixture
def skeleton_urdf(write_urdf):
    """A 6R arm whose link2 mesh does not exist (link3 keeps a box)."""
    text = serial_urdf(["revolute"] * 6, name="ghost")
    text = text.replace(
        '<link name="link2"/>',
        '<link name="link2"><visual><geometry>'
        '<mesh filename="package://ghost_pkg/meshes/link2.stl"/></geometry></visual></link>')
    text = text.replace(
        '<link name="link3"/>',
        '<link name="link3"><visual><geometry><box size="0.05 0.05 0.2"/></geometry>'
        '</visual></link>')
    return write_urdf(text, "ghost.urdf")


# ----------------------------------------------------------------------------- imports
def test_importing_offsetik_does_not_import_meshcat():
    code = ("import sys, offsetik, offsetik.viewer, offsetik.commands.view; "
            "bad = [m for m in ('meshcat', 'zmq', 'pinocchio.visualize') if m in sys.modules]; "
            "sys.exit(', '.join(bad) or None)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr or proc.stdout


def test_missing_meshcat_says_what_to_install(hsr, monkeypatch):
    monkeypatch.setitem(sys.modules, "meshcat", None)
    with pytest.raises(MissingDependencyError, match="pip install meshcat") as info:
        Viewer(hsr)
    assert isinstance(info.value, ImportError) and isinstance(info.value, OffsetIKError)


# ----------------------------------------------------------------------------- the robot
def test_scene_holds_every_urdf_visual_of_the_arm(viewer):
    paths = set(viewer.scene_paths())
    robot = {p for p in paths if p.startswith(f"{M}/robot/visuals/")}
    expected = urdf_visual_nodes(ROBOTS / "hsr_br606.urdf")
    assert len(expected) == 13
    assert robot == expected  # no skeleton: every mesh is there


def test_arm_rods_are_orange(viewer):
    obj = object_of(viewer.scene(), f"{M}/robot/visuals/link2_1")  # link2_rod0 of the URDF
    assert obj["materials"][0]["color"] == 0xFF7200  # rgba (1, 0.45, 0, 1), as Pinocchio rounds


def test_show_places_links_by_forward_kinematics(viewer, hsr):
    viewer.show(Q_A)
    scene = viewer.scene()
    # link6's only visual sits at link6's origin, which is tool0 (fixed, identity joint)
    assert_transforms_close(transform_of(scene, f"{M}/robot/visuals/link6_0"), hsr.fk(Q_A),
                            pos_tol=1e-9, rot_tol=1e-9, what="link6 visual")
    viewer.show(Q_B)
    assert_transforms_close(transform_of(viewer.scene(), f"{M}/robot/visuals/link6_0"),
                            hsr.fk(Q_B), pos_tol=1e-9, rot_tol=1e-9, what="after a second show")


def test_show_rejects_a_bad_q(viewer):
    with pytest.raises(InvalidInputError, match="shape"):
        viewer.show([0.0, 1.0])


def test_target_is_an_axes_triad_at_the_pose(viewer, hsr):
    T = hsr.fk(Q_A)
    path = viewer.show_target(T, name="goal")
    assert path == "offsetik/targets/goal"
    scene = viewer.scene()
    for part in ("x", "y", "z", "origin"):
        assert f"{M}/targets/goal/{part}" in viewer.scene_paths()
    assert_transforms_close(transform_of(scene, f"{M}/targets/goal"), T, pos_tol=1e-9,
                            rot_tol=1e-9, what="target triad")
    # the x axis is red and points along the triad's x
    x_obj = object_of(scene, f"{M}/targets/goal/x")
    assert x_obj["materials"][0]["color"] >> 16 > 200
    assert transform_of(scene, f"{M}/targets/goal/x")[0, 3] > 0


# ----------------------------------------------------------------------------- trajectory
def test_trajectory_draws_path_points_and_an_animation(viewer, hsr):
    n = 25
    Q = quintic(np.clip(np.zeros(6), hsr.lower, hsr.upper), Q_A, n)
    poses = np.array([hsr.fk(q) for q in Q])
    success = np.ones(n, dtype=bool)
    success[[5, 6]] = False
    viewer.show_trajectory(Q, poses, success, fps=10)
    scene = viewer.scene()
    base = f"{M}/trajectory"

    planned = object_of(scene, f"{base}/planned")
    assert planned["object"]["type"] == "Line"
    np.testing.assert_allclose(positions_of(planned), poses[:, :3, 3], atol=1e-6)
    assert len(positions_of(object_of(scene, f"{base}/achieved"))) == n - 2
    np.testing.assert_allclose(positions_of(object_of(scene, f"{base}/failed")),
                               poses[[5, 6], :3, 3], atol=1e-6)
    assert f"{base}/tool/x" in viewer.scene_paths()

    anim = animation_of(scene)
    assert anim["options"]["play"] is True
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    assert set(urdf_visual_nodes(ROBOTS / "hsr_br606.urdf")) | {f"{base}/tool"} == set(clips)
    tool = clips[f"{base}/tool"]
    assert tool["fps"] == 10
    track = {t["name"]: t for t in tool["tracks"]}[".position"]
    assert [k["time"] for k in track["keys"]] == list(range(n))
    np.testing.assert_allclose(track["keys"][-1]["value"], hsr.fk(Q[-1])[:3, 3], atol=1e-9)
    link6 = {t["name"]: t for t in clips[f"{M}/robot/visuals/link6_0"]["tracks"]}
    np.testing.assert_allclose(link6[".position"]["keys"][12]["value"], hsr.fk(Q[12])[:3, 3],
                               atol=1e-9)

    # a later show() pauses the animation (controls kept) so the new pose stays visible
    viewer.show(Q_B)
    assert animation_of(viewer.scene())["options"]["play"] is False


def test_trajectory_without_poses_follows_the_tool_and_skips_nan_rows(viewer, hsr):
    Q = quintic(Q_B, Q_A, 6)
    Q[2] = np.nan
    viewer.show_trajectory(Q, play=False)
    scene = viewer.scene()
    line = positions_of(object_of(scene, f"{M}/trajectory/planned"))
    np.testing.assert_allclose(line, [hsr.fk(q)[:3, 3] for q in Q[[0, 1, 3, 4, 5]]], atol=1e-6)
    assert len(positions_of(object_of(scene, f"{M}/trajectory/achieved"))) == 5  # no NaN point
    clip = {a["path"]: a["clip"] for a in animation_of(scene)["animations"]}[f"{M}/trajectory/tool"]
    keys = {t["name"]: t for t in clip["tracks"]}[".position"]["keys"]
    assert keys[2]["value"] == keys[1]["value"]  # held through the gap
    # not playing: the arm and the tool triad wait at the first sample
    np.testing.assert_allclose(transform_of(scene, f"{M}/trajectory/tool"), hsr.fk(Q[0]), atol=1e-9)
    np.testing.assert_allclose(transform_of(scene, f"{M}/robot/visuals/link6_0"), hsr.fk(Q[0]),
                               atol=1e-9)


def test_trajectory_input_errors(viewer):
    with pytest.raises(InvalidInputError, match=r"\(N, 6\)"):
        viewer.show_trajectory(np.zeros((4, 5)))
    with pytest.raises(InvalidInputError, match="poses"):
        viewer.show_trajectory(np.zeros((4, 6)), poses=np.zeros((3, 4, 4)))


# ----------------------------------------------------------------------------- solutions
def test_solutions_side_by_side(viewer, hsr):
    qs = [Q_A, Q_B, quintic(Q_A, Q_B, 3)[1]]
    T = hsr.fk(Q_A)
    viewer.show_solutions(qs, T, spacing=2.0)
    scene = viewer.scene()
    paths = viewer.scene_paths()
    for k in range(3):
        visuals = [p for p in paths if p.startswith(f"{M}/solutions/{k}/robot/visuals/")]
        assert len(visuals) == 13
        offset = transform_of(scene, f"{M}/solutions/{k}")[:3, 3]
        np.testing.assert_allclose(offset, [0.0, 2.0 * (k - 1), 0.0])
        # the instance's link6 is at FK of its q, shifted by the instance offset
        T6 = transform_of(scene, f"{M}/solutions/{k}/robot/visuals/link6_0")
        np.testing.assert_allclose(T6, hsr.fk(qs[k]), atol=1e-9)
    assert last_property(scene, f"{M}/robot", "visible") is False
    # show() brings the single arm back and removes the instances
    viewer.show(Q_A)
    assert not [p for p in viewer.scene_paths() if "/solutions/" in p]
    assert last_property(viewer.scene(), f"{M}/robot", "visible") is True


def test_solutions_cycled_as_a_looping_animation(viewer, hsr):
    viewer.show_solutions([Q_A, Q_B], layout="cycle", period=2.0)
    anim = animation_of(viewer.scene())
    assert anim["options"]["repetitions"] == float("inf")
    clip = {a["path"]: a["clip"] for a in anim["animations"]}[f"{M}/robot/visuals/link6_0"]
    keys = {t["name"]: t for t in clip["tracks"]}[".position"]["keys"]
    assert [round(k["time"], 3) for k in keys] == [0.0, 1.999, 2.0, 3.999]
    np.testing.assert_allclose(keys[2]["value"], hsr.fk(Q_B)[:3, 3], atol=1e-9)
    with pytest.raises(InvalidInputError, match="layout"):
        viewer.show_solutions([Q_A], layout="grid")


def test_solutions_accept_ik_results(viewer, hsr):
    T = hsr.fk(Q_A)
    sols = hsr.ik_all(T)
    assert sols, "the solver found no solution for a pose made by FK"
    viewer.show_solutions(sols, T)
    assert f"{M}/solutions/{len(sols) - 1}/robot/visuals/link6_0" in viewer.scene_paths()
    viewer.show(Q_A)


# ----------------------------------------------------------------------------- skeleton
def test_missing_mesh_warns_and_draws_a_skeleton(skeleton_urdf, server):
    arm = offsetik.Arm.from_urdf(skeleton_urdf)
    with pytest.warns(viewer_mod.MeshNotFoundWarning,
                      match=r"link2: package://ghost_pkg/meshes/link2\.stl"):
        v = Viewer(arm, server=server)
    try:
        paths = set(v.scene_paths())
        visuals = {p.rsplit("/", 1)[1] for p in paths if p.startswith(f"{M}/robot/visuals/")}
        assert "link3_0" in visuals  # the box is still drawn
        assert not any(n.startswith("link2") for n in visuals)  # the missing mesh is not
        for j in arm.joint_names:
            assert f"skeleton_joint_{j}" in visuals
            assert f"skeleton_link_{j}" in visuals  # the segment ending at joint j
        q = arm.random_q(rng=7)
        v.show(q)
        tool_point = transform_of(v.scene(), f"{M}/robot/visuals/skeleton_tool_point")
        np.testing.assert_allclose(tool_point[:3, 3], arm.fk(q)[:3, 3], atol=1e-9)
        v.show_trajectory(arm.random_q(4, rng=8))  # the skeleton animates like any visual
        clips = {a["path"] for a in animation_of(v.scene())["animations"]}
        assert f"{M}/robot/visuals/skeleton_tool_point" in clips
    finally:
        v.close()
    assert server.running  # a viewer given a server leaves it running


def test_arm_without_visuals_gets_a_skeleton_silently(server):
    arm = offsetik.Arm.from_urdf(ODD_FRAMES_URDF)  # no visuals, locked fingers, offset base
    with Viewer(arm, server=server) as v:  # filterwarnings=error: any warning fails here
        visuals = [p for p in v.scene_paths() if p.startswith(f"{M}/robot/visuals/")]
        assert sum("skeleton_joint_" in p for p in visuals) == 6
        q = arm.random_q(rng=3)
        v.show(q)
        T_tool = transform_of(v.scene(), f"{M}/robot/visuals/skeleton_tool_point")
        # the scene is in the URDF root's frame; fk is in the base frame (here the root too)
        np.testing.assert_allclose(T_tool[:3, 3], arm.fk(q)[:3, 3], atol=1e-9)


def test_a_tip_named_like_a_joint_is_drawn(write_urdf, server):
    """Issue 22 (Unitree Z1): a link and a joint of the same name (``gripperStator``) made
    the viewer's frame lookup ambiguous ("Several frames match the filter")."""
    text = serial_urdf(["revolute"] * 6).replace('name="tool0_joint"', 'name="tool0"')
    arm = offsetik.Arm.from_urdf(write_urdf(text), tip="tool0")
    with Viewer(arm, server=server) as v:
        q = arm.random_q(rng=4)
        v.show(q)
        v.show_target(arm.fk(q), name="tool")
        T = transform_of(v.scene(), f"{M}/targets/tool")
        np.testing.assert_allclose(T, arm.fk(q), atol=1e-12)  # the root is the base here
        tool = transform_of(v.scene(), f"{M}/robot/visuals/skeleton_tool_point")
        np.testing.assert_allclose(tool[:3, 3], arm.fk(q)[:3, 3], atol=1e-9)


def test_a_collada_mesh_is_sent_as_ros_draws_it(tmp_path):
    """The text sent to the page for a .dae (the page's loader follows it; tests/test_browser.py
    checks what it draws): up axis Y_UP (not turned), unit 1 with the file's unit returned,
    one primitive per geometry and one geometry per instance."""
    from test_browser import _box_dae

    mesh = tmp_path / "box.dae"
    _box_dae(mesh, 0.001, "Z_UP")
    text, unit = viewer_mod.collada_for_meshcat(mesh)
    assert unit == 0.001
    root = ET.fromstring(text)
    ns = {"c": "http://www.collada.org/2005/11/COLLADASchema"}
    assert root.find("c:asset/c:up_axis", ns).text == "Y_UP"
    assert root.find("c:asset/c:unit", ns).get("meter") == "1"
    geoms = root.findall(".//c:library_geometries/c:geometry", ns)
    assert len(geoms) == 4  # 2 instances x 2 materials
    assert all(len(g.findall("c:mesh/c:triangles", ns)) == 1 for g in geoms)
    urls = [i.get("url") for i in root.iter("{%s}instance_geometry" % ns["c"])]
    assert sorted(urls) == sorted("#" + g.get("id") for g in geoms)
    for g in geoms:  # each part's inputs name its own sources
        ids = {e.get("id") for e in g.iter() if e.get("id")}
        refs = {e.get("source")[1:] for e in g.iter() if e.get("source")}
        assert refs <= ids, (refs, ids)


# ----------------------------------------------------------------------------- servers
def test_connect_to_a_running_server_by_zmq_url(hsr, server):
    with Viewer(hsr, zmq_url=server.zmq_url) as v:
        assert v.url == server.web_url
        assert f"{M}/robot/visuals/link1_0" in v.scene_paths()
    assert server.running


def test_a_silent_zmq_url_raises_quickly(hsr):
    t0 = time.monotonic()
    with pytest.raises(ViewerError, match="no meshcat server answers"):
        Viewer(hsr, zmq_url=f"tcp://127.0.0.1:{free_port()}", timeout=0.5)
    assert time.monotonic() - t0 < 5


def test_own_server_serves_the_page_and_stops_on_close(hsr):
    port = free_port()
    v = Viewer(hsr, web_port=port)
    try:
        assert v.url == f"http://127.0.0.1:{port}/static/"
        with urllib.request.urlopen(v.url, timeout=10) as page:
            assert b"MeshCat.Viewer" in page.read()
        assert v.server.running
    finally:
        v.close()
    assert not v.server.running


def test_busy_port_is_reported(server):
    busy = int(server.web_url.rsplit(":", 1)[1].split("/")[0])
    with pytest.raises(ViewerError, match=f"port {busy}"):
        viewer_mod.start_server(web_port=busy, timeout=20)


# ----------------------------------------------------------------------------- files
def test_load_trajectory_reads_npz_keys(tmp_path, hsr):
    Q = quintic(Q_A, Q_B, 5)
    poses = np.array([hsr.fk(q) for q in Q])
    path = tmp_path / "result.npz"
    np.savez(path, q=Q, poses=poses, success=np.array([1, 1, 0, 1, 1], dtype=bool),
             reasons=np.array(["converged"] * 5))
    q, p, s = viewer_mod.load_trajectory(path)
    np.testing.assert_array_equal(q, Q)
    np.testing.assert_array_equal(p, poses)
    assert s.tolist() == [True, True, False, True, True]
    np.savez(tmp_path / "bad.npz", poses=poses)
    with pytest.raises(InvalidInputError, match="has no 'q' array"):
        viewer_mod.load_trajectory(tmp_path / "bad.npz")
    with pytest.raises(InvalidInputError, match="not found"):
        viewer_mod.load_trajectory(tmp_path / "missing.npz")


def test_load_trajectory_reads_a_saved_trajectory_result(tmp_path, hsr):
    from offsetik import trajectory
    from offsetik import paths

    start = hsr.fk(np.radians([0.0, 90.0, 0.0, 0.0, -90.0, 0.0]))
    result = trajectory.track(hsr, paths.rectangle(start, 0.1, 0.1, 4, plane="yz"))
    saved = result.save(tmp_path / "rect.npz")
    q, p, s = viewer_mod.load_trajectory(saved)
    np.testing.assert_array_equal(q, result.q)
    np.testing.assert_array_equal(p, result.poses)
    np.testing.assert_array_equal(s, result.success)
    q2, _, _ = viewer_mod.load_trajectory(result)  # the object itself works too
    np.testing.assert_array_equal(q2, result.q)


def test_view_trajectory_draws_into_a_given_viewer(viewer, hsr, tmp_path):
    Q = quintic(Q_B, Q_A, 8)
    path = tmp_path / "q.npz"
    np.savez(path, q=Q)
    assert viewer_mod.view_trajectory(hsr, path, viewer=viewer, fps=5) is viewer
    clips = animation_of(viewer.scene())["animations"]
    assert clips[0]["clip"]["fps"] == 5
    assert len(clips[0]["clip"]["tracks"][0]["keys"]) == 8


# ----------------------------------------------------------------------------- CLI
def test_cli_view_once_draws_then_exits_without_a_dead_url(capsys, tmp_path, hsr):
    """--once stops its server on exit: printing the page's URL would leave a dead link."""
    from offsetik.cli import main

    Q = quintic(Q_B, Q_A, 10)
    np.savez(tmp_path / "r.npz", q=Q, poses=np.array([hsr.fk(q) for q in Q]),
             success=np.ones(10, dtype=bool))
    port = free_port()
    rc = main(["view", "hsr_br606", "--trajectory", str(tmp_path / "r.npz"), "--once",
               "--port", str(port)])
    out, err = capsys.readouterr()
    assert rc == 0, err
    assert "http" not in out and "http" not in err
    assert "trajectory: 10 points, 10 solved" in err
    assert "--once stops the server" in err
    with pytest.raises(OSError):  # and indeed nothing serves there any more
        urllib.request.urlopen(f"http://127.0.0.1:{port}/static/", timeout=5)


def test_cli_view_pose_all(capsys, monkeypatch):
    from offsetik.cli import main

    monkeypatch.setenv("OFFSETIK_VIEW_ONCE", "1")
    rc = main(["view", "hsr_br606", "--pose", "0.63", "-0.31", "0.6", "180", "0", "0",
               "--deg", "--all", "--port", str(free_port())])
    out, err = capsys.readouterr()
    assert rc == 0, err
    assert "http" not in out  # --once (from the environment): no dead URL
    assert "IK solution(s)" in err or "no solver" in err


def test_cli_view_usage_errors(capsys):
    from offsetik.cli import main

    assert main(["view", "hsr_br606", "--all", "--once", "--port", str(free_port())]) == 1
    assert "--all needs --pose" in capsys.readouterr().err
    assert main(["view", "hsr_br606", "--trajectory", "no/such/file.npz", "--once",
                 "--port", str(free_port())]) == 1
    assert "trajectory file not found" in capsys.readouterr().err


def test_cli_view_draws_on_a_given_server_and_returns(capsys, server, hsr):
    from offsetik.cli import main

    rc = main(["view", "hsr_br606", "--zmq-url", server.zmq_url, "--q", "20", "80", "-30", "10",
               "40", "0", "--deg"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    assert out.splitlines() == [server.web_url]
    window = viewer_mod._make_window(server.zmq_url, server.web_url, 5.0)
    try:
        scene = viewer_mod._scene_commands(window)  # what the command left on the server
    finally:
        window.close()
    q = np.radians([20, 80, -30, 10, 40, 0])
    assert_transforms_close(transform_of(scene, f"{M}/robot/visuals/link6_0"), hsr.fk(q),
                            pos_tol=1e-9, rot_tol=1e-9, what="scene left on the server")
    assert_transforms_close(transform_of(scene, f"{M}/targets/tool"), hsr.fk(q),
                            pos_tol=1e-9, rot_tol=1e-9, what="tool triad")
    assert main(["view", "hsr_br606", "--zmq-url", server.zmq_url, "--port", "7000"]) == 1
    assert "--port" in capsys.readouterr().err


def test_pose_from_xyzrpy_is_rz_ry_rx():
    from offsetik.commands.view import pose_from_xyzrpy

    def rot(axis, a):
        c, s = np.cos(a), np.sin(a)
        i, j = [(1, 2), (2, 0), (0, 1)][axis]
        R = np.eye(3)
        R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
        return R

    T = pose_from_xyzrpy([0.1, -0.2, 0.3, 0.4, -1.1, 2.5])
    np.testing.assert_allclose(T[:3, :3], rot(2, 2.5) @ rot(1, -1.1) @ rot(0, 0.4), atol=1e-15)
    np.testing.assert_array_equal(T[:3, 3], [0.1, -0.2, 0.3])
    np.testing.assert_allclose(pose_from_xyzrpy([0, 0, 0, 90, 0, 0], degrees=True)[:3, :3],
                               rot(0, np.pi / 2), atol=1e-15)


def test_cli_view_serves_until_terminated():
    """The command keeps serving (page reachable) until stopped, then leaves no server."""
    port = free_port()
    env = dict(os.environ)
    env.pop("OFFSETIK_VIEW_ONCE", None)
    proc = subprocess.Popen([sys.executable, "-m", "offsetik", "view", "hsr_br606", "--port",
                             str(port)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env)
    try:
        url = proc.stdout.readline().strip()  # printed as soon as the server serves
        assert url == f"http://127.0.0.1:{port}/static/"
        deadline = time.monotonic() + 30
        while "serving the scene" not in proc.stderr.readline():
            assert proc.poll() is None and time.monotonic() < deadline, "view did not start"
        with urllib.request.urlopen(url, timeout=10) as page:
            assert page.status == 200
        assert proc.poll() is None  # still serving
        server_pids = _children(proc.pid)
        assert server_pids, "no server subprocess"
        proc.terminate()
        assert proc.wait(timeout=15) == 0
        time.sleep(0.3)
        for pid in server_pids:
            assert not _alive(pid), f"server {pid} outlived `offsetik view`"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
        proc.stdout.close()
        proc.stderr.close()


def _children(pid: int) -> list[str]:
    """Pids whose parent is ``pid`` (from /proc)."""
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if fields[1] == str(pid):
                out.append(entry)
    return out


def _alive(pid: str) -> bool:
    try:
        with open(f"/proc/{pid}/status") as f:
            return "zombie" not in f.read()
    except FileNotFoundError:
        return False


# ----------------------------------------------------------------------------- network exposure
def _listening_addresses(port: int) -> set[str]:
    """Local addresses the kernel reports in LISTEN state on ``port`` (/proc/net/tcp{,6})."""
    found = set()
    for name, width in (("tcp", 8), ("tcp6", 32)):
        try:
            lines = Path(f"/proc/net/{name}").read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            addr, hexport = fields[1].split(":")
            if fields[3] == "0A" and int(hexport, 16) == port:
                found.add(addr if len(addr) == width else "?")
    return found


LOOPBACK_V4 = "0100007F"  # 127.0.0.1 as /proc/net/tcp writes it
ANY_V4 = "00000000"


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux's /proc/net/tcp to see listening sockets")
def test_the_server_listens_on_loopback_only_by_default():
    """Item 11: meshcat's own server listens on 0.0.0.0 and [::]; ours on 127.0.0.1 only
    (web page and command socket), as the printed URL says."""
    web, zmq_port = free_port(), free_port()
    with viewer_mod.start_server(zmq_port=zmq_port, web_port=web, timeout=30) as srv:
        assert srv.web_url == f"http://127.0.0.1:{web}/static/"
        assert _listening_addresses(web) == {LOOPBACK_V4}
        assert _listening_addresses(zmq_port) == {LOOPBACK_V4}
        with urllib.request.urlopen(srv.web_url, timeout=10) as page:
            assert page.status == 200


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux's /proc/net/tcp to see listening sockets")
def test_another_host_exposes_the_page_deliberately_with_a_warning():
    web, zmq_port = free_port(), free_port()
    with pytest.warns(viewer_mod.ExposedServerWarning, match="served on 0.0.0.0"):
        srv = viewer_mod.start_server(host="0.0.0.0", zmq_port=zmq_port, web_port=web, timeout=30)
    with srv:
        assert _listening_addresses(web) == {ANY_V4}
        assert _listening_addresses(zmq_port) == {LOOPBACK_V4}  # drawing stays local
        assert srv.web_url == f"http://{socket.gethostname()}:{web}/static/"
        with urllib.request.urlopen(f"http://127.0.0.1:{web}/static/", timeout=10) as page:
            assert page.status == 200


def test_cli_view_host_option_reaches_the_server(monkeypatch):
    seen = {}

    def fake_start(host="127.0.0.1", web_port=None, **kw):
        seen["host"] = host
        raise viewer_mod.ViewerError("stop here")

    monkeypatch.setattr(viewer_mod, "start_server", fake_start)
    from offsetik.cli import main

    assert main(["view", "hsr_br606", "--once", "--host", "0.0.0.0"]) == 1  # every interface
    assert seen == {"host": "0.0.0.0"}
    assert main(["view", "hsr_br606", "--once"]) == 1
    assert seen == {"host": "127.0.0.1"}


# ----------------------------------------------------------------------------- scenes
def test_scene_obstacles_and_colliding_solutions_in_red(viewer, hsr):
    scene = offsetik.Scene.load(ROBOTS / "scenes" / "hsr_br606_demo.yaml")
    viewer.show_scene(scene)
    sc = viewer.scene()
    # the HSR's base is the URDF root: obstacles sit at their base-frame poses
    np.testing.assert_allclose(transform_of(sc, f"{M}/scene/table")[:3, 3], [0.95, 0, -0.125])
    assert object_of(sc, f"{M}/scene/table")["geometries"][0]["type"] == "BoxGeometry"
    # a target whose solution nearest the upright configuration hits the post
    T = hsr.fk(np.array([1.96, 2.87, 0.38, 0.28, 0.01, -2.91]))
    sols = hsr.ik_all(T)
    bad = {k for k, s in enumerate(sols) if hsr.collisions(s.q, scene)}
    assert bad and len(bad) < len(sols)
    viewer.show_solutions(sols, T, scene=scene)
    sc = viewer.scene()
    paths = viewer.scene_paths()
    for k in range(len(sols)):
        marks = [p for p in paths if p.startswith(f"{M}/solutions/{k}/collides ")]
        assert bool(marks) == (k in bad)
        if marks:
            pair = hsr.collisions(sols[k].q, scene)[0].pair
            assert marks[0] == f"{M}/solutions/{k}/collides {pair}"
        colour = object_of(sc, f"{M}/solutions/{k}/robot/visuals/link2_1")["materials"][0]["color"]
        red = (colour >> 16 > 200) and ((colour >> 8) & 0xFF) < 40  # (0.9, 0.1, 0.15), not orange
        assert red == (k in bad)
        assert f"{M}/solutions/{k}/scene/post/body" in paths
    viewer.show(Q_A)


@pytest.mark.parametrize(("method", "args", "typo", "meant"), [
    ("set_camera", (), "postion", "position"),
    ("show_target", (np.eye(4),), "scal", "scale"),
    ("show_scene", (None,), "rot", "root"),
    ("scene_paths", (), "knd", "kind"),
    ("serve_forever", (), "pol", "poll"),
])
def test_viewer_methods_name_a_misspelt_option(viewer, method, args, typo, meant):
    with pytest.raises(offsetik.UnknownOptionError, match=f"did you mean '{meant}'") as info:
        getattr(viewer, method)(*args, **{typo: 1})
    assert isinstance(info.value, TypeError) and meant in info.value.valid
