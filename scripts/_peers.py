"""Solver adapters for ``scripts/bench.py``: offsetik's entries and the peer libraries.

Every adapter is an :class:`Entry`.  The benchmark asks it, for one pose and one mode, for a
callable and its arguments (:meth:`Entry.bind`, not timed), times only ``fn(*args)`` — the
library call — and then converts the raw answer to joint vectors (:meth:`Entry.extract`,
not timed).  Peers are imported lazily in :meth:`Entry.setup`; one that is not installed or
does not run raises :class:`Unavailable` with the reason, and the benchmark lists it instead
of crashing.

Kinds of entry:

``one``
    one solution per call; modes ``cold`` (no guess) and/or ``warm`` (a guess).
``all``
    every solution per call (mode ``all``).
``path``
    a whole trajectory per call (mode ``path``).
``batch``
    many poses per call (offsetik's batch API: modes ``cold``, ``warm``, ``fast``, ``all``;
    EAIK's ``IK_batched``: ``all``).

Each entry is built for one arm (a ``Context`` of ``scripts/bench.py``: the HSR-BR606, the
UR5 or the FANUC CRX-10iA) and lists the arms it applies to (:attr:`Entry.arms`); the
HSR-BR606's Robotics Toolbox, TRAC-IK, Pinocchio, ikpy and ssik adapters are written for its
MDH table and URDF only.  The subproblem and DH peers (EAIK, ik-geo, py-ikgeo-kinematics,
ikdh) are built from the arm's joint lines at q = 0, and a set-up check solves a few probe
poses: a peer that knows no method for the arm, or whose answers do not reproduce the
probes, is :class:`Unavailable` for that arm with the reason.

Units: metres and radians everywhere (peers that use other units are converted in ``bind``
and ``extract``, outside the timed call).
"""

from __future__ import annotations

import functools
import math
import os
import warnings

import numpy as np

#: The HSR-BR606's Craig modified-DH table: rows (a_{i-1}, alpha_{i-1}, d_i), metres/radians.
MDH = (
    (0.0, 0.0, 0.0),
    (0.0, math.pi / 2, 0.096),
    (0.726, 0.0, 0.1265),
    (0.0, math.pi / 2, 0.6305),
    (0.0, -math.pi / 2, 0.091),
    (0.0, math.pi / 2, 0.122),
)
LOWER_DEG = (-155.0, 2.0, -218.5, -90.0, -96.5, -180.0)
UPPER_DEG = (155.0, 178.0, 38.5, 90.0, 96.5, 180.0)
LOWER = np.radians(LOWER_DEG)
UPPER = np.radians(UPPER_DEG)

#: The plain Pinocchio CLIK loop (Pinocchio's documented inverse-kinematics example).
PIN_EPS = 1e-10
PIN_IT_MAX = 1000
PIN_DT = 1e-1
PIN_DAMP = 1e-12

#: TRAC-IK settings.
TRACIK_TIMEOUT = 0.005
TRACIK_EPS = 1e-7

#: Tolerance passed to Robotics Toolbox (its E = ½ eᵀ W e).
RTB_TOL = 1e-14


class Unavailable(Exception):
    """A peer that cannot be installed, imported or built for this arm; the text says why."""


def _version(dist: str) -> str:
    import importlib.metadata as md

    try:
        return md.version(dist)
    except md.PackageNotFoundError:
        return "not installed"


#: The arms of the benchmark (:attr:`Context.key`).
ALL_ARMS = ("hsr", "ur5", "crx")


# ============================================================================ numpy kinematics
def mdh_link(a: float, alpha: float, d: float, theta: float) -> np.ndarray:
    """Craig's link transform RotX(alpha) TransX(a) RotZ(theta) TransZ(d)."""
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array([
        [ct, -st, 0.0, a],
        [st * ca, ct * ca, -sa, -sa * d],
        [st * sa, ct * sa, ca, ca * d],
        [0.0, 0.0, 0.0, 1.0],
    ])


def mdh_fk(q) -> np.ndarray:
    """Pose of the HSR-BR606's tool (4, 4) by the MDH table, independent of every library."""
    T = np.eye(4)
    for (a, alpha, d), th in zip(MDH, q):
        T = T @ mdh_link(a, alpha, d, float(th))
    return T


def mdh_fk_batch(Q: np.ndarray) -> np.ndarray:
    """:func:`mdh_fk` for an (M, 6) array of joint vectors: (M, 4, 4)."""
    Q = np.asarray(Q, dtype=float).reshape(-1, 6)
    m = len(Q)
    T = np.broadcast_to(np.eye(4), (m, 4, 4)).copy()
    for i, (a, alpha, d) in enumerate(MDH):
        ct, st = np.cos(Q[:, i]), np.sin(Q[:, i])
        ca, sa = math.cos(alpha), math.sin(alpha)
        A = np.zeros((m, 4, 4))
        A[:, 0, 0] = ct
        A[:, 0, 1] = -st
        A[:, 0, 3] = a
        A[:, 1, 0] = st * ca
        A[:, 1, 1] = ct * ca
        A[:, 1, 2] = -sa
        A[:, 1, 3] = -sa * d
        A[:, 2, 0] = st * sa
        A[:, 2, 1] = ct * sa
        A[:, 2, 2] = ca
        A[:, 2, 3] = ca * d
        A[:, 3, 3] = 1.0
        T = T @ A
    return T


def zero_axes():
    """Joint axes (6, 3), points on them (6, 3) and the tool pose at q = 0, by the MDH table."""
    T = np.eye(4)
    axes, points = [], []
    for a, alpha, d in MDH:
        T = T @ mdh_link(a, alpha, d, 0.0)
        axes.append(T[:3, 2].copy())
        points.append(T[:3, 3].copy())
    return np.array(axes), np.array(points), T


def pose_errors(T_target: np.ndarray, T: np.ndarray):
    """Position error (m) and orientation error (rad) of poses T (..., 4, 4) against targets."""
    dp = np.linalg.norm(T[..., :3, 3] - T_target[..., :3, 3], axis=-1)
    R = np.swapaxes(T_target[..., :3, :3], -1, -2) @ T[..., :3, :3]
    s = 0.5 * np.sqrt((R[..., 2, 1] - R[..., 1, 2]) ** 2 + (R[..., 0, 2] - R[..., 2, 0]) ** 2
                      + (R[..., 1, 0] - R[..., 0, 1]) ** 2)
    c = 0.5 * (R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2] - 1.0)
    return dp, np.arctan2(s, c)


def rot_to_quat_xyzw(R: np.ndarray) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, w) of a rotation matrix (Shepperd's method)."""
    t = R[0, 0] + R[1, 1] + R[2, 2]
    if t > 0.0:
        s = 2.0 * math.sqrt(t + 1.0)
        return ((R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, 0.25 * s)
    if R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        return (0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s, (R[2, 1] - R[1, 2]) / s)
    if R[1, 1] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        return ((R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s, (R[0, 2] - R[2, 0]) / s)
    s = 2.0 * math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
    return ((R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s, (R[1, 0] - R[0, 1]) / s)


# ============================================================================ entries
class Entry:
    """One row family of the benchmark: a solver and the modes it runs in.

    Attributes
    ----------
    key : str
        Short name used by ``--peers`` (offsetik's entries have keys starting ``offsetik``).
    label : str
        Row label in the tables.
    library : str
        Distribution name, for the version column.
    kind : {"one", "all", "path", "batch"}
    modes : tuple of str
    max_n : int or None
        Slow peers run on at most this many poses of a workload (evenly spaced).
    ours : bool
        One of offsetik's own entries (the reference of the ratio column).
    """

    key = ""
    label = ""
    library = ""
    kind = "one"
    modes: tuple[str, ...] = ("cold", "warm")
    max_n: int | None = None
    ours = False
    note = ""
    #: Row labels that differ by mode.
    mode_labels: dict = {}
    #: The arms (:attr:`Context.key`) this entry can be built for.
    arms: tuple[str, ...] = ("hsr",)
    #: The ``--peers`` key that selects it (default: :attr:`key`).
    group = ""
    #: Whether it runs in the per-arm target runs (alternating blocks), not only in the
    #: HSR-BR606's interleaved workloads.
    in_targets = False
    #: Whether its every-solution answers are already within the joint limits; when not,
    #: each joint of each answer is moved by whole turns into the limits where it can be
    #: (an answer with no in-limit equivalent is counted as outside the limits, not wrong).
    applies_limits = True

    def setup(self, ctx) -> None:
        """Import and build the solver (not timed).  Raise :class:`Unavailable` on failure."""

    def bind(self, mode: str, T: np.ndarray, guess, rng):
        """Return ``(fn, args)``: the library call to time for pose ``T`` in ``mode``."""
        raise NotImplementedError

    def extract(self, raw):
        """Convert a raw answer to ``(q or list of q or None, claimed_success)``."""
        raise NotImplementedError

    def extract_mode(self, mode: str, raw):
        """:meth:`extract` for one mode (an entry whose answer's form depends on the mode)."""
        return self.extract(raw)

    def version(self) -> str:
        return _version(self.library) if self.library else ""

    @property
    def select(self) -> str:
        """The ``--peers`` key of this entry."""
        return self.group or self.key


# ---------------------------------------------------------------------------- offsetik
class OffsetikIK(Entry):
    key = "offsetik"
    label = "offsetik `ik`"
    library = "offsetik"
    modes = ("cold", "warm")
    ours = True
    arms = ALL_ARMS
    in_targets = True

    def setup(self, ctx):
        self.arm = ctx.arm

    def bind(self, mode, T, guess, rng):
        if mode == "cold":
            return self.arm.ik, (T,)
        return self.arm.ik, (T, guess)

    def extract(self, raw):
        return np.asarray(raw.q, dtype=float), bool(raw.success)


class OffsetikIKFast(OffsetikIK):
    key = "offsetik_fast"
    label = "offsetik `ik(nearest=False)`"
    modes = ("warm",)

    def setup(self, ctx):
        super().setup(ctx)
        self._fast = functools.partial(self.arm.ik, nearest=False)
        self.note = ("`arm.ik(T, q_ref, nearest=False)`: Newton from the guess, returned when "
                     "it converges within the limits and 0.5 rad of it (no proof that it is "
                     "the nearest solution, like the damped-Newton peers)")

    def bind(self, mode, T, guess, rng):
        return self._fast, (T, guess)


class OffsetikAll(Entry):
    key = "offsetik_all"
    label = "offsetik `ik_all`"
    library = "offsetik"
    kind = "all"
    modes = ("all",)
    ours = True
    arms = ALL_ARMS
    in_targets = True

    def setup(self, ctx):
        self.arm = ctx.arm

    def bind(self, mode, T, guess, rng):
        return self.arm.ik_all, (T,)

    def extract(self, raw):
        return [np.asarray(r.q, dtype=float) for r in raw], all(bool(r.success) for r in raw)


class OffsetikTrack(Entry):
    key = "offsetik_track"
    label = "offsetik `track`"
    library = "offsetik"
    kind = "path"
    modes = ("path",)
    ours = True

    def setup(self, ctx):
        self.arm = ctx.arm
        from offsetik import trajectory  # noqa: F401  (raises if the module is broken)

    def bind(self, mode, poses, q_start, rng):
        return self.arm.track, (poses, q_start)

    def extract(self, raw):
        return np.asarray(raw.q, dtype=float), np.asarray(raw.success, dtype=bool)


class OffsetikBatch(Entry):
    """offsetik's batch API (``arm.ik_batch`` / ``arm.ik_all_batch``), if it exists."""

    key = "offsetik_batch"
    label = "offsetik batch API"
    library = "offsetik"
    kind = "batch"
    modes = ("cold", "warm", "fast", "all")
    ours = True
    arms = ALL_ARMS
    in_targets = True
    mode_labels = {m: "offsetik batch API (one call ÷ N poses)" for m in ("cold", "warm", "all")}
    mode_labels["fast"] = "offsetik batch API, `nearest=False` (one call ÷ N poses)"

    def setup(self, ctx):
        arm = ctx.arm
        self.arm = arm
        missing = [n for n in ("ik_batch", "ik_all_batch") if not hasattr(arm, n)]
        if not missing:
            self._ik, self._all = arm.ik_batch, arm.ik_all_batch
            self.note = "`arm.ik_batch(poses, q_ref)` / `arm.ik_all_batch(poses)`, one call per workload"
        else:
            # the Arm methods may not be wired yet: use the module's functions if they exist
            try:
                from offsetik import batch
            except Exception as exc:  # noqa: BLE001  (a module being written may not import)
                raise Unavailable(
                    f"not available: offsetik {self.version()} has no "
                    f"Arm.{' / Arm.'.join(missing)} and offsetik.batch does not import "
                    f"({type(exc).__name__}: {exc})")
            if not (hasattr(batch, "ik_batch") and hasattr(batch, "ik_all_batch")):
                raise Unavailable(
                    f"not available: offsetik {self.version()} has no Arm.{' / Arm.'.join(missing)}")
            self._ik = functools.partial(batch.ik_batch, arm)
            self._all = functools.partial(batch.ik_all_batch, arm)
            self.note = ("`offsetik.batch.ik_batch(arm, poses, q_ref)` / `ik_all_batch(arm, poses)` "
                         f"(Arm.{' / Arm.'.join(missing)} not there yet), one call per workload")
        self._fast = functools.partial(self._ik, nearest=False)
        r = self._ik(ctx.probe[None])
        self.extract_batch(r, 1, "cold")
        self.extract_batch(self._all(ctx.probe[None]), 1, "all")

    def bind(self, mode, poses, guesses, rng):
        if mode == "all":
            return self._all, (poses,)
        if mode == "cold":
            return self._ik, (poses,)
        if mode == "fast":
            return self._fast, (poses, guesses)
        return self._ik, (poses, guesses)

    @staticmethod
    def _one(item):
        """(q, success) of one pose's answer in whatever form the batch API returns it."""
        if hasattr(item, "q"):
            return np.asarray(item.q, dtype=float), bool(getattr(item, "success", True))
        return np.asarray(item, dtype=float), True

    def extract_batch(self, raw, n: int, mode: str):
        """Per pose: (q, claimed) for ``cold``/``warm``/``fast``, (list of q, claimed) for
        ``all``."""
        if mode == "all" and hasattr(raw, "solutions_for"):
            if len(raw) != n:
                raise Unavailable(f"batch API returned {len(raw)} answers for {n} poses")
            return [([np.asarray(q, float) for q in np.asarray(raw.solutions_for(i)).reshape(-1, 6)],
                     True) for i in range(n)]
        if hasattr(raw, "q") and np.ndim(raw.q) == 2:
            Q = np.asarray(raw.q, dtype=float)
            ok = np.asarray(getattr(raw, "success", np.ones(len(Q), bool)), dtype=bool)
            return [(Q[i], bool(ok[i])) for i in range(len(Q))]
        items = list(raw)
        if len(items) != n:
            raise Unavailable(f"batch API returned {len(items)} answers for {n} poses")
        out = []
        for item in items:
            if mode == "all":
                if hasattr(item, "q") and np.ndim(item.q) == 2:
                    out.append(([np.asarray(q, float) for q in item.q], True))
                else:
                    sols = [self._one(s) for s in item]
                    out.append(([s[0] for s in sols], all(s[1] for s in sols)))
            else:
                out.append(self._one(item))
        return out


# ---------------------------------------------------------------------------- Robotics Toolbox
def _rtb_robot():
    try:
        import roboticstoolbox as rtb
    except Exception as exc:  # ImportError, or a broken install
        raise Unavailable(f"roboticstoolbox-python does not import: {type(exc).__name__}: {exc}")
    links = [
        rtb.RevoluteMDH(a=a, alpha=alpha, d=d, qlim=[lo, hi])
        for (a, alpha, d), lo, hi in zip(MDH, LOWER, UPPER)
    ]
    robot = rtb.DHRobot(links, name="HSR-BR606")
    return robot, robot.ets()


class RtbIkLM(Entry):
    key = "rtb_lm"
    label = "RTB `ik_LM` (C++)"
    library = "roboticstoolbox-python"
    in_targets = True
    note = (f"`ets().ik_LM(T, q0, tol={RTB_TOL:g})`, defaults otherwise (ilimit 30, slimit 100, "
            "joint_limits=True, method 'chan'); cold = no q0 (its own random restarts)")

    def setup(self, ctx):
        self.robot, self.ets = _rtb_robot()
        self.ets.ik_LM(ctx.probe, tol=RTB_TOL)  # the C++ extension is there and runs

    def bind(self, mode, T, guess, rng):
        if mode == "cold":
            return self.ets.ik_LM, (T, None, 30, 100, RTB_TOL)
        return self.ets.ik_LM, (T, guess, 30, 100, RTB_TOL)

    def extract(self, raw):
        return np.asarray(raw.q, dtype=float), bool(raw.success)


class RtbIkineLM(RtbIkLM):
    key = "rtb_ikine"
    label = "RTB `ikine_LM` (Python)"
    max_n = 200
    in_targets = False
    note = (f"`ets().ikine_LM(T, q0, tol={RTB_TOL:g})`, defaults otherwise; cold = no q0; "
            "slow, so it runs on an evenly spaced subset of at most 200 poses per workload "
            "(on trajectories, warm = its own answer at the previous pose of that subset)")

    def setup(self, ctx):
        self.robot, self.ets = _rtb_robot()
        self.ets.ikine_LM(ctx.probe, tol=RTB_TOL)

    def bind(self, mode, T, guess, rng):
        if mode == "cold":
            return self.ets.ikine_LM, (T, None, 30, 100, RTB_TOL)
        return self.ets.ikine_LM, (T, guess, 30, 100, RTB_TOL)


# ---------------------------------------------------------------------------- TRAC-IK
class TracIK(Entry):
    key = "tracik"
    label = "TRAC-IK (`pytracik`)"
    library = "pytracik"
    note = (f"Speed mode, eps {TRACIK_EPS:g}, timeout {TRACIK_TIMEOUT * 1e3:g} ms, from the URDF; "
            "called through the `pytracik.ik` extension function directly (the quaternion of "
            "the target is computed outside the timed call, not by the `trac_ik.TracIK` "
            "wrapper's eigen-decomposition); cold = seed at mid-range")

    def setup(self, ctx):
        try:
            import pytracik
        except Exception as exc:
            raise Unavailable(f"pytracik does not import: {type(exc).__name__}: {exc}")
        self.pytracik = pytracik
        self.solver = pytracik.TRAC_IK("base_link", "tool0", ctx.urdf_text, TRACIK_TIMEOUT,
                                       TRACIK_EPS, pytracik.SolveType.Speed)
        if pytracik.get_num_joints(self.solver) != 6:
            raise Unavailable("pytracik built a chain without 6 joints")
        self.mid = 0.5 * (LOWER + UPPER)

    def bind(self, mode, T, guess, rng):
        x, y, z, w = rot_to_quat_xyzw(T)
        seed = self.mid if mode == "cold" else np.asarray(guess, dtype=float)
        return self.pytracik.ik, (self.solver, seed, T[0, 3], T[1, 3], T[2, 3], x, y, z, w)

    def extract(self, raw):
        if raw[0] < 0:
            return None, False
        return np.asarray(raw[1:], dtype=float), True


# ---------------------------------------------------------------------------- Pinocchio CLIK
def pin_clik(pin, model, data, fid, oMdes, q0):
    """The classic Pinocchio CLIK loop (log6 error, damped least squares), plain Python."""
    q = np.array(q0, dtype=float)
    eye = np.eye(6)
    for i in range(PIN_IT_MAX):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacement(model, data, fid)
        iMd = data.oMf[fid].actInv(oMdes)
        err = pin.log6(iMd).vector
        if np.linalg.norm(err) < PIN_EPS:
            return q, True, i
        J = pin.computeFrameJacobian(model, data, q, fid)
        J = -pin.Jlog6(iMd.inverse()) @ J
        v = -J.T @ np.linalg.solve(J @ J.T + PIN_DAMP * eye, err)
        q = pin.integrate(model, q, v * PIN_DT)
    return q, False, PIN_IT_MAX


class PinocchioCLIK(Entry):
    key = "pinocchio"
    label = "Pinocchio CLIK (Python loop)"
    library = "pin"
    note = (f"Pinocchio's documented CLIK loop in Python: log6 error, damping {PIN_DAMP:g}, "
            f"step {PIN_DT:g}, at most {PIN_IT_MAX} iterations, tolerance {PIN_EPS:g} on ‖log6‖; "
            "cold = a random start within limits; no joint-limit handling")

    def setup(self, ctx):
        import pinocchio as pin

        self.pin = pin
        self.model = pin.buildModelFromUrdf(str(ctx.urdf_path))
        self.data = self.model.createData()
        self.fid = self.model.getFrameId("tool0")

    def bind(self, mode, T, guess, rng):
        oMdes = self.pin.SE3(T[:3, :3].copy(), T[:3, 3].copy())
        q0 = rng.uniform(LOWER, UPPER) if mode == "cold" else np.asarray(guess, dtype=float)
        return pin_clik, (self.pin, self.model, self.data, self.fid, oMdes, q0)

    def extract(self, raw):
        return np.asarray(raw[0], dtype=float), bool(raw[1])


# ---------------------------------------------------------------------------- ikpy
class IKPy(Entry):
    key = "ikpy"
    label = "ikpy"
    library = "ikpy"
    max_n = 100
    note = ("`Chain.from_urdf_file(urdf)`, `inverse_kinematics_frame(T, initial_position, "
            "orientation_mode='all')` (scipy least squares); cold = no initial position (its "
            "default, zeros clipped into the bounds); slow, so at most 100 evenly spaced poses per "
            "workload (trajectories, warm: its answer at the previous pose of that subset)")

    def setup(self, ctx):
        try:
            import ikpy.chain
        except Exception as exc:
            raise Unavailable(f"ikpy does not import: {type(exc).__name__}: {exc}")
        warnings.filterwarnings("ignore", module=r"ikpy(\.|$)")
        mask = [False] + [True] * 6 + [False]
        self.chain = ikpy.chain.Chain.from_urdf_file(
            str(ctx.urdf_path), base_elements=["base_link"], active_links_mask=mask)
        if len(self.chain.links) != 8:
            raise Unavailable(f"ikpy built a chain of {len(self.chain.links)} links, expected 8")
        self.solve = functools.partial(self.chain.inverse_kinematics_frame, orientation_mode="all")

    def bind(self, mode, T, guess, rng):
        if mode == "cold":
            return self.solve, (T, None)
        init = np.concatenate([[0.0], guess, [0.0]])
        return self.solve, (T, init)

    def extract(self, raw):
        return np.asarray(raw[1:7], dtype=float), None  # ikpy reports no success flag


# ---------------------------------------------------------------------------- ssik
def ssik_points(axes: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points on the joint axes with each point of an axis parallel to the previous one moved
    to the foot of the perpendicular from the previous point (see :class:`SSIK`)."""
    P = points.copy()
    for i in range(1, len(P)):
        if np.linalg.norm(np.cross(axes[i - 1], axes[i])) < 1e-9:
            P[i] = P[i] + np.dot(P[i - 1] - P[i], axes[i]) * axes[i]
    return P


class SSIK(Entry):
    """ssik 8.2.0, every analytic branch.

    ssik's ``Manipulator.from_urdf`` gives wrong angles for the HSR-BR606 (5–7 cm off by our
    FK while ssik reports ``fk_residual`` ~1e-15): its POE→DH conversion
    (``ssik.kinematics.poe_to_dh._line_line_perpendicular``, parallel branch) projects onto
    the next parallel axis with the wrong sign (``t2 = -dot(p1 - p2, d2)``), so when the
    origins of two consecutive parallel joints (here 2 and 3: d3 = 0.1265 m along them) are
    not already at the foot of their common perpendicular, the DH model it solves is a
    different arm (a2 0.800 m, d 0.349 m instead of 0.726 m, 0.096 m).  The input is
    therefore rearranged: the arm is given to ``Manipulator.from_transforms`` with every joint
    frame aligned with the base at q = 0 and the point of axis 3 slid along the axis to the
    foot of the perpendicular from the point of axis 2 (the same lines, so the same robot:
    its FK equals ours to 1e-16), which is exactly the case the sign error cannot touch.
    """

    key = "ssik"
    label = "ssik (all branches)"
    mode_labels = {"warm": "ssik (`q_seed`, 1 solution)"}
    library = "ssik"
    kind = "all"
    modes = ("all", "warm")
    note = ("`Manipulator.from_transforms` built from the MDH axes with the joint-3 origin slid "
            "to the foot of the common perpendicular of axes 2 and 3 (`from_urdf` gives wrong "
            "angles for this arm, see the peers section); `solve(T)` for all branches (within "
            "limits); warm = `solve(T, q_seed=guess, max_solutions=1)`")

    def setup(self, ctx):
        try:
            import ssik
        except Exception as exc:
            raise Unavailable(f"ssik does not import: {type(exc).__name__}: {exc}")
        axes, points, M = zero_axes()
        P = ssik_points(axes, points)
        trafos = np.zeros((7, 4, 4))
        prev = np.zeros(3)
        for i in range(6):
            trafos[i] = np.eye(4)
            trafos[i][:3, 3] = P[i] - prev
            prev = P[i]
        trafos[6] = np.eye(4)
        trafos[6][:3, :3] = M[:3, :3]
        trafos[6][:3, 3] = M[:3, 3] - prev
        self.m = ssik.Manipulator.from_transforms(trafos, axes,
                                                  limits=np.stack([LOWER, UPPER], axis=1))
        self.m.prepare()  # one-time symbolic derivation (cached on disk by ssik)
        qs = ctx.probe_q
        if np.abs(self.m.fk(qs) - mdh_fk(qs)).max() > 1e-12:
            raise Unavailable("ssik's FK of the rebuilt arm differs from the MDH table")
        self.m.solve(ctx.probe)
        self.solver_name = self.m.solver_name

    def bind(self, mode, T, guess, rng):
        if mode == "warm":
            return self._nearest, (T, guess)
        return self.m.solve, (T,)

    def _nearest(self, T, guess):
        return self.m.solve(T, q_seed=guess, max_solutions=1)

    def extract(self, raw):
        return [np.asarray(s.q, dtype=float) for s in raw], True

    def extract_mode(self, mode, raw):
        if mode != "warm":
            return self.extract(raw)
        if not raw:
            return None, False
        return np.asarray(raw[0].q, dtype=float), True


class SSIKFromURDF(SSIK):
    """ssik straight from the URDF, without the rearrangement (to show the wrong angles)."""

    key = "ssik_urdf"
    label = "ssik `from_urdf` (as shipped)"
    modes = ("all",)
    max_n = 100
    note = "`Manipulator.from_urdf(urdf, base='base_link', ee='tool0')`: wrong angles, see below"

    def setup(self, ctx):
        try:
            import ssik
        except Exception as exc:
            raise Unavailable(f"ssik does not import: {type(exc).__name__}: {exc}")
        try:
            self.m = ssik.Manipulator.from_urdf(str(ctx.urdf_path), base="base_link", ee="tool0")
        except ImportError as exc:
            raise Unavailable(f"needs the 'urdf' extra (urchin): {exc}")
        self.m.prepare()
        self.m.solve(ctx.probe)
        self.solver_name = self.m.solver_name


# ---------------------------------------------------------------------------- FANUC CRX
#: Joint axes of the FANUC CRX at zero (base frame), as crx_kinematics' FK has them.
CRX_AXES = np.array([[0, 0, 1], [0, 1, 0], [0, -1, 0], [-1, 0, 0], [0, -1, 0], [-1, 0, 0]], float)


class CRX:
    """crx_kinematics' own CRX arm, and the same arm as a URDF for offsetik.

    crx_kinematics only knows the FANUC CRX family (four link dimensions z1, x1, x2, y1, in
    millimetres, joints in controller degrees with the FANUC J2/J3 coupling), so it cannot
    solve the HSR-BR606.  The arm is rebuilt here as a serial chain of revolute joints with
    frames aligned with the base at zero — joint 2 about +y through the origin, joint 3 about
    −y through (0, 0, z1), joint 4 about −x, joint 5 about −y through (x1, 0, z1), joint 6
    about −x through (0, −y1, z1), the flange as crx's ``fk`` at zero — with geometric angles
    ``q = radians(J1, J2, J3 + J2, J4, J5, J6)``.  :meth:`check` verifies that this chain's FK
    equals crx's own ``fk`` before anything is timed.
    """

    def __init__(self, model: str = "crx10ia"):
        try:
            import crx_kinematics as ck
        except Exception as exc:
            raise Unavailable(f"crx_kinematics does not import: {type(exc).__name__}: {exc}")
        self.ck = ck
        self.model = model
        self.robot = getattr(ck.Crx, model)()
        r = self.robot
        z1, x1, y1 = r.z1 / 1e3, r.x1 / 1e3, r.y1 / 1e3
        self.points = np.array([[0, 0, 0], [0, 0, 0], [0, 0, z1], [0, 0, z1], [x1, 0, z1],
                                [0, -y1, z1]], float)
        M = np.array(r.fk([0.0] * 6), dtype=float)
        M[:3, 3] /= 1e3
        self.M = M
        self._screws = [(w, -np.cross(w, p)) for w, p in zip(CRX_AXES, self.points)]

    @staticmethod
    def to_geometric(J_deg) -> np.ndarray:
        J = np.radians(np.asarray(J_deg, dtype=float))
        return np.array([J[0], J[1], J[2] + J[1], J[3], J[4], J[5]])

    @staticmethod
    def to_controller(q) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        J = np.degrees([q[0], q[1], q[2] - q[1], q[3], q[4], q[5]])
        return (J + 180.0) % 360.0 - 180.0

    def fk(self, q) -> np.ndarray:
        """POE forward kinematics of the geometric chain (metres), numpy only."""
        T = np.eye(4)
        for (w, v), th in zip(self._screws, q):
            c, s = math.cos(th), math.sin(th)
            W = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
            R = np.eye(3) + s * W + (1 - c) * (W @ W)
            p = (np.eye(3) * th + (1 - c) * W + (th - s) * (W @ W)) @ v
            E = np.eye(4)
            E[:3, :3] = R
            E[:3, 3] = p
            T = T @ E
        return T @ self.M

    def check(self, rng, n: int = 20) -> float:
        """Largest difference (m) between :meth:`fk` and crx's ``fk`` on random configurations."""
        worst = 0.0
        for J in rng.uniform(-180, 180, size=(n, 6)):
            A = np.array(self.robot.fk(J), dtype=float)
            A[:3, 3] /= 1e3
            worst = max(worst, float(np.abs(self.fk(self.to_geometric(J)) - A).max()))
        return worst

    def urdf(self) -> str:
        """The geometric chain as a URDF (limits ±π on every joint), for offsetik."""
        from scipy.spatial.transform import Rotation

        def num(x) -> str:
            return repr(float(x))

        lines = ['<?xml version="1.0"?>', f'<robot name="fanuc_{self.model}">',
                 '  <link name="base_link"/>']
        prev = np.zeros(3)
        parent = "base_link"
        for i in range(6):
            o = self.points[i] - prev
            a = CRX_AXES[i]
            lines += [f'  <link name="link{i + 1}"/>',
                      f'  <joint name="joint{i + 1}" type="revolute">',
                      f'    <parent link="{parent}"/><child link="link{i + 1}"/>',
                      f'    <origin xyz="{num(o[0])} {num(o[1])} {num(o[2])}" rpy="0 0 0"/>',
                      f'    <axis xyz="{num(a[0])} {num(a[1])} {num(a[2])}"/>',
                      f'    <limit lower="{num(-math.pi)}" upper="{num(math.pi)}" effort="1" '
                      'velocity="1"/>',
                      '  </joint>']
            prev = self.points[i]
            parent = f"link{i + 1}"
        o = self.M[:3, 3] - prev
        with warnings.catch_warnings():  # gimbal lock is harmless here: checked by FK
            warnings.simplefilter("ignore")
            rpy = Rotation.from_matrix(self.M[:3, :3]).as_euler("xyz")
        lines += ['  <link name="tool0"/>',
                  '  <joint name="tool0_joint" type="fixed">',
                  f'    <parent link="{parent}"/><child link="tool0"/>',
                  f'    <origin xyz="{num(o[0])} {num(o[1])} {num(o[2])}" '
                  f'rpy="{num(rpy[0])} {num(rpy[1])} {num(rpy[2])}"/>',
                  '  </joint>', '</robot>', '']
        return "\n".join(lines)


# ============================================================================ geometry of an arm
def hp_vectors(axes: np.ndarray, points: np.ndarray, M: np.ndarray) -> np.ndarray:
    """The (7, 3) offsets of the subproblem libraries (EAIK, IK-Geo): base → point of axis 1,
    point of axis i → point of axis i+1, point of axis 6 → tool, in the base frame at q = 0."""
    return np.vstack([points[0], np.diff(points, axis=0), M[:3, 3] - points[5]])


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _signed_angle(u: np.ndarray, v: np.ndarray, axis: np.ndarray) -> float:
    return math.atan2(float(np.dot(np.cross(u, v), axis)), float(np.dot(u, v)))


def _normal_to(z: np.ndarray) -> np.ndarray:
    t = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    return _unit(np.cross(z, t))


#: Below this (m, or the sine of an angle) two axis lines meet, or are parallel, when the
#: standard DH table of an arm is read from its axis lines (:func:`dh_from_lines`).
DH_LINE_TOL = 1e-10


def dh_from_lines(axes: np.ndarray, points: np.ndarray, M: np.ndarray):
    """Standard Denavit–Hartenberg table of an arm given by its joint lines at q = 0.

    Returns ``(a, d, alpha, theta, B, tool)`` (metres, radians) with
    ``fk(q) = B · Π_i RotZ(theta_i + q_i) TransZ(d_i) TransX(a_i) RotX(alpha_i) · tool``:
    frame i − 1's z is axis i, x_i lies along the common normal of axes i and i + 1 (through
    the previous origin when they are parallel), frame 6 is frame 5 turned by q6.  For ikdh,
    which takes a DH table; the benchmark checks the table's FK against the arm's before use.
    """
    z = [_unit(np.asarray(a, dtype=float)) for a in axes]
    p = [np.asarray(x, dtype=float) for x in points]
    o, x, zz = [None] * 7, [None] * 7, [None] * 7
    zz[0] = z[0]
    n01 = np.cross(z[0], z[1])
    if np.linalg.norm(n01) > DH_LINE_TOL:
        t0 = np.dot(np.cross(p[1] - p[0], z[1]), n01) / (n01 @ n01)
        o[0] = p[0] + t0 * z[0]
    else:
        o[0] = p[0]
    feet = []
    for k in range(1, 6):
        zp, op, zk, pk = zz[k - 1], o[k - 1], z[k], p[k]
        n = np.cross(zp, zk)
        if np.linalg.norm(n) > DH_LINE_TOL:
            dv = pk - op
            c = op + np.dot(np.cross(dv, zk), n) / (n @ n) * zp
            ok = pk + np.dot(np.cross(dv, zp), n) / (n @ n) * zk
            xk = _unit(ok - c) if np.linalg.norm(ok - c) > DH_LINE_TOL else _unit(n)
        else:
            c = op
            ok = pk + np.dot(op - pk, zk) * zk
            if np.linalg.norm(ok - c) > DH_LINE_TOL:
                xk = _unit(ok - c)
            else:
                xk = x[k - 1] if x[k - 1] is not None else _normal_to(zp)
        if k == 1 and x[0] is None:
            x[0] = xk  # theta_1 = 0
        feet.append(c)
        o[k], x[k], zz[k] = ok, xk, zk
    if x[0] is None:
        x[0] = _normal_to(zz[0])
    o[6], x[6], zz[6] = o[5], x[5], zz[5]
    a, d, alpha, theta = (np.zeros(6) for _ in range(4))
    for k in range(1, 7):
        c = feet[k - 1] if k <= 5 else o[5]
        d[k - 1] = float(np.dot(c - o[k - 1], zz[k - 1]))
        a[k - 1] = float(np.dot(o[k] - c, x[k]))
        theta[k - 1] = _signed_angle(x[k - 1], x[k], zz[k - 1])
        alpha[k - 1] = _signed_angle(zz[k - 1], zz[k], x[k])

    def frame(k):
        F = np.eye(4)
        F[:3, 0], F[:3, 1], F[:3, 2], F[:3, 3] = x[k], np.cross(zz[k], x[k]), zz[k], o[k]
        return F

    return a, d, alpha, theta, frame(0), np.linalg.solve(frame(6), M)


def axis_relations(axes: np.ndarray, points: np.ndarray, tol: float = 1e-9):
    """(parallel, intersecting) for the five consecutive axis pairs, and whether axes 4, 5, 6
    meet at one point (a spherical wrist)."""
    par, inter = [], []
    for i in range(5):
        n = np.cross(axes[i], axes[i + 1])
        d = points[i + 1] - points[i]
        if np.linalg.norm(n) < tol:
            par.append(True)
            inter.append(bool(np.linalg.norm(np.cross(d, axes[i])) < tol))
        else:
            par.append(False)
            inter.append(bool(abs(np.dot(d, n)) / np.linalg.norm(n) < tol))
    A = np.array([np.eye(3) - np.outer(w, w) for w in axes[3:]])
    c = np.linalg.lstsq(A.reshape(9, 3), np.concatenate(
        [Ai @ pi for Ai, pi in zip(A, points[3:])]), rcond=None)[0]
    spherical = all(np.linalg.norm((np.eye(3) - np.outer(w, w)) @ (c - pi)) < 1e-9
                    for w, pi in zip(axes[3:], points[3:]))
    return par, inter, spherical


def _probe_check(entry, ctx, solve, n_needed: int = 1) -> None:
    """Raise :class:`Unavailable` unless ``solve(T, q)`` (q: the configuration that made the
    pose) gives, on ``ctx.probes``, at least one answer that reproduces the pose (by the arm's
    independent FK) on ``n_needed`` poses."""
    good = 0
    for T, q in zip(ctx.probes, ctx.probe_qs):
        try:
            qs = solve(T, q)
        except BaseException as exc:  # noqa: BLE001  (Rust panics are BaseExceptions)
            if isinstance(exc, (KeyboardInterrupt, SystemExit)):
                raise
            raise Unavailable(f"fails on this arm: {type(exc).__name__}: {exc}") from None
        if any(ctx.fk_ok(x, T) for x in qs):
            good += 1
    if good < n_needed:
        raise Unavailable(f"returns no solution that reproduces the pose on {len(ctx.probes)} "
                          f"probe poses of this arm ({getattr(entry, 'solver_name', '')})")


# ---------------------------------------------------------------------------- EAIK
class EAIK(Entry):
    """EAIK (Ostermeier et al.): the subproblem decomposition found at set-up, C++."""

    key = "eaik"
    label = "EAIK `IK`"
    library = "eaik"
    kind = "all"
    modes = ("all",)
    arms = ALL_ARMS
    in_targets = True
    applies_limits = False
    note = ("`eaik.pybindings.EAIK.Robot(H, P, R6T, [], True)` from the joint lines at q = 0 "
            "(`HPRobot` with the tool's rotation), `calculate_IK(T)` called directly; every "
            "solution it returns that is not flagged least-squares (`is_LS`)")

    def setup(self, ctx):
        try:
            from eaik.pybindings import EAIK as lib
        except Exception as exc:
            raise Unavailable(f"eaik does not import: {type(exc).__name__}: {exc}")
        self.robot = lib.Robot(ctx.axes.T, hp_vectors(ctx.axes, ctx.points, ctx.M).T,
                               ctx.M[:3, :3], [], True)
        self.solver_name = self.robot.get_kinematic_family()
        if not self.robot.has_known_decomposition():
            raise Unavailable(f"EAIK knows no subproblem decomposition for this arm "
                              f"(family '{self.solver_name}')")
        _probe_check(self, ctx, lambda T, q: self.extract(self.robot.calculate_IK(T))[0])

    def bind(self, mode, T, guess, rng):
        return self.robot.calculate_IK, (T,)

    def extract(self, raw):
        Q = np.asarray(raw.Q, dtype=float).reshape(-1, 6)
        ls = np.asarray(raw.is_LS, dtype=bool).reshape(-1)
        return [q for q, l in zip(Q, ls) if not l], True


class EAIKBatch(EAIK):
    """EAIK's ``calculate_IK_batched`` on one worker thread."""

    key = "eaik_batch"
    group = "eaik"
    label = "EAIK `IK_batched`, 1 thread"
    kind = "batch"
    modes = ("all",)
    note = ("`Robot.calculate_IK_batched(list_of_poses, 1)` (what `IK_batched(poses, "
            "num_worker_threads=1)` calls; the list is built outside the timed call), one call "
            "per workload")

    def setup(self, ctx):
        super().setup(ctx)
        self.extract_batch(self.robot.calculate_IK_batched([ctx.probe], 1), 1, "all")

    def bind(self, mode, poses, guesses, rng):
        return self.robot.calculate_IK_batched, ([T for T in poses], 1)

    def extract_batch(self, raw, n: int, mode: str):
        if len(raw) != n:
            raise Unavailable(f"IK_batched returned {len(raw)} answers for {n} poses")
        return [self.extract(r) for r in raw]


# ---------------------------------------------------------------------------- IK-Geo (Rust)
class IKGeo(Entry):
    """ik-geo, the Rust port of IK-Geo, with the family chosen from the axis geometry.

    Its Python binding reads and returns rotation matrices transposed (checked at set-up
    against its own ``forward_kinematics``), and its FK has no tool rotation: the target given
    to it is ``(R Mᵀ)ᵀ, p`` with M the tool's rotation at q = 0, computed outside the timed call.
    """

    key = "ikgeo"
    label = "ik-geo (Rust) `get_ik`"
    library = "ik-geo"
    kind = "all"
    modes = ("all",)
    arms = ALL_ARMS
    in_targets = True
    applies_limits = False
    note = ("`ik_geo.Robot.<family>(H, P)` with the family picked from the axes (parallel / "
            "intersecting pairs, spherical wrist), `get_ik(R, p)` called directly with the "
            "target's rotation expressed for its tool-less FK and transposed (its binding's "
            "convention, checked at set-up); every solution not flagged least-squares")

    def _family(self, ctx) -> str:
        par, inter, spherical = axis_relations(ctx.axes, ctx.points)
        if spherical:
            if par[1]:
                return "spherical_two_parallel"
            if inter[1]:
                return "spherical_two_intersecting"
            return "spherical"
        if par[1] and par[2]:
            return "three_parallel_two_intersecting" if inter[4] else "three_parallel"
        if par[1] or par[2]:
            return "two_parallel"
        if sum(inter) >= 2:
            return "two_intersecting"
        return "gen_six_dof"

    def setup(self, ctx):
        try:
            import ik_geo
        except Exception as exc:
            raise Unavailable(f"ik-geo does not import: {type(exc).__name__}: {exc}")
        self.solver_name = self._family(ctx)
        self.robot = getattr(ik_geo.Robot, self.solver_name)(
            ctx.axes, hp_vectors(ctx.axes, ctx.points, ctx.M))
        self.MR = ctx.M[:3, :3].copy()
        # a family that does not fit panics in Rust: one line of message, not a backtrace
        os.environ["RUST_BACKTRACE"] = "0"
        Rf, pf = self.robot.forward_kinematics(list(ctx.probe_q))
        T = ctx.probe
        if np.abs(np.asarray(Rf).T @ self.MR - T[:3, :3]).max() > 1e-9 or \
                np.abs(np.asarray(pf) - T[:3, 3]).max() > 1e-9:
            raise Unavailable("its forward kinematics does not match the arm's (convention "
                              "changed?)")
        _probe_check(self, ctx, lambda T, q: self.extract(self.robot.get_ik(*self._target(T)))[0])

    def _target(self, T):
        return np.ascontiguousarray((T[:3, :3] @ self.MR.T).T), np.ascontiguousarray(T[:3, 3])

    def bind(self, mode, T, guess, rng):
        return self.robot.get_ik, self._target(T)

    def extract(self, raw):
        return [np.asarray(q, dtype=float) for q, ls in raw if not ls], True


# ---------------------------------------------------------------------------- py-ikgeo-kinematics
class PyIKGeo(Entry):
    """py-ikgeo-kinematics (IK-Geo in Rust, py-opw-kinematics' interface)."""

    key = "pyikgeo"
    label = "py-ikgeo-kinematics `inverse`"
    library = "py-ikgeo-kinematics"
    kind = "all"
    modes = ("all",)
    arms = ALL_ARMS
    in_targets = True
    applies_limits = False
    note = ("`Robot(KinematicModel(H, P), degrees=False)`; its extension's `inverse(T, None, "
            "None)` called directly (the `Robot.inverse` wrapper only converts a scipy "
            "`RigidTransform` to this matrix), the target's rotation expressed for its "
            "tool-less FK outside the timed call; every solution it returns")

    def setup(self, ctx):
        try:
            import py_ikgeo_kinematics as pk
        except Exception as exc:
            raise Unavailable(f"py-ikgeo-kinematics does not import: {type(exc).__name__}: {exc}")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the "general" family's warning: family is shown
            robot = pk.Robot(pk.KinematicModel(ctx.axes.T, hp_vectors(ctx.axes, ctx.points, ctx.M).T),
                             degrees=False)
        self.solver_name = robot.family
        self.inner = robot._robot
        self.MR = ctx.M[:3, :3].copy()
        f = np.asarray(self.inner.forward(tuple(ctx.probe_q), None))
        if np.abs(f - self._target(ctx.probe)).max() > 1e-9:
            raise Unavailable("its forward kinematics does not match the arm's")
        _probe_check(self, ctx, lambda T, q: self.extract(
            self.inner.inverse(self._target(T), None, None))[0])

    def _target(self, T):
        Tc = np.array(T, dtype=float)
        Tc[:3, :3] = T[:3, :3] @ self.MR.T
        return Tc

    def bind(self, mode, T, guess, rng):
        return self.inner.inverse, (self._target(T), None, None)

    def extract(self, raw):
        return [np.asarray(q, dtype=float) for q in raw], True


# ---------------------------------------------------------------------------- ikdh
class IKDH(Entry):
    """ikdh: the Husty–Pfurner algebraic solution of the general 6R (every solution)."""

    key = "ikdh"
    label = "ikdh `solve` (Husty–Pfurner)"
    library = "ikdh"
    kind = "all"
    modes = ("all",)
    arms = ALL_ARMS
    in_targets = True
    max_n = 200
    note = ("`Solver(DHTable(a, d, alpha, theta), JointLimits(limits))` with the standard DH "
            "table read from the joint lines (its FK checked against the arm's), `solve(T', "
            "expand_wraps)` with T' = B⁻¹ T tool⁻¹ computed outside the timed call; "
            "`expand_wraps` only where a joint's range is not inside or around ±180° (HSR joint "
            "3); slow (tens of ms), so at most 200 evenly spaced poses per workload")

    def _build(self, ctx):
        try:
            import ikdh
        except Exception as exc:
            raise Unavailable(f"ikdh does not import: {type(exc).__name__}: {exc}")
        a, d, alpha, theta, B, tool = dh_from_lines(ctx.axes, ctx.points, ctx.M)
        self.table = ikdh.DHTable(list(a), list(d), list(alpha), list(theta))
        for q in [ctx.probe_q] + [np.zeros(6)]:
            F = B @ ikdh.forward_kin(self.table, np.degrees(q)) @ tool
            if np.abs(F - ctx.fk(q)).max() > 1e-9:
                raise Unavailable("the DH table read from the joint lines does not reproduce "
                                  "the arm's FK")
        lo, hi = np.degrees(ctx.lower), np.degrees(ctx.upper)
        self.solver = ikdh.Solver(self.table, ikdh.JointLimits(
            [(float(x), float(y)) for x, y in zip(lo, hi)]))
        self.Binv, self.tool_inv = np.linalg.inv(B), np.linalg.inv(tool)
        inside = (ctx.lower >= -math.pi) & (ctx.upper <= math.pi)
        around = (ctx.lower <= -math.pi) & (ctx.upper >= math.pi)
        self.wraps = bool(not np.all(inside | around))
        self.solver_name = f"DH a={np.round(a, 4).tolist()}, d={np.round(d, 4).tolist()}"

    def setup(self, ctx):
        self._build(ctx)
        _probe_check(self, ctx, lambda T, q: self.extract(self.solver.solve(self._ee(T), self.wraps))[0])

    def _ee(self, T):
        return np.ascontiguousarray(self.Binv @ T @ self.tool_inv)

    def bind(self, mode, T, guess, rng):
        return self.solver.solve, (self._ee(T), self.wraps)

    def extract(self, raw):
        return [np.radians(np.asarray(q, dtype=float)) for q in raw], True


class IKDHSeed(IKDH):
    """ikdh's ``solve_from_seed``: damped Newton from a guess (one solution)."""

    key = "ikdh_seed"
    group = "ikdh"
    label = "ikdh `solve_from_seed`"
    kind = "one"
    modes = ("warm",)
    max_n = None
    note = ("`Solver.solve_from_seed(T', degrees(q_ref))` (damped Newton, default max_iter 100, "
            "within its limits), the same T' as `solve`")

    def setup(self, ctx):
        self._build(ctx)
        _probe_check(self, ctx, lambda T, q: [self.extract(self.solver.solve_from_seed(
            self._ee(T), np.degrees(q + 0.01)))[0]])

    def bind(self, mode, T, guess, rng):
        return self.solver.solve_from_seed, (self._ee(T), np.degrees(guess))

    def extract(self, raw):
        if not raw:
            return None, False
        return np.radians(np.asarray(raw[0], dtype=float)), True


# ---------------------------------------------------------------------------- crx_kinematics
class CRXKinematics(Entry):
    """crx_kinematics on its own FANUC CRX (see :class:`CRX`)."""

    key = "crx"
    label = "crx_kinematics"
    library = "crx-kinematics"
    kind = "all"
    modes = ("all", "warm")
    arms = ("crx",)
    in_targets = True
    applies_limits = False
    mode_labels = {"all": "crx_kinematics `ik`", "warm": "crx_kinematics `ik_closest`"}
    note = ("`Crx.crx10ia().ik(T_mm)` (every solution; millimetres and controller degrees, "
            "converted outside the timed call); warm = `ik_closest(T_mm, J_ref)`")

    def setup(self, ctx):
        if ctx.crx is None:
            raise Unavailable("needs crx_kinematics' own arm")
        self.crx = ctx.crx
        self.solver_name = ctx.crx.model

    def _mm(self, T):
        Tm = np.array(T, dtype=float)
        Tm[:3, 3] *= 1e3
        return Tm

    def bind(self, mode, T, guess, rng):
        if mode == "warm":
            return self.crx.robot.ik_closest, (self._mm(T), self.crx.to_controller(guess))
        return self.crx.robot.ik, (self._mm(T),)

    def extract(self, raw):
        return [self.crx.to_geometric(J) for J in np.asarray(raw, dtype=float).reshape(-1, 6)], True

    def extract_mode(self, mode, raw):
        if mode != "warm":
            return self.extract(raw)
        if raw is None:
            return None, False
        return self.crx.to_geometric(raw.joints), True


# ---------------------------------------------------------------------------- registry
OURS = (OffsetikIK, OffsetikIKFast, OffsetikAll, OffsetikTrack, OffsetikBatch)
PEERS = (RtbIkLM, RtbIkineLM, TracIK, PinocchioCLIK, IKPy, SSIK, SSIKFromURDF,
         EAIK, EAIKBatch, IKGeo, PyIKGeo, IKDH, IKDHSeed, CRXKinematics)
PEER_KEYS = tuple(dict.fromkeys(p.group or p.key for p in PEERS))
