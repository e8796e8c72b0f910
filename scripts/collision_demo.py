"""Collision-aware IK on the HSR-BR606: the nearest solution hits a post, a free one is chosen.

Usage::

    python scripts/collision_demo.py                     # print the two solutions
    python scripts/collision_demo.py --view              # and show every solution in the browser
    python scripts/collision_demo.py --screenshot docs/collision.png   # headless Chromium

The cell is ``robots/scenes/hsr_br606_demo.yaml`` (a table in front of the arm, a post beside
it).  The reference is the upright configuration; the target is the tool pose of
``TARGET_Q``.  ``arm.ik(T, q_ref)`` returns the solution nearest the reference, which puts the
forearm through the post; ``arm.ik(T, q_ref, scene=scene)`` returns the nearest one that
collides with nothing.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

import offsetik

ROBOTS = Path(__file__).resolve().parents[1] / "robots"
SCENE = ROBOTS / "scenes" / "hsr_br606_demo.yaml"
Q_REF = np.radians([0, 90, -90, 0, 0, 0])  # upright
TARGET_Q = np.array([1.96, 2.87, 0.38, 0.28, 0.01, -2.91])  # radians


def _deg(q) -> str:
    return " ".join(f"{x:+7.1f}" for x in np.degrees(q))


def screenshot(url: str, out: Path, size=(1600, 700), budget_ms: int = 8000) -> None:
    """Save a PNG of ``url`` with headless Chromium (the flags tests/test_browser.py uses)."""
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        raise SystemExit("headless Chromium is not installed (apt-get install chromium)")
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu",
                        "--disable-background-networking", "--disable-component-update",
                        "--disable-sync", "--disable-quic", "--no-first-run",
                        f"--user-data-dir={profile}", f"--window-size={size[0]},{size[1]}",
                        f"--virtual-time-budget={budget_ms}", f"--screenshot={out}", url],
                       check=True, capture_output=True, timeout=120)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--view", action="store_true", help="show every solution in the browser")
    parser.add_argument("--screenshot", metavar="PNG", default=None,
                        help="save a picture of every solution (needs headless Chromium)")
    args = parser.parse_args(argv)
    arm = offsetik.load("hsr_br606")
    scene = offsetik.Scene.load(SCENE)
    T = arm.fk(TARGET_Q)
    nearest = arm.ik(T, Q_REF)
    free = arm.ik(T, Q_REF, scene=scene)
    every = arm.ik_all(T, Q_REF, scene=scene, colliding=True)
    print(f"HSR-BR606 in {SCENE.name} ({', '.join(o.name for o in scene)}); target "
          f"xyz {np.round(T[:3, 3], 3).tolist()} m, reference upright")
    print(f"nearest solution     (deg) {_deg(nearest.q)}  |dq| {np.linalg.norm(nearest.q - Q_REF):.2f} rad"
          f"  collides: {', '.join(str(c) for c in arm.collisions(nearest.q, scene)) or 'no'}")
    print(f"collision-free choice (deg) {_deg(free.q)}  |dq| {np.linalg.norm(free.q - Q_REF):.2f} rad"
          f"  clearance {arm.clearance(free.q, scene)[0] * 1e3:.0f} mm ({free.message()})")
    n_free = sum(r.success for r in every)
    print(f"{len(every)} solutions in all, {n_free} collision-free; the colliding ones:")
    for r in every:
        if not r.success:
            print(f"  (deg) {_deg(r.q)}  {r.detail}")
    if args.view or args.screenshot:
        viewer = offsetik.Viewer(arm)
        try:
            viewer.show_solutions(every, T, scene=scene, spacing=1.6)
            viewer.set_camera([3.2, 1.6, 1.6], target=[0.0, 0.0, 0.0])  # metres: the row, three-quarter
            if args.screenshot:
                time.sleep(0.5)
                screenshot(viewer.url, Path(args.screenshot))
                print(f"saved {args.screenshot}")
            if args.view:
                print(viewer.url, flush=True)
                viewer.serve_forever()
        finally:
            viewer.close()
    return 0 if free.success and arm.collides(nearest.q, scene) else 1


if __name__ == "__main__":
    raise SystemExit(main())
