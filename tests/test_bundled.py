"""offsetik.bundled: robots loaded by name."""

from __future__ import annotations

import numpy as np
import pytest

import offsetik
from conftest import HSR_MDH_M, ODD_FRAMES_URDF, ROBOTS, assert_transforms_close, mdh_fk
from offsetik.bundled import resolve_robot, robots_dir


def test_bundled_names():
    names = offsetik.bundled_robots()
    assert names == ("hsr_br606", "ur10", "ur3", "ur5")
    assert list(names) == sorted(names)


@pytest.mark.parametrize("name", ["hsr_br606", "ur3", "ur5", "ur10"])
def test_every_bundled_robot_loads(name):
    path, tip, pkg = resolve_robot(name)
    assert path.is_file() and path.suffix == ".urdf"
    assert tip == "tool0"
    assert all(isinstance(p, str) for p in pkg) and pkg
    arm = offsetik.load(name)
    assert isinstance(arm, offsetik.Arm)
    assert arm.tip == "tool0"
    assert len(arm.joint_names) == 6
    assert arm.urdf_path == path.resolve()
    assert name.replace("_", "") in arm.name.replace("_", "").lower()
    T = arm.fk(np.zeros(6))
    assert T.shape == (4, 4)


def test_ur_family_sizes():
    """ur3 < ur5 < ur10: the reach at q = 0 (arm stretched out) grows with the model."""
    reach = {n: np.linalg.norm(offsetik.load(n).fk(np.zeros(6))[:3, 3]) for n in ("ur3", "ur5", "ur10")}
    assert reach["ur3"] < reach["ur5"] < reach["ur10"]
    # UR5 stretched: x = -(a2 + a3) = 0.81725, y = -(d4 + d6) ... (URDF base is turned by pi)
    np.testing.assert_allclose(offsetik.load("ur5").fk(np.zeros(6))[0, 3], 0.81725, atol=1e-9)


def test_name_is_normalised():
    arm = offsetik.load("HSR-BR606")
    assert arm.name == "hsr_br606"


def test_load_urdf_path():
    arm = offsetik.load(str(ODD_FRAMES_URDF))
    assert arm.name == "odd_frames"
    assert arm.urdf_path == ODD_FRAMES_URDF.resolve()
    arm2 = offsetik.load(ODD_FRAMES_URDF, tip="link6", base="base_link")  # a Path works too
    assert (arm2.tip, arm2.base) == ("link6", "base_link")


def test_load_overrides_tip_and_base():
    arm = offsetik.load("hsr_br606", tip="link6", base="base_link")
    assert (arm.tip, arm.base) == ("link6", "base_link")
    ur5 = offsetik.load("ur5", base="base_link")
    assert ur5.base == "base_link"


def test_base_link1_chain_error():
    with pytest.raises(offsetik.ChainError, match="5 moving joints"):
        offsetik.load("hsr_br606", base="link1")


def test_tip_link6_same_as_tool0():
    a = offsetik.load("hsr_br606", tip="link6")
    b = offsetik.load("hsr_br606")
    q = np.array([0.3, 1.0, -0.5, 0.4, -0.6, 1.2])
    assert_transforms_close(a.fk(q), b.fk(q))
    assert_transforms_close(a.fk(q), mdh_fk(HSR_MDH_M, q))


def test_robots_dir_holds_the_hsr_files():
    d = robots_dir()
    assert (d / "hsr_br606.urdf").is_file()
    assert (d / "hsr_br606.yaml").is_file()
    # in the source checkout (editable install) it is the repository's robots/
    if (ROBOTS / "hsr_br606.yaml").exists() and "site-packages" not in str(offsetik.__file__):
        assert d.resolve() == ROBOTS.resolve()
    hsr_path, _, pkg = resolve_robot("hsr_br606")
    assert hsr_path == d / "hsr_br606.urdf"
    assert pkg == [str(d)]


def test_resolve_unknown():
    with pytest.raises(offsetik.RobotNotFoundError, match="ur5"):
        resolve_robot("ur7")


def test_an_empty_tip_is_no_link():
    """tip="" names no link (it once fell back to the bundled robot's default tip)."""
    with pytest.raises(offsetik.LinkNotFoundError, match="tip link '' is not in the URDF") as err:
        offsetik.load("hsr_br606", tip="")
    assert err.value.link == "" and "tool0" in err.value.available
