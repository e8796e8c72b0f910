"""One Arm shared by threads: the kernel keeps an arm's constants read-only and gives
each call its own workspace, so concurrent calls return exactly the serial results."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from offsetik.batch import ik_all_batch, ik_batch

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
