"""Capability maps (offsetik.reach): sampling, the per-voxel statistics against ``ik_all``
pose by pose, and the Dask runs on a real ``LocalCluster`` (2 worker processes on loopback,
started and stopped here): same store as a serial run byte for byte, a worker killed by its
PID mid-run, a resumed map computing only its missing chunks, a failing chunk reported by
its voxel range.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import offsetik
from offsetik import reach
from offsetik.errors import InvalidInputError, MapChunkError

from conftest import fd_jacobian

distributed = pytest.importorskip("distributed", reason="capability maps need the 'scale' extra")

#: A small map of the HSR-BR606: 4 x 3 x 4 = 48 voxels of 0.25 m, 12 orientations, 12 chunks.
BOX = np.array([[-0.6, -0.4, -0.2], [0.4, 0.35, 0.8]])
VOXEL = 0.25
K = 12
CHUNK = 4

pytestmark = [
    # Dask's own shutdown chatter, not offsetik's: a worker killed on purpose leaves its
    # nanny's pipes to be reaped after the test (ResourceWarning), and the scheduler may
    # still be closing comms when the cluster is torn down.
    pytest.mark.filterwarnings("ignore::ResourceWarning"),
    pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning"),
]


def store_files(path: Path) -> dict:
    """Every file of a store, by relative path, as bytes."""
    return {str(p.relative_to(path)): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}


def small_map(hsr, out, **kw):
    return reach.capability_map(hsr, BOX, VOXEL, K, out=out, chunk=CHUNK, **kw)


# ----------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def cluster():
    """A LocalCluster of 2 single-threaded worker processes on 127.0.0.1, and its client."""
    from distributed import Client

    c = reach.local_cluster(2)
    client = Client(c)
    try:
        yield c, client
    finally:
        client.close()
        c.close()


@pytest.fixture(scope="module")
def serial_store(hsr, tmp_path_factory):
    """The small map computed serially in this process (the reference store)."""
    out = tmp_path_factory.mktemp("serial") / "map.zarr"
    m = small_map(hsr, out, client="serial")
    assert m.complete and len(m.computed_chunks) == m.done.size == 12
    return out


def worker_counter(client, name: str) -> int:
    return sum(client.run(lambda: __import__("offsetik.mapjobs").mapjobs.LOADS[name]).values())


# ----------------------------------------------------------------------------- sampling
def test_core_import_stays_light():
    code = ("import sys, offsetik, offsetik.reach; "
            "print(sorted(m for m in ('dask', 'distributed', 'zarr') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_so3_orientations_are_rotations_spread_like_the_haar_measure():
    R = reach.so3_orientations(3000)
    assert R.shape == (3000, 3, 3)
    np.testing.assert_allclose(np.einsum("kji,kjl->kil", R, R), np.broadcast_to(np.eye(3), R.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
    # Haar: E[R] = 0 and the rotation angle has density (1 - cos t) / pi on [0, pi]
    assert np.abs(R.mean(axis=0)).max() < 0.01
    angle = np.sort(np.arccos(np.clip((np.trace(R, axis1=1, axis2=2) - 1) / 2, -1, 1)))
    cdf = (angle - np.sin(angle)) / math.pi
    ks = np.abs(cdf - (np.arange(1, angle.size + 1) - 0.5) / angle.size).max()
    assert ks < 0.01  # a random sample of 3000 has KS ~ 0.025; a low-discrepancy set is below
    np.testing.assert_array_equal(reach.so3_orientations(3000), R)  # deterministic


def test_cone_orientations_point_the_tool_within_the_cone():
    axis = np.array([1.0, 1.0, -1.0]) / math.sqrt(3)
    half = math.radians(30)
    R = reach.cone_orientations(400, axis, half)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.einsum("kji,kjl->kil", R, R), np.broadcast_to(np.eye(3), R.shape), atol=1e-12)
    ang = np.arccos(np.clip(R[:, :, 2] @ axis, -1, 1))
    assert ang.max() <= half + 1e-12 and ang.max() > 0.97 * half
    # uniform in area on the cap: half the samples within the cap of half the area
    half_area = math.acos(1 - (1 - math.cos(half)) / 2)
    assert abs((ang <= half_area).mean() - 0.5) < 0.01
    with pytest.raises(InvalidInputError, match="half-angle"):
        reach.cone_orientations(4, axis, 0.0)


def test_a_cone_map_stores_its_orientation_set(hsr, tmp_path):
    axis, half = (0.0, 0.0, -1.0), math.radians(20)
    m = reach.capability_map(hsr, np.array([[0.6, -0.2, 0.4], [0.9, 0.1, 0.7]]), 0.3, 6,
                             cone=(axis, half), out=tmp_path / "c.zarr", client="serial")
    assert m.attrs["orientation_set"] == {"method": "cone", "n": 6, "axis": [0.0, 0.0, -1.0],
                                          "half_angle": half}
    np.testing.assert_array_equal(m.orientations, reach.cone_orientations(6, axis, half))
    assert (m.orientations[:, 2, 2] <= -math.cos(half) + 1e-12).all()  # tool z within 20° of down


def test_grid_covers_the_box_in_x_slowest_order():
    g = reach.VoxelGrid.from_box(BOX, VOXEL)
    assert g.shape == (4, 3, 4) and g.size == 48
    C = g.centres()
    assert (C >= BOX[0] - VOXEL / 2 - 1e-12).all() and (C <= BOX[1] + VOXEL / 2 + 1e-12).all()
    np.testing.assert_allclose(C.mean(axis=0), BOX.mean(axis=0), atol=1e-12)
    i, j, k = 2, 1, 3
    np.testing.assert_allclose(C[(i * 3 + j) * 4 + k], np.asarray(g.origin) + VOXEL * np.array([i, j, k]))
    with pytest.raises(InvalidInputError, match="voxel size"):
        reach.VoxelGrid.from_box(BOX, -0.1)


# ----------------------------------------------------------------------------- statistics
def test_200_voxels_count_like_ik_all_pose_by_pose(hsr, tmp_path):
    """reachable / solutions per voxel equal counts made with arm.ik_all on each pose; the
    best manipulability equals max |det J| over those solutions, J by finite differences."""
    box = np.array([[0.2, -0.5, -0.1], [1.2, 0.5, 1.5]])  # 5 x 5 x 8 voxels of 0.2 m
    m = reach.capability_map(hsr, box, 0.2, 5, out=tmp_path / "m.zarr", client="serial",
                             manipulability=True)
    assert m.grid.size == 200 and m.complete
    R = m.orientations
    np.testing.assert_array_equal(R, reach.so3_orientations(5))
    reach_n = np.zeros(200, int)
    sols_n = np.zeros(200, int)
    best = np.zeros(200)
    P = m.centres()
    for v in range(200):
        for r in R:
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = r, P[v]
            sols = hsr.ik_all(T)
            reach_n[v] += bool(sols)
            sols_n[v] += len(sols)
            if v % 25 == 0:  # the finite-difference Jacobians on a subset (cost)
                for s in sols:
                    best[v] = max(best[v], abs(np.linalg.det(fd_jacobian(hsr.fk, s.q))))
    assert 20 < (reach_n > 0).sum() < 200  # the box straddles the workspace's boundary
    np.testing.assert_array_equal(m.column("reachable"), reach_n)
    np.testing.assert_array_equal(m.column("solutions"), sols_n)
    np.testing.assert_allclose(m.column("index"), reach_n / 5, rtol=1e-7)
    spr = np.where(reach_n > 0, sols_n / np.maximum(reach_n, 1), 0.0)
    np.testing.assert_allclose(m.column("solutions_per_reachable"), spr, rtol=1e-6)
    sub = np.arange(0, 200, 25)
    np.testing.assert_allclose(m.column("manipulability")[sub], best[sub], rtol=1e-5, atol=1e-7)
    assert m.attrs["robot"] == "hsr_br606" and m.attrs["offsetik_version"] == offsetik.__version__
    assert m.attrs["urdf_sha256"] == __import__("hashlib").sha256(hsr.urdf_path.read_bytes()).hexdigest()


def test_a_failing_chunk_is_reported_by_its_voxel_range(hsr, tmp_path, monkeypatch):
    from offsetik import mapjobs

    real = mapjobs.solve_voxels

    def flaky(arm, R, P, *a):
        if np.allclose(P[0], reach.VoxelGrid.from_box(BOX, VOXEL).centres([8])[0]):
            raise ValueError("boom")
        return real(arm, R, P, *a)

    monkeypatch.setattr(mapjobs, "solve_voxels", flaky)
    with pytest.raises(MapChunkError, match=r"voxels 8\.\.11 failed: ValueError: boom"):
        small_map(hsr, tmp_path / "m.zarr", client="serial")
    m = reach.load_map(tmp_path / "m.zarr")  # the chunks before it are kept
    assert m.done.tolist() == [True, True] + [False] * 10


def test_store_mismatch_and_existing_store_are_refused(hsr, tmp_path, serial_store):
    with pytest.raises(InvalidInputError, match="exists: pass resume=True"):
        small_map(hsr, serial_store, client="serial")
    with pytest.raises(InvalidInputError, match="differs in orientation_set"):
        reach.capability_map(hsr, BOX, VOXEL, K + 1, out=serial_store, chunk=CHUNK, resume=True,
                             client="serial")
    (tmp_path / "x").mkdir()
    with pytest.raises(InvalidInputError, match="is not a Zarr store"):
        reach.load_map(tmp_path / "x")
    import zarr

    zarr.open_group(str(tmp_path / "g.zarr"), mode="w").attrs.update({"format": "other"})
    with pytest.raises(InvalidInputError, match="not an offsetik capability map"):
        reach.load_map(tmp_path / "g.zarr")


# ----------------------------------------------------------------------------- on Dask
def test_dask_map_equals_the_serial_map_byte_for_byte(hsr, tmp_path, cluster, serial_store):
    _, client = cluster
    out = tmp_path / "dask.zarr"
    seen = []
    m = small_map(hsr, out, client=client, progress=lambda d, t: seen.append((d, t)))
    assert m.complete and seen[-1] == (12, 12) and seen[0] == (0, 12)
    assert store_files(out) == store_files(serial_store)
    # each worker loaded the arm once (by the plugin), not once per chunk
    loads = client.run(lambda: __import__("offsetik.mapjobs").mapjobs.LOADS["count"])
    assert sorted(loads.values()) == [1, 1]


def test_resume_after_an_interrupted_run_computes_only_the_missing_chunks(
        hsr, tmp_path, cluster, serial_store, capsys):
    c, client = cluster
    out = tmp_path / "m.zarr"
    first = small_map(hsr, out, client=client, max_chunks=5)  # stopped after 5 chunks
    assert not first.complete and first.done.sum() == 5
    before = worker_counter(client, "blocks")
    from offsetik.cli import main

    rc = main(["reach", "hsr_br606", "--voxel", str(VOXEL), "--orientations", str(K),
               "--box", *map(str, BOX.ravel()), "--chunk", str(CHUNK), "--out", str(out),
               "--scheduler", c.scheduler_address, "--resume", "--json", "--no-progress"])
    summary = json.loads(capsys.readouterr().out)
    assert rc == 0 and summary["complete"] and summary["computed_chunks"] == 7
    assert worker_counter(client, "blocks") - before == 7  # the workers computed 7 chunks
    m = reach.load_map(out)
    assert m.complete
    assert store_files(out) == store_files(serial_store)


def test_a_worker_killed_mid_run_loses_nothing(hsr, tmp_path, cluster, serial_store):
    _, client = cluster
    killed = []

    def kill_one(done, total):
        if done >= 1 and not killed:
            busy = {w: ts for w, ts in client.processing().items() if ts}
            pids = client.run(os.getpid, workers=list(busy)[:1])
            (addr, pid), = pids.items()
            os.kill(pid, signal.SIGKILL)
            killed.append((addr, pid, done))

    out = tmp_path / "killed.zarr"
    m = small_map(hsr, out, client=client, progress=kill_one)
    assert killed and killed[0][2] < 12, "the kill happened mid-run"
    assert m.complete
    assert store_files(out) == store_files(serial_store)
    with pytest.raises(OSError):
        os.kill(killed[0][1], 0)  # that process is gone
    deadline = time.monotonic() + 60
    while len(client.scheduler_info()["workers"]) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)  # the nanny restarts the worker


def test_a_chunk_raising_on_a_worker_names_its_voxels(hsr, tmp_path, cluster):
    _, client = cluster
    bad = reach.VoxelGrid((math.nan, 0.0, 0.0), 0.3, (2, 2, 2))  # poses with NaN positions
    with pytest.raises(MapChunkError, match=r"voxels (0\.\.3|4\.\.7) failed: InvalidInputError: .*NaN"):
        reach.capability_map(hsr, bad, orientations=3, out=tmp_path / "bad.zarr", chunk=4,
                             client=client, retries=0)


# ----------------------------------------------------------------------------- slice plot
def test_slice_png_colours_the_reachability_index(hsr, tmp_path, serial_store):
    import matplotlib.image

    m = reach.load_map(serial_store)
    png = reach.plot_slice(m, tmp_path / "slice.png", z=0.3)
    img = matplotlib.image.imread(png)
    assert img.shape[:2] == (600, 720)
    # the viridis colours of the slice's largest and smallest index are in the picture
    import matplotlib

    k = int(round((0.3 - m.grid.origin[2]) / m.grid.voxel))
    layer = m.volume("index")[:, :, k]
    rgb = img[..., :3].reshape(-1, 3)
    for value in (layer.max(), layer.min()):
        colour = np.array(matplotlib.colormaps["viridis"](float(value))[:3])
        assert np.abs(rgb - colour).max(axis=1).min() < 0.02, value


# ----------------------------------------------------------------------------- viewer
def test_view_map_draws_reachable_voxels_coloured_by_index_with_a_legend(hsr, server, serial_store, capsys):
    import matplotlib

    from offsetik.cli import main
    from offsetik.viewer import MAP_LEGEND_BINS, _make_window, _scene_commands

    rc = main(["view", "hsr_br606", "--zmq-url", server.zmq_url, "--map", str(serial_store)])
    out, err = capsys.readouterr()
    assert rc == 0, err
    m = reach.load_map(serial_store)
    index = m.column("index")
    n = int((index > 0).sum())
    assert f"map: {n} reachable voxels of 48" in err and 0 < n < 48
    window = _make_window(server.zmq_url, server.web_url, 5.0)
    try:
        scene = _scene_commands(window)
    finally:
        window.close()
    M = "/meshcat/offsetik/map"
    obj = [c["object"] for c in scene if c["type"] == "set_object" and c["path"] == f"{M}/voxels"][-1]
    attrs = obj["geometries"][0]["data"]["attributes"]
    P = np.frombuffer(attrs["position"]["array"].data, np.float32).reshape(-1, 3)
    C = np.frombuffer(attrs["color"]["array"].data, np.float32).reshape(-1, 3)
    np.testing.assert_allclose(P, m.centres()[index > 0], atol=1e-6)
    want = np.array([matplotlib.colormaps["viridis"](v)[:3] for v in index[index > 0]])
    np.testing.assert_allclose(C, want, atol=0.02)
    legend = {c["path"] for c in scene if c["type"] == "set_object" and c["path"].startswith(f"{M}/legend/bin")}
    assert len(legend) == MAP_LEGEND_BINS
    assert any(c["type"] == "set_object" and c["path"] == f"{M}/legend/labels" for c in scene)


def _screen(points, camera, target):
    """Where ``points`` (N, 3) appear to a camera at ``camera`` looking at ``target`` with z up:
    (N, 2) of (right, up) over depth, the tangents of the angles off the view axis."""
    f = (target - camera) / np.linalg.norm(target - camera)
    r = np.cross(f, [0.0, 0.0, 1.0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    v = np.asarray(points) - camera
    depth = v @ f
    assert (depth > 0).all(), "a point is behind the camera"
    return np.column_stack([(v @ r) / depth, (v @ u) / depth])


def _box_corners(size, T):
    h = 0.5 * np.asarray(size, float)
    c = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
    return c @ T[:3, :3].T + T[:3, 3]


def test_view_map_legend_stands_beside_the_map_not_in_front_of_it(hsr, server, serial_store, capsys):
    """Issue 22: seen from the default camera, every point of the legend (its boxes and its
    labelled board) is right of every voxel of the map, and both are in view (a 4:3 page,
    meshcat's 75° camera).  The camera is read from the scene (its position, and the scene's
    shift that puts the point it looks at at meshcat's origin)."""
    from offsetik.cli import main
    from offsetik.viewer import _make_window, _scene_commands

    assert main(["view", "hsr_br606", "--zmq-url", server.zmq_url, "--map", str(serial_store)]) == 0
    capsys.readouterr()
    window = _make_window(server.zmq_url, server.web_url, 5.0)
    try:
        scene = _scene_commands(window)
    finally:
        window.close()

    def last(kind, path, key):
        return [c[key] for c in scene if c["type"] == kind and c["path"] == path][-1]

    def transform(path):
        hits = [c["matrix"] for c in scene if c["type"] == "set_transform" and c["path"] == path]
        return np.array(hits[-1], float).reshape(4, 4).T if hits else np.eye(4)

    shift = transform("/meshcat")
    target = -shift[:3, 3]
    local = last("set_property", "/Cameras/default/rotated/<object>", "value")
    camera = target + np.array([local[0], -local[2], local[1]])  # meshcat's Y-up camera frame
    M = "/meshcat/offsetik/map"
    m = reach.load_map(serial_store)
    keep = m.column("index") > 0
    half = 0.5 * m.grid.voxel
    cubes = np.vstack([m.centres()[keep] + [sx * half, sy * half, sz * half]
                       for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    base = transform(M)
    cubes = cubes @ base[:3, :3].T + base[:3, 3]
    parts = [p for p in {c["path"] for c in scene if c["type"] == "set_object"}
             if p.startswith(f"{M}/legend/")]
    assert len(parts) == 11  # ten boxes and the labels
    legend = []
    for path in parts:
        geo = last("set_object", path, "object")["geometries"][0]
        size = (geo["width"], geo["height"], geo["depth"])
        legend.append(_box_corners(size, base @ transform(f"{M}/legend") @ transform(path)))
    legend = np.vstack(legend)
    s_map, s_legend = _screen(cubes, camera, target), _screen(legend, camera, target)
    assert s_legend[:, 0].min() > s_map[:, 0].max(), (s_legend[:, 0].min(), s_map[:, 0].max())
    tan_v = math.tan(math.radians(37.5))
    for s in (s_map, s_legend):
        assert np.abs(s[:, 1]).max() < tan_v and np.abs(s[:, 0]).max() < 4 / 3 * tan_v


def test_cli_map_usage_errors(capsys, serial_store):
    from offsetik.cli import main

    assert main(["reach", "hsr_br606", "--voxel", "0.3"]) == 1
    assert "--voxel needs --out MAP.zarr" in capsys.readouterr().err
    assert main(["reach", "hsr_br606", "--voxel", "0.3", "--out", str(serial_store),
                 "--scheduler", "serial"]) == 1
    assert "exists: pass resume=True (--resume)" in capsys.readouterr().err
    assert main(["reach", "hsr_br606", "--voxel", "0.3", "--out", "x.zarr", "--scheduler", "serial",
                 "--workers", "2"]) == 1
    assert "cannot be used with --scheduler" in capsys.readouterr().err


# ----------------------------------------------------------------------------- with a scene
DEMO_SCENE = Path(__file__).resolve().parent.parent / "robots" / "scenes" / "hsr_br606_demo.yaml"


def recount(arm, centres, rotations, scene, margin=0.0):
    """Per voxel (or point): orientations with a free solution, free solutions, all solutions;
    each solution of arm.ik_all (no scene) checked on its own with arm.collides."""
    n = len(centres)
    reach_free, free, every = np.zeros(n, int), np.zeros(n, int), np.zeros(n, int)
    for v in range(n):
        for r in rotations:
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = r, centres[v]
            sols = arm.ik_all(T)
            ok = sum(not arm.collides(s.q, scene, margin) for s in sols)
            reach_free[v] += ok > 0
            free[v] += ok
            every[v] += len(sols)
    return reach_free, free, every


@pytest.fixture(scope="module")
def scene_store(hsr, tmp_path_factory):
    """The small map of the HSR-BR606 in its demo cell, computed serially."""
    out = tmp_path_factory.mktemp("scene") / "map.zarr"
    m = small_map(hsr, out, client="serial", scene=offsetik.Scene.load(DEMO_SCENE))
    assert m.complete
    return out


def test_a_scene_map_counts_only_the_collision_free_solutions(hsr, scene_store, serial_store):
    """Each voxel's counts equal a pose-by-pose recount of arm.ik_all's solutions that
    arm.collides calls free; they never exceed the map without the scene, and the demo cell
    takes solutions away from some voxels."""
    m, plain = reach.load_map(scene_store), reach.load_map(serial_store)
    scene = offsetik.Scene.load(DEMO_SCENE)
    reach_free, free, every = recount(hsr, m.centres(), m.orientations, scene)
    np.testing.assert_array_equal(m.column("reachable"), reach_free)
    np.testing.assert_array_equal(m.column("solutions"), free)
    np.testing.assert_array_equal(plain.column("solutions"), every)
    assert (free <= every).all() and (m.column("index") <= plain.column("index")).all()
    assert (free < every).sum() >= 3, "the table and the post take solutions away"
    assert (m.column("reachable") < plain.column("reachable")).any()
    assert m.attrs["scene_sha256"] == scene.sha256() and m.attrs["scene_obstacles"] == ["table", "post"]
    assert m.attrs["collision_margin"] == 0.0
    assert plain.attrs["scene_sha256"] is None


def test_a_scene_map_on_dask_equals_the_serial_one_and_ships_the_scene_once(
        hsr, tmp_path, cluster, scene_store):
    _, client = cluster
    loads = client.run(lambda: __import__("offsetik.mapjobs").mapjobs.LOADS["count"])
    out = tmp_path / "dask.zarr"
    m = small_map(hsr, out, client=client, scene=offsetik.Scene.load(DEMO_SCENE))
    assert m.complete
    assert store_files(out) == store_files(scene_store)
    after = client.run(lambda: __import__("offsetik.mapjobs").mapjobs.LOADS["count"])
    # one load of the job (arm + scene) per worker, by the plugin, not one per chunk
    assert all(after[w] - loads.get(w, 0) == 1 for w in after)
    sha = offsetik.Scene.load(DEMO_SCENE).sha256()
    held = client.run(lambda: [job[2].sha256() for job in
                               __import__("offsetik.mapjobs").mapjobs.JOBS.values() if job[2] is not None])
    assert all(v == [sha] for v in held.values())


def test_resume_with_another_scene_or_margin_is_refused(hsr, tmp_path, scene_store, serial_store, capsys):
    from offsetik import MapMismatchError, Scene

    demo = Scene.load(DEMO_SCENE)
    moved = Scene().add_box("table", [0.8, 1.2, 0.05], {"xyz": [0.95, 0.0, -0.125]}) \
        .add_cylinder("post", 0.06, 1.2, {"xyz": [0.55, -0.45, 0.4501]})
    cases = [(scene_store, None, 0.0, "scene_sha256"), (scene_store, moved, 0.0, "scene_sha256"),
             (scene_store, demo, 0.01, "collision_margin"), (serial_store, demo, 0.0, "scene_sha256")]
    for store, scene, margin, key in cases:
        with pytest.raises(MapMismatchError, match=f"differs in {key}") as err:
            small_map(hsr, store, client="serial", resume=True, scene=scene, margin=margin)
        assert err.value.differs == (key,) and isinstance(err.value, InvalidInputError)
    # the same obstacles, renamed and in another order, are the same scene
    same = Scene().add_cylinder("pillar", 0.06, 1.2, {"xyz": [0.55, -0.45, 0.45]}) \
        .add_box("bench", [0.8, 1.2, 0.05], {"xyz": [0.95, 0.0, -0.125], "rpy": [0, 0, 0]})
    m = small_map(hsr, scene_store, client="serial", resume=True, scene=same)
    assert m.complete and m.computed_chunks == ()
    with pytest.raises(InvalidInputError, match="needs scene="):
        small_map(hsr, tmp_path / "x.zarr", client="serial", margin=0.01)
    # a store written before maps had scenes has no scene attributes: it was made without one
    import shutil

    import zarr

    old = tmp_path / "old.zarr"
    shutil.copytree(serial_store, old)
    attrs = zarr.open_group(str(old), mode="a").attrs
    for k in ("scene_sha256", "scene_obstacles", "collision_margin"):
        del attrs[k]
    assert small_map(hsr, old, client="serial", resume=True).computed_chunks == ()
    with pytest.raises(MapMismatchError, match="differs in scene_sha256"):
        small_map(hsr, old, client="serial", resume=True, scene=demo)
    from offsetik.cli import main

    other = tmp_path / "other.yaml"
    other.write_text("obstacles:\n  - {name: ball, sphere: 0.2, pose: {xyz: [0.5, 0, 0.5]}}\n")
    rc = main(["reach", "hsr_br606", "--voxel", str(VOXEL), "--orientations", str(K),
               "--box", *map(str, BOX.ravel()), "--chunk", str(CHUNK), "--out", str(scene_store),
               "--scheduler", "serial", "--resume", "--scene", str(other), "--no-progress"])
    assert rc == 1 and "differs in scene_sha256" in capsys.readouterr().err


def test_a_ur5_self_collision_map_uses_the_srdf_on_the_workers(ur5, tmp_path):
    """An empty scene: self-collisions only.  The job's arm is loaded from the shipped URDF
    and SRDF; the counts equal the client arm's recount, which differs from an arm without
    the SRDF (more pairs)."""
    box = np.array([[-0.4, -0.4, -0.2], [0.4, 0.4, 0.6]])  # 2 x 2 x 2 voxels of 0.4 m
    m = reach.capability_map(ur5, box, 0.4, 6, out=tmp_path / "u.zarr", client="serial",
                             scene=offsetik.Scene())
    _, free, every = recount(ur5, m.centres(), m.orientations, offsetik.Scene())
    np.testing.assert_array_equal(m.column("solutions"), free)
    assert (free < every).any()
    bare = offsetik.Arm.from_urdf(ur5.urdf_path, tip=ur5.tip, base=ur5.base)
    _, free_bare, _ = recount(bare, m.centres(), m.orientations, offsetik.Scene())
    assert (free_bare != free).any()


def test_reach_grid_with_a_scene_counts_the_free_solutions(hsr, tmp_path, capsys):
    from offsetik.cli import main

    args = ["reach", "hsr_br606", "--grid", "5", "--no-progress"]
    counts = {}
    for name, extra in [("plain", []), ("scene", ["--scene", str(DEMO_SCENE)]),
                        ("margin", ["--scene", str(DEMO_SCENE), "--collision-margin", "0.05"])]:
        out = tmp_path / f"{name}.npz"
        assert main(args + extra + ["--out", str(out)]) == 0
        text = capsys.readouterr().out
        with np.load(out) as d:
            counts[name], pts, R = d["counts"], d["points"], d["rotations"]
            sha = str(d["scene_sha256"])
        assert ("collision-free solutions only" in text) == (name != "plain")
        assert sha == ("" if name == "plain" else offsetik.Scene.load(DEMO_SCENE).sha256())
    scene = offsetik.Scene.load(DEMO_SCENE)
    some = np.nonzero(counts["plain"])[0]
    for name, margin in (("scene", 0.0), ("margin", 0.05)):
        # the grid has one orientation (tool down) at every point
        _, free, every = recount(hsr, pts[some], R[some][:1], scene, margin)
        np.testing.assert_array_equal(counts[name][some], free)
        np.testing.assert_array_equal(counts["plain"][some], every)
    assert (counts["scene"] <= counts["plain"]).all() and (counts["margin"] <= counts["scene"]).all()
    assert (counts["scene"] < counts["plain"]).any()
    assert main(args + ["--collision-margin", "0.05"]) == 1
    assert "--margin needs --scene" in capsys.readouterr().err


def test_a_locked_arm_maps_the_same_on_dask_and_a_resume_with_other_locks_is_refused(
        tmp_path, cluster):
    """xarm7 with joint3 locked at 0.4 rad: the Dask workers lock it too (before, they loaded
    the URDF without the lock), so the Dask store equals the serial one byte for byte; the
    store records the lock, and resuming it with another lock value is refused."""
    from offsetik.bundled import example_robot_data_dir

    _, client = cluster
    path = example_robot_data_dir() / "robots" / "xarm_description/urdf/xarm7.urdf"
    arm = offsetik.Arm.from_urdf(path, locked={"joint3": 0.4})
    box = np.array([[0.2, -0.2, 0.2], [0.5, 0.2, 0.5]])
    serial = reach.capability_map(arm, box, 0.15, 3, out=tmp_path / "s.zarr", client="serial", chunk=3)
    dask = reach.capability_map(arm, box, 0.15, 3, out=tmp_path / "d.zarr", client=client, chunk=3)
    assert serial.complete and dask.complete and serial.stats[:, 0].sum() > 0
    assert store_files(tmp_path / "s.zarr") == store_files(tmp_path / "d.zarr")
    other = offsetik.Arm.from_urdf(path, locked={"joint3": -0.4})
    with pytest.raises(offsetik.MapMismatchError, match="locked"):
        reach.capability_map(other, box, 0.15, 3, out=tmp_path / "s.zarr", client="serial", chunk=3,
                             resume=True)
