"""Hostile input through every entry point (``ik``, ``ik_all``, ``ik_batch``,
``ik_all_batch``, ``track``): one validation path, far poses, option ranges, and a fuzz
with a fixed budget.

Property tests with Hypothesis (derandomised, bounded ``max_examples``).  Every success
is checked against the test's own forward kinematics (:mod:`_oracle`).
"""

from __future__ import annotations

import math
import warnings

import _oracle as O
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from offsetik import InvalidInputError, OffsetIKError
from offsetik.config import MAX_ITER, MAX_TOL, MAX_TRANSLATION

HSR_CHAIN = O.Chain.from_mdh(O.HSR_ROWS, O.HSR_LOWER, O.HSR_UPPER)
SET = settings(max_examples=40, deadline=None, derandomize=True, database=None,
               suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

#: The HSR-BR606 reaches less than 2 m from its base.
REACH = 2.0


def _quat_rot(v):
    q = np.asarray(v, float)
    q = q / np.linalg.norm(q)
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


quats = st.tuples(*[st.floats(-1, 1) for _ in range(4)]).filter(lambda v: np.linalg.norm(v) > 0.1)


def _entry_points(arm, T, q_ref=None):
    """The five entry points on one pose, as callables giving a comparable outcome."""
    B = np.stack([T, T]) if isinstance(T, np.ndarray) and T.shape == (4, 4) else [T, T]
    Qr = q_ref
    return {
        "ik": lambda: arm.ik(T, q_ref),
        "ik_all": lambda: arm.ik_all(T, q_ref),
        "ik_batch": lambda: arm.ik_batch(B, Qr),
        "ik_all_batch": lambda: arm.ik_all_batch(B, Qr),
        "track": lambda: arm.track(B, q_ref),
    }


def _outcome(fn):
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return "ok", fn()
    except InvalidInputError as exc:
        return "invalid", exc


# ----------------------------------------------------------------------------- far poses
@SET
@given(exp=st.floats(0.5, 308.25), direction=st.tuples(*[st.floats(-1, 1)] * 3), rot=quats)
def test_far_poses_are_out_of_reach_or_refused_never_nan(hsr, exp, direction, rot):
    d = np.array(direction)
    if np.abs(d).max() < 1e-3:
        d = np.array([0.0, 0.0, 1.0])
    T = np.eye(4)
    T[:3, :3] = _quat_rot(rot)
    T[:3, 3] = np.clip(d / np.abs(d).max() * 10.0 ** exp, -1.79e308, 1.79e308)
    far = np.abs(T[:3, 3]).max()
    for name, fn in _entry_points(hsr, T).items():
        kind, out = _outcome(fn)
        if far > MAX_TRANSLATION:
            assert kind == "invalid" and "metres" in str(out), name
            continue
        assert kind == "ok", name
        if name == "ik":
            assert not out.success and np.isfinite(out.q).all()
            assert math.isfinite(out.position_error) and math.isfinite(out.orientation_error)
            assert out.position_error >= far - REACH  # the error is the real one
        elif name == "ik_all":
            assert out == []
        elif name == "ik_batch":
            assert not out.success.any() and np.isfinite(out.q).all()
            assert np.isfinite(out.position_error).all() and np.isfinite(out.orientation_error).all()
        elif name == "ik_all_batch":
            assert out.total == 0
        else:
            assert not out.success.any() and np.isfinite(out.q).all()
            assert np.isfinite(out.position_error).all()


# ----------------------------------------------------------------------------- options
@SET
@given(max_iter=st.one_of(st.integers(MAX_ITER + 1, 10 ** 40), st.integers(-10 ** 20, -1)))
def test_max_iter_out_of_range_is_refused_everywhere(hsr, max_iter):
    T = HSR_CHAIN.fk(np.radians([10, 60, -30, 20, 30, 10]))
    calls = [lambda: hsr.ik(T, max_iter=max_iter), lambda: hsr.ik_all(T, max_iter=max_iter),
             lambda: hsr.ik_batch(T[None], max_iter=max_iter),
             lambda: hsr.ik_all_batch(T[None], max_iter=max_iter),
             lambda: hsr.track(T[None], max_iter=max_iter)]
    for call in calls:
        with pytest.raises(InvalidInputError, match="max_iter"):
            call()


@SET
@given(tol=st.one_of(st.floats(MAX_TOL, 1e308, exclude_min=True), st.floats(-1e308, 0.0),
                     st.just(math.nan), st.just(math.inf)))
def test_tol_out_of_range_is_refused_everywhere(hsr, tol):
    T = HSR_CHAIN.fk(np.radians([10, 60, -30, 20, 30, 10]))
    calls = [lambda: hsr.ik(T, tol=tol), lambda: hsr.ik_all(T, tol=tol),
             lambda: hsr.ik_batch(T[None], tol=tol), lambda: hsr.ik_all_batch(T[None], tol=tol),
             lambda: hsr.track(T[None], tol=tol)]
    for call in calls:
        with pytest.raises(InvalidInputError, match="tol"):
            call()


def test_workers_and_path_sizes_are_bounded(hsr):
    T = hsr.fk(np.zeros(6))
    with pytest.raises(InvalidInputError, match="workers"):
        hsr.ik_batch(T[None], workers=10 ** 9)
    from offsetik import paths

    with pytest.raises(InvalidInputError, match="n must be an integer"):
        paths.line(T, T, 10 ** 12)  # would be a MemoryError


# ----------------------------------------------------------------------------- one path
def _perturbed(kind, T, eps):
    if kind == "complex":
        return T + eps * 1j
    if kind == "object":
        return T.astype(object)
    if kind == "str":
        return T.astype(str)
    if kind == "bytes":
        return T.astype(bytes)
    if kind == "bool":
        return T.astype(bool)
    bad = T.copy()
    bad[:3, :3] = T[:3, :3] @ (np.eye(3) + eps * np.diag([1.0, -1.0, 0.5]))
    return bad


@SET
@given(q=st.tuples(*[st.floats(-1.5, 1.5)] * 6),
       kind=st.sampled_from(["complex", "object", "str", "bytes", "bool", "skew"]),
       log_eps=st.floats(-9, -2))
def test_every_entry_point_gives_the_same_verdict(hsr, q, kind, log_eps):
    T = HSR_CHAIN.fk(np.clip(np.array(q), hsr.lower, hsr.upper))
    bad = _perturbed(kind, T, 10.0 ** log_eps)
    verdicts = {name: _outcome(fn)[0] for name, fn in _entry_points(hsr, bad).items()}
    assert len(set(verdicts.values())) == 1, verdicts
    if kind != "skew":  # not real numbers: refused
        assert set(verdicts.values()) == {"invalid"}


@pytest.mark.parametrize("make", [lambda q: q + 0j, lambda q: q.astype(object),
                                  lambda q: q.astype(str)], ids=["complex", "object", "str"])
def test_q_ref_of_the_wrong_dtype_is_refused_everywhere(hsr, make):
    q = np.radians([10, 60, -30, 20, 30, 10])
    T = HSR_CHAIN.fk(q)
    for name, fn in _entry_points(hsr, T, make(q)).items():
        assert _outcome(fn)[0] == "invalid", name


# ----------------------------------------------------------------------------- fuzz
FUZZ = settings(max_examples=120, deadline=2000, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-3, 3),
                    st.sampled_from([0.0, 1.0, -1.0, 1e-300, 1e300]))


@FUZZ
@given(q=st.tuples(*[st.floats(-3.2, 3.2)] * 6), noise=st.lists(numbers, min_size=16, max_size=16),
       mode=st.sampled_from(["pose", "noise", "translation", "scale"]),
       q_ref=st.one_of(st.none(), st.tuples(*[numbers] * 6)),
       which=st.sampled_from(["ik", "ik_all", "ik_batch", "ik_all_batch", "track"]))
def test_fuzz_nothing_unnamed_nothing_nan_no_wrong_success(hsr, q, noise, mode, q_ref, which):
    """Any float input: a named error, or results without NaN whose successes are true."""
    T = HSR_CHAIN.fk(np.array(q))
    noise = np.array(noise, float).reshape(4, 4)
    with np.errstate(all="ignore"):
        if mode == "noise":
            T = T + noise
        elif mode == "translation":
            T[:3, 3] = noise[0, :3]
        elif mode == "scale":
            T = T * noise[0, 0]
    qr = None if q_ref is None else np.array(q_ref, float)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out = _entry_points(hsr, T, qr)[which]()
    except OffsetIKError:
        return
    if which == "ik":
        rows = [(out.q, out.success, out.position_error, out.orientation_error)]
    elif which == "ik_all":
        rows = [(r.q, r.success, r.position_error, r.orientation_error) for r in out]
    elif which == "ik_batch" or which == "track":
        rows = list(zip(out.q, out.success, out.position_error, out.orientation_error))
    else:
        rows = [(s, True, 0.0, 0.0) for s in out.solutions]
    for qq, ok, pe, oe in rows:
        assert np.isfinite(qq).all() and math.isfinite(pe) and math.isfinite(oe)
        if ok:
            dp, da = O.pose_errors(HSR_CHAIN.fk(np.asarray(qq)), T)
            assert dp + da < 1e-8


# ----------------------------------------------------------------------------- model scale
@pytest.mark.parametrize("value", ["1e200", "2e9", "1e308"])
def test_absurd_urdf_origins_are_refused_at_load(tmp_path, value):
    """An <origin> of 1e200 m would make every answer overflow: refused by offsetik's own
    URDF parse (a model value beyond offsetik.urdf's limit), naming the joint and value."""
    import offsetik
    from conftest import ROBOTS
    from offsetik import URDFParseError

    text = (ROBOTS / "hsr_br606.urdf").read_text()
    i = text.index("<joint")
    j = text.index('<origin xyz="', i) + len('<origin xyz="')
    k = text.index('"', j)
    bad = tmp_path / "big.urdf"
    bad.write_text(text[:j] + f"{value} 0 0" + text[k:])
    with pytest.raises(URDFParseError, match="exceeds") as info:
        offsetik.Arm(bad)
    assert "'joint1'" in str(info.value) and value in str(info.value)  # names where and what


@pytest.mark.parametrize("which", ["ik", "ik_all", "ik_batch", "ik_all_batch", "nearest=False"])
def test_far_reference_never_certifies_a_wrong_answer(hsr, which):
    """A finite q_ref as far out as 1e308 rad (accepted with a ReferenceWarning): every answer
    that says success reproduces the pose by the test's own FK (the angles returned, not
    the ones the error was measured at), and is within the limits."""
    rng = np.random.default_rng(23)
    for k, mag in enumerate(np.logspace(0, 308, 40)):
        q = hsr.random_q(rng=rng)
        T = HSR_CHAIN.fk(q)
        ref = q.copy()
        ref[k % 6] = mag * (1 if k % 2 else -1)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if which == "ik":
                rs = [hsr.ik(T, q_ref=ref)]
            elif which == "nearest=False":
                rs = [hsr.ik(T, q_ref=ref, nearest=False)]
            elif which == "ik_all":
                rs = hsr.ik_all(T, q_ref=ref)
            elif which == "ik_batch":
                rs = [hsr.ik_batch(T[None], q_ref=ref[None]).result(0)]
            else:
                rs = list(hsr.ik_all_batch(T[None], q_ref=ref[None]).results_for(0))
        assert rs and all(r.success for r in rs), (mag, rs)
        for r in rs:
            pe, oe = O.pose_errors(HSR_CHAIN.fk(r.q), T)
            assert pe + oe < 1e-9 and hsr.within_limits(r.q), (mag, r.q, pe, oe)
