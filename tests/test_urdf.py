"""offsetik.urdf: our own strict read of a URDF before Pinocchio builds anything.

Broken trees (cycles, two parents, self-loops, too many links, too deep) and wrong values
(URDF-spec limit defaults, lower > upper, zero/NaN axes, huge origins, duplicate names,
missing limits, unexpanded xacro) are named errors that name the joint and the value; the
limits we read are checked against Pinocchio's own reading of the same file.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import offsetik
from offsetik import urdf as U
from offsetik.cli import main
from offsetik.errors import ChainError, URDFParseError
from conftest import serial_urdf

SIX = ["revolute"] * 6
_SETTINGS = settings(max_examples=25, deadline=None,
                     suppress_health_check=[HealthCheck.function_scoped_fixture])


def _with_joint(text: str, name: str, old: str, new: str) -> str:
    """Replace ``old`` by ``new`` inside joint ``name``'s element only."""
    start = text.index(f'<joint name="{name}"')
    end = text.index("</joint>", start)
    block = text[start:end]
    assert old in block, (old, block)
    return text[:start] + block.replace(old, new, 1) + text[end:]


def _raises(path, *fragments, cls=URDFParseError):
    with pytest.raises(cls) as info:
        offsetik.Arm.from_urdf(path)
    msg = str(info.value)
    for f in fragments:
        assert f in msg, (f, msg)
    return msg


# ----------------------------------------------------------------------------- tree shape
def test_joint_cycle_is_named(write_urdf):
    """Before: the chain walk looped until MemoryError (24-55 s)."""
    text = serial_urdf(SIX).replace(
        "</robot>",
        '  <joint name="back" type="fixed"><parent link="link3"/><child link="link1"/></joint>\n</robot>')
    # link1 now has two parents (q1 and back): that is the first thing said
    _raises(write_urdf(text), "two parents", "'link1'", "'q1'", "'back'")


def test_cycle_without_root(write_urdf):
    text = ('<robot name="loop"><link name="a"/><link name="b"/><link name="c"/>'
            '<joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>'
            '<joint name="bc" type="fixed"><parent link="b"/><child link="c"/></joint>'
            '<joint name="ca" type="fixed"><parent link="c"/><child link="a"/></joint></robot>')
    msg = _raises(write_urdf(text), "cycle")
    for name in ("ab", "bc", "ca"):
        assert name in msg


def test_self_loop(write_urdf):
    text = serial_urdf(SIX).replace(
        "</robot>",
        '  <joint name="me" type="fixed"><parent link="link2"/><child link="link2"/></joint>\n</robot>')
    _raises(write_urdf(text), "self-loop", "'me'", "'link2'")


@given(data=st.data())
@_SETTINGS
def test_any_extra_edge_in_a_tree_is_refused(write_urdf, data):
    """A random tree plus one joint whose child already has a parent (or is the parent):
    always a URDFParseError naming that joint, never a hang."""
    n = data.draw(st.integers(3, 12), label="links")
    parents = [data.draw(st.integers(0, i - 1), label=f"parent{i}") for i in range(1, n)]
    xml = ['<robot name="t">'] + [f'<link name="l{i}"/>' for i in range(n)]
    xml += [f'<joint name="j{i}" type="fixed"><parent link="l{p}"/><child link="l{i}"/></joint>'
            for i, p in zip(range(1, n), parents)]
    a = data.draw(st.integers(0, n - 1), label="from")
    b = data.draw(st.integers(0, n - 1), label="to")
    xml.append(f'<joint name="extra" type="fixed"><parent link="l{a}"/><child link="l{b}"/></joint>')
    xml.append("</robot>")
    path = write_urdf("".join(xml), name="tree.urdf")
    with pytest.raises(URDFParseError) as info:
        U.parse_urdf(path)
    msg = str(info.value)
    assert ("self-loop" in msg or "two parents" in msg or "cycle" in msg) and "extra" in msg


def test_cli_info_on_a_cycle_is_one_line(write_urdf, capsys):
    """Before: ``offsetik info`` hung past 120 s."""
    text = ('<robot name="loop"><link name="a"/><link name="b"/>'
            '<joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>'
            '<joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint></robot>')
    assert main(["info", str(write_urdf(text))]) == 1
    out, err = capsys.readouterr()
    assert out == "" and "cycle" in err and len(err.strip().splitlines()) == 1


def _deep_chain(n_fixed: int, step: float = 0.001) -> str:
    """A 6R arm (serial_urdf) with ``n_fixed`` fixed links of ``step`` m along z after tool0."""
    text = serial_urdf(SIX)
    extra = []
    prev = "tool0"
    for i in range(n_fixed):
        extra.append(f'<link name="f{i}"/><joint name="fj{i}" type="fixed"><parent link="{prev}"/>'
                     f'<child link="f{i}"/><origin xyz="0 0 {step}"/></joint>')
        prev = f"f{i}"
    return text.replace("</robot>", "".join(extra) + "</robot>")


def test_too_deep_chain_is_refused(write_urdf, capsys):
    """Before: 4,000 fixed links segfaulted inside pinocchio.buildModelFromUrdf."""
    path = write_urdf(_deep_chain(4000))
    with pytest.raises(URDFParseError, match=f"links deep.*{U.MAX_DEPTH}"):
        offsetik.Arm.from_urdf(path, tip="f3999")
    assert main(["info", str(path), "--tip", "f3999"]) == 1
    assert "MAX_DEPTH" in capsys.readouterr().err


def test_deep_chain_within_the_limit_loads_and_fk_is_right(write_urdf):
    """900 fixed 1 mm links after tool0: the tip is 0.9 m along tool0's z (composed by hand)."""
    path = write_urdf(_deep_chain(900))
    arm = offsetik.Arm.from_urdf(path, tip="f899")
    short = offsetik.Arm.from_urdf(path, tip="tool0")
    q = np.array([0.3, -0.2, 0.5, 0.1, -0.7, 0.4])
    T0 = short.fk(q)
    expected = T0.copy()
    expected[:3, 3] += 0.9 * T0[:3, 2]
    np.testing.assert_allclose(arm.fk(q), expected, atol=1e-12)


def test_pinocchio_builds_only_the_chain(write_urdf):
    """5,000 links off the side of the arm: loaded by our walk, never built by Pinocchio."""
    text = serial_urdf(SIX)
    side = "".join(f'<link name="s{i}"/><joint name="sj{i}" type="fixed"><parent link="base_link"/>'
                   f'<child link="s{i}"/></joint>' for i in range(5000))
    arm = offsetik.Arm.from_urdf(write_urdf(text.replace("</robot>", side + "</robot>")), tip="tool0")
    assert arm.model.nframes < 40
    assert arm.model.njoints == 7


def test_too_many_links_is_refused(write_urdf):
    links = "".join(f'<link name="l{i}"/>' for i in range(U.MAX_LINKS + 1))
    path = write_urdf(f'<robot name="big">{links}</robot>')
    with pytest.raises(URDFParseError, match=f"{U.MAX_LINKS + 1} links.*MAX_LINKS"):
        offsetik.Arm.from_urdf(path)


# ----------------------------------------------------------------------------- values
def _limit_text(lower, upper) -> str:
    attrs = "".join(f' {k}="{v}"' for k, v in (("lower", lower), ("upper", upper)) if v is not None)
    return f'<limit{attrs} effort="10" velocity="1"/>'


@given(lower=st.one_of(st.none(), st.floats(-3, 0.5)), upper=st.one_of(st.none(), st.floats(-0.5, 3)),
       joint=st.integers(1, 6))
@_SETTINGS
def test_limit_defaults_follow_the_spec_and_pinocchio(write_urdf, lower, upper, joint):
    """A missing bound is 0 (URDF specification); Pinocchio reads the file the same way.
    Before: only upper="1" gave [-pi, pi]; only lower raised a bare TypeError."""
    import pinocchio as pin

    text = _with_joint(serial_urdf(SIX), f"q{joint}", '<limit lower="-2.5" upper="2.5" effort="10" velocity="1"/>',
                       _limit_text(lower, upper))
    path = write_urdf(text, name="limits.urdf")
    lo = 0.0 if lower is None else lower
    hi = 0.0 if upper is None else upper
    if lo > hi:
        _raises(path, f"'q{joint}'", "lower=", "above upper=")
        return
    if lo == hi:
        _raises(path, f"'q{joint}'", "cannot move")
        return
    arm = offsetik.Arm.from_urdf(path)
    ref = pin.buildModelFromUrdf(str(path))
    i = arm.joint_names.index(f"q{joint}")
    jid = ref.getJointId(f"q{joint}")
    assert arm.lower[i] == ref.lowerPositionLimit[ref.joints[jid].idx_q] == lo
    assert arm.upper[i] == ref.upperPositionLimit[ref.joints[jid].idx_q] == hi


def test_upper_only_limit_keeps_ik_inside_the_real_range(write_urdf):
    """The issue's case: <limit upper="1"> on joint 2 means [0, 1]; ik never returns q2 < 0."""
    text = _with_joint(serial_urdf(SIX), "q2", '<limit lower="-2.5" upper="2.5" effort="10" velocity="1"/>',
                       '<limit upper="1" effort="10" velocity="1"/>')
    arm = offsetik.Arm.from_urdf(write_urdf(text))
    assert arm.lower[1] == 0.0 and arm.upper[1] == 1.0
    rng = np.random.default_rng(5)
    for _ in range(5):
        q = rng.uniform(arm.lower, arm.upper)
        r = arm.ik(arm.fk(q))
        assert r.success and 0.0 <= r.q[1] <= 1.0


BAD_VALUES = {
    "origin nan": ('q3', 'xyz="0.35 0 0.02"', 'xyz="0.35 nan 0.02"', ["'q3'", "not finite"]),
    "origin 1e200": ('q3', 'xyz="0.35 0 0.02"', 'xyz="1e200 0 0.02"', ["'q3'", "1e200", "exceeds"]),
    "origin two numbers": ('q3', 'xyz="0.35 0 0.02"', 'xyz="0.35 0"', ["'q3'", "not 3"]),
    "rpy inf": ('q2', 'rpy="1.1 0.2 -0.3"', 'rpy="1.1 inf -0.3"', ["'q2'", "not finite"]),
    "zero axis": ('q4', 'xyz="0 0.6 0.8"', 'xyz="0 0 0"', ["'q4'", "is zero"]),
    "nan axis": ('q4', 'xyz="0 0.6 0.8"', 'xyz="0 nan 0.8"', ["'q4'", "<axis>", "not finite"]),
    "word in a limit": ('q5', 'lower="-2.5"', 'lower="low"', ["'q5'", "'low'", "not a number"]),
    "lower above upper": ('q5', 'lower="-2.5" upper="2.5"', 'lower="2" upper="1"', ["'q5'", "lower=2", "upper=1"]),
    "no limit": ('q1', '<limit lower="-2.5" upper="2.5" effort="10" velocity="1"/>', "", ["'q1'", "no <limit>"]),
    "no effort": ('q1', ' effort="10"', "", ["'q1'", "no effort"]),
    "xacro value": ('q2', 'xyz="0.03 0.05 0.1"', 'xyz="${a} 0 0"', ["xacro", "${a}"]),
    "bad type": ('q6', 'type="revolute"', 'type="hinge"', ["'q6'", "'hinge'"]),
}


@pytest.mark.parametrize("case", BAD_VALUES, ids=list(BAD_VALUES))
def test_bad_value_is_a_named_error(write_urdf, case):
    """Before: a zero axis gave non-orthonormal FK (|RᵀR − I| = 0.24), lower > upper was
    accepted, Pinocchio said only "does not contain a valid URDF model" for the rest."""
    joint, old, new, fragments = BAD_VALUES[case]
    text = _with_joint(serial_urdf(SIX), joint, old, new)
    _raises(write_urdf(text), *fragments)


@given(joint=st.integers(1, 6), field=st.sampled_from(["xyz", "rpy", "axis", "lower", "upper"]),
       bad=st.sampled_from(["nan", "inf", "-inf", "1e200", "x1", "1e400"]))
@_SETTINGS
def test_any_bad_number_anywhere_names_its_joint(write_urdf, joint, field, bad):
    text = serial_urdf(SIX)
    block = re.search(rf'<joint name="q{joint}".*?</joint>', text, re.S).group(0)
    if field in ("xyz", "rpy"):
        new = re.sub(rf'<origin (.*?){field}="(\S+) ', lambda m: f'<origin {m.group(1)}{field}="{bad} ', block)
    elif field == "axis":
        new = re.sub(r'<axis xyz="(\S+) ', f'<axis xyz="{bad} ', block)
    else:
        new = re.sub(rf'{field}="\S+"', f'{field}="{bad}"', block)
    assert new != block
    path = write_urdf(text.replace(block, new), name="bad.urdf")
    with pytest.raises(URDFParseError) as info:
        offsetik.Arm.from_urdf(path)
    assert f"'q{joint}'" in str(info.value)


def test_duplicate_names(write_urdf):
    text = serial_urdf(SIX)
    _raises(write_urdf(text.replace('<link name="link3"/>', '<link name="link3"/><link name="link3"/>')),
            "link name 'link3' is defined twice")
    dup = '<joint name="q2" type="fixed"><parent link="tool0"/><child link="extra"/></joint><link name="extra"/>'
    _raises(write_urdf(text.replace("</robot>", dup + "</robot>"), name="d2.urdf"),
            "joint name 'q2' is defined twice")


def test_unexpanded_xacro_says_how_to_expand(write_urdf):
    text = serial_urdf(SIX).replace('<robot name="serial">',
                                    '<robot name="serial" xmlns:xacro="http://www.ros.org/wiki/xacro">'
                                    '<xacro:property name="a" value="1"/>')
    _raises(write_urdf(text, name="arm.urdf.xacro"), "unexpanded xacro", "xacro:property",
            "xacro arm.urdf.xacro > robot.urdf")


def test_utf16_file_loads_like_utf8(write_urdf, tmp_path):
    """Pinocchio cannot read UTF-16; we hand it the chain we parsed, so it just works."""
    text = serial_urdf(SIX).replace('<?xml version="1.0"?>', '<?xml version="1.0" encoding="UTF-16"?>')
    p16 = tmp_path / "u16.urdf"
    p16.write_bytes(text.encode("utf-16"))
    a16 = offsetik.Arm.from_urdf(p16)
    a8 = offsetik.Arm.from_urdf(write_urdf(serial_urdf(SIX)))
    q = np.array([0.1, 0.2, -0.3, 0.4, 0.5, -0.6])
    np.testing.assert_array_equal(a16.fk(q), a8.fk(q))


def test_fixed_joint_range_both_missing_is_refused(write_urdf):
    text = _with_joint(serial_urdf(SIX), "q3", '<limit lower="-2.5" upper="2.5" effort="10" velocity="1"/>',
                       '<limit effort="10" velocity="1"/>')
    _raises(write_urdf(text), "'q3'", "[0, 0]", "cannot move")


def test_model_values_are_finite_after_load(write_urdf):
    """The largest origin accepted still gives a finite, orthonormal FK."""
    text = _with_joint(serial_urdf(SIX), "q3", 'xyz="0.35 0 0.02"', f'xyz="{U.MAX_LENGTH:g} 0 0.02"')
    arm = offsetik.Arm.from_urdf(write_urdf(text))
    T = arm.fk(np.full(6, 0.3))
    assert np.isfinite(T).all()
    assert np.abs(T[:3, :3].T @ T[:3, :3] - np.eye(3)).max() < 1e-12
    assert math.isfinite(arm.ik(T).position_error)


def test_chain_errors_are_chain_errors(write_urdf):
    with pytest.raises(ChainError):
        offsetik.Arm.from_urdf(write_urdf(serial_urdf(["revolute"] * 5)))


def test_huge_limits_are_refused_on_the_arm_only(write_urdf):
    """±1e16 ("unlimited", as Gazebo models write) on a joint off the chain is fine; on an
    arm joint it is refused, naming it."""
    side = ('<link name="rotor"/><joint name="spin" type="revolute"><parent link="base_link"/>'
            '<child link="rotor"/><axis xyz="0 0 1"/>'
            '<limit lower="-1e16" upper="1e16" effort="1" velocity="1"/></joint>')
    text = serial_urdf(SIX).replace("</robot>", side + "</robot>")
    arm = offsetik.Arm.from_urdf(write_urdf(text), tip="tool0")
    assert "spin" in arm.locked_joints
    text = _with_joint(serial_urdf(SIX), "q2", 'lower="-2.5" upper="2.5"', 'lower="-1e16" upper="1e16"')
    _raises(write_urdf(text, name="h.urdf"), "'q2'", "MAX_ANGLE", "continuous")


def test_every_example_robot_data_urdf_reads_or_says_why():
    """71 real URDFs: all but two parse (one is a xacro wrapper without links; our check is the
    same one as before), none raises anything but URDFParseError."""
    from offsetik.bundled import example_robot_data_dir

    files = sorted((example_robot_data_dir() / "robots").rglob("*.urdf"))
    assert len(files) > 50
    refused = []
    for f in files:
        try:
            U.parse_urdf(f)
        except URDFParseError as exc:
            refused.append((f.name, str(exc)))
    assert [n for n, _ in refused] == ["ur3.urdf"], refused
    assert "defines no links" in refused[0][1]


# ----------------------------------------------------------------------------- geometry builds
_CYL = '<collision><geometry><cylinder radius="0.03" length="0.2"/></geometry></collision>'


def _with_cylinders(text: str, radius: str = "0.03", length: str = "0.2") -> str:
    """``text`` with a collision cylinder on every link of the arm (link1 ... link6)."""
    cyl = _CYL.replace('"0.03"', f'"{radius}"').replace('"0.2"', f'"{length}"')
    for i in range(1, 7):
        text = text.replace(f'<link name="link{i}"/>', f'<link name="link{i}">{cyl}</link>')
    return text


def _side_branch(n: int, geometry_at_end: bool = False) -> str:
    """A 6-joint arm with collision cylinders and a fixed branch ``n`` links deep off its base."""
    links, prev = [], "base_link"
    for i in range(n):
        last = geometry_at_end and i == n - 1
        links.append(f'<link name="s{i}">{_CYL if last else ""}</link><joint name="sj{i}" type="fixed">'
                     f'<parent link="{prev}"/><child link="s{i}"/><origin xyz="0 0 0.001"/></joint>')
        prev = f"s{i}"
    return _with_cylinders(serial_urdf(SIX)).replace("</robot>", "".join(links) + "</robot>")


def test_a_deep_side_branch_never_reaches_pinocchio(write_urdf, tmp_path):
    """A 6-joint arm with a side branch of 5,000 fixed links: before, the first arm.collides,
    ik(scene=), batch --scene, reach --scene and the viewer's model died in Pinocchio's URDF
    reader (SIGSEGV); now the collision and visual models are built from the links that carry
    geometry (checked in a child
    process, which a crash would kill: exit code and answers)."""
    import subprocess
    import sys

    path = write_urdf(_side_branch(5000))
    ref = write_urdf(_with_cylinders(serial_urdf(SIX)), name="ref.urdf")
    scene = tmp_path / "scene.yaml"
    scene.write_text("obstacles:\n  - {name: wall, box: [0.05, 2, 2], pose: {xyz: [0.4, 0, 0.3]}}\n")
    poses = tmp_path / "poses.npy"
    code = f"""
import sys, json, numpy as np, offsetik
from offsetik.cli import main
arm = offsetik.Arm.from_urdf({str(path)!r}, tip="tool0")
ref = offsetik.Arm.from_urdf({str(ref)!r}, tip="tool0")
scene = offsetik.Scene.load({str(scene)!r})
Q = arm.random_q(20, rng=1)
np.save({str(poses)!r}, arm.fk_batch(Q[:5]))
same = [arm.collisions(q, scene) == ref.collisions(q, scene) for q in Q]
r = arm.ik(arm.fk(Q[0]), Q[0], scene=scene)
codes = [main(["batch", {str(path)!r}, "--tip", "tool0", {str(poses)!r}, "--scene", {str(scene)!r},
               "--out", {str(tmp_path / "b.npz")!r}, "--no-progress"]),
         main(["reach", {str(path)!r}, "--tip", "tool0", "--grid", "2", "--scene", {str(scene)!r},
               "--no-progress"])]
from offsetik.viewer import _build_visuals  # what `offsetik view` draws, without a server
model, geom = _build_visuals(arm, None)
ref_model, ref_geom = _build_visuals(ref, None)
print(json.dumps({{"same": same, "pairs": len(arm.collision_model.self_pairs),
                   "ik": bool(r.success) or r.reason.name == "COLLISION", "codes": codes,
                   "view": [model.nq, len(geom.geometryObjects)] == [ref_model.nq, len(ref_geom.geometryObjects)]}}))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    got = __import__("json").loads(out.stdout.strip().splitlines()[-1])
    assert all(got["same"]) and got["pairs"] > 0 and got["ik"] and got["codes"] == [0, 0] and got["view"], got


def test_geometry_beyond_the_depth_limit_is_a_named_error(write_urdf):
    """Collision geometry on a link 5,001 links below the root: a named error within a second."""
    import time

    arm = offsetik.Arm.from_urdf(write_urdf(_side_branch(5000, geometry_at_end=True)), tip="tool0")
    t0 = time.perf_counter()
    with pytest.raises(URDFParseError, match=r"link 's4999' has <collision> geometry and is 5001 links deep.*MAX_DEPTH"):
        arm.collides(np.zeros(6))
    assert time.perf_counter() - t0 < 1.0


@pytest.mark.parametrize("where", ["geometry", "limit", "tabs"])
def test_numbers_with_extra_spaces_load_as_they_read(write_urdf, where):
    """``length="0.2 "`` made urdfdom drop the link's collision geometry silently (no
    self-collision checked), ``velocity="1 "`` failed the chain with Pinocchio's bare
    "does not contain a valid URDF model", tabs in an xyz the same; the values are now written
    for Pinocchio as offsetik read them: the same arm, the same collision model."""
    plain = _with_cylinders(serial_urdf(SIX))
    spaced = {"geometry": _with_cylinders(serial_urdf(SIX), radius=" 0.03 ", length="0.2 "),
              "limit": plain.replace('velocity="1"', 'velocity="1 "').replace('effort="10"', 'effort=" 10"'),
              "tabs": plain.replace('xyz="0.35 0 0.02"', 'xyz="0.35\t0  0.02 "')}[where]
    assert spaced != plain
    a = offsetik.Arm.from_urdf(write_urdf(spaced, name="spaced.urdf"))
    b = offsetik.Arm.from_urdf(write_urdf(plain, name="plain.urdf"))
    assert a.collision_model.self_pairs == b.collision_model.self_pairs != ()
    for q in a.random_q(20, rng=2):
        np.testing.assert_array_equal(a.fk(q), b.fk(q))
        assert a.collisions(q, margin=0.05) == b.collisions(q, margin=0.05)


@pytest.mark.parametrize("bad, match", [
    ('radius="-0.03"', "positive"), ('radius="nan"', "positive"), ('length="1e9"', "at most"),
])
def test_collision_geometry_values_are_checked(write_urdf, bad, match):
    text = _with_cylinders(serial_urdf(SIX)).replace(bad.split("=")[0] + ('="0.03"' if "radius" in bad else '="0.2"'), bad, 1)
    arm = offsetik.Arm.from_urdf(write_urdf(text))
    with pytest.raises(URDFParseError, match=f"link 'link1' <collision> <cylinder.*{match}"):
        arm.collides(np.zeros(6))
