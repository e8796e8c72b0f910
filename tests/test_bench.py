"""The benchmark's own checks (scripts/bench.py, scripts/_peers.py): the DH table read from
an arm's joint lines for ikdh, the whole-turn shift of a peer's answers into the limits, the
judging of every-solution answers, and the rule that a fast peer with wrong or missing
answers is never a target's baseline.  No peer library is needed: the peers' answers here
are made by the test."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

from conftest import REPO

sys.path.insert(0, str(REPO / "scripts"))

import _oracle as O  # noqa: E402
import bench as B  # noqa: E402  (scripts/bench.py)
import offsetik  # noqa: E402


def _sdh_fk(a, d, alpha, theta, base, tool, q) -> np.ndarray:
    """Textbook standard DH: base · Π RotZ(θ_i + q_i) TransZ(d_i) TransX(a_i) RotX(α_i) · tool."""
    T = np.array(base, dtype=float)
    for ai, di, al, th, qi in zip(a, d, alpha, theta, q):
        ct, st = math.cos(th + qi), math.sin(th + qi)
        ca, sa = math.cos(al), math.sin(al)
        T = T @ np.array([[ct, -st * ca, st * sa, ai * ct],
                          [st, ct * ca, -ct * sa, ai * st],
                          [0.0, sa, ca, di],
                          [0.0, 0.0, 0.0, 1.0]])
    return T @ tool


def _chains():
    ur5 = offsetik.load("ur5")
    return {
        "hsr": O.Chain.from_mdh(O.HSR_ROWS, O.HSR_LOWER, O.HSR_UPPER),
        "other": O.Chain.from_mdh(O.OTHER_ROWS, O.OTHER_LOWER, O.OTHER_UPPER),
        "ur5": O.Chain.from_urdf(ur5.urdf_path, tip=ur5.tip),
        # skew axes, two axes on one line (row 3: a = alpha = 0), a base off the axes
        "odd": O.Chain.from_sdh(((0.0, 0.4, 0.2), (0.3, math.pi / 3, 0.1), (0.0, 0.0, 0.15),
                                 (0.25, 1.1, 0.05), (0.0, math.pi / 2, 0.0), (0.1, 0.4, 0.3)),
                                base=O.homog(O.rpy_matrix(0.3, -0.2, 1.0), (0.1, -0.2, 0.05))),
    }


@pytest.mark.parametrize("name", ["hsr", "other", "ur5", "odd"])
def test_dh_table_read_from_the_joint_lines_reproduces_the_chain(name):
    chain = _chains()[name]
    axes, points, M = B.chain_lines(chain)
    a, d, alpha, theta, base, tool = B.P.dh_from_lines(axes, points, M)
    rng = np.random.default_rng(7)
    Q = rng.uniform(-math.pi, math.pi, size=(25, 6))
    gap = max(float(np.abs(_sdh_fk(a, d, alpha, theta, base, tool, q) - chain.fk(q)).max())
              for q in Q)
    assert gap < 1e-12
    # frame rotations are rotations (the base and the tool are rigid transforms)
    for T in (base, tool):
        assert np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-12)
        assert abs(np.linalg.det(T[:3, :3]) - 1.0) < 1e-12


@pytest.fixture(scope="module")
def hsr_ctx():
    arm = offsetik.load("hsr_br606")
    return B.Context("hsr", "HSR-BR606", arm, B.P.mdh_fk_batch, B.P.zero_axes(), B.P.LOWER,
                     B.P.UPPER)


def test_whole_turn_shift_into_the_limits(hsr_ctx):
    # joint 3 of the HSR-BR606 is limited to [-218.5°, 38.5°]
    q = np.radians([[10.0, 90.0, 150.0, 0.0, 0.0, 0.0],     # 150° - 360° = -210°: inside
                    [10.0, 90.0, 100.0, 0.0, 0.0, 0.0],     # -260° or 100°: no equivalent
                    [370.0, 90.0, -30.0, 0.0, 0.0, -350.0]])  # 10°, -30°, 10°: inside
    Q, inside = hsr_ctx.to_limits(q)
    assert inside.tolist() == [True, False, True]
    assert np.allclose(np.degrees(Q[0]), [10.0, 90.0, -210.0, 0.0, 0.0, 0.0])
    assert np.allclose(np.degrees(Q[2]), [10.0, 90.0, -30.0, 0.0, 0.0, 10.0])
    # the shifted rows are the same configurations
    assert np.allclose(B.wrap(Q - q), 0.0, atol=1e-12)


class _Peer(B.P.Entry):
    key = "fake"
    kind = "all"
    modes = ("all",)
    applies_limits = False


def test_every_solution_answers_are_judged_by_the_fk_and_the_limits(hsr_ctx):
    rng = np.random.default_rng(3)
    truth = rng.uniform(B.P.LOWER + 0.2, B.P.UPPER - 0.2, size=(3, 6))
    truth[0, 2] = np.radians(-200.0)  # only representable as -200°, not as +160°
    poses = B.P.mdh_fk_batch(truth)
    wl = B.Workload("t", "test", poses, truth, None, None, False, hsr_ctx)
    job = B.Job(_Peer(), "all", np.ones(3, bool))
    principal = B.wrap(truth)  # what a peer that ignores the limits returns
    wrong = truth[1] + 0.01
    plain = truth[2].copy()
    job.idx = [0, 1, 2]
    job.q = [[principal[0], principal[0] + 2 * math.pi * np.eye(6)[5]],  # the same, twice
             [truth[1], wrong],
             [plain]]
    rows = B.judge_solutions(job, wl)
    (i0, n0, good0, w0, o0), (i1, n1, good1, w1, o1), (_, _, good2, w2, _) = rows
    assert (n0, len(good0), w0, o0) == (2, 1, 0, 0)
    assert np.allclose(good0[0], truth[0], atol=1e-12)  # shifted back to -200°
    assert (n1, len(good1), w1) == (2, 1, 1)
    assert len(good2) == 1 and w2 == 0
    # the same peer with limits it claims to apply: -200° given as +160° is outside them
    job.entry.applies_limits = True
    (_, _, good0, w0, o0), *_ = B.judge_solutions(job, wl)
    assert (len(good0), w0, o0) == (0, 0, 2)


def _st(median, **kw):
    st = {"median_us": median, "interleaved_us": median * 1.5, "complete": 1.0,
          "wrong_fraction": 0.0, "wrong_solutions": 0, "total_solutions": 80,
          "in_limits": 1.0}
    st.update(kw)
    st["baseline"] = B.qualifies(st, "all")
    return st


def test_a_fast_peer_with_wrong_or_missing_solutions_is_not_the_baseline():
    rows = {
        "offsetik_all:all": _st(10.0),
        "eaik:all": _st(1.0, complete=0.5),                 # fastest, misses solutions
        "ikgeo:all": _st(2.0, wrong_fraction=0.2),          # then wrong answers
        "pyikgeo:all": _st(4.0),                            # verified: the baseline
        "_union": {"total": 80},
    }
    arms = {"ur5": {"ok": True, "rows": rows}}
    t1 = next(t for t in B.evaluate_targets(arms, {"ok": False}) if t["target"] == "1")
    assert t1["peer_row"] == "pyikgeo:all"
    assert t1["measured"] == pytest.approx(4.0 / 10.0)
    assert t1["verdict"] == "missed"
    assert "eaik:all" in t1["note"] and "ikgeo:all" in t1["note"]
    # with offsetik 2.5x faster than the verified peer the target is met
    rows["offsetik_all:all"] = _st(1.6)
    t1 = next(t for t in B.evaluate_targets(arms, {"ok": False}) if t["target"] == "1")
    assert t1["measured"] == pytest.approx(2.5) and t1["verdict"] == "met"
    # ... but not when offsetik itself misses a solution
    rows["offsetik_all:all"] = _st(1.6, complete=0.999)
    t1 = next(t for t in B.evaluate_targets(arms, {"ok": False}) if t["target"] == "1")
    assert t1["verdict"] == "missed"
    # no verified peer at all: no verdict
    for k in ("pyikgeo:all",):
        rows[k] = _st(4.0, complete=0.2)
    t1 = next(t for t in B.evaluate_targets(arms, {"ok": False}) if t["target"] == "1")
    assert t1["verdict"] == "not measured"
