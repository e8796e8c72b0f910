"""Every deliberate failure raises the documented offsetik exception with a useful message."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import offsetik
from conftest import ODD_FRAMES_URDF, ROBOTS, serial_urdf
from offsetik import errors
from offsetik.description import DHRow, DHTable, load_dh_table

GOOD_YAML = (ROBOTS / "hsr_br606.yaml").read_text()


# ----------------------------------------------------------------------------- hierarchy
def test_hierarchy():
    for name in errors.__all__:
        cls = getattr(errors, name)
        assert issubclass(cls, errors.OffsetIKError), name
    for cls in (errors.DescriptionError, errors.URDFParseError, errors.ChainError,
                errors.InvalidInputError, errors.UnsupportedGeometryError):
        assert issubclass(cls, ValueError)
    assert issubclass(errors.UnsupportedJointError, errors.ChainError)
    assert issubclass(errors.LinkNotFoundError, LookupError)
    assert issubclass(errors.RobotNotFoundError, LookupError)


def test_link_not_found_error_attributes():
    e = errors.LinkNotFoundError("msg", link="x", available=["a", "b"])
    assert e.link == "x" and e.available == ("a", "b") and str(e) == "msg"


# ----------------------------------------------------------------------------- URDF files
def test_malformed_xml(write_urdf):
    path = write_urdf('<?xml version="1.0"?>\n<robot name="broken">\n  <link name="a">\n</robot>\n')
    with pytest.raises(errors.URDFParseError, match="cannot parse URDF") as info:
        offsetik.Arm.from_urdf(path)
    assert str(path) in str(info.value)


def test_not_a_urdf_at_all(write_urdf):
    path = write_urdf("this is not xml\n")
    with pytest.raises(errors.URDFParseError, match=re.escape(str(path))):
        offsetik.Arm.from_urdf(path)


def test_missing_urdf_file(tmp_path):
    path = tmp_path / "nowhere.urdf"
    with pytest.raises(errors.URDFParseError, match="not found") as info:
        offsetik.Arm.from_urdf(path)
    assert "nowhere.urdf" in str(info.value)
    with pytest.raises(errors.URDFParseError, match="not found"):
        offsetik.load(str(path))  # a .urdf path that does not exist is not a robot name


def test_urdf_without_links(write_urdf):
    path = write_urdf('<?xml version="1.0"?>\n<robot name="empty"></robot>\n')
    with pytest.raises(errors.URDFParseError):
        offsetik.Arm.from_urdf(path)


@pytest.mark.parametrize("role", ["tip", "base"])
def test_link_not_found_lists_links(role):
    with pytest.raises(errors.LinkNotFoundError) as info:
        offsetik.Arm.from_urdf(ODD_FRAMES_URDF, **{role: "no_such_link"})
    msg = str(info.value)
    assert role in msg and "no_such_link" in msg
    for name in ("world", "base_link", "link3_extension", "tool0", "finger_left"):
        assert name in msg
    assert info.value.link == "no_such_link"
    assert "tool0" in info.value.available and "world" in info.value.available


def test_link_not_found_for_bundled_robot():
    with pytest.raises(errors.LinkNotFoundError, match="tool0"):
        offsetik.load("hsr_br606", tip="flange")


def test_base_not_an_ancestor_of_tip():
    with pytest.raises(errors.ChainError, match="ancestor"):
        offsetik.Arm.from_urdf(ODD_FRAMES_URDF, base="finger_left")


def test_two_root_links(write_urdf):
    text = serial_urdf(["revolute"] * 6).replace("</robot>", '  <link name="stray"/>\n</robot>')
    with pytest.raises(errors.URDFParseError, match="one root link.*stray"):
        offsetik.Arm.from_urdf(write_urdf(text))


def test_tip_equal_to_base():
    with pytest.raises(errors.ChainError, match="0 moving joints"):
        offsetik.Arm.from_urdf(ODD_FRAMES_URDF, tip="base_link", base="base_link")


@pytest.mark.parametrize("n", [5, 7])
def test_wrong_number_of_revolute_joints(write_urdf, n):
    path = write_urdf(serial_urdf(["revolute"] * n))
    with pytest.raises(errors.ChainError) as info:
        offsetik.Arm.from_urdf(path)
    assert not isinstance(info.value, errors.UnsupportedJointError)
    msg = str(info.value)
    assert f"{n} moving joints" in msg
    assert f"{n} revolute" in msg
    assert "exactly 6" in msg
    for i in range(1, n + 1):
        assert f"q{i}" in msg


def test_wrong_count_reports_each_kind(write_urdf):
    path = write_urdf(serial_urdf(["revolute"] * 4 + ["continuous"] * 3))
    with pytest.raises(errors.ChainError) as info:
        offsetik.Arm.from_urdf(path)
    msg = str(info.value)
    assert "7 moving joints" in msg
    assert "3 continuous" in msg and "4 revolute" in msg


def test_fixed_joints_are_not_counted(write_urdf):
    kinds = ["revolute", "fixed", "revolute", "revolute", "fixed", "revolute", "revolute", "revolute"]
    arm = offsetik.Arm.from_urdf(write_urdf(serial_urdf(kinds)))
    assert arm.joint_names == ("q1", "q3", "q4", "q6", "q7", "q8")


def test_prismatic_joint_in_chain(write_urdf):
    path = write_urdf(serial_urdf(["revolute", "revolute", "prismatic", "revolute", "revolute", "revolute"]))
    with pytest.raises(errors.UnsupportedJointError) as info:
        offsetik.Arm.from_urdf(path)
    msg = str(info.value)
    assert "q3" in msg and "prismatic" in msg
    assert "q1" not in msg


def test_prismatic_finger_as_tip_is_rejected():
    """Asking for a finger as the tip puts its prismatic joint into the chain."""
    with pytest.raises(errors.UnsupportedJointError, match="finger_left_joint"):
        offsetik.Arm.from_urdf(ODD_FRAMES_URDF, tip="finger_left")


def test_mimic_joint_in_chain(write_urdf):
    text = serial_urdf(["revolute"] * 6)
    marker = '<joint name="q3" type="revolute">'
    assert marker in text
    text = text.replace(marker, marker + '\n    <mimic joint="q2"/>')  # q3 follows q2
    with pytest.raises(errors.UnsupportedJointError, match="mimic joints: q3"):
        offsetik.Arm.from_urdf(write_urdf(text))


# ----------------------------------------------------------------------------- joint vectors
BAD_Q = {
    "too short": [0.0] * 5,
    "too long": [0.0] * 7,
    "column": np.zeros((6, 1)),
    "batch": np.zeros((2, 6)),
    "scalar": 0.5,
    "nan": [0.0, 0.0, math.nan, 0.0, 0.0, 0.0],
    "inf": [0.0, 0.0, 0.0, math.inf, 0.0, 0.0],
    "text": ["a", "b", "c", "d", "e", "f"],
    "none": None,
}


@pytest.mark.parametrize("method", ["fk", "jacobian", "within_limits"])
@pytest.mark.parametrize("case", sorted(BAD_Q))
def test_invalid_q(hsr, method, case):
    with pytest.raises(errors.InvalidInputError) as info:
        getattr(hsr, method)(BAD_Q[case])
    msg = str(info.value)
    assert "q" in msg
    if case in ("nan", "inf"):
        assert "NaN or inf" in msg
    elif case in ("too short", "too long", "column", "batch", "scalar"):
        assert "shape (6,)" in msg


def test_check_q_names_the_argument(hsr):
    with pytest.raises(errors.InvalidInputError, match="q_ref"):
        hsr.check_q([1, 2], name="q_ref")


def test_bad_q_does_not_corrupt_state(hsr):
    q = np.array([0.1, 0.5, -0.2, 0.3, 0.2, 0.1])
    T = hsr.fk(q)
    with pytest.raises(errors.InvalidInputError):
        hsr.fk([math.nan] * 6)
    np.testing.assert_array_equal(hsr.fk(q), T)


# ----------------------------------------------------------------------------- DH tables
def _write_yaml(tmp_path, text, name="table.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize(
    "old, new, words",
    [
        # missing fields
        ("dh_table:", "dh_tablez:", ["missing", "dh_table"]),
        ("limits:   ", "limitz:   ", ["missing", "limits"]),
        ("  units: {length: mm, angle: rad}\n", "", ["missing", "units"]),
        ("{joint: 3, a: 726, alpha: 0,     d: 126.5}", "{joint: 3, a: 726, alpha: 0}", ["row 3", "'d'"]),
        ("{joint: 2, a: 0,   alpha: pi/2,  d: 96}", "{joint: 2, a: 0, d: 96}", ["row 2", "alpha"]),
        # bad units
        ("length: mm", "length: inch", ["length", "inch", "mm"]),
        ("angle: rad}", "angle: grad}", ["angle", "grad", "deg"]),
        ("  units: deg", "  units: degrees", ["limits", "degrees", "deg"]),
        # wrong limit count
        ("lower: [-155, 2, -218.5, -90, -96.5, -180]", "lower: [-155, 2, -218.5, -90, -96.5]",
         ["6 rows", "5 lower", "6 upper"]),
        ("upper: [155, 178, 38.5, 90, 96.5, 180]", "upper: [155, 178, 38.5, 90, 96.5, 180, 1]",
         ["6 rows", "7 upper"]),
        # unparsable numbers
        ("d: 630.5", "d: 630.5mm", ["row 4 d", "630.5mm"]),
        ("alpha: -pi/2", "alpha: -pi/", ["row 5 alpha", "-pi/"]),
        ("alpha: pi/2,  d: 122", "alpha: __import__('os'),  d: 122", ["row 6 alpha"]),
        ("alpha: pi/2,  d: 122", "alpha: 2**pi,  d: 122", ["row 6 alpha"]),
        ("alpha: pi/2,  d: 122", "alpha: pi/0,  d: 122", ["row 6 alpha"]),
        ("alpha: pi/2,  d: 122", "alpha: true,  d: 122", ["row 6 alpha", "number"]),
        ("d: 91}", "d: .inf}", ["row 5 d", "not finite"]),
        ("lower: [-155,", "lower: [-155x,", ["lower limit", "-155x"]),
        # other
        ("convention: modified", "convention: craig", ["convention", "craig", "modified", "standard"]),
        ("lower: [-155,", "lower: [155.5,", ["joint 1", "not below"]),
        ("{joint: 1, a: 0,   alpha: 0,     d: 0}", "{joint: 1, a: 0, alpha: 0, d: 0, dd: 1}",
         ["row 1", "unknown", "dd"]),
    ],
)
def test_bad_dh_table(tmp_path, old, new, words):
    assert old in GOOD_YAML, f"test is stale: {old!r} not in hsr_br606.yaml"
    p = _write_yaml(tmp_path, GOOD_YAML.replace(old, new, 1))
    with pytest.raises(errors.DescriptionError) as info:
        load_dh_table(p)
    msg = str(info.value)
    for w in words:
        assert w in msg, f"{w!r} not in {msg!r}"


@pytest.mark.parametrize(
    "text, words",
    [
        ("dh_table: [1, 2\n", ["not valid YAML"]),
        ("- just\n- a list\n", ["mapping"]),
        ("", ["mapping"]),
        # wrong shapes of the nested parts
        (GOOD_YAML.replace("  units: {length: mm, angle: rad}", "  units: mm"), ["units", "mapping"]),
        (GOOD_YAML.replace("limits:   ", "limits: 5\nold_limits:"), ["limits", "mapping"]),
        ("convention: modified\ndh_table:\n  units: {length: m, angle: rad}\n  rows:\n"
         "limits: {units: deg, lower: [], upper: []}\n", ["rows", "list"]),
        ("convention: modified\ndh_table:\n  units: {length: m, angle: rad}\n  rows: []\n"
         "limits: {units: deg, lower: [], upper: []}\n", ["no rows"]),
        ("convention: modified\ndh_table:\n  units: {length: m, angle: rad}\n  rows: {a: 1}\n"
         "limits: {units: deg, lower: [], upper: []}\n", ["rows", "list"]),
        ("convention: modified\ndh_table:\n  units: {length: m, angle: rad}\n"
         "  rows: [{a: 0, alpha: 0, d: 0}]\nlimits: {units: deg, lower: 1, upper: [2]}\n",
         ["lower", "list"]),
        ("convention: modified\ndh_table:\n  units: {length: m, angle: rad}\n"
         "  rows: [7]\nlimits: {units: deg, lower: [1], upper: [2]}\n", ["row 1", "mapping"]),
        (GOOD_YAML.replace("effort: 100.0", "effort: lots"), ["effort", "lots"]),
        (GOOD_YAML.replace("velocity: 3.14", "velocity: [1]"), ["velocity"]),
    ],
)
def test_malformed_dh_file(tmp_path, text, words):
    p = _write_yaml(tmp_path, text)
    with pytest.raises(errors.DescriptionError) as info:
        load_dh_table(p)
    msg = str(info.value)
    for w in words:
        assert w in msg, f"{w!r} not in {msg!r}"


def test_missing_dh_file(tmp_path):
    with pytest.raises(errors.DescriptionError, match="cannot read DH table file"):
        load_dh_table(tmp_path / "absent.yaml")


def test_dhtable_validates_directly():
    row = DHRow(0.0, 0.0, 0.1)
    with pytest.raises(errors.DescriptionError, match="convention"):
        DHTable("x", "craig", (row,), (-1.0,), (1.0,))
    with pytest.raises(errors.DescriptionError, match="no rows"):
        DHTable("x", "modified", (), (), ())
    with pytest.raises(errors.DescriptionError, match="1 rows but 2 lower"):
        DHTable("x", "modified", (row,), (-1.0, -1.0), (1.0,))
    with pytest.raises(errors.DescriptionError, match="not below"):
        DHTable("x", "modified", (row,), (1.0,), (1.0,))


# ----------------------------------------------------------------------------- bundled names
def test_unknown_bundled_robot():
    with pytest.raises(errors.RobotNotFoundError) as info:
        offsetik.load("hsr_br607")
    msg = str(info.value)
    assert "hsr_br607" in msg
    for name in offsetik.bundled_robots():
        assert name in msg
    assert "URDF path" in msg
