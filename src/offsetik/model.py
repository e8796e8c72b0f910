"""Loading an arm from any URDF into Pinocchio, reduced to its 6 revolute joints.

:class:`Arm` is the object everything else works on.  It is built once per robot
(the Pinocchio model and data, the chain's joint indices, the constant base transform,
the screw axes at the zero configuration) and then answers ``fk`` and ``jacobian``
queries without rebuilding anything.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import (
    ChainError,
    InvalidInputError,
    LinkNotFoundError,
    URDFParseError,
    UnsupportedJointError,
)

__all__ = ["Arm", "JointInfo"]

_REVOLUTE = ("revolute", "continuous")


@dataclass(frozen=True)
class JointInfo:
    """One actuated joint of the arm's chain.

    Attributes
    ----------
    name : str
        Joint name in the URDF.
    kind : {"revolute", "continuous"}
        URDF joint type.  Continuous joints are exposed as plain angles with limits ±π.
    lower, upper : float
        Limits in radians.
    axis : ndarray, shape (3,)
        Unit axis direction in the base frame at the zero configuration.
    point : ndarray, shape (3,)
        The point of the axis closest to the base origin, in metres, base frame, at zero.
    """

    name: str
    kind: str
    lower: float
    upper: float
    axis: np.ndarray
    point: np.ndarray


@dataclass(frozen=True)
class _Limit:
    lower: float | None
    upper: float | None


@dataclass(frozen=True)
class _Joint:
    name: str
    type: str
    parent: str
    child: str
    limit: _Limit | None
    mimic: str | None


@dataclass(frozen=True)
class _Robot:
    name: str
    links: tuple
    joints: tuple


def _float_attr(el, key: str, where: str) -> float | None:
    if el is None or el.get(key) is None:
        return None
    try:
        return float(el.get(key))
    except ValueError as exc:
        raise URDFParseError(f"{where}: {key}={el.get(key)!r} is not a number") from exc


def _parse_urdf(path: Path) -> _Robot:
    """Read the kinematic skeleton of a URDF (links, joints, limits, mimic tags).

    Uses the standard library's XML parser: strict (malformed XML is an error, not
    silently "recovered") and light (no mesh library is imported to load an arm).
    Pinocchio then builds the model from the same file.
    """
    import xml.etree.ElementTree as ET

    if not path.exists():
        raise URDFParseError(f"URDF file not found: {path}")
    try:
        root = ET.parse(str(path)).getroot()
    except ET.ParseError as exc:
        raise URDFParseError(f"cannot parse URDF {path}: malformed XML: {exc}") from exc
    except OSError as exc:
        raise URDFParseError(f"cannot read URDF {path}: {exc}") from exc
    if root.tag != "robot":
        raise URDFParseError(f"{path} is not a URDF: its root element is <{root.tag}>, not <robot>")
    links = tuple(el.get("name") for el in root.findall("link"))
    if not links:
        raise URDFParseError(f"URDF {path} defines no links")
    if any(n is None for n in links):
        raise URDFParseError(f"URDF {path}: a <link> has no name")
    joints = []
    for el in root.findall("joint"):
        name = el.get("name")
        kind = el.get("type")
        parent = el.find("parent")
        child = el.find("child")
        where = f"URDF {path}, joint {name!r}"
        if name is None or kind is None or parent is None or child is None:
            raise URDFParseError(f"{where}: a joint needs a name, a type, <parent> and <child>")
        lim = el.find("limit")
        mimic = el.find("mimic")
        joints.append(_Joint(
            name=name, type=kind, parent=parent.get("link"), child=child.get("link"),
            limit=None if lim is None else _Limit(_float_attr(lim, "lower", where),
                                                  _float_attr(lim, "upper", where)),
            mimic=None if mimic is None else mimic.get("joint"),
        ))
    known = set(links)
    for j in joints:
        for end in (j.parent, j.child):
            if end not in known:
                raise URDFParseError(
                    f"URDF {path}: joint {j.name!r} refers to link {end!r}, which is not defined"
                )
    return _Robot(name=root.get("name", path.stem), links=links, joints=tuple(joints))


def _chain(robot, base: str | None, tip: str):
    """The URDF joints from ``base`` to ``tip`` (base first) and the base link's name."""
    links = list(robot.links)
    children = {j.child for j in robot.joints}
    roots = [name for name in links if name not in children]
    if len(roots) != 1:
        raise URDFParseError(f"URDF must have exactly one root link, found {roots}")
    root = roots[0]
    if base is None:
        base = root
    for role, name in (("tip", tip), ("base", base)):
        if name not in links:
            raise LinkNotFoundError(
                f"{role} link {name!r} is not in the URDF; its links are: {', '.join(links)}",
                link=name,
                available=tuple(links),
            )
    by_child = {j.child: j for j in robot.joints}
    chain = []
    link = tip
    while link != base:
        joint = by_child.get(link)
        if joint is None:
            raise ChainError(
                f"base link {base!r} is not an ancestor of tip link {tip!r}: "
                f"walking up from {tip!r} reached the root {root!r}"
            )
        chain.append(joint)
        link = joint.parent
    chain.reverse()
    return chain, base


class Arm:
    """A 6-revolute-joint serial arm loaded from a URDF into Pinocchio.

    Build one with :meth:`Arm.from_urdf` or :func:`offsetik.load`.  All lengths are in
    metres and all angles in radians.

    Attributes
    ----------
    name : str
        Robot name from the URDF.
    model : pinocchio.Model
        The reduced Pinocchio model: only the 6 chain joints move; every other joint of the
        URDF is locked at its neutral value.
    data : pinocchio.Data
        Workspace data for ``model``, reused by every call.
    joint_names : tuple of str
        The 6 actuated joints, base to tip.
    lower, upper : ndarray, shape (6,)
        Joint limits (radians).
    base, tip : str
        Link names of the chain's two ends; poses are of ``tip`` in the ``base`` frame.
    urdf_path : Path
        The file the arm was loaded from (the viewer reads its visuals).
    locked_joints : tuple of str
        URDF joints that were locked (grippers, fingers, joints outside the chain).
    """

    def __init__(self, urdf_path: str | Path, tip: str = "tool0", base: str | None = None,
                 package_dirs: list[str] | None = None):
        import pinocchio as pin

        path = Path(urdf_path)
        robot = _parse_urdf(path)
        chain, base = _chain(robot, base, tip)
        moving = [j for j in chain if j.type != "fixed"]
        kinds = {}
        for j in moving:
            kinds[j.type] = kinds.get(j.type, 0) + 1
        bad = [j for j in moving if j.type not in _REVOLUTE]
        if bad:
            names = ", ".join(f"{j.name} ({j.type})" for j in bad)
            raise UnsupportedJointError(
                f"the chain {base!r} -> {tip!r} has non-revolute joints: {names}; "
                "offsetik solves 6-revolute arms (choose a tip/base that excludes them)"
            )
        mimic = [j for j in moving if j.mimic is not None]
        if mimic:
            raise UnsupportedJointError(
                f"the chain {base!r} -> {tip!r} has mimic joints: "
                f"{', '.join(j.name for j in mimic)}; a chain joint must be independent"
            )
        if len(moving) != 6:
            found = ", ".join(f"{n} {k}" for k, n in sorted(kinds.items())) or "none"
            names = ", ".join(j.name for j in moving) or "-"
            raise ChainError(
                f"the chain {base!r} -> {tip!r} has {len(moving)} moving joints ({found}: "
                f"{names}); offsetik needs exactly 6 revolute joints"
            )

        try:
            full = pin.buildModelFromUrdf(str(path))
        except Exception as exc:
            raise URDFParseError(f"Pinocchio cannot build a model from {path}: {exc}") from exc
        chain_names = [j.name for j in moving]
        lock = [
            jid
            for jid in range(1, full.njoints)
            if full.names[jid] not in chain_names
        ]
        q0 = pin.neutral(full)
        model = pin.buildReducedModel(full, lock, q0) if lock else full
        self.model = model
        self.data = model.createData()
        self.name = robot.name
        self.urdf_path = path.resolve()
        self.package_dirs = list(package_dirs or [])
        self.base = base
        self.tip = tip
        self.locked_joints = tuple(full.names[jid] for jid in lock)
        self.joint_names = tuple(chain_names)
        self._tip_id = model.getFrameId(tip)
        self._base_id = model.getFrameId(base)
        if self._tip_id >= model.nframes or self._base_id >= model.nframes:
            raise LinkNotFoundError(f"Pinocchio model has no frame for {tip!r} or {base!r}")

        # index of each chain joint in Pinocchio's q, and whether it is cos/sin encoded
        jids = [model.getJointId(n) for n in chain_names]
        self._jids = jids
        self._idx_q = np.array([model.joints[j].idx_q for j in jids])
        self._idx_v = np.array([model.joints[j].idx_v for j in jids])
        self._unbounded = np.array([model.joints[j].nq == 2 for j in jids])
        self._plain = bool(
            not self._unbounded.any()
            and model.nq == 6
            and np.array_equal(self._idx_q, np.arange(6))
        )
        self._qpin = pin.neutral(model)

        lower, upper = [], []
        for j in moving:
            if j.type == "continuous" or j.limit is None or j.limit.lower is None:
                lower.append(-math.pi)
                upper.append(math.pi)
            else:
                lower.append(float(j.limit.lower))
                upper.append(float(j.limit.upper))
        self.lower = np.array(lower)
        self.upper = np.array(upper)
        self.lower.setflags(write=False)
        self.upper.setflags(write=False)
        self._kinds = tuple(j.type for j in moving)

        # constant transform of the base frame in Pinocchio's world
        pin.framesForwardKinematics(model, self.data, self._qpin)
        Tb = self.data.oMf[self._base_id]
        self._world_is_base = bool(np.allclose(Tb.homogeneous, np.eye(4), atol=0, rtol=0))
        self._Rb_T = Tb.rotation.T.copy()
        self._base_inv = Tb.inverse()

        _check_scale(path, model, self._tip_id, self._base_id)
        self._screws = self._compute_screws()
        self._wrist = None

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_urdf(cls, path: str | Path, tip: str = "tool0", base: str | None = None,
                  package_dirs: list[str] | None = None) -> "Arm":
        """Load an arm from a URDF file.

        Parameters
        ----------
        path : str or Path
            The URDF file.
        tip : str
            Link whose pose is solved for (default ``"tool0"``).
        base : str, optional
            Link that poses are expressed in.  Default: the URDF's root link.
        package_dirs : list of str, optional
            Folders searched for ``package://`` meshes (used by the viewer only).

        Returns
        -------
        Arm

        Raises
        ------
        URDFParseError
            The file is missing or does not parse.
        LinkNotFoundError
            ``tip`` or ``base`` is not a link of the URDF.
        ChainError
            The chain between them does not have exactly 6 revolute joints.
        UnsupportedJointError
            The chain holds a prismatic (or other non-revolute) joint.
        """
        return cls(path, tip=tip, base=base, package_dirs=package_dirs)

    # ------------------------------------------------------------------ queries
    @property
    def joints(self) -> tuple[JointInfo, ...]:
        """The 6 chain joints with kind, limits and zero-configuration axis lines."""
        S = self._screws
        out = []
        for i, name in enumerate(self.joint_names):
            w = S[3:, i]
            v = S[:3, i]
            out.append(JointInfo(name, self._kinds[i], float(self.lower[i]), float(self.upper[i]),
                                 w.copy(), np.cross(w, v)))
        return tuple(out)

    @property
    def screw_axes(self) -> np.ndarray:
        """Space-frame screw axes at q = 0, shape (6, 6): column i is (v_i, ω_i) in the base frame.

        With ``M = arm.fk(zeros)``, ``fk(q) = exp([S_1] q_1) ... exp([S_6] q_6) M``
        (product of exponentials).
        """
        return self._screws.copy()

    def check_q(self, q, name: str = "q") -> np.ndarray:
        """Return ``q`` as a float (6,) array, or raise :class:`InvalidInputError`.

        Parameters
        ----------
        q : array_like
            Joint angles in radians.
        name : str
            The argument's name, used in the message.
        """
        try:
            arr = np.asarray(q)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"{name} must be 6 joint angles (radians), got {q!r}") from exc
        if arr.dtype.kind not in "fiu":
            raise InvalidInputError(
                f"{name} must be 6 joint angles (radians) as real numbers, got dtype {arr.dtype}"
            )
        arr = arr.astype(float, copy=False)
        if arr.shape != (6,):
            raise InvalidInputError(
                f"{name} must have shape (6,) (one angle per joint of {self.name}), got shape {arr.shape}"
            )
        if not np.isfinite(arr).all():
            raise InvalidInputError(f"{name} contains NaN or inf: {arr.tolist()}")
        return arr

    def _to_pin(self, q: np.ndarray) -> np.ndarray:
        if self._plain:
            return q
        qp = self._qpin
        for i in range(6):
            k = self._idx_q[i]
            if self._unbounded[i]:
                qp[k] = math.cos(q[i])
                qp[k + 1] = math.sin(q[i])
            else:
                qp[k] = q[i]
        return qp

    def fk(self, q) -> np.ndarray:
        """Pose of ``tip`` in the ``base`` frame.

        Parameters
        ----------
        q : array_like, shape (6,)
            Joint angles in radians.

        Returns
        -------
        ndarray, shape (4, 4)
            Homogeneous transform (metres).
        """
        return self._fk_se3(self.check_q(q)).homogeneous

    def fk_batch(self, Q) -> np.ndarray:
        """Poses of ``tip`` for many configurations at once (the compiled kernel).

        Parameters
        ----------
        Q : array_like, shape (N, 6)
            Joint angles in radians.

        Returns
        -------
        ndarray, shape (N, 4, 4)
            Homogeneous transforms in the ``base`` frame (metres); equal to :meth:`fk` row
            by row to round-off (the tests check 1e-12).
        """
        from . import _core

        try:
            A = np.asarray(Q, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"Q must be an (N, 6) array of joint angles, got {type(Q).__name__}") from exc
        if A.ndim != 2 or A.shape[1] != 6:
            raise InvalidInputError(f"Q must have shape (N, 6), got {A.shape}")
        if not np.isfinite(A).all():
            raise InvalidInputError("Q contains NaN or inf")
        return _core.fk_many(self._kernel, np.ascontiguousarray(A), False)[0]

    def _fk_se3(self, q: np.ndarray):
        import pinocchio as pin

        qp = self._to_pin(q)
        pin.forwardKinematics(self.model, self.data, qp)
        T = pin.updateFramePlacement(self.model, self.data, self._tip_id)
        if self._world_is_base:
            return T
        return self._base_inv * T

    def jacobian(self, q) -> np.ndarray:
        """Geometric Jacobian of ``tip``, shape (6, 6).

        Expressed in the base frame at the tip's origin, linear part first:
        ``[v; ω] = J(q) · dq``.

        Parameters
        ----------
        q : array_like, shape (6,)
            Joint angles in radians.
        """
        return self._jacobian(self.check_q(q))

    def _jacobian(self, q: np.ndarray) -> np.ndarray:
        import pinocchio as pin

        qp = self._to_pin(q)
        J = pin.computeFrameJacobian(
            self.model, self.data, qp, self._tip_id, pin.LOCAL_WORLD_ALIGNED
        )
        if not self._plain:
            J = J[:, self._idx_v]
        if not self._world_is_base:
            J = np.vstack([self._Rb_T @ J[:3], self._Rb_T @ J[3:]])
        return J

    def within_limits(self, q, tol: float = 1e-9) -> bool:
        """Whether every angle of ``q`` lies within its joint limits (± ``tol`` rad)."""
        q = self.check_q(q)
        return bool(np.all(q >= self.lower - tol) and np.all(q <= self.upper + tol))

    def random_q(self, n: int | None = None, rng=None) -> np.ndarray:
        """Joint vectors drawn uniformly within the limits.

        Parameters
        ----------
        n : int, optional
            How many; ``None`` returns a single (6,) vector, otherwise an (n, 6) array.
        rng : numpy.random.Generator or int, optional
            Random generator or seed.
        """
        rng = np.random.default_rng(rng)
        size = (6,) if n is None else (int(n), 6)
        return rng.uniform(self.lower, self.upper, size=size)

    def _compute_screws(self) -> np.ndarray:
        import pinocchio as pin

        q0 = self._to_pin(np.zeros(6)).copy()
        pin.computeJointJacobians(self.model, self.data, q0)
        S = np.zeros((6, 6))
        for i, jid in enumerate(self._jids):
            Jw = pin.getJointJacobian(self.model, self.data, jid, pin.WORLD)
            col = Jw[:, self._idx_v[i]]
            v, w = col[:3], col[3:]
            if not self._world_is_base:
                # re-express the world twist in the base frame
                T = self._base_inv
                w = T.rotation @ w
                v = T.rotation @ v + np.cross(T.translation, w)
            S[:3, i] = v
            S[3:, i] = w
        return S

    # ------------------------------------------------------------------ solving
    # The solvers live in their own modules; these methods are the public entry points.
    @property
    def wrist(self):
        """The wrist geometry (:class:`~offsetik.wrist.WristGeometry`), computed once."""
        if self._wrist is None:
            from .wrist import classify_wrist

            self._wrist = classify_wrist(self)
        return self._wrist

    @property
    def _kernel(self):
        """The compiled kernel's constants for this arm (offsetik._core.Kernel), built once.

        Read-only after construction: one Arm (and its kernel) may be shared by threads."""
        k = getattr(self, "_kernel_obj", None)
        if k is None:
            from . import _core

            W = self.wrist
            S = self.screw_axes
            if W.kind == "general":
                shifts = [_shift_to(S, i, W.center) for i in (3, 4, 5)]
            else:
                shifts = [np.zeros(3), -W.offset, -W.offset]
            # bound on the second derivative of FK (metres + radians): reach + 1
            pts = [j.point for j in self.joints] + [self.fk(np.zeros(6))[:3, 3]]
            hess = 1.0 + sum(float(np.linalg.norm(b - a)) for a, b in zip(pts, pts[1:])) \
                + float(np.linalg.norm(pts[0]))
            kind = {"spherical": 0, "offset": 1, "general": 2}[W.kind]
            k = _core.Kernel(np.ascontiguousarray(S, dtype=float), np.ascontiguousarray(self.fk(np.zeros(6))),
                             np.ascontiguousarray(self.lower, dtype=float),
                             np.ascontiguousarray(self.upper, dtype=float), kind,
                             np.ascontiguousarray(W.center, dtype=float),
                             np.ascontiguousarray(shifts, dtype=float), hess)
            self._kernel_obj = k
        return k

    def _solver(self):
        if getattr(self, "_solver_obj", None) is None:
            from .solver import Solver

            self._solver_obj = Solver(self)
        return self._solver_obj

    def ik(self, T, q_ref=None, *, tol: float = 1e-10, max_iter: int = 30, seed: str = "exact",
           best_effort: bool = False, nearest: bool = True):
        """Solve the inverse kinematics of one pose.

        Parameters
        ----------
        T : ndarray (4, 4) or pinocchio.SE3
            Target pose of the tip in the base frame (metres).
        q_ref : array_like (6,), optional
            Reference configuration: the in-limit solution nearest to it is returned.
            Without it, the default branch (see :mod:`offsetik.solver`).
        tol : float
            Convergence tolerance on ‖dP‖ + ‖dAng‖ (metres + radians).
        max_iter : int
            Newton iterations allowed per start.
        seed : {"exact", "paper"}
            Which analytic seed to start from.
        best_effort : bool
            When no exact solution exists, return the least-squares nearest in-limit
            configuration (``success=False``, reason BEST_EFFORT).
        nearest : bool
            With ``q_ref``: ``True`` returns the in-limit solution nearest to q_ref (proven);
            ``False`` returns Newton's answer from q_ref when it converges within the limits
            and within 0.5 rad of q_ref (faster, usually but not always the nearest).

        Returns
        -------
        IKResult
            Never contains NaN; ``success`` tells whether the pose was reached within limits.

        Raises
        ------
        InvalidInputError
            A pose that is not a rigid transform, a bad ``q_ref`` or option.
        UnsupportedGeometryError
            The arm's joints 1-3 or wrist are outside the structure the method solves.
        """
        return self._solver().ik(T, q_ref, tol=tol, max_iter=max_iter, seed=seed,
                                 best_effort=best_effort, nearest=nearest)

    def ik_all(self, T, q_ref=None, *, tol: float = 1e-10, max_iter: int = 30, seed: str = "exact",
               expand_turns: bool = False, extra_seeds: bool = False):
        """Every distinct in-limit solution of one pose.

        Parameters
        ----------
        T : ndarray (4, 4) or pinocchio.SE3
            Target pose of the tip in the base frame (metres).
        q_ref : array_like (6,), optional
            Sort the solutions by distance to it (Euclidean in joint space).
        tol, max_iter, seed :
            As for :meth:`ik`.
        expand_turns : bool
            For joints whose range exceeds 2π, also return the equivalent angles ±2π that
            lie within limits (each as its own result).
        extra_seeds : bool
            Offset wrists: also start Newton from the 8 virtual-wrist seeds (the θ6 search
            alone is complete).

        Returns
        -------
        list of IKResult
            One per arm configuration, within limits, each verified by forward kinematics to
            ``tol``; empty when the pose cannot be reached.
        """
        return self._solver().ik_all(T, q_ref, tol=tol, max_iter=max_iter, seed=seed,
                                     expand_turns=expand_turns, extra_seeds=extra_seeds)

    def track(self, poses, q_start=None, **options):
        """Solve a Cartesian path point by point, staying on one branch.

        See :func:`offsetik.trajectory.track` for the parameters.

        Returns
        -------
        TrajectoryResult
        """
        from .trajectory import track

        return track(self, poses, q_start, **options)

    def ik_batch(self, poses, q_ref=None, **options):
        """Solve many poses at once; pose by pose the same results as :meth:`ik`.

        See :func:`offsetik.batch.ik_batch` for the parameters.

        Returns
        -------
        BatchIKResult
        """
        from .batch import ik_batch

        return ik_batch(self, poses, q_ref, **options)

    def ik_all_batch(self, poses, q_ref=None, **options):
        """Every in-limit solution of many poses; pose by pose what :meth:`ik_all` returns.

        See :func:`offsetik.batch.ik_all_batch` for the parameters.

        Returns
        -------
        BatchAllResult
        """
        from .batch import ik_all_batch

        return ik_all_batch(self, poses, q_ref, **options)

    def __repr__(self) -> str:
        return f"Arm({self.name!r}, base={self.base!r}, tip={self.tip!r}, joints={list(self.joint_names)})"


def _check_scale(path, model, tip_id: int, base_id: int) -> None:
    """Refuse a chain whose offsets are not finite or add up beyond MAX_TRANSLATION (an
    ``<origin>`` of 1e200 would make every answer overflow): a bound on the tip's distance
    from the base at any configuration is the sum of the placements' lengths."""
    from .config import MAX_TRANSLATION

    items = [(model.names[j], math.hypot(*model.jointPlacements[j].translation))
             for j in range(1, model.njoints)]
    items += [(model.frames[f].name, math.hypot(*model.frames[f].placement.translation))
              for f in (tip_id, base_id)]
    total = sum(v for _, v in items)
    if not math.isfinite(total) or total > MAX_TRANSLATION:
        name, worst = max(items, key=lambda t: t[1] if math.isfinite(t[1]) else math.inf)
        raise URDFParseError(
            f"{path}: the chain's <origin> offsets add up to {total:.3g} m (the largest, "
            f"{worst:.3g} m, at {name!r}), beyond {MAX_TRANSLATION:g} m: URDF lengths are in metres")


def _shift_to(S: np.ndarray, i: int, c: np.ndarray) -> np.ndarray:
    """Translation that moves axis i (screw column) to pass through point c."""
    w = S[3:, i]
    p = np.cross(w, S[:3, i])
    r = c - p
    return r - np.dot(r, w) * w
