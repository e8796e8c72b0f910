"""The public API: ``offsetik.__all__`` is complete, sorted, real and documented."""

from __future__ import annotations

import importlib
import inspect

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
                                    "offsetik.solver", "offsetik.wrist"])
def test_module_all_names_exist_and_are_documented(module):
    mod = importlib.import_module(module)
    assert inspect.getdoc(mod), f"{module} has no module docstring"
    for name in mod.__all__:
        assert hasattr(mod, name), f"{module}.__all__ lists {name!r}, which does not exist"
        assert inspect.getdoc(getattr(mod, name)), f"{module}.{name} has no docstring"


def test_version():
    import importlib.metadata

    assert offsetik.__version__ == importlib.metadata.version("offsetik")
