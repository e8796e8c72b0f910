"""Shared helpers and fixtures for offsetik's tests.

Everything here is an *independent* reference: the DH forward kinematics, the SO(3) log
map and the finite-difference Jacobian are written from their textbook definitions with
numpy only, so a test that compares offsetik against them compares two different
computations.
"""

from __future__ import annotations

import math
import socket
from pathlib import Path

import numpy as np
import pytest

import offsetik

TESTS = Path(__file__).resolve().parent
REPO = TESTS.parent
MODELS = TESTS / "models"
ROBOTS = REPO / "robots"
ODD_FRAMES_URDF = MODELS / "odd_frames.urdf"

# ----------------------------------------------------------------------------- HSR-BR606
# Table I and Table II of the paper, typed once in _oracle.py (independently of
# robots/hsr_br606.yaml): MDH rows (a_{i-1}, alpha_{i-1}, d_i) in millimetres and metres,
# the limits in degrees.
from _oracle import HSR_LOWER_DEG, HSR_UPPER_DEG  # noqa: E402,F401
from _oracle import HSR_ROWS as HSR_MDH_M  # noqa: E402
from _oracle import HSR_ROWS_MM as HSR_MDH_MM  # noqa: E402,F401


# ----------------------------------------------------------------------------- transforms
def mdh_link(a: float, alpha: float, d: float, theta: float) -> np.ndarray:
    """Craig's modified DH link transform RotX(alpha) TransX(a) RotZ(theta) TransZ(d)."""
    c, s = math.cos(theta), math.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    return np.array(
        [
            [c, -s, 0.0, a],
            [s * ca, c * ca, -sa, -sa * d],
            [s * sa, c * sa, ca, ca * d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def mdh_frames(rows, q) -> list[np.ndarray]:
    """Poses of MDH frames 1..n in frame 0 (``rows`` are (a_{i-1}, alpha_{i-1}, d_i))."""
    T = np.eye(4)
    out = []
    for (a, alpha, d), th in zip(rows, q, strict=True):
        T = T @ mdh_link(a, alpha, d, th)
        out.append(T)
    return out


def mdh_fk(rows, q) -> np.ndarray:
    """Pose of the last MDH frame in frame 0."""
    return mdh_frames(rows, q)[-1]


def sdh_link(a: float, alpha: float, d: float, theta: float) -> np.ndarray:
    """Standard DH link transform RotZ(theta) TransZ(d) TransX(a) RotX(alpha)."""
    c, s = math.cos(theta), math.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    return np.array(
        [
            [c, -s * ca, s * sa, a * c],
            [s, c * ca, -c * sa, a * s],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def sdh_fk(rows, q) -> np.ndarray:
    """Pose of the last standard-DH frame (``rows`` are (a_i, alpha_i, d_i))."""
    T = np.eye(4)
    for (a, alpha, d), th in zip(rows, q, strict=True):
        T = T @ sdh_link(a, alpha, d, th)
    return T


def so3_log(R: np.ndarray) -> np.ndarray:
    """Rotation vector w with exp([w]) = R (angle in [0, pi))."""
    cos_angle = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    angle = math.acos(cos_angle)
    vee = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < 1e-6:
        # sin(angle)/angle = 1 - angle^2/6 + ...
        return 0.5 * vee * (1.0 + angle * angle / 6.0)
    if math.pi - angle < 1e-6:  # pragma: no cover - the tests never get near pi
        raise ValueError("so3_log is not accurate near pi")
    return angle / (2.0 * math.sin(angle)) * vee


def rotation_angle(R1: np.ndarray, R2: np.ndarray) -> float:
    """Angle (rad) of the rotation R1^T R2, accurate for tiny angles."""
    return float(np.linalg.norm(so3_log(R1.T @ R2)))


def assert_transforms_close(T_actual, T_expected, pos_tol: float = 1e-12, rot_tol: float = 1e-12,
                            what: str = "") -> None:
    """Assert two 4x4 poses agree: position within ``pos_tol`` metres, rotation within
    ``rot_tol`` (largest entry of R_actual - R_expected, which for small errors is the
    rotation angle in radians) and both are proper homogeneous transforms."""
    A = np.asarray(T_actual, dtype=float)
    E = np.asarray(T_expected, dtype=float)
    assert A.shape == (4, 4), f"{what}: actual has shape {A.shape}"
    assert E.shape == (4, 4), f"{what}: expected has shape {E.shape}"
    np.testing.assert_array_equal(A[3], [0.0, 0.0, 0.0, 1.0], err_msg=f"{what}: bottom row")
    dp = float(np.max(np.abs(A[:3, 3] - E[:3, 3])))
    dr = float(np.max(np.abs(A[:3, :3] - E[:3, :3])))
    assert dp < pos_tol, f"{what}: position differs by {dp:.3e} m (tol {pos_tol:.1e})"
    assert dr < rot_tol, f"{what}: rotation differs by {dr:.3e} (tol {rot_tol:.1e})"


def fd_jacobian(fk, q, h: float = 1e-6) -> np.ndarray:
    """Central finite-difference geometric Jacobian of ``fk`` (linear part first).

    Linear rows: derivative of the tip position.  Angular rows: log(R(q+h e_i) R(q-h e_i)^T)
    / 2h, i.e. the angular velocity in the base frame.
    """
    q = np.asarray(q, dtype=float)
    J = np.zeros((6, q.size))
    for i in range(q.size):
        e = np.zeros(q.size)
        e[i] = h
        Tp, Tm = fk(q + e), fk(q - e)
        J[:3, i] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        J[3:, i] = so3_log(Tp[:3, :3] @ Tm[:3, :3].T) / (2 * h)
    return J


def yourdfpy_fk(urdf_path, cfg: dict, tip: str, base: str) -> np.ndarray:
    """FK by yourdfpy (a separate URDF implementation) of ``tip`` in ``base``."""
    robot = load_yourdfpy(urdf_path)
    robot.update_cfg(cfg)
    return np.asarray(robot.get_transform(tip, base))


_YOURDFPY_CACHE: dict = {}


def load_yourdfpy(urdf_path):
    """yourdfpy model of a URDF (scene graph built, no meshes), cached per path."""
    import yourdfpy

    key = str(Path(urdf_path).resolve())
    if key not in _YOURDFPY_CACHE:
        _YOURDFPY_CACHE[key] = yourdfpy.URDF.load(
            key, build_scene_graph=True, load_meshes=False, load_collision_meshes=False
        )
    return _YOURDFPY_CACHE[key]


# ----------------------------------------------------------------------------- URDF builder
def _joint_xml(name, kind, parent, child, xyz, rpy, axis="0 0 1", limit=True, extra=""):
    lim = (
        '<limit lower="-2.5" upper="2.5" effort="10" velocity="1"/>'
        if limit and kind in ("revolute", "prismatic")
        else ""
    )
    ax = f'<axis xyz="{axis}"/>' if kind != "fixed" else ""
    return (
        f'  <joint name="{name}" type="{kind}">\n'
        f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
        f'    <origin xyz="{xyz}" rpy="{rpy}"/>\n    {ax}{lim}{extra}\n  </joint>\n'
    )


#: origins and axes used by :func:`serial_urdf`, cycled: deliberately not DH-like.
_FRAMES = (
    ("0 0 0.12", "0 0 0.2", "0 0 1"),
    ("0.03 0.05 0.1", "1.1 0.2 -0.3", "0 -1 0"),
    ("0.35 0 0.02", "0 0.4 0", "1 0 0"),
    ("0.28 0.01 0", "0.2 0 0.1", "0 0.6 0.8"),
    ("0 0.07 0.09", "-1.3 0.1 0", "0 0 -1"),
    ("0 0 0.08", "0.3 0.2 0.1", "0 1 0"),
    ("0.05 0 0.06", "0 -0.5 0.2", "1 0 0"),
)


def serial_urdf(kinds, name: str = "serial", tool_xyz: str = "0.01 0.02 0.1",
                tool_rpy: str = "0.4 -0.2 0.9") -> str:
    """URDF text of a serial chain ``base_link -> link1 ... linkN -> tool0``.

    ``kinds`` lists the joint types (``"revolute"``, ``"continuous"``, ``"prismatic"``,
    ``"fixed"``, ...); joint *i* is named ``q{i}``.  Origins have rpy and the axes vary.
    """
    links = ["base_link"] + [f"link{i}" for i in range(1, len(kinds) + 1)] + ["tool0"]
    xml = [f'<?xml version="1.0"?>\n<robot name="{name}">\n']
    xml += [f'  <link name="{ln}"/>\n' for ln in links]
    for i, kind in enumerate(kinds):
        xyz, rpy, axis = _FRAMES[i % len(_FRAMES)]
        xml.append(_joint_xml(f"q{i + 1}", kind, links[i], links[i + 1], xyz, rpy, axis))
    xml.append(_joint_xml("tool0_joint", "fixed", links[-2], "tool0", tool_xyz, tool_rpy))
    xml.append("</robot>\n")
    return "".join(xml)


@pytest.fixture
def write_urdf(tmp_path):
    """Write URDF text to a file in ``tmp_path`` and return its path."""

    def _write(text: str, name: str = "robot.urdf") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path

    return _write


# ----------------------------------------------------------------------------- arms
@pytest.fixture(scope="session")
def hsr():
    """The bundled HSR-BR606 (generated from its MDH table)."""
    return offsetik.load("hsr_br606")


@pytest.fixture(scope="session")
def ur5():
    """UR5 from example-robot-data."""
    return offsetik.load("ur5")


@pytest.fixture(scope="session")
def odd_arm():
    """The odd-frames test arm of tests/models/odd_frames.urdf (base: its root ``world``)."""
    return offsetik.Arm.from_urdf(ODD_FRAMES_URDF)


@pytest.fixture
def rng():
    """A seeded random generator (each test gets the same stream)."""
    return np.random.default_rng(20240606)


# ----------------------------------------------------------------------------- viewer
def free_port() -> int:
    """A TCP port free on localhost now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def server():
    """A meshcat server of the module's own, on free ports, stopped afterwards."""
    import offsetik.viewer as viewer_mod

    srv = viewer_mod.start_server(zmq_port=free_port(), web_port=free_port(), timeout=20)
    try:
        yield srv
    finally:
        srv.stop()


def offset_hsr_urdf(directory) -> Path:
    """The HSR-BR606 under a new root link ``world``, joined to ``base_link`` by a fixed
    joint with an offset and a rotation."""
    text = (ROBOTS / "hsr_br606.urdf").read_text()
    head = '<robot name="hsr_br606">'
    assert head in text
    extra = (
        '\n  <link name="world"/>\n'
        '  <joint name="world_to_base" type="fixed">\n'
        '    <parent link="world"/>\n    <child link="base_link"/>\n'
        '    <origin xyz="0.4 -0.3 0.2" rpy="0.2 -0.1 0.8"/>\n  </joint>\n'
    )
    path = Path(directory) / "hsr_offset_root.urdf"
    path.write_text(text.replace(head, head + extra, 1))
    return path


@pytest.fixture
def python_handles_sigint():
    """Python's own SIGINT handler for the test, the old one restored after.  A process
    started in the background by a non-interactive shell inherits SIGINT ignored, and Python
    then installs no handler, so no Ctrl-C could reach it (a detached ``.ci/run``): the tests
    that send one need the handler whatever the process was started with."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
