"""A hostile user's fuzz of the solver, the files it writes and the command line.

Tries each class of issue 13 ("Nothing lost, nothing hangs") and prints, per class, how
many inputs were tried and how many failed::

    python scripts/fuzz.py               # every class, a few minutes
    python scripts/fuzz.py --quick       # fewer inputs
    python scripts/fuzz.py --only far,cli

Classes (what counts as a failure):

options    an out-of-range numeric option (``max_iter``, ``tol``, ``workers``, path points)
           that is accepted, or refused by anything but ``InvalidInputError``.
far        a finite pose with a huge translation whose result (from ``ik``, ``ik_all``,
           ``ik_batch``, ``ik_all_batch`` or ``track``) holds NaN/inf, a success or a
           solution; a named error is fine.
far-ref    a reachable pose with a finite reference configuration far out (one to six of its
           angles at ±10^U(0, 308) rad, accepted with a ReferenceWarning) for which ``ik``,
           ``ik(nearest=False)``, ``ik_all``, ``ik_batch`` or ``ik_all_batch`` (22 poses
           a call; each pose counts as a call) returns a success whose angles do not reproduce
           the pose by Pinocchio's FK (1e-9 m + rad) or leave the limits (issue 20).
one-path   a malformed input (complex, object, str, bytes, bool, slightly or clearly
           non-orthonormal rotations, complex q_ref) on which the five entry points do not
           all give the same outcome (accepted / named error), or an unnamed exception.
kill       ``offsetik batch`` killed by SIGKILL at a random moment (half the tries while it
           writes, half while it packs the final file), leaving an output file that is not
           the previous complete file nor the new complete one.
cli        a bad command line that prints a traceback, more than one line of error, or
           exits 0.
singular   a path through a near-singular configuration (a joint-space line crossing a
           wrist or elbow singularity at 3e-4 .. 1e-2 rad, poses = fk) that ``track``
           does not follow: a failure, or a solved path off the true joint path.
start      a path with a continuous solution (fk of a joint-space line) that ``track``
           without ``q_start`` does not solve completely.

It runs on any offsetik checkout (the numbers before and after a change come from the same
script).
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
import warnings
import zipfile
from pathlib import Path

import numpy as np

import offsetik
from offsetik import OffsetIKError


def _rot(rng):
    q = rng.normal(size=4)
    return offsetik.paths.quaternion_to_matrix(q / np.linalg.norm(q))


def _outcome(fn):
    """'ok', 'named' (an OffsetIKError) or 'other:<Exception>'."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fn()
        return "ok"
    except OffsetIKError:
        return "named"
    except Exception as exc:  # noqa: BLE001 - what the fuzz counts
        return f"other:{type(exc).__name__}"


# ------------------------------------------------------------------------ options
def fuzz_options(arm, rng, n):
    T = arm.fk(arm.random_q(None, rng))
    cases = []
    for _ in range(n):
        v = int(10 ** rng.uniform(4.5, 40))
        cases.append(("ik max_iter", lambda v=v: arm.ik(T, max_iter=v)))
        cases.append(("ik tol", lambda v=float(10 ** rng.uniform(0.5, 300)): arm.ik(T, tol=v)))
        cases.append(("track max_iter", lambda v=v: arm.track(T[None], max_iter=v)))
        cases.append(("ik_batch workers", lambda v=int(10 ** rng.uniform(4, 12)): arm.ik_batch(T[None], workers=v)))
        cases.append(("paths.line n", lambda v=int(10 ** rng.uniform(9.5, 13)): offsetik.paths.line(T, T, v)))
    failed = 0
    for _, fn in cases:
        failed += _outcome(fn) != "named"
    return len(cases), failed


# ------------------------------------------------------------------------ far poses
def _finite(*xs):
    return all(np.isfinite(np.asarray(x, dtype=float)).all() for x in xs)


def fuzz_far(arm, rng, n):
    tried = failed = 0
    for _ in range(n):
        T = np.eye(4)
        T[:3, :3] = _rot(rng)
        d = rng.normal(size=3)
        d[rng.random(3) < 0.3] = 0.0
        if not d.any():
            d[2] = 1.0
        T[:3, 3] = np.clip(d / np.abs(d).max() * 10 ** rng.uniform(2, 308.25), -1.79e308, 1.79e308)

        def ik():
            r = arm.ik(T)
            assert not r.success and _finite(r.q, r.position_error, r.orientation_error)

        def ik_all():
            assert arm.ik_all(T) == []

        def ik_batch():
            b = arm.ik_batch(T[None])
            assert not b.success.any() and _finite(b.q, b.position_error, b.orientation_error)

        def ik_all_batch():
            assert arm.ik_all_batch(T[None]).total == 0

        def track():
            t = arm.track(np.stack([T, T]))
            assert not t.success.any() and _finite(t.q, t.position_error, t.orientation_error)

        for fn in (ik, ik_all, ik_batch, ik_all_batch, track):
            tried += 1
            failed += _outcome(fn) not in ("ok", "named")
    return tried, failed


# ------------------------------------------------------------------------ far reference
def fuzz_far_ref(arm, rng, n):
    def wrong(q, T):
        M = arm.fk(q)
        dp = float(np.linalg.norm(M[:3, 3] - T[:3, 3]))
        da = float(np.linalg.norm(M[:3, :3] - T[:3, :3]))  # ≥ the angle/√2, no acos rounding
        return not (dp + da < 1e-9 and arm.within_limits(q))

    def far_ref(q):
        ref = q.copy()
        k = rng.choice(6, size=rng.integers(1, 7), replace=False)
        ref[k] = rng.choice((-1.0, 1.0), size=len(k)) * 10 ** rng.uniform(0, 308, size=len(k))
        return ref

    tried = failed = 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for _ in range(n):
            q = arm.random_q(None, rng)
            T = arm.fk(q)
            ref = far_ref(q)
            for r in [arm.ik(T, ref), arm.ik(T, ref, nearest=False)]:
                tried += 1
                failed += bool(r.success and wrong(r.q, T))
            tried += 1
            failed += any(wrong(r.q, T) for r in arm.ik_all(T, ref) if r.success)
            Q = arm.random_q(22, rng)
            Ts = arm.fk_batch(Q)
            refs = np.stack([far_ref(x) for x in Q])
            b = arm.ik_batch(Ts, q_ref=refs)
            tried += len(Q)
            failed += sum(bool(b.success[i] and wrong(b.q[i], Ts[i])) for i in range(len(Q)))
            if _ % 4 == 0:  # the every-solution batch is the slow one: every 4th round
                a = arm.ik_all_batch(Ts, q_ref=refs)
                tried += len(Q)
                failed += sum(any(wrong(r.q, Ts[i]) for r in a.results_for(i) if r.success)
                              for i in range(len(Q)))
    return tried, failed


# ------------------------------------------------------------------------ one path
def fuzz_one_path(arm, rng, n):
    tried = failed = 0
    for _ in range(n):
        q = arm.random_q(None, rng)
        T = arm.fk(q)
        kind = rng.integers(8)
        if kind == 0:
            bad = T + 1e-3j
        elif kind == 1:
            bad = T.astype(object)
        elif kind == 2:
            bad = T.astype(str)
        elif kind == 3:
            bad = T.astype(bytes)
        elif kind == 4:
            bad = T.astype(bool)
        elif kind == 5:  # off orthonormal by 1e-4 .. 1e-3: rejected by ik
            bad = T.copy()
            bad[:3, :3] = T[:3, :3] @ (np.eye(3) + 10 ** rng.uniform(-3.7, -3) * np.diag([1, -1, 0.5]))
        elif kind == 6:  # in the repair band: accepted (with a warning) everywhere
            bad = T.copy()
            bad[:3, :3] = T[:3, :3] @ (np.eye(3) + 10 ** rng.uniform(-8.5, -5) * np.diag([1, -1, 0.5]))
        else:  # a complex q_ref, the pose fine
            bad = None
        if bad is None:
            qr = q + 0j
            fns = [lambda: arm.ik(T, qr), lambda: arm.ik_all(T, qr), lambda: arm.ik_batch(T[None], qr),
                   lambda: arm.ik_all_batch(T[None], qr), lambda: arm.track(T[None], qr)]
        else:
            B = np.stack([bad, bad])
            fns = [lambda: arm.ik(bad), lambda: arm.ik_all(bad), lambda: arm.ik_batch(B),
                   lambda: arm.ik_all_batch(B), lambda: arm.track(B)]
        outcomes = {_outcome(f) for f in fns}
        tried += 1
        failed += len(outcomes) > 1 or any(o.startswith("other") for o in outcomes)
    return tried, failed


# ------------------------------------------------------------------------ kill
def _batch(args):
    return subprocess.Popen([sys.executable, "-m", "offsetik", "batch", "hsr_br606", *args, "--no-progress"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _writing(proc, out, wait_end=True):
    """Wait until the run starts writing (``OUT.parts`` appears): (started, seconds from
    then until the process ends, with ``wait_end``)."""
    parts = out.with_name(out.name + ".parts")
    while not parts.exists() and proc.poll() is None:
        time.sleep(0.002)
    t0 = time.perf_counter()
    started = proc.poll() is None
    if wait_end:
        proc.wait()
    return started, time.perf_counter() - t0


def _contents(path):
    try:
        with np.load(path) as d:
            return {k: d[k].copy() for k in d.files}
    except Exception:  # noqa: BLE001 - a broken file
        return None


def _same(a, b):
    return a is not None and b is not None and a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


def fuzz_kill(arm, rng, n):
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        old_in, new_in = tmp / "old.npy", tmp / "new.npy"
        np.save(old_in, arm.fk_batch(arm.random_q(50, rng)))
        np.save(new_in, arm.fk_batch(arm.random_q(3000, rng)))
        out, ref = tmp / "out.npz", tmp / "ref.npz"
        proc = _batch([str(new_in), "--out", str(ref), "--chunk", "300"])
        _, duration = _writing(proc, ref)
        new = _contents(ref)
        failed = 0
        for k in range(n):
            _batch([str(old_in), "--out", str(out)]).wait()
            previous = _contents(out)
            size = out.stat().st_size
            proc = _batch([str(new_in), "--out", str(out), "--chunk", "300"])
            if k % 2 == 0:  # a random moment of the writing
                if _writing(proc, out, wait_end=False)[0]:
                    time.sleep(rng.uniform(0.0, 1.1) * duration)
            else:  # a random moment of the final packing: OUT (or a temporary of it) changes
                while proc.poll() is None and out.exists() and out.stat().st_size == size \
                        and not any(p.name.startswith(".offsetik-tmp-") for p in out.parent.iterdir()):
                    time.sleep(0.0005)
                time.sleep(rng.uniform(0.0, 0.01))
            proc.send_signal(signal.SIGKILL)
            proc.wait()
            got = _contents(out) if out.exists() else "absent"
            if got == "absent" or not (_same(got, new) or _same(got, previous)):
                failed += 1  # a previous complete file existed: absent or broken is a loss
        return n, failed


# ------------------------------------------------------------------------ cli
def fuzz_cli(arm, rng, n):
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        poses = tmp / "p.npy"
        np.save(poses, arm.fk_batch(arm.random_q(5, rng)))
        (tmp / "deep.json").write_text("[" * 100000 + "]" * 100000)
        (tmp / "garbage.npz").write_bytes(os.urandom(300))
        (tmp / "x.txt").write_text("hello")
        r = arm.track(arm.fk_batch(arm.random_q(3, rng)))
        r.save(tmp / "t.npz")
        (tmp / "trunc.npz").write_bytes((tmp / "t.npz").read_bytes()[:400])
        ro = tmp / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        calls = [
            ["solve", "hsr_br606", "--xyz", "0.9", "0", "0.9", "--rpy", "inf", "0", "0"],
            ["solve", "hsr_br606", "--xyz", "nan", "0", "0.9"],
            ["solve", "hsr_br606", "--xyz", "1e308", "1e308", "1e308"],
            ["track", "hsr_br606", "--poses", str(tmp / "deep.json")],
            ["track", "hsr_br606", "--path", "line", "--points", "1000000000000"],
            ["track", "hsr_br606", "--path", "line", "--points", "3", "--out", str(tmp / "no" / "o.npz")],
            ["track", "hsr_br606", "--path", "line", "--points", "3", "--out", str(ro / "o.npz")],
            ["track", "hsr_br606", "--path", "line", "--max-iter", "100000000000"],
            ["batch", "hsr_br606", str(poses), "--out", str(tmp / "no" / "o.npz")],
            ["batch", "hsr_br606", str(poses), "--out", str(ro / "o.npz")],
            ["batch", "hsr_br606", str(poses), "--out", str(tmp / "x.txt")],
            ["batch", "hsr_br606", str(poses), "--out", str(poses)],
            ["batch", "hsr_br606", str(poses), "--out", str(tmp / "o.npz"), "--max-iter", "100000000000"],
            ["reach", "hsr_br606", "--grid", "2", "--out", str(tmp / "no" / "o.npz")],
            ["reach", "hsr_br606", "--grid", "100000"],
            ["view", "hsr_br606", "--trajectory", str(tmp / "trunc.npz"), "--once"],
            ["view", "hsr_br606", "--trajectory", str(tmp / "garbage.npz"), "--once"],
            ["view", "hsr_br606", "--trajectory", str(poses), "--once"],
            ["view", "ur5", "--trajectory", str(tmp / "t.npz"), "--once"],
            ["view", "hsr_br606", "--port", "-1", "--once"],
            ["view", "hsr_br606", "--port", "99999", "--once"],
            ["view", "hsr_br606", "--fps", "nan", "--once"],
            ["view", "hsr_br606", "--pose", "inf", "0", "0", "0", "0", "0", "--once"],
        ]
        if os.geteuid() == 0:  # root writes into a read-only folder: not an error there
            calls = [c for c in calls if not any(str(ro) in a for a in c)]
        calls = calls[:n] if n < len(calls) else calls
        failed = 0
        for argv in calls:
            try:
                p = subprocess.run([sys.executable, "-m", "offsetik", *argv], capture_output=True,
                                   text=True, timeout=60, env={**os.environ, "OFFSETIK_VIEW_ONCE": "1"})
            except subprocess.TimeoutExpired:
                failed += 1  # hangs
                continue
            err = p.stderr.strip()
            bad = p.returncode == 0 or "Traceback" in err or err.count("\n") > 0
            failed += bad
        ro.chmod(0o700)
        return len(calls), failed


# ------------------------------------------------------------------------ paths
def _wrap(d):
    return (d + math.pi) % (2 * math.pi) - math.pi


def fuzz_singular(arm, rng, n):
    lo, hi = np.asarray(arm.lower), np.asarray(arm.upper)
    tried = failed = 0
    while tried < n:
        qm = arm.random_q(None, rng) * 0.6
        j = 4 if tried % 2 == 0 else 2  # wrist (axes 4 and 6 aligned) or elbow
        qm[j] = rng.choice([-1, 1]) * 10 ** rng.uniform(-3.5, -2)
        d = rng.normal(size=6)
        d /= np.linalg.norm(d)
        d[j] = rng.choice([-1, 1])
        d /= np.linalg.norm(d)
        Q = qm + np.linspace(-0.4, 0.4, 50)[:, None] * d
        if (Q < lo).any() or (Q > hi).any():
            continue
        r = arm.track(arm.fk_batch(Q), Q[0])
        tried += 1
        failed += not r.all_solved or np.abs(_wrap(r.q - Q)).max() > 1e-3
    return tried, failed


def fuzz_start(arm, rng, n):
    lo, hi = np.asarray(arm.lower), np.asarray(arm.upper)
    tried = failed = 0
    while tried < n:
        q0 = arm.random_q(None, rng) * 0.8
        d = rng.normal(size=6)
        Q = q0 + np.linspace(0, 1, 50)[:, None] * (1.2 * d / np.linalg.norm(d))
        if (Q < lo).any() or (Q > hi).any():
            continue
        tried += 1
        failed += not arm.track(arm.fk_batch(Q)).all_solved
    return tried, failed


CLASSES = {
    "options": (fuzz_options, 40),
    "far": (fuzz_far, 200),
    "far-ref": (fuzz_far_ref, 2000),
    "one-path": (fuzz_one_path, 200),
    "kill": (fuzz_kill, 10),
    "cli": (fuzz_cli, 100),
    "singular": (fuzz_singular, 200),
    "start": (fuzz_start, 100),
}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="a quarter of the inputs")
    ap.add_argument("--only", default=None, help="comma-separated classes")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    names = args.only.split(",") if args.only else list(CLASSES)
    print(f"offsetik from {Path(offsetik.__file__).parent}")
    for name in names:
        fn, n = CLASSES[name]
        if args.quick:
            n = max(1, n // 4)
        rng = np.random.default_rng(args.seed)
        results = []
        for robot in (("hsr_br606",) if name in ("kill", "cli", "options") else ("hsr_br606", "ur5")):
            arm = offsetik.load(robot)
            t0 = time.perf_counter()
            tried, failed = fn(arm, rng, n)
            results.append(f"{robot} {failed}/{tried} failed ({time.perf_counter() - t0:.0f} s)")
        print(f"{name:<9} " + "; ".join(results), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
