"""The package is typed (PEP 561): ``py.typed``, the compiled kernel's stubs written by
nanobind's stubgen at build time and installed next to the module, and ``mypy --strict``
passing on the README's Python examples.

mypy reads the package from a copy of ``src/offsetik`` with the installed ``_core.pyi`` put
beside it, which is the layout of an installed wheel (an editable install redirects imports
at run time, which a type checker cannot follow).
"""

from __future__ import annotations

import ast
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import offsetik
import offsetik._core as core

from conftest import REPO

pytest.importorskip("mypy", reason="mypy is in the test extra: pip install -e '.[test]'")

#: mypy's settings: --strict, errors of the modules the examples import are not theirs
#: (follow_imports = silent), and the kernel's stub may return bare tuple/dict (its bindings
#: return untyped Python tuples and dicts)
MYPY_INI = """\
[mypy]
strict = True
follow_imports = silent
incremental = False
warn_unused_configs = True

[mypy-offsetik._core]
disallow_any_generics = False
"""


def readme_python() -> str:
    """The README's ```python blocks, in order, as one module."""
    blocks = re.findall(r"^```python\n(.*?)^```", (REPO / "README.md").read_text(), re.M | re.S)
    assert len(blocks) >= 3, "the README's API, collision and viewer examples"
    return "\n".join(blocks)


def stub_path() -> Path:
    return Path(core.__file__).with_name("_core.pyi")


def test_py_typed_and_the_kernel_stub_are_installed():
    assert (Path(offsetik.__file__).parent / "py.typed").is_file()
    assert stub_path().is_file(), f"no {stub_path()}: the build did not write the stub"


def test_the_kernel_stub_lists_what_the_module_has():
    """Every public function and class of the compiled module is in the stub, and nothing
    else (the stub is generated from the module, not written by hand)."""
    tree = ast.parse(stub_path().read_text())
    in_stub = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    in_module = {n for n in dir(core) if not n.startswith("_")
                 and (callable(getattr(core, n)) or isinstance(getattr(core, n), type))}
    assert in_stub == in_module, (in_stub ^ in_module)
    kernel = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "Kernel")
    assert any(isinstance(f, ast.FunctionDef) and f.name == "__init__" for f in kernel.body)


def _mypy(tmp_path, source: str) -> subprocess.CompletedProcess:
    root = tmp_path / "typed"
    shutil.copytree(Path(offsetik.__file__).parent, root / "offsetik",
                    ignore=shutil.ignore_patterns("__pycache__", "*.so", "robots"))
    shutil.copy(stub_path(), root / "offsetik" / "_core.pyi")
    (tmp_path / "mypy.ini").write_text(MYPY_INI)
    example = tmp_path / "readme_examples.py"
    example.write_text(source)
    env = {"MYPYPATH": str(root), "PATH": "/usr/bin:/bin"}
    return subprocess.run([sys.executable, "-m", "mypy", "--config-file", str(tmp_path / "mypy.ini"),
                           "--cache-dir", str(tmp_path / "cache"), str(example)],
                          capture_output=True, text=True, cwd=tmp_path, env=env, timeout=600)


@pytest.mark.slow
def test_mypy_strict_passes_on_the_readme_examples(tmp_path):
    proc = _mypy(tmp_path, readme_python())
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "Success: no issues found" in proc.stdout


@pytest.mark.slow
def test_mypy_sees_the_api_types(tmp_path):
    """The check is real: through the API's annotations mypy knows what the README's calls
    return (an Arm, an IKResult, a TrajectoryResult), and refuses a wrong call."""
    source = readme_python() + (
        "\nreveal_type(arm)\nreveal_type(r)\nreveal_type(sols)\nreveal_type(traj)\n"
        "offsetik.load(3)\n")
    proc = _mypy(tmp_path, source)
    out = proc.stdout
    for name in ("offsetik.model.Arm", "offsetik.results.IKResult",
                 "list[offsetik.results.IKResult]", "offsetik.trajectory.TrajectoryResult"):
        assert f'Revealed type is "{name}"' in out, out
    assert proc.returncode == 1 and 'Argument 1 to "load" has incompatible type "int"' in out, out
