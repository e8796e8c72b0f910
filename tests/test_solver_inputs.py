"""Inputs of ``Arm.ik`` / ``Arm.ik_all``: bad poses, bad options, other pose types."""

from __future__ import annotations

import math
import warnings

import _oracle as O
import numpy as np
import pytest

from offsetik.errors import InvalidInputError, OffsetIKError, UnsupportedGeometryError
from offsetik.results import Reason
from offsetik.solver import ORTHO_REPAIR_TOL, ORTHO_TOL, OrthonormalizationWarning

HSR_CHAIN = O.Chain.from_mdh(O.HSR_ROWS, O.HSR_LOWER, O.HSR_UPPER)
Q0 = np.radians([10, 60, -30, 20, 30, 10])
T0 = HSR_CHAIN.fk(Q0)
BOTH = pytest.mark.parametrize("method", ["ik", "ik_all"])


def call(arm, method, *args, **kw):
    return getattr(arm, method)(*args, **kw)


def solutions_of(res):
    return res if isinstance(res, list) else [res]


# ----------------------------------------------------------------------------- rotations
def _skew_sym(eps):
    """A symmetric perturbation: R (I + S) has |R^T R - I| ~ 2 eps."""
    return eps * np.array([[0.0, 1.0, 0.3], [1.0, 0.0, -0.5], [0.3, -0.5, 0.0]])


@BOTH
def test_non_orthonormal_rotation_is_rejected(hsr, method):
    T = T0.copy()
    T[:3, :3] = T0[:3, :3] @ (np.eye(3) + _skew_sym(10 * ORTHO_REPAIR_TOL))
    with pytest.raises(InvalidInputError, match="orthonormal"):
        call(hsr, method, T)
    T = T0.copy()
    T[:3, :3] *= 1.01
    with pytest.raises(InvalidInputError, match="orthonormal"):
        call(hsr, method, T)


@BOTH
def test_reflection_is_rejected(hsr, method):
    T = T0.copy()
    T[:3, 0] *= -1.0  # det = -1, columns still orthonormal
    assert np.linalg.det(T[:3, :3]) == pytest.approx(-1.0)
    with pytest.raises(InvalidInputError, match="right-handed"):
        call(hsr, method, T)


@BOTH
def test_slightly_off_rotation_is_repaired_with_a_warning(hsr, method):
    eps = math.sqrt(ORTHO_TOL * ORTHO_REPAIR_TOL)  # geometric middle of the repair band
    T = T0.copy()
    T[:3, :3] = T0[:3, :3] @ (np.eye(3) + _skew_sym(eps))
    dev = np.abs(T[:3, :3].T @ T[:3, :3] - np.eye(3)).max()
    assert ORTHO_TOL < dev < ORTHO_REPAIR_TOL
    with pytest.warns(OrthonormalizationWarning):
        res = call(hsr, method, T, Q0)
    # the nearest rotation (polar decomposition), computed here
    U, _, Vt = np.linalg.svd(T[:3, :3])
    Tfix = T.copy()
    Tfix[:3, :3] = U @ Vt
    sols = solutions_of(res)
    assert sols and all(r.success for r in sols)
    for r in sols:
        pe, oe = HSR_CHAIN.errors(r.q, Tfix)
        assert pe < 1e-10 and oe < 1e-10
    # and it is Q0's pose up to the perturbation (a symmetric S changes no rotation to
    # first order: the polar factor of R (I + S) is R + O(eps^2))
    assert any(np.max(np.abs(r.q - Q0)) < 1e-6 for r in sols)


@BOTH
def test_orthonormal_within_tolerance_gives_no_warning(hsr, method):
    T = T0.copy()
    T[:3, :3] = T0[:3, :3] @ (np.eye(3) + _skew_sym(ORTHO_TOL / 10))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        call(hsr, method, T)


# ----------------------------------------------------------------------------- values, shapes
@BOTH
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("where", [(0, 3), (1, 1), (3, 3)])
def test_nan_and_inf_are_rejected(hsr, method, bad, where):
    T = T0.copy()
    T[where] = bad
    with pytest.raises(InvalidInputError, match="NaN or inf"):
        call(hsr, method, T)


@BOTH
@pytest.mark.parametrize("shape", [(3, 3), (4, 4, 1), (1, 4, 4), (16,), (4, 3), (3, 4), ()])
def test_wrong_shape_is_rejected(hsr, method, shape):
    A = np.zeros(shape) if shape else np.float64(1.0)
    if shape == (3, 3):
        A = T0[:3, :3].copy()
    elif shape in ((4, 4, 1), (1, 4, 4), (16,)):
        A = T0.reshape(shape)
    with pytest.raises(InvalidInputError, match="shape"):
        call(hsr, method, A)


@BOTH
def test_last_row_must_be_0001(hsr, method):
    T = T0.copy()
    T[3] = (0, 0, 0, 2)
    with pytest.raises(InvalidInputError, match="last row"):
        call(hsr, method, T)
    T = T0.copy()
    T[3, 0] = 0.1
    with pytest.raises(InvalidInputError, match="last row"):
        call(hsr, method, T)


@BOTH
@pytest.mark.parametrize("bad", [
    [["a"] * 4] * 4,
    np.full((4, 4), "x"),
    np.array([[object()] * 4] * 4),
    "T",
    None,
    {"rotation": np.eye(3)},
], ids=["list-of-str", "str-array", "object-array", "str", "None", "dict"])
def test_non_numeric_poses_are_rejected(hsr, method, bad):
    with pytest.raises(InvalidInputError):
        call(hsr, method, bad)


BUG_DTYPE = (
    "parse_pose converts with np.asarray(T, dtype=float), which parses numeric strings, "
    "unboxes object arrays and drops imaginary parts (only a ComplexWarning): a pose of "
    "the wrong dtype is accepted instead of raising InvalidInputError"
)


@BOTH
@pytest.mark.parametrize("dtype", ["U32", object, complex], ids=["numeric-strings", "object", "complex"])
def test_numeric_poses_of_the_wrong_dtype_are_rejected(hsr, method, dtype):
    T = np.array(T0, dtype=dtype)
    if dtype is complex:
        T = T + 1e-3j
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a ComplexWarning is not the InvalidInputError wanted
        with pytest.raises(InvalidInputError, match="dtype|type|numeric|real"):
            call(hsr, method, T)


@BOTH
def test_list_of_lists_and_float32_are_accepted(hsr, method):
    res = solutions_of(call(hsr, method, T0.tolist(), Q0))
    assert any(np.max(np.abs(r.q - Q0)) < 1e-9 for r in res)
    # float32 rounding leaves R^T R - I ~ 1e-7: inside the repair band, so a warning
    with pytest.warns(OrthonormalizationWarning):
        res = solutions_of(call(hsr, method, T0.astype(np.float32), Q0))
    assert any(np.max(np.abs(r.q - Q0)) < 1e-5 for r in res)


def test_input_pose_is_not_modified(hsr):
    T = T0.copy()
    hsr.ik(T)
    hsr.ik_all(T, Q0)
    assert np.array_equal(T, T0)


def test_results_are_read_only(hsr):
    r = hsr.ik(T0)
    with pytest.raises(ValueError):
        r.q[0] = 1.0
    for r in hsr.ik_all(T0):
        with pytest.raises(ValueError):
            r.q[0] = 1.0


# ----------------------------------------------------------------------------- q_ref
@BOTH
@pytest.mark.parametrize("q_ref, words", [
    (np.zeros(5), ["q_ref", "shape (6,)", "(5,)"]),
    (np.zeros(7), ["q_ref", "shape (6,)", "(7,)"]),
    (np.zeros((6, 1)), ["q_ref", "shape (6,)"]),
    ([0, 0, 0, 0, 0, float("nan")], ["q_ref", "NaN"]),
    ([0, 0, 0, 0, float("inf"), 0], ["q_ref", "inf"]),
    (["a"] * 6, ["q_ref", "6 joint angles"]),
], ids=["len5", "len7", "6x1", "nan", "inf", "strings"])
def test_bad_q_ref(hsr, method, q_ref, words):
    with pytest.raises(InvalidInputError) as info:
        call(hsr, method, T0, q_ref)
    for w in words:
        assert w in str(info.value), (w, str(info.value))


@BOTH
def test_q_ref_of_numeric_strings_is_rejected(hsr, method):
    with pytest.raises(InvalidInputError):
        call(hsr, method, T0, np.array(Q0).astype(str))


@BOTH
def test_q_ref_as_list_and_tuple(hsr, method):
    a = solutions_of(call(hsr, method, T0, list(Q0 + 0.01)))
    b = solutions_of(call(hsr, method, T0, tuple(Q0 + 0.01)))
    assert np.allclose(a[0].q, b[0].q)
    assert np.max(np.abs(a[0].q - Q0)) < 1e-9


# ----------------------------------------------------------------------------- options
BUG_IK_ALL_OPTIONS = (
    "ik_all does not validate its options as ik does: tol <= 0 silently returns [], "
    "tol = NaN disables the convergence check (every Newton result is kept, unverified, "
    "each marked success=False), max_iter < 0 and an unknown seed are accepted on "
    "offset wrists"
)


@pytest.mark.parametrize("kw, words", [
    ({"tol": 0.0}, "tol"),
    ({"tol": -1e-10}, "tol"),
    ({"tol": float("nan")}, "tol"),
    ({"tol": float("inf")}, "tol"),
    ({"max_iter": -1}, "max_iter"),
    ({"seed": "bogus"}, "seed"),
], ids=["tol0", "tol<0", "tolnan", "tolinf", "max_iter<0", "seed"])
def test_ik_rejects_bad_options(hsr, kw, words):
    with pytest.raises(InvalidInputError, match=words):
        hsr.ik(T0, **kw)


@pytest.mark.parametrize("kw, words", [
    ({"tol": 0.0}, "tol"),
    ({"tol": -1e-10}, "tol"),
    ({"tol": float("nan")}, "tol"),
    ({"max_iter": -1}, "max_iter"),
    ({"seed": "bogus"}, "seed"),
], ids=["tol0", "tol<0", "tolnan", "max_iter<0", "seed"])
def test_ik_all_rejects_bad_options(hsr, kw, words):
    with pytest.raises(InvalidInputError, match=words):
        hsr.ik_all(T0, **kw)


def test_ik_all_with_nan_tol_never_returns_unverified_results(hsr):
    """Whatever ik_all does with tol = NaN, it must not return non-solutions."""
    try:
        res = hsr.ik_all(T0, tol=float("nan"))
    except InvalidInputError:
        return
    assert all(r.success for r in res), [r for r in res if not r.success][:1]



def test_unattainable_tolerance_is_reported_as_max_iter(hsr):
    r = hsr.ik(T0, tol=1e-16)
    assert not r.success
    assert r.reason is Reason.MAX_ITER, r.reason


def test_max_iter_zero_returns_only_exact_seeds(hsr):
    """max_iter = 0: whatever is returned was not polished and must still verify."""
    r = hsr.ik(T0, max_iter=0)
    assert r.iterations == 0
    if r.success:
        pe, oe = HSR_CHAIN.errors(r.q, T0)
        assert pe < 1e-10 and oe < 1e-10
    for s in hsr.ik_all(T0, max_iter=0):
        assert s.iterations == 0
        pe, oe = HSR_CHAIN.errors(s.q, T0)
        assert pe < 1e-10 and oe < 1e-10


# ----------------------------------------------------------------------------- other pose types
def test_pinocchio_se3_works_like_its_matrix(hsr):
    import pinocchio as pin

    M = pin.SE3(T0[:3, :3].copy(), T0[:3, 3].copy())
    a, b = hsr.ik(M), hsr.ik(T0)
    assert a.success and np.array_equal(a.q, b.q)
    A, B = hsr.ik_all(M, Q0), hsr.ik_all(T0, Q0)
    assert len(A) == len(B) and all(np.array_equal(x.q, y.q) for x, y in zip(A, B))
    r = hsr.ik(M, Q0 + 0.01)
    assert np.max(np.abs(r.q - Q0)) < 1e-9


def test_error_types(hsr):
    with pytest.raises(ValueError):
        hsr.ik(np.eye(3))
    with pytest.raises(OffsetIKError):
        hsr.ik(np.eye(3))


def test_arm_outside_the_seed_structure_is_solved_by_the_general_elimination(odd_arm, rng):
    """tests/models/odd_frames.urdf (foundation tests) has axes 2 and 3 perpendicular: the
    virtual-wrist method does not apply.  The arm says so at load time, and both entry points
    solve it completely with the general 6R elimination (checked by Pinocchio FK of the arm:
    every answer reproduces the pose; the configuration the pose came from is found)."""
    sc = odd_arm.solver_class
    assert sc.kind == "general" and sc.complete and "axes 2 and 3" in sc.reason
    for _ in range(5):
        q = rng.uniform(odd_arm.lower, odd_arm.upper)
        T = odd_arm.fk(q)
        r = odd_arm.ik(T)
        assert r.success and r.complete
        assert np.abs(odd_arm.fk(r.q) - T).max() < 1e-9 and odd_arm.within_limits(r.q)
        sols = odd_arm.ik_all(T)
        assert sols and all(s.complete for s in sols)
        assert min(O.angle_diff(s.q, q).max() for s in sols) < 1e-6  # the configuration FK came from


def test_unreachable_pose_never_gives_nan(hsr):
    for p in [(3.0, 0, 0), (0, 0, 0), (0, 0, 1e-9), (0.0, 0.0, -3.0), (1e3, 1e3, 1e3)]:
        T = O.homog(O.rot_y(0.7), p)
        r = hsr.ik(T)
        assert np.all(np.isfinite(r.q))
        assert math.isfinite(r.position_error) and math.isfinite(r.orientation_error)
        if not r.success:
            assert r.message()
        b = hsr.ik(T, best_effort=True)
        assert np.all(np.isfinite(b.q))
