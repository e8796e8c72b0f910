"""The public API's boundary: unknown keyword options and warnings that point at the caller."""

from __future__ import annotations

import inspect
import warnings

import numpy as np
import pytest

import offsetik
import offsetik.batch
import offsetik.trajectory
from offsetik import UnknownOptionError, paths
from offsetik.caller import keyword_options, option_names, warn

Q = np.array([0.3, 1.2, -0.5, 0.2, 0.8, 0.1])


def _calls(hsr):
    T = hsr.fk(Q)
    poses = np.array([T, T])
    return {
        "Arm.ik": lambda **kw: hsr.ik(T, **kw),
        "Arm.ik_all": lambda **kw: hsr.ik_all(T, **kw),
        "Arm.ik_batch": lambda **kw: hsr.ik_batch(poses, **kw),
        "Arm.ik_all_batch": lambda **kw: hsr.ik_all_batch(poses, **kw),
        "Arm.track": lambda **kw: hsr.track(poses, **kw),
        "track": lambda **kw: offsetik.trajectory.track(hsr, poses, **kw),
        "ik_batch": lambda **kw: offsetik.batch.ik_batch(hsr, poses, **kw),
        "line": lambda **kw: paths.line(T, T, 3, **kw),
        "load": lambda **kw: offsetik.load("hsr_br606", **kw),
    }


@pytest.mark.parametrize("name", ["Arm.ik", "Arm.ik_all", "Arm.ik_batch", "Arm.ik_all_batch",
                                  "Arm.track", "track", "ik_batch", "line", "load"])
def test_a_misspelt_option_is_a_named_error_listing_the_valid_ones(hsr, name):
    call = _calls(hsr)[name]
    with pytest.raises(UnknownOptionError) as info:
        call(tolerance=1e-6)
    err = info.value
    assert isinstance(err, offsetik.OffsetIKError) and isinstance(err, TypeError)
    msg = str(err)
    assert msg.startswith(f"{name}() got an unknown option 'tolerance'"), msg
    assert err.option == "tolerance"
    for option in err.valid:
        assert option in msg
    if "tol" in err.valid:
        assert "did you mean 'tol'?" in msg


def test_every_public_arm_method_lists_its_options_in_help(hsr):
    """help() shows the real keyword arguments, not **options, and the options listed by the
    error are exactly the signature's."""
    for method in (offsetik.Arm.ik, offsetik.Arm.ik_all, offsetik.Arm.track,
                   offsetik.Arm.ik_batch, offsetik.Arm.ik_all_batch):
        params = inspect.signature(method).parameters.values()
        assert not any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params), method
        doc = inspect.getdoc(method)
        for name in option_names(method):
            assert name in doc, f"{method.__qualname__}: option {name} not documented"
    with pytest.raises(UnknownOptionError) as info:
        hsr.ik(hsr.fk(Q), tolerance=1)
    assert info.value.valid == ("q_ref", "tol", "max_iter", "seed", "best_effort", "nearest",
                                "scene", "margin")


def test_track_passes_its_solver_options_on(hsr):
    """The explicit options of track reach the solver: seed='paper' takes another path than
    the default but lands on the same configurations of a smooth path."""
    T0 = hsr.fk(Q)
    T1 = T0.copy()
    T1[:3, 3] += (0.0, 0.05, 0.0)
    poses = paths.line(T0, T1, 5)
    a = hsr.track(poses, Q)
    b = hsr.track(poses, Q, seed="paper", nearest=False, max_iter=50)
    assert a.all_solved and b.all_solved
    np.testing.assert_allclose(a.q, b.q, atol=1e-8)
    with pytest.raises(offsetik.InvalidInputError, match="seed must be one of"):
        hsr.track(poses, Q, seed="closed-form")


def test_a_type_error_inside_the_function_is_not_mistaken_for_an_option():
    @keyword_options
    def f(x, *, a=1):
        return len(x) + a  # TypeError for a number

    assert f("ab", a=2) == 4
    with pytest.raises(TypeError, match="has no len"):
        f(3, a=2)
    with pytest.raises(UnknownOptionError, match="did you mean 'a'"):
        f("ab", aa=2)


def test_warn_points_at_the_first_frame_outside_offsetik():
    """Two nested functions whose code objects live in offsetik's folder: the warning is
    attributed to this test's line, however deep the call."""
    import offsetik.caller as caller

    ns = {"warn": warn}
    code = "def inner():\n    warn('deep', UserWarning)\ndef outer():\n    inner()\n"
    exec(compile(code, caller._PACKAGE_DIR + "fake_module.py", "exec"), ns)
    with pytest.warns(UserWarning, match="deep") as record:
        line = inspect.currentframe().f_lineno + 1
        ns["outer"]()
    assert (record[0].filename, record[0].lineno) == (__file__, line)


def test_orthonormalization_warning_names_the_callers_line(hsr):
    """Item 9: OrthonormalizationWarning is attributed to the user's call of arm.ik, ik_all
    and ik_batch, not to offsetik's own lines (track repairs rounding in as_poses, silently)."""
    T = hsr.fk(Q)
    T[:3, :3] = T[:3, :3] @ (np.eye(3) + 1e-6 * np.array([[0, 1, 0], [1, 0, 0], [0, 0, 0]]))
    for call in (lambda: hsr.ik(T), lambda: hsr.ik_all(T), lambda: hsr.ik_batch(T[None])):
        with warnings.catch_warnings(record=True) as record:
            warnings.simplefilter("always")
            call()
        found = [w for w in record if issubclass(w.category, offsetik.OrthonormalizationWarning)]
        assert found, "no OrthonormalizationWarning"
        assert {w.filename for w in found} == {__file__}, [(w.filename, w.lineno) for w in found]


def test_pose_file_warning_names_the_callers_line(tmp_path):
    path = tmp_path / "p.csv"
    path.write_text("x,y,z,qw,qx,qy,qz\n0.5,0,0.5,1.00001,0,0,0\n")
    with pytest.warns(offsetik.PoseNormalizationWarning) as record:
        offsetik.load_poses(path)
    assert record[0].filename == __file__
