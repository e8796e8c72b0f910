"""One Arm shared by threads (offsetik.model): the Arm is built at load time and then only
read, the kernel keeps an arm's constants read-only and gives each call its own workspace,
and Pinocchio's Data and the collision model's workspaces are per thread, so concurrent
calls return exactly the serial results."""

from __future__ import annotations

import sys
import threading

import numpy as np
import pytest

from conftest import REPO
from offsetik.batch import ik_all_batch, ik_batch

sys.path.insert(0, str(REPO / "scripts"))
import hammer_threads as H  # noqa: E402  (the 10 x 10 s measurement: the same code, longer)

sys.path.pop(0)

N = 2000
THREADS = 4


def _calls(arm, T, Qr):
    """ik, ik(q_ref) and ik_all of every pose, as plain arrays (bitwise comparable)."""
    cold = np.array([arm.ik(t).q for t in T])
    warm = np.array([arm.ik(t, q_ref=r).q for t, r in zip(T, Qr)])
    alls = [np.array([s.q for s in arm.ik_all(t)]).reshape(-1, 6) for t in T]
    return cold, warm, alls


@pytest.mark.slow
@pytest.mark.parametrize("name", ["hsr", "ur5"])
def test_four_threads_on_one_arm_equal_serial(name, hsr, ur5):
    arm = hsr if name == "hsr" else ur5
    rng = np.random.default_rng(77)
    Q = arm.random_q(N, rng)
    T = arm.fk_batch(Q)
    Qr = Q + rng.uniform(-0.1, 0.1, Q.shape)
    serial = _calls(arm, T, Qr)
    results = [None] * THREADS
    errors = []
    start = threading.Barrier(THREADS)

    def work(k):
        try:
            start.wait()
            # each thread walks the poses in its own order, so the calls interleave
            order = np.roll(np.arange(N), k * N // THREADS)
            cold, warm, alls = _calls(arm, T[order], Qr[order])
            back = np.argsort(order)
            results[k] = (cold[back], warm[back], [alls[i] for i in back])
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(THREADS)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    for cold, warm, alls in results:
        np.testing.assert_array_equal(cold, serial[0])
        np.testing.assert_array_equal(warm, serial[1])
        assert len(alls) == len(serial[2])
        for a, b in zip(alls, serial[2]):
            np.testing.assert_array_equal(a, b)


def test_batch_threads_equal_one_thread(hsr):
    rng = np.random.default_rng(78)
    Q = hsr.random_q(3000, rng)
    T = hsr.fk_batch(Q)
    one = ik_batch(hsr, T)
    four = ik_batch(hsr, T, workers=4)
    for f, a in one.arrays().items():
        np.testing.assert_array_equal(a, getattr(four, f), err_msg=f)
    one = ik_all_batch(hsr, T[:800])
    four = ik_all_batch(hsr, T[:800], workers=4)
    for f, a in one.arrays().items():
        np.testing.assert_array_equal(a, getattr(four, f), err_msg=f)


def test_one_arm_hammered_from_eight_threads_equals_serial(tmp_path):
    """Every public method of one Arm (with a continuous joint, so that Pinocchio's
    configuration is not the 6 angles, and collision geometry among obstacles), called from
    8 threads in shuffled orders with a 1 µs switch interval: every answer bit for bit the
    serial one.  (Before: fk, jacobian and clearance answered with other threads' results,
    12,204 of 36,198 calls in 5 s.)"""
    arm = H.continuous_hsr(tmp_path)
    assert arm.to_pinocchio(np.zeros(6)).shape == (7,)  # joint 6 as cos/sin
    calls = H.calls(arm, H.scene())
    names = {n.split(" ")[0] for n, _ in calls}
    public = {n for n in dir(arm) if not n.startswith("_") and callable(getattr(arm, n))}
    assert public - names <= {"from_urdf"}, public - names  # every method is hammered
    out = H.hammer(calls, threads=8, seconds=2.0, min_rounds=2)
    assert out["errors"] == []
    assert out["calls"] >= 16 * len(calls)
    assert out["mismatches"] == [], out


def test_the_collision_model_is_built_once_by_threads_asking_together(tmp_path, monkeypatch):
    import offsetik.collision as col

    arm = H.continuous_hsr(tmp_path)
    builds = []
    real = col.ArmCollisionModel.__init__

    def slow_build(self, *a, **k):
        builds.append(threading.get_ident())
        real(self, *a, **k)

    monkeypatch.setattr(col.ArmCollisionModel, "__init__", slow_build)
    start = threading.Barrier(8)
    seen = []

    def ask():
        start.wait()
        seen.append(arm.collision_model)

    pool = [threading.Thread(target=ask) for _ in range(8)]
    for t in pool:
        t.start()
    for t in pool:
        t.join()
    assert len(builds) == 1 and len(seen) == 8 and all(cm is seen[0] for cm in seen)
