"""Tracking paths point by point (offsetik.trajectory), checked by an independent FK.

Every IK result is verified with the MDH forward kinematics of ``conftest.mdh_fk`` (Table I
typed in the test suite, numpy only), not with the result's own error fields.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math

import numpy as np
import pytest
from conftest import HSR_MDH_M, mdh_fk, rotation_angle

from offsetik import paths
from offsetik.errors import InvalidInputError, PoseFileError
from offsetik.trajectory import DEFAULT_MAX_STEP, ProgressBar, TrajectoryResult, track

Q_A = np.radians([20.0, 90.0, 30.0, 10.0, -90.0, 0.0])
Q_B = np.radians([-80.0, 50.0, 15.0, -80.0, 0.0, 10.0])
#: Section 3.2's start pose, tool pointing straight down (see scripts/reproduce_paper.py)
Q_RECT = np.radians([0.0, 90.0, 0.0, 0.0, -90.0, 0.0])


def fk_errors(Q, poses):
    """Position (m) and orientation (rad) errors of each q against its pose, by MDH FK."""
    dp, da = [], []
    for q, T in zip(Q, poses):
        F = mdh_fk(HSR_MDH_M, q)
        dp.append(np.linalg.norm(F[:3, 3] - T[:3, 3]))
        da.append(rotation_angle(F[:3, :3], T[:3, :3]))
    return np.array(dp), np.array(da)


def targets_of(Q):
    return np.array([mdh_fk(HSR_MDH_M, q) for q in Q])


@pytest.fixture(scope="module")
def ab_path():
    Q = paths.quintic(Q_A, Q_B, 1000)
    return Q, targets_of(Q)


@pytest.fixture(scope="module")
def rect_result(hsr):
    poses = paths.rectangle(hsr.fk(Q_RECT), 0.5, 0.5, 20, plane="yz", clockwise=True)
    return poses, hsr.track(poses, Q_RECT)


# ----------------------------------------------------------------------------- solved paths
def test_pose_a_to_b_every_point_solved_on_the_interpolated_branch(hsr, ab_path):
    Q, targets = ab_path
    res = hsr.track(targets, Q_A)
    assert isinstance(res, TrajectoryResult)
    assert res.all_solved and res.n_solved == 1000
    dp, da = fk_errors(res.q, targets)
    assert dp.max() < 1e-10 and da.max() < 1e-10, (dp.max(), da.max())
    # the same branch as the interpolation, within what tol 1e-10 leaves
    np.testing.assert_allclose(res.q, Q, atol=1e-8)
    # no step larger than the interpolated motion's own largest step (plus rounding)
    own = np.abs(np.diff(Q, axis=0)).max()
    assert res.max_joint_step <= own * (1 + 1e-6) + 1e-9
    assert res.joint_step.max() <= own * (1 + 1e-6) + 1e-9
    assert np.isfinite(res.time).all() and res.total_time >= res.time.sum() * 0.99
    assert res.poses.shape == (1000, 4, 4)
    assert set(res.reasons) <= {"converged", "solved in closed form (spherical wrist)"}


def test_paper_rectangle_every_point_solved_and_smooth(hsr, rect_result):
    poses, res = rect_result
    assert res.all_solved
    dp, da = fk_errors(res.q, poses)
    assert dp.max() < 1e-10 and da.max() < 1e-10, (dp.max(), da.max())
    # the tool stays vertical (the held orientation) at every point
    for q in res.q:
        np.testing.assert_allclose(mdh_fk(HSR_MDH_M, q)[:3, 2], [0, 0, -1], atol=1e-10)
    # Threshold: a 26 mm step of the path at >= 0.5 m from the axes moves no joint by more
    # than ~0.05 rad; 0.1 rad is twice that, far below the 0.5 rad jump threshold.
    assert res.max_joint_step < 0.1
    assert not res.restarted.any()


def test_rectangle_coarse_steps_are_the_fine_paths_own_motion(hsr, rect_result):
    """Each coarse step equals the motion of the same path sampled 4x finer: no shortcut
    through another branch, no jump hidden between samples."""
    poses, coarse = rect_result
    fine_poses = paths.rectangle(hsr.fk(Q_RECT), 0.5, 0.5, 77, plane="yz", clockwise=True)
    fine = hsr.track(fine_poses, Q_RECT)
    assert fine.all_solved
    index = np.array([s * 77 + 4 * j for s in range(4) for j in range(20)])
    np.testing.assert_allclose(fine_poses[index], poses, atol=1e-15)
    np.testing.assert_allclose(fine.q[index], coarse.q, atol=1e-8)
    for k in range(1, 80):
        a, b = index[k - 1], index[k]
        travelled = np.abs(np.diff(fine.q[a : b + 1], axis=0)).sum(axis=0)
        assert np.all(np.abs(coarse.q[k] - coarse.q[k - 1]) <= travelled + 1e-9)


# ----------------------------------------------------------------------------- failures
def _out_and_back(hsr):
    T0 = hsr.fk(Q_RECT)
    far = T0.copy()
    far[:3, 3] += [3.0, 0.0, 0.0]  # 3 m further out: far beyond the ~1.5 m reach
    return np.concatenate([paths.line(T0, far, 15), paths.line(far, T0, 15)])


def _through_base(hsr):
    T0 = hsr.fk(Q_RECT)
    other = T0.copy()
    other[:3, 3] = [-T0[0, 3], -T0[1, 3], T0[2, 3]]  # the mirror image through the base axis
    return paths.line(T0, other, 30)


@pytest.mark.parametrize("build", [_out_and_back, _through_base], ids=["beyond-reach", "through-base"])
def test_a_path_leaving_the_workspace_reports_the_gap_and_continues(hsr, build):
    poses = build(hsr)
    res = hsr.track(poses, Q_RECT)  # must not raise
    assert len(res) == len(poses)
    assert res.success[:2].all() and res.success[-2:].all()
    failed = res.failed
    assert len(failed) >= 5
    # one contiguous gap, and the first point after it restarts the path
    assert np.array_equal(failed, np.arange(failed[0], failed[-1] + 1))
    after = failed[-1] + 1
    assert res.restarted[after] and res.restarted.sum() == 1
    assert res.reasons[after].startswith(f"restarted after {len(failed)} failed point(s)")
    for i in failed:
        assert res.reasons[i] and ("reach" in res.reasons[i] or "limit" in res.reasons[i]), res.reasons[i]
    # never NaN, and the solved points are exact by independent FK
    for arr in (res.q, res.position_error, res.orientation_error, res.time, res.joint_step):
        assert np.isfinite(arr).all()
    ok = res.success
    dp, da = fk_errors(res.q[ok], poses[ok])
    assert dp.max() < 1e-10 and da.max() < 1e-10
    s = res.summary()
    assert s["failed"] == len(failed) and s["solved"] + s["failed"] == len(poses)
    assert s["failed_indices"] == [int(i) for i in failed]


def test_a_joint_jump_is_reported_and_the_next_point_restarts(hsr):
    jumped = Q_A + np.array([1.0, 0, 0, 0, 0, 0])  # a 1 rad jump of joint 1 between points
    poses = targets_of([Q_A, jumped, jumped + [0.01, 0, 0, 0, 0, 0]])
    res = track(hsr, poses, Q_A)
    assert res.success.tolist() == [True, False, True]
    assert "joint jump: joint 1 would move 1.000 rad (> max_step 0.500 rad)" in res.reasons[1]
    np.testing.assert_allclose(res.q[1], jumped, atol=1e-8)  # the best attempt, not NaN
    assert res.restarted.tolist() == [False, False, True]
    assert res.max_joint_step < 1e-8  # steps into and out of the gap are not "smooth motion"
    # with the check disabled the jump is accepted
    free = track(hsr, poses, Q_A, max_step=math.inf)
    assert free.all_solved
    np.testing.assert_allclose(free.max_joint_step, 1.0, rtol=1e-6)


def test_without_q_start_the_first_point_uses_the_default_branch(hsr, ab_path):
    _, targets = ab_path
    res = track(hsr, targets[:50])
    assert res.all_solved
    assert res.joint_step[0] == 0.0
    dp, da = fk_errors(res.q, targets[:50])
    assert dp.max() < 1e-10 and da.max() < 1e-10


# ----------------------------------------------------------------------------- branches
def _wrapped(d):
    return (np.asarray(d) + np.pi) % (2 * np.pi) - np.pi


def _joint_lines(arm, rng, count, through=None, span=(-0.4, 0.4), length=0.8, points=50):
    """Joint-space lines inside the limits; with ``through`` (joint index), each crosses
    that joint's zero at 3e-4 .. 1e-2 rad (a wrist or elbow singularity)."""
    lo, hi = np.asarray(arm.lower), np.asarray(arm.upper)
    out = []
    while len(out) < count:
        qm = arm.random_q(None, rng) * 0.6
        d = rng.normal(size=6)
        if through is not None:
            qm[through] = rng.choice([-1, 1]) * 10 ** rng.uniform(-3.5, -2)
            d /= np.linalg.norm(d)
            d[through] = rng.choice([-1, 1])
        d *= length / np.linalg.norm(d) / (span[1] - span[0])
        Q = qm + np.linspace(*span, points)[:, None] * d
        if (Q >= lo).all() and (Q <= hi).all():
            out.append(Q)
    return out


@pytest.mark.parametrize("robot, joint", [("hsr_br606", 4), ("ur5", 4), ("ur5", 2)],
                         ids=["hsr-wrist", "ur5-wrist", "ur5-elbow"])
def test_paths_close_to_singular_points_stay_on_the_moving_branch(robot, joint):
    """Where two branches meet (σ_min ~ 1e-3), the joint-space velocity says which one the
    motion continues: the track must be the joint path the poses came from."""
    import _oracle as O

    import offsetik

    arm = offsetik.load(robot)
    chain = (O.Chain.from_mdh(O.HSR_ROWS, O.HSR_LOWER, O.HSR_UPPER) if robot == "hsr_br606"
             else O.Chain.from_urdf(arm.urdf_path))
    for Q in _joint_lines(arm, np.random.default_rng(11 + joint), 12, through=joint):
        poses = np.array([chain.fk(q) for q in Q])
        res = arm.track(poses, Q[0])
        assert res.all_solved, res.reasons[res.failed[0]]
        assert np.abs(_wrapped(res.q - Q)).max() < 1e-5


def test_without_q_start_the_start_that_carries_the_whole_path_is_taken(ur5):
    """Paths with a continuous solution (the fk of a joint-space line) are solved whole
    without q_start, also when the default branch of point 0 is not the one that carries
    them; ``start`` says which solution was taken."""
    import _oracle as O

    chain = O.Chain.from_urdf(ur5.urdf_path)
    chosen = 0
    for Q in _joint_lines(ur5, np.random.default_rng(5), 15, span=(0.0, 1.0), length=1.2):
        poses = np.array([chain.fk(q) for q in Q])
        res = ur5.track(poses)
        assert res.all_solved, res.reasons[res.failed[0]]
        steps = np.abs(np.diff(res.q, axis=0)).max()
        assert steps <= DEFAULT_MAX_STEP
        for q, T in zip(res.q, poses):
            dp, da = O.pose_errors(chain.fk(q), T)
            assert dp + da < 1e-9
        if not res.start.startswith("default"):
            chosen += 1
            assert "carries the path furthest (the whole path" in res.start
            # a branch of the whole solution set: the UR5's closed form, or the
            # scan/virtual seeds of the poses it hands to the θ6 search
            assert res.start.split(":")[0] in ("closed", "scan", "virtual")
    assert chosen >= 1  # the default branch did not carry every one of them


def test_start_is_saved_and_loaded(tmp_path, hsr, ab_path):
    _, targets = ab_path
    res = track(hsr, targets[:5])
    assert res.start.startswith("default branch")
    back = TrajectoryResult.load(res.save(tmp_path / "r.npz"))
    assert back.start == res.start
    assert track(hsr, targets[:5], Q_A).start == "q_start"


# ----------------------------------------------------------------------------- files
def test_save_load_round_trip(tmp_path, rect_result):
    _, res = rect_result
    path = res.save(tmp_path / "rect")  # .npz appended
    assert path.name == "rect.npz" and path.exists()
    back = TrajectoryResult.load(path)
    for f in dataclasses.fields(TrajectoryResult):
        a, b = getattr(res, f.name), getattr(back, f.name)
        if isinstance(a, np.ndarray):
            np.testing.assert_array_equal(a, b, err_msg=f.name)
            assert a.dtype == b.dtype, f.name
        else:
            assert a == b, f.name
    with np.load(path) as data:  # readable without allow_pickle, with the documented keys
        keys = set(data.files)
        assert {"q", "poses", "success", "iterations", "position_error", "orientation_error",
                "time", "joint_step", "restarted", "reasons", "branch", "total_time",
                "max_joint_step", "max_step", "tol", "robot", "format", "version"} <= keys
        assert data["q"].shape == (80, 6) and data["poses"].shape == (80, 4, 4)
        assert str(data["format"]) == "offsetik.TrajectoryResult"


def test_load_rejects_missing_and_foreign_files(tmp_path):
    with pytest.raises(PoseFileError, match="trajectory file not found"):
        TrajectoryResult.load(tmp_path / "none.npz")
    np.savez(tmp_path / "other.npz", q=np.zeros((3, 6)))
    with pytest.raises(PoseFileError, match=r"not an offsetik trajectory file: missing key\(s\) iterations"):
        TrajectoryResult.load(tmp_path / "other.npz")
    (tmp_path / "text.npz").write_text("hello")
    with pytest.raises(PoseFileError, match="cannot read as a .npz trajectory file"):
        TrajectoryResult.load(tmp_path / "text.npz")


# ----------------------------------------------------------------------------- API details
def test_result_is_frozen_and_read_only(rect_result):
    _, res = rect_result
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.total_time = 0.0
    with pytest.raises(ValueError):
        res.q[0, 0] = 1.0


def test_summary_is_json_serialisable_and_consistent(rect_result):
    _, res = rect_result
    s = res.summary()
    json.dumps(s)
    assert s["points"] == 80 and s["solved"] == 80 and s["failed"] == 0
    assert s["max_position_error"] == pytest.approx(res.position_error.max())
    assert s["max_joint_step"] == res.max_joint_step and s["max_step"] == DEFAULT_MAX_STEP
    assert s["total_time"] == res.total_time and s["tol"] == 1e-10
    assert s["robot"] == "hsr_br606"


def test_kernel_path_loop_makes_the_choices_of_point_by_point_continuation(hsr, ab_path):
    """track runs the points continuation accepts in one kernel call
    (Solver.follow_path); stepping the same rules point by point through the public
    Solver.follow (predictor q_k-1 + (q_k-1 - q_k-2), step widened by the prediction's own
    step, accepted within max_step of the last point) gives the same configurations, and
    the solutions solve their poses by the MDH FK of the test."""
    _, targets = ab_path
    T = targets[:300]
    res = track(hsr, T, Q_A, max_step=0.05)
    solver = hsr.solver
    q_good, q_last = np.array(Q_A, dtype=float), None
    for k in range(len(T)):
        pred = q_good if q_last is None else q_good + (q_good - q_last)
        widen = 0.0 if q_last is None else float(np.abs(pred - q_good).max())
        r = solver.follow(T[k], pred, 0.05 + widen)
        assert r is not None and np.abs(r.q - q_good).max() <= 0.05, k
        np.testing.assert_array_equal(res.q[k], r.q)
        assert res.iterations[k] == r.iterations and res.branch[k] == "continuation"
        q_last, q_good = q_good, np.array(r.q)
    dp, da = fk_errors(res.q, T)
    assert res.all_solved and dp.max() < 1e-9 and da.max() < 1e-9
    assert res.time.min() >= 0.0 and res.time.sum() <= res.total_time


def test_progress_callback_and_bar(hsr, ab_path):
    _, targets = ab_path
    calls = []
    track(hsr, targets[:20], Q_A, progress=lambda done, total: calls.append((done, total)))
    assert calls == [(k, 20) for k in range(1, 21)]
    buf = io.StringIO()
    bar = ProgressBar("test", stream=buf, interval=0.0)
    track(hsr, targets[:5], Q_A, progress=bar)
    text = buf.getvalue()
    assert "\rtest [" in text and "5/5 100%" in text and text.endswith("\n")


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"poses": np.zeros((3, 3))}, r"poses must have shape \(N, 4, 4\)"),
        ({"poses": np.zeros((0, 4, 4))}, "poses is empty"),
        ({"q_start": np.zeros(5)}, r"q_start must have shape \(6,\)"),
        ({"tol": 0.0}, "tol must be a positive number"),
        ({"tol": "small"}, "tol must be a positive number"),
        ({"max_step": -1.0}, "max_step must be a positive number of radians"),
        ({"progress": 3}, "progress must be None, True/False or a callable"),
    ],
)
def test_track_rejects_bad_arguments(hsr, kwargs, match):
    args = {"poses": np.eye(4)[None], "q_start": None} | kwargs
    poses = args.pop("poses")
    q_start = args.pop("q_start")
    with pytest.raises(InvalidInputError, match=match):
        track(hsr, poses, q_start, **args)
