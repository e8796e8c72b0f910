"""The IK solver: virtual-wrist analytic seeds polished by Newton on the real arm.

:class:`Solver` is built once per arm (``arm.ik`` and ``arm.ik_all`` create it on first
use) and holds everything the per-pose path needs: the virtual arm, the Newton workspace
and the constant transforms.

Seeds
-----
``"paper"``
    Eq. (10) of the paper, generalised: the target is shifted by the wrist offset as it is
    at θ6 = 0 (for the HSR-BR606, −d5 along the tool's Y), then the virtual arm is solved.
``"exact"`` (default)
    The wrist centre is exact once θ6 is known: O4 = p − R·R_Mᵀ·R6(θ6)ᵀ·(O5 − O4)
    (``docs/errata.md`` item 3).  Starting from the paper seed, each branch is re-solved with the
    offset rotated by its own θ6, :data:`EXACT_REFINE` times.

Default branch of :meth:`Solver.ik` without ``q_ref``: the seeds are tried in branch order
0–7 (bit 2: shoulder, bit 1: elbow, bit 0: wrist flip, as numbered by
:class:`~offsetik.analytic.VirtualArm`), those whose angles fit the joint limits first, and
the first Newton result that converges within the limits is returned.  On offset wrists,
after :data:`COLD_TRIES` seeds the complete search of :meth:`Solver.ik_all` takes over and
its first solution (scan order) is returned.

With ``q_ref``: Newton from q_ref; when it converges within the limits at a joint-space
distance ``d`` (≤ :data:`WARM_RADIUS`), every nearer solution has its θ6 within ``d`` of
q_ref's, so on offset wrists only that arc of the θ6 search is run
(``OffsetScan.candidates(window=..., known=..., ref=...)``): the Newton result's own root
is not refined again, and brackets whose joints 1–3 stay well away from q_ref are skipped.
When the Jacobian certifies that no other solution can be nearer (``Solver._isolated``)
even the arc is skipped.  Otherwise all solutions are searched and the nearest returned.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from dataclasses import dataclass

from . import _core
from .errors import InvalidInputError
from .results import IKResult, Reason

__all__ = [
    "CLIP_TOL",
    "COLD_ITER",
    "COLD_TRIES",
    "DEDUP_TOL",
    "EXACT_REFINE",
    "LIMIT_TOL",
    "MID_FACTOR",
    "MID_FLOOR",
    "MERGE_EXCESS",
    "NEAR_SOLUTION",
    "NEAR_TOL",
    "ORTHO_REPAIR_TOL",
    "ORTHO_TOL",
    "PIN_ITERS",
    "POLISH_BELOW",
    "REPLACE_MARGIN",
    "SCAN_EXCESS_TOL",
    "SEEDS",
    "SINGULAR_SIGMA",
    "SLOW_POLISH",
    "Solver",
    "angle_of",
    "check_options",
    "parse_pose",
    "WARM_RADIUS",
    "OrthonormalizationWarning",
]

#: A rotation whose ‖RᵀR − I‖ (max entry) is below this is accepted as it is.
ORTHO_TOL = 1e-9
#: Between ORTHO_TOL and this, the rotation is re-orthonormalised with a warning; above, rejected.
ORTHO_REPAIR_TOL = 1e-4
#: A failed solve whose best residual (metres + radians) is below this was converging:
#: it is reported as MAX_ITER (tolerance or iteration budget too tight), not as no solution.
NEAR_SOLUTION = 1e-8
#: Two solutions closer than this (max joint difference, radians, modulo 2π) are one.
DEDUP_TOL = 1e-6
#: Solutions may exceed a joint limit by this much (radians) and still count as within it.
LIMIT_TOL = 1e-9
#: ``ik`` without q_ref on an offset wrist tries this many seeds (those within limits
#: first) before handing over to the complete search of ``ik_all``.
COLD_TRIES = 8
#: Newton iterations allowed per seed in that first pass (a good seed needs about 4).
COLD_ITER = 12
#: A root of the θ6 scan whose joints 1–3 miss the wrist centre by more than this (metres)
#: lies on the clamped continuation of a branch: it is refined to full precision first.
SCAN_EXCESS_TOL = 1e-7
#: Such roots within this reach excess (metres) of a branch merge are still polished by
#: Newton (with the caller's max_iter, like every start); farther ones are dropped.
MERGE_EXCESS = 0.02
#: A scan root that Newton needs more iterations than this to polish is refined to full
#: precision and polished again.
SLOW_POLISH = 4
#: Two converged solutions closer than this (radians) are one when their midpoint also
#: solves the pose (a near-singular configuration reached twice).
NEAR_TOL = 1e-3
#: Two such solutions are one only when the midpoint's error is at most MID_FACTOR times
#: the larger of theirs, plus MID_FLOOR (metres + radians, round-off).
MID_FACTOR = 4.0
MID_FLOOR = 1e-14
#: A solution whose Jacobian's smallest singular value is below this is flagged singular.
SINGULAR_SIGMA = 1e-7
#: A converged solution this close (radians) outside a limit is clipped onto it and kept
#: when it still solves the pose (a solution on a limit at a singular pose).
CLIP_TOL = 1e-6
#: ``ik_all``: a root polished to an error between POLISH_BELOW·tol and tol gets up to two
#: more Newton steps (towards POLISH_BELOW·tol), kept when they reduce the error.
POLISH_BELOW = 1e-2
#: A later start reaching a configuration already found replaces it when its error is
#: smaller by more than this (metres + radians): below, "more exact" is round-off.
REPLACE_MARGIN = 1e-13
#: Gauss–Newton steps, at most, polishing a solution put onto its limits (see
#: ``Solver._onto_limits``).
PIN_ITERS = 4
#: Refinement passes of the ``"exact"`` seed.
EXACT_REFINE = 2
#: ``ik(T, q_ref)`` accepts the Newton result started at q_ref when it is certainly the
#: nearest solution (see ``Solver._isolated``: no other solution can lie closer, from the
#: Jacobian's smallest singular value) and it moved less than this (radians, Euclidean);
#: otherwise it searches all solutions for the nearest.
WARM_RADIUS = 0.5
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


def parse_pose(T) -> tuple[np.ndarray, np.ndarray]:
    """Validate a target pose and return its rotation (3, 3) and position (3,).

    Parameters
    ----------
    T : ndarray, shape (4, 4), or pinocchio.SE3
        Homogeneous transform, metres.

    Raises
    ------
    InvalidInputError
        Wrong type or shape, NaN/inf, a last row other than (0, 0, 0, 1), a rotation that is
        not orthonormal within :data:`ORTHO_REPAIR_TOL` or not right-handed (det < 0).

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
    try:
        A = np.asarray(T)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"pose must be a (4, 4) array or pinocchio.SE3, got {type(T).__name__}") from exc
    if A.dtype.kind not in "fiu":
        raise InvalidInputError(
            f"pose must hold real numbers (a float (4, 4) array), got dtype {A.dtype}"
        )
    A = A.astype(float, copy=False)
    if A.shape != (4, 4):
        raise InvalidInputError(f"pose must have shape (4, 4), got {A.shape}")
    if not np.isfinite(A).all():
        raise InvalidInputError("pose contains NaN or inf")
    if np.abs(A[3] - (0.0, 0.0, 0.0, 1.0)).max() > 1e-9:
        raise InvalidInputError(f"pose's last row must be (0, 0, 0, 1), got {A[3].tolist()}")
    R = A[:3, :3]
    dev = float(np.abs(R.T @ R - np.eye(3)).max())
    det = float(np.linalg.det(R))
    if det < 0:
        raise InvalidInputError(
            f"pose rotation is not right-handed (det = {det:.6g}): it contains a reflection"
        )
    if dev > ORTHO_TOL:
        if dev > ORTHO_REPAIR_TOL:
            raise InvalidInputError(
                f"pose rotation is not orthonormal: max |RᵀR − I| = {dev:.3g} exceeds "
                f"{ORTHO_REPAIR_TOL:g}; pass a proper rotation matrix"
            )
        U, _, Vt = np.linalg.svd(R)
        R = U @ Vt
        warnings.warn(
            f"pose rotation was off orthonormal by {dev:.3g} (tolerance {ORTHO_TOL:g}); "
            "re-orthonormalised",
            OrthonormalizationWarning,
            stacklevel=3,
        )
    return np.ascontiguousarray(R), A[:3, 3].copy()


def _parse_fast(T: np.ndarray):
    """The common case in plain floats: finite, last row exact, rotation orthonormal to
    ORTHO_TOL and right-handed.  Returns None to let the full checks speak."""
    a = T.ravel().tolist()
    if a[12] != 0.0 or a[13] != 0.0 or a[14] != 0.0 or a[15] != 1.0:
        return None
    for x in a:
        if not math.isfinite(x):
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
    """Raise :class:`InvalidInputError` for a bad ``tol``, ``max_iter`` or ``seed``."""
    if not isinstance(tol, (int, float)) or not math.isfinite(tol) or tol <= 0:
        raise InvalidInputError(f"tol must be a positive finite number (metres + radians), got {tol!r}")
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 0:
        raise InvalidInputError(f"max_iter must be a whole number >= 0, got {max_iter!r}")
    if seed not in SEEDS:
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
        self.scan = None
        if self.wrist.kind == "offset":
            from .exhaustive import OffsetScan

            self.scan = OffsetScan(arm.screw_axes, arm.fk(np.zeros(6)), self.wrist.center)
        self._lower = np.asarray(arm.lower)
        self._upper = np.asarray(arm.upper)
        self._mid = 0.5 * (self._lower + self._upper)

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
        """Shift angles by multiples of 2π into the limits (near ``ref`` when given).

        Each angle is first moved to the turn nearest ``ref`` (or the middle of its range);
        if that is outside the limits, one turn up or down is tried.

        Returns the shifted q and the largest violation left (0 when within limits, up to
        :data:`LIMIT_TOL`).
        """
        lo, hi = self._lower, self._upper
        centre = self._mid if ref is None else ref
        x = q + np.round((centre - q) / _TWO_PI) * _TWO_PI
        below = x < lo - LIMIT_TOL
        above = x > hi + LIMIT_TOL
        if below.any() or above.any():
            up = x + _TWO_PI
            down = x - _TWO_PI
            x = np.where(below & (up <= hi + LIMIT_TOL), up, x)
            x = np.where(above & (down >= lo - LIMIT_TOL), down, x)
            worst = float(np.max(np.maximum(lo - x, x - hi)))
            return x, (worst if worst > LIMIT_TOL else 0.0)
        return x, 0.0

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
           seed: str = "exact", best_effort: bool = False, nearest: bool = True) -> IKResult:
        """Solve one pose.

        Parameters
        ----------
        T : ndarray (4, 4) or pinocchio.SE3
            Target pose of the tip in the base frame (metres).
        q_ref : array_like (6,), optional
            Reference configuration: the in-limit solution nearest to it is returned.
            Without it, the default branch (see the module docstring).
        tol : float
            Convergence tolerance on ‖dP‖ + ‖dAng‖ (metres + radians).
        max_iter : int
            Newton iterations allowed per start.
        seed : {"exact", "paper"}
            Which analytic seed to start from.
        best_effort : bool
            When no exact solution exists, return the least-squares nearest configuration
            (``success=False``, reason BEST_EFFORT) instead of the best failed attempt.
        nearest : bool
            With ``q_ref``: ``True`` (default) returns the in-limit solution nearest to
            q_ref, proven by searching the θ6 arc a nearer one could lie on.  ``False``
            returns Newton's answer from q_ref as soon as it converges within the limits
            and within :data:`WARM_RADIUS` of q_ref (what damped-Newton solvers such as
            ``ik_LM`` or TRAC-IK return: a nearby solution, usually but not always the
            nearest; for control loops that continue from the current configuration).
            Otherwise, or when Newton fails, the nearest solution is searched as with
            ``True``.

        Returns
        -------
        IKResult
            Never contains NaN; ``success`` tells whether the pose was reached within limits.
        """
        R, p = parse_pose(T)
        check_options(tol, max_iter, seed)
        if not isinstance(nearest, (bool, np.bool_)):
            raise InvalidInputError(f"nearest must be True or False, got {nearest!r}")
        qr = None if q_ref is None else self.arm.check_q(q_ref, "q_ref")
        Tt = _pose44(R, p)
        # the kernel's first stage: seeds + Newton (cold) or Newton from q_ref + certificate
        st = _core.ik_one(self._k, Tt, qr, float(tol), int(max_iter), _SEED_CODE[seed], bool(nearest))
        return self._finish(R, p, Tt, qr, st, tol, max_iter, seed, best_effort)

    def _finish(self, R, p, Tt, qr, st, tol, max_iter, seed, best_effort) -> IKResult:
        """The result of one pose from the kernel's first stage ``st`` (see ``ik_one``),
        running the complete search where that stage could not conclude."""
        status, q, it, pe, oe, branch, reason, singular, best, near, warm = st
        if status == 0:
            label = "q_ref" if branch < 0 else f"virtual:{branch}"
            rs = Reason.ANALYTIC if reason == 1 else Reason.CONVERGED
            return self._result(np.array(q), it, pe, oe, tol, label, rs, singular=singular)
        best = None if best is None else (best[0], np.array(best[1]), *best[2:5], _label(best[5]))
        near = None if near is None else (near[0], np.array(near[1]), *near[2:5], _label(near[5]))
        if qr is not None:
            converged, qw, dist, viol, smin = warm
            if converged and viol == 0.0 and dist <= WARM_RADIUS and self.scan is not None:
                qw = np.array(qw)
                # a nearer solution has |θ6 − q_ref6| < dist: polish only those roots
                found, _ = self._solve_all(R, p, R, p, qr, tol, max_iter, seed, False, window=dist, known=qw)
                mine = self._result(qw, best[2], best[3], best[4], tol, "q_ref",
                                    singular=smin < SINGULAR_SIGMA)
                # (on a singular flat the scan's root may differ from Newton's landing
                # point by ~1e-6 without being a different configuration)
                if not found or float(np.linalg.norm(found[0].q - qr)) > dist - DEDUP_TOL:
                    return mine
                return found[0]
        sols, outside = self._solve_all(R, p, R, p, qr, tol, max_iter, seed, False)
        if sols:
            return sols[0]
        return self._failure(R, p, R, p, best, outside, tol, max_iter, seed, best_effort, near)

    def follow(self, T, q_prev, max_step: float, *, tol: float = 1e-10,
               max_iter: int = 30) -> IKResult | None:
        """Continuation along a path: Newton on the real arm from the previous solution.

        Returns the converged in-limit configuration when no joint moved more than
        ``max_step`` (radians), else None (then ask :meth:`ik` with ``q_ref=q_prev`` for the
        nearest solution).  This is how :func:`offsetik.trajectory.track` stays on one branch
        cheaply; unlike :meth:`ik` it does not certify that the result is the in-limit
        solution nearest ``q_prev``, only that it is reached continuously from it.
        """
        R, p = parse_pose(T)
        check_options(tol, max_iter, "exact")
        qr = self.arm.check_q(q_prev, "q_prev")
        q, it, pe, oe = self._newton(qr, _pose44(R, p), tol, max_iter)
        if pe + oe >= tol:
            return None
        qw, viol = self._wrap_into_limits(q, qr)
        if viol > 0.0 or float(np.max(np.abs(qw - qr))) > max_step:
            return None
        smin = _core.sigma_min(self._k, np.ascontiguousarray(q))
        return self._result(qw, it, pe, oe, tol, "continuation", singular=smin < SINGULAR_SIGMA)

    def _failure(self, R, p, Rw, pw, best, outside, tol, max_iter, seed,
                 best_effort, near=None) -> IKResult:
        """Result for a pose with no in-limit solution: say why, never NaN.

        ``outside`` holds the converged solutions that violate the limits, from the search
        that came before; for offset wrists the scan's reach excess is also at hand.
        """
        if not outside and self.scan is None:
            for s in self.seeds(R, p, seed):
                q, it, pe, oe = self._newton(np.array(s.q), _pose44(Rw, pw), tol, max_iter)
                if pe + oe < tol:
                    qw, viol = self._wrap_into_limits(q)
                    outside.append((viol, qw, it, pe, oe, f"virtual:{s.branch}"))
        if near is not None:
            _, qb, it, pe, oe, br = near
            return IKResult(
                q=_ro(qb), success=False, iterations=it, position_error=pe,
                orientation_error=oe, branch=br, reason=Reason.MAX_ITER,
                detail=(f"best residual {pe + oe:.3g} m+rad after {it} iterations, above "
                        f"tol {tol:g}: raise max_iter, or loosen tol (double precision "
                        f"reaches about 1e-15)"))
        if outside:
            viol, qw, it, pe, oe, br = min(outside, key=lambda t: t[0])
            j, v = self._violation(qw)
            detail = (f"outside joint limits: nearest solution violates q{j + 1} "
                      f"({self.arm.joint_names[j]}) by {v:.6g} rad")
            return IKResult(q=_ro(qw), success=False, iterations=it, position_error=pe,
                            orientation_error=oe, branch=br,
                            reason=Reason.OUTSIDE_LIMITS, detail=detail)
        if self.scan is not None:
            excess = max(self.scan.min_excess, 0.0)  # from the scan just run for this pose
        else:
            excess = self.reach_excess(R, p, seed)
        if best_effort or best is None:
            starts = [s.q for s in self.seeds(R, p, seed)]
            if best is not None:
                starts.insert(0, self._wrap_into_limits(best[1])[0])
            qw, it, pe, oe = self._least_squares(starts, Rw, pw)
            return IKResult(q=_ro(qw), success=False,
                            iterations=it, position_error=pe, orientation_error=oe,
                            branch="least-squares", reason=Reason.BEST_EFFORT,
                            detail=_reach_detail(excess, pe, oe))
        _, q, it, pe, oe, br = best
        qw, _ = self._wrap_into_limits(q)
        reason = Reason.OUT_OF_REACH if excess > 0 else Reason.NO_SOLUTION
        return IKResult(q=_ro(qw), success=False, iterations=it, position_error=pe,
                        orientation_error=oe, branch=br, reason=reason,
                        detail=_reach_detail(excess, pe, oe))

    def reach_excess(self, R, p, seed: str = "exact") -> float:
        """How far (metres) joints 1–3 fall short of placing the wrist centre (0 if they can).

        For offset wrists this is the minimum over the wrist-centre circle (exact up to the
        θ6 sampling); otherwise it is read from the virtual-wrist seeds.
        """
        if self.scan is not None:
            self.scan.candidates(R, p)
            return max(self.scan.min_excess, 0.0)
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
        pe, oe = self._pose_error(q, Rw, pw)
        return q, it, pe, oe

    def ik_all(self, T, q_ref=None, *, tol: float = 1e-10, max_iter: int = 30,
               seed: str = "exact", expand_turns: bool = False,
               extra_seeds: bool = False) -> list[IKResult]:
        """Every distinct in-limit solution found for one pose.

        Parameters
        ----------
        T : ndarray (4, 4) or pinocchio.SE3
            Target pose of the tip in the base frame.
        q_ref : array_like (6,), optional
            Sort the solutions by distance to it (Euclidean in joint space).
        tol, max_iter, seed :
            As for :meth:`ik`.
        expand_turns : bool
            For joints whose range exceeds 2π, also return the equivalent angles ±2π that
            lie within limits (each as its own result).
        extra_seeds : bool
            Offset wrists: also start Newton from the 8 virtual-wrist seeds (the θ6 scan
            alone is complete; the seeds are always used when it finds no root).

        Returns
        -------
        list of IKResult
            Deduplicated (one per arm configuration), within limits, each verified by
            forward kinematics to ``tol``.  Empty when the pose cannot be reached.
        """
        R, p = parse_pose(T)
        check_options(tol, max_iter, seed)
        qr = self.arm.check_q(q_ref, "q_ref") if q_ref is not None else None
        Rw, pw = R, p
        found, _ = self._solve_all(R, p, Rw, pw, qr, tol, max_iter, seed, extra_seeds)
        if expand_turns:
            found = self._expand(found)
        return found

    def _solve_all(self, R, p, Rw, pw, qr, tol, max_iter, seed, extra_seeds, window=None,
                   known=None):
        """All in-limit solutions (sorted by distance to ``qr`` when given) and the
        converged ones that lie outside the limits, as (violation, q, it, pe, oe, label).

        With ``window`` (radians, offset wrists only), only the scan's roots whose θ6 lies
        within ``window`` of q_ref's are polished, and no seeds are used: every solution
        nearer to q_ref than ``window`` is among them.  ``known`` (with ``window``) is a
        solution already in hand: its own root is not polished again.
        """
        found: list[IKResult] = []
        outside = []
        complete = self.wrist.kind != "general"
        starts = []
        scan_pos = []  # for each scan start, its index among the scan's candidates
        if self.scan is not None:
            hint6 = None if qr is None else float(qr[5])
            cands = None
            if window is not None:
                cands = self.scan.candidates(R, p, hint6, window=(hint6, window + 1e-9),
                                             known=known, ref=qr)
            if cands is None:
                cands = self.scan.candidates(R, p, hint6)
            if window is not None:
                keep = [i for i, c in enumerate(cands)
                        if abs((c[0] - qr[5] + math.pi) % _TWO_PI - math.pi) <= window + 1e-9]
            else:
                keep = list(range(len(cands)))
            if keep:
                scan = self.scan
                Q, exc = scan.joint_angles(R, p, [cands[i][0] for i in keep],
                                           [cands[i][1] for i in keep])
                # a quickly refined root that seems to lie where its branch does not exist
                # may be a real root next to a branch merge: refine it fully first
                redo = [k for k, i in enumerate(keep)
                        if exc[k] > SCAN_EXCESS_TOL and i in scan.bracket_of]
                if redo:
                    t6 = scan.refine([keep[k] for k in redo])
                    Q2, exc2 = scan.joint_angles(R, p, t6, [cands[keep[k]][1] for k in redo])
                    for m, k in enumerate(redo):
                        Q[k], exc[k] = Q2[m], exc2[m]
                for k, (i, q0, e) in enumerate(zip(keep, Q, exc)):
                    # roots of the clamped continuation just past a branch merge are kept
                    # as starts: the real root is often on the other side of the merge
                    if e <= MERGE_EXCESS:
                        starts.append((q0, f"scan:{cands[i][1]}", cands[i][2]))
                        scan_pos.append(i)
            if window is not None:
                extra_seeds = False
                if not starts:
                    return found, outside
        families = self.scan.families if self.scan is not None else 0
        # The scan is complete for offset wrists; there the virtual-wrist seeds are extra
        # starts only when asked (extra_seeds=True) or when the scan found no root at all.
        # For the other kinds they are the only starts.
        if self.scan is not None and self.scan.unreachable:
            return found, outside  # no θ6 places the wrist centre: nothing to polish
        if self.scan is None or extra_seeds or not starts:
            for s in self.seeds(R, p, seed, hint=qr):
                if s.singular and families:
                    continue  # a member of a family the scan already represents
                starts.append((np.array(s.q), f"virtual:{s.branch}", s.singular))
        polished = [self._newton(q0, _pose44(Rw, pw), tol, max_iter) for q0, _, _ in starts]

        if self.scan is not None and self.scan.bracket_of:
            self._repolish(R, p, Rw, pw, tol, max_iter, starts, polished, scan_pos)
        for k, (q, it, pe, oe) in enumerate(polished):
            # converged, but not deeply: at an ill-conditioned root the joints can still be
            # ~tol/σ_min from it (two more steps reach it; well-conditioned roots overshoot
            # far below tol and are left alone)
            if POLISH_BELOW * tol <= pe + oe < tol:
                q2, it2, pe2, oe2 = self._newton(q, _pose44(Rw, pw), POLISH_BELOW * tol, 2)
                if pe2 + oe2 < pe + oe:
                    polished[k] = (q2, it + it2, pe2, oe2)
        found_q = np.empty((len(starts), 6))
        for (q0, label, singular), (q, it, pe, oe) in zip(starts, polished):
            if pe + oe >= tol:
                continue
            qw, viol = self._wrap_into_limits(q, qr)
            if 0.0 < viol <= CLIP_TOL:
                # on a limit at a singular pose the root is only known to ~sqrt(eps) along
                # the null direction: put it onto the limit and keep it if it still solves
                qc, pc, oc = self._onto_limits(qw, Rw, pw, tol)
                if pc + oc < tol:
                    qw, viol, pe, oe = qc, 0.0, pc, oc
            if viol > 0.0:
                outside.append((viol, qw, it, pe, oe, label))
                continue
            dup = None
            if found:
                # (Solver._same_solution against every found one, its first test vectorised)
                dmax = _max_angle_diff(found_q[:len(found)], qw)
                for k in np.nonzero(dmax <= NEAR_TOL)[0]:
                    if dmax[k] < DEDUP_TOL or self._same_solution(qw, found[k].q, Rw, pw, tol):
                        dup = int(k)
                        break
            res = self._result(qw, it, pe, oe, tol, label, singular=singular, complete=complete)
            if dup is None:
                found_q[len(found)] = qw
                found.append(res)
            elif pe + oe < found[dup].error - REPLACE_MARGIN:
                found[dup] = res  # the same configuration, reached more exactly
                found_q[dup] = qw
        if qr is not None:
            found.sort(key=lambda r: float(np.sum((r.q - qr) ** 2)))
        return found, outside

    def _repolish(self, R, p, Rw, pw, tol, max_iter, starts, polished, scan_pos) -> None:
        """Second pass for scan roots that Newton could not polish, or that converged onto
        the same configuration as another root (two roots closer than the quick refinement
        resolves): refine their θ6 to full precision and polish again, in place."""
        scan = self.scan
        bad = set()
        good = []  # start index of converged roots
        good_q = np.empty((len(scan_pos), 6))
        for k, ci in enumerate(scan_pos):
            q, it, pe, oe = polished[k]
            bracketed = ci in scan.bracket_of
            if bracketed and (pe + oe >= tol or it > SLOW_POLISH):
                # not polished, or polished slowly (a near-singular root, where a rough θ6
                # lands on a neighbour of the exact configuration)
                bad.add(k)
                continue
            if pe + oe >= tol:
                continue
            if good:
                # two roots, one configuration: refine the bracketed ones (a quickly
                # refined bracket root may have landed on a neighbour found by the
                # merge or minimum search)
                for j in np.nonzero(_max_angle_diff(good_q[:len(good)], q) < DEDUP_TOL)[0]:
                    other = good[j]
                    bad.update(x for x in (k, other) if scan_pos[x] in scan.bracket_of)
            good_q[len(good)] = q
            good.append(k)
        if not bad:
            return
        bad = sorted(bad)
        t6 = scan.refine([scan_pos[k] for k in bad])
        branches = [int(starts[k][1].split(":")[1]) for k in bad]
        Q, _ = scan.joint_angles(R, p, t6, branches)
        old = {k: polished[k] for k in bad}
        for k, q0 in zip(bad, Q):
            polished[k] = self._newton(q0, _pose44(Rw, pw), tol, max_iter)
        # a root that had converged (slowly) to a configuration of its own and now lands on
        # another start's keeps its first result (two roots ~1e-4 apart at a near-singular
        # pose, where the basins are tiny)
        conv = [j for j, r in enumerate(polished) if r[2] + r[3] < tol]
        back = []
        for k in bad:
            qo, _, po, oo = old[k]
            if po + oo >= tol:
                continue
            others = [polished[j][0] for j in conv if j != k]
            if (any(_same(polished[k][0], x) for x in others)
                    and not any(_same(qo, x) for x in others)):
                back.append(k)
        for k in back:
            polished[k] = old[k]

    def _onto_limits(self, qw: np.ndarray, Rw, pw, tol: float):
        """A converged solution just outside its limits (by at most :data:`CLIP_TOL`), put
        onto them: clipped, and when the clipped q no longer solves the pose to ``tol``,
        polished by Gauss–Newton on the other joints with the clipped ones held on their
        limits (:data:`PIN_ITERS` steps at most).

        At a singular pose on a limit (a double root) the root is only determined to about
        √eps along the Jacobian's null direction; clipping alone can leave a residual of
        that size, which the pinned polish removes.

        Returns
        -------
        q, position_error, orientation_error
            The clipped (and polished) configuration and its errors; the caller keeps it
            only when their sum is below ``tol``.
        """
        lo, hi = self._lower, self._upper
        qc = np.clip(qw, lo, hi)
        pc, oc = self._pose_error(qc, Rw, pw)
        if pc + oc < tol:
            return qc, pc, oc
        free = np.nonzero((qw >= lo) & (qw <= hi))[0]
        q = qc.copy()
        dx = np.empty(6)
        for _ in range(PIN_ITERS):
            Tq, J = self._fk_jac(q)
            Rq = Tq[:3, :3]
            dx[:3] = pw - Tq[:3, 3]
            dx[3:] = Rq @ _log3(Rq.T @ Rw)
            step = np.linalg.lstsq(J[:, free], dx, rcond=None)[0]
            if not np.all(np.isfinite(step)):
                break
            q[free] += step
            pe, oe = self._pose_error(q, Rw, pw)
            if pe + oe < tol:
                if np.all(q >= lo - LIMIT_TOL) and np.all(q <= hi + LIMIT_TOL):
                    return q, pe, oe  # (within LIMIT_TOL, as every result may be)
                break
        return qc, pc, oc

    def _pose_error(self, q: np.ndarray, Rw, pw) -> tuple[float, float]:
        """Position (m) and orientation (rad) error of ``q`` against a world-frame target."""
        Tq, _ = self._fk_jac(q)
        return float(np.linalg.norm(pw - Tq[:3, 3])), angle_of(Tq[:3, :3].T @ Rw)

    def _same_solution(self, a: np.ndarray, b: np.ndarray, Rw, pw, tol: float) -> bool:
        """Same configuration: equal modulo 2π (DEDUP_TOL), or so close on a flat, singular
        part of the solution set that their midpoint also solves the pose, no worse than
        they do (up to a factor :data:`MID_FACTOR`, or round-off).

        The second condition tells one double root reached twice (the pose error is convex
        along the line through it, so the midpoint is at least as good as the ends) from two
        distinct roots a few 1e-5 rad apart next to a merge (the error rises between them,
        e.g. 8e-11 at the midpoint of two roots solved to 1e-16, UR5 with the elbow 3e-5 rad
        from stretched)."""
        if _same(a, b):
            return True
        d = np.abs(a - b) % _TWO_PI
        d = np.minimum(d, _TWO_PI - d)
        if float(d.max()) > NEAR_TOL:
            return False
        mid = a + 0.5 * ((b - a + math.pi) % _TWO_PI - math.pi)
        pe, oe = self._pose_error(mid, Rw, pw)
        if pe + oe >= tol:
            return False
        ends = max(sum(self._pose_error(a, Rw, pw)), sum(self._pose_error(b, Rw, pw)))
        return pe + oe <= MID_FACTOR * ends + MID_FLOOR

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


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    d = np.abs(a - b) % _TWO_PI
    return bool(np.all(np.minimum(d, _TWO_PI - d) < DEDUP_TOL))


def _max_angle_diff(Q: np.ndarray, q: np.ndarray) -> np.ndarray:
    """For each row of ``Q`` (k, 6), the largest joint difference to ``q`` modulo 2π
    (the quantity :func:`_same` compares with DEDUP_TOL)."""
    d = np.abs(Q - q) % _TWO_PI
    return np.minimum(d, _TWO_PI - d).max(axis=1)


def _reach_detail(excess: float, pe: float, oe: float) -> str:
    if excess > 0:
        return f"out of reach by {excess:.6g} m (best residual {pe:.3g} m, {oe:.3g} rad)"
    return f"best residual {pe:.3g} m, {oe:.3g} rad"


def _label(branch: int) -> str:
    return "q_ref" if branch < 0 else f"virtual:{branch}"


def _log3(R: np.ndarray) -> np.ndarray:
    import pinocchio as pin

    return pin.log3(R)
