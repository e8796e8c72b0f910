"""Inverse kinematics of many poses at once.

:func:`ik_batch` returns, pose by pose, exactly what :meth:`Arm.ik <offsetik.model.Arm.ik>`
returns (same q to round-off, same success, reason, branch and iteration count);
:func:`ik_all_batch` does the same for :meth:`Arm.ik_all <offsetik.model.Arm.ik_all>`.

How ``ik_batch`` gets there
---------------------------
The per-pose solver's default path is replayed with NumPy over all poses of a chunk:

1. the virtual-wrist seeds of all 8 branches (the position subproblems and the wrist
   angles of :mod:`offsetik.analytic`, rewritten on (K,) arrays with the same operations
   in the same order, branch numbering identical), ordered as ``Solver._ordered_seeds``
   orders them (seeds whose angles fit the limits first; computed lazily, as that
   generator does);
2. the ``"exact"`` refinement of the chosen seed (``Solver._refine``);
3. Newton on the real arm with the product-of-exponentials FK and Jacobian of
   :mod:`offsetik.poe`, the same error ``[dP; R·log(Rᵀ R_target)]`` (Pinocchio's ``log3``,
   see :func:`offsetik.poe.log3`), the same convergence test, step cap and iteration
   limits as :mod:`offsetik.newton`; the 6×6 systems are solved by a component-wise
   block elimination (batched ``np.linalg.solve`` where the wrist block is
   ill-conditioned);
4. the wrap into the joint limits of ``Solver._wrap_into_limits``; then the next seed,
   up to ``COLD_TRIES``.

When no seed of the first pass converges within the limits, ``arm.ik`` runs the complete
θ6 search of ``ik_all`` and returns its first solution; that search is replayed too
(:meth:`_Engine.scan_first`): the grid of f(θ6) on the four shoulder/elbow branches (a
faster, trigonometry-free evaluation of the same function, with the exact per-pose grid
wherever its round-off could change a decision), the sign-change brackets, the minima and
branch-merge arcs, the quick and full root refinements, Newton polishing with
``Solver._repolish``'s second pass, and ``Solver._solve_all``'s choice of the first
in-limit solution (replaced by a more exact representative of the same configuration).

A pose leaves the vectorised path and is solved by ``arm.ik`` itself when

* a discrete decision of the per-pose path lies within round-off of its threshold (a seed
  angle on a joint limit, a wrist or shoulder singularity test, the convergence test, the
  Newton step's conditioning test, a wrap at exactly half a turn, a scan sample near zero,
  two equally exact representatives of one solution): the two computations differ in the
  last bits (NumPy and ``math`` round ``acos``/``atan2`` differently, the POE kinematics
  and Pinocchio sum in different orders), so such poses are decided by the per-pose code
  (a Newton try that is too close to call is replayed with the per-pose Newton instead);
* the θ6 scan meets a case the replay leaves out (a one-parameter family, an exact zero on
  the grid, no root, nothing converged: the failure reasons);
* its rotation needed re-orthonormalising (``arm.ik`` repairs it and warns).

The replay follows the per-pose code of a given version: :data:`REPLAY_FINGERPRINTS` holds
hashes of the functions it replays, and a path whose functions changed is switched off
(its poses go to ``arm.ik``, a :class:`BatchReplayWarning` says so), so that a change in the
solver can make ``ik_batch`` slower but never different.

With ``q_ref`` the warm start is replayed the same way: Newton from ``q_ref``, accepted
under ``Solver.ik``'s rule (converged, within limits, ``Solver._isolated``: closer than
``WARM_RADIUS`` and than half the distance to any other solution by the Jacobian's
smallest singular value); every other pose goes to ``arm.ik(T, q_ref)``.

Results are :class:`BatchIKResult` / :class:`BatchAllResult`: frozen dataclasses of arrays
(``reason`` and ``branch`` as small integer codes into :data:`REASONS` and
:data:`BRANCHES`), with ``result(i)`` / ``results_for(i)`` giving back the per-pose
:class:`~offsetik.results.IKResult` objects.

``workers=N`` solves chunks in N worker processes, each loading the arm once from its
URDF (path, tip, base).
"""

from __future__ import annotations

import math
import os
import weakref
from dataclasses import dataclass, field

import numpy as np

from . import newton as _newton_mod
from . import solver as _solver_mod
from .analytic import WRIST_SINGULAR, _rv
from .analytic import _transpose as _tr9
from .errors import InvalidInputError
from .poe import log3, poe_of
from .results import IKResult, Reason
from .subproblems import _EPS as _SUB_EPS
from .subproblems import cross, dot, matmul, matTmul, matvec, perp

__all__ = [
    "BRANCHES",
    "CHUNK",
    "REASONS",
    "BatchAllResult",
    "BatchIKResult",
    "BatchReplayWarning",
    "ik_all_batch",
    "ik_batch",
    "replay_fingerprints",
    "replay_status",
    "validate_poses",
]

#: Poses handled per vectorised pass (keeps the working set in cache).
CHUNK = 32768
#: Default poses per task when ``workers`` is used.
WORKER_CHUNK = 20000
#: Reason codes: ``BatchIKResult.reason[i]`` indexes this tuple.
REASONS: tuple = tuple(Reason)
_REASON_CODE = {r: i for i, r in enumerate(REASONS)}
#: Branch codes: ``BatchIKResult.branch[i]`` indexes this tuple (−1: see ``other_branches``).
BRANCHES: tuple = (("", "q_ref", "least-squares")
                   + tuple(f"virtual:{b}" for b in range(8))
                   + tuple(f"scan:{b}" for b in range(4)))
_BRANCH_CODE = {b: i for i, b in enumerate(BRANCHES)}
_VIRTUAL0 = _BRANCH_CODE["virtual:0"]
_Q_REF = _BRANCH_CODE["q_ref"]
_TWO_PI = 2.0 * math.pi
_CONVERGED = _REASON_CODE[Reason.CONVERGED]
_ANALYTIC = _REASON_CODE[Reason.ANALYTIC]

# Widths of the "too close to call" bands around the per-pose path's thresholds.
_FIT_BAND = 1e-9  # radians, seed angle against a joint limit (± 2π)
_CLAMP_BAND = 1e-12  # |acos argument| against 1
_ERR_BAND = 1e-13  # metres + radians, convergence and step-check thresholds
_WRAP_BAND = 1e-11  # radians, limit tests of the wrap
_HALF_BAND = 1e-9  # turns, the wrap's rounding at half a turn
#: |det| of the wrist block of J below which the batched LAPACK solve is used.
_BLOCK_DET_MIN = 0.05
#: Poses per grid evaluation of the vectorised θ6 scan (4 × GRID samples per pose).
_SCAN_BATCH = 32
#: Poses gathered (across chunks) before the vectorised θ6 scan runs on them.
_SCAN_POOL = 1024
#: Two representatives of one configuration whose errors (metres + radians) differ by less
#: than this are ranked by round-off: the per-pose solver decides.
_SAME_ERR_BAND = 1e-13
#: The same margin for the tests against POLISH_BELOW·tol (1e-12 by default): the two
#: kinematics' errors differ by ~1e-15, while 1e-13 would be a tenth of the threshold.
_POLISH_BAND = 1e-14
#: Bound on |f| round-off of the fast grid evaluation against OffsetScan._evaluate.
_GRID_ERR = 1e-10


# ============================================================================ results
@dataclass(frozen=True)
class BatchIKResult:
    """Results of :func:`ik_batch`, one row per pose.

    Attributes
    ----------
    q : ndarray (N, 6)
        Joint angles (radians), as ``IKResult.q``.
    success : ndarray (N,) of bool
    iterations : ndarray (N,) of int32
    position_error, orientation_error : ndarray (N,)
        Metres and radians.
    reason : ndarray (N,) of int8
        Index into :data:`REASONS` (see :attr:`reasons` for the enum values).
    branch : ndarray (N,) of int16
        Index into :data:`BRANCHES`; −1 when the branch label is not in the table (then it
        is in ``other_branches``).
    singular, complete : ndarray (N,) of bool
        As in :class:`~offsetik.results.IKResult`.
    per_pose : ndarray (N,) of bool
        Poses solved by the per-pose solver (``arm.ik``) instead of the vectorised path.
    details : dict
        ``{i: detail}`` for the poses whose ``IKResult.detail`` is not empty.
    other_branches : dict
        ``{i: label}`` for branch labels outside :data:`BRANCHES`.
    """

    q: np.ndarray
    success: np.ndarray
    iterations: np.ndarray
    position_error: np.ndarray
    orientation_error: np.ndarray
    reason: np.ndarray
    branch: np.ndarray
    singular: np.ndarray
    complete: np.ndarray
    per_pose: np.ndarray
    details: dict = field(default_factory=dict, compare=False)
    other_branches: dict = field(default_factory=dict, compare=False)

    def __len__(self) -> int:
        return int(self.q.shape[0])

    @property
    def reasons(self) -> list:
        """``reason`` as a list of :class:`~offsetik.results.Reason`."""
        return [REASONS[c] for c in self.reason.tolist()]

    @property
    def reason_text(self) -> np.ndarray:
        """``reason`` as an array of strings (the Reason values)."""
        table = np.array([r.value for r in REASONS], dtype=object)
        return table[self.reason.astype(np.intp)]

    def branch_label(self, i: int) -> str:
        """The branch label of pose ``i`` (``"virtual:3"``, ``"scan:1"``, ``"q_ref"``, ...)."""
        c = int(self.branch[i])
        return BRANCHES[c] if c >= 0 else self.other_branches.get(int(i), "")

    def result(self, i: int) -> IKResult:
        """Pose ``i`` as the :class:`~offsetik.results.IKResult` ``arm.ik`` returns."""
        i = int(i)
        q = np.array(self.q[i], dtype=float)
        q.setflags(write=False)
        return IKResult(q=q, success=bool(self.success[i]), iterations=int(self.iterations[i]),
                        position_error=float(self.position_error[i]),
                        orientation_error=float(self.orientation_error[i]),
                        branch=self.branch_label(i), reason=REASONS[int(self.reason[i])],
                        detail=self.details.get(i, ""), singular=bool(self.singular[i]),
                        complete=bool(self.complete[i]))

    def summary(self) -> dict:
        """Counts: poses, solved, failed, solved per pose, and a count per reason."""
        counts = np.bincount(self.reason.astype(np.intp), minlength=len(REASONS))
        return {
            "poses": len(self),
            "solved": int(self.success.sum()),
            "failed": int(len(self) - self.success.sum()),
            "per_pose": int(self.per_pose.sum()),
            "reasons": {REASONS[k].name: int(c) for k, c in enumerate(counts) if c},
        }

    def arrays(self) -> dict:
        """The per-pose fields as a dict of arrays (what ``offsetik batch`` saves)."""
        return {
            "q": self.q, "success": self.success, "iterations": self.iterations,
            "position_error": self.position_error, "orientation_error": self.orientation_error,
            "reason": self.reason, "branch": self.branch, "singular": self.singular,
            "per_pose": self.per_pose,
        }


@dataclass(frozen=True)
class BatchAllResult:
    """Results of :func:`ik_all_batch`: every solution of every pose, flat.

    The solutions of pose ``i`` are rows ``offsets[i]:offsets[i + 1]`` of the flat arrays
    (``counts[i]`` of them, in ``arm.ik_all``'s order).

    Attributes
    ----------
    solutions : ndarray (M, 6)
    counts : ndarray (N,) of int32
    offsets : ndarray (N + 1,) of int64
    iterations : ndarray (M,) of int32
    position_error, orientation_error : ndarray (M,)
    branch : ndarray (M,) of int16
        Codes into :data:`BRANCHES` (−1: see ``other_branches``, keyed by flat row).
    reason : ndarray (M,) of int8
    singular, complete : ndarray (M,) of bool
    """

    solutions: np.ndarray
    counts: np.ndarray
    offsets: np.ndarray
    iterations: np.ndarray
    position_error: np.ndarray
    orientation_error: np.ndarray
    branch: np.ndarray
    reason: np.ndarray
    singular: np.ndarray
    complete: np.ndarray
    other_branches: dict = field(default_factory=dict, compare=False)

    def __len__(self) -> int:
        return int(self.counts.shape[0])

    @property
    def total(self) -> int:
        """M, the number of solutions over all poses."""
        return int(self.solutions.shape[0])

    def solutions_for(self, i: int) -> np.ndarray:
        """The (counts[i], 6) solutions of pose ``i``."""
        return self.solutions[self.offsets[i]:self.offsets[i + 1]]

    def results_for(self, i: int) -> list:
        """Pose ``i``'s solutions as the list of IKResult that ``arm.ik_all`` returns."""
        out = []
        for k in range(int(self.offsets[i]), int(self.offsets[i + 1])):
            q = np.array(self.solutions[k], dtype=float)
            q.setflags(write=False)
            c = int(self.branch[k])
            out.append(IKResult(q=q, success=True, iterations=int(self.iterations[k]),
                                position_error=float(self.position_error[k]),
                                orientation_error=float(self.orientation_error[k]),
                                branch=BRANCHES[c] if c >= 0 else self.other_branches.get(k, ""),
                                reason=REASONS[int(self.reason[k])],
                                singular=bool(self.singular[k]),
                                complete=bool(self.complete[k])))
        return out

    def arrays(self) -> dict:
        """The fields as a dict of arrays (what ``offsetik batch --all`` saves)."""
        return {
            "solutions": self.solutions, "counts": self.counts, "offsets": self.offsets,
            "iterations": self.iterations, "position_error": self.position_error,
            "orientation_error": self.orientation_error, "branch": self.branch,
            "reason": self.reason, "singular": self.singular,
        }


# ============================================================================ input
def validate_poses(poses, name: str = "poses") -> tuple[np.ndarray, np.ndarray]:
    """Check an (N, 4, 4) pose array with the tolerances of ``solver.parse_pose``.

    Returns
    -------
    T : ndarray (N, 4, 4) of float64, C-contiguous
    repair : ndarray (N,) of bool
        Poses whose rotation is off orthonormal by more than ``ORTHO_TOL`` (but less than
        ``ORTHO_REPAIR_TOL``): ``arm.ik`` re-orthonormalises them with a warning.

    Raises
    ------
    InvalidInputError
        Wrong shape or type, NaN/inf, a last row other than (0, 0, 0, 1), a rotation
        that is not orthonormal within ``ORTHO_REPAIR_TOL`` or has det < 0.  The message
        names the first bad pose.
    """
    try:
        T = np.asarray(poses)
        if T.dtype.kind not in "fiu":  # as parse_pose: real numbers only
            raise InvalidInputError(f"{name} must hold real numbers, got dtype {T.dtype}")
        T = T.astype(float, copy=False)
    except (TypeError, ValueError) as exc:
        if isinstance(exc, InvalidInputError):
            raise
        raise InvalidInputError(f"{name} must be an (N, 4, 4) array of poses, got {type(poses).__name__}") from exc
    if T.ndim != 3 or T.shape[1:] != (4, 4):
        raise InvalidInputError(f"{name} must have shape (N, 4, 4), got {T.shape}")
    T = np.ascontiguousarray(T)
    n = T.shape[0]
    if n == 0:
        return T, np.zeros(0, bool)
    finite = np.isfinite(T).all(axis=(1, 2))
    if not finite.all():
        i = int(np.argmin(finite))
        raise InvalidInputError(f"{name}[{i}] contains NaN or inf")
    last = np.abs(T[:, 3] - np.array([0.0, 0.0, 0.0, 1.0])).max(axis=1)
    if (last > 1e-9).any():
        i = int(np.argmax(last > 1e-9))
        raise InvalidInputError(f"{name}[{i}]: last row must be (0, 0, 0, 1), got {T[i, 3].tolist()}")
    R = T[:, :3, :3]
    dev = np.abs(np.einsum("nki,nkj->nij", R, R) - np.eye(3)).max(axis=(1, 2))
    det = np.linalg.det(R)
    if (det < 0).any():
        i = int(np.argmax(det < 0))
        raise InvalidInputError(
            f"{name}[{i}]: rotation is not right-handed (det = {det[i]:.6g}): it contains a reflection")
    if (dev > _solver_mod.ORTHO_REPAIR_TOL).any():
        i = int(np.argmax(dev > _solver_mod.ORTHO_REPAIR_TOL))
        raise InvalidInputError(
            f"{name}[{i}]: rotation is not orthonormal: max |RᵀR − I| = {dev[i]:.3g} exceeds "
            f"{_solver_mod.ORTHO_REPAIR_TOL:g}; pass proper rotation matrices")
    # near the tolerance the per-pose check (a different summation order) decides
    repair = dev > 0.999 * _solver_mod.ORTHO_TOL
    return T, repair


def _check_options(tol, max_iter, seed):
    check = getattr(_solver_mod, "check_options", None)
    if check is not None:  # the per-pose solver's own checks
        check(tol, max_iter, seed)
        return
    if not (isinstance(tol, (int, float, np.floating)) and tol > 0 and math.isfinite(tol)):
        raise InvalidInputError(f"tol must be a positive number (metres + radians), got {tol}")
    if int(max_iter) < 0:
        raise InvalidInputError(f"max_iter must be >= 0, got {max_iter}")
    if seed not in _solver_mod.SEEDS:
        raise InvalidInputError(f"seed must be one of {_solver_mod.SEEDS}, got {seed!r}")


def _check_qref(arm, q_ref, n: int):
    if q_ref is None:
        return None
    try:
        Q = np.asarray(q_ref, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"q_ref must be (6,) or (N, 6) joint angles, got {q_ref!r}") from exc
    if Q.shape == (6,):
        Q = np.broadcast_to(Q, (n, 6))
    elif Q.shape != (n, 6):
        raise InvalidInputError(f"q_ref must have shape (6,) or ({n}, 6), got {Q.shape}")
    if not np.isfinite(Q).all():
        raise InvalidInputError("q_ref contains NaN or inf")
    return Q


# ============================================================================ replay guard
class BatchReplayWarning(UserWarning):
    """The per-pose solver's code differs from the version the vectorised replay follows;
    the affected poses are solved by ``arm.ik`` (still exact, slower)."""


def _replay_sources():
    """The per-pose code each vectorised path replays (see the module docstring)."""
    from . import analytic, exhaustive, subproblems
    from .newton import Newton

    S, V, O = _solver_mod.Solver, analytic.VirtualArm, exhaustive.OffsetScan
    sub = (subproblems.angles_for_dot, subproblems.rotate_onto, subproblems.perp,
           subproblems.dot, subproblems.cross, subproblems.matmul, subproblems.matTmul,
           subproblems.matvec, subproblems.rot, subproblems.wrap, analytic._rv)
    base = (S.ik, S._wrap_into_limits, S._to_world, Newton.solve, _solver_mod.parse_pose,
            _solver_mod._parse_fast)
    cold = base + (S._ordered_seeds, S._refine, S._paper_target, S.seed_branch, S._fits3,
                   S._seed_fits, _solver_mod._rot_T_tool, V.position, V.position_branch,
                   V._shoulder, V._elbow, V._theta2, V._wrist, V._wrist_angles, V.wrist_centre, V.solve_branch) + sub
    warm = base + (S._isolated,)
    scan = cold + (S._solve_all, S._repolish, S._same_solution, _solver_mod._same,
                   O.candidates, O._merge_roots, O._illinois, O._extremum, O.refine, O._f,
                   O.evaluate, O._evaluate, O._pose_constants, O.joint_angles,
                   exhaustive._rodrigues, exhaustive._angle_about, exhaustive._half_tests)
    return {"cold": cold, "warm": warm, "scan": scan}


def _fingerprint(funcs) -> str:
    """Hash of the code of ``funcs`` (their syntax trees without docstrings: comments and
    formatting do not count)."""
    import ast
    import hashlib
    import inspect
    import textwrap

    h = hashlib.sha256()
    for f in funcs:
        try:
            tree = ast.parse(textwrap.dedent(inspect.getsource(f)))
        except (OSError, TypeError, SyntaxError):  # pragma: no cover - no source available
            return "unavailable"
        for node in ast.walk(tree):
            body = getattr(node, "body", None)
            if (isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))
                    and body and isinstance(body[0], ast.Expr)
                    and isinstance(getattr(body[0], "value", None), ast.Constant)
                    and isinstance(body[0].value.value, str)):
                node.body = body[1:] or [ast.Pass()]
        h.update(ast.dump(tree, annotate_fields=False, include_attributes=False).encode())
    return h.hexdigest()[:16]


#: Fingerprints of the per-pose code the vectorised paths were written against.  When the
#: solver changes, the path whose fingerprint no longer matches is switched off (those
#: poses go to ``arm.ik``, with a BatchReplayWarning) until this module is brought up to
#: date: ``python -c "import offsetik.batch as b; print(b.replay_fingerprints())"``.
REPLAY_FINGERPRINTS = {"cold": "753005c0f27ccffe", "warm": "7613e52224e49e81", "scan": "c91afc10e570851e"}
_REPLAY_STATE: dict = {}


def replay_fingerprints() -> dict:
    """The current fingerprints of the per-pose code each vectorised path replays."""
    return {k: _fingerprint(v) for k, v in _replay_sources().items()}


def replay_status() -> dict:
    """Which vectorised paths are active: {"cold": bool, "warm": bool, "scan": bool}."""
    if not _REPLAY_STATE:
        import warnings

        now = replay_fingerprints()
        for k, v in now.items():
            _REPLAY_STATE[k] = v == REPLAY_FINGERPRINTS.get(k)
        stale = [k for k, v in _REPLAY_STATE.items() if not v]
        if stale:
            warnings.warn(
                "offsetik.batch: the per-pose solver code replayed by the vectorised "
                f"{', '.join(stale)} path(s) has changed; those poses are solved by arm.ik "
                "(results stay identical, only slower). Update offsetik/batch.py and "
                "REPLAY_FINGERPRINTS.", BatchReplayWarning, stacklevel=3)
    return dict(_REPLAY_STATE)


# ============================================================================ engine
class _Engine:
    """The vectorised replay of ``Solver.ik`` for one arm."""

    def __init__(self, arm):
        s = arm._solver()
        self.arm = arm
        self.solver = s
        self.va = s.virtual
        self.poe = poe_of(arm)
        self.kind = s.wrist.kind
        self.off_tool = tuple(s._off_tool)
        self.offset = any(self.off_tool)
        self.refine = self.offset and self.kind == "offset"
        self.w6 = s._w6
        self.lo = np.asarray(s._lower, float)
        self.hi = np.asarray(s._upper, float)
        self.mid = np.asarray(s._mid, float)
        self.tries = _solver_mod.COLD_TRIES if s.scan is not None else 8
        self.hess = getattr(s, "_hess_bound", None)
        status = replay_status()
        self.cold_ok = status["cold"]
        self.scan_ok = status["scan"] and s.scan is not None
        self.warm_ok = status["warm"] and self.hess is not None and hasattr(s, "_isolated")

    # ------------------------------------------------------------------ subproblems
    @staticmethod
    def _afd(w, u, v, delta, border):
        """``angles_for_dot`` on arrays (``u`` or ``v`` may be constant tuples)."""
        a = dot(w, u) * dot(w, v)
        A = dot(perp(u, w), v)
        B = dot(cross(w, u), v)
        rhs = delta - a
        if isinstance(A, float) and isinstance(B, float):
            r = math.hypot(A, B)
            phi = math.atan2(B, A)
            if r < _SUB_EPS:
                return phi + 0.0 * rhs, phi + 0.0 * rhs, np.abs(rhs)
            x = rhs / r
            if 0.25 * _SUB_EPS < r < 4.0 * _SUB_EPS:
                border |= True
        else:
            r = np.hypot(A, B)
            phi = np.arctan2(B, A)
            small = r < _SUB_EPS
            border |= (r > 0.25 * _SUB_EPS) & (r < 4.0 * _SUB_EPS)
            x = rhs / np.where(small, 1.0, r)
        ax = np.abs(x)
        border |= np.abs(ax - 1.0) < _CLAMP_BAND
        excess = np.where(x > 1.0, rhs - r, np.where(x < -1.0, -r - rhs, 0.0))
        g = np.arccos(np.clip(x, -1.0, 1.0))
        ta, tb = phi + g, phi - g
        if not isinstance(r, float):
            ta = np.where(small, phi, ta)
            tb = np.where(small, phi, tb)
            excess = np.where(small, np.abs(rhs), excess)
        return ta, tb, excess

    @staticmethod
    def _rotate_onto(w, u, v, border):
        """``rotate_onto`` on arrays: (θ, size)."""
        up = perp(u, w)
        vp = perp(v, w)
        s = dot(w, cross(up, vp))
        c = dot(up, vp)
        size = np.hypot(s, c)
        border |= (size > 0.25 * _SUB_EPS) & (size < 4.0 * _SUB_EPS)
        theta = np.where(size < _SUB_EPS, 0.0, np.arctan2(s, c))
        return theta, size

    @staticmethod
    def _wrap(t):
        x = np.fmod(t + math.pi, _TWO_PI)
        x = np.where(x <= 0.0, x + _TWO_PI, x)
        return x - math.pi

    def _fits(self, angles, border):
        """``Solver._fits3`` / ``_seed_fits`` on arrays: each angle within its limits by a turn."""
        ok = None
        for i, x in enumerate(angles):
            lo, hi = float(self.lo[i]), float(self.hi[i])
            xp = x + _TWO_PI
            xm = x - _TWO_PI
            f = ((lo <= x) & (x <= hi)) | ((lo <= xp) & (xp <= hi)) | ((lo <= xm) & (xm <= hi))
            near = np.zeros(np.shape(x), bool)
            for y in (x, xp, xm):
                near |= (np.abs(y - lo) < _FIT_BAND) | (np.abs(y - hi) < _FIT_BAND)
            border |= near
            ok = f if ok is None else ok & f
        return ok

    # ------------------------------------------------------------------ virtual arm
    def _wrist_centre(self, Rt, pt):
        va = self.va
        RG = matmul(Rt, _tr9(va.RM))
        pM = matvec(RG, va.pM)
        c = matvec(RG, va.c0)
        return RG, (c[0] + pt[0] - pM[0], c[1] + pt[1] - pM[1], c[2] + pt[2] - pM[2])

    def _position(self, ct, i1, i3, hint1, border):
        """``VirtualArm.position`` (i1, i3 None: all four branches) or ``position_branch``."""
        va = self.va
        w1, w2, w3 = va.w[:3]
        p1, p2 = va.p[0], va.p[1]
        v = (ct[0] - p1[0], ct[1] - p1[1], ct[2] - p1[2])
        t1a, t1b, e1 = self._afd(w1, w2, v, va._delta1, border)
        vp = perp(v, w1)
        vv = dot(vp, vp)
        sing = vv < 1e-24
        border |= (vv > 1e-25) & (vv < 1e-23)
        if np.any(sing):
            t1a = np.where(sing, hint1, t1a)
            t1b = np.where(sing, hint1, t1b)
        if i1 is None:
            t1s = (t1a, t1b)
        else:
            t1s = (np.where(i1 != 0, t1b, t1a),)
        out = []
        nx3, ny3 = va._nx3, va._ny3
        for t1 in t1s:
            q = _rv(w1, np.cos(t1), -np.sin(t1), v)
            q = (q[0] + p1[0] - p2[0], q[1] + p1[1] - p2[1], q[2] + p1[2] - p2[2])
            qp = perp(q, w2)
            D = np.sqrt(dot(qp, qp))
            e3 = np.maximum(np.maximum(0.0, D - (nx3 + ny3)), abs(nx3 - ny3) - D)
            t3a, t3b, _ = self._afd(w3, va._x3, va._y3,
                                    0.5 * (D * D - nx3 * nx3 - ny3 * ny3), border)
            t3s = (t3a, t3b) if i3 is None else (np.where(i3 != 0, t3b, t3a),)
            for t3 in t3s:
                a = _rv(w3, np.cos(t3), np.sin(t3), va._c0_p3)
                a = (a[0] + va._p3_p2[0], a[1] + va._p3_p2[1], a[2] + va._p3_p2[2])
                t2, _ = self._rotate_onto(w2, a, q, border)
                out.append((t1, t2, t3, e1 + e3))
        return out

    def _wrist(self, RG, t1, t2, t3, h4, flips, border):
        """``VirtualArm._wrist``: for each flip (0, 1 or a per-pose array) the 6 wrapped
        angles and the singular flag."""
        va = self.va
        w1, w2, w3, w4, w5, w6 = va.w
        c1, s1 = np.cos(t1), np.sin(t1)
        c2, s2 = np.cos(t2), np.sin(t2)
        c3, s3 = np.cos(t3), np.sin(t3)
        g6 = matvec(RG, w6)
        g6 = _rv(w1, c1, -s1, g6)
        g6 = _rv(w2, c2, -s2, g6)
        g6 = _rv(w3, c3, -s3, g6)
        z = matvec(RG, va._x6)
        z = _rv(w1, c1, -s1, z)
        z = _rv(w2, c2, -s2, z)
        z = _rv(w3, c3, -s3, z)
        t5a, t5b, _ = self._afd(w5, w6, w4, dot(w4, g6), border)
        q123 = (self._wrap(t1), self._wrap(t2), self._wrap(t3))
        out = []
        for j in flips:
            if isinstance(j, int):
                t5 = t5b if j else t5a
            else:
                t5 = np.where(j != 0, t5b, t5a)
            c5, s5 = np.cos(t5), np.sin(t5)
            t4, size = self._rotate_onto(w4, _rv(w5, c5, s5, w6), g6, border)
            singular = size < WRIST_SINGULAR
            border |= (size > 0.25 * WRIST_SINGULAR) & (size < 4.0 * WRIST_SINGULAR)
            if np.any(singular):
                t4 = np.where(singular, h4, t4)
            y = _rv(w4, np.cos(t4), -np.sin(t4), z)
            y = _rv(w5, c5, -s5, y)
            t6, _ = self._rotate_onto(w6, va._x6, y, border)
            out.append((q123 + (self._wrap(t4), self._wrap(t5), self._wrap(t6)), singular))
        return out

    def _solve_branch(self, Rt, pt, branch, h1, h4, border):
        RG, ct = self._wrist_centre(Rt, pt)
        (t1, t2, t3, _), = self._position(ct, branch >> 2, (branch >> 1) & 1, h1, border)
        return self._wrist(RG, t1, t2, t3, h4, (branch & 1,), border)[0]

    def _paper_target(self, Rt, pt):
        sh = matvec(Rt, self.off_tool)
        return (pt[0] - sh[0], pt[1] - sh[1], pt[2] - sh[2])

    def _refine_seed(self, Rt, pt, q, singular, branch, border):
        va = self.va
        x, y, z = self.w6
        for _ in range(_solver_mod.EXACT_REFINE):
            t6 = q[5]
            c, s = np.cos(t6), np.sin(t6)
            v = 1.0 - c
            R6 = (c + x * x * v, x * y * v - z * s, x * z * v + y * s,
                  x * y * v + z * s, c + y * y * v, y * z * v - x * s,
                  x * z * v - y * s, y * z * v + x * s, c + z * z * v)
            rotT = matTmul(va.RM, matmul(_tr9(R6), va.RM))
            o = matvec(rotT, self.off_tool)
            sh = matvec(Rt, o)
            q, singular = self._solve_branch(Rt, (pt[0] - sh[0], pt[1] - sh[1], pt[2] - sh[2]),
                                             branch, q[0], q[3], border)
        return q, singular

    # ------------------------------------------------------------------ limits
    def _wrap_limits(self, q, ref, border):
        """``Solver._wrap_into_limits`` on a (6, K) array; ``ref`` (6,) or (6, K)."""
        lo = self.lo[:, None]
        hi = self.hi[:, None]
        LT = _solver_mod.LIMIT_TOL
        centre = ref if ref.ndim == 2 else ref[:, None]
        f = (centre - q) / _TWO_PI
        rf = np.round(f)
        border |= (np.abs(np.abs(f - rf) - 0.5) < _HALF_BAND).any(axis=0)
        x = q + rf * _TWO_PI
        below = x < lo - LT
        above = x > hi + LT
        border |= ((np.abs(x - (lo - LT)) < _WRAP_BAND) | (np.abs(x - (hi + LT)) < _WRAP_BAND)).any(axis=0)
        anyb = (below | above).any(axis=0)
        viol = np.zeros(q.shape[1])
        if anyb.any():
            up = x + _TWO_PI
            down = x - _TWO_PI
            border |= ((below & (np.abs(up - (hi + LT)) < _WRAP_BAND))
                       | (above & (np.abs(down - (lo - LT)) < _WRAP_BAND))).any(axis=0)
            x2 = np.where(below & (up <= hi + LT), up, x)
            x2 = np.where(above & (down >= lo - LT), down, x2)
            worst = np.max(np.maximum(lo - x2, x2 - hi), axis=0)
            border |= anyb & (np.abs(worst - LT) < _WRAP_BAND)
            viol = np.where(anyb & (worst > LT), worst, 0.0)
            x = np.where(anyb[None, :], x2, x)
        return x, viol

    # ------------------------------------------------------------------ linear solve
    def _solve6(self, J, dx, bad):
        """dq = J⁻¹ dx for the (6 × 6 nested) component Jacobian; flags in ``bad`` the
        poses where the per-pose LU test (rcond > RCOND_MIN) cannot be guaranteed."""
        K = dx[0].shape[0]
        g = _get
        A = [[g(J, i, j) for j in range(3)] for i in range(3)]
        B = [[g(J, i, j) for j in range(3, 6)] for i in range(3)]
        C = [[g(J, i, j) for j in range(3)] for i in range(3, 6)]
        D = [[g(J, i, j) for j in range(3, 6)] for i in range(3, 6)]
        cofD, detD = _cof3(D)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            inv = 1.0 / detD
            Di = [[cofD[j][i] * inv for j in range(3)] for i in range(3)]
            X = [[Di[i][0] * C[0][k] + Di[i][1] * C[1][k] + Di[i][2] * C[2][k] for k in range(3)]
                 for i in range(3)]
            y = [Di[i][0] * dx[3] + Di[i][1] * dx[4] + Di[i][2] * dx[5] for i in range(3)]
            S = [[A[i][k] - (B[i][0] * X[0][k] + B[i][1] * X[1][k] + B[i][2] * X[2][k])
                  for k in range(3)] for i in range(3)]
            r = [dx[i] - (B[i][0] * y[0] + B[i][1] * y[1] + B[i][2] * y[2]) for i in range(3)]
            cofS, detS = _cof3(S)
            invS = 1.0 / detS
            x1 = [(cofS[0][i] * r[0] + cofS[1][i] * r[1] + cofS[2][i] * r[2]) * invS
                  for i in range(3)]
            x2 = [y[i] - (X[i][0] * x1[0] + X[i][1] * x1[1] + X[i][2] * x1[2]) for i in range(3)]
            # rcond₁ ≥ |det J| / (6 ‖J‖_F⁶)
            F2 = 0.0
            for i in range(6):
                for j in range(6):
                    e = J[i][j]
                    F2 = F2 + e * e
            lower = np.abs(detD * detS) / (6.0 * F2 * F2 * F2)
        dq = np.empty((6, K))
        for i in range(3):
            dq[i] = x1[i]
            dq[3 + i] = x2[i]
        # the block elimination where the wrist block is well conditioned and the cheap
        # bound certifies the LU step; LAPACK (and a tighter bound) elsewhere
        weak = ~(np.abs(detD) > _BLOCK_DET_MIN) | ~(lower > 1.001 * _newton_mod.RCOND_MIN)
        if weak.any():
            idx = np.nonzero(weak)[0]
            Jm = np.empty((idx.size, 6, 6))
            for i in range(6):
                for j in range(6):
                    e = J[i][j]
                    Jm[:, i, j] = e if isinstance(e, float) else e[idx]
            b = np.stack([d[idx] for d in dx], axis=1)
            dq[:, idx], unsure = self._solve_lapack(Jm, b)
            bad[idx] |= unsure
        return dq

    def _solve_lapack(self, Jm, b):
        """Newton steps for (k, 6, 6) Jacobians with LAPACK, choosing like ``Newton.solve``
        between the LU step (Eigen's rcond estimate > RCOND_MIN) and the damped
        least-squares step.  Returns the steps (6, k) and the poses where the choice cannot
        be certified from here."""
        rmin = _newton_mod.RCOND_MIN
        Ji, ok = _inv_batch(Jm)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            # certainly LU: rcond₁ ≥ 1 / (6 ‖J‖_F ‖J⁻¹‖_F), and Eigen's estimate ≥ rcond₁
            nJ = np.sqrt((Jm * Jm).sum(axis=(1, 2)))
            nJi = np.sqrt((Ji * Ji).sum(axis=(1, 2)))
            lu = ok & (1.0 / (6.0 * nJ * nJi) > 1.001 * rmin)
            # certainly damped: Eigen's estimate of ‖J⁻¹‖₁ is at least ‖J⁻¹ 1/n‖₁ and
            # 2‖J⁻¹ a‖₁ / 3n (its first and last probes), in the frame Newton works in
            Jw, Jwi = Jm, Ji
            if not self.arm._world_is_base:
                Qb = np.zeros((6, 6))
                Qb[:3, :3] = Qb[3:, 3:] = self.solver._Rwb
                Jw = Qb @ Jm
                Jwi = Ji @ Qb.T
            n1 = np.abs(Jw).sum(axis=1).max(axis=1)
            alt = np.array([(-1.0) ** i * (1.0 + i / 5.0) for i in range(6)])
            lb1 = np.abs(Jwi @ np.full(6, 1.0 / 6.0)).sum(axis=1)
            lb2 = 2.0 * np.abs(Jwi @ alt).sum(axis=1) / 18.0
            upper = 1.0 / (n1 * np.maximum(lb1, lb2))
            damp = ~ok | (upper < rmin / 1.001)
        unsure = ~lu & ~damp
        dq = np.einsum("kij,kj->ki", Ji, b)
        if damp.any():
            d = np.nonzero(damp)[0]
            Jd = Jm[d]
            JJt = Jd @ np.swapaxes(Jd, 1, 2)
            JJt += (_newton_mod.DAMPING * _newton_mod.DAMPING) * np.eye(6)
            y = np.linalg.solve(JJt, b[d][:, :, None])[:, :, 0]
            dq[d] = np.einsum("kji,kj->ki", Jd, y)
        return dq.T, unsure

    # ------------------------------------------------------------------ Newton
    def _newton(self, q0, Rt, pt, tol, max_iter, bad, band=None):
        """``Newton.solve`` for all columns of ``q0`` (6, K) towards base-frame targets
        ``Rt`` (9, K) row-major and ``pt`` (3, K).  Poses whose path the per-pose code could
        take differently are flagged in ``bad`` (and dropped); ``band`` is the margin of the
        convergence test (default ``_ERR_BAND``)."""
        band = _ERR_BAND if band is None else band
        K = q0.shape[1]
        q_out = q0.copy()
        it_out = np.zeros(K, np.int64)
        pe_out = np.full(K, np.inf)
        oe_out = np.full(K, np.inf)
        idx = np.arange(K)
        qa = q0.copy()
        Ra, pa = Rt, pt
        n = 0
        max_step = _newton_mod.MAX_STEP
        check = _newton_mod._CHECK_STEP
        while idx.size:
            need_j = n < max_iter
            R, p, J = self.poe.evaluate(qa, jacobian=need_j)
            dp = (pa[0] - p[0], pa[1] - p[1], pa[2] - p[2])
            Mt = tuple(tuple(R[0][j] * Ra[k] + R[1][j] * Ra[3 + k] + R[2][j] * Ra[6 + k]
                             for k in range(3)) for j in range(3))
            rv = log3(Mt)
            perr = np.sqrt(dp[0] * dp[0] + dp[1] * dp[1] + dp[2] * dp[2])
            oerr = np.sqrt(rv[0] * rv[0] + rv[1] * rv[1] + rv[2] * rv[2])
            e = perr + oerr
            flag = np.abs(e - tol) < band
            stop = (e < tol) | flag
            if not need_j:
                stop[:] = True
            if stop.any():
                s = idx[stop]
                q_out[:, s] = qa[:, stop]
                it_out[s] = n
                pe_out[s] = perr[stop]
                oe_out[s] = oerr[stop]
                bad[s] |= flag[stop]
            if stop.all():
                break
            dx = (dp[0], dp[1], dp[2],
                  R[0][0] * rv[0] + R[0][1] * rv[1] + R[0][2] * rv[2],
                  R[1][0] * rv[0] + R[1][1] * rv[1] + R[1][2] * rv[2],
                  R[2][0] * rv[0] + R[2][1] * rv[1] + R[2][2] * rv[2])
            sbad = np.zeros(e.shape[0], bool)
            with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
                dq = self._solve6(J, dx, sbad)
                big = e > check
                sbad |= np.abs(e - check) < _ERR_BAND
                m = np.abs(dq).max(axis=0)
                fin = np.isfinite(m)
                scale = np.where(big & fin & (m > max_step), max_step / np.where(fin, m, 1.0), 1.0)
                dq = dq * scale
            nonfin = ~fin
            # the per-pose loop returns at once on a non-finite step; leave those to it
            sbad |= nonfin
            keep = ~stop & ~sbad
            if sbad.any():
                s = idx[sbad & ~stop]
                bad[s] = True
            qa = qa + dq
            n += 1
            if not keep.all():
                idx = idx[keep]
                qa = qa[:, keep]
                Ra = Ra[:, keep]
                pa = pa[:, keep]
        return q_out, it_out, pe_out, oe_out

    # ------------------------------------------------------------------ cold
    def cold(self, T, tol, max_iter, seed, out, rows):
        """Solve poses ``T`` (K, 4, 4) on the vectorised path; writes the solved rows of
        ``out`` (indexed by ``rows``).

        Returns ``(left, exhausted)``: the poses not solved here, and among them those whose
        every first-pass seed failed (cleanly decided), for which ``arm.ik`` goes on to the
        complete search (:meth:`scan_first`); the others are left to ``arm.ik``."""
        K = T.shape[0]
        border = np.zeros(K, bool)
        Rt9 = np.ascontiguousarray(T[:, :3, :3].reshape(K, 9).T)
        pt3 = np.ascontiguousarray(T[:, :3, 3].T)
        Rt = tuple(Rt9)
        pt = tuple(pt3)
        tgt = self._paper_target(Rt, pt) if self.offset else pt
        RG, ct = self._wrist_centre(Rt, tgt)
        pos = self._position(ct, None, None, 0.0, border)
        P3 = np.array([pk[:3] for pk in pos])  # (4, 3, K) raw θ1, θ2, θ3
        f3 = np.stack([self._fits(pk[:3], border) for pk in pos])  # (4, K)
        # rank of the position branches: fitting ones first, each group in index order
        pkey = np.where(f3, 0, 4) + np.arange(4)[:, None]
        porder = np.argsort(pkey, axis=0)
        ar = np.arange(K)
        # Like Solver._ordered_seeds, compute the wrist angles lazily: the first seed is a
        # flip of the first-ranked position branch for nearly every pose.
        k0 = porder[0]
        t123 = P3[k0, :, ar].T  # (3, K)
        RGk = tuple(RG)
        first = self._wrist(RGk, t123[0], t123[1], t123[2], 0.0, (0, 1), border)
        fit0 = [self._fits(qs, border) for qs, _ in first]
        b0 = np.where(fit0[0], 2 * k0, np.where(fit0[1], 2 * k0 + 1, -1))
        S0 = np.where(fit0[0], 0, 1)
        q_first = np.where(S0[None, :] == 0, np.array(first[0][0]), np.array(first[1][0]))
        s_first = np.where(S0 == 0, first[0][1], first[1][1])
        order = np.full((8, K), -1)
        SQ = None  # (8, 6, K) seeds and (8, K) singular flags, for the poses that need them
        SS = None
        full = np.zeros(K, bool)

        def full_order(idx):
            nonlocal SQ, SS
            if SQ is None:
                SQ = np.zeros((8, 6, K))
                SS = np.zeros((8, K), bool)
            sub = lambda x: x[idx]
            RGs = tuple(sub(x) for x in RG)
            bsub = np.zeros(idx.size, bool)
            for k in range(4):
                t1, t2, t3, _ = (sub(x) for x in pos[k])
                for j, (qs, sing) in enumerate(self._wrist(RGs, t1, t2, t3, 0.0, (0, 1), bsub)):
                    SQ[2 * k + j][:, idx] = np.array(qs)
                    SS[2 * k + j, idx] = sing
            fit8 = np.stack([self._fits(tuple(SQ[b][:, idx]), bsub) for b in range(8)])
            prank = np.empty((4, idx.size), int)
            np.put_along_axis(prank, porder[:, idx], np.arange(4)[:, None].repeat(idx.size, axis=1),
                              axis=0)
            bidx = np.arange(8)
            key = np.where(fit8, 2 * prank[bidx >> 1] + (bidx & 1)[:, None], 8 + bidx[:, None])
            order[:, idx] = np.argsort(key, axis=0)
            border[idx] |= bsub
            full[idx] = True

        need = np.nonzero(b0 < 0)[0]
        if need.size:
            full_order(need)
        done = np.zeros(K, bool)
        bad = border
        cold_iter = min(int(max_iter), _solver_mod.COLD_ITER)
        spherical = self.kind == "spherical"
        for t in range(min(self.tries, 8)):
            act = np.nonzero(~done & ~bad)[0]
            if act.size == 0:
                break
            if t == 0:
                lazy = b0[act] >= 0
                br = np.where(lazy, b0[act], order[0, act])
                q0 = q_first[:, act]
                sing = s_first[act]
                if not lazy.all():
                    fl = np.nonzero(~lazy)[0]
                    q0 = q0.copy()
                    q0[:, fl] = SQ[br[fl], :, act[fl]].T
                    sing = sing.copy()
                    sing[fl] = SS[br[fl], act[fl]]
                q0 = np.ascontiguousarray(q0)
            else:
                nf = act[~full[act]]
                if nf.size:
                    full_order(nf)
                    act = act[~bad[act]]
                    if act.size == 0:
                        break
                br = order[t, act]
                q0 = SQ[br, :, act].T.copy()  # (6, k)
                sing = SS[br, act]
            Rs = Rt9[:, act]
            ps = pt3[:, act]
            lbad = np.zeros(act.size, bool)
            if self.refine and seed == "exact":
                qt, sing = self._refine_seed(tuple(Rs), tuple(ps), tuple(q0), sing, br, lbad)
                q0 = np.array(qt)
            q, it, pe, oe = self._newton(q0, Rs, ps, tol, cold_iter, lbad)
            qw, viol = self._wrap_limits(q, self.mid, lbad)
            ok = (pe + oe < tol) & (viol == 0.0) & ~lbad
            if lbad.any():
                # too close to call here: replay this try with the per-pose code
                for k in np.nonzero(lbad)[0]:
                    res = self._scalar_try(T[act[k]], int(br[k]), seed, tol, cold_iter)
                    if res is None:
                        continue  # failed: on to the next seed, as arm.ik does
                    qw[:, k], it[k], pe[k], oe[k], sing[k] = res
                    ok[k] = True
            if ok.any():
                sel = act[ok]
                r = rows[sel]
                out["q"][r] = qw[:, ok].T
                out["iterations"][r] = it[ok]
                out["position_error"][r] = pe[ok]
                out["orientation_error"][r] = oe[ok]
                out["branch"][r] = _VIRTUAL0 + br[ok]
                if spherical:
                    out["reason"][r] = np.where(it[ok] == 0, _ANALYTIC, _CONVERGED)
                else:
                    out["reason"][r] = _CONVERGED
                out["singular"][r] = sing[ok]
                out["success"][r] = True
                out["complete"][r] = True
                done[sel] = True
        return ~done, ~done & ~bad

    def _scalar_try(self, T, branch, seed, tol, cold_iter):
        """One try of ``Solver.ik``'s first pass done by the per-pose code (the exact
        seed of ``branch``, ``Newton.solve``, the wrap): the converged in-limit result as
        (q, iterations, position_error, orientation_error, singular), or None."""
        s = self.solver
        R = np.ascontiguousarray(T[:3, :3])
        p = T[:3, 3].copy()
        Rw, pw = s._to_world(R, p)
        Rt = tuple(R.ravel().tolist())
        pt = tuple(p.tolist())
        sd = s.seed_branch(Rt, pt, branch, seed)
        q, it, pe, oe = s.newton.solve(np.array(sd.q), Rw, pw, tol, cold_iter)
        if pe + oe < tol:
            qw, viol = s._wrap_into_limits(q)
            if viol == 0.0:
                return qw, it, pe, oe, sd.singular
        return None

    # ------------------------------------------------------------------ warm
    def warm(self, T, Qr, tol, max_iter, out, rows, nearest=True):
        """The q_ref path of ``Solver.ik`` on arrays; returns the mask left to ``arm.ik``.

        With ``nearest`` only results certified nearest by ``Solver._isolated`` are
        accepted here; without, every converged in-limit result within WARM_RADIUS."""
        K = T.shape[0]
        if not self.warm_ok:
            return np.ones(K, bool)
        bad = np.zeros(K, bool)
        Rt9 = np.ascontiguousarray(T[:, :3, :3].reshape(K, 9).T)
        pt3 = np.ascontiguousarray(T[:, :3, 3].T)
        qr = np.ascontiguousarray(Qr.T)
        q, it, pe, oe = self._newton(qr.copy(), Rt9, pt3, tol, int(max_iter), bad)
        conv = (pe + oe < tol) & ~bad
        qw, viol = self._wrap_limits(q, qr, bad)
        d = qw - qr
        dist = np.sqrt((d * d).sum(axis=0))
        radius = _solver_mod.WARM_RADIUS
        bad |= np.abs(dist - radius) < _WRAP_BAND
        cand = conv & (viol == 0.0) & ~bad & (dist <= radius)
        accept = np.zeros(K, bool)
        singular = np.zeros(K, bool)
        rest = np.nonzero(cand)[0]
        if rest.size:
            J = self.poe.jacobian(q[:, rest].T)
            smin = np.linalg.svd(J, compute_uv=False)[:, -1]
            lim = 0.5 * smin / self.hess
            d = dist[rest]
            if nearest:
                near = (d != 0.0) & (np.abs(d - lim) <= 1e-9 * np.maximum(lim, 1e-12))
                take = d <= lim
            else:
                near = np.zeros(rest.size, bool)
                take = np.ones(rest.size, bool)
            sig = getattr(_solver_mod, "SINGULAR_SIGMA", None)
            if sig is not None:
                near |= np.abs(smin - sig) <= 1e-9 * sig + 1e-15
                singular[rest] = smin < sig
            bad[rest[near]] = True
            accept[rest[take & ~near]] = True
        if accept.any():
            r = rows[accept]
            out["q"][r] = qw[:, accept].T
            out["iterations"][r] = it[accept]
            out["position_error"][r] = pe[accept]
            out["orientation_error"][r] = oe[accept]
            out["branch"][r] = _Q_REF
            out["reason"][r] = _CONVERGED
            out["singular"][r] = singular[accept]
            out["success"][r] = True
            out["complete"][r] = True
        return ~accept


    # ------------------------------------------------------------------ θ6 scan
    def scan_first(self, T, tol, max_iter, out, rows):
        """``Solver._solve_all(…, q_ref=None)[0]`` for offset wrists, vectorised over poses:
        the first solution, in scan order, of the complete θ6 search, which is what
        ``arm.ik`` returns when none of the first-pass seeds converged within the limits.

        Poses the replay does not cover (families, exact zeros or minima of f on the grid,
        no scan root, nothing converged) or where a decision is too close to call are left
        to ``arm.ik``; returns that mask."""
        from . import exhaustive as X

        sc = self.solver.scan
        P = T.shape[0]
        left = np.ones(P, bool)
        if sc is None or P == 0:
            return left
        for a in range(0, P, _SCAN_POOL):
            b = min(P, a + _SCAN_POOL)
            left[a:b] = self._scan_block(X, sc, T[a:b], tol, max_iter, out, rows[a:b])
        return left

    def _scan_block(self, X, sc, T, tol, max_iter, out, rows):
        P = T.shape[0]
        route = np.zeros(P, bool)  # left to arm.ik
        R = T[:, :3, :3]
        p = T[:, :3, 3]
        L = R @ sc.RM.T
        Kmat = L @ sc._Kbase
        Kmat[:, :, 0] += p - sc.p[0]
        Bmat = L @ sc._Bbase
        consts = (Kmat, Bmat)
        cand = self._scan_candidates(X, sc, R, p, consts, route)
        if cand is None:
            return np.ones(P, bool)
        pi_, bi, ct6, cbr, brk = cand
        Q, ex = self._scan_angles(X, sc, consts, L, pi_, ct6, bi)
        route[pi_[np.abs(ex - _solver_mod.SCAN_EXCESS_TOL) < 1e-11]] = True
        redo = (ex > _solver_mod.SCAN_EXCESS_TOL) & (cbr >= 0)
        if redo.any():
            r = np.nonzero(redo)[0]
            k = cbr[r]
            t6r = self._illinois(sc, consts, brk[0][k], brk[1][k], brk[2][k], brk[3][k],
                                 brk[4][k], brk[5][k], X.REFINE_ITERS, P, route)
            Q2, ex2 = self._scan_angles(X, sc, consts, L, pi_[r], t6r, bi[r])
            Q[r] = Q2
            ex[r] = ex2
        route[pi_[np.abs(ex - _solver_mod.MERGE_EXCESS) < 1e-11]] = True
        keep = ex <= _solver_mod.MERGE_EXCESS
        # a pose without any start goes to the virtual seeds: left to arm.ik
        has = np.zeros(P, bool)
        has[pi_[keep]] = True
        route |= ~has
        sel = np.nonzero(keep & ~route[pi_])[0]
        if sel.size == 0:
            return np.ones(P, bool)
        sp = pi_[sel]  # pose of each start, starts in scan order within a pose
        sb = bi[sel]
        Rt9 = np.ascontiguousarray(T[:, :3, :3].reshape(P, 9).T)
        pt3 = np.ascontiguousarray(T[:, :3, 3].T)
        nbad = np.zeros(sel.size, bool)
        q, it, pe, oe = self._newton(np.ascontiguousarray(Q[sel].T), Rt9[:, sp], pt3[:, sp],
                                     tol, int(max_iter), nbad)
        # --- Solver._repolish: roots not polished, polished slowly, or two roots on one
        # configuration are refined to full precision and polished again
        conv = pe + oe < tol
        inb = cbr[sel] >= 0  # only the scan's bracketed roots are repolished
        slow = (~conv | (it > _solver_mod.SLOW_POLISH)) & inb
        again = slow.copy()
        starts_of = np.split(np.arange(sel.size), np.flatnonzero(np.diff(sp)) + 1)
        starts_of_pose = {int(sp[ks[0]]): ks for ks in starts_of}
        for ks in starts_of:
            good = ks[conv[ks] & ~slow[ks]]
            if good.size < 2:
                continue
            d = np.abs(q[:, good][:, :, None] - q[:, good][:, None, :]) % _TWO_PI
            d = np.minimum(d, _TWO_PI - d).max(axis=0)  # (g, g)
            iu = np.triu_indices(good.size, 1)
            dd = d[iu]
            tol_d = _solver_mod.DEDUP_TOL
            if (np.abs(dd - tol_d) < 1e-3 * tol_d).any():
                route[sp[ks[0]]] = True
            same = dd < tol_d
            if same.any():
                again[good[iu[0][same]]] = True
                again[good[iu[1][same]]] = True
        again &= inb & ~route[sp]
        if again.any():
            g = np.nonzero(again)[0]
            j = sel[g]
            k = cbr[j]
            t6g = self._illinois(sc, consts, brk[0][k], brk[1][k], brk[2][k], brk[3][k],
                                 brk[4][k], brk[5][k], X.REFINE_ITERS, P, route)
            Qg, _ = self._scan_angles(X, sc, consts, L, pi_[j], t6g, bi[j])
            gb = np.zeros(g.size, bool)
            q2, it2, pe2, oe2 = self._newton(np.ascontiguousarray(Qg.T), Rt9[:, sp[g]],
                                             pt3[:, sp[g]], tol, int(max_iter), gb)
            # (Solver._repolish keeps a converged first result when the second polish lands
            # on another start's configuration: such poses go to the per-pose scan)
            q_old, conv_old = q[:, g].copy(), conv[g]
            q[:, g], it[g], pe[g], oe[g] = q2, it2, pe2, oe2
            nbad[g] |= gb
            conv_new = pe + oe < tol
            for m_, s_ in enumerate(g.tolist()):
                if not conv_old[m_] or route[sp[s_]]:
                    continue
                ks = starts_of_pose[sp[s_]]
                others = [x for x in ks if x != s_ and conv_new[x]]
                if others:
                    tol_d = _solver_mod.DEDUP_TOL
                    d = np.abs(q[:, others] - q[:, [s_]]) % _TWO_PI
                    d = np.minimum(d, _TWO_PI - d).max(axis=0)
                    d0 = np.abs(q[:, others] - q_old[:, [m_]]) % _TWO_PI
                    d0 = np.minimum(d0, _TWO_PI - d0).max(axis=0)
                    # (the first result already a duplicate: it is not restored)
                    if (d < 2.0 * tol_d).any() and not (d0 < 0.5 * tol_d).any():
                        route[sp[s_]] = True
        # --- Solver._solve_all: roots converged to between POLISH_BELOW·tol and tol get two
        # more steps, kept when they reduce the error
        pol = getattr(_solver_mod, "POLISH_BELOW", None)
        if pol is not None:
            err = pe + oe
            lim = pol * tol
            route[sp[np.abs(err - lim) < _POLISH_BAND]] = True
            g = np.nonzero((err >= lim) & (err < tol) & ~route[sp])[0]
            if g.size:
                gb = np.zeros(g.size, bool)
                q2, it2, pe2, oe2 = self._newton(np.ascontiguousarray(q[:, g]), Rt9[:, sp[g]],
                                                 pt3[:, sp[g]], lim, 2, gb, _POLISH_BAND)
                e2 = pe2 + oe2
                route[sp[g[np.abs(e2 - err[g]) < _POLISH_BAND]]] = True
                nbad[g] |= gb
                b = e2 < err[g]
                gg = g[b]
                q[:, gg], it[gg], pe[gg], oe[gg] = q2[:, b], it[gg] + it2[b], pe2[b], oe2[b]
        # --- the first start that converged within the limits, replaced (as in
        # Solver._solve_all) by a later start reaching the same configuration more exactly
        route[sp[nbad]] = True
        wbad = np.zeros(sel.size, bool)
        qw, viol = self._wrap_limits(q, self.mid, wbad)
        ok = (pe + oe < tol) & (viol == 0.0)
        solver = self.solver
        clip_tol = getattr(_solver_mod, "CLIP_TOL", None)
        if clip_tol is not None:
            # a converged start just outside a limit (a singular pose on a limit) is clipped
            # onto it and kept when it still solves the pose, as Solver._solve_all does
            near_lim = (pe + oe < tol) & (viol > 0.0)
            route[sp[near_lim & (np.abs(viol - clip_tol) < 1e-11)]] = True
            for k in np.nonzero(near_lim & (viol <= clip_tol))[0]:
                pose = sp[k]
                Rw, pw = solver._to_world(np.ascontiguousarray(T[pose, :3, :3]), T[pose, :3, 3].copy())
                qc, pc, oc = solver._onto_limits(qw[:, k], Rw, pw, tol)
                if abs(pc + oc - tol) < _ERR_BAND:
                    route[pose] = True
                if pc + oc < tol:
                    qw[:, k], pe[k], oe[k], ok[k] = qc, pc, oc, True
        err = pe + oe
        margin = getattr(_solver_mod, "REPLACE_MARGIN", 0.0)
        band = _POLISH_BAND if margin else _SAME_ERR_BAND
        first = np.full(P, -1)
        for ks in starts_of:
            pose = sp[ks[0]]
            if route[pose]:
                continue
            if wbad[ks].any():
                route[pose] = True  # a too-close-to-call wrap
                continue
            valid = ks[ok[ks]]
            if valid.size == 0:
                continue
            rep = valid[0]
            if valid.size > 1:
                Rw, pw = solver._to_world(np.ascontiguousarray(T[pose, :3, :3]), T[pose, :3, 3].copy())
                for k in valid[1:]:
                    if solver._same_solution(qw[:, k], qw[:, rep], Rw, pw, tol):
                        gain = err[rep] - err[k] - margin
                        if abs(gain) < band:
                            route[pose] = True  # which one is "more exact" is round-off
                            break
                        if gain > 0.0:
                            rep = k
            first[pose] = rep
        done = (first >= 0) & ~route
        if done.any():
            poses = np.nonzero(done)[0]
            k = first[poses]
            r = rows[poses]
            out["q"][r] = qw[:, k].T
            out["iterations"][r] = it[k]
            out["position_error"][r] = pe[k]
            out["orientation_error"][r] = oe[k]
            out["branch"][r] = _BRANCH_CODE["scan:0"] + sb[k]
            out["reason"][r] = _CONVERGED
            out["singular"][r] = False
            out["success"][r] = True
            out["complete"][r] = self.kind != "general"
        return ~done

    def _grid_f(self, sc, Kmat, Bmat):
        """f, the reach excess and the shoulder and elbow margins (OffsetScan's ``_m1`` and
        ``_m3``) on the θ6 grid, (m, 4, n) each, for m poses.

        The same function as ``OffsetScan._evaluate`` written with the cosines and sines of
        θ1, θ2, θ3 obtained algebraically (no trigonometric call per sample) and the parts
        shared by the branches computed once.  It agrees with the per-pose evaluation to
        round-off; the scan's decisions that round-off could change (samples near zero,
        near-ties of neighbouring samples) are routed to the per-pose scan by the caller."""
        m = Kmat.shape[0]
        n = sc.grid
        c6 = sc.cos[None, :]
        s6 = sc.sin[None, :]

        def comb(M, i):  # row i of M·(1, cos θ6, sin θ6): (m, n)
            return M[:, i, 0:1] + c6 * M[:, i, 1:2] + s6 * M[:, i, 2:3]

        vx, vy, vz = comb(Kmat, 0), comb(Kmat, 1), comb(Kmat, 2)
        gx, gy, gz = comb(Bmat, 0), comb(Bmat, 1), comb(Bmat, 2)
        (w1x, w1y, w1z), (w2x, w2y, w2z) = sc._wt[0], sc._wt[1]
        ax, ay, az = (float(x) for x in sc.w2p)
        bx, by, bz = (float(x) for x in sc.w1xw2)
        A1 = ax * vx + ay * vy + az * vz
        Bb = bx * vx + by * vy + bz * vz
        vw1 = w1x * vx + w1y * vy + w1z * vz
        r1 = np.hypot(A1, Bb)
        rhs1 = sc.delta1 - sc.w12 * vw1
        ok1 = r1 > 0.0
        rs = np.where(ok1, r1, 1.0)
        cphi = np.where(ok1, A1 / rs, 1.0)
        sphi = np.where(ok1, Bb / rs, 0.0)
        x1 = np.clip(rhs1 / np.maximum(r1, 1e-300), -1.0, 1.0)
        y1 = np.sqrt(np.maximum(1.0 - x1 * x1, 0.0))
        # w1 × v
        cx = w1y * vz - w1z * vy
        cy = w1z * vx - w1x * vz
        cz = w1x * vy - w1y * vx
        px, py, pz = (float(x) for x in sc.p1p2)
        nx3, ny3 = sc.nx3, sc.ny3
        cp3, sp3 = math.cos(sc.phi3), math.sin(sc.phi3)
        (Ac, As, A0) = (sc._Amat[:, 0], sc._Amat[:, 1], sc._Amat[:, 2])
        (Uc, Us, U0) = (sc._Umat[:, 0], sc._Umat[:, 1], sc._Umat[:, 2])
        F = np.empty((m, 4, n))
        E = np.empty((m, 4, n))
        M1 = np.empty((m, 4, n))
        M3 = np.empty((m, 4, n))
        m1 = r1 - np.abs(rhs1)
        for k1, sg1 in ((0, 1.0), (1, -1.0)):
            c1 = cphi * x1 - sg1 * sphi * y1
            n1 = sphi * x1 + sg1 * cphi * y1
            h = vw1 * (1.0 - c1)
            qx = vx * c1 - cx * n1 + w1x * h + px
            qy = vy * c1 - cy * n1 + w1y * h + py
            qz = vz * c1 - cz * n1 + w1z * h + pz
            k = w2x * qx + w2y * qy + w2z * qz
            qx, qy, qz = qx - k * w2x, qy - k * w2y, qz - k * w2z
            D2 = qx * qx + qy * qy + qz * qz
            D = np.sqrt(D2)
            m3 = np.minimum((nx3 + ny3) - D, D - abs(nx3 - ny3))
            exc = np.maximum(-m1, 0.0) + np.maximum(-m3, 0.0)
            x3 = np.clip((0.5 / sc.r3) * (D2 - nx3 * nx3 - ny3 * ny3), -1.0, 1.0)
            y3 = np.sqrt(np.maximum(1.0 - x3 * x3, 0.0))
            for k3, sg3 in ((0, 1.0), (1, -1.0)):
                c3 = cp3 * x3 - sg3 * sp3 * y3
                n3 = sp3 * x3 + sg3 * cp3 * y3
                a_x = Ac[0] * c3 + As[0] * n3 + A0[0]
                a_y = Ac[1] * c3 + As[1] * n3 + A0[1]
                a_z = Ac[2] * c3 + As[2] * n3 + A0[2]
                k = w2x * a_x + w2y * a_y + w2z * a_z
                a_x, a_y, a_z = a_x - k * w2x, a_y - k * w2y, a_z - k * w2z
                # t2 = atan2(q·(w2 × a), a·q)
                trip = (qx * (w2y * a_z - w2z * a_y) + qy * (w2z * a_x - w2x * a_z)
                        + qz * (w2x * a_y - w2y * a_x))
                dt = a_x * qx + a_y * qy + a_z * qz
                hh = np.hypot(trip, dt)
                ok2 = hh > 0.0
                hs = np.where(ok2, hh, 1.0)
                c2 = np.where(ok2, dt / hs, 1.0)
                n2 = np.where(ok2, trip / hs, 0.0)
                ux = Uc[0] * c3 + Us[0] * n3 + U0[0]
                uy = Uc[1] * c3 + Us[1] * n3 + U0[1]
                uz = Uc[2] * c3 + Us[2] * n3 + U0[2]
                # u = R2 u, then R1 u (Rodrigues)
                for (wx, wy, wz), cc, ss in (((w2x, w2y, w2z), c2, n2), ((w1x, w1y, w1z), c1, n1)):
                    hu = (wx * ux + wy * uy + wz * uz) * (1.0 - cc)
                    ux, uy, uz = (ux * cc + (wy * uz - wz * uy) * ss + wx * hu,
                                  uy * cc + (wz * ux - wx * uz) * ss + wy * hu,
                                  uz * cc + (wx * uy - wy * ux) * ss + wz * hu)
                b = 2 * k1 + k3
                F[:, b] = ux * gx + uy * gy + uz * gz - sc.w45
                E[:, b] = exc
                M1[:, b] = m1
                M3[:, b] = m3
        return F, E, M1, M3

    def _scan_candidates(self, X, sc, R, p, consts, route):
        """``OffsetScan.candidates`` for several poses: the roots of f in the order the
        per-pose call lists them, as arrays (pose, branch, θ6, bracket index or −1) and the
        brackets (pose, a, b, fa, fb, branch) that ``refine`` restarts from.  Poses with a
        family or an exact zero on the grid, and those where a decision is too close to
        call, are marked in ``route``; returns None when no pose has a candidate."""
        Kmat, Bmat = consts
        P = R.shape[0]
        n = sc.grid
        basis = sc._grid_basis
        step = 2.0 * math.pi / n
        th = sc.theta
        sgc = []  # sign-change brackets (pose, b, i)
        mins = []  # (pose, b, i, start offset, end offset)
        arcs = []  # (pose, b, partner, i, j, d, shoulder)
        for a in range(0, P, _SCAN_BATCH):  # the grid, a few poses at a time
            b = min(P, a + _SCAN_BATCH)
            F, E, M1, M3 = self._grid_f(sc, Kmat[a:b], Bmat[a:b])
            # decisions on the grid that the round-off of the fast evaluation (_GRID_ERR)
            # could change: those poses get the exact per-pose grid (OffsetScan._evaluate)
            unsure = self._grid_unsure(X, F, E, M1, step * sc._radius)
            for i in np.nonzero(unsure)[0]:
                Km, Bm = sc._pose_constants(R[a + i], p[a + i])
                f, e = sc._evaluate(Km @ basis, Bm @ basis, sc._grid_s1, sc._grid_s3, False)
                F[i] = f.reshape(4, n)
                E[i] = e.reshape(4, n)
                M1[i] = np.asarray(sc._m1).reshape(4, n)
                M3[i] = np.asarray(sc._m3).reshape(4, n)
            absF = np.abs(F)
            Fn = np.roll(F, -1, axis=2)
            Fp = np.roll(F, 1, axis=2)
            absP, absN = np.abs(Fp), np.abs(Fn)
            valid = E <= 1e-12
            # left to the per-pose scan: a family or exact zeros on the grid, the unreachable
            # certificate (then nothing is polished)
            rt = E.min(axis=(1, 2)) > 2.0 * step * sc._radius + 1e-12
            rt |= ((absF < X.FAMILY_TOL).sum(axis=2) >= X.FAMILY_MIN).any(axis=1)
            rt |= (F == 0.0).any(axis=(1, 2))
            route[a:b] |= rt
            ok = ~rt[:, None, None]
            pk, bk, ik = np.nonzero(((F * Fn) < 0.0) & ok)
            sgc.append(np.stack([pk + a, bk, ik]))
            # branch merges (arcs); each pair once, b the lower branch
            for d in (1, -1):
                nb = np.roll(valid, -d, axis=2)
                for q_, b_, i_ in zip(*np.nonzero(valid & ~nb & ok)):
                    j_ = (i_ + d) % n
                    partner = b_ ^ 2 if M1[q_, b_, j_] < 0.0 else b_ ^ 1
                    if partner < b_ or not valid[q_, partner, i_]:
                        continue
                    fb_, fp_ = F[q_, b_, i_], F[q_, partner, i_]
                    if fb_ * fp_ < 0.0 or min(abs(fb_), abs(fp_)) < X.MERGE_F:
                        arcs.append((q_ + a, b_, partner, i_, j_, d, partner == b_ ^ 2))
            # local minima of |f| and branch ends where |f| decreases
            is_min = (absF <= absP) & (absF <= absN) & (F * Fp > 0) & (F * Fn > 0)
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                curv = Fp - 2.0 * F + Fn
                f_est = F - (Fn - Fp) ** 2 / (8.0 * curv)
                # (a sample closer to zero than the curvature term is searched whatever
                # the parabola says)
                promising = is_min & ((np.sign(F) * f_est < X.MIN_MARGIN * absF)
                                      | (absF < np.abs(curv))) & ok
            vn, vp = np.roll(valid, -1, axis=2), np.roll(valid, 1, axis=2)
            end_hi = valid & ~vn & vp & (absF < absP) & (F * Fp > 0) & (absF < X.MERGE_F) & ok
            end_lo = valid & ~vp & vn & (absF < absN) & (F * Fn > 0) & (absF < X.MERGE_F) & ok
            for mask, o1, o2, grp in ((promising, -1, 1, 0), (end_hi, -1, 0, 1), (end_lo, 0, 1, 2)):
                q_, b_, i_ = np.nonzero(mask)
                if q_.size:
                    mins.append(np.stack([q_ + a, b_, i_, np.full(q_.size, o1),
                                          np.full(q_.size, o2), np.full(q_.size, grp)]))
        sgc = np.concatenate(sgc, axis=1) if sgc else np.zeros((3, 0), int)
        # candidate lists, built pose by pose in the per-pose order
        touch, merge_touch, merge_roots = [], [], []
        # --- minima (extremum search): touching roots, or root pairs (two brackets)
        mm = np.concatenate(mins, axis=1) if mins else np.zeros((6, 0), int)
        if mm.shape[1]:
            # per pose: promising, then edge-high, then edge-low, each in (b, i) order
            o = np.lexsort((mm[2], mm[1], mm[5], mm[0]))
            mm = mm[:, o]
            mq, mb, mi, o1, o2 = mm[0], mm[1], mm[2], mm[3], mm[4]
            fs = self._scan_f_cs(sc, consts, mq, sc.cos[mi], sc.sin[mi], mb)  # F at i
            fpv = self._scan_f_cs(sc, consts, mq, sc.cos[(mi - 1) % n], sc.sin[(mi - 1) % n], mb)
            fnv = self._scan_f_cs(sc, consts, mq, sc.cos[(mi + 1) % n], sc.sin[(mi + 1) % n], mb)
            lo_fv = np.where(o1 == -1, fpv, fs)
            hi_fv = np.where(o2 == 1, fnv, fs)
            sgn = np.sign(fs)
            a_t = th[mi] + step * o1.astype(float)
            b_t = th[mi] + step * o2.astype(float)
            t_star, f_star = self._extremum(lambda q_, x, b_: self._scan_f(sc, consts, q_, x, b_),
                                            mq, a_t, b_t, sgn, mb, P, route)
            cross = sgn * f_star <= 0.0
            route[mq[np.abs(f_star) < 1e-14]] = True
            route[mq[np.abs(np.abs(f_star) - X.TOUCH_TOL) < 1e-12]] = True
            is_touch = ~cross & (np.abs(f_star) < X.TOUCH_TOL)
            for k in np.nonzero(is_touch)[0]:
                touch.append((mq[k], k, mb[k], t_star[k]))
            minpairs = np.nonzero(cross)[0]
        else:
            minpairs = np.zeros(0, int)
        # --- brackets: sign changes (b, i order), then the minima pairs, per pose
        q_s, b_s, i_s = sgc
        jn = (i_s + 1) % n
        B_pose = [q_s]
        B_br = [b_s]
        B_a = [th[i_s]]
        B_b = [th[i_s] + step]
        B_fa = [self._scan_f_cs(sc, consts, q_s, sc.cos[i_s], sc.sin[i_s], b_s)]
        B_fb = [self._scan_f_cs(sc, consts, q_s, sc.cos[jn], sc.sin[jn], b_s)]
        B_key = [np.zeros(q_s.size, int)]
        B_seq = [np.arange(q_s.size)]
        if minpairs.size:
            k = minpairs
            two = np.repeat(k, 2)
            side = np.tile([0, 1], k.size)
            B_pose.append(mq[two])
            B_br.append(mb[two])
            B_a.append(np.where(side == 0, a_t[two], t_star[two]))
            B_b.append(np.where(side == 0, t_star[two], b_t[two]))
            B_fa.append(np.where(side == 0, lo_fv[two], f_star[two]))
            B_fb.append(np.where(side == 0, f_star[two], hi_fv[two]))
            B_key.append(np.ones(two.size, int))
            B_seq.append(np.arange(two.size))
        bp = np.concatenate(B_pose)
        bbr = np.concatenate(B_br)
        ba = np.concatenate(B_a)
        bb = np.concatenate(B_b)
        bfa = np.concatenate(B_fa)
        bfb = np.concatenate(B_fb)
        order = np.lexsort((np.concatenate(B_seq), np.concatenate(B_key), bp))
        bp, bbr, ba, bb, bfa, bfb = bp[order], bbr[order], ba[order], bb[order], bfa[order], bfb[order]
        roots = (self._illinois(sc, consts, bp, ba, bb, bfa, bfb, bbr, X.QUICK_ITERS, P, route)
                 if bp.size else np.zeros(0))
        # --- merges
        if arcs:
            merge_touch, merge_roots = self._merge_roots(X, sc, consts, arcs, P, route)
        # --- assemble: per pose touches, bracket roots, merge touches, merge bracket roots
        cp = [np.array([t[0] for t in touch], int), bp,
              np.array([t[0] for t in merge_touch], int), np.array([t[0] for t in merge_roots], int)]
        if sum(c.size for c in cp) == 0:
            return None
        cbv = [np.array([t[2] for t in touch], int), bbr,
               np.array([t[1] for t in merge_touch], int), np.array([t[1] for t in merge_roots], int)]
        ctv = [np.array([t[3] for t in touch], float), roots,
               np.array([t[2] for t in merge_touch], float), np.array([t[2] for t in merge_roots], float)]
        cbrv = [np.full(len(touch), -1), np.arange(bp.size),
                np.full(len(merge_touch), -1), np.full(len(merge_roots), -1)]
        grp = [np.full(c.size, g) for g, c in enumerate(cp)]
        seq = [np.array([t[1] for t in touch], int), np.arange(bp.size),
               np.array([t[3] for t in merge_touch], int), np.array([t[3] for t in merge_roots], int)]
        cp = np.concatenate(cp)
        o = np.lexsort((np.concatenate(seq), np.concatenate(grp), cp))
        return (cp[o], np.concatenate(cbv)[o], np.concatenate(ctv)[o], np.concatenate(cbrv)[o],
                (bp, ba, bb, bfa, bfb, bbr))

    def _scan_eval(self, sc, consts, pose, c, s, br):
        """OffsetScan._evaluate at (cos, sin) for items of several poses: f, m1, m3."""
        from .exhaustive import _SIGNS1, _SIGNS3

        Kmat, Bmat = consts
        basis = np.stack((np.ones_like(c), c, s))
        V = np.einsum("jik,kj->ij", Kmat[pose], basis)
        G = np.einsum("jik,kj->ij", Bmat[pose], basis)
        f = sc._evaluate(V, G, _SIGNS1[br], _SIGNS3[br], False)[0]
        return f, np.array(sc._m1), np.array(sc._m3)

    def _extremum(self, fun, group, a, b, sgn, br, P, route):
        """``OffsetScan._extremum`` for the searches of several calls at once (``group``:
        the call each belongs to; each stops as its per-pose call stops)."""
        gr = 0.6180339887498949
        a, b = a.copy(), b.copy()
        x1 = b - gr * (b - a)
        x2 = a + gr * (b - a)
        f1 = sgn * fun(group, x1, br)
        f2 = sgn * fun(group, x2, br)
        live = np.ones(P, bool)
        from .exhaustive import MIN_ITERS

        for _ in range(MIN_ITERS):
            act = np.nonzero(live[group])[0]
            if act.size == 0:
                break
            A, B_, X1, X2, F1, F2 = a[act], b[act], x1[act], x2[act], f1[act], f2[act]
            left = F1 < F2
            B_ = np.where(left, X2, B_)
            A = np.where(left, A, X1)
            nx1 = np.where(left, B_ - gr * (B_ - A), X2)
            nx2 = np.where(left, X1, A + gr * (B_ - A))
            fn = sgn[act] * fun(group[act], np.where(left, nx1, nx2), br[act])
            F1, F2 = np.where(left, fn, F2), np.where(left, F1, fn)
            a[act], b[act], x1[act], x2[act], f1[act], f2[act] = A, B_, nx1, nx2, F1, F2
            g = group[act]
            lo = np.minimum(F1, F2)
            allneg = np.ones(P, bool)
            np.logical_and.at(allneg, g, lo < 0.0)
            width = np.zeros(P)
            np.maximum.at(width, g, B_ - A)
            touched = np.zeros(P, bool)
            touched[g] = True
            route[g[np.abs(lo) < 1e-15]] = True
            route |= touched & (np.abs(width - 1e-10) < 1e-14)
            live &= ~(touched & (allneg | (width < 1e-10)))
        t = np.where(f1 < f2, x1, x2)
        return t, sgn * np.minimum(f1, f2)

    def _merge_roots(self, X, sc, consts, arcs, P, route):
        """``OffsetScan._merge_roots`` for the arcs of several poses: per pose the touching
        roots and the bracketed roots on arcs through branch merges, as lists of
        (pose, branch, θ6, order)."""
        A = np.array(arcs, dtype=object)
        aq = np.array([x[0] for x in arcs], int)
        bs = np.array([x[1] for x in arcs], int)
        ps = np.array([x[2] for x in arcs], int)
        ii = np.array([x[3] for x in arcs], int)
        jj = np.array([x[4] for x in arcs], int)
        dd = np.array([x[5] for x in arcs], float)
        shoulder = np.array([x[6] for x in arcs], bool)
        del A
        # the per-pose call lists arcs for d = 1 then d = -1, each in (b, i) order
        dkey = np.where(dd > 0, 0, 1)
        o = np.lexsort((ii, bs, dkey, aq))
        aq, bs, ps, ii, jj, dd, shoulder = aq[o], bs[o], ps[o], ii[o], jj[o], dd[o], shoulder[o]
        th = sc.theta
        step = th[1] - th[0]
        ti = th[ii]
        tj = ti + dd * step
        # the grid values the per-pose call reads (margins at i and j, f on both branches at i)
        _, m1i, m3i = self._scan_eval(sc, consts, aq, sc.cos[ii], sc.sin[ii], bs)
        _, m1j, m3j = self._scan_eval(sc, consts, aq, sc.cos[jj], sc.sin[jj], bs)
        Mg = np.where(shoulder, m1i, m3i)
        Mb = np.where(shoulder, m1j, m3j)
        f_pos = self._scan_f_cs(sc, consts, aq, sc.cos[ii], sc.sin[ii], bs)
        f_neg = self._scan_f_cs(sc, consts, aq, sc.cos[ii], sc.sin[ii], ps)
        lo, hi, mlo, mhi = ti.copy(), tj.copy(), Mg.copy(), Mb.copy()
        for _ in range(X.MERGE_ITERS):
            den = mhi - mlo
            t = np.where(den != 0.0, lo - mlo * (hi - lo) / np.where(den != 0.0, den, 1.0),
                         0.5 * (lo + hi))
            _, m1, m3 = self._scan_eval(sc, consts, aq, np.cos(t), np.sin(t), bs)
            m = np.where(shoulder, m1, m3)
            route[aq[np.abs(m) < 1e-13]] = True
            inside = m > 0.0
            lo, mlo = np.where(inside, t, lo), np.where(inside, m, mlo)
            hi, mhi = np.where(inside, hi, t), np.where(inside, mhi, m)
            mhi = np.where(inside, 0.5 * mhi, mhi)
            mlo = np.where(inside, mlo, 0.5 * mlo)
        tm = lo

        def f_arc(q_, u, k):
            t = tm[k] + (ti[k] - tm[k]) * u * u
            b_ = np.where(u >= 0.0, bs[k], ps[k])
            return self._scan_f(sc, consts, q_, t, b_)

        kall = np.arange(aq.size)
        f0 = f_arc(aq, np.zeros(aq.size), kall)
        route[aq[np.abs(f0) < 1e-14]] = True
        lims = X.MIN_MARGIN * np.minimum(np.abs(f_neg), np.abs(f_pos))
        route[aq[np.abs(np.abs(f0) - lims) <= 1e-9 * lims]] = True
        br_k, br_lo, br_hi, br_fa, br_fb, br_seq = [], [], [], [], [], []
        flat = []
        seq = 0
        for k in range(aq.size):
            crossed = False
            if f_neg[k] * f0[k] <= 0.0:
                br_k.append(k); br_lo.append(-1.0); br_hi.append(0.0)
                br_fa.append(f_neg[k]); br_fb.append(f0[k]); br_seq.append(seq)
                seq += 1
                crossed = True
            if f0[k] * f_pos[k] < 0.0:
                br_k.append(k); br_lo.append(0.0); br_hi.append(1.0)
                br_fa.append(f0[k]); br_fb.append(f_pos[k]); br_seq.append(seq)
                seq += 1
                crossed = True
            if not crossed and abs(f0[k]) < lims[k]:
                flat.append(k)
        # OffsetScan._merge_roots samples every half of the arcs (but the flat ones) at
        # ARC_SUB more points and brackets differently where they show more than the ends
        # do: those poses go to the per-pose scan
        sub = getattr(X, "ARC_SUB", None)
        if sub is not None:
            is_flat = np.zeros(aq.size, bool)
            is_flat[flat] = True
            for side, crossed, fend in ((-1.0, f_neg * f0 <= 0.0, f_neg),
                                        (1.0, f0 * f_pos < 0.0, f_pos)):
                k = np.nonzero(~is_flat)[0]
                if k.size == 0:
                    continue
                kk = np.repeat(k, sub.size)
                fs = f_arc(aq[kk], np.tile(side * sub, k.size), kk).reshape(k.size, sub.size)
                V = np.column_stack([f0[k], fs, fend[k]])
                changes, minima = X._half_tests(V, 1.2 * X.MIN_MARGIN, 1e-9)
                nch = changes.sum(axis=1)
                more = np.where(crossed[k], nch > 1, nch > 0) | minima.any(axis=1)
                hit = more | (np.abs(V) < 1e-12).any(axis=1)
                route[aq[k[hit]]] = True
        touch_out = []
        if flat:
            fl = np.array(flat)
            sgn = np.sign(f0[fl])
            u_star, f_star = self._extremum(lambda q_, u, kk: f_arc(q_, u, kk), aq[fl],
                                            -np.ones(fl.size), np.ones(fl.size), sgn, fl, P, route)
            route[aq[fl][np.abs(f_star) < 1e-14]] = True
            route[aq[fl][np.abs(np.abs(f_star) - X.TOUCH_TOL) < 1e-12]] = True
            for m_, k in enumerate(flat):
                if sgn[m_] * f_star[m_] <= 0.0:
                    br_k += [k, k]
                    br_lo += [-1.0, float(u_star[m_])]
                    br_hi += [float(u_star[m_]), 1.0]
                    br_fa += [f_neg[k], f_star[m_]]
                    br_fb += [f_star[m_], f_pos[k]]
                    br_seq += [seq, seq + 1]
                    seq += 2
                elif abs(f_star[m_]) < X.TOUCH_TOL:
                    u = float(u_star[m_])
                    touch_out.append((int(aq[k]), int(bs[k] if u >= 0.0 else ps[k]),
                                      float(tm[k] + (ti[k] - tm[k]) * u * u), m_))
        if not br_k:
            return touch_out, []
        kk = np.array(br_k)
        q_ = aq[kk]
        a_ = np.array(br_lo)
        b_ = np.array(br_hi)
        fa = np.array(br_fa)
        fb = np.array(br_fb)
        live = np.ones(P, bool)
        for _ in range(X.ARC_ITERS):
            act = np.nonzero(live[q_])[0]
            if act.size == 0:
                break
            A_, B_, FA, FB = a_[act], b_[act], fa[act], fb[act]
            u = B_ - FB * (B_ - A_) / np.where(FB != FA, FB - FA, 1.0)
            fu = f_arc(q_[act], u, kk[act])
            left = FA * fu < 0.0
            B_, FB = np.where(left, u, B_), np.where(left, fu, FB)
            A_, FA = np.where(left, A_, u), np.where(left, FA, fu)
            FA = np.where(left, 0.5 * FA, FA)
            FB = np.where(left, FB, 0.5 * FB)
            a_[act], b_[act], fa[act], fb[act] = A_, B_, FA, FB
            g = q_[act]
            mx = np.zeros(P)
            np.maximum.at(mx, g, np.abs(fu))
            touched = np.zeros(P, bool)
            touched[g] = True
            route |= touched & (np.abs(mx - X.ROOT_TOL) < 1e-3 * X.ROOT_TOL)
            live &= ~(touched & (mx < X.ROOT_TOL))
        u = np.where(np.abs(fa) < np.abs(fb), a_, b_)
        t = tm[kk] + (ti[kk] - tm[kk]) * u * u
        bb = np.where(u >= 0.0, bs[kk], ps[kk])
        roots = [(int(q_[m_]), int(bb[m_]), float(t[m_]), br_seq[m_]) for m_ in range(kk.size)]
        return touch_out, roots

    @staticmethod
    def _grid_unsure(X, F, E, M1, arc):
        """Poses (m,) whose grid decisions could differ from the per-pose grid's by the
        round-off of :meth:`_grid_f`: a sample near zero or near a family, the unreachable
        certificate near its threshold, or a local minimum of |f| that may be searched."""
        dlt = _GRID_ERR
        absF = np.abs(F)
        unsure = (absF < 4.0 * X.FAMILY_TOL + dlt).any(axis=(1, 2))
        lim = 2.0 * arc + 1e-12
        unsure |= np.abs(E.min(axis=(1, 2)) - lim) < 1e-11
        Fn = np.roll(F, -1, axis=2)
        Fp = np.roll(F, 1, axis=2)
        maybe_min = ((absF <= np.abs(Fp) + dlt) & (absF <= np.abs(Fn) + dlt)
                     & (F * Fp > 0) & (F * Fn > 0))
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            curv = Fp - 2.0 * F + Fn
            d = Fn - Fp
            lhs = np.sign(F) * (F - d * d / (8.0 * curv))
            rhs = X.MIN_MARGIN * absF
            ac = np.abs(curv)
            err = (dlt * (1.0 + X.MIN_MARGIN) + np.abs(d) * dlt / (2.0 * ac)
                   + d * d * dlt / (2.0 * ac * ac))
            maybe = (lhs < rhs + err) | ~(ac > 1e3 * dlt) | (absF < ac + 5.0 * dlt)
        unsure |= (maybe_min & maybe).any(axis=(1, 2))
        # branch ends: validity, the partner test, the arc and edge-minimum thresholds
        unsure |= (np.abs(E - 1e-12) < 1e-13).any(axis=(1, 2))
        unsure |= (np.abs(M1) < 1e-12).any(axis=(1, 2))
        unsure |= (np.abs(absF - X.MERGE_F) < dlt).any(axis=(1, 2))
        unsure |= ((np.abs(absF - np.abs(Fp)) < dlt) | (np.abs(absF - np.abs(Fn)) < dlt)).any(axis=(1, 2))
        return unsure

    def _scan_f_cs(self, sc, consts, pose, c, s, br):
        """f at θ6 given by its cos and sin, for brackets of several poses."""
        from .exhaustive import _SIGNS1, _SIGNS3

        Kmat, Bmat = consts
        basis = np.stack((np.ones_like(c), c, s))
        V = np.einsum("jik,kj->ij", Kmat[pose], basis)
        G = np.einsum("jik,kj->ij", Bmat[pose], basis)
        return sc._evaluate(V, G, _SIGNS1[br], _SIGNS3[br], False)[0]

    def _scan_f(self, sc, consts, pose, t, br):
        """``OffsetScan._f`` for brackets of several poses: f at θ6 = t on branches ``br``."""
        Kmat, Bmat = consts
        c, s = np.cos(t), np.sin(t)
        basis = np.stack((np.ones_like(c), c, s))
        V = np.einsum("jik,kj->ij", Kmat[pose], basis)
        G = np.einsum("jik,kj->ij", Bmat[pose], basis)
        from .exhaustive import _SIGNS1, _SIGNS3

        return sc._evaluate(V, G, _SIGNS1[br], _SIGNS3[br], False)[0]

    def _illinois(self, sc, consts, pose, a, b, fa, fb, br, iters, P, route=None):
        """``OffsetScan._illinois`` for the brackets of several poses at once; each pose's
        brackets stop together, as the per-pose call stops (max |f| < ROOT_TOL)."""
        from .exhaustive import ROOT_TOL

        a, b, fa, fb = a.copy(), b.copy(), fa.copy(), fb.copy()
        side = np.zeros(a.shape, int)
        live = np.ones(P, bool)
        for _ in range(iters):
            act = np.nonzero(live[pose])[0]
            if act.size == 0:
                break
            A, B, FA, FB, S = a[act], b[act], fa[act], fb[act], side[act]
            denom = FB - FA
            t = np.where(denom != 0.0, B - FB * (B - A) / np.where(denom != 0.0, denom, 1.0),
                         0.5 * (A + B))
            ft = self._scan_f(sc, consts, pose[act], t, br[act])
            left = FA * ft < 0.0
            b_new = np.where(left, t, B)
            fb_new = np.where(left, ft, FB)
            a_new = np.where(left, A, t)
            fa_new = np.where(left, FA, ft)
            fa_new = np.where(left & (S == -1), 0.5 * fa_new, fa_new)
            fb_new = np.where(~left & (S == 1), 0.5 * fb_new, fb_new)
            side[act] = np.where(left, -1, 1)
            a[act], b[act], fa[act], fb[act] = a_new, b_new, fa_new, fb_new
            m = np.zeros(P)
            np.maximum.at(m, pose[act], np.abs(ft))
            touched = np.zeros(P, bool)
            touched[pose[act]] = True
            if route is not None:
                route |= touched & (np.abs(m - ROOT_TOL) < 1e-3 * ROOT_TOL)
            live &= ~(touched & (m < ROOT_TOL))
        return np.where(np.abs(fa) < np.abs(fb), a, b)

    def _scan_angles(self, X, sc, consts, L, pose, t6, br):
        """``OffsetScan.joint_angles`` for roots of several poses: (K, 6) angles, excess."""
        Kmat, Bmat = consts
        c6, s6 = np.cos(t6), np.sin(t6)
        basis = np.stack((np.ones_like(c6), c6, s6))
        V = np.einsum("jik,kj->ij", Kmat[pose], basis)
        Gm = np.einsum("jik,kj->ij", Bmat[pose], basis)
        _, exc, t1, t2, t3 = sc._evaluate(V, Gm, X._SIGNS1[br], X._SIGNS3[br], True)
        w1, w2, w3, w4, w5, w6 = sc._wt
        undo = [(w, np.cos(t), -np.sin(t)) for w, t in ((w1, t1), (w2, t2), (w3, t3))]

        def undo123(x, y, z):
            for w, c, sn in undo:
                x, y, z = X._rodrigues(*w, c, sn, x, y, z)
            return x, y, z

        Bp = Bmat[pose]
        g = tuple(Bp[:, i, 0] + c6 * Bp[:, i, 1] + s6 * Bp[:, i, 2] for i in range(3))
        Xw5 = undo123(*g)
        t4 = X._angle_about(w4, w5, Xw5)
        Lp = L[pose]
        x5 = tuple(float(v) for v in sc.x5)
        y = X._rodrigues(*w6, c6, -s6, *(np.full_like(c6, v) for v in x5))
        y = tuple(Lp[:, i, 0] * y[0] + Lp[:, i, 1] * y[1] + Lp[:, i, 2] * y[2] for i in range(3))
        y = undo123(*y)
        y = X._rodrigues(*w4, np.cos(t4), -np.sin(t4), *y)
        t5 = X._angle_about(w5, x5, y)
        return np.column_stack([t1, t2, t3, t4, t5, t6]), exc


def _get(J, i, j):
    return J[i][j]


def _cof3(M):
    """Cofactors (cof[i][j]) and determinant of a 3×3 of entries."""
    (a, b, c), (d, e, f), (g, h, k) = M
    c00 = e * k - f * h
    c01 = f * g - d * k
    c02 = d * h - e * g
    c10 = c * h - b * k
    c11 = a * k - c * g
    c12 = b * g - a * h
    c20 = b * f - c * e
    c21 = c * d - a * f
    c22 = a * e - b * d
    det = a * c00 + b * c01 + c * c02
    if isinstance(det, float):
        det = np.float64(det)
    return ((c00, c01, c02), (c10, c11, c12), (c20, c21, c22)), det


def _inv_batch(Jm: np.ndarray):
    """Inverses of (k, 6, 6) matrices; ``ok`` is False for exactly singular ones (zeros)."""
    try:
        return np.linalg.inv(Jm), np.ones(Jm.shape[0], bool)
    except np.linalg.LinAlgError:
        out = np.zeros_like(Jm)
        ok = np.ones(Jm.shape[0], bool)
        for k in range(Jm.shape[0]):
            try:
                out[k] = np.linalg.inv(Jm[k])
            except np.linalg.LinAlgError:
                ok[k] = False
        return out, ok


_ENGINES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _engine(arm) -> _Engine:
    eng = _ENGINES.get(arm)
    if eng is None:
        eng = _Engine(arm)
        _ENGINES[arm] = eng
    return eng


# ============================================================================ driver
def _empty_out(n: int) -> dict:
    return {
        "q": np.zeros((n, 6)),
        "success": np.zeros(n, bool),
        "iterations": np.zeros(n, np.int32),
        "position_error": np.zeros(n),
        "orientation_error": np.zeros(n),
        "reason": np.zeros(n, np.int8),
        "branch": np.zeros(n, np.int16),
        "singular": np.zeros(n, bool),
        "complete": np.ones(n, bool),
        "per_pose": np.zeros(n, bool),
    }


def _store(out, details, others, i: int, r: IKResult) -> None:
    out["q"][i] = r.q
    out["success"][i] = r.success
    out["iterations"][i] = r.iterations
    out["position_error"][i] = r.position_error
    out["orientation_error"][i] = r.orientation_error
    out["reason"][i] = _REASON_CODE[r.reason]
    code = _BRANCH_CODE.get(r.branch)
    if code is None:
        out["branch"][i] = -1
        others[i] = r.branch
    else:
        out["branch"][i] = code
    out["singular"][i] = r.singular
    out["complete"][i] = r.complete
    out["per_pose"][i] = True
    if r.detail:
        details[i] = r.detail


def _solve_serial(arm, T, repair, Qr, tol, max_iter, seed, best_effort, progress, offset=0,
                  total=None, vectorise=True, nearest=True):
    n = T.shape[0]
    out = _empty_out(n)
    details: dict = {}
    others: dict = {}
    eng = _engine(arm) if vectorise and n else None
    total = n if total is None else total
    per_pose = []  # rows left to arm.ik
    pending = []  # rows whose first pass failed cleanly: the vectorised θ6 scan
    n_pending = 0

    def flush():
        rows = np.concatenate(pending)
        pending.clear()
        left = eng.scan_first(T[rows], tol, max_iter, out, rows)
        per_pose.append(rows[left])

    for a in range(0, n, CHUNK):
        b = min(n, a + CHUNK)
        rows = np.arange(a, b)
        if eng is None or Qr is None and not eng.cold_ok:
            left = np.ones(b - a, bool)
        elif Qr is None:
            left, exhausted = eng.cold(T[a:b], tol, max_iter, seed, out, rows)
            exhausted &= ~repair[a:b]
            if eng.scan_ok and exhausted.any():
                pending.append(rows[exhausted])
                n_pending += int(exhausted.sum())
                left &= ~exhausted
                if n_pending >= _SCAN_POOL:
                    flush()
                    n_pending = 0
        else:
            left = eng.warm(T[a:b], Qr[a:b], tol, max_iter, out, rows, nearest)
        left |= repair[a:b]
        per_pose.append(rows[left])
        if progress is not None and b < n:
            progress(offset + b, total)
    if pending:
        flush()
    for i in np.sort(np.concatenate(per_pose)) if per_pose else ():
        r = arm.ik(T[i], None if Qr is None else Qr[i], tol=tol, max_iter=max_iter,
                   seed=seed, best_effort=best_effort, nearest=nearest)
        _store(out, details, others, int(i), r)
    if progress is not None and n:
        progress(offset + n, total)
    return BatchIKResult(details=details, other_branches=others, **out)


def ik_batch(arm, poses, q_ref=None, *, tol: float = 1e-10, max_iter: int = 30,
             seed: str = "exact", best_effort: bool = False, workers: int | None = None,
             chunk: int | None = None, progress=None, nearest: bool = True) -> BatchIKResult:
    """Solve many poses; pose by pose the same result as ``arm.ik``.

    Parameters
    ----------
    arm : Arm
    poses : array_like (N, 4, 4)
        Target poses of the tip in the base frame (metres).
    q_ref : array_like (6,) or (N, 6), optional
        Reference configuration(s), as for ``arm.ik``.
    tol, max_iter, seed, best_effort, nearest :
        As for :meth:`offsetik.solver.Solver.ik`.
    workers : int, optional
        Solve in this many worker processes (each loads the arm from its URDF once; they
        are started with the ``spawn`` method, so a script that uses them must guard its
        entry point with ``if __name__ == "__main__":``).  ``None`` or 1: in this process.
    chunk : int, optional
        Poses per worker task (default :data:`WORKER_CHUNK`).
    progress : callable(done, total), optional
        Called after each chunk.

    Returns
    -------
    BatchIKResult

    Raises
    ------
    InvalidInputError
        Bad poses (shape, NaN, not a rigid transform), bad ``q_ref`` or options.
    """
    T, repair = validate_poses(poses)
    _check_options(tol, max_iter, seed)
    if not isinstance(nearest, (bool, np.bool_)):
        raise InvalidInputError(f"nearest must be True or False, got {nearest!r}")
    Qr = _check_qref(arm, q_ref, T.shape[0])
    tol = float(tol)
    if workers is not None and int(workers) > 1 and T.shape[0] > 0:
        return _parallel(arm, "ik", T, repair, Qr,
                         {"tol": tol, "max_iter": int(max_iter), "seed": seed,
                          "best_effort": best_effort, "nearest": bool(nearest)},
                         int(workers), chunk, progress)
    return _solve_serial(arm, T, repair, Qr, tol, int(max_iter), seed, best_effort, progress,
                         nearest=bool(nearest))


def _all_serial(arm, T, Qr, tol, max_iter, seed, progress, offset=0, total=None):
    n = T.shape[0]
    sols, its, pes, oes, brs, rsn, sgs, cps = [], [], [], [], [], [], [], []
    others: dict = {}
    counts = np.zeros(n, np.int32)
    total = n if total is None else total
    m = 0
    step = max(1, min(CHUNK, 1000))
    for i in range(n):
        res = arm.ik_all(T[i], None if Qr is None else Qr[i], tol=tol, max_iter=max_iter,
                         seed=seed)
        counts[i] = len(res)
        for r in res:
            sols.append(np.asarray(r.q, float))
            its.append(r.iterations)
            pes.append(r.position_error)
            oes.append(r.orientation_error)
            code = _BRANCH_CODE.get(r.branch)
            if code is None:
                code = -1
                others[m] = r.branch
            brs.append(code)
            rsn.append(_REASON_CODE[r.reason])
            sgs.append(r.singular)
            cps.append(r.complete)
            m += 1
        if progress is not None and ((i + 1) % step == 0 or i + 1 == n):
            progress(offset + i + 1, total)
    offsets = np.zeros(n + 1, np.int64)
    np.cumsum(counts, out=offsets[1:])
    return BatchAllResult(
        solutions=np.array(sols, float).reshape(-1, 6),
        counts=counts, offsets=offsets,
        iterations=np.array(its, np.int32), position_error=np.array(pes, float),
        orientation_error=np.array(oes, float), branch=np.array(brs, np.int16),
        reason=np.array(rsn, np.int8), singular=np.array(sgs, bool),
        complete=np.array(cps, bool), other_branches=others)


def ik_all_batch(arm, poses, q_ref=None, *, tol: float = 1e-10, max_iter: int = 30,
                 seed: str = "exact", workers: int | None = None, chunk: int | None = None,
                 progress=None) -> BatchAllResult:
    """Every in-limit solution of many poses; pose by pose what ``arm.ik_all`` returns.

    Parameters
    ----------
    arm : Arm
    poses : array_like (N, 4, 4)
    q_ref : array_like (6,) or (N, 6), optional
        Sort each pose's solutions by distance to it, as ``arm.ik_all`` does.
    tol, max_iter, seed :
        As for :meth:`offsetik.solver.Solver.ik_all`.
    workers : int, optional
        Worker processes (each loads the arm once); ``None`` or 1: in this process.
    chunk : int, optional
        Poses per worker task.
    progress : callable(done, total), optional

    Returns
    -------
    BatchAllResult
    """
    T, _ = validate_poses(poses)
    _check_options(tol, max_iter, seed)
    Qr = _check_qref(arm, q_ref, T.shape[0])
    tol = float(tol)
    if workers is not None and int(workers) > 1 and T.shape[0] > 0:
        return _parallel(arm, "all", T, None, Qr,
                         {"tol": tol, "max_iter": int(max_iter), "seed": seed},
                         int(workers), chunk, progress)
    return _all_serial(arm, T, Qr, tol, int(max_iter), seed, progress)


# ============================================================================ workers
_WORKER_ARM = None


def _arm_spec(arm) -> tuple:
    return (str(arm.urdf_path), arm.tip, arm.base, list(getattr(arm, "package_dirs", []) or []))


def _worker_init(spec) -> None:
    global _WORKER_ARM
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    from .model import Arm

    path, tip, base, pkg = spec
    _WORKER_ARM = Arm.from_urdf(path, tip=tip, base=base, package_dirs=pkg or None)


def _worker_task(task):
    kind, T, repair, Qr, opts = task
    arm = _WORKER_ARM
    if kind == "ik":
        return _solve_serial(arm, T, repair, Qr, opts["tol"], opts["max_iter"], opts["seed"],
                             opts["best_effort"], None, nearest=opts.get("nearest", True))
    return _all_serial(arm, T, Qr, opts["tol"], opts["max_iter"], opts["seed"], None)


def worker_pool(arm, workers: int):
    """A process pool whose workers each hold ``arm`` (loaded from its URDF once).

    Use it as a context manager; pass it to :func:`map_chunks`.
    """
    import multiprocessing as mp

    ctx = mp.get_context("spawn")
    return ctx.Pool(int(workers), initializer=_worker_init, initargs=(_arm_spec(arm),))


def map_chunks(pool, kind: str, chunks, opts: dict):
    """Solve an iterable of (T, repair, Qr) chunks in ``pool``; yields results in order."""
    tasks = ((kind, T, rep, Qr, opts) for T, rep, Qr in chunks)
    return pool.imap(_worker_task, tasks)


def _parallel(arm, kind, T, repair, Qr, opts, workers, chunk, progress):
    n = T.shape[0]
    size = int(chunk) if chunk else min(WORKER_CHUNK, max(1, -(-n // (4 * workers))))
    starts = list(range(0, n, size))

    def gen():
        for a in starts:
            b = min(n, a + size)
            yield (T[a:b], None if repair is None else repair[a:b],
                   None if Qr is None else np.ascontiguousarray(Qr[a:b]))

    parts = []
    with worker_pool(arm, workers) as pool:
        done = 0
        for res in map_chunks(pool, kind, gen(), opts):
            parts.append(res)
            done += len(res)
            if progress is not None:
                progress(done, n)
    return concat(parts)


def concat(parts):
    """Join BatchIKResult (or BatchAllResult) parts, in order, into one result."""
    if not parts:
        raise InvalidInputError("nothing to concatenate")
    if isinstance(parts[0], BatchIKResult):
        fields = parts[0].arrays().keys() | {"complete"}
        out = {f: np.concatenate([getattr(p, f) for p in parts]) for f in fields}
        details, others, off = {}, {}, 0
        for p in parts:
            details.update({k + off: v for k, v in p.details.items()})
            others.update({k + off: v for k, v in p.other_branches.items()})
            off += len(p)
        return BatchIKResult(details=details, other_branches=others, **out)
    flat = ("solutions", "iterations", "position_error", "orientation_error", "branch", "reason",
            "singular", "complete")
    out = {f: np.concatenate([getattr(p, f) for p in parts]) for f in flat}
    counts = np.concatenate([p.counts for p in parts])
    offsets = np.zeros(counts.size + 1, np.int64)
    np.cumsum(counts, out=offsets[1:])
    others, off = {}, 0
    for p in parts:
        others.update({k + off: v for k, v in p.other_branches.items()})
        off += p.total
    return BatchAllResult(counts=counts, offsets=offsets, other_branches=others, **out)
