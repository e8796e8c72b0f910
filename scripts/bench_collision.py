"""Collision-aware IK: the cost of a collision query and of filtering ``ik_all`` by a scene.

Usage::

    python scripts/bench_collision.py            # prints a Markdown table
    python scripts/bench_collision.py --json     # the same figures as JSON
    python scripts/bench_collision.py --poses 200 --queries 500   # quicker

Figures (medians over many repetitions, in this process):

* one collision query of the UR5 (``arm.collides(q, scene)``: its self pairs from the SRDF
  and a 10-obstacle scene), over random in-limit configurations;
* ``ik_all(T, scene=...)`` against ``ik_all(T)`` (UR5 in that scene, HSR-BR606 in its demo
  cell), as a ratio of the medians, the two run alternately pose by pose;
* on random poses in the HSR-BR606's demo cell (``robots/scenes/hsr_br606_demo.yaml``),
  with the upright configuration as reference: how often the nearest solution collides, and
  how often a collision-free one exists when it does.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import offsetik

ROBOTS = Path(__file__).resolve().parents[1] / "robots"
HSR_REF = np.radians([0, 90, -90, 0, 0, 0])


def ur5_scene(seed: int = 0) -> offsetik.Scene:
    """Ten obstacles (boxes, spheres, cylinders, capsules) around the UR5, 0.3 to 0.9 m out."""
    rng = np.random.default_rng(seed)
    scene = offsetik.Scene()
    for i in range(10):
        r = rng.uniform(0.3, 0.9)
        a = rng.uniform(-np.pi, np.pi)
        T = np.eye(4)
        T[:3, 3] = (r * np.cos(a), r * np.sin(a), rng.uniform(-0.2, 0.8))
        kind = ("box", "sphere", "cylinder", "capsule")[i % 4]
        if kind == "box":
            scene.add_box(f"box{i}", rng.uniform(0.05, 0.2, 3), T)
        elif kind == "sphere":
            scene.add_sphere(f"sphere{i}", rng.uniform(0.03, 0.1), T)
        elif kind == "cylinder":
            scene.add_cylinder(f"cylinder{i}", rng.uniform(0.02, 0.06), rng.uniform(0.2, 0.6), T)
        else:
            scene.add_capsule(f"capsule{i}", rng.uniform(0.02, 0.06), rng.uniform(0.2, 0.6), T)
    return scene


def time_query(arm, scene, n: int) -> dict:
    Q = arm.random_q(n, rng=1)
    arm.collides(Q[0], scene)  # build the collision model and the scene's workspace
    times, hits, fk = np.zeros(n), np.zeros(n, bool), np.zeros(n)
    for k, q in enumerate(Q):
        t0 = time.perf_counter()
        hits[k] = arm.collides(q, scene)
        t1 = time.perf_counter()
        arm.fk(q)  # baseline in the same loop: one Pinocchio FK through the API
        t2 = time.perf_counter()
        times[k], fk[k] = t1 - t0, t2 - t1
    return {"median_us": float(np.median(times) * 1e6),
            "fk_median_us": float(np.median(fk) * 1e6),
            "ratio_to_fk": float(np.median(times) / np.median(fk)),
            "median_free_us": float(np.median(times[~hits]) * 1e6),
            "colliding_fraction": float(hits.mean()), "queries": n,
            "obstacles": len(scene), "self_pairs": len(arm._collision_model().self_pairs)}


def time_ik_all(arm, scene, n: int, seed: int) -> dict:
    poses = arm.fk_batch(arm.random_q(n, rng=seed))
    arm.ik_all(poses[0], scene=scene)
    t_plain, t_scene = np.zeros(n), np.zeros(n)
    kept = total = 0
    for k, T in enumerate(poses):
        t0 = time.perf_counter()
        every = arm.ik_all(T)
        t1 = time.perf_counter()
        free = arm.ik_all(T, scene=scene)
        t2 = time.perf_counter()
        t_plain[k], t_scene[k] = t1 - t0, t2 - t1
        total += len(every)
        kept += len(free)
    return {"plain_median_us": float(np.median(t_plain) * 1e6),
            "scene_median_us": float(np.median(t_scene) * 1e6),
            "ratio": float(np.median(t_scene) / np.median(t_plain)),
            "solutions": total, "collision_free": kept, "poses": n}


def demo_figure(n: int) -> dict:
    arm = offsetik.load("hsr_br606")
    scene = offsetik.Scene.load(ROBOTS / "scenes" / "hsr_br606_demo.yaml")
    poses = arm.fk_batch(arm.random_q(n, rng=7))
    solved = nearest_collides = free_exists = 0
    t_plain, t_scene = [], []
    for T in poses:
        t0 = time.perf_counter()
        r = arm.ik(T, HSR_REF)
        t1 = time.perf_counter()
        rs = arm.ik(T, HSR_REF, scene=scene)
        t2 = time.perf_counter()
        t_plain.append(t1 - t0)
        t_scene.append(t2 - t1)
        if not r.success:
            continue
        solved += 1
        if arm.collides(r.q, scene):
            nearest_collides += 1
            free_exists += bool(rs.success)
    return {"poses": n, "solved": solved, "nearest_collides": nearest_collides,
            "nearest_collides_fraction": nearest_collides / max(solved, 1),
            "free_alternative_when_it_does": free_exists,
            "free_alternative_fraction": free_exists / max(nearest_collides, 1),
            "ik_median_us": float(np.median(t_plain) * 1e6),
            "ik_scene_median_us": float(np.median(t_scene) * 1e6)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--queries", type=int, default=3000, help="collision queries (default 3000)")
    parser.add_argument("--poses", type=int, default=1000, help="poses per IK figure (default 1000)")
    parser.add_argument("--json", action="store_true", help="print JSON")
    args = parser.parse_args(argv)
    ur5 = offsetik.load("ur5")
    hsr = offsetik.load("hsr_br606")
    scene = ur5_scene()
    demo = offsetik.Scene.load(ROBOTS / "scenes" / "hsr_br606_demo.yaml")
    out = {
        "ur5_query": time_query(ur5, scene, args.queries),
        "ur5_ik_all": time_ik_all(ur5, scene, args.poses, 2),
        "hsr_ik_all": time_ik_all(hsr, demo, args.poses, 3),
        "hsr_demo": demo_figure(args.poses),
    }
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    q, u, h, d = out["ur5_query"], out["ur5_ik_all"], out["hsr_ik_all"], out["hsr_demo"]
    print("| figure | value |")
    print("|---|---|")
    print(f"| UR5 collision query ({q['self_pairs']} self pairs + {q['obstacles']} obstacles), "
          f"median all / collision-free | {q['median_us']:.1f} / {q['median_free_us']:.1f} us "
          f"({q['colliding_fraction']:.0%} of random configurations collide; "
          f"{q['ratio_to_fk']:.1f}x one arm.fk, {q['fk_median_us']:.1f} us, same loop) |")
    for name, r in (("UR5, 10 obstacles", u), ("HSR-BR606, demo cell", h)):
        print(f"| ik_all with scene / without, {name} | {r['scene_median_us']:.1f} / "
              f"{r['plain_median_us']:.1f} us = {r['ratio']:.2f}x "
              f"({r['collision_free']} of {r['solutions']} solutions kept) |")
    print(f"| HSR-BR606 demo cell, {d['poses']} random poses, reference upright: nearest "
          f"solution collides | {d['nearest_collides']} of {d['solved']} solved "
          f"({d['nearest_collides_fraction']:.1%}) |")
    print(f"| ... and a collision-free solution exists | {d['free_alternative_when_it_does']} of "
          f"{d['nearest_collides']} ({d['free_alternative_fraction']:.0%}) |")
    print(f"| ik(T, q_ref) with scene / without, median | {d['ik_scene_median_us']:.1f} / "
          f"{d['ik_median_us']:.1f} us |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
