"""Collision-aware IK: the cost of a collision query and of filtering ``ik_all`` by a scene.

Usage::

    python scripts/bench_collision.py            # prints a Markdown table
    python scripts/bench_collision.py --json     # the same figures as JSON
    python scripts/bench_collision.py --poses 200 --queries 500   # quicker
    python scripts/bench_collision.py --scale-only  # only the 10 / 1,000 / 10,000 obstacle rows

Figures (medians over many repetitions, in this process):

* one collision query of the UR5 (``arm.collides(q, scene)``: its self pairs from the SRDF
  and a 10-obstacle scene), over random in-limit configurations;
* ``ik_all(T, scene=...)`` against ``ik_all(T)`` (UR5 in that scene, HSR-BR606 in its demo
  cell), as a ratio of the medians, the two run alternately pose by pose;
* on random poses in the HSR-BR606's demo cell (``robots/scenes/hsr_br606_demo.yaml``),
  with the upright configuration as reference: how often the nearest solution collides, and
  how often a collision-free one exists when it does;
* scenes of 10, 1,000 and 10,000 obstacles around the UR5 (the 10 near ones above, the rest
  2 to 50 m away: a hall of boxes, spheres, cylinders and capsules), read from a scene file
  (a JSON file and a YAML one, each read ``--load-reps`` times, alternately):
  ``Scene.load`` plus the first query (which builds the obstacles' AABB tree), medians of
  wall and CPU seconds, and the median of later queries of collision-free configurations,
  the scene sizes interleaved query by query, as a ratio to the 10-obstacle scene's.
"""

from __future__ import annotations

import argparse
import json
import tempfile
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
            "obstacles": len(scene), "self_pairs": len(arm.collision_model.self_pairs)}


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


def hall(n: int, seed: int = 0) -> dict:
    """A scene file's contents: the 10 near obstacles of :func:`ur5_scene` and ``n - 10``
    more, 2 to 50 m from the base (rpy poses, as a file writes them)."""
    items = [{"name": o.name, o.shape: list(o.size) if len(o.size) > 1 else o.size[0],
              "pose": [list(map(float, row)) for row in o.pose]} for o in ur5_scene()]
    rng = np.random.default_rng(seed)
    for i in range(max(0, n - len(items))):
        r, a = rng.uniform(2.0, 50.0), rng.uniform(-np.pi, np.pi)
        pose = {"xyz": [float(r * np.cos(a)), float(r * np.sin(a)), float(rng.uniform(0, 2))],
                "rpy": [0.0, 0.0, float(rng.uniform(-np.pi, np.pi))]}
        kind = ("box", "sphere", "cylinder", "capsule")[i % 4]
        size = {"box": list(map(float, rng.uniform(0.1, 0.5, 3))), "sphere": float(rng.uniform(0.05, 0.3)),
                "cylinder": [float(rng.uniform(0.05, 0.2)), float(rng.uniform(0.2, 1.0))],
                "capsule": [float(rng.uniform(0.05, 0.2)), float(rng.uniform(0.2, 1.0))]}[kind]
        items.append({"name": f"far{i}", kind: size, "pose": pose})
    return {"obstacles": items}


def time_scale(arm, sizes, queries: int, reps: int = 5, load_reps: int = 5) -> dict:
    """Load + first query (JSON and YAML files, ``load_reps`` times each, alternately: medians,
    wall and CPU seconds), and the later collision-free queries, per scene size."""
    import yaml

    arm.collides(np.zeros(6))  # the arm's own collision model: built once, before any scene
    near = ur5_scene()
    Q = [q for q in arm.random_q(4 * queries, rng=5) if not arm.collides(q, near)][:queries]
    out, scenes = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            doc = hall(n)
            files = {"json": Path(tmp) / f"hall{n}.json", "yaml": Path(tmp) / f"hall{n}.yaml"}
            files["json"].write_text(json.dumps(doc))
            files["yaml"].write_text(yaml.safe_dump(doc, default_flow_style=None))
            runs = {f: {"load": [], "first": [], "cpu": []} for f in files}
            for _ in range(load_reps):
                for f, path in files.items():  # a new Scene each time: its tree is built again
                    c0, t0 = time.process_time(), time.perf_counter()
                    scene = offsetik.Scene.load(path)
                    t1 = time.perf_counter()
                    arm.collides(Q[0], scene)  # builds the obstacles' tree
                    t2, c2 = time.perf_counter(), time.process_time()
                    runs[f]["load"].append(t1 - t0)
                    runs[f]["first"].append(t2 - t1)
                    runs[f]["cpu"].append(c2 - c0)
                    if f == "json":
                        scenes[n] = scene
            med = {f: {k: float(np.median(v)) for k, v in r.items()} for f, r in runs.items()}
            out[n] = {"obstacles": len(scenes[n]), "json_bytes": files["json"].stat().st_size,
                      "yaml_bytes": files["yaml"].stat().st_size, "load_reps": load_reps,
                      "load_s": med["json"]["load"], "first_query_s": med["json"]["first"],
                      "load_first_s": float(np.median(np.add(runs["json"]["load"], runs["json"]["first"]))),
                      "load_first_cpu_s": med["json"]["cpu"],
                      "yaml_load_s": med["yaml"]["load"], "yaml_first_query_s": med["yaml"]["first"],
                      "yaml_load_first_s": float(np.median(np.add(runs["yaml"]["load"],
                                                                  runs["yaml"]["first"]))),
                      "yaml_load_first_cpu_s": med["yaml"]["cpu"]}
    times = {n: [] for n in sizes}
    for _ in range(reps):  # interleaved, so that the machine's drifts hit every size alike
        for q in Q:
            for n in sizes:
                a = time.perf_counter()
                hit = arm.collides(q, scenes[n])
                times[n].append(time.perf_counter() - a)
                assert not hit, "a far obstacle collides: the scene is not what it should be"
    base = float(np.median(times[sizes[0]]))
    for n in sizes:
        med = float(np.median(times[n]))
        out[n].update(later_median_us=med * 1e6, ratio_to_smallest=med / base, queries=len(times[n]))
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--queries", type=int, default=3000, help="collision queries (default 3000)")
    parser.add_argument("--poses", type=int, default=1000, help="poses per IK figure (default 1000)")
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.add_argument("--sizes", default="10,1000,10000",
                        help="obstacle counts of the scaling rows (default 10,1000,10000)")
    parser.add_argument("--scale-queries", type=int, default=300,
                        help="collision-free configurations per scaling row (default 300)")
    parser.add_argument("--scale-only", action="store_true", help="only the scaling rows")
    parser.add_argument("--load-reps", type=int, default=5,
                        help="loads of each scene file per scaling row, medians (default 5)")
    args = parser.parse_args(argv)
    sizes = [int(v) for v in args.sizes.split(",")]
    ur5 = offsetik.load("ur5")
    if args.scale_only:
        scale = time_scale(ur5, sizes, args.scale_queries, load_reps=args.load_reps)
        if args.json:
            print(json.dumps({"scale": scale}, indent=2))
        else:
            print("| figure | value |")
            print("|---|---|")
            print_scale(scale)
        return 0
    hsr = offsetik.load("hsr_br606")
    scene = ur5_scene()
    demo = offsetik.Scene.load(ROBOTS / "scenes" / "hsr_br606_demo.yaml")
    out = {
        "ur5_query": time_query(ur5, scene, args.queries),
        "ur5_ik_all": time_ik_all(ur5, scene, args.poses, 2),
        "hsr_ik_all": time_ik_all(hsr, demo, args.poses, 3),
        "hsr_demo": demo_figure(args.poses),
        "scale": time_scale(ur5, sizes, args.scale_queries, load_reps=args.load_reps),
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
    print_scale(out["scale"])
    return 0


def print_scale(scale: dict) -> None:
    first = next(iter(scale))
    for n, r in scale.items():
        print(f"| UR5 among {n:,} obstacles: Scene.load (JSON, {r['json_bytes'] / 1e3:,.0f} kB) + first "
              f"query, median of {r['load_reps']} / later collision-free query, median | "
              f"{r['load_s']:.3f} s + {r['first_query_s']:.3f} s = {r['load_first_s']:.3f} s "
              f"(CPU {r['load_first_cpu_s']:.3f} s) / {r['later_median_us']:.1f} us "
              f"= {r['ratio_to_smallest']:.2f}x the {first:,}-obstacle query |")
    for n, r in scale.items():
        print(f"| UR5 among {n:,} obstacles: Scene.load (YAML, {r['yaml_bytes'] / 1e3:,.0f} kB) + first "
              f"query, median of {r['load_reps']} | {r['yaml_load_s']:.3f} s + "
              f"{r['yaml_first_query_s']:.3f} s = {r['yaml_load_first_s']:.3f} s "
              f"(CPU {r['yaml_load_first_cpu_s']:.3f} s) |")


if __name__ == "__main__":
    raise SystemExit(main())
