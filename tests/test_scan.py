"""The kernel's theta6 scan (``src/kernel/scan.cpp``): the completeness of ``Arm.ik_all``.

The reference is the test's own oracle (:func:`_oracle.all_solutions`): damped Newton on
the test's forward kinematics from hundreds of random starts, deduplicated modulo 2 pi.
It knows nothing of the solver's structure.  Then singular and degenerate poses, where
the flags and the absence of floods and duplicates are checked.
"""

from __future__ import annotations

import math

import _oracle as O
import numpy as np
import pytest

import offsetik

HSR_CHAIN = O.Chain.from_mdh(O.HSR_ROWS, O.HSR_LOWER, O.HSR_UPPER)
OTHER_CHAIN = O.Chain.from_mdh(O.OTHER_ROWS, O.OTHER_LOWER, O.OTHER_UPPER)
N_STARTS = 600


@pytest.fixture(scope="module")
def other_arm(tmp_path_factory):
    path = tmp_path_factory.mktemp("scan") / "other_offset.urdf"
    path.write_text(O.chain_urdf(OTHER_CHAIN, "other_offset"))
    return offsetik.Arm.from_urdf(path)


@pytest.fixture(scope="module")
def ur5_chain(ur5):
    return O.Chain.from_urdf(ur5.urdf_path)


def compare(arm, chain, T, rng_seed, q_true=None):
    """(solver-only, oracle-only, solver results, oracle in-limit solutions)."""
    res = arm.ik_all(T)
    ora = O.in_limit_solutions(chain, T, n_starts=N_STARTS, rng=rng_seed,
                               extra_starts=None if q_true is None else q_true)
    s_only = [r.q for r in res if not any(O.same_mod_2pi(r.q, o) for o in ora)]
    o_only = [o for o in ora if not any(O.same_mod_2pi(r.q, o) for r in res)]
    return s_only, o_only, res, ora


def verified(chain, T, res):
    for r in res:
        pe, oe = chain.errors(r.q, T)
        assert pe < 1e-10 and oe < 1e-10, (r.q, pe, oe)
        assert O.in_limits(r.q, chain.lower, chain.upper)
        assert r.success and np.all(np.isfinite(r.q))


def no_duplicates(res):
    for i, a in enumerate(res):
        for b in res[i + 1:]:
            assert not O.same_mod_2pi(a.q, b.q, 1e-6), ("duplicate", a.q, b.q)


# ----------------------------------------------------------------------------- counts vs oracle
def _counts_agree(arm, chain, seed, n, label):
    rng = np.random.default_rng(seed)
    bad = []
    hist = {}
    for k, q in enumerate(arm.random_q(n, rng)):
        T = chain.fk(q)
        s_only, o_only, res, ora = compare(arm, chain, T, 1000 + k, q)
        verified(chain, T, res)
        no_duplicates(res)
        hist[len(ora)] = hist.get(len(ora), 0) + 1
        # a solver-only solution that verifies means the oracle missed it: that would be a
        # bug of the test, reported as such
        assert not s_only, f"oracle missed a verified solution: {s_only} (q={q.tolist()})"
        if o_only:
            bad.append(f"q={q.tolist()}: solver {len(res)}, oracle {len(ora)}, missing "
                       f"{[np.round(x, 5).tolist() for x in o_only]}")
    print(f"\n[stats] {label}: in-limit solution counts (oracle) over {n} poses: "
          f"{dict(sorted(hist.items()))}")
    assert not bad, f"{len(bad)} poses with missing solutions: {bad[:3]}"


def test_counts_agree_with_the_oracle_hsr(hsr):
    _counts_agree(hsr, HSR_CHAIN, 31, 20, "hsr")


def test_counts_agree_with_the_oracle_ur5(ur5, ur5_chain):
    rng = np.random.default_rng(32)
    for q in ur5.random_q(20, rng):
        assert len(ur5.ik_all(ur5_chain.fk(q))) <= 8
    _counts_agree(ur5, ur5_chain, 32, 20, "ur5")


def test_counts_agree_with_the_oracle_other_geometry(other_arm):
    assert other_arm.wrist.kind == "offset"
    assert other_arm.wrist.offset_length == pytest.approx(0.135, abs=1e-9)
    _counts_agree(other_arm, OTHER_CHAIN, 33, 20, "other offset geometry")


def test_more_than_eight_solutions_exist_and_are_found(hsr):
    """docs/errata.md item 4: the offset-wrist arm can have more than 8 solutions (no limits).  An
    unlimited copy of the HSR (continuous joints) must return them all."""
    unlimited = O.Chain.from_mdh(O.HSR_ROWS)
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "hsr_unlimited.urdf"
        path.write_text(O.chain_urdf(unlimited, "hsr_unlimited", continuous=True))
        arm = offsetik.Arm.from_urdf(path)
        rng = np.random.default_rng(34)
        best = 0
        for k, q in enumerate(arm.random_q(40, rng)):
            T = unlimited.fk(q)
            res = arm.ik_all(T)
            verified(unlimited, T, res)
            no_duplicates(res)
            if len(res) > 8:
                ora = O.all_solutions(unlimited, T, N_STARTS, rng=k)
                assert len(ora) == len(res)
                best = max(best, len(res))
        assert best >= 10, "no pose with more than 8 solutions among 40"


# ----------------------------------------------------------------------------- regressions
# Poses where ik_all missed solutions (found with the seeded samples of this file, of
# test_solver.py, of scripts/check_completeness.py and by hypothesis).  Those still failing
# carry the xfail mark; the others were fixed by the scan's handling of branch merges
# (commit 3fe70ca) and stay as regressions.
MISSED = [
    # HSR-BR606: 4 in-limit solutions, the generating configuration (theta6 = -1.9111) is
    # 0.0028 rad in theta6 from another solution (-1.9139); the scan returned 3.
    pytest.param("hsr", [1.74120072, 1.83715285, -1.54234863, -0.21937675, 0.4919237,
                         -1.91109486], id="hsr-close-pair"),
    # HSR-BR606 near the elbow stretched (theta3 = -88.8 deg): 3 in-limit solutions, 2 found.
    pytest.param("hsr", [-1.3262831655841336, 1.4020828500466305, -1.5503951286241464,
                         0.16806688826373217, 1.669085498365587, 1.838849070774832],
                 id="hsr-near-stretched-1"),
    # HSR-BR606, elbow near stretched (theta3 = -89.0 deg): the generating configuration
    # (cond 2.3e3) has a neighbour 0.06 rad away just outside the theta5 limit; ik_all
    # returned 1 of the 2 in-limit solutions (check_completeness.py, seed 20240606).
    pytest.param("hsr", [-1.65131792, 1.25562798, -1.55263104, 0.09901232, 1.66225258,
                         -2.33916142], id="hsr-near-stretched-2"),
    # HSR-BR606: 4 in-limit solutions, ik_all returns 2, the generating configuration is
    # 0.468 rad from the nearest result and 0.023 rad from another solution
    # (check_completeness.py, seed 20240606).
    pytest.param("hsr", [-1.86382971, 2.51697029, -1.12132091, -0.91536415, 0.11594324,
                         -0.32163821], id="hsr-pair-2-of-4"),
    # UR5, well conditioned (cond 469): 8 solutions, ik_all returned 6; the generating
    # configuration was 0.136 rad from the nearest result (check_completeness.py).
    pytest.param("ur5", [5.47269413, 6.00576659, -2.87328021, 6.19626849, -1.32623546,
                         3.32182454], id="ur5-shoulder-pair"),
    # UR5, elbow 6.1e-5 rad from stretched, arm level: 2 solutions (theta3 = +-6.1e-5,
    # elbow up/down, 1.2e-4 apart, sigma_min 1e-5), ik_all returns one (found by
    # test_solver_properties.py's hypothesis search).
    pytest.param("ur5", [0.0, 0.0, -6.103515625e-05, 0.0, 1.0, 0.0], id="ur5-near-stretched"),
    # UR5: 8 solutions, ik_all returns 6, the generating configuration is 0.0153 rad from
    # another solution (cond 3.4e3) (check_completeness.py, seed 20240606, final run).
    pytest.param("ur5", [0.92924849, -0.63888559, -2.20642786, 0.06155132, -1.16211532,
                         0.83759279], id="ur5-pair-6-of-8"),
    # UR5, elbow 8.5e-5 rad from stretched (σ_min 5.7e-6): the elbow up/down pair 1.7e-4
    # apart came back converged to the pose tolerance (error 3.9e-11) but 2.2e-6 rad in θ3
    # from the exact roots; two more Newton steps (solver.POLISH_BELOW) reach them.
    pytest.param("ur5", [2.15166189, 1.94697473, 8.50899663e-05, 2.06083617, -3.06723735,
                         -1.69598071], id="ur5-near-stretched-2"),
    # UR5: the two shoulder branches almost merge (theta1 = -1.0443 / -1.1350): 8 solutions
    # in 4 close pairs, the scan returned 6 (earlier versions 2).
    pytest.param("ur5", [5.14815436, -3.66801081, -2.95944355, 3.41470443, -4.86329362,
                         -1.67717809], id="ur5-shoulder-merge"),
    # HSR, q4 0.5 deg from its limit, elbow 0.014 rad of theta6 from a merge: a pair of
    # roots 0.0043 rad apart in one grid step, the second next to the merge.  The quick
    # bracket refinement landed between them and Newton polished it onto the merge-side
    # root, which the merge search also found: the in-limit solution was lost, and ik
    # reported "violates q4 by 0.0006 rad" (1 in 1e5 random poses).
    pytest.param("hsr", [2.013355410607859, 1.0395536935028724, -3.5200583137215453,
                         1.5617625905982924, 0.8018766839400744, -0.47040808070013096],
                 id="hsr-pair-next-to-merge"),
    # HSR, a root pair 0.008-0.04 rad apart between a shoulder merge and the first grid
    # sample past it (shoulder margin 3e-5 to 3.5e-4 m): f bulges to within ~1e-5 of zero
    # there, with the same sign at the merge and at the sample, so neither a sign change
    # nor the merge's own extremum test saw it; one of the pair was returned (4 in 30 000
    # random poses, arm.random_q(15000, 101/102)).  Found now among the ARC_SUB samples.
    pytest.param("hsr", [-1.256907829451439, 0.9012619935795189, -3.218768270139875,
                         0.751204941507559, -1.2910901259222485, -0.6565025015976196],
                 id="hsr-pair-in-arc-1"),
    pytest.param("hsr", [1.327122057562692, 2.632475663051647, -1.0549295377546213,
                         1.2211855876124154, -1.5913936882074755, -2.542619101997354],
                 id="hsr-pair-in-arc-2"),
    pytest.param("hsr", [0.4563366176134904, 0.6412173596062941, -1.7703011189927058,
                         0.49017945021626597, 0.391965320282313, 2.027899491321608],
                 id="hsr-pair-in-arc-3"),
    pytest.param("hsr", [-0.4567113010007118, 2.5876510365509406, -0.9756298160333499,
                         -1.2300046496046009, -0.8872818689972277, 1.0196662552874471],
                 id="hsr-pair-in-arc-4"),
    pytest.param("hsr", [-0.858346805588, 2.581312168383, -1.008582726159, -1.012192196289,
                         0.187649400068, 3.084042885508], id="hsr-pair-in-arc-5"),
    # HSR, three roots within 0.008 rad of theta6 next to a shoulder merge: one at the
    # merge and a pair 7.5e-4 apart (f rises to ~1e-7 between them) in the same half of
    # the arc; the half's ends differ in sign, so its single bracket found only one
    # (1 in 40 000, arm.random_q(40000, 204)[35183]).
    pytest.param("hsr", [-2.38541954975761, 2.5149430696609407, -0.660688727937877,
                         -1.1965125024671697, 0.016175834404029477, 0.9666159916642387],
                 id="hsr-triple-in-arc"),
    # HSR, wrist centre 1.3e-7 m inside the shoulder merge: two solutions 1.25e-4 rad apart
    # (sigma_min 9e-6), both polished slowly; refined and polished again, one landed on
    # the other and was lost (1 in 40 000, arm.random_q(40000, 205)[20206]).
    pytest.param("hsr", [2.53876695179958, 0.9554852805403066, -3.3705744413523413,
                         1.2979620326504824, -1.4590041429407914, 0.7141468877734267],
                 id="hsr-pair-at-shoulder-merge"),
    # HSR, three roots within 0.02 rad of theta6 near a cusp of the solution set (sigma_min
    # 1e-5 to 1e-6; poses built 1e-4 / 1e-5 rad from det J = 0 along a random line of joint
    # space).  Two of the three share a grid cell, so the cell holding the pair shows no
    # sign change and the one beside it one; or all three share the bracket's cell.  Found
    # now: a sign change with |f| < CLUSTER_F at both ends is resampled finely.
    pytest.param("hsr", [2.55791437377967, 1.3853035483698903, -1.510145276981161,
                         0.5209105369101119, -1.2698988103046218, 0.11789755491170634],
                 id="hsr-cusp-pair-beside-bracket"),
    pytest.param("hsr", [2.557887734442497, 1.3853565463714703, -1.510118625546588,
                         0.5208496149777768, -1.269897452935562, 0.1178849877207514],
                 id="hsr-cusp-three-in-one-cell"),
    pytest.param("hsr", [-2.2267366646406335, 2.1624721082416616, -1.4760672615061086,
                         0.06892742690494598, 0.7991511474200799, -2.6553331089296215],
                 id="hsr-cusp-pair-1e-3-apart"),
    # HSR, a fold pair 7.4e-5 rad apart in theta6 (sigma_min 1.8e-6): both roots of the
    # zero-crossing minimum were polished by Newton onto the same one, not within 1e-6 of
    # each other before the last polish, so neither was refined again.  A root whose
    # Newton result leaves its own bracket is refined fully now.
    pytest.param("hsr", [-0.9463149927201202, 0.7571873635529534, -1.671790850477727,
                         -0.1347995980037279, -0.5625806618477661, -1.1601573051724157],
                 id="hsr-fold-pair-same-landing"),
    # UR5, elbow 4e-6 to 3e-5 rad from stretched: the elbow pair (theta3 = +-eps, 1e-5 to
    # 6e-5 rad apart, both solved to 1e-16) was merged into one result because their
    # midpoint solves the pose to 1e-10; it is kept apart now that the midpoint must also
    # be no worse than the two (4 in 50 000 random poses, arm.random_q(50000, 202)).
    pytest.param("ur5", [5.943971144768309, -3.906577633034178, -2.8215502936745906e-05,
                         -3.1112723384085825, 4.849074526954334, 4.096461478939581],
                 id="ur5-elbow-pair-1"),
    pytest.param("ur5", [2.2797294396582455, -5.5892176282906, -4.361219303028463e-06,
                         5.732251580081311, 2.4088777955899054, -4.110538497800867],
                 id="ur5-elbow-pair-2"),
    pytest.param("ur5", [2.127490147762705, -0.24105400652518227, -1.8683495682569884e-05,
                         5.205209869672334, 3.732847502988264, 2.6362174334877793],
                 id="ur5-elbow-pair-3"),
    pytest.param("ur5", [-0.7758018735460332, -1.6238144656515097, -2.8240855786787478e-05,
                         2.74409624914108, 1.3956680741535505, 1.6376325553857294],
                 id="ur5-elbow-pair-4"),
]


@pytest.mark.parametrize("robot, q", MISSED)
def test_known_missed_poses(robot, q, hsr, ur5, ur5_chain):
    arm, chain = (hsr, HSR_CHAIN) if robot == "hsr" else (ur5, ur5_chain)
    q = np.array(q)
    T = chain.fk(q)
    s_only, o_only, res, _ = compare(arm, chain, T, 0, q)
    verified(chain, T, res)
    no_duplicates(res)
    assert not s_only
    assert any(O.same_mod_2pi(r.q, q) for r in res), "generating configuration missing"
    assert not o_only, f"missing {o_only}"


UNLIMITED_MISSED = [
    # HSR-BR606 without limits (continuous joints): an odd number of solutions returned,
    # the oracle finds one more (check_completeness.py's parity check, final run)
    [-1.80373677, 0.77092488, -1.71853948, 0.12917465, 0.57467213, 2.61622024],   # 5 of 6
    [1.27088388, 2.45169069, -0.4771809, -1.43028556, -0.58647925, -2.64522818],  # 5 of 6
    [-1.84537292, 1.15386338, -3.79619028, -0.60905506, 1.11953013, 0.52007839],  # 7 of 8
]


@pytest.fixture(scope="module")
def unlimited_hsr(tmp_path_factory):
    chain = O.Chain.from_mdh(O.HSR_ROWS)
    path = tmp_path_factory.mktemp("scan") / "hsr_unlimited.urdf"
    path.write_text(O.chain_urdf(chain, "hsr_unlimited", continuous=True))
    return offsetik.Arm.from_urdf(path), chain


@pytest.mark.parametrize("q", UNLIMITED_MISSED)
def test_known_missed_poses_without_limits(unlimited_hsr, q):
    arm, chain = unlimited_hsr
    q = np.array(q)
    T = chain.fk(q)
    s_only, o_only, res, _ = compare(arm, chain, T, 0, q)
    verified(chain, T, res)
    assert not s_only
    assert len(res) % 2 == 0, f"odd number of solutions ({len(res)})"
    assert not o_only, f"missing {o_only}"


# ----------------------------------------------------------------------------- singular poses
RECT_T6 = (0.0, 30.0, -60.0, -120.0, 150.0, 180.0)


def test_rectangle_start_pose(hsr):
    """Section 3.2's start pose (0, 90, 0, -90, 0, theta6) deg; theta6 is missing in the
    paper (docs/errata.md item 6), so several values are tried.  theta5 = 0 aligns axes 4 and 6,
    and at this q the Jacobian is singular (a double root: two solutions merge), with
    theta4 exactly on its -90 deg limit (there the root is only known to ~sqrt(eps) along
    the null direction and lands ~1e-8 rad past the limit: Solver._onto_limits puts it back
    on the limit and polishes the other joints).  Note: the tool z axis here is horizontal (+X of
    the base), not vertical."""
    failures = []
    for t6 in RECT_T6:
        q = np.radians([0, 90, 0, -90, 0, t6])
        T = HSR_CHAIN.fk(q)
        assert np.allclose(T[:3, 2], (1, 0, 0), atol=1e-12)
        J, _ = HSR_CHAIN.jacobian(q[None])
        assert np.linalg.svd(J[0], compute_uv=False)[-1] < 1e-12  # singular
        res = hsr.ik_all(T)
        verified(HSR_CHAIN, T, res)
        no_duplicates(res)
        assert 1 <= len(res) <= 8
        r = hsr.ik(T)
        assert r.success
        pe, oe = HSR_CHAIN.errors(r.q, T)
        assert pe < 1e-10 and oe < 1e-10
        if not any(O.same_mod_2pi(x.q, q, 1e-6) for x in res):
            failures.append(t6)
    assert not failures, f"generating configuration missing for theta6 = {failures} deg"



def test_rectangle_start_pose_with_q_ref(hsr):
    """With q_ref = the start pose itself, ik returns a configuration that reproduces it and
    lies within the limits, and is the start pose up to the pose's own indeterminacy."""
    for t6 in RECT_T6:
        q = np.radians([0, 90, 0, -90, 0, t6])
        T = HSR_CHAIN.fk(q)
        r = hsr.ik(T, q)
        assert r.success
        pe, oe = HSR_CHAIN.errors(r.q, T)
        assert pe < 1e-10 and oe < 1e-10
        assert O.in_limits(r.q, HSR_CHAIN.lower, HSR_CHAIN.upper)
        assert np.max(np.abs(r.q - q)) < 1e-6, (t6, r.q - q, r.branch)


def test_ur5_wrist_singular_family(ur5, ur5_chain):
    """theta5 = 0 on the UR5: axes 2, 3, 4, 6 parallel, a one-parameter family of
    solutions.  ik_all must return a few representatives (no flood), each verified, at least
    one flagged singular; ik with q_ref = q_true reproduces the pose, flagged."""
    rng = np.random.default_rng(41)
    for q in ur5.random_q(8, rng):
        q = q.copy()
        q[4] = 0.0
        T = ur5_chain.fk(q)
        res = ur5.ik_all(T)
        verified(ur5_chain, T, res)
        no_duplicates(res)
        assert 1 <= len(res) <= 8, len(res)
        assert any(r.singular for r in res)
        # a singular representative really is on a family: moving theta2/3/4/6 along the
        # null space keeps the pose (checked by the test's FK)
        rep = next(r for r in res if r.singular)
        J, _ = ur5_chain.jacobian(rep.q[None])
        s = np.linalg.svd(J[0], compute_uv=False)
        assert s[-1] < 1e-9
        r = ur5.ik(T, q)
        assert r.success, r
        pe, oe = ur5_chain.errors(r.q, T)
        assert pe < 1e-10 and oe < 1e-10
        # the nearest result is the generating q or another member of its family: same
        # theta1 and theta5 (the family moves theta2, theta3, theta4, theta6)
        assert O.angle_diff(r.q[0], q[0]) < 1e-6 and O.angle_diff(r.q[4], q[4]) < 1e-6


def _same_set_mod_2pi(a, b) -> bool:
    return len(a) == len(b) and all(any(O.same_mod_2pi(x.q, y.q) for y in b) for x in a)


@pytest.mark.parametrize("noise", [0.05, 0.3])
def test_ur5_wrist_singular_ik_is_the_family_point_nearest_q_ref(ur5, ur5_chain, noise):
    """At theta5 = 0 the solutions form one-parameter families; ik(T, q_ref) must return the
    in-limit solution nearest q_ref, so never one farther from q_ref than the generating
    configuration (itself a member of a family).  Before, 445 of 1000 such calls returned
    the family's representative instead (up to 5.4 rad farther).  ik_all's representatives
    do not depend on q_ref."""
    rng = np.random.default_rng(43)
    farther = []
    for q in ur5.random_q(40, rng):
        q = q.copy()
        q[4] = 0.0
        T = ur5_chain.fk(q)
        q_ref = q + rng.normal(0.0, noise, 6)
        r = ur5.ik(T, q_ref)
        assert r.success, (r.reason, r.detail)
        pe, oe = ur5_chain.errors(r.q, T)
        assert pe < 1e-10 and oe < 1e-10
        assert O.in_limits(r.q, ur5_chain.lower, ur5_chain.upper)
        excess = np.linalg.norm(r.q - q_ref) - np.linalg.norm(q - q_ref)
        if excess > 1e-6:
            farther.append((q.tolist(), excess))
        assert _same_set_mod_2pi(ur5.ik_all(T), ur5.ik_all(T, q_ref=q_ref))
    assert not farther, f"{len(farther)} of 40 farther than the generating q: {farther[:2]}"


def test_ur5_wrist_singular_ik_with_q_ref_is_flagged(ur5, ur5_chain):
    rng = np.random.default_rng(41)
    unflagged = []
    for q in ur5.random_q(8, rng):
        q = q.copy()
        q[4] = 0.0
        T = ur5_chain.fk(q)
        r = ur5.ik(T, q)
        assert r.success
        if not r.singular:
            unflagged.append((q.tolist(), r.branch))
    assert not unflagged, f"not flagged singular: {unflagged[:3]}"


def test_ur5_wrist_singular_family_members_are_exact(ur5, ur5_chain):
    """Each singular representative is verified; and the oracle sees many distinct
    solutions near it (a continuum), so 'few representatives' is a choice, not a miss."""
    q = np.array([0.3, -1.1, 1.4, -0.8, 0.0, 0.6])
    T = ur5_chain.fk(q)
    res = ur5.ik_all(T)
    verified(ur5_chain, T, res)
    assert len(res) <= 8
    ora = O.all_solutions(ur5_chain, T, 400, rng=0)
    assert len(ora) > 20  # a family: Newton lands on many different members


DOUBLY_SINGULAR = [
    pytest.param([0.7, 0.0, 0.0, -math.pi / 2, 0.0, 0.4], id="out-of-reach"),
    pytest.param([0.0, 0.0, 0.0, -math.pi / 2, 0.0, 0.0], id="no-solution-0-over-0"),
    pytest.param([0.0, 0.0, 0.0, 4.75, 0.0, 0.0], id="unflagged-0-over-0"),  # hypothesis
    pytest.param([0.0, 0.0, 0.0, 4.75, 0.0, 1.0], id="unflagged"),
]


@pytest.mark.parametrize("q", DOUBLY_SINGULAR)
def test_ur5_stretched_elbow_and_wrist_singular(ur5, ur5_chain, q):
    """UR5 with the elbow stretched (theta3 = 0) and the wrist singular (theta5 = 0), the arm
    level (theta2 = 0): the Jacobian has corank 2.  On the elbow's branches f vanishes for
    every theta6 (the theta5 = 0 family) while the wrist centre is out of reach everywhere
    but where the reach excess touches zero; that point represents the family.  Before,
    the clamped samples gave hundreds of spurious roots and ik_all returned [] ("out of
    reach by 2.8e-06 m") or unflagged members."""
    q = np.array(q)
    T = ur5_chain.fk(q)
    r = ur5.ik(T)
    assert r.success, (r.reason, r.detail)
    res = ur5.ik_all(T)
    assert res
    verified(ur5_chain, T, res)
    assert len(res) <= 8
    assert any(x.singular for x in res)  # a pose with theta5 = 0 is a family on the UR5
    ora = O.dedup(O.in_limit_solutions(ur5_chain, T, n_starts=N_STARTS, rng=3), 1e-3)
    # every isolated solution of the oracle is returned (the family's members are many)
    for o in ora:
        J, _ = ur5_chain.jacobian(o[None])
        if np.linalg.svd(J[0], compute_uv=False)[-1] > 1e-6:
            assert any(O.same_mod_2pi(x.q, o, 1e-6) for x in res), o


@pytest.mark.parametrize("theta3", [0.0, math.pi, -math.pi])
def test_ur5_elbow_stretched_and_folded(ur5, ur5_chain, theta3):
    """theta3 = 0 (stretched) and +-pi (folded): the generating configuration is found.

    There the elbow-up and elbow-down solutions merge into a double root: the pose error
    grows only quadratically with the distance along the merging direction, so a result
    meeting tol = 1e-10 on the pose may sit ~1e-5 rad from the exact root (the test's own
    oracle lands up to 2e-5 away too).  Hence the joint-space tolerance of 1e-4 rad here,
    and results closer than that count as duplicates."""
    rng = np.random.default_rng(42)
    for q in ur5.random_q(6, rng):
        q = q.copy()
        q[2] = theta3
        T = ur5_chain.fk(q)
        res = ur5.ik_all(T)
        verified(ur5_chain, T, res)
        for i, a in enumerate(res):
            for b in res[i + 1:]:
                assert not O.same_mod_2pi(a.q, b.q, 1e-4), ("near-duplicate", a.q, b.q)
        assert len(res) <= 8
        assert any(O.same_mod_2pi(r.q, q, 1e-4) for r in res), (q, [r.q for r in res])
        ora = O.dedup(O.in_limit_solutions(ur5_chain, T, n_starts=N_STARTS, rng=1), 1e-3)
        assert len(ora) == len(res), (len(ora), len(res))
        r = ur5.ik(T, q)
        assert r.success and np.max(O.angle_diff(r.q, q)) < 1e-4


def _shoulder_q(q2: float, q1=0.3, wrist=(0.4, 0.7, -0.2)) -> np.ndarray:
    """An HSR configuration whose wrist centre O4 lies exactly at the shoulder-offset radius
    d2 + d3 from axis 1: from Eq. (6) that needs d4 s23 + a2 c2 = 0."""
    a2, d4 = O.HSR_A2, O.HSR_D4
    q3 = math.asin(-a2 * math.cos(q2) / d4) - q2
    return np.array([q1, q2, q3, *wrist])


@pytest.mark.parametrize("q2_deg", [60.0, 90.0, 120.0])
def test_hsr_shoulder_singularity(hsr, q2_deg):
    q = _shoulder_q(math.radians(q2_deg))
    assert O.in_limits(q, HSR_CHAIN.lower, HSR_CHAIN.upper)
    frames, _ = HSR_CHAIN.frames(q[None])
    o4 = frames[3][0, :3, 3]
    assert math.hypot(o4[0], o4[1]) == pytest.approx(0.096 + 0.1265, abs=1e-12)
    T = HSR_CHAIN.fk(q)
    s_only, o_only, res, _ = compare(hsr, HSR_CHAIN, T, 0, q)
    verified(HSR_CHAIN, T, res)
    no_duplicates(res)
    assert any(O.same_mod_2pi(r.q, q, 1e-6) for r in res)
    assert not s_only and not o_only, (s_only, o_only)
    r = hsr.ik(T, q)
    assert r.success and np.max(np.abs(r.q - q)) < 1e-6


LIMIT_POSES = {
    "lower": O.HSR_LOWER,
    "upper": O.HSR_UPPER,
    "mixed_lo_hi": np.where(np.arange(6) % 2 == 0, O.HSR_LOWER, O.HSR_UPPER),
    "mixed_hi_lo": np.where(np.arange(6) % 2 == 1, O.HSR_LOWER, O.HSR_UPPER),
    "q3_lower_rest_mid": np.array([0.2, 1.0, O.HSR_LOWER[2], 0.3, -0.5, 1.0]),
    "q5_upper_q2_lower": np.array([-0.5, O.HSR_LOWER[1], -1.0, 0.4, O.HSR_UPPER[4], -2.0]),
}


@pytest.mark.parametrize("label", sorted(LIMIT_POSES))
def test_poses_at_joint_limits(hsr, label):
    q = np.array(LIMIT_POSES[label], float)
    T = HSR_CHAIN.fk(q)
    res = hsr.ik_all(T)
    verified(HSR_CHAIN, T, res)
    no_duplicates(res)
    assert any(O.same_mod_2pi(r.q, q, 1e-6) for r in res), label
    r = hsr.ik(T, q)
    assert r.success and np.max(np.abs(r.q - q)) < 1e-6


# ----------------------------------------------------------------------------- windowed scan
@pytest.mark.parametrize("robot", ["hsr", "ur5"])
def test_windowed_scan_finds_every_root_of_the_full_scan_in_its_arc(robot, hsr, ur5):
    """The kernel's θ6 search with a window evaluates only the arc's grid samples: every
    root the whole-turn search returns strictly inside the arc must be among its roots
    (same branch, same θ6 to 1e-9)."""
    from offsetik import _core

    arm = hsr if robot == "hsr" else ur5
    rng = np.random.default_rng(95)
    checked = 0
    for q in arm.random_q(120, rng):
        T = arm.fk(q)
        sc = _core.scan_candidates(arm.kernel, T)
        full = list(zip(sc["t6"], sc["branch"], sc["family"], sc["bracket"]))
        centre, half = rng.uniform(-math.pi, math.pi), rng.uniform(0.02, 0.6)
        part = _core.scan_candidates(arm.kernel, T, window=np.array([centre, half]))
        if part is None:  # a family crosses the arc: the caller searches the whole turn
            continue
        part = list(zip(part["t6"], part["branch"], part["family"]))
        for t, b, _, _ in full:
            off = (t - centre + math.pi) % (2 * math.pi) - math.pi
            if abs(off) < half - 1e-6:
                checked += 1
                assert any(b2 == b and abs((t2 - t + math.pi) % (2 * math.pi) - math.pi) < 1e-9
                           for t2, b2, _ in part), (q.tolist(), centre, half, t, b)
    assert checked > 20
