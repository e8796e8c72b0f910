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


@pytest.mark.parametrize("name", ["ur5", "hsr_br606"])
def test_ik_all_results_built_by_the_kernel_are_the_dataclass_s_own(name):
    """ik_all's results come from the kernel (``_core.solve_all_results``, the class
    registered by offsetik.solver): each equals ``IKResult(...)`` built by the dataclass's
    own constructor from the kernel's plain answer (``_core.solve_all``), field by field,
    is frozen, has its own ``extra`` dict, and holds a read-only row of one array."""
    import gc
    import sys

    import offsetik
    from offsetik import _core
    from offsetik.solver import BRANCH_LABELS

    arm = offsetik.load(name)
    rng = np.random.default_rng(3)
    for q in arm.random_q(25, rng):
        T = np.ascontiguousarray(arm.fk(q))
        for ref in (None, q + 0.01):
            got = arm.ik_all(T, ref)
            a = _core.solve_all(arm.kernel, T, ref, 1e-10, 30, 0, False)
            want = [IKResult(q=a.q[i], success=s.position_error + s.orientation_error < 1e-10,
                             iterations=s.iterations, position_error=s.position_error,
                             orientation_error=s.orientation_error, branch=BRANCH_LABELS[s.branch],
                             reason=Reason.CONVERGED, singular=s.singular, complete=a.complete)
                    for i, s in enumerate(a.found)]
            assert len(got) == len(want) > 0
            for g, w in zip(got, want):
                assert type(g) is IKResult and repr(g) == repr(w)
                assert np.array_equal(g.q, w.q) and not g.q.flags.writeable
                for f in dataclasses.fields(IKResult):
                    x, y = getattr(g, f.name), getattr(w, f.name)
                    assert type(x) is type(y) and (f.name == "q" or x == y), f.name
            assert len({id(g.extra) for g in got}) == len(got)
            with pytest.raises(dataclasses.FrozenInstanceError):
                got[0].success = False
    # nothing leaks: the results, their dicts and arrays go with the list
    import weakref

    sols = arm.ik_all(T)
    refs = [weakref.ref(sols[0]), weakref.ref(sols[0].q), weakref.ref(sols[0].q.base)]
    del sols
    gc.collect()
    assert all(r() is None for r in refs)
    before = sys.getrefcount(IKResult), sys.getrefcount(Reason.CONVERGED)
    for _ in range(200):
        arm.ik_all(T)
    gc.collect()
    assert (sys.getrefcount(IKResult), sys.getrefcount(Reason.CONVERGED)) == before


def test_the_kernel_refuses_a_result_type_with_other_fields():
    """register_result_type checks the field names it will set against the class's."""
    from offsetik import _core
    from offsetik.errors import KernelError

    names = [f.name for f in dataclasses.fields(IKResult)]
    with pytest.raises(KernelError, match="field 1"):
        _core.register_result_type(IKResult, Reason.CONVERGED, [names[0], "ok"] + names[2:])
    with pytest.raises(KernelError, match="12 fields"):
        _core.register_result_type(IKResult, Reason.CONVERGED, names[:-1])
