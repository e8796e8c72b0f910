"""One Arm hammered from several threads with every public method, compared bit for bit
with the same calls made serially.

The arm is the bundled HSR-BR606 with its joint 6 made continuous (so that Pinocchio's
configuration vector is not the 6 angles: cos/sin for joint 6) and its collision cylinders,
among the obstacles of a small scene.  Every call (``fk``, ``fk_batch``, ``jacobian``,
``within_limits``, ``check_q``, ``to_pinocchio``, ``random_q``, ``ik`` with and without
``q_ref``, ``nearest=False``, ``best_effort``, ``scene``, ``ik_all`` with and without a scene,
``ik_batch``, ``ik_all_batch``, ``track``, ``collides``, ``collisions``, ``clearance``, and the
properties) is made once serially; then each thread makes them again in its own shuffled
order, over and over, with Python's thread switch interval at 1 µs, and every answer is
compared with the serial one (floats by their bits, arrays by their bytes; the solve times
of a trajectory are left out).

Run::

    python scripts/hammer_threads.py --runs 10 --seconds 10

prints, per run, the calls made and the mismatches (there must be none).  The test
``tests/test_model.py::test_one_arm_hammered_from_eight_threads_equals_serial`` runs it
briefly.
"""

from __future__ import annotations

import argparse
import dataclasses
import enum
import json
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

import offsetik

THREADS = 8


def continuous_hsr(folder) -> offsetik.Arm:
    """The bundled HSR-BR606 with joint 6 continuous (its collision cylinders kept)."""
    src = offsetik.load("hsr_br606").urdf_path
    text = Path(src).read_text()
    start = text.index('<joint name="joint6"')
    end = text.index("</joint>", start)
    block = text[start:end].replace('type="revolute"', 'type="continuous"', 1)
    path = Path(folder) / "hsr_continuous.urdf"
    path.write_text(text[:start] + block + text[end:])
    return offsetik.Arm.from_urdf(path, tip="tool0")


def scene() -> offsetik.Scene:
    """A wall and a ball near the HSR, and a far box."""
    return (offsetik.Scene()
            .add_box("wall", [0.05, 2.0, 2.0], {"xyz": [0.9, 0.0, 0.8]})
            .add_sphere("ball", 0.15, {"xyz": [0.5, 0.5, 1.2]})
            .add_box("far", [0.2, 0.2, 0.2], {"xyz": [5.0, 5.0, 0.0]}))


def calls(arm, sc, seed: int = 0) -> list:
    """(name, call) of every public method of ``arm`` on fixed inputs."""
    rng = np.random.default_rng(seed)
    Q = arm.random_q(6, rng)
    T = arm.fk_batch(Q)
    Qr = Q + rng.uniform(-0.1, 0.1, Q.shape)
    far = T[0].copy()
    far[:3, 3] *= 3.0  # out of reach: best_effort works
    line = offsetik.paths.line(T[0], T[0] @ _shift(0.05), 8)
    out = [
        ("solver_class", lambda: arm.solver_class),
        ("wrist", lambda: arm.wrist),
        ("joints", lambda: arm.joints),
        ("screw_axes", lambda: arm.screw_axes),
        ("fk_batch", lambda: arm.fk_batch(Q)),
        ("ik_batch", lambda: arm.ik_batch(T, Qr)),
        ("ik_all_batch", lambda: arm.ik_all_batch(T[:3])),
        ("ik best_effort", lambda: arm.ik(far, best_effort=True)),
        ("track", lambda: arm.track(line, Q[0])),
        ("ik_all scene", lambda: arm.ik_all(T[1], scene=sc, colliding=True)),
        ("random_q", lambda: arm.random_q(3, rng=7)),
    ]
    for k in range(len(Q)):
        q, t, r = Q[k], T[k], Qr[k]
        out += [
            (f"fk {k}", lambda q=q: arm.fk(q)),
            (f"jacobian {k}", lambda q=q: arm.jacobian(q)),
            (f"within_limits {k}", lambda q=q: arm.within_limits(q)),
            (f"check_q {k}", lambda q=q: arm.check_q(list(q))),
            (f"to_pinocchio {k}", lambda q=q: arm.to_pinocchio(q)),
            (f"ik {k}", lambda t=t: arm.ik(t)),
            (f"ik q_ref {k}", lambda t=t, r=r: arm.ik(t, r)),
            (f"ik nearest=False {k}", lambda t=t, r=r: arm.ik(t, r, nearest=False)),
            (f"ik scene {k}", lambda t=t, r=r: arm.ik(t, r, scene=sc)),
            (f"ik_all {k}", lambda t=t: arm.ik_all(t)),
            (f"collides {k}", lambda q=q: arm.collides(q, sc)),
            (f"collides margin {k}", lambda q=q: arm.collides(q, sc, margin=0.05)),
            (f"collisions {k}", lambda q=q: arm.collisions(q, sc, margin=0.05)),
            (f"clearance {k}", lambda q=q: arm.clearance(q, sc)),
        ]
    return out


def _shift(dx: float) -> np.ndarray:
    M = np.eye(4)
    M[0, 3] = dx
    return M


def canon(x):
    """A value that is equal for two answers exactly when they are equal bit for bit."""
    if isinstance(x, np.ndarray):
        return ("array", x.dtype.str, x.shape, x.tobytes())
    if isinstance(x, (float, np.floating)):
        return ("float", float(x).hex())
    if isinstance(x, enum.Enum):
        return ("enum", type(x).__name__, x.name)
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return (type(x).__name__,) + tuple(
            (f.name, canon(getattr(x, f.name))) for f in dataclasses.fields(x)
            if f.name not in ("time", "total_time"))  # a trajectory's solve times
    if isinstance(x, dict):
        return ("dict",) + tuple(sorted((repr(k), canon(v)) for k, v in x.items()))
    if isinstance(x, (list, tuple)):
        return (type(x).__name__,) + tuple(canon(v) for v in x)
    return ("other", repr(x))


def hammer(cs: list, threads: int = THREADS, seconds: float = 1.0, min_rounds: int = 1) -> dict:
    """Each of ``threads`` threads makes every call of ``cs`` in its own shuffled order, again
    and again for ``seconds`` (at least ``min_rounds`` times); every answer is compared with
    the serial one.  Returns the calls made and the mismatches (call names)."""
    expected = [canon(f()) for _, f in cs]
    made = [0] * threads
    bad: list = []
    errors: list = []
    start = threading.Barrier(threads)
    old = sys.getswitchinterval()

    def work(k: int) -> None:
        rng = np.random.default_rng(1000 + k)
        try:
            start.wait()
            end = time.perf_counter() + seconds
            rounds = 0
            while rounds < min_rounds or time.perf_counter() < end:
                for i in rng.permutation(len(cs)):
                    name, f = cs[i]
                    if canon(f()) != expected[i]:
                        bad.append(name)
                    made[k] += 1
                rounds += 1
        except Exception as exc:  # reported by the caller
            errors.append(f"{type(exc).__name__}: {exc}")

    sys.setswitchinterval(1e-6)
    try:
        pool = [threading.Thread(target=work, args=(k,)) for k in range(threads)]
        for t in pool:
            t.start()
        for t in pool:
            t.join()
    finally:
        sys.setswitchinterval(old)
    return {"calls": sum(made), "distinct_calls": len(cs), "mismatches": sorted(set(bad)),
            "mismatch_count": len(bad), "errors": errors}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--threads", type=int, default=THREADS)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        arm = continuous_hsr(tmp)
        cs = calls(arm, scene())
        runs = []
        for r in range(args.runs):
            t0 = time.perf_counter()
            res = hammer(cs, args.threads, args.seconds)
            res["wall_s"] = round(time.perf_counter() - t0, 2)
            runs.append(res)
            if not args.json:
                print(f"run {r + 1}: {res['calls']} calls in {res['wall_s']} s by {args.threads} "
                      f"threads, {res['mismatch_count']} mismatches {res['mismatches'][:8]}, "
                      f"{len(res['errors'])} errors {res['errors'][:2]}", flush=True)
    if args.json:
        print(json.dumps(runs, indent=1))
    return int(any(r["mismatch_count"] or r["errors"] for r in runs))


if __name__ == "__main__":
    sys.exit(main())
