"""Every 6R chain complete: the general 6R elimination and Pieper's quartic, from outside.

The arms are those the virtual-wrist classes do not take: tests/models/ (two parallel axes
with a skew 5/6, rounded vendor geometry, random DH, a 7-joint S-R-S arm locked two ways)
and example-robot-data's Panda (a joint locked) and Unitree Z1.  Each answer is checked
against the test's own brute-force oracle (tests/_oracle.py: damped Newton from hundreds of
random starts on a numpy FK read from the URDF, nothing of offsetik), never against
offsetik itself:

* ``ik_all`` returns exactly the oracle's in-limit solutions (no miss, none extra);
* every solution reproduces the pose by the oracle's FK;
* ``ik(T, q_ref)`` is the in-limit solution nearest ``q_ref`` among the oracle's (joint-space
  distance, whole turns of wide joints included), and says ``complete=True``;
* the configuration a pose was made from is always among ``ik_all``'s (many poses).
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest

import _oracle as O
import offsetik
from offsetik.bundled import example_robot_data_dir
from offsetik.results import Reason

MODELS = Path(__file__).resolve().parent / "models"
ERD = example_robot_data_dir() / "robots"

# name: (URDF, tip, locked joint (name, chain index in the file's chain, value), method)
ARMS = {
    "xarm_like": (MODELS / "xarm_like.urdf", "tool0", None, "general"),
    "gofa_like": (MODELS / "gofa_like.urdf", "tool0", None, "general"),
    "hsr_rounded": (MODELS / "hsr_rounded.urdf", "tool0", None, "general"),
    "random_dh": (MODELS / "random_dh.urdf", "tool0", None, "general"),
    "srs7_lock3": (MODELS / "srs7.urdf", "tool0", ("joint3", 2, 0.3), "pieper"),
    "srs7_lock7": (MODELS / "srs7.urdf", "tool0", ("joint7", 6, -0.2), "pieper"),
    "panda_lock3": (ERD / "panda_description/urdf/panda.urdf", "panda_hand_tcp", ("panda_joint3", 2, 0.4),
                    "general"),
    "panda_lock7": (ERD / "panda_description/urdf/panda.urdf", "panda_hand_tcp", ("panda_joint7", 6, 0.3),
                    "pieper"),
    "z1": (ERD / "z1_description/urdf/z1.urdf", "gripperStator", None, "general"),
}


@pytest.fixture(scope="module", params=sorted(ARMS))
def case(request):
    path, tip, lock, method = ARMS[request.param]
    locked = {lock[0]: lock[2]} if lock else {}
    arm = offsetik.Arm.from_urdf(path, tip=tip, locked=locked)
    chain = O.Chain.from_urdf(path, tip=tip)
    if lock:
        chain = chain.locked(lock[1], lock[2])
    return request.param, arm, chain, method


def _turns(q, lower, upper):
    """Every representative of q (per joint, whole turns) within the limits."""
    per = []
    for x, lo, hi in zip(q, lower, upper):
        k0 = math.ceil((lo - 1e-9 - x) / (2 * math.pi))
        vals = [x + 2 * math.pi * k for k in range(k0, k0 + 4) if x + 2 * math.pi * k <= hi + 1e-9]
        per.append(vals)
    return [np.array(v) for v in itertools.product(*per)]


def test_the_oracle_chain_is_the_arm(case):
    """The oracle reads the URDF itself; it agrees with offsetik's model of the arm."""
    _, arm, chain, _ = case
    q = arm.random_q(rng=np.random.default_rng(0))
    np.testing.assert_allclose(chain.fk(q), arm.fk(q), atol=1e-12)


def test_solver_class_is_complete(case):
    name, arm, _, method = case
    sc = arm.solver_class
    assert sc.complete and sc.method == method, (name, sc)
    assert sc.kind in ("general", "analytic")


def test_ik_all_is_the_oracles_in_limit_set(case):
    name, arm, chain, _ = case
    rng = np.random.default_rng(7)
    for q in arm.random_q(6, rng):
        T = arm.fk(q)
        sols = arm.ik_all(T)
        oracle = O.in_limit_solutions(chain, T, n_starts=300, rng=rng, extra_starts=q)
        missed = [o for o in oracle if not any(O.same_mod_2pi(o, s.q, 1e-6) for s in sols)]
        extra = [s.q for s in sols if not any(O.same_mod_2pi(o, s.q, 1e-6) for o in oracle)]
        assert not missed and not extra, (name, q, missed, extra)
        for s in sols:
            assert s.success and s.complete and arm.within_limits(s.q)
            pe, oe = chain.errors(s.q, T)
            assert pe < 1e-10 and oe < 1e-10


def test_generating_configuration_always_found(case):
    name, arm, chain, _ = case
    rng = np.random.default_rng(11)
    Q = arm.random_q(150, rng)
    for q in Q:
        sols = arm.ik_all(arm.fk(q))
        assert any(O.same_mod_2pi(q, s.q, 1e-6) for s in sols), (name, q)


def test_ik_with_q_ref_is_the_nearest_in_limit_solution(case):
    name, arm, chain, _ = case
    rng = np.random.default_rng(13)
    for k, q in enumerate(arm.random_q(6, rng)):
        T = arm.fk(q)
        ref = q + rng.normal(0.0, 0.02 if k % 2 else 0.6, 6)
        r = arm.ik(T, q_ref=ref)
        oracle = O.in_limit_solutions(chain, T, n_starts=300, rng=rng, extra_starts=q)
        reps = [x for o in oracle for x in _turns(O.wrap(o), arm.lower, arm.upper)]
        best = min(float(np.linalg.norm(x - ref)) for x in reps)
        assert r.success and r.complete, (name, r)
        assert np.linalg.norm(r.q - ref) <= best + 1e-9, (name, q, ref, r.q)
        pe, oe = chain.errors(r.q, T)
        assert pe < 1e-10 and oe < 1e-10


def test_batches_are_the_one_pose_calls(case):
    name, arm, _, _ = case
    rng = np.random.default_rng(17)
    T = np.array([arm.fk(q) for q in arm.random_q(12, rng)])
    b = arm.ik_batch(T)
    a = arm.ik_all_batch(T)
    for i in range(len(T)):
        r = arm.ik(T[i])
        assert np.array_equal(b.q[i], r.q) and b.success[i] and b.complete[i]
        assert [s.q.tolist() for s in arm.ik_all(T[i])] == a.solutions_for(i).tolist()
    assert a.complete.all()


def test_unreachable_pose_is_out_of_reach():
    """On an arm without the virtual-wrist seeds the complete search finds nothing at all:
    the pose is out of the arm's reach, said so, never NaN."""
    arm = offsetik.Arm.from_urdf(MODELS / "random_dh.urdf")
    T = np.eye(4)
    T[:3, 3] = (5.0, 0.0, 0.0)
    r = arm.ik(T)
    assert not r.success and r.reason == Reason.OUT_OF_REACH and np.isfinite(r.q).all()
    assert "no configuration reaches the pose" in r.detail
    assert arm.ik_all(T) == []
    b = arm.ik(T, best_effort=True)
    assert b.reason == Reason.BEST_EFFORT and arm.within_limits(b.q)
    assert b.position_error <= r.position_error + 1e-12


def test_panda_answers_reach_the_pose_by_pinocchio():
    """The Panda with joint 7 locked (Pieper, spherical shoulder) by Pinocchio's model of the
    whole file, an independent FK."""
    import pinocchio as pin

    path = ERD / "panda_description/urdf/panda.urdf"
    arm = offsetik.Arm.from_urdf(path, locked={"panda_joint7": 0.3})
    m = pin.buildModelFromUrdf(str(path))
    d = m.createData()
    tip = m.getFrameId("panda_hand_tcp", pin.BODY)

    def fk(q):
        x = pin.neutral(m)
        for i, v in enumerate(q):
            x[m.joints[m.getJointId(f"panda_joint{i + 1}")].idx_q] = v
        x[m.joints[m.getJointId("panda_joint7")].idx_q] = 0.3
        pin.framesForwardKinematics(m, d, x)
        return d.oMf[tip].homogeneous.copy()

    rng = np.random.default_rng(3)
    for q in arm.random_q(10, rng):
        T = fk(q)
        for s in arm.ik_all(T):
            assert np.abs(fk(s.q) - T).max() < 1e-9


def test_deficient_arm_falls_back_to_the_multistart():
    """srs7 with its elbow locked has both spherical groups and no elbow: a 5-dimensional set
    of poses, every one on a family of solutions.  No complete method applies: the arm says
    "numeric only" and ik still reaches its poses (complete=False)."""
    arm = offsetik.Arm.from_urdf(MODELS / "srs7.urdf", locked={"joint4": -1.0})
    assert arm.solver_class.kind == "numeric" and not arm.solver_class.complete
    chain = O.Chain.from_urdf(MODELS / "srs7.urdf", tip="tool0").locked(3, -1.0)
    q = arm.random_q(rng=np.random.default_rng(1))
    T = chain.fk(q)
    r = arm.ik(T)
    assert r.success and not r.complete
    pe, oe = chain.errors(r.q, T)
    assert pe < 1e-9 and oe < 1e-9


BAND_ARMS = {  # (arm, joint index moved onto its singular value)
    "ur5 wrist": ("ur5", 4), "ur5 elbow": ("ur5", 2), "srs7_lock3 wrist": ("srs7_lock3", 4),
    "xarm_like shoulder": ("xarm_like", 1), "hsr_br606 wrist": ("hsr_br606", 4),
}


@pytest.mark.parametrize("band", sorted(BAND_ARMS))
def test_near_singular_bands_keep_the_generating_configuration(band):
    """Configurations 1e-10 … 1e-7 rad from a singular one (σ_min down to ~1e-11): ik_all
    returns one within 1e-3 rad of the configuration the pose came from (two solutions
    closer than the tolerance tells apart are one).  The singular value of the joint is found
    by minimising σ_min of the oracle's Jacobian (numpy), not by offsetik."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("check_classes", Path(__file__).resolve().parents[1]
                                                  / "scripts" / "check_classes.py")
    cc = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cc)
    name, joint = BAND_ARMS[band]
    out = cc.check_band(name, joint, 12, seed=31 + joint)
    assert out["poses"] == 12 and out["far"] == 0 and out["empty"] == 0, out
    assert out["sigma_min"][0] < 1e-8


# A configuration 1e-8 rad or so from the xArm-like arm's wrist singularity (q5 moved onto
# the value where σ_min of the oracle's Jacobian is least).  Its pose has 11 in-limit
# solutions, all but one regular; the arrangement of the elimination chosen for random poses
# alone lost one of the regular ones there (every eigenvalue of that pose came out
# inaccurate: its eigen variable was caught in the singular solution's degeneracy).
WRIST_BAND_XARM = [-3.0344511759556574, 0.7346171266634243, -3.616652154616708, -3.180935436313622,
                   -0.08036583508084154, -4.121082188965345]


def test_a_pose_with_a_singular_solution_keeps_its_regular_ones():
    """ik_all at a pose one of whose solutions is nearly singular is the oracle's whole
    in-limit set (within 1e-3 rad: two solutions closer than that are one), the regular
    solutions included: the arrangement is chosen at load time on near-singular poses too
    (solver_info's band_* figures)."""
    path, tip, _, _ = ARMS["xarm_like"]
    arm = offsetik.Arm.from_urdf(path, tip=tip)
    chain = O.Chain.from_urdf(path, tip=tip)
    q = np.array(WRIST_BAND_XARM)
    J, _ = chain.jacobian(q)
    assert np.linalg.svd(J[0], compute_uv=False)[-1] < 1e-6  # the premise: nearly singular
    T = chain.fk(q)
    sols = arm.ik_all(T)
    oracle = O.in_limit_solutions(chain, T, n_starts=300, rng=np.random.default_rng(1), extra_starts=q)
    assert len(oracle) >= 8
    missed = [o for o in oracle if not any(O.angle_diff(o, s.q).max() < 1e-3 for s in sols)]
    assert not missed, missed
    for s in sols:
        pe, oe = chain.errors(s.q, T)
        assert pe < 1e-10 and oe < 1e-10 and arm.within_limits(s.q)
    from offsetik import _core

    info = _core.solver_info(arm.kernel)
    assert info["band_poses"] > 0 and info["band_reached"] == info["band_union"]
