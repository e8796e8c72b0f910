"""offsetik.results: the fast constructor of a solved IKResult is the dataclass's own."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from offsetik import IKResult, Reason
from offsetik.results import new_solved


def test_solved_equals_the_dataclass_constructor_and_stays_frozen():
    q = np.array([0.1, -0.2, 0.3, 0.4, -0.5, 0.6])
    fast = new_solved(q, True, 3, 1e-12, 2e-12, "virtual:1", Reason.CONVERGED, False)
    slow = IKResult(q=q, success=True, iterations=3, position_error=1e-12,
                    orientation_error=2e-12, branch="virtual:1", reason=Reason.CONVERGED,
                    singular=False)
    for f in dataclasses.fields(IKResult):
        a, b = getattr(fast, f.name), getattr(slow, f.name)
        assert (np.array_equal(a, b) if f.name == "q" else a == b), f.name
    assert fast.extra is not new_solved(q, True, 3, 0.0, 0.0, "", Reason.CONVERGED, False).extra
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast.success = False
    moved = dataclasses.replace(fast, iterations=4)
    assert moved.iterations == 4 and fast.iterations == 3 and bool(moved)
    assert repr(fast) == repr(slow)


def test_arm_ik_results_have_every_field(hsr):
    r = hsr.ik(hsr.fk(np.full(6, 0.3)))
    assert r.success and r.detail == "" and r.complete and r.collision == () and r.extra == {}
    assert {f.name for f in dataclasses.fields(IKResult)} <= set(vars(r))
