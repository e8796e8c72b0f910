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
    DEDUP_TOL,
    LIMIT_TOL,
    MAX_ITER,
    MAX_TOL,
    MAX_TRANSLATION,
    NEAR_SOLUTION,
    ORTHO_REPAIR_TOL,
    ORTHO_TOL,
    SINGULAR_SIGMA,
    WARM_RADIUS,
)

SEEDS = ("exact", "paper")
_SEED_CODE = {"exact": 0, "paper": 1}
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
    A = _real_array(T, "pose", "a (4, 4) array or pinocchio.SE3")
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


def _real_array(x, name: str, what: str) -> np.ndarray:
    """``x`` as a float array, or :class:`InvalidInputError` for anything that is not real
    numbers (complex, object, str, bytes, ragged)."""
    from .checks import real_array

    return real_array(x, name, what)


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
    R = T[:, :3, :3]
    dev = np.abs(np.einsum("nki,nkj->nij", R, R) - np.eye(3)).max(axis=(1, 2))
    det = np.linalg.det(R)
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
    """The common case in plain floats: finite, last row exact, rotation orthonormal to
    ORTHO_TOL and right-handed.  Returns None to let the full checks speak."""
    a = T.ravel().tolist()
    if a[12] != 0.0 or a[13] != 0.0 or a[14] != 0.0 or a[15] != 1.0:
        return None
    for x in a:
        if not math.isfinite(x):
            return None
    if max(abs(a[3]), abs(a[7]), abs(a[11])) > MAX_TRANSLATION:
        return None
    r0, r1, r2 = a[0:3], a[4:7], a[8:11]
    # columns c_j = (r0[j], r1[j], r2[j]); check cᵢ·cⱼ = δᵢⱼ
    for i in range(3):
        for j in range(i, 3):
            d = r0[i] * r0[j] + r1[i] * r1[j] + r2[i] * r2[j] - (1.0 if i == j else 0.0)
            if abs(d) > ORTHO_TOL:
                return None
    det = (r0[0] * (r1[1] * r2[2] - r1[2] * r2[1]) - r0[1] * (r1[0] * r2[2] - r1[2] * r2[0])
           + r0[2] * (r1[0] * r2[1] - r1[1] * r2[0]))
    if det < 0:
        return None
    return T[:3, :3].copy(), T[:3, 3].copy()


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
        self._k = arm._kernel
        self._offset = self.wrist.kind == "offset"  # the kernel's θ6 search applies
        self._lower = np.asarray(arm.lower)
        self._upper = np.asarray(arm.upper)
        self._mid = 0.5 * (self._lower + self._upper)
        # a reference beyond these is more than a turn outside the limits
        self._far = ((self._lower - _TWO_PI).tolist(), (self._upper + _TWO_PI).tolist())
        # the kernel's class: analytic (closed form, θ6 search), general (elimination) or
        # numeric (the multi-start Newton, for a geometry the elimination could not take)
        sc = arm.solver_class
        self._numeric = sc.kind == "numeric"
        self._complete = sc.complete
        self._seeds = _core.solver_info(self._k)["seeds"]  # the virtual-wrist seeds apply
        self._multi = None
        if self._numeric:
            from .multistart import MultiStart

            self._multi = MultiStart(self)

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
        q, exc, sing = _core.seeds(self._k, _pose44(R, p), _SEED_CODE[seed], h)
        return [AnalyticSolution(tuple(q[b].tolist()), b, float(exc[b]), bool(sing[b])) for b in range(8)]

    def _newton(self, q0, T: np.ndarray, tol: float, max_iter: int):
        """Newton on the real arm from ``q0`` (kernel): (q, iterations, pe, oe)."""
        q, it, pe, oe = _core.newton_many(self._k, np.ascontiguousarray(q0, dtype=float).reshape(1, 6), T,
                                          tol, max_iter)
        return q[0], int(it[0]), float(pe[0]), float(oe[0])

    def _fk_jac(self, q):
        """Tip pose (4, 4) and Jacobian (6, 6) at ``q`` from the kernel, base frame."""
        T, J = _core.fk_many(self._k, np.ascontiguousarray(q, dtype=float).reshape(1, 6), True)
        return T[0], J[0]

    # ----------------------------------------------------------------- helpers
    def _wrap_into_limits(self, q: np.ndarray, ref=None) -> tuple[np.ndarray, float]:
        """Shift angles by turns into the limits, near ``ref`` (or the middle of each range);
        returns the shifted q and the largest violation left (0 when within limits, up to
        :data:`~offsetik.config.LIMIT_TOL`).  The kernel's ``wrap_into_limits``."""
        r = None if ref is None else np.ascontiguousarray(ref, dtype=float)
        qw, viol = _core.wrap_limits(self._k, np.ascontiguousarray(q, dtype=float), r)
        return qw, viol

    def _violation(self, q: np.ndarray) -> tuple[int, float]:
        lo, hi = self._lower, self._upper
        v = np.maximum(lo - q, q - hi)
        i = int(np.argmax(v))
        return i, float(max(v[i], 0.0))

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
        if self._numeric:
            return self._multi.ik(_pose44(*parse_pose(T)), qr, float(tol), int(max_iter),
                                  bool(best_effort), bool(nearest))
        args = (qr, float(tol), int(max_iter), _SEED_CODE[seed], bool(nearest))
        st = None
        if type(T) is np.ndarray and T.dtype == np.float64 and T.shape == (4, 4):
            # the kernel checks the common case itself (status 3: not a clean rigid transform)
            Tt = T
            st = _core.ik_one(self._k, T, *args)
        if st is None or st[0] == 3:
            R, p = parse_pose(T)  # names what is wrong, or repairs the rotation and warns
            Tt = _pose44(R, p)
            st = _core.ik_one(self._k, Tt, *args)
        return self._finish(Tt, qr, st, tol, max_iter, seed, best_effort)

    def _finish(self, Tt, qr, st, tol, max_iter, seed, best_effort) -> IKResult:
        """The IKResult of one pose from the kernel's answer ``st`` (see ``_core.ik_one``)."""
        (status, q, it, pe, oe, code, reason, singular, complete, best, near, excess,
         outside) = st
        if status == 0:
            r = IKResult._solved(q, pe + oe < tol, it, pe, oe, BRANCH_LABELS[code],
                                 Reason.ANALYTIC if reason == 1 else Reason.CONVERGED, singular)
            return r if complete else dataclasses.replace(r, complete=False)
        R = np.ascontiguousarray(Tt[:3, :3])
        p = Tt[:3, 3].copy()
        best = None if best is None else (best[0], np.array(best[1]), *best[2:5], BRANCH_LABELS[best[5]])
        near = None if near is None else (near[0], np.array(near[1]), *near[2:5], BRANCH_LABELS[near[5]])
        outside = [(o[0], np.array(o[1]), o[2], o[3], o[4], BRANCH_LABELS[o[5]]) for o in outside]
        return self._failure(R, p, best, outside, excess, tol, max_iter, seed, best_effort, near)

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
        r = 3
        if type(T) is np.ndarray and T.dtype == np.float64 and T.shape == (4, 4):
            r = _core.follow(self._k, T, *args)  # 3: not a clean rigid transform
        if isinstance(r, int):
            r = _core.follow(self._k, _pose44(*parse_pose(T)), *args)
        if r is None:
            return None
        q, it, pe, oe, singular = r
        return IKResult(q=q, success=pe + oe < tol, iterations=it, position_error=pe,
                        orientation_error=oe, branch="continuation", singular=singular)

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
        k1, *arrays = _core.follow_path(self._k, T, int(k0), np.ascontiguousarray(q_good, dtype=float), ql,
                                        float(max_step), float(tol), int(max_iter))
        m = k1 - int(k0)
        return (k1, *(a[:m] for a in arrays))

    def _failure(self, R, p, best, outside, excess, tol, max_iter, seed,
                 best_effort, near=None) -> IKResult:
        """Result for a pose with no in-limit solution: say why, never NaN.

        ``outside`` holds the converged solutions that violate the limits, from the search
        that came before; ``excess`` (metres) is the θ6 search's smallest reach excess of
        joints 1-3 (offset wrists).
        """
        Rw, pw = R, p
        if near is not None:
            _, qb, it, pe, oe, br = near
            return IKResult(
                q=_ro(qb), success=False, iterations=it, position_error=pe,
                orientation_error=oe, branch=br, reason=Reason.MAX_ITER,
                detail=(f"best residual {pe + oe:.3g} m+rad after {it} iterations, above "
                        f"tol {tol:g} (double precision reaches about 1e-15)"))
        if outside:
            viol, qw, it, pe, oe, br = min(outside, key=lambda t: t[0])
            j, v = self._violation(qw)
            detail = f"the nearest violates q{j + 1} ({self.arm.joint_names[j]}) by {v:.6g} rad"
            return IKResult(q=_ro(qw), success=False, iterations=it, position_error=pe,
                            orientation_error=oe, branch=br,
                            reason=Reason.OUTSIDE_LIMITS, detail=detail)
        if self._offset:
            excess = max(excess, 0.0)  # from the search just run for this pose
        elif self._seeds:
            excess = self.reach_excess(R, p, seed)
        else:  # a complete search found no configuration at all, in or outside the limits
            excess = math.inf
        if best is None and not best_effort:  # nothing was even tried: no start exists
            qw = self._mid.copy()
            pe, oe = self._pose_error(qw, R, p)
            best = (pe + oe, qw, 0, pe, oe, "")
        if best_effort:
            # the plain answer's configuration (below) is a start: LM only descends from it,
            # so best effort is never further from the pose than the plain answer
            starts = self._lsq_starts(R, p, seed)
            # (without a best attempt the plain answer is the middle of the limits)
            starts.insert(0, self._mid.copy() if best is None else self._wrap_into_limits(best[1])[0])
            qw, it, pe, oe = self._least_squares(starts, Rw, pw)
            return IKResult(q=_ro(qw), success=False,
                            iterations=it, position_error=pe, orientation_error=oe,
                            branch="least-squares", reason=Reason.BEST_EFFORT,
                            detail=_reach_detail(excess, pe, oe))
        _, q, it, pe, oe, br = best
        qw, viol = self._wrap_into_limits(q)
        if viol > 0:  # report an in-limit configuration: the best attempt clipped into the limits
            qw = np.clip(qw, self._lower, self._upper)
            pe, oe = self._pose_error(qw, R, p)
        reason = Reason.OUT_OF_REACH if excess > 0 else Reason.NO_SOLUTION
        return IKResult(q=_ro(qw), success=False, iterations=it, position_error=pe,
                        orientation_error=oe, branch=br, reason=reason,
                        detail=_reach_detail(excess, pe, oe))

    def _lsq_starts(self, R, p, seed) -> list:
        """Starts of the least-squares fallback: the analytic seeds, or (arms without them)
        the general elimination's roots, whose real parts lie near the closest configurations."""
        if self._seeds:
            return [s.q for s in self.seeds(R, p, seed)]
        if _core.solver_info(self._k)["kind"] != "general":
            return []
        n, Q, _ = _core.general_candidates(self._k, _pose44(R, p))
        return list(Q) if n > 0 else []

    def _pose_error(self, q, R, p) -> tuple[float, float]:
        """(‖dP‖ m, ‖dAng‖ rad) of configuration ``q`` against the target (R, p)."""
        Tq, _ = self._fk_jac(q)
        return float(np.linalg.norm(p - Tq[:3, 3])), angle_of(Tq[:3, :3].T @ R)

    def reach_excess(self, R, p, seed: str = "exact") -> float:
        """How far (metres) joints 1–3 fall short of placing the wrist centre (0 if they can).

        For offset wrists this is the minimum over the wrist-centre circle (exact up to the
        θ6 sampling); otherwise it is read from the virtual-wrist seeds (arms without them
        have no such measure: ``inf`` when nothing reaches the pose is the caller's to say).
        """
        if self._offset:
            return max(_core.solve_all(self._k, _pose44(R, p), None, 1e-10, 0, _SEED_CODE[seed], False)[2], 0.0)
        return min(s.excess for s in self.seeds(R, p, seed))

    def _least_squares(self, starts, Rw, pw, iters: int = 100):
        """Box-constrained Levenberg–Marquardt from several starts: the in-limit
        configuration nearest (least squares on [dP; dAng], metres and radians) to a pose
        that cannot be reached exactly."""
        lo, hi = self._lower, self._upper

        def residual(q):
            Tq, J = self._fk_jac(q)
            Rq = Tq[:3, :3]
            dx = np.concatenate([pw - Tq[:3, 3], Rq @ _log3(Rq.T @ Rw)])
            return J, dx, float(dx @ dx)

        best = None
        for q0 in starts:
            q = np.clip(np.array(q0, float), lo, hi)
            J, dx, err = residual(q)
            lam = 1e-3
            it = 0
            for it in range(iters):
                H = J.T @ J
                g = J.T @ dx
                dq = np.linalg.solve(H + lam * np.diag(np.diag(H) + 1e-9), g)
                qn = np.clip(q + dq, lo, hi)
                Jn, dxn, errn = residual(qn)
                if errn < err:
                    done = err - errn < 1e-15 * max(1.0, err)
                    q, J, dx, err = qn, Jn, dxn, errn
                    lam = max(lam / 3.0, 1e-12)
                    if done:
                        break
                else:
                    lam *= 4.0
                    if lam > 1e8:
                        break
            if best is None or err < best[0]:
                best = (err, q, it)
        _, q, it = best
        Tq, _ = self._fk_jac(q)
        return q, it, float(np.linalg.norm(pw - Tq[:3, 3])), angle_of(Tq[:3, :3].T @ Rw)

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
        if self._numeric:
            out = self._multi.ik_all(T, qr, float(tol), int(max_iter))
            return self._expand(out) if expand_turns else out
        found, _, _, complete = _core.solve_all(self._k, T, qr, float(tol), int(max_iter),
                                                _SEED_CODE[seed], bool(extra_seeds))
        out = [self._result(np.array(q), it, pe, oe, tol, BRANCH_LABELS[code], singular=singular,
                            complete=complete)
               for q, it, pe, oe, code, singular in found]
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
def _ro(q: np.ndarray) -> np.ndarray:
    q = np.array(q, dtype=float)
    q.setflags(write=False)
    return q


def _reach_detail(excess: float, pe: float, oe: float) -> str:
    if math.isinf(excess):
        return (f"no configuration reaches the pose, in or outside the limits (the complete "
                f"search found none; best residual {pe:.3g} m, {oe:.3g} rad)")
    if excess > 0:
        return f"short by {excess:.6g} m (best residual {pe:.3g} m, {oe:.3g} rad)"
    return f"best residual {pe:.3g} m, {oe:.3g} rad"


#: Branch labels by the kernel's code (its one table: "q_ref", "virtual:0-7", "scan:0-3",
#: "general:0-23").
BRANCH_LABELS: tuple = tuple(_core.branch_labels())


def _log3(R: np.ndarray) -> np.ndarray:
    import pinocchio as pin

    return pin.log3(R)
