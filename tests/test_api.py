"""The public API: ``offsetik.__all__`` is complete, sorted, real and documented; and the
package's layout: every module imports on its own, no import cycle (not even through an
import inside a function), no module reads another module's private names (but the listed
ones, which are to go), no source file over 800 lines without a reason at its top."""

from __future__ import annotations

import ast
import importlib
import importlib.util
import inspect
import subprocess
import sys
from pathlib import Path

import pytest

import offsetik
from offsetik import errors


def test_all_names_exist():
    missing = [name for name in offsetik.__all__ if not hasattr(offsetik, name)]
    assert not missing, f"offsetik.__all__ lists names that do not exist: {missing}"


def test_all_is_sorted_and_unique():
    assert list(offsetik.__all__) == sorted(offsetik.__all__)
    assert len(set(offsetik.__all__)) == len(offsetik.__all__)


def test_star_import():
    ns: dict = {}
    exec("from offsetik import *", ns)  # noqa: S102 - the point of the test
    assert set(offsetik.__all__) <= set(ns)


def _public_members(obj):
    for name, member in vars(obj).items():
        if name.startswith("_"):
            continue
        if inspect.isfunction(member) or isinstance(member, (property, classmethod, staticmethod)):
            yield name, member


@pytest.mark.parametrize("name", sorted(offsetik.__all__))
def test_public_name_has_docstring(name):
    obj = getattr(offsetik, name)
    assert inspect.getdoc(obj), f"offsetik.{name} has no docstring"
    if inspect.isclass(obj):
        for member_name, member in _public_members(obj):
            target = member.fget if isinstance(member, property) else getattr(member, "__func__", member)
            assert inspect.getdoc(target), f"offsetik.{name}.{member_name} has no docstring"


FOUNDATION_ERRORS = (
    "ChainError",
    "DescriptionError",
    "InvalidInputError",
    "LinkNotFoundError",
    "OffsetIKError",
    "RobotNotFoundError",
    "URDFParseError",
    "UnsupportedGeometryError",
    "UnsupportedJointError",
)


@pytest.mark.parametrize("name", FOUNDATION_ERRORS)
def test_foundation_exceptions_are_exported_at_the_root(name):
    """``except offsetik.ChainError`` etc. must work for the errors of loading and FK."""
    assert name in errors.__all__
    assert name in offsetik.__all__
    assert getattr(offsetik, name) is getattr(errors, name)


@pytest.mark.parametrize("module", ["offsetik.errors", "offsetik.description", "offsetik.model",
                                    "offsetik.bundled", "offsetik.cli", "offsetik.urdf",
                                    "offsetik.solver", "offsetik.wrist", "offsetik.chain",
                                    "offsetik.checks", "offsetik.collide_ik", "offsetik.collision",
                                    "offsetik.mapjobs", "offsetik.paths", "offsetik.posefiles",
                                    "offsetik.poses", "offsetik.scene", "offsetik.yamlfile",
                                    "offsetik.commands", "offsetik.viewer"])
def test_module_all_names_exist_and_are_documented(module):
    mod = importlib.import_module(module)
    assert inspect.getdoc(mod), f"{module} has no module docstring"
    for name in mod.__all__:
        assert hasattr(mod, name), f"{module}.__all__ lists {name!r}, which does not exist"
        assert inspect.getdoc(getattr(mod, name)), f"{module}.{name} has no docstring"


def test_version():
    import importlib.metadata

    assert offsetik.__version__ == importlib.metadata.version("offsetik")


# ----------------------------------------------------------------------------- layout
SRC = Path(offsetik.__file__).resolve().parent


def _modules() -> dict:
    """Module name -> source file, for every module of the package."""
    out = {}
    for f in sorted(SRC.rglob("*.py")):
        parts = f.relative_to(SRC.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = f
    return out


def _walk_run_time(tree):
    """``ast.walk`` without the ``if TYPE_CHECKING:`` blocks (imports for annotations only,
    never run)."""
    stack = [tree]
    while stack:
        node = stack.pop()
        yield node
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and ast.unparse(child.test) in ("TYPE_CHECKING", "typing.TYPE_CHECKING"):
                stack.extend(child.orelse)
            else:
                stack.append(child)


def _imports(mods: dict) -> dict:
    """Module -> the package's modules it imports, anywhere in it (a function's import too);
    the package itself (every submodule's parent) and the compiled kernel left out."""
    edges = {m: set() for m in mods}
    for m, f in mods.items():
        package = m if f.name == "__init__.py" else m.rsplit(".", 1)[0]
        for node in _walk_run_time(ast.parse(f.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join(up + ([node.module] if node.module else []))
                for a in node.names:
                    target = f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base
                    edges[m].add(target)
            elif isinstance(node, ast.Import):
                edges[m].update(a.name for a in node.names)
        edges[m] = {t for t in edges[m] if t in mods and t not in (m, "offsetik")}
    return edges


def test_no_import_cycles():
    """Before: reach -> _dask_plugin -> reach, commands -> commands.solve -> commands,
    timing -> trajectory -> timing."""
    edges = _imports(_modules())
    cycles = []
    for start in edges:  # a path from a module back to itself
        stack, seen = [(start, (start,))], set()
        while stack:
            node, path = stack.pop()
            for nxt in edges[node]:
                if nxt == start:
                    cycles.append(" -> ".join(path + (start,)))
                elif nxt not in seen:
                    seen.add(nxt)
                    stack.append((nxt, path + (nxt,)))
    assert not cycles, cycles


def test_every_module_imports_on_its_own():
    """Each module imported first, in a fresh interpreter (an import cycle or a missing
    import shows only then)."""
    mods = [m for m in _modules() if m != "offsetik.__main__"  # that one runs the command line
            and (m != "offsetik._dask_plugin" or importlib.util.find_spec("distributed"))]
    procs = {m: subprocess.Popen([sys.executable, "-c", f"import {m}"], stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, text=True) for m in mods}
    failed = {}
    for m, p in procs.items():
        out, err = p.communicate(timeout=120)
        if p.returncode != 0:
            failed[m] = err.strip().splitlines()[-1:]
    assert not failed, failed


#: Reads of another module's private names that remain, by file, to be removed by the
#: issue-20 work on those files (each needs a public name there): the test fails on any
#: other, and on one of these once it is gone (so that the list only shrinks).
PRIVATE_READS_LEFT = {
    "offsetik/cli.py": {"parser._actions"},  # argparse lists a parser's options nowhere else
}


def _private_reads() -> dict:
    """File -> the private names of other modules it reads: ``from .x import _y``, and
    ``obj._y`` where nothing in the file defines ``_y`` (self, cls and sys/os aside)."""
    out: dict = {}
    def defined(tree) -> set:
        own = {getattr(n, "name", None) for n in ast.walk(tree)
               if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))}
        own |= {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute) and isinstance(n.ctx, ast.Store)}
        own |= {n.id for n in ast.walk(tree) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store)}
        return own

    files = list(_modules().values())
    trees = {f: ast.parse(f.read_text(encoding="utf-8")) for f in files}
    # a subpackage (offsetik/viewer/) is one concept split into files: its modules share
    # their private names (they read each other's, not the rest of the package's)
    shared: dict = {}
    for f in files:
        if f.parent != SRC:
            shared.setdefault(f.parent, set()).update(defined(trees[f]))
    for f in files:
        tree = trees[f]
        sub = f.parent != SRC
        own = defined(tree) | shared.get(f.parent, set())
        found = set()
        for n in ast.walk(tree):
            if isinstance(n, ast.ImportFrom) and n.level == 1 and sub:
                continue  # from .sibling import _name, inside the subpackage
            if isinstance(n, ast.ImportFrom) and (n.level or (n.module or "").startswith("offsetik")):
                found |= {f"from {'.' * n.level}{n.module or ''} import {a.name}" for a in n.names
                          if a.name.startswith("_") and not a.name.startswith("__") and a.name != "_core"}
            elif isinstance(n, ast.Attribute) and n.attr.startswith("_") and not n.attr.startswith("__") \
                    and n.attr not in own \
                    and not (isinstance(n.value, ast.Name) and n.value.id in ("self", "cls", "sys", "os", "_core")):
                found.add(ast.unparse(n))
        if found:
            out[f.relative_to(SRC.parent).as_posix()] = found
    return out


def test_no_module_reads_another_modules_private_names():
    got = _private_reads()
    new = {f: sorted(r - PRIVATE_READS_LEFT.get(f, set())) for f, r in got.items()}
    gone = {f: sorted(r - got.get(f, set())) for f, r in PRIVATE_READS_LEFT.items()}
    assert not any(new.values()), f"private names of other modules read: {new}"
    assert not any(gone.values()), f"gone (remove them from PRIVATE_READS_LEFT): {gone}"


#: Long files being split (their split is another issue's work): the test fails once one is
#: short, so that the entry goes.
LONG_FILES_LEFT: set = set()


def test_no_kernel_source_over_800_lines_without_a_reason():
    """The C++ kernel too (src/kernel: sources, headers, its tests): a file over 800 lines
    says why in its opening comment."""
    kernel = SRC.parents[1] / "src" / "kernel"
    if not kernel.is_dir():
        pytest.skip("the kernel's sources are not beside this installed package (a wheel install)")
    long = {}
    for f in sorted(kernel.rglob("*")):
        if f.suffix in (".cpp", ".hpp") and len(lines := f.read_text(encoding="utf-8").splitlines()) > 800:
            if "800 lines" not in "\n".join(lines[:40]):
                long[f.relative_to(kernel).as_posix()] = len(lines)
    assert not long, long


def test_no_source_file_over_800_lines_without_a_reason():
    """A longer file says why at its top (a line with "800 lines" in its opening comment or
    docstring)."""
    long = {f.relative_to(SRC.parent).as_posix(): n for f in _modules().values()
            if (n := len(f.read_text(encoding="utf-8").splitlines())) > 800
            and "800 lines" not in "\n".join(f.read_text(encoding="utf-8").splitlines()[:40])}
    assert set(long) == LONG_FILES_LEFT, long
