"""Loading an arm from any URDF into Pinocchio, reduced to its 6 revolute joints.

:class:`Arm` is the object everything else works on.  Everything it needs is built when it
is loaded, once: the Pinocchio model, the chain's joint indices, the constant base
transform, the screw axes at the zero configuration, the wrist geometry, the compiled
kernel's constants (:attr:`Arm.kernel`, with the Hessian bound), the solver class and the
solver.  Only the collision model (the URDF's collision meshes, read by coal) is built on
the first collision query, exactly once, under a lock.  After that nothing changes: every
query that needs scratch space (a Pinocchio ``Data``, a configuration vector, the
collision model's placements) uses its own or its thread's, so one Arm may be shared by
threads and answers each of them as it answers one.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from . import collision as _collision
from .caller import keyword_options
from .chain import arm_chain
from .errors import InvalidInputError, LinkNotFoundError, URDFParseError
from .urdf import chain_xml, parse_urdf

if TYPE_CHECKING:  # return types of the public methods (the modules import lazily)
    from .batch import BatchAllResult, BatchIKResult
    from .collision import Collision
    from .results import IKResult
    from .trajectory import TrajectoryResult
    from .wrist import SolverClass, WristGeometry

__all__ = ["Arm", "JointInfo"]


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
        A ``Data`` of ``model`` for the caller's own Pinocchio calls; offsetik's queries do
        not use it (each thread gets its own).
    joint_names : tuple of str
        The 6 actuated joints, base to tip.
    lower, upper : ndarray, shape (6,)
        Joint limits (radians).
    base, tip : str
        Link names of the chain's two ends; poses are of ``tip`` in the ``base`` frame.
    urdf_path : Path
        The file the arm was loaded from (the viewer reads its visuals).
    urdf_tree : offsetik.urdf.UrdfTree
        Its tree as read and checked at load time; the collision model and the viewer build
        their geometry from it (:func:`offsetik.urdf.geometry_xml`), not from the file again.
    locked_joints : tuple of str
        URDF joints outside the arm's 6 (grippers, fingers, joints off the chain, and the
        ``locked`` ones), fixed at 0 or at their ``locked`` value.
    locked_values : dict of str to float
        The ``locked`` chain joints and their values (radians).
    tip_choice : str or None
        When no tip was given: which link was chosen as the end of the serial chain, and why.
    solver_class : SolverClass
        Which solver applies (analytic + complete, general 6R + complete, numeric only) and why.
    kernel : offsetik._core.Kernel
        The compiled kernel's constants for this arm (screw axes, limits, wrist class, Hessian
        bound), built at load time and read-only: threads share it.
    hessian_bound : float
        The bound on FK's second derivative that the kernel's certificates use (metres +
        radians: the chain's reach plus one).
    solver : offsetik.solver.Solver
        The solver of :meth:`ik` and :meth:`ik_all`, built at load time.
    velocity_limits : ndarray, shape (6,)
        The URDF's ``<limit velocity>`` of the 6 joints (rad/s).
    base_pose : ndarray, shape (4, 4)
        The pose of the ``base`` link in the URDF root's frame (identity when the base is
        the root): collision geometry and scenes live in the root's frame.
    """

    def __init__(self, urdf_path: str | Path, tip: str | None = None, base: str | None = None,
                 package_dirs: list[str] | None = None, locked: dict | None = None,
                 srdf: str | Path | None = None):
        import pinocchio as pin

        path = Path(urdf_path)
        tree = parse_urdf(path)
        ch = arm_chain(tree, tip, base, locked)
        tip, base, locked, moving, self.tip_choice = ch.tip, ch.base, ch.locked, ch.moving, ch.tip_choice

        # Pinocchio builds the chain from the root to the tip only (see offsetik.urdf)
        try:
            full = pin.buildModelFromXML(chain_xml(tree, tip))
        except Exception as exc:
            raise URDFParseError(f"Pinocchio cannot build a model from {path}: {exc}") from exc
        chain_names = [j.name for j in moving]
        lock = [
            jid
            for jid in range(1, full.njoints)
            if full.names[jid] not in chain_names
        ]
        q0 = pin.neutral(full)
        for name, value in locked.items():
            jm = full.joints[full.getJointId(name)]
            if jm.nq == 2:
                q0[jm.idx_q:jm.idx_q + 2] = (math.cos(value), math.sin(value))
            else:
                q0[jm.idx_q] = value
        model = pin.buildReducedModel(full, lock, q0) if lock else full
        self.model = model
        self.data = model.createData()
        self._local = _PerThread(model)  # each thread's Data, made on its first query
        self.name = tree.name
        self.urdf_path = path.resolve()
        self.urdf_tree = tree
        self.package_dirs = list(package_dirs or [])
        self.srdf_path = None if srdf is None else Path(srdf).resolve()
        self.base = base
        self.tip = tip
        self.locked_joints = tuple(j.name for j in tree.joints if j.movable and j.name not in chain_names)
        self.locked_values = dict(locked)
        self.joint_names = tuple(chain_names)
        self._tip_id = model.getFrameId(tip, pin.BODY)
        self._base_id = model.getFrameId(base, pin.BODY)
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
        self._q_neutral = pin.neutral(model)
        self._q_neutral.setflags(write=False)

        lower = [-math.pi if j.type == "continuous" else j.lower for j in moving]
        upper = [math.pi if j.type == "continuous" else j.upper for j in moving]
        self.lower = np.array(lower)
        self.upper = np.array(upper)
        self.lower.setflags(write=False)
        self.upper.setflags(write=False)
        self._kinds = tuple(j.type for j in moving)

        self.velocity_limits = np.asarray(model.velocityLimit, dtype=float)[self._idx_v]
        self.velocity_limits.setflags(write=False)

        # constant transform of the base frame in Pinocchio's world
        pin.framesForwardKinematics(model, self.data, self._q_neutral)
        Tb = self.data.oMf[self._base_id]
        self._world_is_base = bool(np.allclose(Tb.homogeneous, np.eye(4), atol=0, rtol=0))
        self._Rb_T = Tb.rotation.T.copy()
        self._base_inv = Tb.inverse()
        self.base_pose = np.array(Tb.homogeneous)
        self.base_pose.setflags(write=False)

        self._screws = self._compute_screws()
        self._build_solver()
        # the collision model reads the collision meshes: built at the first collision
        # query, exactly once (the lock), then read-only like the rest
        self._collision = None
        self._collision_lock = threading.Lock()

    def _build_solver(self) -> None:
        """The wrist, the kernel's constants, the solver class and the solver, in that order
        (each reads the ones before)."""
        from . import _core
        from .solver import Solver
        from .wrist import classify_solver, classify_wrist, near_structure

        self._wrist = W = classify_wrist(self)
        S = self._screws
        if W.kind == "general":
            shifts = [_shift_to(S, i, W.center) for i in (3, 4, 5)]
        else:
            shifts = [np.zeros(3), -W.offset, -W.offset]
        home = self.fk(np.zeros(6))
        # bound on the second derivative of FK (metres + radians): reach + 1
        pts = [j.point for j in self.joints] + [home[:3, 3]]
        self.hessian_bound = 1.0 + sum(float(np.linalg.norm(b - a)) for a, b in zip(pts, pts[1:])) \
            + float(np.linalg.norm(pts[0]))
        kind = {"spherical": 0, "offset": 1, "general": 2}[W.kind]
        self.kernel = _core.Kernel(np.ascontiguousarray(S, dtype=float), np.ascontiguousarray(home),
                                   np.ascontiguousarray(self.lower, dtype=float),
                                   np.ascontiguousarray(self.upper, dtype=float), kind,
                                   np.ascontiguousarray(W.center, dtype=float),
                                   np.ascontiguousarray(shifts, dtype=float), self.hessian_bound)
        # the names the solver-side modules (solver, multistart, batch, trajectory) read
        self._solver_class = classify_solver(W, dict(_core.solver_info(self.kernel)),
                                             near_structure(self))
        self.solver = Solver(self)

    # ------------------------------------------------------------------ construction
    @classmethod
    @keyword_options
    def from_urdf(cls, path: str | Path, tip: str | None = None, base: str | None = None,
                  package_dirs: list[str] | None = None, locked: dict | None = None,
                  srdf: str | Path | None = None) -> "Arm":
        """Load an arm from a URDF file.

        Parameters
        ----------
        path : str or Path
            The URDF file.
        tip : str, optional
            Link whose pose is solved for.  Default: the end of the serial chain (see
            :func:`offsetik.chain.default_tip`; ``arm.tip_choice`` says which and why).
        base : str, optional
            Link that poses are expressed in.  Default: the URDF's root link.
        package_dirs : list of str, optional
            Folders searched for ``package://NAME/...`` meshes (viewer and collision geometry):
            each holds a package folder ``NAME/``.  Searched first, then the folders of the
            ``ROS_PACKAGE_PATH`` environment variable, then the URDF's parent folders.
            (``--package-dir DIR`` on the command line.)
        locked : dict of str to float, optional
            Chain joints fixed at a value (radians), e.g. ``{"joint3": 0.0}`` to make a
            7-joint arm a 6-joint chain.  ``arm.fk`` then equals the full arm's FK with those
            joints at their values.
        srdf : str or Path, optional
            SRDF whose ``disable_collisions`` pairs are not checked for self-collision.

        Returns
        -------
        Arm

        Raises
        ------
        URDFParseError
            The file is missing, does not parse, or holds a wrong value (see
            :mod:`offsetik.urdf`: the message names the joint and the value).
        LinkNotFoundError
            ``tip`` or ``base`` is not a link of the URDF.
        ChainError
            The chain between them does not have exactly 6 revolute joints, the tip is
            ambiguous, or a ``locked`` joint is not on the chain or outside its limits.
        UnsupportedJointError
            The chain holds a prismatic (or other non-revolute) joint.
        """
        return cls(path, tip=tip, base=base, package_dirs=package_dirs, locked=locked, srdf=srdf)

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
        if type(q) is np.ndarray and q.dtype == np.float64 and q.shape == (6,):
            a, b, c, d, e, f = q.tolist()  # the common call: x * 0 is 0 only for finite x
            if a * 0.0 + b * 0.0 + c * 0.0 + d * 0.0 + e * 0.0 + f * 0.0 == 0.0:
                return q
        from .checks import real_array

        arr = real_array(q, name, "6 joint angles (radians)")
        if arr.shape != (6,):
            raise InvalidInputError(
                f"{name} must have shape (6,) (one angle per joint of {self.name}), got shape {arr.shape}"
            )
        if not np.isfinite(arr).all():
            raise InvalidInputError(f"{name} contains NaN or inf: {arr.tolist()}")
        return arr

    def to_pinocchio(self, q) -> np.ndarray:
        """Pinocchio's configuration vector of ``model`` for the 6 joint angles ``q``.

        Parameters
        ----------
        q : array_like, shape (6,)
            Joint angles in radians.

        Returns
        -------
        ndarray, shape (model.nq,)
            ``q`` itself when the model is the plain 6 angles; otherwise a new vector (the
            locked joints at their values, continuous joints as cos/sin pairs).

        Raises
        ------
        InvalidInputError
            ``q`` is not 6 finite real numbers.
        """
        return self._pin_q(self.check_q(q))

    def _pin_q(self, q: np.ndarray) -> np.ndarray:
        """:meth:`to_pinocchio` of a checked ``q``."""
        if self._plain:
            return q
        qp = self._q_neutral.copy()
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

        Raises
        ------
        InvalidInputError
            ``Q`` is not an (N, 6) array of finite real numbers (complex, string, bool,
            object and datetime arrays are refused, as :meth:`fk` refuses them).
        """
        from . import _core
        from .checks import real_array

        A = real_array(Q, "Q", "an (N, 6) array of joint angles (radians)")
        if A.ndim != 2 or A.shape[1] != 6:
            raise InvalidInputError(f"Q must have shape (N, 6), got {A.shape}")
        if not np.isfinite(A).all():
            raise InvalidInputError("Q contains NaN or inf")
        return _core.fk_many(self.kernel, np.ascontiguousarray(A), False)["poses"]

    def _fk_se3(self, q: np.ndarray):
        import pinocchio as pin

        data = self._local.data
        pin.forwardKinematics(self.model, data, self._pin_q(q))
        T = pin.updateFramePlacement(self.model, data, self._tip_id)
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

        J = pin.computeFrameJacobian(self.model, self._local.data, self._pin_q(q),
                                     self._tip_id, pin.LOCAL_WORLD_ALIGNED)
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

        Raises
        ------
        InvalidInputError
            ``n`` is not a whole number ≥ 0, or ``rng`` is neither a generator nor a seed.
        """
        if n is not None and (isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer))
                              or n < 0):
            raise InvalidInputError(f"n must be a whole number >= 0 (how many joint vectors), got {n!r}")
        try:
            rng = np.random.default_rng(rng)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(
                f"rng must be a numpy.random.Generator or an integer seed, got {rng!r}") from exc
        size = (6,) if n is None else (int(n), 6)
        return rng.uniform(self.lower, self.upper, size=size)

    def _compute_screws(self) -> np.ndarray:
        import pinocchio as pin

        q0 = self._pin_q(np.zeros(6)).copy()
        pin.computeJointJacobians(self.model, self.data, q0)  # the constructor's thread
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
    def wrist(self) -> WristGeometry:
        """The wrist geometry (:class:`~offsetik.wrist.WristGeometry`), found at load time."""
        return self._wrist

    @property
    def solver_class(self) -> SolverClass:
        """Which solver applies (:class:`~offsetik.wrist.SolverClass`): analytic + complete,
        general 6R + complete, or numeric only, and why.  Decided by the kernel at load time
        from the geometry alone."""
        return self._solver_class

    @keyword_options
    def ik(self, T, q_ref=None, *, tol: float = 1e-10, max_iter: int = 30, seed: str = "exact",
           best_effort: bool = False, nearest: bool = True, scene=None, margin: float = 0.0) -> IKResult:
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
        scene : Scene, optional
            Return the nearest (or default-order) solution that collides neither with itself
            nor with the scene's obstacles (pass an empty ``Scene()`` for self-collision only).
            When every solution collides: ``success=False``, reason COLLISION, the pair named.
        margin : float
            With ``scene``: a solution closer than this (metres) to a collision counts as one.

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
        if scene is not None:
            from .collide_ik import ik_free

            return ik_free(self, T, q_ref, scene, margin, tol=tol, max_iter=max_iter, seed=seed,
                           best_effort=best_effort, nearest=nearest)
        return self.solver.ik(T, q_ref, tol=tol, max_iter=max_iter, seed=seed,
                                 best_effort=best_effort, nearest=nearest)

    @keyword_options
    def ik_all(self, T, q_ref=None, *, tol: float = 1e-10, max_iter: int = 30, seed: str = "exact",
               expand_turns: bool = False, extra_seeds: bool = False, scene=None,
               margin: float = 0.0, colliding: bool = False) -> list[IKResult]:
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
        scene : Scene, optional
            Keep only the solutions that collide neither with the arm itself nor with the
            scene (an empty ``Scene()``: self-collision only).
        margin : float
            With ``scene``: closer than this (metres) counts as a collision.
        colliding : bool
            With ``scene``: also return the colliding solutions, marked ``success=False``,
            reason COLLISION, with their pairs in ``collision``.

        Returns
        -------
        list of IKResult
            One per arm configuration, within limits, each verified by forward kinematics to
            ``tol``; empty when the pose cannot be reached.
        """
        out = self.solver.ik_all(T, q_ref, tol=tol, max_iter=max_iter, seed=seed,
                                    expand_turns=expand_turns, extra_seeds=extra_seeds)
        if scene is not None:
            from .collide_ik import filter_solutions

            out = filter_solutions(self, out, scene, margin, colliding)
        return out

    # ------------------------------------------------------------------ collisions
    @property
    def collision_model(self):
        """The arm's collision model (:class:`~offsetik.collision.ArmCollisionModel`): the
        URDF's collision geometry, read on first use, exactly once (also when threads ask at
        the same time), then shared read-only."""
        cm = self._collision
        if cm is None:
            with self._collision_lock:
                if self._collision is None:
                    self._collision = _collision.ArmCollisionModel(self, self.srdf_path)
                cm = self._collision
        return cm

    def collisions(self, q, scene=None, margin: float = 0.0) -> tuple[Collision, ...]:
        """The colliding pairs of configuration ``q``, deepest first.

        Parameters
        ----------
        q : array_like, shape (6,)
            Joint angles in radians.
        scene : Scene, optional
            Obstacles (base frame); without it, self-collisions only.
        margin : float
            Also report pairs closer than this (metres).

        Returns
        -------
        tuple of Collision
            Link (or obstacle) names and signed distance (metres, negative: penetration).

        Warns
        -----
        CollisionGeometryWarning
            Once per arm, when the URDF has no ``<collision>`` geometry (nothing is checked).
        """
        cm = self.collision_model
        return cm.collisions(cm.check_q(q), scene, _collision.check_margin(margin))

    def collides(self, q, scene=None, margin: float = 0.0) -> bool:
        """Whether ``q`` collides with itself or ``scene`` (or comes within ``margin`` m).

        The fast check (broad phase, stops at the first collision); see :meth:`collisions`.
        """
        cm = self.collision_model
        return cm.collides(cm.check_q(q), scene, _collision.check_margin(margin))

    def clearance(self, q, scene=None) -> tuple[float, Collision | None]:
        """The smallest signed distance (metres) between any two checked bodies, and its pair.

        Returns
        -------
        (float, Collision or None)
            Negative: the deepest penetration; ``(inf, None)`` when nothing is checked.
        """
        cm = self.collision_model
        return cm.clearance(cm.check_q(q), scene)

    @keyword_options
    def track(self, poses, q_start=None, *, tol: float = 1e-10, max_step: float | None = None,
              progress=None, max_iter: int = 30, seed: str = "exact", nearest: bool = True,
              best_effort: bool = False, scene=None, margin: float = 0.0) -> TrajectoryResult:
        """Solve a Cartesian path point by point, staying on one branch.

        Parameters
        ----------
        poses : array_like, shape (N, 4, 4)
            Target poses of the tip in the base frame (metres), e.g. from :mod:`offsetik.paths`.
        q_start : array_like, shape (6,), optional
            Configuration the motion starts from (radians).
        tol : float
            Tolerance of every solve, metres + radians.
        max_step : float, optional
            Largest joint change (radians) between consecutive points that counts as
            continuous (default 0.5 rad; ``math.inf`` disables the check).
        progress : None, bool or callable
            ``True`` draws a progress bar on stderr; a callable gets ``progress(done, total)``.
        max_iter, seed, nearest, best_effort :
            As for :meth:`ik`, for every point.
        scene, margin :
            Keep every point on a collision-free solution (as :meth:`ik` with ``scene``); a
            point where none is left fails with reason COLLISION.

        See :func:`offsetik.trajectory.track` for the rules.

        Returns
        -------
        TrajectoryResult
        """
        from .trajectory import track

        return track(self, poses, q_start, tol=tol, max_step=max_step, progress=progress,
                     max_iter=max_iter, seed=seed, nearest=nearest, best_effort=best_effort,
                     scene=scene, margin=margin)

    @keyword_options
    def ik_batch(self, poses, q_ref=None, *, tol: float = 1e-10, max_iter: int = 30,
                 seed: str = "exact", best_effort: bool = False, nearest: bool = True,
                 workers: int | None = None, chunk: int | None = None, progress=None,
                 scene=None, margin: float = 0.0) -> BatchIKResult:
        """Solve many poses at once; pose by pose the same results as :meth:`ik`.

        Parameters
        ----------
        poses : array_like, shape (N, 4, 4)
            Target poses of the tip in the base frame (metres).
        q_ref : array_like (6,) or (N, 6), optional
            Reference configuration(s), as for :meth:`ik`.
        tol, max_iter, seed, best_effort, nearest :
            As for :meth:`ik`.
        workers : int, optional
            Threads for the kernel's loop over poses (``None`` or 1: one thread).
        chunk : int, optional
            Ignored (kept for compatibility).
        progress : callable(done, total), optional
            Called after each chunk of poses.
        scene, margin :
            As for :meth:`ik`: each answer that collides is replaced by what :meth:`ik`
            returns with the scene.

        See :func:`offsetik.batch.ik_batch`.

        Returns
        -------
        BatchIKResult
        """
        from .batch import ik_batch

        out = ik_batch(self, poses, q_ref, tol=tol, max_iter=max_iter, seed=seed,
                       best_effort=best_effort, nearest=nearest, workers=workers, chunk=chunk,
                       progress=progress)
        if scene is not None:
            from .collide_ik import filter_batch_ik

            out = filter_batch_ik(self, out, poses, q_ref, scene, margin,
                                  dict(tol=tol, max_iter=max_iter, seed=seed,
                                       best_effort=best_effort, nearest=nearest))
        return out

    @keyword_options
    def ik_all_batch(self, poses, q_ref=None, *, tol: float = 1e-10, max_iter: int = 30,
                     seed: str = "exact", workers: int | None = None, chunk: int | None = None,
                     progress=None, scene=None, margin: float = 0.0) -> BatchAllResult:
        """Every in-limit solution of many poses; pose by pose what :meth:`ik_all` returns.

        Parameters
        ----------
        poses : array_like, shape (N, 4, 4)
            Target poses of the tip in the base frame (metres).
        q_ref : array_like (6,) or (N, 6), optional
            Sort each pose's solutions by distance to it.
        tol, max_iter, seed :
            As for :meth:`ik`.
        workers, chunk, progress :
            As for :meth:`ik_batch`.
        scene, margin :
            Keep only the collision-free solutions, as :meth:`ik_all` does.

        See :func:`offsetik.batch.ik_all_batch`.

        Returns
        -------
        BatchAllResult
        """
        from .batch import ik_all_batch

        out = ik_all_batch(self, poses, q_ref, tol=tol, max_iter=max_iter, seed=seed,
                           workers=workers, chunk=chunk, progress=progress)
        if scene is not None:
            from .collide_ik import filter_batch_all

            out = filter_batch_all(self, out, scene, margin)
        return out

    def __repr__(self) -> str:
        return (f"Arm({self.name!r}, base={self.base!r}, tip={self.tip!r}, "
                f"joints={list(self.joint_names)}, solver={self.solver_class.label!r})")


class _PerThread(threading.local):
    """One thread's scratch space for an arm's Pinocchio queries (made on first use in each
    thread: ``threading.local`` calls ``__init__`` once per thread)."""

    def __init__(self, model):
        self.data = model.createData()


def _shift_to(S: np.ndarray, i: int, c: np.ndarray) -> np.ndarray:
    """Translation that moves axis i (screw column) to pass through point c."""
    w = S[3:, i]
    p = np.cross(w, S[:3, i])
    r = c - p
    return r - np.dot(r, w) * w
