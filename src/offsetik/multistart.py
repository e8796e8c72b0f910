"""IK for arms outside the analytic class: a multi-start Newton on the compiled kernel.

When the analytic seed does not apply (joints 1-3 are not a shoulder with axes 2 and 3
parallel, or two consecutive wrist axes are parallel; ``arm.solver_class.kind ==
"numeric"``), :class:`~offsetik.solver.Solver` hands each pose to :class:`MultiStart`.  It
starts the kernel's Newton (``offsetik._core.newton_many``, the same Newton every other path
uses) from :data:`~offsetik.config.NUMERIC_STARTS` configurations spread within the limits
by a fixed generator (and from ``q_ref`` first when one is given; ``ik`` tries
:data:`~offsetik.config.NUMERIC_RETRY_STARTS` more before it fails), wraps the converged ones
into the limits with the kernel's ``wrap_limits``, and keeps the distinct ones.  Results are
:class:`~offsetik.results.IKResult` as usual, with ``complete=False``: nothing proves that no
solution was missed.  Limits are handled as on the analytic path (only in-limit solutions
succeed; the nearest violation is reported otherwise).
"""

from __future__ import annotations

import math

import numpy as np

from . import _core
from .config import (
    DEDUP_TOL,
    NEAR_SOLUTION,
    NUMERIC_ITER,
    NUMERIC_RETRY_STARTS,
    NUMERIC_ROUND,
    NUMERIC_STARTS,
    WARM_RADIUS,
)
from .results import IKResult, Reason

__all__ = ["MultiStart"]


def _starts(lower: np.ndarray, upper: np.ndarray, n: int) -> np.ndarray:
    """The middle of the limits, then n - 1 points drawn in the limits (each range cut to one
    turn about its middle) by a generator with a fixed seed."""
    mid = 0.5 * (lower + upper)
    lo = np.maximum(lower, mid - math.pi)
    hi = np.minimum(upper, mid + math.pi)
    rng = np.random.default_rng(20241216)
    pts = rng.uniform(lo, hi, size=(n - 1, 6))
    return np.ascontiguousarray(np.vstack([mid, pts]))


class MultiStart:
    """Multi-start Newton for one arm (built once per :class:`~offsetik.solver.Solver`).

    Parameters
    ----------
    solver : Solver
        The arm's solver (its kernel, limits and failure helpers are used).
    """

    def __init__(self, solver):
        self.solver = solver
        self.k = solver._k
        every = _starts(solver._lower, solver._upper, NUMERIC_STARTS + NUMERIC_RETRY_STARTS)
        self.starts = every[:NUMERIC_STARTS]
        self.retry = every[NUMERIC_STARTS:]  # ik only, when the first starts all failed
        self.hess_bound = solver.arm._hess_bound

    # ------------------------------------------------------------------ kernel runs
    def _run(self, T, Q0, tol, iters, ref, labels, found, outside, best):
        """Newton from each row of Q0; converged ones go (wrapped) to found or outside."""
        Q, it, pe, oe = _core.newton_many(self.k, np.ascontiguousarray(Q0), T, tol, iters)
        err = pe + oe
        i = int(np.argmin(err))
        if best[0] is None or err[i] < best[0][0]:
            best[0] = (float(err[i]), Q[i].copy(), int(it[i]), float(pe[i]), float(oe[i]), labels[i])
        r = None if ref is None else np.ascontiguousarray(ref, dtype=float)
        for i in np.nonzero(err < tol)[0]:
            qw, viol = _core.wrap_limits(self.k, np.ascontiguousarray(Q[i]), r)
            entry = (qw, int(it[i]), float(pe[i]), float(oe[i]), labels[i])
            if viol == 0.0:
                if not any(np.linalg.norm(qw - f[0]) < DEDUP_TOL for f in found):
                    found.append(entry)
            else:
                outside.append((float(viol), *entry))

    def _result(self, entry, tol) -> IKResult:
        q, it, pe, oe, label = entry
        return self.solver._result(q, it, pe, oe, tol, label, complete=False)

    # ------------------------------------------------------------------ API
    def ik(self, T, qr, tol, max_iter, best_effort, nearest, diagnose: bool = True):
        """One pose (see :meth:`offsetik.model.Arm.ik`); ``T`` is a checked (4, 4) pose.
        With ``diagnose=False``, None instead of a failed result."""
        iters = max(max_iter, NUMERIC_ITER)
        found, outside, best = [], [], [None]
        n = self.starts.shape[0]
        if qr is not None:
            self._run(T, qr.reshape(1, 6), tol, max_iter, qr, ["q_ref"], found, outside, best)
            if found:
                d = float(np.linalg.norm(found[0][0] - qr))
                smin = _core.sigma_min(self.k, np.ascontiguousarray(found[0][0]))
                isolated = d <= WARM_RADIUS and d <= 0.5 * smin / self.hess_bound
                if isolated or (not nearest and d <= WARM_RADIUS):
                    return self._result(found[0], tol)
            self._run(T, self.starts, tol, iters, qr, [f"numeric:{i}" for i in range(n)],
                      found, outside, best)
            if found:
                return self._result(min(found, key=lambda f: float(np.linalg.norm(f[0] - qr))), tol)
        else:
            for a in range(0, n, NUMERIC_ROUND):
                b = min(n, a + NUMERIC_ROUND)
                self._run(T, self.starts[a:b], tol, iters, None,
                          [f"numeric:{i}" for i in range(a, b)], found, outside, best)
                if found:
                    return self._result(found[0], tol)
        if self.retry.shape[0]:
            self._run(T, self.retry, tol, iters, qr,
                      [f"numeric:{n + i}" for i in range(self.retry.shape[0])], found, outside, best)
            if found:
                key = (lambda f: 0.0) if qr is None else (lambda f: float(np.linalg.norm(f[0] - qr)))
                return self._result(min(found, key=key), tol)
        if not diagnose:
            return None
        return self._failure(T, outside, best[0], tol, iters, best_effort)

    def ik_all(self, T, qr, tol, max_iter) -> list[IKResult]:
        """Every distinct in-limit solution found (``complete=False``), nearest ``qr`` first."""
        found, outside, best = [], [], [None]
        n = self.starts.shape[0]
        if qr is not None:
            self._run(T, qr.reshape(1, 6), tol, max_iter, None, ["q_ref"], found, outside, best)
        self._run(T, self.starts, tol, max(max_iter, NUMERIC_ITER), None,
                  [f"numeric:{i}" for i in range(n)], found, outside, best)
        if qr is not None:
            found.sort(key=lambda f: float(np.linalg.norm(f[0] - qr)))
        return [self._result(f, tol) for f in found]

    def more(self, T, qr, tol, max_iter, results: list) -> list[IKResult]:
        """``results`` (the analytic seed's, for a general wrist) plus the distinct in-limit
        solutions the multi-start finds, all ``complete=False``, nearest ``qr`` first."""
        found = [(r.q, r.iterations, r.position_error, r.orientation_error, r.branch) for r in results]
        n0 = len(found)
        self._run(T, self.starts, tol, max(max_iter, NUMERIC_ITER), None,
                  [f"numeric:{i}" for i in range(self.starts.shape[0])], found, [], [None])
        out = results + [self._result(f, tol) for f in found[n0:]]
        if qr is not None:
            out.sort(key=lambda r: float(np.linalg.norm(r.q - qr)))
        return out

    def _failure(self, T, outside, best, tol, iters, best_effort) -> IKResult:
        s = self.solver
        n = self.starts.shape[0]
        if outside:
            viol, qw, it, pe, oe, label = min(outside, key=lambda o: o[0])
            j, v = s._violation(qw)
            return IKResult(q=_ro(qw), success=False, iterations=it, position_error=pe,
                            orientation_error=oe, branch=label, reason=Reason.OUTSIDE_LIMITS,
                            complete=False,
                            detail=(f"nearest solution found violates q{j + 1} "
                                    f"({s.arm.joint_names[j]}) by {v:.6g} rad"))
        err, q, it, pe, oe, label = best
        R = np.ascontiguousarray(T[:3, :3])
        p = T[:3, 3].copy()
        if err < NEAR_SOLUTION and not best_effort:
            qw, _ = s._wrap_into_limits(q)
            return IKResult(q=_ro(qw), success=False, iterations=it, position_error=pe,
                            orientation_error=oe, branch=label, reason=Reason.MAX_ITER,
                            complete=False,
                            detail=(f"best residual {err:.3g} m+rad after {it} iterations, above "
                                    f"tol {tol:g}: raise max_iter, or loosen tol"))
        if best_effort:
            qw, it, pe, oe = s._least_squares([s._wrap_into_limits(q)[0], *self.starts[:8]], R, p)
            return IKResult(q=_ro(qw), success=False, iterations=it, position_error=pe,
                            orientation_error=oe, branch="least-squares",
                            reason=Reason.BEST_EFFORT, complete=False,
                            detail=f"best residual {pe:.3g} m, {oe:.3g} rad")
        qw, _ = s._wrap_into_limits(q)
        return IKResult(q=_ro(qw), success=False, iterations=it, position_error=pe,
                        orientation_error=oe, branch=label, reason=Reason.NO_SOLUTION,
                        complete=False,
                        detail=(f"numeric-only arm: none of {n} Newton starts converged "
                                f"({iters} iterations each); best residual {pe:.3g} m, {oe:.3g} rad "
                                "(the pose may be out of reach)"))


def _ro(q) -> np.ndarray:
    q = np.array(q, dtype=float)
    q.setflags(write=False)
    return q
