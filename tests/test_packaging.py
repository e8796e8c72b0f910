"""The wheel: build it, install it (not editable) into a fresh venv, use it outside the repo.

The wheel is built by the project's backend (scikit-build-core: CMake compiles the C++
kernel into offsetik._core), without build isolation when the backend and nanobind are
installed (the test extras), in a CMake build tree of the test's own.  The fresh venv gets
offsetik only from the wheel.  Its dependencies (Pinocchio, yourdfpy, ...) are borrowed
from the running interpreter's site-packages through a ``.pth`` file, so the test needs no
network for them; the ``.pth`` also drops the editable install's source folder from
``sys.path`` and its import redirection from ``sys.meta_path`` so that nothing can be
imported from the checkout by accident.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import subprocess
import sys
import sysconfig
import tarfile
import textwrap
import zipfile
from pathlib import Path

import numpy as np
import pytest

import offsetik
from conftest import HSR_LOWER_DEG, HSR_MDH_M, HSR_UPPER_DEG, REPO, mdh_fk


def _run(args, cwd, timeout=300):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env["PYTHONNOUSERSITE"] = "1"
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    proc = subprocess.run([str(a) for a in args], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout)
    assert proc.returncode == 0, f"{args} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}"
    return proc


def _can_build_without_isolation() -> bool:
    """The build backend (scikit-build-core) and nanobind are here: no download needed."""
    return all(importlib.util.find_spec(m) is not None for m in ("scikit_build_core", "nanobind"))


def _build(kind: str, outdir: Path, build_dir: Path | None = None) -> Path:
    args = [sys.executable, "-m", "build", f"--{kind}", "--outdir", outdir]
    if _can_build_without_isolation():
        args.append("--no-isolation")
    if build_dir is not None:
        # the test's own CMake build tree, not the checkout's build/{wheel_tag} of the editable install
        args.append(f"--config-setting=build-dir={build_dir}")
    _run([*args, REPO], cwd=REPO, timeout=900)
    pattern = "offsetik-*.whl" if kind == "wheel" else "offsetik-*.tar.gz"
    found = sorted(outdir.glob(pattern))
    assert len(found) == 1, found
    return found[0]


def _build_wheel(outdir: Path) -> Path:
    return _build("wheel", outdir, build_dir=outdir.parent / "cmake-build")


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
        # scikit-build-core's editable install redirects `import offsetik` to the checkout
        # with a meta-path finder (its _editable_skbc_*.pth): drop that finder too
        + "; sys.meta_path[:] = [f for f in sys.meta_path"
        + " if not type(f).__module__.startswith('_editable_skbc_')]"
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
              "offsetik/robots/hsr_br606.urdf", "offsetik/robots/hsr_br606.yaml",
              "offsetik/collision.py", "offsetik/robots/scenes/hsr_br606_demo.yaml"):
        assert f in names, f"{f} missing from the wheel"
    # the compiled kernel, one extension module for this interpreter
    core = [n for n in names if n.startswith("offsetik/_core") and n.endswith(".so")]
    assert len(core) == 1, f"offsetik/_core*.so missing from the wheel (or several): {sorted(names)}"
    assert sysconfig.get_config_var("EXT_SUFFIX") in core[0], core
    assert not any(n.endswith((".cpp", ".hpp", "CMakeLists.txt")) for n in names)
    assert not any(n.startswith(("tests/", "src/", "scripts/")) for n in names)
    assert not any("__pycache__" in n for n in names)
    # typed (PEP 561): the marker, and the kernel's stub generated by the build beside it
    assert {"offsetik/py.typed", "offsetik/_core.pyi"} <= names, sorted(n for n in names if "offsetik/_" in n)
    assert any(n.endswith(".dist-info/licenses/LICENSE") or n.endswith(".dist-info/LICENSE")
               for n in names), sorted(n for n in names if ".dist-info/" in n)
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
    rng = np.random.default_rng(20240606)
    lower, upper = np.radians(HSR_LOWER_DEG), np.radians(HSR_UPPER_DEG)
    Q = np.vstack([np.zeros(6), rng.uniform(lower, upper, (50, 6))])
    script = textwrap.dedent(
        """
        import json, sys
        import numpy as np
        import offsetik, offsetik.bundled, offsetik._core as core
        Q = np.array(json.loads(sys.argv[1]))
        a = offsetik.load('hsr_br606')
        T = a.fk([0] * 6)
        print(T)
        w = a.wrist
        k = core.Kernel(np.ascontiguousarray(a.screw_axes), a.fk(np.zeros(6)), np.asarray(a.lower),
                        np.asarray(a.upper), {"spherical": 0, "offset": 1, "general": 2}[w.kind], w.center,
                        np.array([np.zeros(3), -w.offset, -w.offset]), 3.0)
        Tk = core.fk_many(k, np.ascontiguousarray(Q), False)["poses"]
        u = offsetik.load('ur5')
        print(json.dumps({
            "file": offsetik.__file__,
            "core": core.__file__,
            "robots": str(offsetik.bundled.robots_dir()),
            "urdf": str(a.urdf_path),
            "fk": T.tolist(),
            "fk_many": [a.fk(q).tolist() for q in Q],
            "kernel_fk_many": Tk.tolist(),
            "ur5_joints": list(u.joint_names),
            "sys_path": sys.path,
        }))
        """
    )
    proc = _run([py, "-c", script, json.dumps(Q.tolist())], cwd=elsewhere)
    info = json.loads(proc.stdout.strip().splitlines()[-1])
    site_new = site_new.resolve()
    assert Path(info["file"]).resolve().is_relative_to(site_new), info["file"]
    assert Path(info["core"]).resolve().is_relative_to(site_new / "offsetik"), info["core"]
    assert Path(info["robots"]).resolve().is_relative_to(site_new), info["robots"]
    assert Path(info["robots"]).resolve() == site_new / "offsetik" / "robots"
    assert Path(info["urdf"]).resolve() == site_new / "offsetik" / "robots" / "hsr_br606.urdf"
    np.testing.assert_allclose(info["fk"], mdh_fk(HSR_MDH_M, np.zeros(6)), atol=1e-12)
    mdh = np.array([mdh_fk(HSR_MDH_M, q) for q in Q])
    np.testing.assert_allclose(info["fk_many"], mdh, rtol=0, atol=1e-12)  # Pinocchio, installed
    np.testing.assert_allclose(info["kernel_fk_many"], mdh, rtol=0, atol=1e-12)  # the compiled kernel, installed
    assert info["ur5_joints"][0] == "shoulder_pan_joint"
    src = str((REPO / "src").resolve())
    assert not any(Path(p).resolve() == Path(src) for p in info["sys_path"] if p)


@pytest.mark.slow
def test_sdist_holds_the_kernel_sources(tmp_path):
    """The sdist can build the extension: CMakeLists.txt and the kernel's sources are in it."""
    sdist = _build("sdist", tmp_path / "dist")
    with tarfile.open(sdist) as tf:
        names = {n.split("/", 1)[1] for n in tf.getnames() if "/" in n}
    kernel = REPO / "src" / "kernel"
    expected = {"CMakeLists.txt", "pyproject.toml", "README.md", "src/offsetik/__init__.py",
                "robots/hsr_br606.urdf", "LICENSE", "src/offsetik/py.typed",
                "src/kernel/stubgen.patterns"}
    # every file of docs/ that the README links (the sdist's README is read offline)
    linked = set(re.findall(r"\((docs/[^)\s]+)\)", (REPO / "README.md").read_text()))
    assert {"docs/general_6r.md", "docs/viewer.png"} <= linked
    expected |= linked
    expected |= {p.relative_to(REPO).as_posix() for p in kernel.rglob("*") if p.suffix in (".cpp", ".hpp")}
    assert {"src/kernel/bindings.cpp", "src/kernel/include/offsetik/arm.hpp",
            "src/kernel/tests/test_kernel.cpp"} <= expected
    missing = sorted(expected - names)
    assert not missing, f"missing from the sdist: {missing}"
    assert not any(n.startswith(("build/", ".venv", ".ci/")) for n in names), sorted(names)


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


@pytest.mark.slow
def test_a_type_checker_sees_the_installed_wheels_types(installed, tmp_path):
    """PEP 561 as a user meets it: mypy, pointed at the fresh venv's Python (no MYPYPATH, no
    source checkout), finds offsetik in its site-packages through ``py.typed`` and the
    kernel's ``_core.pyi`` installed beside the module, and knows what the calls return."""
    pytest.importorskip("mypy", reason="mypy is in the test extra: pip install -e '.[test]'")
    py, site_new, _, _ = installed
    example = tmp_path / "user_code.py"
    example.write_text(textwrap.dedent(
        """
        import numpy as np
        import offsetik
        import offsetik._core as core

        arm = offsetik.load("ur5")
        r = arm.ik(arm.fk(np.zeros(6)))
        reveal_type(arm)
        reveal_type(r)
        reveal_type(core.Kernel)
        offsetik.load(3)
        """))
    (tmp_path / "mypy.ini").write_text("[mypy]\nfollow_imports = silent\nincremental = False\n")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "MYPYPATH")}
    proc = subprocess.run([sys.executable, "-m", "mypy", "--config-file", str(tmp_path / "mypy.ini"),
                           "--python-executable", str(py), "--cache-dir", str(tmp_path / "cache"),
                           str(example)], capture_output=True, text=True, cwd=tmp_path, env=env,
                          timeout=600)
    out = proc.stdout + proc.stderr
    assert "py.typed" not in out and "library stubs" not in out and "Cannot find" not in out, out
    for name in ('"offsetik.model.Arm"', '"offsetik.results.IKResult"', "offsetik._core.Kernel"):
        assert f"Revealed type is {name}" in out or name in out, out
    assert 'Argument 1 to "load" has incompatible type "int"' in out, out
    assert (site_new / "offsetik" / "py.typed").is_file() and (site_new / "offsetik" / "_core.pyi").is_file()
