"""Wrist classification (``offsetik.wrist.classify_wrist`` / ``Arm.wrist``).

The expected geometry (axis lines, their distances, O4, O5) is computed here from the test's
own kinematic chains (:mod:`_oracle`), not read back from offsetik.
"""

from __future__ import annotations

import math

import _oracle as O
import numpy as np
import pytest

import offsetik
from offsetik.wrist import classify_wrist


# ----------------------------------------------------------------------------- geometry
def axis_lines(chain: O.Chain, q=None):
    """(point, unit direction) of every joint axis at q (default zero), base frame."""
    q = np.zeros(len(chain.axes)) if q is None else np.asarray(q, float)
    frames, _ = chain.frames(q[None])
    return [(F[0, :3, 3].copy(), F[0, :3, :3] @ a) for F, a in zip(frames, chain.axes)]


def line_distance(p1, w1, p2, w2) -> float:
    n = np.cross(w1, w2)
    if np.linalg.norm(n) < 1e-12:
        d = p2 - p1
        return float(np.linalg.norm(d - np.dot(d, w1) * w1))
    return abs(float(np.dot(p2 - p1, n))) / float(np.linalg.norm(n))


def intersection(p1, w1, p2, w2) -> np.ndarray:
    """Point where two (intersecting) lines meet: least squares on p1 + s w1 = p2 + t w2."""
    A = np.column_stack([w1, -w2])
    s, t = np.linalg.lstsq(A, p2 - p1, rcond=None)[0]
    return 0.5 * ((p1 + s * w1) + (p2 + t * w2))


def arm_from(tmp_path_factory, text: str, name: str):
    path = tmp_path_factory.mktemp("wrist") / f"{name}.urdf"
    path.write_text(text)
    return offsetik.Arm.from_urdf(path)


# ----------------------------------------------------------------------------- arms
@pytest.fixture(scope="module")
def spherical_arm(tmp_path_factory):
    chain = O.Chain.from_mdh(O.HSR_SPHERICAL_ROWS, O.HSR_LOWER, O.HSR_UPPER)
    return arm_from(tmp_path_factory, O.chain_urdf(chain, "hsr_spherical"), "hsr_spherical"), chain


GENERAL_A4 = 0.02  # a_4 of the MDH row of joint 5: axis 5 moved 20 mm off axis 4


@pytest.fixture(scope="module")
def general_arm(tmp_path_factory):
    rows = list(O.HSR_ROWS)
    rows[4] = (GENERAL_A4, -math.pi / 2, 0.091)
    chain = O.Chain.from_mdh(rows, O.HSR_LOWER, O.HSR_UPPER)
    return arm_from(tmp_path_factory, O.chain_urdf(chain, "hsr_general"), "hsr_general"), chain


@pytest.fixture(scope="module")
def odd_arm_hsr(tmp_path_factory):
    text, chain = O.odd_hsr_urdf()
    return arm_from(tmp_path_factory, text, "odd_hsr"), chain


# ----------------------------------------------------------------------------- offset
def test_hsr_is_offset_with_d5(hsr):
    w = hsr.wrist
    assert w.kind == "offset"
    assert abs(w.offset_length - 0.091) < 1e-9
    assert np.linalg.norm(w.offset) == pytest.approx(0.091, abs=1e-9)
    # distances: 4-5 and 5-6 intersect, 4-6 are 91 mm apart (perpendicular lines through
    # O4 and O5 = O4 + d5 z5) -- computed from Table I here
    chain = O.Chain.from_mdh(O.HSR_ROWS)
    lines = axis_lines(chain)
    (p4, w4), (p5, w5), (p6, w6) = lines[3:]
    assert line_distance(p4, w4, p5, w5) < 1e-12
    assert line_distance(p5, w5, p6, w6) < 1e-12
    np.testing.assert_allclose(w.distances, (0.0, 0.0, line_distance(p4, w4, p6, w6)), atol=1e-9)
    o4 = intersection(p4, w4, p5, w5)
    o5 = intersection(p5, w5, p6, w6)
    np.testing.assert_allclose(w.center, o4, atol=1e-9)
    np.testing.assert_allclose(w.o5, o5, atol=1e-9)
    np.testing.assert_allclose(w.offset, o5 - o4, atol=1e-9)
    # the offset is along axis 5 (docs/errata.md item 3: O5 = O4 + d5 Z5)
    assert np.linalg.norm(np.cross(w.offset, w5)) < 1e-9


def test_ur5_is_offset_with_d5(ur5):
    w = ur5.wrist
    assert w.kind == "offset"
    assert abs(w.offset_length - 0.09465) < 1e-9
    chain = O.Chain.from_urdf(ur5.urdf_path)
    (p4, w4), (p5, w5), (p6, w6) = axis_lines(chain)[3:]
    o4 = intersection(p4, w4, p5, w5)
    o5 = intersection(p5, w5, p6, w6)
    assert np.linalg.norm(o5 - o4) == pytest.approx(0.09465, abs=1e-9)
    np.testing.assert_allclose(w.center, o4, atol=1e-9)
    np.testing.assert_allclose(w.o5, o5, atol=1e-9)


def test_odd_frames_offset_wrist(odd_arm_hsr):
    """Awkward frames, a base offset and a tool offset change nothing about the wrist."""
    arm, chain = odd_arm_hsr
    w = arm.wrist
    assert w.kind == "offset"
    assert abs(w.offset_length - 0.091) < 1e-9
    (p4, w4), (p5, w5), (p6, w6) = axis_lines(chain)[3:]
    np.testing.assert_allclose(w.center, intersection(p4, w4, p5, w5), atol=1e-9)
    np.testing.assert_allclose(w.o5, intersection(p5, w5, p6, w6), atol=1e-9)


def test_odd_frames_urdf_has_the_awkward_features():
    """Guard for the test arm itself: the URDF really has what the brief asks for."""
    import xml.etree.ElementTree as ET

    text, _ = O.odd_hsr_urdf()
    root = ET.fromstring(text)
    axes = [j.find("axis").get("xyz") for j in root.findall("joint") if j.get("type") == "revolute"]
    assert "0 -1 0" in axes
    rpys = [j.find("origin").get("rpy") for j in root.findall("joint")]
    assert sum(r != "0 0 0" for r in rpys) >= 6
    base = next(j for j in root.findall("joint") if j.find("child").get("link") == "base_link")
    assert base.find("origin").get("xyz") != "0 0 0"
    tool = next(j for j in root.findall("joint") if j.find("child").get("link") == "tool0")
    assert tool.find("origin").get("rpy") != "0 0 0"


# ----------------------------------------------------------------------------- spherical
def test_spherical_wrist(spherical_arm):
    arm, chain = spherical_arm
    w = arm.wrist
    assert w.kind == "spherical"
    assert w.offset_length == pytest.approx(0.0, abs=1e-9)
    (p4, w4), (p5, w5), (p6, w6) = axis_lines(chain)[3:]
    c = intersection(p4, w4, p5, w5)
    # all three axes pass through the centre
    for p, u in ((p4, w4), (p5, w5), (p6, w6)):
        r = c - p
        assert np.linalg.norm(r - np.dot(r, u) * u) < 1e-12
    np.testing.assert_allclose(w.center, c, atol=1e-9)
    np.testing.assert_allclose(w.distances, (0.0, 0.0, 0.0), atol=1e-9)


# ----------------------------------------------------------------------------- general
def test_general_wrist_distances(general_arm):
    arm, chain = general_arm
    w = arm.wrist
    assert w.kind == "general"
    (p4, w4), (p5, w5), (p6, w6) = axis_lines(chain)[3:]
    expected = (line_distance(p4, w4, p5, w5), line_distance(p5, w5, p6, w6),
                line_distance(p4, w4, p6, w6))
    # 4-5 are a_4 apart by construction of the MDH row
    assert expected[0] == pytest.approx(GENERAL_A4, abs=1e-12)
    np.testing.assert_allclose(w.distances, expected, atol=1e-9)
    # "moved": how far each axis is from the reported centre
    for m, (p, u) in zip(w.moved, ((p4, w4), (p5, w5), (p6, w6))):
        r = w.center - p
        assert m == pytest.approx(float(np.linalg.norm(r - np.dot(r, u) * u)), abs=1e-9)
    # and the summary reports the numbers in millimetres
    assert f"{expected[0] * 1e3:.3f}" in w.summary
    assert f"{expected[2] * 1e3:.3f}" in w.summary


def test_general_wrist_results_are_complete(general_arm):
    """A general wrist is solved by the general 6R elimination: ik_all says its set is
    complete, and it is the in-limit set the test's brute-force oracle finds."""
    arm, chain = general_arm
    assert arm.solver_class.kind == "general" and arm.solver_class.complete
    rng = np.random.default_rng(5)
    for q in arm.random_q(5, rng):
        T = chain.fk(q)
        res = arm.ik_all(T)
        for r in res:
            assert r.complete is True
            pe, oe = chain.errors(r.q, T)
            assert pe < 1e-10 and oe < 1e-10
        oracle = O.in_limit_solutions(chain, T, n_starts=400, rng=rng, extra_starts=q)
        assert len(res) == len(oracle)
        for o in oracle:
            assert any(O.same_mod_2pi(o, r.q, 1e-6) for r in res)


def test_classify_wrist_tolerance_argument(general_arm):
    """With a tolerance larger than the 20 mm gap, the general wrist reads as offset."""
    arm, _ = general_arm
    assert classify_wrist(arm, tol=0.05).kind == "offset"
    assert classify_wrist(arm).kind == "general"


def test_wrist_as_dict_is_json_ready(hsr):
    import json

    d = json.loads(json.dumps(hsr.wrist.as_dict()))
    assert d["kind"] == "offset"
    assert d["offset_length_m"] == pytest.approx(0.091, abs=1e-9)


@pytest.mark.parametrize("name", ["ur5", "ur10", "hsr_br606"])
def test_the_ur_family_is_said_to_be_solved_in_closed_form(name):
    """The arms whose axes 2, 3, 4 are parallel (by their screws, computed here) are solved
    by the kernel's three-parallel closed form, and solver_class says so."""
    import offsetik

    arm = offsetik.load(name)
    w = arm.screw_axes[3:].T  # (6, 3) unit axes at q = 0
    parallel = all(np.linalg.norm(np.cross(w[1], w[i])) < 1e-9 for i in (2, 3))
    sc = arm.solver_class
    assert (sc.method == "three parallel") == parallel, (name, sc)
    assert ("closed form" in sc.reason) == parallel and sc.complete
