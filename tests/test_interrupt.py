"""Ctrl-C during a long kernel call (the GIL released in its loop over poses).

The kernel looks at Python's pending signals every INTERRUPT_POSES poses (at most every
INTERRUPT_SECONDS): a SIGINT raised while ``ik_batch``, ``ik_all_batch`` or ``track`` runs
ends the call with KeyboardInterrupt within a second, on one thread or several (the other
threads stop at their next look through a StopToken), and the Arm answers afterwards bit
for bit as before.
"""

from __future__ import annotations

import signal
import threading
import time

import numpy as np
import pytest

import offsetik
from offsetik import _core
from offsetik.config import INTERRUPT_SECONDS

DELAY = 0.6  # s before the SIGINT


pytestmark = pytest.mark.usefixtures("python_handles_sigint")  # (conftest)


def _interrupt_after(delay: float) -> tuple[threading.Timer, list]:
    """A SIGINT `delay` s from now; the list gets the time it was raised (a loaded machine
    runs the timer's thread late: the response is measured from the signal itself)."""
    raised: list = []

    def fire():
        raised.append(time.perf_counter())
        signal.raise_signal(signal.SIGINT)

    timer = threading.Timer(delay, fire)
    timer.start()
    return timer, raised


@pytest.mark.skipif(threading.current_thread() is not threading.main_thread(),
                    reason="signals reach Python's main thread only")
@pytest.mark.parametrize("call", ["ik_batch", "ik_batch workers=2", "ik_all_batch", "track"])
def test_ctrl_c_ends_a_long_call_within_a_second(hsr, call):
    rng = np.random.default_rng(3)
    Q = hsr.random_q(64, rng)
    small = np.array([hsr.fk(q) for q in Q])
    before = (hsr.ik_batch(small), hsr.ik_all_batch(small))
    # a million poses (issue 20's figure): the pose check alone is seconds of NumPy, which
    # held Ctrl-C back until it ended when it was one call (now in pieces of CHECK_CHUNK)
    n = 1_000_000
    T = np.ascontiguousarray(np.resize(small, (n, 4, 4)))
    timer, raised = _interrupt_after(DELAY)
    try:
        with pytest.raises(KeyboardInterrupt):
            if call == "ik_batch":
                hsr.ik_batch(T)
            elif call == "ik_batch workers=2":
                hsr.ik_batch(T, workers=2)
            elif call == "ik_all_batch":
                hsr.ik_all_batch(T)
            else:
                path = offsetik.paths.line(small[0], small[0], n)  # one pose, held: continuation all along
                hsr.track(path, q_start=Q[0])
    finally:
        timer.cancel()
    after_signal = time.perf_counter() - raised[0]
    assert after_signal < 1.0, f"{call} ended {after_signal:.2f} s after the SIGINT"
    assert INTERRUPT_SECONDS <= 0.1
    # the arm is as it was: the same answers, bit for bit
    after = (hsr.ik_batch(small), hsr.ik_all_batch(small))
    assert np.array_equal(before[0].q, after[0].q) and np.array_equal(before[0].success, after[0].success)
    assert np.array_equal(before[1].solutions, after[1].solutions)


def test_a_set_stop_token_ends_the_kernel_loop(hsr):
    """The token other threads are stopped with: set before the call, it ends at once."""
    T = np.ascontiguousarray(np.resize(hsr.fk(np.full(6, 0.3)), (10_000, 4, 4)))
    token = _core.StopToken()
    token.set()
    assert token.is_set
    with pytest.raises(KeyboardInterrupt):
        _core.ik_many(hsr.kernel, T, None, 1e-10, 30, 0, True, False, token)
