"""``offsetik demo``: its table says what happened, and what was (not) saved."""

from __future__ import annotations

import re

import numpy as np

from conftest import HSR_MDH_M, mdh_fk, rotation_angle
from offsetik.cli import main
from offsetik.commands.demo import POSE_A_DEG, POSE_B_DEG

N = 40


def _quintic(n):
    s = np.linspace(0.0, 1.0, n)
    h = 10 * s**3 - 15 * s**4 + 6 * s**5
    qa, qb = np.radians(POSE_A_DEG), np.radians(POSE_B_DEG)
    return qa + np.outer(h, qb - qa)


def test_demo_says_nothing_was_saved_and_how_to_save_or_view(capsys):
    """Item 7: without --out/--view the demo says that nothing was saved and names both."""
    assert main(["demo", "--points", str(N)]) == 0
    out = capsys.readouterr().out
    last = out.strip().splitlines()[-1]
    assert last.startswith("nothing saved:") and "--out" in last and "--view" in last
    assert "equal to the interpolated joints" not in out  # read like a failure rate


def test_demo_branch_counts_add_up_to_exact_solutions(capsys, tmp_path):
    """The "interpolated branch / another branch" row counts exact solutions only: checked
    against the paper's MDH FK on the saved joints and an independent quintic."""
    path = tmp_path / "demo.npz"
    assert main(["demo", "--points", str(N), "--out", str(path)]) == 0
    out = capsys.readouterr().out
    assert "nothing saved" not in out and f"saved {path}" in out
    row = next(line for line in out.splitlines() if "on another branch" in line)
    same, other = (int(x) for x in re.search(r"\| (\d+) / (\d+) \|$", row).groups())
    assert same + other == N
    data = np.load(path)
    Q, qs = data["q"], _quintic(N)
    for q, q_interp in zip(Q, qs):
        T, T_ref = mdh_fk(HSR_MDH_M, q), mdh_fk(HSR_MDH_M, q_interp)
        assert np.linalg.norm(T[:3, 3] - T_ref[:3, 3]) < 1e-9
        assert rotation_angle(T[:3, :3], T_ref[:3, :3]) < 1e-9
    assert same == int(np.sum(np.max(np.abs(Q - qs), axis=1) < 1e-6))
    tracked = re.search(r"(\d+) of (\d+) solved, (\d+) on the interpolated", out).groups()
    assert tracked == (str(N), str(N), str(N))
