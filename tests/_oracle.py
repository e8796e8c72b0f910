"""An independent kinematics oracle for the solver tests (numpy only).

Nothing here imports offsetik.  It provides

* :class:`Chain`: forward kinematics and the geometric Jacobian of a serial 6R chain,
  vectorised over many configurations, built either from an MDH table (Craig's modified
  DH, ``T_i = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(theta_i) TransZ(d_i)``), from a
  standard DH table, or by reading a URDF file with :mod:`xml.etree` (joint origins with
  ``rpy``, arbitrary axes, fixed joints folded in);
* :func:`all_solutions`: every IK solution of a pose by damped Newton from many random
  starts (vectorised), deduplicated modulo 2*pi: the reference for solution counts;
* URDF writers for the test arms (MDH rows -> URDF, optionally with deliberately awkward
  frames), pose helpers (random rotations, errors), and the joint-space quintic.

Units: metres and radians everywhere.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

TWO_PI = 2.0 * math.pi

# ----------------------------------------------------------------------------- HSR-BR606
#: Table I of the paper as it prints it, millimetres: rows (a_{i-1}, alpha_{i-1}, d_i).  The one
#: HSR table of the tests (conftest.py and every test read it from here).
HSR_ROWS_MM = (
    (0.0, 0.0, 0.0),
    (0.0, math.pi / 2, 96.0),
    (726.0, 0.0, 126.5),
    (0.0, math.pi / 2, 630.5),
    (0.0, -math.pi / 2, 91.0),
    (0.0, math.pi / 2, 122.0),
)
#: ... in metres (each length the double nearest its value: 96 / 1000 is 0.096).
HSR_ROWS = tuple((a / 1000.0, al, d / 1000.0) for a, al, d in HSR_ROWS_MM)
#: The lengths by name, metres.
HSR_D2, HSR_A2, HSR_D3, HSR_D4, HSR_D5, HSR_D6 = (
    HSR_ROWS[1][2], HSR_ROWS[2][0], HSR_ROWS[2][2], HSR_ROWS[3][2], HSR_ROWS[4][2], HSR_ROWS[5][2])
#: Table II (degrees, then radians).
HSR_LOWER_DEG = (-155.0, 2.0, -218.5, -90.0, -96.5, -180.0)
HSR_UPPER_DEG = (155.0, 178.0, 38.5, 90.0, 96.5, 180.0)
HSR_LOWER = np.radians(HSR_LOWER_DEG)
HSR_UPPER = np.radians(HSR_UPPER_DEG)

#: The same arm with the wrist offset removed (d5 = 0): axes 4, 5, 6 meet (Pieper).
HSR_SPHERICAL_ROWS = tuple((a, al, 0.0 if i == 4 else d) for i, (a, al, d) in enumerate(HSR_ROWS))

#: A second offset-wrist geometry (different d2, d3, a2, d4, d5, d6 and a signed d3).
OTHER_ROWS = (
    (0.0, 0.0, 0.0),
    (0.0, math.pi / 2, 0.150),
    (0.600, 0.0, -0.050),
    (0.0, math.pi / 2, 0.520),
    (0.0, -math.pi / 2, 0.135),
    (0.0, math.pi / 2, 0.090),
)
OTHER_LOWER = np.radians([-170.0, -80.0, -200.0, -170.0, -120.0, -180.0])
OTHER_UPPER = np.radians([170.0, 170.0, 60.0, 170.0, 120.0, 180.0])

# ----------------------------------------------------------------------------- UR5
#: UR5 standard DH (a_i, alpha_i, d_i).  The example-robot-data URDF equals
#: RotZ(pi) . FK_DH (checked against yourdfpy in the tests, to ~1e-11: the URDF's pi/2
#: values are rounded to 1.570796325).
UR5_SDH = (
    (0.0, math.pi / 2, 0.089159),
    (-0.425, 0.0, 0.0),
    (-0.39225, 0.0, 0.0),
    (0.0, math.pi / 2, 0.10915),
    (0.0, -math.pi / 2, 0.09465),
    (0.0, 0.0, 0.0823),
)


# ----------------------------------------------------------------------------- small math
def rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


def rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def rpy_matrix(r: float, p: float, y: float) -> np.ndarray:
    """URDF's rpy: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    return rot_z(y) @ rot_y(p) @ rot_x(r)


def rpy_of(R: np.ndarray) -> tuple[float, float, float]:
    """Inverse of :func:`rpy_matrix` (away from pitch = +-pi/2)."""
    p = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    if math.hypot(R[0, 0], R[1, 0]) < 1e-9:  # gimbal lock: put everything in yaw
        return 0.0, p, math.atan2(-R[0, 1], R[1, 1])
    y = math.atan2(R[1, 0], R[0, 0])
    r = math.atan2(R[2, 1], R[2, 2])
    return r, p, y


def homog(R=None, p=None) -> np.ndarray:
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    if p is not None:
        T[:3, 3] = p
    return T


def zyx_pose(A: float, B: float, C: float, X: float, Y: float, Z: float) -> np.ndarray:
    """Eq. (3) of the paper, read as in docs/errata.md item 8: rotation ZYX Euler (A, B, C)."""
    return homog(rot_z(A) @ rot_y(B) @ rot_x(C), (X, Y, Z))


def quat_matrix(qw: float, qx: float, qy: float, qz: float) -> np.ndarray:
    """Rotation matrix of a (not necessarily unit) quaternion."""
    n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    w, x, y, z = qw / n, qx / n, qy / n, qz / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def random_rotation(rng) -> np.ndarray:
    return quat_matrix(*rng.normal(size=4))


def rotation_angle(R: np.ndarray) -> float:
    """Angle of a rotation matrix, accurate near 0 and pi (atan2 of |vee| and trace)."""
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return math.atan2(0.5 * float(np.linalg.norm(v)), c)


def pose_errors(T: np.ndarray, Tt: np.ndarray) -> tuple[float, float]:
    """(position error m, orientation error rad) between two poses."""
    T = np.asarray(T, float)
    Tt = np.asarray(Tt, float)
    return (float(np.linalg.norm(T[:3, 3] - Tt[:3, 3])),
            rotation_angle(T[:3, :3].T @ Tt[:3, :3]))


def wrap(q):
    """Angles into (-pi, pi]."""
    q = np.asarray(q, float)
    return np.pi - np.mod(np.pi - q, TWO_PI)


def angle_diff(a, b):
    """Per-joint difference modulo 2*pi, in [0, pi]."""
    d = np.abs(np.asarray(a, float) - np.asarray(b, float)) % TWO_PI
    return np.minimum(d, TWO_PI - d)


def same_mod_2pi(a, b, tol: float = 1e-6) -> bool:
    return bool(np.all(angle_diff(a, b) < tol))


def in_limits(q, lower, upper, tol: float = 1e-9) -> bool:
    q = np.asarray(q, float)
    return bool(np.all(q >= np.asarray(lower) - tol) and np.all(q <= np.asarray(upper) + tol))


def representable(q, lower, upper, tol: float = 1e-9) -> bool:
    """Whether some q + 2*pi*k (per joint) lies within the limits."""
    for x, lo, hi in zip(np.asarray(q, float), lower, upper):
        k = math.ceil((lo - tol - x) / TWO_PI)
        if x + k * TWO_PI > hi + tol:
            return False
    return True


def quintic(qa, qb, n: int) -> np.ndarray:
    """n points of the rest-to-rest quintic from qa to qb (zero end velocity and
    acceleration): s(t) = 10 t^3 - 15 t^4 + 6 t^5, t in [0, 1]."""
    t = np.linspace(0.0, 1.0, n)
    s = 10 * t**3 - 15 * t**4 + 6 * t**5
    qa, qb = np.asarray(qa, float), np.asarray(qb, float)
    return qa + np.outer(s, qb - qa)


# ----------------------------------------------------------------------------- chains
def _rodrigues(axis: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Rotations about the unit ``axis`` by each angle of ``theta`` (N,): (N, 3, 3)."""
    x, y, z = axis
    K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    c = np.cos(theta)[:, None, None]
    s = np.sin(theta)[:, None, None]
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


@dataclass
class Chain:
    """A serial chain ``base . prod_i (pre_i . Rot(axis_i, q_i)) . tool``.

    Attributes
    ----------
    pre : list of (4, 4) arrays
        Constant transform before each joint (parent frame -> joint frame).
    axes : list of (3,) arrays
        Unit joint axes in their joint frames.
    tool : (4, 4) array
        Constant transform after the last joint.
    lower, upper : (6,) arrays
        Joint limits (radians).
    """

    pre: list
    axes: list
    tool: np.ndarray = field(default_factory=lambda: np.eye(4))
    lower: np.ndarray = field(default_factory=lambda: np.full(6, -math.pi))
    upper: np.ndarray = field(default_factory=lambda: np.full(6, math.pi))
    names: tuple = ()

    # -------------------------------------------------------------- builders
    @classmethod
    def from_mdh(cls, rows, lower=None, upper=None, base=None, tool=None) -> Chain:
        pre = []
        for a, alpha, d in rows:
            # RotX(alpha) TransX(a) RotZ(theta) TransZ(d) = [RotX(alpha) TransX(a) TransZ(d)] RotZ(theta)
            T = homog(rot_x(alpha)) @ homog(p=(a, 0, 0)) @ homog(p=(0, 0, d))
            pre.append(T)
        if base is not None:
            pre[0] = np.asarray(base, float) @ pre[0]
        return cls(pre, [np.array([0.0, 0, 1])] * len(rows),
                   np.eye(4) if tool is None else np.asarray(tool, float),
                   np.full(len(rows), -math.pi) if lower is None else np.asarray(lower, float),
                   np.full(len(rows), math.pi) if upper is None else np.asarray(upper, float))

    @classmethod
    def from_sdh(cls, rows, base=None, tool=None, lower=None, upper=None) -> Chain:
        # RotZ(theta) TransZ(d) TransX(a) RotX(alpha): the constant part follows the joint,
        # so it becomes the next joint's ``pre`` (and the tool's, for the last row).
        pre = [np.eye(4) if base is None else np.asarray(base, float)]
        for a, alpha, d in rows:
            pre.append(homog(p=(0, 0, d)) @ homog(p=(a, 0, 0)) @ homog(rot_x(alpha)))
        tl = pre.pop()
        if tool is not None:
            tl = tl @ np.asarray(tool, float)
        return cls(pre, [np.array([0.0, 0, 1])] * len(rows), tl,
                   np.full(len(rows), -math.pi) if lower is None else np.asarray(lower, float),
                   np.full(len(rows), math.pi) if upper is None else np.asarray(upper, float))

    @classmethod
    def from_urdf(cls, path, tip: str = "tool0", base: str | None = None) -> Chain:
        """Read the chain base -> tip of a URDF (revolute/continuous joints move)."""
        root = ET.parse(str(path)).getroot()
        joints = {}
        for j in root.findall("joint"):
            child = j.find("child").get("link")
            joints[child] = j
        chain = []
        link = tip
        while link in joints and link != base:
            j = joints[link]
            chain.append(j)
            link = j.find("parent").get("link")
        chain.reverse()
        pre, axes, lower, upper, names = [], [], [], [], []
        T = np.eye(4)
        for j in chain:
            o = j.find("origin")
            xyz = [float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()]
            rpy = [float(v) for v in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
            T = T @ homog(rpy_matrix(*rpy), xyz)
            kind = j.get("type")
            if kind == "fixed":
                continue
            if kind not in ("revolute", "continuous"):
                raise ValueError(f"joint {j.get('name')} is {kind}")
            ax = j.find("axis")
            a = np.array([float(v) for v in (ax.get("xyz") if ax is not None else "1 0 0").split()])
            axes.append(a / np.linalg.norm(a))
            pre.append(T)
            T = np.eye(4)
            lim = j.find("limit")
            if kind == "continuous" or lim is None:
                lower.append(-math.pi)
                upper.append(math.pi)
            else:
                lower.append(float(lim.get("lower")))
                upper.append(float(lim.get("upper")))
            names.append(j.get("name"))
        return cls(pre, axes, T, np.array(lower), np.array(upper), tuple(names))

    # -------------------------------------------------------------- kinematics
    def frames(self, q):
        """Joint frames (after each joint's rotation) and the tool pose, batched.

        Returns (list of (N, 4, 4) joint frames, (N, 4, 4) tool poses)."""
        q = np.atleast_2d(np.asarray(q, float))
        N = q.shape[0]
        T = np.broadcast_to(np.eye(4), (N, 4, 4)).copy()
        out = []
        for i, (P, a) in enumerate(zip(self.pre, self.axes)):
            T = T @ P
            Rq = np.zeros((N, 4, 4))
            Rq[:, :3, :3] = _rodrigues(a, q[:, i])
            Rq[:, 3, 3] = 1.0
            T = T @ Rq
            out.append(T)
        return out, T @ self.tool

    def fk(self, q) -> np.ndarray:
        """Tool pose (4, 4) for one q, or (N, 4, 4) for an (N, 6) array."""
        q = np.asarray(q, float)
        _, T = self.frames(q)
        return T[0] if q.ndim == 1 else T

    def jacobian(self, q):
        """Geometric Jacobian (N, 6, 6), base frame at the tool origin, linear rows first.
        Also returns the tool poses (N, 4, 4)."""
        frames, Tt = self.frames(q)
        p = Tt[:, :3, 3]
        N = p.shape[0]
        J = np.zeros((N, 6, len(self.axes)))
        for i, (F, a) in enumerate(zip(frames, self.axes)):
            z = F[:, :3, :3] @ a
            J[:, :3, i] = np.cross(z, p - F[:, :3, 3])
            J[:, 3:, i] = z
        return J, Tt

    def errors(self, q, T) -> tuple[float, float]:
        return pose_errors(self.fk(q), T)

    def locked(self, index: int, value: float) -> Chain:
        """The chain with joint ``index`` (0-based) fixed at ``value`` (radians): its rotation
        folded into the next joint's ``pre`` (or the tool)."""
        R = homog(_rodrigues(self.axes[index], np.array([value]))[0])
        fold = self.pre[index] @ R
        pre = list(self.pre[:index]) + list(self.pre[index + 1:])
        tool = self.tool
        if index + 1 < len(self.pre):
            pre[index] = fold @ self.pre[index + 1]
        else:
            tool = fold @ self.tool
        keep = [i for i in range(len(self.axes)) if i != index]
        return Chain(pre, [self.axes[i] for i in keep], tool, self.lower[keep], self.upper[keep],
                     tuple(self.names[i] for i in keep) if self.names else ())


# ----------------------------------------------------------------------------- oracle
def _orientation_error(R: np.ndarray, Rt: np.ndarray) -> np.ndarray:
    """World-frame rotation vector of Rt R^T (batched), robust near pi."""
    E = Rt @ np.swapaxes(R, 1, 2)
    v = np.stack([E[:, 2, 1] - E[:, 1, 2], E[:, 0, 2] - E[:, 2, 0], E[:, 1, 0] - E[:, 0, 1]], 1)
    s = 0.5 * np.linalg.norm(v, axis=1)
    c = 0.5 * (E[:, 0, 0] + E[:, 1, 1] + E[:, 2, 2] - 1.0)
    ang = np.arctan2(s, c)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.where(s > 1e-12, ang / (2.0 * np.maximum(s, 1e-300)), 0.5)
    out = v * k[:, None]
    # near pi the vee part vanishes: push along any axis so Newton leaves the saddle
    flip = (s < 1e-6) & (c < 0)
    if flip.any():
        out[flip] = np.array([0.3, 0.2, 0.1])
    return out


def newton_batch(chain: Chain, q0: np.ndarray, T: np.ndarray, iters: int = 60,
                 max_step: float = 0.4, damping: float = 1e-2):
    """Damped Newton from every row of q0 towards pose T.  Returns (q, pos err, rot err)."""
    q = np.array(q0, float)
    pt = T[:3, 3]
    Rt = T[:3, :3]
    N = q.shape[0]
    eye = np.eye(6)
    for _ in range(iters):
        J, Tc = chain.jacobian(q)
        dp = pt - Tc[:, :3, 3]
        dw = _orientation_error(Tc[:, :3, :3], np.broadcast_to(Rt, (N, 3, 3)))
        e = np.concatenate([dp, dw], 1)
        # Levenberg-Marquardt damping that vanishes with the error (Yamashita-Fukushima:
        # lambda = |e|^2), so convergence stays quadratic at near-singular solutions
        lam = np.clip(np.einsum("ni,ni->n", e, e), max(damping * 1e-8, 1e-14), damping)
        JJt = J @ np.swapaxes(J, 1, 2) + lam[:, None, None] * eye
        dq = np.einsum("nji,nj->ni", J, np.linalg.solve(JJt, e[:, :, None])[:, :, 0])
        m = np.max(np.abs(dq), axis=1)
        dq *= np.minimum(1.0, max_step / np.maximum(m, 1e-300))[:, None]
        q += dq
    J, Tc = chain.jacobian(q)
    perr = np.linalg.norm(pt - Tc[:, :3, 3], axis=1)
    rerr = np.linalg.norm(_orientation_error(Tc[:, :3, :3], np.broadcast_to(Rt, (N, 3, 3))), axis=1)
    return q, perr, rerr


def dedup(qs, tol: float = 1e-6) -> list[np.ndarray]:
    out: list[np.ndarray] = []
    for q in qs:
        if not any(same_mod_2pi(q, r, tol) for r in out):
            out.append(np.asarray(q, float))
    return out


def all_solutions(chain: Chain, T: np.ndarray, n_starts: int = 600, rng=None,
                  tol: float = 1e-10, extra_starts=None) -> list[np.ndarray]:
    """Every solution of pose T found by damped Newton from ``n_starts`` uniform random
    starts in [-pi, pi]^6; wrapped into (-pi, pi], deduplicated modulo 2*pi (1e-6 rad).
    Limits are not applied (use :func:`representable`)."""
    rng = np.random.default_rng(rng)
    q0 = rng.uniform(-math.pi, math.pi, size=(n_starts, len(chain.axes)))
    if extra_starts is not None:
        q0 = np.vstack([q0, np.atleast_2d(extra_starts)])
    q, pe, re = newton_batch(chain, q0, T)
    ok = (pe < 1e-6) & (re < 1e-6)
    if ok.any():  # polish the near-converged ones with small undamped-ish steps
        q2, pe2, re2 = newton_batch(chain, q[ok], T, iters=8, damping=1e-14)
        good = (pe2 + re2) < tol
        sols = wrap(q2[good])
    else:
        sols = np.zeros((0, len(chain.axes)))
    # order by a stable key before dedup so the representative is deterministic
    return dedup(sols)


def in_limit_solutions(chain: Chain, T, **kw) -> list[np.ndarray]:
    """Solutions of :func:`all_solutions` that have a 2*pi-equivalent within the limits."""
    return [q for q in all_solutions(chain, T, **kw)
            if representable(q, chain.lower, chain.upper)]


# ----------------------------------------------------------------------------- URDF writers
def _fmt(x: float) -> str:
    r = round(float(x), 15)
    if r == 0:
        return "0"
    return str(int(r)) if r == int(r) else repr(r)


def _xyz(v) -> str:
    return " ".join(_fmt(x) for x in v)


def chain_urdf(chain: Chain, name: str = "test_arm", base_fixed: np.ndarray | None = None,
               limits: bool = True, continuous: bool = False) -> str:
    """URDF text of a :class:`Chain`: ``[world ->] base_link -> link1..link6 -> tool0``.

    ``base_fixed`` adds a fixed ``world -> base_link`` joint (the chain's ``pre[0]`` stays
    the first joint's origin).  ``continuous`` writes continuous joints (limits +-pi)."""
    n = len(chain.axes)
    lines = ['<?xml version="1.0"?>', f'<robot name="{name}">']
    links = ["base_link"] + [f"link{i}" for i in range(1, n + 1)] + ["tool0"]
    if base_fixed is not None:
        links = ["world"] + links
    for ln in links:
        lines.append(f'  <link name="{ln}"/>')

    def origin(T):
        assert np.allclose(rpy_matrix(*rpy_of(T[:3, :3])), T[:3, :3], atol=1e-13)
        return f'<origin xyz="{_xyz(T[:3, 3])}" rpy="{_xyz(rpy_of(T[:3, :3]))}"/>'

    if base_fixed is not None:
        lines.append('  <joint name="world_joint" type="fixed"><parent link="world"/>'
                     f'<child link="base_link"/>{origin(base_fixed)}</joint>')
    prev = "base_link"
    for i in range(n):
        kind = "continuous" if continuous else "revolute"
        lim = "" if continuous else (
            f'<limit lower="{_fmt(chain.lower[i])}" upper="{_fmt(chain.upper[i])}" '
            'effort="10" velocity="1"/>'
        )
        lines.append(
            f'  <joint name="joint{i + 1}" type="{kind}"><parent link="{prev}"/>'
            f'<child link="link{i + 1}"/>{origin(chain.pre[i])}'
            f'<axis xyz="{_xyz(chain.axes[i])}"/>{lim}</joint>'
        )
        prev = f"link{i + 1}"
    lines.append(f'  <joint name="tool0_joint" type="fixed"><parent link="{prev}"/>'
                 f'<child link="tool0"/>{origin(chain.tool)}</joint>')
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def reframe(chain: Chain, rotations) -> Chain:
    """The same mechanism with every link frame i rotated by ``rotations[i]`` (3x3).

    Link frame G_i = F_i C_i.  Then G_i = G_{i-1} [C_{i-1}^T pre_i C_i] Rot(C_i^T a_i, q_i),
    so joint angles are unchanged and the tool pose is unchanged (tool' = C_6^T tool)."""
    Cs = [homog(np.asarray(C, float)) for C in rotations]
    pre, axes = [], []
    prev = np.eye(4)
    for P, a, C in zip(chain.pre, chain.axes, Cs):
        pre.append(np.linalg.inv(prev) @ P @ C)
        axes.append(C[:3, :3].T @ a)
        prev = C
    tool = np.linalg.inv(prev) @ chain.tool
    return Chain(pre, axes, tool, chain.lower.copy(), chain.upper.copy())


def odd_hsr_chain() -> tuple[Chain, np.ndarray]:
    """HSR-BR606 geometry written with awkward frames.

    Returns (chain whose ``pre[0]`` includes the base offset, the base offset itself).
    Link frames are rotated (rpy on every origin); joint 2's axis is ``0 -1 0``, joint 4's
    ``1 0 0``, others oblique; a base offset with rpy and a tool offset with rpy.
    """
    base = homog(rpy_matrix(0.1, -0.2, 0.7), (0.3, -0.2, 0.5))
    tool = homog(rpy_matrix(0.5, -0.3, 1.1), (0.01, 0.02, 0.15))
    core = Chain.from_mdh(HSR_ROWS, HSR_LOWER, HSR_UPPER, tool=tool)
    rots = [
        rpy_matrix(0.0, 0.0, 0.3),        # axis stays z, frame yawed
        rot_x(-math.pi / 2),              # C^T z = (0, -1, 0): axis "0 -1 0"
        rpy_matrix(0.4, -0.7, 0.2),       # oblique axis
        rot_y(math.pi / 2),               # C^T z = (-1, 0, 0)
        rpy_matrix(-0.3, 0.2, 1.1),       # oblique
        rpy_matrix(0.6, 0.5, -0.4),       # oblique
    ]
    odd = reframe(core, rots)
    return odd, base


def odd_hsr_urdf() -> tuple[str, Chain]:
    """URDF text of :func:`odd_hsr_chain` (root ``world``) and the full chain (world frame)."""
    odd, base = odd_hsr_chain()
    text = chain_urdf(odd, name="odd_hsr", base_fixed=base)
    full = Chain([base @ odd.pre[0]] + odd.pre[1:], odd.axes, odd.tool, odd.lower, odd.upper)
    return text, full


def write(path: Path, text: str) -> Path:
    path = Path(path)
    path.write_text(text)
    return path
