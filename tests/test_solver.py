"""The solver on real arms: ``Arm.ik`` and ``Arm.ik_all`` against the test's own kinematics.

Arms: the HSR-BR606 (FK from Table I, MDH, written in :mod:`_oracle`), the UR5 of
example-robot-data (FK by the test's own URDF reader, cross-checked against yourdfpy and
against the UR5 standard-DH table), and an odd-frames arm written here (HSR geometry with
rotated link frames, rpy on every origin, an axis ``0 -1 0``, a base offset and a tool
offset with rpy; FK = base . Table I . tool, cross-checked against yourdfpy).

Run with ``-s`` to see the measured numbers (lines starting with ``[stats]``).
"""

from __future__ import annotations

import math

import _oracle as O
import numpy as np
import pytest

import offsetik
from offsetik.results import Reason

POS_TOL = 1e-10  # metres
ROT_TOL = 1e-10  # radians
PAPER_MAX_ITER = {1e-5: 5, 1e-6: 9, 1e-7: 12}  # Fig. 9 of the paper
POSE_A = np.radians([20, 90, 30, 10, -90, 0])
POSE_B = np.radians([-80, 50, 15, -80, 0, 10])


# ----------------------------------------------------------------------------- arms
@pytest.fixture(scope="module")
def odd_case(tmp_path_factory):
    text, chain = O.odd_hsr_urdf()
    path = tmp_path_factory.mktemp("solver") / "odd_hsr.urdf"
    path.write_text(text)
    return offsetik.Arm.from_urdf(path), chain


@pytest.fixture(scope="module")
def spherical_case(tmp_path_factory):
    chain = O.Chain.from_mdh(O.HSR_SPHERICAL_ROWS, O.HSR_LOWER, O.HSR_UPPER)
    path = tmp_path_factory.mktemp("solver") / "hsr_spherical.urdf"
    path.write_text(O.chain_urdf(chain, "hsr_spherical"))
    return offsetik.Arm.from_urdf(path), chain


HSR_CHAIN = O.Chain.from_mdh(O.HSR_ROWS, O.HSR_LOWER, O.HSR_UPPER)


@pytest.fixture(scope="module")
def ur5_chain(ur5):
    return O.Chain.from_urdf(ur5.urdf_path)


@pytest.fixture(params=["hsr", "ur5", "odd"])
def case(request, hsr, ur5, ur5_chain, odd_case):
    """(name, arm, independent chain, number of random poses to use)."""
    if request.param == "hsr":
        return "hsr", hsr, HSR_CHAIN, 300
    if request.param == "ur5":
        return "ur5", ur5, ur5_chain, 150
    arm, chain = odd_case
    return "odd", arm, chain, 150


def problems(chain: O.Chain, T, results, q_true=None) -> list[str]:
    """Everything wrong with a list of results for pose T (empty when all is well)."""
    out = []
    for r in results:
        pe, oe = chain.errors(r.q, T)
        if not (pe < POS_TOL and oe < ROT_TOL):
            out.append(f"result {np.round(r.q, 6).tolist()} misses the pose by {pe:.2e} m, {oe:.2e} rad")
        if not O.in_limits(r.q, chain.lower, chain.upper):
            out.append(f"result {np.round(r.q, 6).tolist()} is outside the limits")
        if not r.success or not np.all(np.isfinite(r.q)):
            out.append(f"result {np.round(r.q, 6).tolist()} has success={r.success}")
    for i, a in enumerate(results):
        for b in results[i + 1:]:
            if O.same_mod_2pi(a.q, b.q, 1e-6):
                out.append(f"duplicate {np.round(a.q, 6).tolist()}")
    if q_true is not None and not any(O.same_mod_2pi(r.q, q_true, 1e-6) for r in results):
        out.append(f"generating q {q_true.tolist()} not among the {len(results)} results")
    return out


# ----------------------------------------------------------------------------- the oracle itself
def test_reference_fk_agrees_with_yourdfpy(ur5, ur5_chain, odd_case):
    from conftest import load_yourdfpy

    rng = np.random.default_rng(1)
    sdh = O.Chain.from_sdh(O.UR5_SDH, base=O.homog(O.rot_z(math.pi)))
    y5 = load_yourdfpy(ur5.urdf_path)
    for q in ur5.random_q(20, rng):
        y5.update_cfg(dict(zip(ur5.joint_names, q)))
        Ty = np.asarray(y5.get_transform("tool0", "world"))
        assert np.abs(ur5_chain.fk(q) - Ty).max() < 1e-13
        # the UR5 URDF rounds pi/2 to 1.570796325: standard DH agrees to ~1e-11
        assert np.abs(sdh.fk(q) - Ty).max() < 1e-10
    arm, chain = odd_case
    yo = load_yourdfpy(arm.urdf_path)
    parsed = O.Chain.from_urdf(arm.urdf_path)
    _, base = O.odd_hsr_chain()
    tool = O.homog(O.rpy_matrix(0.5, -0.3, 1.1), (0.01, 0.02, 0.15))
    for q in HSR_CHAIN.lower + (HSR_CHAIN.upper - HSR_CHAIN.lower) * rng.random((20, 6)):
        yo.update_cfg(dict(zip(arm.joint_names, q)))
        Ty = np.asarray(yo.get_transform("tool0", "world"))
        Tmdh = base @ HSR_CHAIN.fk(q) @ tool
        assert np.abs(chain.fk(q) - Tmdh).max() < 1e-13
        assert np.abs(parsed.fk(q) - Tmdh).max() < 1e-13
        assert np.abs(Ty - Tmdh).max() < 1e-13


def test_hsr_table_one_reference_point():
    """docs/errata.md item 1: FK of Table I at Pose A puts O4 at (589.199, -22.329, 1041.25) mm."""
    frames, _ = HSR_CHAIN.frames(POSE_A[None])
    np.testing.assert_allclose(frames[3][0, :3, 3] * 1e3, (589.199, -22.329, 1041.25), atol=2e-3)


# ----------------------------------------------------------------------------- random poses
def test_ik_all_contains_the_generating_configuration(case):
    name, arm, chain, n = case
    rng = np.random.default_rng({"hsr": 606, "ur5": 5, "odd": 7}[name])
    Q = arm.random_q(n, rng)
    bad = []
    counts = []
    for q in Q:
        T = chain.fk(q)
        res = arm.ik_all(T)
        counts.append(len(res))
        bad.extend(problems(chain, T, res, q))
        assert all(r.complete for r in res)
    print(f"\n[stats] {name}: ik_all over {n} poses: solutions per pose "
          f"{dict(zip(*np.unique(counts, return_counts=True)))}")
    assert not bad, f"{len(bad)} problems, first: {bad[:5]}"


def test_ik_without_q_ref_solves_random_poses(case):
    name, arm, chain, n = case
    rng = np.random.default_rng({"hsr": 61, "ur5": 51, "odd": 71}[name])
    for q in arm.random_q(n // 3, rng):
        T = chain.fk(q)
        r = arm.ik(T)
        assert r.success and r.reason in (Reason.CONVERGED, Reason.ANALYTIC), r
        assert not problems(chain, T, [r])
        assert r.position_error < POS_TOL and r.orientation_error < ROT_TOL


def test_ik_with_q_ref_returns_the_nearest_solution(case):
    """q_ref = q_true + uniform noise of +-0.05 rad: the result must be q_true or a genuine
    in-limit solution at least as close to q_ref as q_true (near singular poses two
    solutions can both lie within the noise)."""
    name, arm, chain, n = case
    rng = np.random.default_rng({"hsr": 62, "ur5": 52, "odd": 72}[name])
    exact = closer = 0
    bad = []
    for q in arm.random_q(n, rng):
        T = chain.fk(q)
        q_ref = q + rng.uniform(-0.05, 0.05, 6)
        r = arm.ik(T, q_ref)
        msgs = problems(chain, T, [r])
        if msgs:
            bad.append(f"q={q.tolist()} q_ref={q_ref.tolist()}: {msgs}")
            continue
        if np.max(np.abs(r.q - q)) < 1e-6:
            exact += 1
        elif np.linalg.norm(r.q - q_ref) <= np.linalg.norm(q - q_ref) + 1e-9:
            closer += 1
        else:
            bad.append(f"q={q.tolist()} q_ref={q_ref.tolist()}: got {r.q.tolist()} "
                       f"({np.linalg.norm(r.q - q_ref):.4f} from q_ref, q_true is "
                       f"{np.linalg.norm(q - q_ref):.4f}; branch {r.branch})")
    print(f"\n[stats] {name}: ik(T, q_true + noise) returned q_true in {exact}/{n} poses "
          f"({exact / n:.1%}), another solution at least as close in {closer}")
    assert not bad, f"{len(bad)} of {n} not the nearest solution; first: {bad[:3]}"


def _nearest_in_limits(q, q_ref, lower, upper):
    """The 2π-equivalent of ``q`` within the limits nearest ``q_ref`` (joint by joint), or
    None when some joint has none."""
    out = np.empty(6)
    for j in range(6):
        xs = [q[j] + k * O.TWO_PI for k in range(-2, 3)]
        xs = [x for x in xs if lower[j] - 1e-9 <= x <= upper[j] + 1e-9]
        if not xs:
            return None
        out[j] = min(xs, key=lambda x: abs(x - q_ref[j]))
    return out


@pytest.mark.parametrize("noise", [0.15, 0.4])
@pytest.mark.parametrize("robot", ["hsr", "ur5"])
def test_ik_with_far_q_ref_is_nearest_by_the_oracle(robot, noise, hsr, ur5, ur5_chain):
    """q_ref up to ``noise`` rad per joint from a solution (other solutions can be nearer;
    0.15 exercises the windowed θ6 search of the warm path, 0.4 mostly the full one):
    ``ik(T, q_ref)`` must return a solution no farther from q_ref than the nearest in-limit
    solution of the test's own multi-start Newton oracle."""
    arm, chain = (hsr, HSR_CHAIN) if robot == "hsr" else (ur5, ur5_chain)
    rng = np.random.default_rng((81 if robot == "hsr" else 82) + int(100 * noise))
    bad = []
    other = 0
    for q in arm.random_q(15, rng):
        T = chain.fk(q)
        q_ref = np.clip(q + rng.uniform(-noise, noise, 6), arm.lower, arm.upper)
        sols = O.in_limit_solutions(chain, T, n_starts=300, rng=rng, extra_starts=q)
        reps = [x for x in (_nearest_in_limits(s, q_ref, chain.lower, chain.upper)
                            for s in sols) if x is not None]
        best = min(float(np.linalg.norm(x - q_ref)) for x in reps)
        r = arm.ik(T, q_ref)
        msgs = problems(chain, T, [r])
        d = float(np.linalg.norm(r.q - q_ref))
        if msgs or d > best + 1e-9:
            bad.append(f"q_ref={q_ref.tolist()}: {msgs or ''} got {d:.4f}, oracle {best:.4f}")
        other += bool(np.max(np.abs(r.q - q)) > 1e-6)
    print(f"\n[stats] {robot}: with q_ref {noise} rad off, {other}/15 answers were a nearer "
          "solution than the one q_ref was drawn around")
    assert not bad, bad


@pytest.mark.parametrize("robot", ["hsr", "ur5"])
def test_ik_with_q_ref_window_agrees_with_the_full_search(robot, hsr, ur5):
    """The warm path searches only the θ6 arc a nearer solution could lie on and skips
    brackets whose joints 1–3 stay far from q_ref: over many poses its answer must be as
    near to q_ref as the nearest of all solutions from ``ik_all`` (the whole turn)."""
    arm = hsr if robot == "hsr" else ur5
    rng = np.random.default_rng(91 if robot == "hsr" else 92)
    bad = []
    for q in arm.random_q(150, rng):
        T = arm.fk(q)
        q_ref = np.clip(q + rng.uniform(-0.2, 0.2, 6), arm.lower, arm.upper)
        r = arm.ik(T, q_ref)
        every = arm.ik_all(T, q_ref)
        assert r.success and every
        d, best = np.linalg.norm(r.q - q_ref), np.linalg.norm(every[0].q - q_ref)
        if d > best + 1e-9:
            bad.append((q.tolist(), q_ref.tolist(), d, best))
    assert not bad, bad[:3]


@pytest.mark.parametrize("robot", ["hsr", "ur5"])
def test_ik_with_q_ref_not_nearest(robot, hsr, ur5, ur5_chain):
    """nearest=False returns Newton's solution from q_ref when it converges within limits
    and within WARM_RADIUS: verified by the test's own FK, within limits, near q_ref, and
    never nearer than the certified nearest (which it equals most of the time)."""
    from offsetik.config import WARM_RADIUS

    arm, chain = (hsr, HSR_CHAIN) if robot == "hsr" else (ur5, ur5_chain)
    rng = np.random.default_rng(97 if robot == "hsr" else 98)
    same = 0
    for q in arm.random_q(60, rng):
        T = chain.fk(q)
        q_ref = np.clip(q + rng.uniform(-0.2, 0.2, 6), arm.lower, arm.upper)
        fast, best = arm.ik(T, q_ref, nearest=False), arm.ik(T, q_ref)
        assert not problems(chain, T, [fast]), problems(chain, T, [fast])
        assert O.in_limits(fast.q, chain.lower, chain.upper)
        d_fast, d_best = np.linalg.norm(fast.q - q_ref), np.linalg.norm(best.q - q_ref)
        assert d_fast >= d_best - 1e-9
        if fast.branch == "q_ref":
            assert d_fast <= WARM_RADIUS + 1e-12
        same += bool(np.max(np.abs(fast.q - best.q)) < 1e-9)
    assert same >= 50, same
    with pytest.raises(offsetik.InvalidInputError, match="nearest"):
        arm.ik(T, q_ref, nearest="yes")


# ----------------------------------------------------------------------------- the paper's trajectory
def _trajectory(chain):
    Q = O.quintic(POSE_A, POSE_B, 1000)
    return Q, chain.fk(Q)


def test_paper_trajectory_without_q_ref(case):
    _, arm, chain, _ = case
    Q, Ts = _trajectory(chain)
    for q, T in zip(Q, Ts):
        r = arm.ik(T)
        assert r.success
        pe, oe = chain.errors(r.q, T)
        assert pe < POS_TOL and oe < ROT_TOL, (q, r)
        assert O.in_limits(r.q, chain.lower, chain.upper)


def test_paper_trajectory_tracking_with_q_ref(case):
    """q_ref = the previous solution: every point solved, and the interpolated joint path
    itself comes back (consecutive points are 0.4 mrad apart at most), to 1e-6 rad or, near
    a singularity, to what the pose tolerance determines."""
    name, arm, chain, _ = case
    Q, Ts = _trajectory(chain)
    J, _ = chain.jacobian(Q)
    sigma = np.linalg.svd(J, compute_uv=False)[:, -1]
    prev = Q[0]
    its = []
    for q, T, s in zip(Q, Ts, sigma):
        r = arm.ik(T, prev)
        assert r.success
        pe, oe = chain.errors(r.q, T)
        assert pe < POS_TOL and oe < ROT_TOL
        # a pose error of 1e-10 allows a joint error of about 1e-10 / sigma_min: near the
        # UR5's theta5 = 0 at the end of the path (sigma_min ~ 3e-5) that is ~3e-6 rad
        assert np.max(np.abs(r.q - q)) < max(1e-6, 100 * POS_TOL / s), (q, r.q, s)
        its.append(r.iterations)
        prev = r.q
    print(f"\n[stats] {name}: trajectory with q_ref = previous: max {max(its)} iterations, "
          f"mean {np.mean(its):.2f}")


@pytest.mark.parametrize("tol", sorted(PAPER_MAX_ITER))
def test_paper_trajectory_iterations_within_the_papers_maxima(case, tol):
    """Fig. 9: with the paper's seed (Eq. 10) at most 5 / 9 / 12 iterations at tolerance
    1e-5 / 1e-6 / 1e-7.  Ours must not need more, with either seed, on the paper's arm (and
    on the odd-frames copy of it).  On the UR5 the same joint path ends at theta5 = 0, a
    wrist singularity of the UR (axes 2, 3, 4, 6 parallel), and the paper's numbers do not
    apply: there the counts are printed and only convergence is asserted."""
    name, arm, chain, _ = case
    _, Ts = _trajectory(chain)
    out = {}
    for seed in ("paper", "exact"):
        its = []
        for T in Ts:
            r = arm.ik(T, tol=tol, seed=seed)
            assert r.success and r.error < tol
            pe, oe = chain.errors(r.q, T)
            assert pe + oe < tol * (1 + 1e-6) + 1e-15
            its.append(r.iterations)
        out[seed] = (max(its), float(np.mean(its)))
    print(f"\n[stats] {name} tol={tol:g}: paper seed max {out['paper'][0]} mean {out['paper'][1]:.2f}; "
          f"exact seed max {out['exact'][0]} mean {out['exact'][1]:.2f}; paper's maximum "
          f"{PAPER_MAX_ITER[tol]}")
    limit = PAPER_MAX_ITER[tol] if name in ("hsr", "odd") else 30
    assert out["paper"][0] <= limit
    assert out["exact"][0] <= limit


# ----------------------------------------------------------------------------- spherical wrist
def test_spherical_wrist_is_solved_in_closed_form(spherical_case):
    arm, chain = spherical_case
    assert arm.wrist.kind == "spherical"
    rng = np.random.default_rng(9)
    for q in arm.random_q(50, rng):
        T = chain.fk(q)
        r = arm.ik(T)
        assert r.success and r.iterations == 0 and r.reason is Reason.ANALYTIC, r
        pe, oe = chain.errors(r.q, T)
        assert pe < POS_TOL and oe < ROT_TOL
        res = arm.ik_all(T)
        assert not problems(chain, T, res, q)
        assert all(x.iterations == 0 for x in res)
        # a Pieper arm has at most 8 solutions
        assert len(res) <= 8


# ----------------------------------------------------------------------------- seeds
def pure_newton_batch(chain: O.Chain, q0: np.ndarray, T: np.ndarray, tol: float = 1e-10,
                      max_iter: int = 30):
    """The paper's iteration (Eqs. 12-20: dtheta = J^-1 dX, e = |dP| + |dAng|), vectorised,
    written in the test.  Returns (q, iterations, converged)."""
    q = np.array(q0, float)
    n = q.shape[0]
    its = np.zeros(n, int)
    done = np.zeros(n, bool)
    for it in range(max_iter + 1):
        J, Tc = chain.jacobian(q)
        dp = T[:3, 3] - Tc[:, :3, 3]
        dw = O._orientation_error(Tc[:, :3, :3], np.broadcast_to(T[:3, :3], (n, 3, 3)))
        e = np.linalg.norm(dp, axis=1) + np.linalg.norm(dw, axis=1)
        newly = (~done) & (e < tol)
        its[newly] = it
        done |= newly
        if done.all() or it == max_iter:
            break
        act = ~done
        dx = np.concatenate([dp, dw], 1)[act]
        try:
            dq = np.linalg.solve(J[act], dx[:, :, None])[:, :, 0]
        except np.linalg.LinAlgError:
            dq = np.einsum("nij,nj->ni", np.linalg.pinv(J[act]), dx)
        q[act] += dq
    its[~done] = max_iter
    return q, its, done


def test_exact_seed_needs_no_more_iterations_than_the_papers(hsr):
    """Both seeds converge; the exact seed (docs/errata.md item 3) is at least as good.

    Two measurements over random poses within the Table II limits:
    1. the public ``ik`` with ``seed="paper"`` / ``"exact"``: success rate, mean iterations;
    2. docs/errata.md item 5's: the test's own Newton (the paper's undamped iteration) started from
       the seed nearest the generating configuration; how often it converges back to it,
       and in how many iterations.
    """
    solver = hsr.solver
    rng = np.random.default_rng(2024)
    Q = hsr.random_q(200, rng)
    stats = {}
    for seed in ("paper", "exact"):
        succ = 0
        its = []
        back = 0
        back_its = []
        dist = []
        for q in Q:
            T = HSR_CHAIN.fk(q)
            r = hsr.ik(T, seed=seed)
            succ += r.success
            its.append(r.iterations)
            seeds = solver.seeds(T[:3, :3], T[:3, 3], seed)
            d = [float(np.max(O.angle_diff(s.q, q))) for s in seeds]
            k = int(np.argmin(d))
            dist.append(d[k])
            qn, it, ok = pure_newton_batch(HSR_CHAIN, np.array([seeds[k].q]), T)
            if ok[0] and O.same_mod_2pi(qn[0], q, 1e-6):
                back += 1
                back_its.append(int(it[0]))
        n = len(Q)
        stats[seed] = dict(success=succ / n, mean_it=float(np.mean(its)), max_it=max(its),
                           back=back / n, back_it=float(np.mean(back_its)),
                           seed_dist=float(np.median(dist)))
    for seed, s in stats.items():
        print(f"\n[stats] seed={seed}: ik success {s['success']:.1%}, mean iterations "
              f"{s['mean_it']:.2f} (max {s['max_it']}); nearest seed -> q_true by plain Newton "
              f"{s['back']:.1%} in {s['back_it']:.2f} iterations; median seed distance "
              f"{s['seed_dist']:.4f} rad")
    assert stats["paper"]["success"] == 1.0
    assert stats["exact"]["success"] == 1.0
    assert stats["exact"]["mean_it"] <= stats["paper"]["mean_it"]
    assert stats["exact"]["back_it"] <= stats["paper"]["back_it"]
    assert stats["exact"]["back"] >= stats["paper"]["back"]
    assert stats["exact"]["seed_dist"] <= stats["paper"]["seed_dist"]


def test_paper_seed_is_eq_10_at_theta6_zero(hsr):
    """At theta6 = 0 the paper's shift (-d5 along Y6) is exact (docs/errata.md item 3), so the paper
    seed of the branch of q is q itself; away from 0 it is not."""
    solver = hsr.solver
    rng = np.random.default_rng(3)
    for q in hsr.random_q(20, rng):
        q = q.copy()
        q[5] = 0.0
        T = HSR_CHAIN.fk(q)
        seeds = solver.seeds(T[:3, :3], T[:3, 3], "paper")
        assert min(float(np.max(O.angle_diff(s.q, q))) for s in seeds) < 1e-9
        # the exact seed re-solves with the offset turned by its own theta6 (= 0 here); near
        # theta5 = 0 the virtual wrist's arccos loses ~sqrt(eps) of theta5
        exact = solver.seeds(T[:3, :3], T[:3, 3], "exact")
        assert min(float(np.max(O.angle_diff(s.q, q))) for s in exact) < 1e-6


# ----------------------------------------------------------------------------- expand_turns
def test_expand_turns_on_ur5(ur5, ur5_chain):
    rng = np.random.default_rng(11)
    lo, hi = ur5.lower, ur5.upper
    wide = (hi - lo) > 2 * math.pi
    # +-2 pi everywhere except the elbow (+-3.14159265359 in the URDF: a hair over a turn)
    assert wide[[0, 1, 3, 4, 5]].all()
    for q in ur5.random_q(10, rng):
        T = ur5_chain.fk(q)
        base = ur5.ik_all(T)
        more = ur5.ik_all(T, expand_turns=True)
        assert not problems(ur5_chain, T, base, q)
        # without expand_turns no two results are the same configuration
        assert len(O.dedup([r.q for r in base])) == len(base)
        expected = 0
        for r in base:
            n = 1
            for i in range(6):
                if wide[i]:
                    n *= sum(lo[i] - 1e-12 <= r.q[i] + k * 2 * math.pi <= hi[i] + 1e-12
                             for k in range(-3, 4))
            expected += n
        assert len(more) == expected > len(base)
        seen = []
        for r in more:
            assert O.in_limits(r.q, lo, hi, tol=0.0)
            pe, oe = ur5_chain.errors(r.q, T)
            assert pe < POS_TOL and oe < ROT_TOL
            # equivalent to a base solution: differs by whole turns, only in wide joints
            match = [b for b in base if O.same_mod_2pi(b.q, r.q, 1e-9)]
            assert len(match) == 1
            k = (r.q - match[0].q) / (2 * math.pi)
            assert np.allclose(k, np.round(k), atol=1e-9)
            assert np.all(np.round(k)[~wide] == 0)
            assert not any(np.allclose(r.q, s, atol=1e-9) for s in seen), "expanded twice"
            seen.append(r.q)
        # every base solution is among the expanded ones
        for b in base:
            assert any(np.allclose(b.q, s, atol=1e-12) for s in seen)


def test_expand_turns_does_nothing_on_the_hsr(hsr):
    """No HSR joint has more than a turn of range (joint 6 has exactly 2 pi)."""
    rng = np.random.default_rng(12)
    for q in hsr.random_q(5, rng):
        T = HSR_CHAIN.fk(q)
        a = hsr.ik_all(T)
        b = hsr.ik_all(T, expand_turns=True)
        assert len(a) == len(b)


# ----------------------------------------------------------------------------- unreachable
def reach_sphere_distance(T: np.ndarray) -> float:
    """HSR: distance (m) from the nearest wrist centre O4 compatible with T to the sphere
    that bounds what joints 1-3 reach.

    O4 = p - d6 a - d5 (sin t6 n + cos t6 o) over t6 (docs/errata.md item 3).  Joints 1-3 place O4
    at in-plane distance rho = sqrt(|O4|^2 - (d2+d3)^2) <= a2 + d4 from axis 2 (which passes
    through the base origin), i.e. inside the sphere |O4| <= R = sqrt((a2+d4)^2 + (d2+d3)^2).
    """
    d2, a2, d3, d4, d5, d6 = O.HSR_D2, O.HSR_A2, O.HSR_D3, O.HSR_D4, O.HSR_D5, O.HSR_D6
    n, o, a, p = T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3]
    t = np.linspace(-math.pi, math.pi, 20001)
    o4 = p - d6 * a - d5 * (np.outer(np.sin(t), n) + np.outer(np.cos(t), o))
    m = float(np.min(np.linalg.norm(o4, axis=1)))
    R = math.hypot(a2 + d4, d2 + d3)
    return m - R


def test_out_of_reach(hsr):
    T = O.homog(O.rot_x(0.3), (3.0, 0.0, 0.5))
    r = hsr.ik(T)
    assert r.success is False
    assert r.reason is Reason.OUT_OF_REACH
    assert np.all(np.isfinite(r.q))
    assert "short by" in r.detail
    x = float(r.detail.split("short by")[1].split()[0])
    d = reach_sphere_distance(T)
    # The reported number may be measured in the arm plane (rho - (a2 + d4)) rather than
    # radially (|O4| - R); for |O4| >= R the two differ by
    #   (R - L) - (|O4| - rho) in [0, c^2 / (R + L)],  c = d2 + d3, L = a2 + d4,
    # i.e. by at most 0.018 m here.  Either is a fair "how far out".
    c, L = O.HSR_D2 + O.HSR_D3, O.HSR_A2 + O.HSR_D4
    R = math.hypot(L, c)
    assert d - 1e-4 <= x <= d + c * c / (R + L) + 1e-4, (x, d)
    assert hsr.ik_all(T) == []


def test_best_effort_when_out_of_reach(hsr):
    T = O.homog(O.rot_x(0.3), (3.0, 0.0, 0.5))
    r = hsr.ik(T, best_effort=True)
    assert r.success is False
    assert r.reason is Reason.BEST_EFFORT
    assert np.all(np.isfinite(r.q))
    assert O.in_limits(r.q, HSR_CHAIN.lower, HSR_CHAIN.upper)
    pe, oe = HSR_CHAIN.errors(r.q, T)
    # the result's own error fields are the truth
    assert r.position_error == pytest.approx(pe, abs=1e-9)
    assert r.orientation_error == pytest.approx(oe, abs=1e-9)
    mine = math.hypot(pe, oe)
    rng = np.random.default_rng(13)
    Q = hsr.random_q(2000, rng)
    Ts = HSR_CHAIN.fk(Q)
    trial = [math.hypot(*O.pose_errors(Tq, T)) for Tq in Ts]
    assert mine <= min(trial) + 1e-9, (mine, min(trial))
    # and it is at least as good as the in-limit configuration nearest in position alone
    # (the arm stretched towards the target), a much better guess than random
    stretched = Q[int(np.argmin(np.linalg.norm(Ts[:, :3, 3] - T[:3, 3], axis=1)))]
    assert mine <= math.hypot(*HSR_CHAIN.errors(stretched, T)) + 1e-9


def test_outside_limits_names_the_joint(hsr):
    """Generated with q3 = 45 deg (limit 38.5): every solution of this pose violates a
    limit; the one violating least does so at q3 by 6.5 deg."""
    q = np.radians([10, 60, 45, 20, 30, 10])
    T = HSR_CHAIN.fk(q)
    sols = O.all_solutions(HSR_CHAIN, T, 1000, rng=0)
    assert sols and not any(O.representable(s, HSR_CHAIN.lower, HSR_CHAIN.upper) for s in sols)

    def worst(s):
        # largest violation after the best choice of turn per joint
        v = []
        for x, lo, hi in zip(s, HSR_CHAIN.lower, HSR_CHAIN.upper):
            v.append(min(max(lo - y, y - hi, 0.0) for y in (x - 2 * math.pi, x, x + 2 * math.pi)))
        return max(v), int(np.argmax(v))

    viol, joint = min(worst(s) for s in sols)
    assert joint == 2 and viol == pytest.approx(math.radians(6.5), abs=1e-6)
    r = hsr.ik(T)
    assert r.success is False
    assert r.reason is Reason.OUTSIDE_LIMITS
    assert "joint3 (q[2])" in r.detail
    y = float(r.detail.split(" by ")[1].split()[0])
    assert y == pytest.approx(viol, abs=1e-6)
    pe, oe = HSR_CHAIN.errors(r.q, T)
    assert pe < POS_TOL and oe < ROT_TOL  # it is a solution, only outside the limits
    assert hsr.ik_all(T) == []


@pytest.mark.parametrize("q_deg", [
    [111.0, 8.0, 38.5, -58.0, 70.0, 15.0],
    [-62.0, 76.0, 38.5, -68.0, 33.0, 53.0],
    [-129.0, 149.0, 38.5, -47.0, 73.0, -159.0],
])
def test_q3_just_beyond_its_limit(hsr, q_deg):
    """q3 one milliradian beyond 38.5 deg, at poses that (per the oracle) no in-limit
    configuration reaches: OUTSIDE_LIMITS naming q3, by 1e-3 rad."""
    q = np.radians(q_deg)
    q[2] += 1e-3
    T = HSR_CHAIN.fk(q)
    others = [s for s in O.all_solutions(HSR_CHAIN, T, 1000, rng=1)
              if O.representable(s, HSR_CHAIN.lower, HSR_CHAIN.upper)]
    assert not others
    r = hsr.ik(T)
    assert r.success is False
    assert r.reason is Reason.OUTSIDE_LIMITS
    assert "joint3 (q[2])" in r.detail
    assert float(r.detail.split(" by ")[1].split()[0]) == pytest.approx(1e-3, abs=1e-7)
    assert np.max(O.angle_diff(r.q, q)) < 1e-6  # the nearest solution is the generating q
    assert hsr.ik_all(T) == []
