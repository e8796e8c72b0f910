"""ik_batch / ik_all_batch (offsetik.batch) return, pose by pose, exactly what ik / ik_all
return: one compiled kernel serves both, so the tests compare bit for bit."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest
from conftest import offset_hsr_urdf

import offsetik
from offsetik import batch
from offsetik.batch import BatchAllResult, BatchIKResult, ik_all_batch, ik_batch
from offsetik.errors import InvalidInputError
from offsetik.results import Reason
from offsetik.solver import OrthonormalizationWarning


def assert_same(got, ref, what=""):
    """Two IKResults are identical: every field, q bit for bit."""
    assert np.array_equal(np.asarray(got.q), np.asarray(ref.q)), (what, got.q, ref.q)
    for f in ("success", "reason", "branch", "iterations", "singular", "complete", "detail",
              "position_error", "orientation_error"):
        assert getattr(got, f) == getattr(ref, f), (what, f, getattr(got, f), getattr(ref, f))


def check_batch(arm, T, q_ref=None, **opts):
    res = ik_batch(arm, T, q_ref, **opts)
    assert isinstance(res, BatchIKResult) and len(res) == len(T)
    Qr = None if q_ref is None else np.broadcast_to(np.asarray(q_ref, float), (len(T), 6))
    for i in range(len(T)):
        ref = arm.ik(T[i], None if Qr is None else Qr[i], **opts)
        assert_same(res.result(i), ref, f"pose {i}")
    return res


def special_poses(arm, name):
    """Singular and unreachable poses for the arm."""
    qs = []
    if name == "hsr":
        qs.append(np.radians([0.0, 90.0, 0.0, -90.0, 0.0, 0.0]))  # the paper's start pose
        qs.append(np.radians([20.0, 60.0, -40.0, 10.0, 0.0, 30.0]))  # wrist singular
    else:
        rng = np.random.default_rng(5)
        for _ in range(8):
            q = arm.random_q(None, rng)
            q[4] = 0.0  # θ5 = 0: axes 4 and 6 aligned
            qs.append(q)
        qs.append(np.zeros(6))
    T = arm.fk_batch(np.array(qs))
    far = np.repeat(T[:1], 3, axis=0)
    far[:, :3, 3] += np.array([[3.0, 0.0, 0.0], [0.0, -3.0, 0.0], [2.0, 2.0, 1.0]])  # ~3 m away
    return np.concatenate([T, far])


@pytest.fixture(scope="module")
def offset_arm(tmp_path_factory):
    """The HSR-BR606 solved in a base frame that is not Pinocchio's world (offset root)."""
    return offsetik.Arm.from_urdf(offset_hsr_urdf(tmp_path_factory.mktemp("u")), base="base_link")


@pytest.fixture(scope="module")
def arms(hsr, ur5, offset_arm):
    return {"hsr": hsr, "ur5": ur5, "offset": offset_arm}


def random_poses(arm, n, seed):
    Q = arm.random_q(n, np.random.default_rng(seed))
    return Q, arm.fk_batch(Q)


# ----------------------------------------------------------------------------- ik_batch
@pytest.mark.parametrize("name", ["hsr", "ur5", "offset"])
def test_ik_batch_equals_ik_cold(arms, name):
    arm = arms[name]
    _, T = random_poses(arm, 250, 1)
    T = np.concatenate([T, special_poses(arm, "hsr" if name == "offset" else name)])
    res = check_batch(arm, T)
    # the kernel's loop does most of the work
    assert res.per_pose.mean() < 0.35
    assert not res.success[-3:].any()  # the unreachable ones
    assert {res.result(i).reason for i in range(len(T) - 3, len(T))} <= {
        Reason.OUT_OF_REACH, Reason.NO_SOLUTION}


def test_singular_start_pose_hsr(hsr):
    T = special_poses(hsr, "hsr")[:1]
    res = check_batch(hsr, np.repeat(T, 3, axis=0))
    assert res.success.all()


def test_ur5_theta5_zero(ur5):
    T = special_poses(ur5, "ur5")[:9]
    res = check_batch(ur5, T)
    assert res.success.all()


@pytest.mark.parametrize("name", ["hsr", "ur5"])
def test_ik_batch_q_ref_per_pose(arms, name):
    arm = arms[name]
    Q, T = random_poses(arm, 120, 2)
    rng = np.random.default_rng(3)
    # near (accepted by the warm path), farther (the nearest of all solutions) and mixed
    Qr = Q + rng.normal(0.0, 1e-4, Q.shape)
    Qr[40:80] += rng.normal(0.0, 0.3, (40, 6))
    Qr[80:] = arm.random_q(40, rng)
    T = np.concatenate([T, special_poses(arm, name)])
    Qr = np.concatenate([Qr, arm.random_q(len(T) - len(Qr), rng)])
    res = check_batch(arm, T, Qr)
    assert not res.per_pose[:40].any()  # the near ones are certified by the kernel's loop


@pytest.mark.parametrize("name", ["hsr", "ur5"])
def test_ik_batch_q_ref_not_nearest(arms, name):
    """nearest=False: pose by pose what arm.ik(..., nearest=False) returns, most of it on
    the vectorised warm path (Newton from q_ref, accepted when it converges in limits)."""
    arm = arms[name]
    Q, T = random_poses(arm, 90, 12)
    rng = np.random.default_rng(13)
    Qr = Q + rng.uniform(-0.2, 0.2, Q.shape)
    Qr[60:] = arm.random_q(30, rng)
    res = check_batch(arm, T, Qr, nearest=False)
    assert res.per_pose[:60].mean() < 0.2


def test_ik_batch_q_ref_single(hsr):
    Q, T = random_poses(hsr, 60, 4)
    check_batch(hsr, T, Q[7] + 0.01)
    # q_ref equal to an exact solution
    check_batch(hsr, T[:10], Q[0])


def test_options_paper_seed_and_few_iterations(hsr):
    _, T = random_poses(hsr, 80, 6)
    check_batch(hsr, T, seed="paper")
    check_batch(hsr, T[:40], max_iter=2)
    check_batch(hsr, T[:40], tol=1e-6)


def test_repairable_rotation_goes_per_pose(hsr):
    _, T = random_poses(hsr, 3, 8)
    T[1, :3, :3] += 1e-7 * np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    with pytest.warns(OrthonormalizationWarning):
        res = ik_batch(hsr, T)
    assert res.per_pose[1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OrthonormalizationWarning)
        assert_same(res.result(1), hsr.ik(T[1]))


def test_empty_batch_and_arm_methods(hsr):
    res = ik_batch(hsr, np.zeros((0, 4, 4)))
    assert len(res) == 0 and res.q.shape == (0, 6)
    allres = ik_all_batch(hsr, np.zeros((0, 4, 4)))
    assert len(allres) == 0 and allres.total == 0
    _, T = random_poses(hsr, 5, 9)
    a = hsr.ik_batch(T)
    b = ik_batch(hsr, T)
    np.testing.assert_array_equal(a.q, b.q)
    assert hsr.ik_all_batch(T).total == ik_all_batch(hsr, T).total


def test_result_fields(hsr):
    _, T = random_poses(hsr, 20, 10)
    T = np.concatenate([T, special_poses(hsr, "hsr")[-1:]])
    res = ik_batch(hsr, T)
    assert res.q.shape == (21, 6) and res.q.dtype == np.float64
    for f in ("success", "iterations", "position_error", "orientation_error", "reason", "branch"):
        assert getattr(res, f).shape == (21,)
    assert res.reason_text[-1] == Reason.OUT_OF_REACH.value
    assert res.reasons[0] in (Reason.CONVERGED, Reason.ANALYTIC)
    s = res.summary()
    assert s["poses"] == 21 and s["solved"] + s["failed"] == 21
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.q = None  # frozen


# ----------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("bad", [
    np.zeros((3, 3, 4)),
    np.eye(4),
    np.zeros((2, 4, 4, 1)),
    "poses",
    np.tile(np.eye(4, dtype=complex), (2, 1, 1)),  # not real numbers, as parse_pose
    np.tile(np.eye(4, dtype=bool), (2, 1, 1)),
])
def test_bad_shape(hsr, bad):
    with pytest.raises(InvalidInputError):
        ik_batch(hsr, bad)
    with pytest.raises(InvalidInputError):
        ik_all_batch(hsr, bad)


def test_bad_values(hsr):
    _, T = random_poses(hsr, 4, 11)
    cases = []
    a = T.copy(); a[2, 0, 3] = np.nan; cases.append(a)
    a = T.copy(); a[1, :3, :3] *= 1.01; cases.append(a)  # not orthonormal
    a = T.copy(); a[3, :3, 0] *= -1; cases.append(a)  # reflection
    a = T.copy(); a[0, 3, 0] = 0.1; cases.append(a)  # last row
    for a in cases:
        with pytest.raises(InvalidInputError) as exc:
            ik_batch(hsr, a)
        assert "poses[" in str(exc.value)
        with pytest.raises(InvalidInputError):
            hsr.ik(a[int(str(exc.value).split("[")[1].split("]")[0])])  # the same pose, per pose
    with pytest.raises(InvalidInputError):
        ik_batch(hsr, T, np.zeros(5))
    with pytest.raises(InvalidInputError):
        ik_batch(hsr, T, np.zeros((3, 6)))
    with pytest.raises(InvalidInputError):
        ik_batch(hsr, T, np.full(6, np.nan))
    with pytest.raises(InvalidInputError):
        ik_batch(hsr, T, tol=0.0)
    with pytest.raises(InvalidInputError):
        ik_batch(hsr, T, max_iter=-1)
    with pytest.raises(InvalidInputError):
        ik_batch(hsr, T, seed="magic")


# ----------------------------------------------------------------------------- ik_all_batch
def check_all(arm, T, q_ref=None, **opts):
    res = ik_all_batch(arm, T, q_ref, **opts)
    assert isinstance(res, BatchAllResult) and len(res) == len(T)
    assert res.offsets[0] == 0 and res.offsets[-1] == res.total
    Qr = None if q_ref is None else np.broadcast_to(np.asarray(q_ref, float), (len(T), 6))
    for i in range(len(T)):
        ref = arm.ik_all(T[i], None if Qr is None else Qr[i], **opts)
        got = res.results_for(i)
        assert res.counts[i] == len(ref) == len(got)
        np.testing.assert_array_equal(res.solutions_for(i), np.array([r.q for r in got]).reshape(-1, 6))
        for k, (g, r) in enumerate(zip(got, ref)):
            assert_same(g, r, f"pose {i} solution {k}")
    return res


@pytest.mark.parametrize("name", ["hsr", "ur5"])
def test_ik_all_batch_equals_ik_all(arms, name):
    arm = arms[name]
    Q, T = random_poses(arm, 25, 12)
    T = np.concatenate([T, special_poses(arm, name)])
    res = check_all(arm, T)
    assert (res.counts[-3:] == 0).all()
    check_all(arm, T[:10], Q[0])


def test_workers(hsr):
    _, T = random_poses(hsr, 60, 13)
    T = np.concatenate([T, special_poses(hsr, "hsr")])
    serial = ik_batch(hsr, T)
    par = ik_batch(hsr, T, workers=2, chunk=17)
    for f, a in serial.arrays().items():
        np.testing.assert_array_equal(a, getattr(par, f), err_msg=f)
    assert serial.details == par.details
    s_all = ik_all_batch(hsr, T[:12])
    p_all = ik_all_batch(hsr, T[:12], workers=2, chunk=5)
    for f, a in s_all.arrays().items():
        np.testing.assert_array_equal(a, getattr(p_all, f), err_msg=f)


def test_concat_roundtrip(hsr):
    _, T = random_poses(hsr, 30, 14)
    whole = ik_batch(hsr, T)
    parts = batch.concat([ik_batch(hsr, T[:11]), ik_batch(hsr, T[11:])])
    for f, a in whole.arrays().items():
        np.testing.assert_array_equal(a, getattr(parts, f), err_msg=f)


# ----------------------------------------------------------------------------- the θ6 scan
@pytest.mark.parametrize("name", ["hsr", "ur5"])
def test_poses_that_need_the_complete_search(arms, name):
    """Poses on which every first-pass seed fails: arm.ik returns the first solution of the
    complete search (the θ6 scan; the UR's closed form), and so does ik_batch."""
    arm = arms[name]
    _, T = random_poses(arm, 1500 if name == "hsr" else 2500, 21)
    ref = [arm.ik(t) for t in T]
    pick = [i for i, r in enumerate(ref) if r.branch.startswith(("scan:", "closed:"))]
    assert len(pick) >= 3
    res = ik_batch(arm, T[pick])
    for k, i in enumerate(pick):
        assert_same(res.result(k), ref[i], f"pose {i}")
