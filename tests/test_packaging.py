"""The wheel: build it, install it (not editable) into a fresh venv, use it outside the repo.

The fresh venv gets offsetik only from the wheel.  Its dependencies (Pinocchio, yourdfpy,
...) are borrowed from the running interpreter's site-packages through a ``.pth`` file, so
the test needs no network for them; the ``.pth`` also drops the editable install's source
folder from ``sys.path`` so that nothing can be imported from the checkout by accident.
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
import sysconfig
import textwrap
import zipfile
from pathlib import Path

import numpy as np
import pytest

import offsetik
from conftest import HSR_MDH_M, REPO, mdh_fk


def _run(args, cwd, timeout=300):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env["PYTHONNOUSERSITE"] = "1"
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    proc = subprocess.run([str(a) for a in args], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout)
    assert proc.returncode == 0, f"{args} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}"
    return proc


def _build_wheel(outdir: Path) -> Path:
    args = [sys.executable, "-m", "build", "--wheel", "--outdir", outdir]
    if importlib.util.find_spec("hatchling") is not None:
        args.append("--no-isolation")  # the backend is here already: no download
    _run([*args, REPO], cwd=REPO)
    wheels = sorted(outdir.glob("offsetik-*.whl"))
    assert len(wheels) == 1, wheels
    return wheels[0]


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(python of the fresh venv, its site-packages, the wheel) with offsetik installed."""
    tmp = tmp_path_factory.mktemp("packaging")
    wheel = _build_wheel(tmp / "dist")
    venv = tmp / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", venv], cwd=tmp)
    py = venv / "bin" / "python"
    _run([sys.executable, "-m", "pip", "--python", py, "install", "--no-deps", "--no-index", "-q", wheel],
         cwd=tmp)
    site_new = Path(
        _run([py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], cwd=tmp).stdout.strip()
    )
    assert site_new.is_relative_to(venv)
    outer = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    editable_src = str(Path(offsetik.__file__).resolve().parents[1])  # .../src of the checkout
    lines = [
        "import site, sys; "
        + "; ".join(f"site.addsitedir({p!r})" for p in sorted(outer))
        + f"; sys.path[:] = [p for p in sys.path if p.rstrip('/') != {editable_src!r}]"
    ]
    (site_new / "zz_offsetik_test_deps.pth").write_text("\n".join(lines) + "\n")
    return py, site_new, wheel, tmp


@pytest.mark.slow
def test_wheel_contents(installed):
    _, _, wheel, _ = installed
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
        entry_points = next(n for n in names if n.endswith(".dist-info/entry_points.txt"))
        ep_text = zf.read(entry_points).decode()
        metadata = zf.read(next(n for n in names if n.endswith(".dist-info/METADATA"))).decode()
    for f in ("offsetik/__init__.py", "offsetik/model.py", "offsetik/cli.py", "offsetik/commands/info.py",
              "offsetik/robots/hsr_br606.urdf", "offsetik/robots/hsr_br606.yaml"):
        assert f in names, f"{f} missing from the wheel"
    assert not any(n.startswith(("tests/", "src/", "scripts/")) for n in names)
    assert not any("__pycache__" in n for n in names)
    assert "offsetik = offsetik.cli:main" in ep_text
    assert f"Version: {offsetik.__version__}" in metadata
    for dep in ("pin", "yourdfpy", "numpy", "pyyaml", "example-robot-data"):
        assert f"Requires-Dist: {dep}" in metadata, dep
    # the shipped URDF is the committed one
    with zipfile.ZipFile(wheel) as zf:
        assert zf.read("offsetik/robots/hsr_br606.urdf").decode() == (REPO / "robots" / "hsr_br606.urdf").read_text()


@pytest.mark.slow
def test_installed_wheel_runs_outside_the_repo(installed):
    py, site_new, _, tmp = installed
    elsewhere = tmp / "elsewhere"
    elsewhere.mkdir(exist_ok=True)
    script = textwrap.dedent(
        """
        import json, sys
        import offsetik, offsetik.bundled
        a = offsetik.load('hsr_br606')
        T = a.fk([0] * 6)
        print(T)
        u = offsetik.load('ur5')
        print(json.dumps({
            "file": offsetik.__file__,
            "robots": str(offsetik.bundled.robots_dir()),
            "urdf": str(a.urdf_path),
            "fk": T.tolist(),
            "ur5_joints": list(u.joint_names),
            "sys_path": sys.path,
        }))
        """
    )
    proc = _run([py, "-c", script], cwd=elsewhere)
    info = json.loads(proc.stdout.strip().splitlines()[-1])
    site_new = site_new.resolve()
    assert Path(info["file"]).resolve().is_relative_to(site_new), info["file"]
    assert Path(info["robots"]).resolve().is_relative_to(site_new), info["robots"]
    assert Path(info["robots"]).resolve() == site_new / "offsetik" / "robots"
    assert Path(info["urdf"]).resolve() == site_new / "offsetik" / "robots" / "hsr_br606.urdf"
    np.testing.assert_allclose(info["fk"], mdh_fk(HSR_MDH_M, np.zeros(6)), atol=1e-12)
    assert info["ur5_joints"][0] == "shoulder_pan_joint"
    src = str((REPO / "src").resolve())
    assert not any(Path(p).resolve() == Path(src) for p in info["sys_path"] if p)


@pytest.mark.slow
def test_installed_console_script(installed):
    py, _, _, tmp = installed
    script = py.parent / "offsetik"
    assert script.exists(), "the wheel did not install the offsetik console script"
    proc = _run([script, "--version"], cwd=tmp)
    assert proc.stdout.strip() == f"offsetik {offsetik.__version__}"
    proc = _run([script, "info", "hsr_br606", "--json"], cwd=tmp)
    info = json.loads(proc.stdout)
    assert len(info["joints"]) == 6
    assert Path(info["urdf"]).resolve().is_relative_to((py.parent.parent).resolve())
