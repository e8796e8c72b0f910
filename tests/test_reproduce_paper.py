"""scripts/reproduce_paper.py --quick writes a report with the paper's tables and figures."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import REPO

SCRIPT = REPO / "scripts" / "reproduce_paper.py"

pytest.importorskip("matplotlib", reason="the report's plots need matplotlib (offsetik[plots])")

HEADINGS = ("Table III", "Table IV", "Table V", "Fig. 7", "Fig. 9", "Fig. 10", "Fig. 12",
            "Fig. 13", "Fig. 14")
PNGS = ("fig07_error_distribution.png", "fig09_iterations.png", "fig10_time.png",
        "fig12_joint_trajectories.png", "fig13_path_error.png", "fig14_tracking.png")


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    proc = subprocess.run([sys.executable, str(SCRIPT), "--quick", "--out", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return out, (out / "report.md").read_text(encoding="utf-8")


def test_report_has_every_table_and_figure_under_the_papers_names(quick_report):
    out, text = quick_report
    headings = [line for line in text.splitlines() if line.startswith("### ")]
    for name in HEADINGS:
        assert any(h.startswith(f"### {name} ") for h in headings), name
    for png in PNGS:
        assert (out / png).stat().st_size > 10_000, png
        assert f"]({png})" in text
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_report_states_machine_versions_and_the_papers_figures(quick_report):
    _, text = quick_report
    for fact in ("platform", "CPU", "logical CPUs", "numpy", "pinocchio", "Intel Core i5-7400",
                 "MATLAB 2019b", "0.01438", "2.09050", "0.00119", "0.02846", "0.067", "0.242",
                 "14.43", "0.393", "0.346", "0.263"):
        assert fact in text, fact
    # the missing sixth angle of Sec. 3.2 is chosen and justified, and the tool is vertical
    assert "(0, 90, 0, 0, −90, 0)°" in text and "vertical tool axis" in text


def test_results_match_the_reproduction_claims(quick_report):
    out, _ = quick_report
    res = json.loads((out / "results.json").read_text())
    assert res["config"]["reps_31"] == 1  # quick mode
    sec32 = res["sec32"]
    assert sec32["solved_1e-6"] == 80 and sec32["solved_1e-10"] == 80
    np.testing.assert_allclose(sec32["tool_axis"], [0, 0, -1], atol=1e-12)
    assert sec32["errors_1e-10"]["max"] < 1e-10
    assert sec32["errors_1e-6"]["max"] < 1e-6
    t3 = res["sec31"]["table3"]
    assert max(abs(v) for row in t3["1e-10"].values() for v in row) < 1e-2  # in 1e-6 rad
    for tol, row in res["sec31"]["fig9"].items():
        assert row["paper_seed"][0] <= row["paper_max"], tol  # no more iterations than the paper


def test_without_the_comparison_peer_the_section_says_so(tmp_path):
    """Section 3.3 with Robotics Toolbox unavailable (forced): a statement, no failure."""
    spec = importlib.util.spec_from_file_location("reproduce_paper", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import offsetik
    from offsetik import paths

    arm = offsetik.load("hsr_br606")
    q0 = np.radians(mod.RECT_START_DEG)
    poses = paths.rectangle(arm.fk(q0), 0.5, 0.5, 5, plane="yz")
    tr = arm.track(poses, q0, tol=1e-6)
    shared = {"poses": poses, "q0": q0, "e_ours": tr.error, "e_ours_10": tr.error,
              "time_ours": {"per_point": {"mean": float(tr.time.mean())},
                            "per_path": {"mean": tr.total_time}, "reps": 1}}
    cfg = {"no_rtb": True, "reps_rtb": 1}
    lines, res = mod.section_33(arm, cfg, plt, tmp_path, shared)
    text = "\n".join(lines)
    assert res["rtb"]["available"] is False
    assert "Comparison peer not available" in text and "pip install 'offsetik[bench]'" in text
    assert "### Table IV" in text and "### Table V" in text and "not installed" in text
