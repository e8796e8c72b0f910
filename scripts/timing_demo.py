"""A UR5 Cartesian line passing 0.02 rad from the wrist singularity, timed: the arm slows
down there instead of exceeding a joint limit (the picture in the README, docs/timing.png).

Usage::

    python scripts/timing_demo.py [--out docs/timing.png] [--csv traj.csv]
"""

from __future__ import annotations

import argparse

import numpy as np

import offsetik

#: 0.02 rad from the UR5's wrist singularity (q5 = 0)
Q_NEAR_SINGULAR = np.array([0.3, -1.2, 1.5, -1.0, 0.02, 0.4])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="docs/timing.png", help="the plot (PNG)")
    ap.add_argument("--csv", default=None, help="also save the timed trajectory here")
    args = ap.parse_args(argv)
    arm = offsetik.load("ur5")
    Tm = arm.fk(Q_NEAR_SINGULAR)
    T0, T1 = Tm.copy(), Tm.copy()
    T0[1, 3] -= 0.1
    T1[1, 3] += 0.1
    res = arm.track(offsetik.paths.line(T0, T1, 201, orientation="hold"),
                    arm.ik(T0, q_ref=Q_NEAR_SINGULAR).q)
    tt = res.timed(arm, dt=0.002)
    p = arm.fk_batch(tt.q)[:, :3, 3]
    speed = np.linalg.norm(np.diff(p, axis=0), axis=1) / tt.dt
    k = int(np.argmin(np.abs(tt.q[:, 4])))
    fig = tt.plot(title=f"UR5, a 0.2 m line 0.02 rad from the wrist singularity: {tt.duration:.2f} s "
                        "(dashed: limits)")
    ax = fig.get_axes()[1].twinx()
    ax.plot(0.5 * (tt.t[1:] + tt.t[:-1]), speed, color="k", lw=1.0, ls=":")
    ax.set_ylabel("tool speed [m/s] (dotted)")
    fig.savefig(args.out)
    print(f"{args.out}: {tt.duration:.3f} s; tool speed {speed.max():.3f} m/s at most, "
          f"{speed[min(k, len(speed) - 1)]:.3f} m/s at |q5| = {abs(tt.q[k, 4]):.3f} rad")
    if args.csv:
        tt.save(args.csv)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
