"""The IK API over the compiled kernel: input checks, results, failure messages.

:class:`Solver` is built once per arm (``arm.ik`` and ``arm.ik_all`` create it on first
use).  The numerics all run in the kernel (``offsetik._core``, ``src/kernel``); this module
validates the input, calls the kernel once per pose and turns its plain answer into an
:class:`~offsetik.results.IKResult` with a :class:`~offsetik.results.Reason`.

Seeds
-----
``"paper"``
    Eq. (10) of the paper, generalised: the target is shifted by the wrist offset as it is
    at θ6 = 0 (for the HSR-BR606, −d5 along the tool's Y), then the virtual arm is solved.
``"exact"`` (default)
    The wrist centre is exact once θ6 is known: O4 = p − R·R_Mᵀ·R6(θ6)ᵀ·(O5 − O4)
    (``docs/errata.md`` item 3).  Starting from the paper seed, each branch is re-solved with
    the offset rotated by its own θ6, ``EXACT_REFINE`` times.

Default branch of :meth:`Solver.ik` without ``q_ref``: the seeds are tried in branch order
0–7 (bit 2: shoulder, bit 1: elbow, bit 0: wrist flip), those whose angles fit the joint
limits first, and the first Newton result that converges within the limits is returned.
On offset wrists, after ``COLD_TRIES`` seeds the complete θ6 search of
:meth:`Solver.ik_all` takes over and its first solution (search order) is returned.

With ``q_ref``: Newton from q_ref; when it converges within the limits at a joint-space
distance ``d`` (≤ ``WARM_RADIUS``), every nearer solution has its θ6 within ``d`` of
q_ref's, so on offset wrists only that arc of the θ6 search is run: the Newton result's
own root is not refined again, and brackets whose joints 1–3 stay well away from q_ref are
skipped.  When the Jacobian's smallest singular value certifies that no other solution can
be nearer, even the arc is skipped.  Otherwise all solutions are searched and the nearest
returned.  (Constants: :mod:`offsetik.config`.)
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from dataclasses import dataclass

from . import _core
from .caller import warn
from .errors import InvalidInputError
from . import results as _results
from .checks import orthonormality, real_array
from .results import IKResult, Reason

__all__ = [
    "SEEDS",
    "AnalyticSolution",
    "OrthonormalizationWarning",
    "ReferenceWarning",
    "Solver",
    "angle_of",
    "check_options",
    "check_poses",
    "parse_pose",
]

# the tuning constants live in offsetik.config (the kernel's are defined in config.hpp)
from .config import (  # noqa: E402
    MAX_ITER,
    MAX_TOL,
    MAX_TRANSLATION,
    NUMERIC_ITER,
    NUMERIC_RETRY_STARTS,
    NUMERIC_STARTS,
    ORTHO_REPAIR_TOL,
    ORTHO_TOL,
)

SEEDS = ("exact", "paper")
#: The kernel's code of each analytic seed (``seed=`` of :meth:`offsetik.Arm.ik`).
SEED_CODE = {"exact": 0, "paper": 1}
_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class AnalyticSolution:
    """One branch of the virtual arm's closed-form IK (computed by the kernel).

    Attributes
    ----------
    q : tuple of float
        Six joint angles (radians, wrapped into (−π, π]).
    branch : int
        0–7: bit 2 = shoulder (θ1) choice, bit 1 = elbow (θ3), bit 0 = wrist flip (θ5).
    excess : float
        How far (metres) the wrist centre is out of reach of joints 1–3 (0 when reachable).
    singular : bool
        Axes 4 and 6 are aligned: θ4 and θ6 are a one-parameter family (θ4 from the hint).
    """

    q: tuple
    branch: int
    excess: float
    singular: bool


def _pose44(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    T = np.empty((4, 4))
    T[:3, :3] = R
    T[:3, 3] = p
    T[3] = (0.0, 0.0, 0.0, 1.0)
    return T


class OrthonormalizationWarning(UserWarning):
    """A target rotation was slightly off orthonormal and has been re-orthonormalised."""


class ReferenceWarning(UserWarning):
    """A reference configuration (``q_ref``, ``q_start``) lies further outside a joint's
    limits than a whole turn explains: most likely degrees where radians are expected.
    The solve goes on (the in-limit solution nearest the reference is returned)."""


def parse_pose(T) -> tuple[np.ndarray, np.ndarray]:
    """Validate a target pose and return its rotation (3, 3) and position (3,).

    The rules are those of :func:`check_poses` (every entry point, ``ik``, ``ik_all``, the
    batches and ``track``, applies the same ones).

    Parameters
    ----------
    T : ndarray, shape (4, 4), or pinocchio.SE3
        Homogeneous transform, metres.

    Raises
    ------
    InvalidInputError
        Wrong type, dtype or shape, NaN/inf, a translation beyond :data:`MAX_TRANSLATION`,
        a last row other than (0, 0, 0, 1), a rotation that is not orthonormal within
        :data:`ORTHO_REPAIR_TOL` or not right-handed (det < 0).

    Warns
    -----
    OrthonormalizationWarning
        When the rotation was off by more than :data:`ORTHO_TOL` and has been repaired.
    """
    if type(T) is np.ndarray and T.dtype == np.float64 and T.shape == (4, 4):
        fast = _parse_fast(T)
        if fast is not None:
            return fast
    if hasattr(T, "homogeneous") and hasattr(T, "rotation"):
        T = T.homogeneous
    A = real_array(T, "pose", "a (4, 4) array or pinocchio.SE3")
    if A.shape != (4, 4):
        raise InvalidInputError(f"pose must have shape (4, 4), got {A.shape}")
    A, repair = check_poses(A[None], "pose")
    R = A[0, :3, :3]
    if repair[0]:
        dev = float(np.abs(R.T @ R - np.eye(3)).max())
        U, _, Vt = np.linalg.svd(R)
        R = U @ Vt
        warn(
            f"pose rotation was off orthonormal by {dev:.3g} (tolerance {ORTHO_TOL:g}); "
            "re-orthonormalised",
            OrthonormalizationWarning,
        )
    return np.ascontiguousarray(R), A[0, :3, 3].copy()


def check_poses(T: np.ndarray, name: str = "poses", offset: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The one pose check of every entry point, on a float (N, 4, 4) array.

    Returns
    -------
    T : ndarray (N, 4, 4) of float64, C-contiguous
    repair : ndarray (N,) of bool
        Poses whose rotation is off orthonormal by more than ``ORTHO_TOL`` (but less than
        ``ORTHO_REPAIR_TOL``): the solvers re-orthonormalise them with a warning.

    Raises
    ------
    InvalidInputError
        NaN/inf, a translation component beyond :data:`MAX_TRANSLATION` metres, a last row
        other than (0, 0, 0, 1), a rotation not orthonormal within ``ORTHO_REPAIR_TOL`` or
        with det < 0.  The message names the first bad pose (``name[i]``; ``name`` alone
        for a single pose; ``offset`` is added to ``i``, for a chunk of a longer file).
    """
    T = np.ascontiguousarray(T, dtype=float)
    n = T.shape[0]
    if n == 0:
        return T, np.zeros(0, bool)

    def at(i):
        return name if name == "pose" else f"{name}[{i + offset}]"

    finite = np.isfinite(T).all(axis=(1, 2))
    if not finite.all():
        i = int(np.argmin(finite))
        raise InvalidInputError(f"{at(i)} contains NaN or inf")
    far = np.abs(T[:, :3, 3]).max(axis=1)
    if (far > MAX_TRANSLATION).any():
        i = int(np.argmax(far > MAX_TRANSLATION))
        raise InvalidInputError(
            f"{at(i)}: translation {T[i, :3, 3].tolist()} is beyond {MAX_TRANSLATION:g} m: "
            "poses are in metres (a target this far cannot be an arm's)")
    last = np.abs(T[:, 3] - np.array([0.0, 0.0, 0.0, 1.0])).max(axis=1)
    if (last > 1e-9).any():
        i = int(np.argmax(last > 1e-9))
        raise InvalidInputError(f"{at(i)}: last row must be (0, 0, 0, 1), got {T[i, 3].tolist()}")
    dev, det = orthonormality(T[:, :3, :3])
    if (det < 0).any():
        i = int(np.argmax(det < 0))
        raise InvalidInputError(
            f"{at(i)}: rotation is not right-handed (det = {det[i]:.6g}): it contains a reflection")
    if (dev > ORTHO_REPAIR_TOL).any():
        i = int(np.argmax(dev > ORTHO_REPAIR_TOL))
        raise InvalidInputError(
            f"{at(i)}: rotation is not orthonormal: max |RᵀR − I| = {dev[i]:.3g} exceeds "
            f"{ORTHO_REPAIR_TOL:g}; pass proper rotation matrices")
    # near the tolerance the per-pose fast check (a different summation order) decides
    repair = dev > 0.999 * ORTHO_TOL
    return T, repair


def _parse_fast(T: np.ndarray):
    """The common case, by the kernel's own test (``pose_is_clean``: finite, last row exact,
    rotation orthonormal to ORTHO_TOL and right-handed, translation in range).  Returns None
    to let the full checks speak."""
    if _core.pose_is_clean(T):
        return T[:3, :3].copy(), T[:3, 3].copy()
    return None


def check_options(tol, max_iter, seed) -> None:
    """Raise :class:`InvalidInputError` for a bad ``tol``, ``max_iter`` or ``seed``.

    ``tol`` must be a finite number in (0, :data:`~offsetik.config.MAX_TOL`] (metres +
    radians), ``max_iter`` a whole number in [0, :data:`~offsetik.config.MAX_ITER`].
    """
    if (type(tol) is float and 0.0 < tol <= MAX_TOL and type(max_iter) is int
            and 0 <= max_iter <= MAX_ITER and type(seed) is str and seed in SEEDS):
        return  # the common call, in a few comparisons (NaN and inf fail the range test)
    if (isinstance(tol, bool) or not isinstance(tol, (int, float, np.integer, np.floating))
            or not math.isfinite(tol) or not 0 < tol <= MAX_TOL):
        raise InvalidInputError(
            f"tol must be a positive number in (0, {MAX_TOL:g}] (metres + radians), got {tol!r}")
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) \
            or not 0 <= max_iter <= MAX_ITER:
        raise InvalidInputError(
            f"max_iter must be a whole number in [0, {MAX_ITER}] (Newton iterations per start), "
            f"got {max_iter!r}")
    if not isinstance(seed, str) or seed not in SEEDS:
        raise InvalidInputError(f"seed must be one of {SEEDS}, got {seed!r}")


def angle_of(R: np.ndarray) -> float:
    """Rotation angle (radians) of a rotation matrix."""
    c = (R[0, 0] + R[1, 1] + R[2, 2] - 1.0) * 0.5
    s = 0.5 * math.sqrt(
        (R[2, 1] - R[1, 2]) ** 2 + (R[0, 2] - R[2, 0]) ** 2 + (R[1, 0] - R[0, 1]) ** 2
    )
    return math.atan2(s, c)


class Solver:
    """IK for one arm: analytic virtual-wrist seeds, Newton, limits and deduplication.

    Parameters
    ----------
    arm : Arm
        The arm; its wrist is classified on construction.
    """

    def __init__(self, arm):
        self.arm = arm
        self.wrist = arm.wrist
        self._k = arm.kernel
        self._offset = self.wrist.kind == "offset"  # the kernel's θ6 search applies
        self._lower = np.asarray(arm.lower)
        self._upper = np.asarray(arm.upper)
        self._mid = 0.5 * (self._lower + self._upper)
        # a reference beyond these is more than a turn outside the limits
        self._far = ((self._lower - _TWO_PI).tolist(), (self._upper + _TWO_PI).tolist())
        # the kernel's class: analytic (closed form, θ6 search, Pieper), general (the
        # elimination) or numeric (the kernel's multi-start Newton: not proven complete)
        self._numeric = arm.solver_class.kind == "numeric"

    def check_reference(self, q, name: str = "q_ref") -> None:
        """Warn (:class:`ReferenceWarning`) when a reference configuration ``q`` (radians,
        shape (6,), already checked) is more than a turn outside a joint's limits."""
        x = q.tolist()
        lo, hi = self._far
        if lo[0] <= x[0] <= hi[0] and lo[1] <= x[1] <= hi[1] and lo[2] <= x[2] <= hi[2] \
                and lo[3] <= x[3] <= hi[3] and lo[4] <= x[4] <= hi[4] and lo[5] <= x[5] <= hi[5]:
            return
        for i in range(6):
            if not lo[i] <= x[i] <= hi[i]:
                names = self.arm.joint_names
                lower, upper = self._lower[i], self._upper[i]
                off = lower - x[i] if x[i] < lower else x[i] - upper
                warn(f"{name}[{i}] ({names[i]}) = {x[i]:.6g} rad is {off:.6g} rad outside its limits "
                     f"[{lower:.6g}, {upper:.6g}] rad, more than a turn: degrees? (angles are "
                     f"radians: pass numpy.radians({name})); solving for the in-limit solution "
                     f"nearest to it anyway", ReferenceWarning)
                return

    # ----------------------------------------------------------------- kernel calls
    def seeds(self, R: np.ndarray, p: np.ndarray, seed: str = "exact", hint=None):
        """The 8 analytic seeds for a base-frame target (list of :class:`AnalyticSolution`)."""
        if seed not in SEEDS:
            raise InvalidInputError(f"seed must be one of {SEEDS}, got {seed!r}")
        h = None if hint is None else np.ascontiguousarray(hint, dtype=float)
        d = _core.seeds(self._k, _pose44(R, p), SEED_CODE[seed], h)
        return [AnalyticSolution(tuple(d["q"][b].tolist()), b, float(d["excess"][b]), bool(d["singular"][b]))
                for b in range(8)]

    def _result(self, q, it, perr, oerr, tol, branch, reason=Reason.CONVERGED, **kw) -> IKResult:
        q = np.array(q, dtype=float)
        q.setflags(write=False)
        ok = perr + oerr < tol
        return IKResult(q=q, success=bool(ok and reason in (Reason.CONVERGED, Reason.ANALYTIC)),
                        iterations=int(it), position_error=float(perr),
                        orientation_error=float(oerr), branch=branch, reason=reason, **kw)

    # ----------------------------------------------------------------- API
    def ik(self, T, q_ref=None, *, tol: float = 1e-10, max_iter: int = 30,
           seed: str = "exact", best_effort: bool = False, nearest: bool = True,
           check_ref: bool = True) -> IKResult:
        """Solve one pose: see :meth:`offsetik.model.Arm.ik` for the parameters and the result.

        ``check_ref=False`` skips the :class:`ReferenceWarning` check of ``q_ref`` (for callers
        that checked their reference already)."""
        check_options(tol, max_iter, seed)
        if not isinstance(nearest, (bool, np.bool_)):
            raise InvalidInputError(f"nearest must be True or False, got {nearest!r}")
        qr = None if q_ref is None else self.arm.check_q(q_ref, "q_ref")
        if qr is not None and check_ref:
            self.check_reference(qr)
        args = (qr, float(tol), int(max_iter), SEED_CODE[seed], bool(nearest), bool(best_effort))
        r = None
        if type(T) is np.ndarray and T.dtype == np.float64 and T.shape == (4, 4):
            r = _core.ik_one(self._k, T, *args)  # the kernel checks the common case itself
        if r is None or r.status == _NOT_CLEAN:
            r = _core.ik_one(self._k, _pose44(*parse_pose(T)), *args)  # parse_pose names the fault or repairs
        return self.answer(r, tol, max_iter)

    def answer(self, r, tol: float, max_iter: int) -> IKResult:
        """The :class:`~offsetik.results.IKResult` of the kernel's answer ``r`` for one pose
        (``offsetik._core.PoseResult``): a solution, or the kernel's failure diagnosis worded."""
        if r.status == _SOLVED:
            res = _results.new_solved(r.q, r.position_error + r.orientation_error < tol, r.iterations,
                                   r.position_error, r.orientation_error, BRANCH_LABELS[r.branch],
                                   Reason.ANALYTIC if r.reason == _ANALYTIC else Reason.CONVERGED, r.singular)
            return res if r.complete else dataclasses.replace(res, complete=False)
        f = r.failure
        reason, detail = self.failure_text(int(f.kind), int(f.joint), float(f.violation), float(f.excess),
                                           int(f.iterations), float(f.position_error), float(f.orientation_error),
                                           tol, max_iter)
        return IKResult(q=f.q, success=False, iterations=int(f.iterations),
                        position_error=float(f.position_error), orientation_error=float(f.orientation_error),
                        branch=branch_label(int(f.branch)), reason=reason, detail=detail,
                        complete=bool(r.complete))

    def failure_text(self, kind: int, joint: int, violation: float, excess: float, it: int, pe: float,
                     oe: float, tol: float, max_iter: int) -> tuple[Reason, str]:
        """The :class:`~offsetik.results.Reason` and the sentence for the kernel's failure
        diagnosis (``offsetik._core.FailKind`` ``kind`` and its numbers)."""
        if kind == _MAX_ITER:
            return Reason.MAX_ITER, (f"best residual {pe + oe:.3g} m+rad after {it} iterations, above "
                                     f"tol {tol:g} (double precision reaches about 1e-15): raise "
                                     f"max_iter, or loosen tol")
        if kind == _OUTSIDE_LIMITS:
            which = "the nearest solution found" if self._numeric else "the nearest"
            # the joint by its name and its place in q (0-based, as the user indexes q): with
            # joints locked, "q4 (panda_joint5)" read as the 4th joint of the URDF
            return Reason.OUTSIDE_LIMITS, (f"{which} violates {self.arm.joint_names[joint]} (q[{joint}]) "
                                           f"by {violation:.6g} rad")
        if kind == _BEST_EFFORT:
            return Reason.BEST_EFFORT, _reach_detail(excess, pe, oe)
        if kind == _OUT_OF_REACH:
            return Reason.OUT_OF_REACH, _reach_detail(excess, pe, oe)
        if self._numeric:
            return Reason.NO_SOLUTION, (
                f"numeric-only arm: none of {NUMERIC_STARTS + NUMERIC_RETRY_STARTS} Newton starts converged "
                f"({max(max_iter, NUMERIC_ITER)} iterations each); best residual {pe:.3g} m, {oe:.3g} rad "
                "(the pose may be out of reach)")
        return Reason.NO_SOLUTION, _reach_detail(excess, pe, oe)

    def follow(self, T, q_prev, max_step: float, *, tol: float = 1e-10,
               max_iter: int = 30) -> IKResult | None:
        """Continuation along a path: Newton on the real arm from the previous solution.

        Returns the converged in-limit configuration when no joint moved more than
        ``max_step`` (radians), else None (then ask :meth:`ik` with ``q_ref=q_prev`` for the
        nearest solution).  This is how :func:`offsetik.trajectory.track` stays on one branch
        cheaply; unlike :meth:`ik` it does not certify that the result is the in-limit
        solution nearest ``q_prev``, only that it is reached continuously from it.
        """
        check_options(tol, max_iter, "exact")
        qr = self.arm.check_q(q_prev, "q_prev")
        args = (qr, float(max_step), float(tol), int(max_iter))
        r = None
        if type(T) is np.ndarray and T.dtype == np.float64 and T.shape == (4, 4):
            r = _core.follow(self._k, T, *args)
        if r is None or r.status == _NOT_CLEAN:
            r = _core.follow(self._k, _pose44(*parse_pose(T)), *args)
        if r.status != _SOLVED:
            return None
        pe, oe = r.position_error, r.orientation_error
        return IKResult(q=r.q, success=pe + oe < tol, iterations=r.iterations, position_error=pe,
                        orientation_error=oe, branch="continuation", singular=r.singular)

    def follow_path(self, T_all: np.ndarray, k0: int, q_good: np.ndarray, q_last, max_step: float, *,
                    tol: float = 1e-10, max_iter: int = 30):
        """:meth:`follow` for points ``k0, k0 + 1, ...`` of a path in one kernel call, each
        from the joint-velocity prediction of the two points before (from ``q_good`` alone
        when ``q_last`` is None), accepted while no joint moves more than ``max_step``.

        ``T_all`` is the checked float (N, 4, 4) path (a pose that is not a clean rigid
        transform ends the run, for the caller's full check).  Returns ``(k1, q, iterations,
        position_error, orientation_error, step, time)`` for points ``k0 .. k1 - 1``; ``k1``
        is the first point not accepted (N when all are).
        """
        T = np.ascontiguousarray(T_all, dtype=float)
        ql = None if q_last is None else np.ascontiguousarray(q_last, dtype=float)
        d = _core.follow_path(self._k, T, int(k0), np.ascontiguousarray(q_good, dtype=float), ql,
                              float(max_step), float(tol), int(max_iter))
        k1 = int(d["end"])
        m = k1 - int(k0)
        return (k1, *(d[key][:m] for key in ("q", "iterations", "position_error", "orientation_error",
                                              "step", "time")))

    def ik_all(self, T, q_ref=None, *, tol: float = 1e-10, max_iter: int = 30,
               seed: str = "exact", expand_turns: bool = False,
               extra_seeds: bool = False) -> list[IKResult]:
        """Every distinct in-limit solution of one pose: see :meth:`offsetik.model.Arm.ik_all`."""
        check_options(tol, max_iter, seed)
        qr = self.arm.check_q(q_ref, "q_ref") if q_ref is not None else None
        if qr is not None:
            self.check_reference(qr)
        if not (type(T) is np.ndarray and T.dtype == np.float64 and T.shape == (4, 4)
                and _core.pose_is_clean(T)):
            T = _pose44(*parse_pose(T))  # names what is wrong, or repairs and warns
        # the kernel builds the IKResults (the type registered below), their angles rows of
        # one read-only array: building them here, one by one, was most of ik_all's time
        out = _core.solve_all_results(self._k, T, qr, float(tol), int(max_iter), SEED_CODE[seed],
                                      bool(extra_seeds))
        return self._expand(out) if expand_turns else out

    def _expand(self, results: list[IKResult]) -> list[IKResult]:
        out = []
        for r in results:
            variants = [r.q.copy()]
            for i in range(6):
                if self._upper[i] - self._lower[i] <= _TWO_PI:
                    continue
                more = []
                for v in variants:
                    for k in (-2, -1, 1, 2):
                        x = v[i] + k * _TWO_PI
                        if self._lower[i] <= x <= self._upper[i]:
                            w = v.copy()
                            w[i] = x
                            more.append(w)
                variants += more
            for v in variants:
                v.setflags(write=False)
                out.append(IKResult(q=v, success=r.success, iterations=r.iterations,
                                    position_error=r.position_error,
                                    orientation_error=r.orientation_error, branch=r.branch,
                                    reason=r.reason, detail=r.detail, singular=r.singular,
                                    complete=r.complete))
        return out


# --------------------------------------------------------------------- helpers
def _reach_detail(excess: float, pe: float, oe: float) -> str:
    if math.isinf(excess):
        return (f"no configuration reaches the pose, in or outside the limits (the complete "
                f"search found none; best residual {pe:.3g} m, {oe:.3g} rad)")
    if excess > 0:
        return f"short by {excess:.6g} m (best residual {pe:.3g} m, {oe:.3g} rad)"
    return f"best residual {pe:.3g} m, {oe:.3g} rad"


#: Branch labels by the kernel's code (its one table: "q_ref", "virtual:0-7", "scan:0-3",
#: "general:0-23", "pieper:0-15", "numeric:0-255").
BRANCH_LABELS: tuple = tuple(_core.branch_labels())
_core.register_result_type(IKResult, Reason.CONVERGED, [f.name for f in dataclasses.fields(IKResult)])

_SOLVED, _NOT_CLEAN = _core.Status.SOLVED, _core.Status.NOT_CLEAN
_ANALYTIC = _core.ReasonCode.ANALYTIC
_F = _core.FailKind
_MAX_ITER, _OUTSIDE_LIMITS, _OUT_OF_REACH, _BEST_EFFORT = (int(_F.MAX_ITER), int(_F.OUTSIDE_LIMITS),
                                                           int(_F.OUT_OF_REACH), int(_F.BEST_EFFORT))


def branch_label(code: int) -> str:
    """The label of a kernel branch code (``BRANCH_LABELS``; −1: "least-squares", −2: none)."""
    return BRANCH_LABELS[code] if code >= 0 else ("least-squares" if code == -1 else "")


