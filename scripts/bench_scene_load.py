"""How long a large scene file takes to load and answer its first query.

The scene is ``bench_collision.hall(N)`` (the UR5's 10 near obstacles and N - 10 more, 2 to
50 m away), written as YAML (``yaml.safe_dump``, as a user would) and as JSON.  Timed, as
medians over ``--reps`` repetitions in this process:

* ``yaml_load_first_s``: ``Scene.load`` of the YAML file plus the arm's first collision query
  in that scene (which builds the obstacles' tree) — the figure of issue 20 (target 1 s for
  10,000 obstacles);
* ``json_load_first_s``: the same for the JSON file;
* ``pyyaml_c_s``: ``yaml.load(text, Loader=yaml.CSafeLoader)`` alone (PyYAML's C parser with
  its Python constructor: what a scene file cost to parse before ``offsetik.yamlfile``);
* ``events_s``: iterating the C parser's events alone (the floor of any loader built on
  PyYAML's C parser);
* ``yamlfile_s``: ``offsetik.yamlfile.load`` alone.

Run::

    python scripts/bench_scene_load.py [--obstacles 10000] [--reps 5] [--json]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

import offsetik
from offsetik import yamlfile

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_collision import hall  # noqa: E402


def _median(f, reps: int) -> float:
    out = []
    for _ in range(reps):
        t0 = time.perf_counter()
        f()
        out.append(time.perf_counter() - t0)
    return float(np.median(out))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--obstacles", type=int, default=10_000)
    parser.add_argument("--reps", type=int, default=5)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    arm = offsetik.load("ur5")
    q = np.array([0.0, -1.5, 1.0, 0.0, 0.0, 0.0])
    arm.collides(q)  # the arm's own collision model: built before any scene
    doc = hall(args.obstacles)
    with tempfile.TemporaryDirectory() as tmp:
        ypath, jpath = Path(tmp) / "hall.yaml", Path(tmp) / "hall.json"
        ypath.write_text(yaml.safe_dump(doc, default_flow_style=None))
        jpath.write_text(json.dumps(doc))
        text = ypath.read_text()

        def load_first(path):
            arm.collides(q, offsetik.Scene.load(path))

        def events():
            loader = yaml.CSafeLoader(text)
            while not isinstance(loader.get_event(), yaml.StreamEndEvent):
                pass
            loader.dispose()

        out = {"obstacles": args.obstacles, "yaml_bytes": ypath.stat().st_size, "reps": args.reps,
               "yaml_load_first_s": _median(lambda: load_first(ypath), args.reps),
               "json_load_first_s": _median(lambda: load_first(jpath), args.reps),
               "pyyaml_c_s": _median(lambda: yaml.load(text, Loader=yaml.CSafeLoader), args.reps),
               "events_s": _median(events, args.reps),
               "yamlfile_s": _median(lambda: yamlfile.load(text, max_alias_nodes=10**5,
                                                           error=ValueError), args.reps)}
    out["yamlfile_over_pyyaml_c"] = out["yamlfile_s"] / out["pyyaml_c_s"]
    if args.json:
        print(json.dumps(out, indent=1))
    else:
        for k, v in out.items():
            print(f"{k:24s} {v:.3f}" if isinstance(v, float) else f"{k:24s} {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
