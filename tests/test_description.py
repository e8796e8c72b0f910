"""offsetik.description: DH/MDH table files and the URDF generated from them."""

from __future__ import annotations

import math
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import offsetik
from conftest import (
    HSR_LOWER_DEG,
    HSR_MDH_M,
    HSR_UPPER_DEG,
    REPO,
    ROBOTS,
    assert_transforms_close,
    load_yourdfpy,
    mdh_fk,
    sdh_fk,
)
from _oracle import UR5_SDH  # (a_i, alpha_i, d_i), metres: Universal Robots' UR5 table
from _oracle import HSR_ROWS_MM as HSR_MDH_MM
from offsetik.description import DHRow, DHTable, load_dh_table


UR5_SDH_YAML = """\
name: ur5_dh
convention: standard
dh_table:
  units: {length: m, angle: rad}
  rows:
    - {a: 0,        alpha: pi/2,  d: 0.089159}
    - {a: -0.425,   alpha: 0,     d: 0}
    - {a: -0.39225, alpha: 0,     d: 0}
    - {a: 0,        alpha: pi/2,  d: 0.10915}
    - {a: 0,        alpha: -pi/2, d: 0.09465}
    - {a: 0,        alpha: 0,     d: 0.0823}
limits:
  units: rad
  lower: [-3.14, -3.14, -3.14, -3.14, -3.14, -3.14]
  upper: [3.14, 3.14, 3.14, 3.14, 3.14, 3.14]
"""


def _mdh_yaml(length_unit, scale, angle_unit="rad", alphas=("0", "pi/2", "0", "pi/2", "-pi/2", "pi/2"),
              name="hsr_units"):
    """The HSR table written with lengths multiplied by ``scale`` (to be read in ``length_unit``)."""
    lengths_mm = [(a, d) for a, _, d in HSR_MDH_MM]
    rows = "\n".join(
        f"    - {{a: {a * scale:.10g}, alpha: {al}, d: {d * scale:.10g}}}"
        for (a, d), al in zip(lengths_mm, alphas, strict=True)
    )
    return (
        f"name: {name}\nconvention: modified\ndh_table:\n"
        f"  units: {{length: {length_unit}, angle: {angle_unit}}}\n  rows:\n{rows}\n"
        "limits:\n  units: deg\n"
        f"  lower: {list(HSR_LOWER_DEG)}\n  upper: {list(HSR_UPPER_DEG)}\n"
    )


def _strip_header(text: str) -> str:
    return "\n".join(line for line in text.splitlines() if not line.startswith("<!--"))


# ----------------------------------------------------------------------------- the HSR file
def test_hsr_table_is_read_in_metres_and_radians():
    table = load_dh_table(ROBOTS / "hsr_br606.yaml")
    assert table.name == "hsr_br606"
    assert table.convention == "modified"
    assert len(table.rows) == 6
    for row, (a, alpha, d) in zip(table.rows, HSR_MDH_M, strict=True):
        assert row.a == pytest.approx(a, abs=1e-15)
        assert row.alpha == pytest.approx(alpha, abs=1e-15)
        assert row.d == pytest.approx(d, abs=1e-15)
        assert row.theta_offset == 0.0
    np.testing.assert_allclose(table.lower, np.radians(HSR_LOWER_DEG), atol=1e-15)
    np.testing.assert_allclose(table.upper, np.radians(HSR_UPPER_DEG), atol=1e-15)
    assert table.joint_names == tuple(f"joint{i}" for i in range(1, 7))


def test_committed_urdf_is_up_to_date():
    """robots/hsr_br606.urdf is exactly what the generator makes from the YAML."""
    text = load_dh_table(ROBOTS / "hsr_br606.yaml").to_urdf_string()
    committed = (ROBOTS / "hsr_br606.urdf").read_text()
    assert committed == text, "robots/hsr_br606.urdf is stale: run python scripts/generate_urdf.py"


def test_generate_script_check_passes():
    proc = subprocess.run(
        [sys.executable, str(REPO / "scripts" / "generate_urdf.py"), "--check"],
        capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert "out of date" not in proc.stderr


def test_generated_urdf_structure():
    text = (ROBOTS / "hsr_br606.urdf").read_text()
    assert "Do not edit" in text  # the generated-file banner
    root = ET.fromstring(text.encode())
    assert root.tag == "robot" and root.get("name") == "hsr_br606"
    links = {link.get("name"): link for link in root.findall("link")}
    assert set(links) == {"base_link", "tool0"} | {f"link{i}" for i in range(1, 7)}
    joints = {j.get("name"): j for j in root.findall("joint")}
    assert set(joints) == {f"joint{i}" for i in range(1, 7)} | {"tool0_joint"}
    assert joints["tool0_joint"].get("type") == "fixed"
    assert joints["tool0_joint"].find("child").get("link") == "tool0"
    assert joints["tool0_joint"].find("parent").get("link") == "link6"
    for i in range(1, 7):
        j = joints[f"joint{i}"]
        assert j.get("type") == "revolute"
        assert j.find("axis").get("xyz").split() == ["0.0", "0.0", "1.0"]
        lim = j.find("limit")
        assert float(lim.get("lower")) == pytest.approx(math.radians(HSR_LOWER_DEG[i - 1]), abs=1e-15)
        assert float(lim.get("upper")) == pytest.approx(math.radians(HSR_UPPER_DEG[i - 1]), abs=1e-15)
        # every moving link shows its joint axis as a cylinder
        cylinders = links[f"link{i}"].findall("visual/geometry/cylinder")
        assert cylinders, f"link{i} has no cylinder visual"
        for c in cylinders:
            assert float(c.get("radius")) > 0 and float(c.get("length")) > 0
        for v in links[f"link{i}"].findall("visual"):
            assert v.find("material") is not None
    assert links["base_link"].findall("visual/geometry/box")
    # rods: links 1..5 have at least one rod to the next joint (an arm-coloured cylinder)
    for i in range(1, 6):
        names = [v.get("name") for v in links[f"link{i}"].findall("visual")]
        assert any("rod" in n for n in names), (i, names)


def test_generated_urdf_rods_reach_the_next_joint():
    """Each rod ends at a point of the L path to the next joint origin (visual sanity)."""
    robot = load_yourdfpy(ROBOTS / "hsr_br606.urdf")
    for i in range(1, 6):
        link = robot.link_map[f"link{i}"]
        nxt = robot.joint_map[f"joint{i + 1}"].origin[:3, 3]
        ends = []
        for v in link.visuals:
            if "rod" not in (v.name or ""):
                continue
            T, L = v.origin, v.geometry.cylinder.length
            ends += [T[:3, 3] + T[:3, 2] * L / 2, T[:3, 3] - T[:3, 2] * L / 2]
        assert min(np.linalg.norm(e - nxt) for e in ends) < 1e-9, f"link{i}"


def test_hsr_urdf_loads_with_the_same_kinematics_as_table(tmp_path):
    table = load_dh_table(ROBOTS / "hsr_br606.yaml")
    path = table.write_urdf(tmp_path / "hsr.urdf")
    arm = offsetik.Arm.from_urdf(path)
    rng = np.random.default_rng(11)
    for q in arm.random_q(50, rng):
        assert_transforms_close(arm.fk(q), mdh_fk(HSR_MDH_M, q))


# ----------------------------------------------------------------------------- units
def test_units_are_converted(tmp_path):
    """The same table in mm, cm and m (and alpha in rad or deg) gives the same URDF."""
    variants = {
        "mm": _mdh_yaml("mm", 1.0),
        "cm": _mdh_yaml("cm", 0.1),
        "m": _mdh_yaml("m", 0.001),
        "deg": _mdh_yaml("m", 0.001, "deg", ("0", "90", "0", "90", "-90", "90")),
    }
    texts = {}
    for k, text in variants.items():
        p = tmp_path / f"table_{k}.yaml"
        p.write_text(text)
        table = load_dh_table(p)
        for row, (a, alpha, d) in zip(table.rows, HSR_MDH_M, strict=True):
            assert (row.a, row.d) == pytest.approx((a, d), abs=1e-15), k
            assert row.alpha == pytest.approx(alpha, abs=1e-15), k
        texts[k] = _strip_header(table.to_urdf_string())
    assert texts["mm"] == texts["m"]
    assert texts["mm"] == texts["cm"]
    assert texts["mm"] == texts["deg"]
    # and the numbers are the HSR's in metres: the same as the committed file's
    assert texts["mm"].replace("hsr_units", "hsr_br606") == _strip_header(
        (ROBOTS / "hsr_br606.urdf").read_text()
    )
    assert 'xyz="0.726 0.0 0.1265"' in texts["mm"]


def test_limits_in_radians(tmp_path):
    text = _mdh_yaml("mm", 1.0).replace("units: deg", "units: rad")
    text = text.replace(f"lower: {list(HSR_LOWER_DEG)}", "lower: [-1, -1, -1, -1, -1, -pi]")
    text = text.replace(f"upper: {list(HSR_UPPER_DEG)}", "upper: [1, 1, 1, 1, 1, pi]")
    p = tmp_path / "t.yaml"
    p.write_text(text)
    table = load_dh_table(p)
    assert table.lower == (-1.0, -1.0, -1.0, -1.0, -1.0, -math.pi)
    assert table.upper == (1.0, 1.0, 1.0, 1.0, 1.0, math.pi)


# ----------------------------------------------------------------------------- conventions
def test_standard_dh_table_fk(tmp_path):
    p = tmp_path / "ur5_dh.yaml"
    p.write_text(UR5_SDH_YAML)
    table = load_dh_table(p)
    assert table.convention == "standard"
    urdf = table.write_urdf(tmp_path / "ur5_dh.urdf")
    arm = offsetik.Arm.from_urdf(urdf)
    assert arm.name == "ur5_dh"
    rng = np.random.default_rng(5)
    for q in arm.random_q(100, rng):
        assert_transforms_close(arm.fk(q), sdh_fk(UR5_SDH, q), what=f"q={q.tolist()}")
    # yourdfpy reads the generated file the same way
    robot = load_yourdfpy(urdf)
    for q in arm.random_q(20, rng):
        robot.update_cfg(dict(zip(arm.joint_names, q)))
        assert_transforms_close(arm.fk(q), robot.get_transform("tool0", "base_link"))


def test_standard_dh_ur5_matches_example_robot_data(tmp_path):
    """The UR5 standard-DH table and the UR5 URDF of example-robot-data put tool0's
    origin at the same place (their bases differ by a half turn about z)."""
    p = tmp_path / "ur5_dh.yaml"
    p.write_text(UR5_SDH_YAML)
    dh_arm = offsetik.Arm.from_urdf(load_dh_table(p).write_urdf(tmp_path / "ur5_dh.urdf"))
    ur5 = offsetik.load("ur5")
    Rz = np.diag([-1.0, -1.0, 1.0])
    rng = np.random.default_rng(6)
    for q in rng.uniform(-3, 3, size=(20, 6)):
        np.testing.assert_allclose(ur5.fk(q)[:3, 3], Rz @ dh_arm.fk(q)[:3, 3], atol=1e-9)


@pytest.mark.parametrize("convention", ["modified", "standard"])
def test_theta_offset(tmp_path, convention):
    rows = [(0.1, 0.3, 0.2, 0.5), (0.3, -0.7, 0.05, -1.0), (0.0, math.pi / 2, 0.1, 0.0),
            (0.2, 0.4, -0.1, 2.0), (0.05, -math.pi / 2, 0.0, 0.3), (0.0, 0.2, 0.15, -0.4)]
    table = DHTable(
        name="offsets",
        convention=convention,
        rows=tuple(DHRow(a, al, d, off) for a, al, d, off in rows),
        lower=(-3.0,) * 6,
        upper=(3.0,) * 6,
    )
    arm = offsetik.Arm.from_urdf(table.write_urdf(tmp_path / "offsets.urdf"))
    ref = mdh_fk if convention == "modified" else sdh_fk
    offsets = np.array([r[3] for r in rows])
    rng = np.random.default_rng(8)
    for q in arm.random_q(30, rng):
        assert_transforms_close(arm.fk(q), ref([r[:3] for r in rows], q + offsets), 1e-12, 1e-12)


def test_theta_offset_read_from_yaml(tmp_path):
    text = _mdh_yaml("mm", 1.0).replace("d: 96}", "d: 96, theta_offset: pi/2}")
    p = tmp_path / "t.yaml"
    p.write_text(text)
    table = load_dh_table(p)
    assert table.rows[1].theta_offset == pytest.approx(math.pi / 2)
    arm = offsetik.Arm.from_urdf(table.write_urdf(tmp_path / "t.urdf"))
    q = np.radians([10, 40, -30, 20, 50, -60])
    q_ref = q.copy()
    q_ref[1] += math.pi / 2
    assert_transforms_close(arm.fk(q), mdh_fk(HSR_MDH_M, q_ref))


def test_expressions_in_cells(tmp_path):
    text = _mdh_yaml("mm", 1.0, alphas=("0", "pi / 2", "0 * pi", "3.141592653589793/2", "-pi/2", "2*pi/4"))
    p = tmp_path / "t.yaml"
    p.write_text(text)
    table = load_dh_table(p)
    for row, (_, alpha, _) in zip(table.rows, HSR_MDH_M, strict=True):
        assert row.alpha == pytest.approx(alpha, abs=1e-15)


def test_dhtable_is_frozen_and_comparable():
    a = load_dh_table(ROBOTS / "hsr_br606.yaml")
    b = load_dh_table(ROBOTS / "hsr_br606.yaml")
    assert a == b
    with pytest.raises(AttributeError):
        a.name = "other"  # type: ignore[misc]
