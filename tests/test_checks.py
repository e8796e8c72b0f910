"""One input check (offsetik.checks) behind every public entry point that takes an array: each
refuses every dtype that is not real numbers — complex (with or without an imaginary part),
strings, bytes, booleans, objects, datetimes, timedeltas, structured records — with the same
named InvalidInputError, where the good input of the same shape is accepted.  A second test
lists the public callables, so that a new entry point must be classified here.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest

import offsetik
from offsetik import InvalidInputError, Scene, paths, reach
from offsetik import batch as batch_mod
from offsetik import wrist as wrist_mod

Q0 = np.array([0.1, -1.2, 1.0, 0.3, 0.5, 0.2])


def garbage(x, kind: str):
    """``x`` (a good array) with the same shape, as the garbage dtype ``kind``."""
    x = np.asarray(x, dtype=float)
    if kind == "good":
        return x
    if kind == "complex":
        return x.astype(complex)
    if kind == "complex (imaginary part)":
        return x + 1e-3j
    if kind == "str":
        return x.astype(str)
    if kind == "bytes":
        return x.astype("S32")
    if kind == "bool":
        return x != 0
    if kind == "object":
        return x.astype(object)
    if kind == "datetime":
        return np.round(x * 1e3).astype(np.int64).astype("datetime64[ms]")
    if kind == "timedelta":
        return np.round(x * 1e3).astype(np.int64).astype("timedelta64[ms]")
    if kind == "structured":
        return np.zeros(x.shape, dtype=[("v", "f8")])
    raise ValueError(kind)


KINDS = ["complex", "complex (imaginary part)", "str", "bytes", "bool", "object", "datetime",
         "timedelta", "structured"]


@pytest.fixture(scope="module")
def ctx(ur5, server):
    """The arm, a pose it reaches, a trajectory and a viewer (of the module's server)."""
    from offsetik.viewer import Viewer

    T0 = ur5.fk(Q0)
    end = T0.copy()
    end[2, 3] += 0.05
    v = Viewer(ur5, server=server)
    try:
        yield {"arm": ur5, "T0": T0, "P": np.stack([T0, T0, T0]), "Q": np.stack([Q0, Q0, Q0]),
               "viewer": v, "track": ur5.track(paths.line(T0, end, 10), Q0)}
    finally:
        v.close()


# entry point -> call(ctx, g), g turning a good array into the garbage one
ENTRY = {
    "Arm.fk": lambda c, g: c["arm"].fk(g(Q0)),
    "Arm.fk_batch": lambda c, g: c["arm"].fk_batch(g(c["Q"])),
    "Arm.jacobian": lambda c, g: c["arm"].jacobian(g(Q0)),
    "Arm.within_limits": lambda c, g: c["arm"].within_limits(g(Q0)),
    "Arm.check_q": lambda c, g: c["arm"].check_q(g(Q0)),
    "Arm.to_pinocchio": lambda c, g: c["arm"].to_pinocchio(g(Q0)),
    "Arm.ik (T)": lambda c, g: c["arm"].ik(g(c["T0"])),
    "Arm.ik (q_ref)": lambda c, g: c["arm"].ik(c["T0"], g(Q0)),
    "Arm.ik_all (T)": lambda c, g: c["arm"].ik_all(g(c["T0"])),
    "Arm.ik_all (q_ref)": lambda c, g: c["arm"].ik_all(c["T0"], g(Q0)),
    "Arm.ik_batch (poses)": lambda c, g: c["arm"].ik_batch(g(c["P"])),
    "Arm.ik_batch (q_ref)": lambda c, g: c["arm"].ik_batch(c["P"], g(Q0)),
    "Arm.ik_all_batch (poses)": lambda c, g: c["arm"].ik_all_batch(g(c["P"])),
    "Arm.ik_all_batch (q_ref)": lambda c, g: c["arm"].ik_all_batch(c["P"], g(Q0)),
    "Arm.track (poses)": lambda c, g: c["arm"].track(g(c["P"])),
    "Arm.track (q_start)": lambda c, g: c["arm"].track(c["P"], g(Q0)),
    "Arm.collides": lambda c, g: c["arm"].collides(g(Q0)),
    "Arm.collisions": lambda c, g: c["arm"].collisions(g(Q0)),
    "Arm.clearance": lambda c, g: c["arm"].clearance(g(Q0)),
    "batch.ik_batch": lambda c, g: batch_mod.ik_batch(c["arm"], g(c["P"])),
    "batch.ik_all_batch": lambda c, g: batch_mod.ik_all_batch(c["arm"], g(c["P"])),
    "batch.validate_poses": lambda c, g: batch_mod.validate_poses(g(c["P"])),
    "trajectory.track": lambda c, g: offsetik.trajectory.track(c["arm"], g(c["P"])),
    "Scene.add (size)": lambda c, g: Scene().add("b", "box", g([0.1, 0.2, 0.3])),
    "Scene.add (pose)": lambda c, g: Scene().add("b", "box", [0.1] * 3, g(np.eye(4))),
    "Scene.add_box (size)": lambda c, g: Scene().add_box("b", g([0.1, 0.2, 0.3])),
    "Scene.add_box (pose)": lambda c, g: Scene().add_box("b", [0.1] * 3, g(np.eye(4))),
    "Scene.add_sphere (radius)": lambda c, g: Scene().add_sphere("s", g(0.1)),
    "Scene.add_sphere (pose)": lambda c, g: Scene().add_sphere("s", 0.1, g(np.eye(4))),
    "Scene.add_cylinder (radius)": lambda c, g: Scene().add_cylinder("c", g(0.1), 0.5),
    "Scene.add_cylinder (pose)": lambda c, g: Scene().add_cylinder("c", 0.1, 0.5, g(np.eye(4))),
    "Scene.add_capsule (length)": lambda c, g: Scene().add_capsule("c", 0.1, g(0.5)),
    "Scene.add_capsule (pose)": lambda c, g: Scene().add_capsule("c", 0.1, 0.5, g(np.eye(4))),
    "Scene.add_mesh (pose)": lambda c, g: Scene().add_mesh("m", _stl(), g(np.eye(4))),
    "Scene.add_mesh (scale)": lambda c, g: Scene().add_mesh("m", _stl(), None, g(0.5)),
    "paths.as_poses": lambda c, g: paths.as_poses(g(c["P"])),
    "paths.line (start)": lambda c, g: paths.line(g(c["T0"]), c["T0"], 5),
    "paths.line (end)": lambda c, g: paths.line(c["T0"], g(c["T0"]), 5),
    "paths.rectangle (start)": lambda c, g: paths.rectangle(g(c["T0"]), 0.1, 0.1),
    "paths.rectangle (width)": lambda c, g: paths.rectangle(c["T0"], g(0.1), 0.1),
    "paths.arc (center)": lambda c, g: paths.arc(g(c["T0"]), 0.1, [0, 0, 1.0], 5),
    "paths.arc (radius)": lambda c, g: paths.arc(c["T0"], g(0.1), [0, 0, 1.0], 5),
    "paths.arc (orientation)": lambda c, g: paths.arc(c["T0"][:3, 3], 0.1, [0, 0, 1.0], 5,
                                                      orientation=g(np.eye(3))),
    "paths.circle (center)": lambda c, g: paths.circle(g(c["T0"][:3, 3]), 0.1, [0, 0, 1.0], 5,
                                                       orientation=np.eye(3)),
    "paths.circle (normal)": lambda c, g: paths.circle(c["T0"], 0.1, g([0, 0, 1.0]), 5),
    "paths.quintic (q_start)": lambda c, g: paths.quintic(g(Q0), Q0, 5),
    "paths.quintic (q_end)": lambda c, g: paths.quintic(Q0, g(Q0), 5),
    "paths.slerp (R0)": lambda c, g: paths.slerp(g(np.eye(3)), np.eye(3), 0.5),
    "paths.slerp (s)": lambda c, g: paths.slerp(np.eye(3), np.eye(3), g([0.2, 0.5])),
    "paths.quaternion_to_matrix": lambda c, g: paths.quaternion_to_matrix(g([1.0, 0, 0, 0])),
    "paths.matrix_to_quaternion": lambda c, g: paths.matrix_to_quaternion(g(np.eye(3))),
    "paths.poses_from_xyzq": lambda c, g: paths.poses_from_xyzq(g([[0, 0, 0, 1.0, 0, 0, 0]])),
    "paths.poses_to_xyzq": lambda c, g: paths.poses_to_xyzq(g(c["P"])),
    "paths.save_poses": lambda c, g: paths.save_poses(c["tmp"] / "p.csv", g(c["P"])),
    "reach.cone_orientations (axis)": lambda c, g: reach.cone_orientations(4, g([0, 0, -1.0])),
    "reach.cone_orientations (half_angle)": lambda c, g: reach.cone_orientations(4, (0, 0, -1), g(0.5)),
    "reach.VoxelGrid.from_box": lambda c, g: reach.VoxelGrid.from_box(g([[0, 0, 0], [1, 1, 1.0]]), 0.5),
    "reach.capability_map (region)": lambda c, g: reach.capability_map(
        c["arm"], g([[0.3, 0, 0.3], [0.4, 0.1, 0.4]]), 0.2, 2, out=c["tmp"] / "m.zarr",
        client="serial", overwrite=True),
    "reach.capability_map (orientations)": lambda c, g: reach.capability_map(
        c["arm"], [[0.3, 0, 0.3], [0.4, 0.1, 0.4]], 0.2, g(np.eye(3)[None]),
        out=c["tmp"] / "m.zarr", client="serial", overwrite=True),
    "wrist.line_distance": lambda c, g: wrist_mod.line_distance(g([0, 0, 0.0]), [1.0, 0, 0],
                                                                [0, 1.0, 0], [0, 0, 1.0]),
    "Viewer.show": lambda c, g: c["viewer"].show(g(Q0)),
    "Viewer.show_target": lambda c, g: c["viewer"].show_target(g(c["T0"])),
    "Viewer.show_solutions (qs)": lambda c, g: c["viewer"].show_solutions([g(Q0)]),
    "Viewer.show_solutions (T)": lambda c, g: c["viewer"].show_solutions([Q0], g(c["T0"])),
    "Viewer.show_trajectory (q)": lambda c, g: c["viewer"].show_trajectory(g(c["Q"])),
    "Viewer.show_trajectory (poses)": lambda c, g: c["viewer"].show_trajectory(c["Q"], g(c["P"])),
    "Viewer.set_camera": lambda c, g: c["viewer"].set_camera(g([1.0, 1.0, 1.0])),
    "view_trajectory": lambda c, g: offsetik.view_trajectory(c["arm"], g(c["Q"]), viewer=c["viewer"]),
}

# the time parameterisation's numbers (trajectory.py, timing.py: issue 21's files)
_TIMED = {
    "dt": 0.01, "velocity_scale": 0.5, "velocity": np.full(6, 1.0), "acceleration": np.full(6, 2.0),
    "jerk": np.full(6, 20.0), "tool_speed": 0.5, "tool_angular_speed": 0.5,
}
for _arg, _good in _TIMED.items():
    ENTRY[f"TrajectoryResult.timed ({_arg})"] = (
        lambda c, g, a=_arg, x=_good: c["track"].timed(c["arm"], **{a: g(x)}))
    ENTRY[f"timing.time_parameterize ({_arg})"] = (
        lambda c, g, a=_arg, x=_good: offsetik.timing.time_parameterize(c["track"], c["arm"], **{a: g(x)}))
#: the entry points that take a garbage dtype today, each failing the test below (strict):
#: the mark is to go when they are fixed (none left)
OPEN: dict = {}


def _stl():
    from offsetik.bundled import resolve_robot

    return resolve_robot("ur5")[0].parents[1] / "meshes" / "ur5" / "collision" / "base.stl"


@pytest.mark.parametrize("entry", [
    pytest.param(e, marks=pytest.mark.xfail(strict=True, reason=OPEN[e],
                                               raises=(pytest.fail.Exception, Warning)))
    if e in OPEN else e
    for e in ENTRY])
def test_every_entry_point_refuses_every_garbage_dtype(entry, ctx, tmp_path):
    c = dict(ctx, tmp=tmp_path)
    call = ENTRY[entry]
    if "capability_map" in entry:
        pytest.importorskip("zarr", reason="capability maps need the 'scale' extra")
    call(c, lambda x: garbage(x, "good"))  # the same shape, as real numbers: accepted
    for kind in KINDS:
        with pytest.raises(InvalidInputError) as err:
            call(c, lambda x, kind=kind: garbage(x, kind))
        msg = str(err.value)
        assert "\n" not in msg and len(msg) < 400, (kind, msg)


def test_the_message_is_fk_s(ur5):
    """fk_batch refuses complex input as fk does: the same error class and wording."""
    with pytest.raises(InvalidInputError, match=r"q must be 6 joint angles \(radians\) as real "
                                                r"numbers, got dtype complex128"):
        ur5.fk(Q0 + 0j)
    with pytest.raises(InvalidInputError, match=r"Q must be an \(N, 6\) array of joint angles "
                                                r"\(radians\) as real numbers, got dtype complex128"):
        ur5.fk_batch(np.stack([Q0, Q0]) + 0j)
    # integers are real numbers: six angles written as ints are the same angles
    np.testing.assert_array_equal(ur5.fk_batch(np.zeros((2, 6), int)), ur5.fk_batch(np.zeros((2, 6))))


# public callables that take no array (or take one only through another entry point above)
NO_ARRAYS = {
    "Arm.from_urdf": "a file path and link names",
    "Arm.random_q": "a count and a seed",
    "Scene.load": "a file (its values: test_collision)",
    "Scene.from_dict": "a parsed file (its values: test_collision)",
    "Scene.sha256": "no argument",
    "reach.capability_map": "listed by argument above",
    "reach.load_map": "a store path",
    "reach.local_cluster": "a count",
    "reach.plot_slice": "a map and a height",
    "reach.so3_orientations": "a count",
    "reach.workspace_box": "an arm, a count, a fraction and a seed",
    "wrist.classify_wrist": "an arm",
    "wrist.near_structure": "an arm",
    "Viewer.play": "a timed trajectory and a rate (its checks: test_timing)",
    "wrist.classify_solver": "a WristGeometry and a message",
    "Viewer.open": "no argument",
    "Viewer.show_scene": "a Scene",
    "Viewer.show_map": "a CapabilityMap",
    "Viewer.scene": "no argument",
    "Viewer.scene_paths": "a kind",
    "Viewer.serve_forever": "a poll period",
    "Viewer.close": "no argument",
    "load": "a robot name",
    "bundled_robots": "no argument",
    "load_dh_table": "a file path",
    "load_poses": "a file path (its contents: test_paths)",
    "paths.load_poses": "a file path (its contents: test_paths)",
    "save_poses": "listed as paths.save_poses",
    "view_trajectory": "listed above",
    "TrajectoryResult.summary": "no argument",
    "TrajectoryResult.save": "a file path",
    "TrajectoryResult.load": "a file path (its contents: test_trajectory)",
    "TimedTrajectory.summary": "no argument",
    "TimedTrajectory.save": "a file path",
    "TimedTrajectory.to_ros": "no argument",
    "TimedTrajectory.load": "a file path (its contents: test_timing)",
    "TimedTrajectory.from_ros": "a ROS message as a dict (its values: test_timing)",
    "TimedTrajectory.plot": "a file path and a title",
}


def _public():
    """Every public function and method of the API that could take an array."""
    names = set()
    for cls, prefix in ((offsetik.Arm, "Arm"), (Scene, "Scene"), (offsetik.Viewer, "Viewer"),
                        (offsetik.TrajectoryResult, "TrajectoryResult"),
                        (offsetik.TimedTrajectory, "TimedTrajectory")):
        for n, v in vars(cls).items():
            if not n.startswith("_") and (inspect.isfunction(v) or isinstance(v, classmethod)):
                names.add(f"{prefix}.{n}")
    from offsetik import timing

    for mod, prefix in ((paths, "paths"), (reach, "reach"), (batch_mod, "batch"), (wrist_mod, "wrist"),
                        (timing, "timing")):
        for n in mod.__all__:
            v = getattr(mod, n)
            if inspect.isfunction(v):
                names.add(f"{prefix}.{n}")
    names.add("reach.VoxelGrid.from_box")
    names.add("trajectory.track")
    for n in offsetik.__all__:
        if inspect.isfunction(getattr(offsetik, n)):
            names.add(n)
    return names


def test_every_public_callable_is_classified():
    covered = {e.split(" (")[0] for e in ENTRY} | set(NO_ARRAYS)
    missing = sorted(_public() - covered)
    assert not missing, f"classify these in ENTRY or NO_ARRAYS: {missing}"


# ----------------------------------------------------------------------------- rotations and poses
def _perturbed(rng, n: int, size: float) -> np.ndarray:
    """Random rotations (QR of Gaussian matrices, det +1) plus symmetric errors of ``size``."""
    Q = np.linalg.qr(rng.normal(size=(n, 3, 3)))[0]
    Q[np.linalg.det(Q) < 0, :, 0] *= -1.0
    E = rng.normal(size=(n, 3, 3)) * size
    return Q + 0.5 * (E + np.swapaxes(E, 1, 2)) @ Q


def _dev(R: np.ndarray) -> np.ndarray:
    return np.abs(np.swapaxes(R, 1, 2) @ R - np.eye(3)).max(axis=(1, 2))


def test_one_rotation_check_keeps_repairs_or_refuses_by_its_policy():
    """Within ``exact``: the array itself; within ``repair``: the polar factor (written here by
    SVD); beyond, or a reflection: the named error with the first bad index."""
    from offsetik.checks import RepairPolicy, check_rotations

    rng = np.random.default_rng(3)
    policy = RepairPolicy(exact=1e-9, repair=1e-4)
    clean = _perturbed(rng, 20, 1e-14)
    assert check_rotations(clean, policy, "R") is clean
    rough = _perturbed(rng, 20, 1e-6)
    assert (_dev(rough) > 1e-9).all() and (_dev(rough) < 1e-4).all()
    U, _, Vt = np.linalg.svd(rough)
    fixed = check_rotations(rough, policy, "R")
    np.testing.assert_allclose(fixed, U @ Vt, atol=1e-15)
    assert (_dev(fixed) < 1e-14).all() and fixed is not rough
    bad = rough.copy()
    bad[7] = _perturbed(rng, 1, 1e-2)[0]
    with pytest.raises(InvalidInputError, match=r"R\[7\] is not a rotation matrix .*accepted up to 0.0001"):
        check_rotations(bad, policy, lambda i: f"R[{i}]")
    mirror = clean.copy()
    mirror[2] = -mirror[2]
    with pytest.raises(InvalidInputError, match=r"R\[2\] is not a rotation matrix .*det = -1"):
        check_rotations(mirror, policy, lambda i: f"R[{i}]")


def test_a_loud_repair_warns_once_and_a_quiet_one_does_not():
    import warnings

    from offsetik.checks import RepairPolicy, check_rotations

    class Loud(UserWarning):
        pass

    rng = np.random.default_rng(4)
    policy = RepairPolicy(exact=1e-12, repair=1e-3, quiet=1e-9, warning=Loud)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_rotations(_perturbed(rng, 5, 1e-11), policy, "R")  # repaired quietly
    with pytest.warns(Loud, match=r"^3 rotation\(s\) re-orthonormalised") as record:
        check_rotations(np.concatenate([_perturbed(rng, 3, 1e-6), _perturbed(rng, 2, 1e-14)]),
                        policy, "R")
    assert len(record) == 1


def test_one_pose_check_names_the_last_row_and_the_translation():
    from offsetik.checks import RepairPolicy, check_poses

    policy = RepairPolicy(exact=1e-9, repair=1e-9)
    T = np.tile(np.eye(4), (3, 1, 1))
    T[1, 3, 3] = 1.0 + 1e-10  # within LAST_ROW_TOL: written exactly
    out = check_poses(T, policy, lambda i: f"T[{i}]", max_translation=10.0)
    assert out[1, 3, 3] == 1.0 and out is not T
    T[2, 3, 0] = 1e-6
    with pytest.raises(InvalidInputError, match=r"T\[2\]: its last row must be \[0, 0, 0, 1\]"):
        check_poses(T, policy, lambda i: f"T[{i}]")
    T[2, 3, 0], T[0, 1, 3] = 0.0, 11.0
    with pytest.raises(InvalidInputError, match=r"T\[0\]: its translation .* is beyond 10 m"):
        check_poses(T, policy, lambda i: f"T[{i}]", max_translation=10.0)
