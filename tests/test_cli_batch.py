"""``offsetik batch`` and ``offsetik reach``."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

from offsetik.batch import BRANCHES, REASONS
from offsetik.cli import main



def _poses(arm, n, seed):
    Q = arm.random_q(n, np.random.default_rng(seed))
    T = arm.fk_batch(Q)
    T[3, :3, 3] += 3.0  # one unreachable pose
    return T


def _check_ik_output(arm, T, d):
    assert d["q"].shape == (len(T), 6)
    reasons = list(d["reasons"])
    branches = list(d["branches"])
    assert reasons == [r.value for r in REASONS] and branches == list(BRANCHES)
    for i in range(len(T)):
        r = arm.ik(T[i])
        assert np.abs(d["q"][i] - r.q).max() < 1e-10
        assert bool(d["success"][i]) == r.success
        assert reasons[int(d["reason"][i])] == r.reason.value
        assert branches[int(d["branch"][i])] == r.branch
        assert int(d["iterations"][i]) == r.iterations


def test_batch_roundtrip_npz(tmp_path, hsr, capsys):
    T = _poses(hsr, 40, 1)
    src = tmp_path / "poses.npy"
    np.save(src, T)
    out = tmp_path / "sol.npz"
    assert main(["batch", "hsr_br606", str(src), "--out", str(out), "--chunk", "13",
                 "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "39 / 40" in text and "saved" in text
    with np.load(out) as d:
        _check_ik_output(hsr, T, d)
        assert str(d["robot"]) == "hsr_br606"
    assert not (tmp_path / "sol.npz.parts").exists()


def test_batch_xyzq_rows_and_directory_output(tmp_path, hsr, capsys):
    rng = np.random.default_rng(2)
    T = _poses(hsr, 25, 3)
    rows = []
    for M in T:
        quat = pin.Quaternion(M[:3, :3]).coeffs()  # x y z w
        rows.append([*M[:3, 3], quat[3], quat[0], quat[1], quat[2]])
    rows = np.array(rows)
    rows[:, 3:] *= rng.uniform(0.5, 2.0, (len(rows), 1))  # not unit: normalised on reading
    src = tmp_path / "poses7.npy"
    np.save(src, rows)
    out = tmp_path / "outdir"
    assert main(["batch", "hsr_br606", str(src), "--out", str(out), "--chunk", "7", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["layout"] == "xyzq" and summary["poses"] == 25
    d = {p.stem: np.load(p) for p in out.glob("*.npy")}
    Tq = np.array([np.block([[pin.Quaternion(r[3], r[4], r[5], r[6]).normalized().toRotationMatrix(),
                              r[:3, None]], [np.zeros((1, 3)), np.ones((1, 1))]]) for r in rows])
    np.testing.assert_allclose(Tq, T, atol=1e-12)
    _check_ik_output(hsr, Tq, d)


def test_batch_all(tmp_path, ur5, capsys):
    T = _poses(ur5, 12, 4)
    src = tmp_path / "p.npy"
    np.save(src, T)
    out = tmp_path / "all.npz"
    assert main(["batch", "ur5", str(src), "--out", str(out), "--all", "--chunk", "5",
                 "--no-progress"]) == 0
    capsys.readouterr()
    with np.load(out) as d:
        assert d["counts"].shape == (12,) and d["offsets"].shape == (13,)
        assert d["offsets"][-1] == d["solutions"].shape[0]
        for i in range(12):
            ref = ur5.ik_all(T[i])
            got = d["solutions"][d["offsets"][i]:d["offsets"][i + 1]]
            assert len(got) == len(ref) == d["counts"][i]
            for g, r in zip(got, ref):
                assert np.abs(g - r.q).max() < 1e-10
        assert d["counts"][3] == 0


def test_batch_workers_and_progress(tmp_path, hsr, capsys):
    T = _poses(hsr, 30, 5)
    src = tmp_path / "p.npy"
    np.save(src, T)
    one, two = tmp_path / "a.npz", tmp_path / "b.npz"
    assert main(["batch", "hsr_br606", str(src), "--out", str(one), "--no-progress"]) == 0
    assert main(["batch", "hsr_br606", str(src), "--out", str(two), "--workers", "2",
                 "--chunk", "8", "--progress"]) == 0
    err = capsys.readouterr().err
    assert "30/30" in err and "100%" in err
    with np.load(one) as a, np.load(two) as b:
        for k in ("q", "success", "reason", "branch", "iterations"):
            np.testing.assert_array_equal(a[k], b[k])


@pytest.mark.parametrize("content", [np.zeros((5, 3, 3)), np.zeros((4, 6)), np.full((2, 4, 4), np.nan)])
def test_batch_bad_files(tmp_path, capsys, content):
    src = tmp_path / "bad.npy"
    np.save(src, content)
    assert main(["batch", "hsr_br606", str(src), "--out", str(tmp_path / "o.npz")]) == 1
    assert "error" in capsys.readouterr().err
    assert not (tmp_path / "o.npz").exists()


def test_batch_missing_file(tmp_path, capsys):
    assert main(["batch", "hsr_br606", str(tmp_path / "none.npy"), "--out", str(tmp_path / "o.npz")]) == 1
    assert "not found" in capsys.readouterr().err


# ----------------------------------------------------------------------------- reach
def test_reach_grid_counts_match_ik_all(tmp_path, hsr, capsys):
    out = tmp_path / "reach.npz"
    assert main(["reach", "hsr_br606", "--grid", "4", "--out", str(out), "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "solutions" in text and "reachable" in text
    with np.load(out) as d:
        pts, counts, R = d["points"], d["counts"], d["rotations"]
        assert pts.shape == (64, 3) and counts.shape == (64,)
        assert d["histogram"].sum() == 64
    assert counts.max() > 0
    picks = list(np.nonzero(counts)[0][:4]) + list(np.nonzero(counts == 0)[0][:2])
    for i in picks:
        T = np.eye(4)
        T[:3, :3] = R[i]
        T[:3, 3] = pts[i]
        np.testing.assert_allclose(R[i] @ [0, 0, 1.0], [0, 0, -1.0], atol=1e-15)  # tool down
        assert len(hsr.ik_all(T)) == counts[i]


def test_reach_random_any_json(ur5, capsys):
    assert main(["reach", "ur5", "--random", "30", "--orientation", "any", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["points"] == 30 and sum(s["histogram"].values()) == 30


# ----------------------------------------------------------------------------- nothing lost
def test_batch_reads_csv_and_json_pose_files_like_track(tmp_path, hsr, capsys):
    from offsetik import save_poses

    T = _poses(hsr, 12, 4)
    for name in ("p.csv", "p.json"):
        save_poses(tmp_path / name, T)
        out = tmp_path / f"{name}.npz"
        assert main(["batch", "hsr_br606", str(tmp_path / name), "--out", str(out), "--no-progress"]) == 0
        with np.load(out) as d:
            _check_ik_output(hsr, T, d)
    assert "pose file" in capsys.readouterr().out


def test_a_bad_pose_keeps_the_solved_chunks_and_resume_finishes_them(tmp_path, hsr, capsys):
    T = _poses(hsr, 30, 5)
    src = tmp_path / "poses.npy"
    out = tmp_path / "sol.npz"
    out.write_bytes(b"previous")  # an earlier result stays until the new one is complete
    bad = T.copy()
    bad[23, 0, 1] = np.nan
    np.save(src, bad)
    args = ["batch", "hsr_br606", str(src), "--out", str(out), "--chunk", "10", "--no-progress"]
    assert main(args) == 1
    err = capsys.readouterr().err
    assert "poses[23] contains NaN" in err and "20 poses before are solved" in err and "--resume" in err
    assert out.read_bytes() == b"previous"
    np.save(src, T)  # the file fixed
    assert main(args + ["--resume", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["solved"] == 29
    with np.load(out) as d:
        _check_ik_output(hsr, T, d)
    assert not (tmp_path / "sol.npz.parts").exists()


def test_resume_refuses_parts_of_another_run_and_redoes_changed_poses(tmp_path, hsr, capsys):
    T = _poses(hsr, 20, 6)
    src = tmp_path / "poses.npy"
    bad = T.copy()
    bad[15, 3, 3] = 2.0
    np.save(src, bad)
    out = tmp_path / "sol.npz"
    base = ["batch", "hsr_br606", str(src), "--out", str(out), "--chunk", "10", "--no-progress"]
    assert main(base) == 1
    capsys.readouterr()
    assert main(base + ["--tol", "1e-9", "--resume"]) == 1  # other options
    assert "another input or other options" in capsys.readouterr().err
    T2 = T.copy()
    T2[2, :3, 3] += 0.01  # a pose already solved changed: its chunk is solved again
    np.save(src, T2)
    assert main(base + ["--resume"]) == 0
    assert "poses 0..9: its poses changed in the input since it was solved: recomputed" \
        in capsys.readouterr().err
    with np.load(out) as d:
        _check_ik_output(hsr, T2, d)


def test_batch_with_a_scene_answers_as_ik_and_ik_all_with_the_scene(tmp_path, hsr, capsys):
    """``batch --scene`` (default mode and --all) gives, pose by pose, what arm.ik(T, scene=)
    and arm.ik_all(T, scene=) give; it changes some answers of the same poses without the
    scene; and --resume refuses parts made with another margin."""
    from pathlib import Path

    from offsetik import Scene

    scene_file = Path(__file__).resolve().parents[1] / "robots" / "scenes" / "hsr_br606_demo.yaml"
    scene = Scene.load(scene_file)
    T = hsr.fk_batch(hsr.random_q(150, np.random.default_rng(21)))
    src = tmp_path / "poses.npy"
    np.save(src, T)
    base = ["batch", "hsr_br606", str(src), "--chunk", "40", "--no-progress", "--out"]
    assert main(base + [str(tmp_path / "plain.npz")]) == 0
    assert main(base + [str(tmp_path / "free.npz"), "--scene", str(scene_file)]) == 0
    assert "scene      " in capsys.readouterr().out
    plain, free = np.load(tmp_path / "plain.npz"), np.load(tmp_path / "free.npz")
    reasons = list(free["reasons"])
    changed = 0
    for i in range(len(T)):
        r = hsr.ik(T[i], scene=scene)
        assert bool(free["success"][i]) == r.success and reasons[int(free["reason"][i])] == r.reason.value
        assert np.abs(free["q"][i] - r.q).max() < 1e-10
        if r.success:
            assert not hsr.collides(free["q"][i], scene)
        changed += bool(np.abs(free["q"][i] - plain["q"][i]).max() > 1e-9)
    assert changed > 0
    assert main(base + [str(tmp_path / "all.npz"), "--all", "--scene", str(scene_file)]) == 0
    a = np.load(tmp_path / "all.npz")
    for i in range(0, len(T), 5):
        sols = hsr.ik_all(T[i], scene=scene)
        got = a["solutions"][a["offsets"][i]:a["offsets"][i + 1]]
        assert len(got) == len(sols) and all(np.abs(g - s.q).max() < 1e-10 for g, s in zip(got, sols))
    # a stopped run's parts, then --resume with another margin: refused
    bad = T.copy()
    bad[100, 3, 3] = 2.0
    np.save(src, bad)
    stopped = base + [str(tmp_path / "r.npz"), "--scene", str(scene_file)]
    assert main(stopped) == 1
    capsys.readouterr()
    assert main(stopped + ["--margin", "0.01", "--resume"]) == 1
    assert "another input or other options" in capsys.readouterr().err
