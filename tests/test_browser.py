"""End to end in a real browser: the HSR-BR606 tracking a rectangle, rendered by headless Chromium.

A meshcat server is started on free loopback ports, the solved rectangle is saved to ``.npz``
and shown through :func:`offsetik.viewer.view_trajectory` (the file path the CLI and the demo
use), and Chromium takes screenshots of the page.  The screenshots are kept in
``test-artifacts/`` at the repository root.

Chromium runs with a fresh profile, a virtual-time budget (WebGL falls back to software
rendering without a GPU) and a hard timeout; its whole process group is killed if it
overruns, and the run retried with a fresh profile.  Do not add ``--use-gl=swiftshader``: it renders a blank page here.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess

import numpy as np
import pytest

from conftest import REPO

pytestmark = pytest.mark.browser

CHROMIUM = shutil.which("chromium")
if CHROMIUM is None:
    pytest.skip("headless Chromium not installed (apt-get install chromium)",
                allow_module_level=True)

import offsetik.viewer as viewer_mod  # noqa: E402
Image = pytest.importorskip("PIL.Image")

ARTIFACTS = REPO / "test-artifacts"
SIZE = (1024, 768)
#: the paper's rectangle start (Section 3.2; docs/errata.md item 6: joint 6 taken as 0)
Q_RECT_START = np.radians([0.0, 90.0, 0.0, 0.0, -90.0, 0.0])
Q_MOVED = np.array([1.1, 1.3, -0.3, 0.0, 0.6, 0.0])


def _chromium_once(url: str, out, profile, budget_ms: int, timeout: float):
    """One headless Chromium run; returns (returncode or None on timeout, stderr tail)."""
    args = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
            "--disable-background-networking", "--disable-component-update", "--disable-sync",
            "--disable-quic", "--no-first-run", f"--user-data-dir={profile}",
            f"--window-size={SIZE[0]},{SIZE[1]}", f"--virtual-time-budget={budget_ms}",
            f"--screenshot={out}", url]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True)
    try:
        _, err = proc.communicate(timeout=timeout)
        code = proc.returncode
    except subprocess.TimeoutExpired:
        err, code = b"", None
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)  # chromium and its helpers: our own group
            proc.communicate(timeout=10)
    return code, err.decode(errors="replace")[-2000:]


#: headless Chromium occasionally never exits on a loaded 2-core machine (seen once in CI, at
#: 60 s, with the page already served): a run that hangs is retried with a fresh profile
ATTEMPTS = 3


def screenshot(url: str, out, profile, budget_ms: int = 5000, timeout: float = 60.0) -> np.ndarray:
    """Load ``url`` in headless Chromium, save a PNG to ``out``, return it as (H, W, 3) uint8.

    A run that exits non-zero fails at once; a run that hangs past ``timeout`` is killed and
    retried (up to :data:`ATTEMPTS` runs, each with its own fresh profile).
    """
    log = []
    for attempt in range(ATTEMPTS):
        if out.exists():
            out.unlink()
        code, err = _chromium_once(url, out, f"{profile}-{attempt}", budget_ms, timeout)
        if code is None:
            log.append(f"attempt {attempt + 1}: no exit after {timeout:.0f} s")
            continue
        assert code == 0 and out.exists(), f"chromium failed ({code}): {err}"
        return np.asarray(Image.open(out).convert("RGB"))
    pytest.fail("headless Chromium hung on every attempt: " + "; ".join(log))


def orange_mask(img: np.ndarray) -> np.ndarray:
    """Pixels of the arm's rods: URDF rgba (1.0, 0.45, 0.0), shaded by meshcat's lights."""
    r, g, b = (img[..., i].astype(float) for i in range(3))
    return (r > 120) & (g > 0.25 * r) & (g < 0.65 * r) & (b < 0.25 * r)


def assert_rendered(img: np.ndarray, what: str) -> None:
    assert img.shape[:2] == (SIZE[1], SIZE[0]), f"{what}: size {img.shape}"
    flat = img.reshape(-1, 3)
    colours = len(np.unique(flat[:: 7], axis=0))
    assert flat.std(axis=0).max() > 10 and colours > 100, f"{what}: the page looks blank"




def test_rectangle_renders_in_chromium_and_follows_show(hsr, server, tmp_path):
    from offsetik import paths

    ARTIFACTS.mkdir(exist_ok=True)
    # the paper's 80-point rectangle (Section 3.2), solved point by point
    start = hsr.fk(Q_RECT_START)
    result = hsr.track(paths.rectangle(start, 0.3, 0.2, 20, plane="yz"), q_start=Q_RECT_START)
    assert np.isfinite(result.q).all()
    saved = result.save(tmp_path / "rectangle.npz")

    with viewer_mod.Viewer(hsr, server=server) as viewer:
        assert viewer_mod.view_trajectory(hsr, saved, viewer=viewer) is viewer
        first = screenshot(viewer.url, ARTIFACTS / "browser-trajectory.png", tmp_path / "p1")
        assert_rendered(first, "trajectory page")
        orange1 = orange_mask(first)
        assert orange1.sum() > 1000, f"only {orange1.sum()} orange pixels: no arm on the page"

        viewer.show(Q_MOVED)
        second = screenshot(viewer.url, ARTIFACTS / "browser-moved.png", tmp_path / "p2")
        assert_rendered(second, "page after show()")
        orange2 = orange_mask(second)
        assert orange2.sum() > 1000, f"only {orange2.sum()} orange pixels after show()"
        moved = (orange1 ^ orange2).sum()
        assert moved > 1000, f"the arm did not move on the page ({moved} pixels changed)"
