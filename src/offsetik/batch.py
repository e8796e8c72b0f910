"""Inverse kinematics of many poses at once.

:func:`ik_batch` returns, pose by pose, exactly what :meth:`Arm.ik <offsetik.model.Arm.ik>`
returns, bit for bit: both run the same compiled kernel (``offsetik._core``), the batch
looping over the poses in C++ with the GIL released.  Where the kernel's first stage (the
analytic seeds polished by Newton, or Newton from ``q_ref`` with the nearest-solution
certificate) cannot conclude, the pose goes through the complete θ6 search exactly as
``arm.ik`` runs it.  :func:`ik_all_batch` does the same for
:meth:`Arm.ik_all <offsetik.model.Arm.ik_all>`.

Results are :class:`BatchIKResult` / :class:`BatchAllResult`: frozen dataclasses of arrays
(``reason`` and ``branch`` as small integer codes into :data:`REASONS` and
:data:`BRANCHES`), with ``result(i)`` / ``results_for(i)`` giving back the per-pose
:class:`~offsetik.results.IKResult` objects.

``workers=N`` solves chunks on N threads of this process (the kernel releases the GIL; an
``Arm`` may be shared by threads).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import _core
from . import solver as _solver_mod
from .caller import keyword_options
from .checks import real_array
from .errors import InvalidInputError
from .results import IKResult, Reason

__all__ = [
    "BRANCHES",
    "CHUNK",
    "REASONS",
    "BatchAllResult",
    "BatchIKResult",
    "ik_all_batch",
    "ik_batch",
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
#: After "" and "least-squares" (the Python layer's), the kernel's own table, in its order.
BRANCHES: tuple = ("", "least-squares") + tuple(_core.branch_labels())
_BRANCH_CODE = {b: i for i, b in enumerate(BRANCHES)}
_KERNEL0 = 2  # BRANCHES index of the kernel's code 0
_SOLVED, _FAILED = _core.Status.SOLVED, _core.Status.FAILED
#: kernel reason codes (0 converged, 1 analytic) -> REASONS codes
_KERNEL_REASON = np.array([_REASON_CODE[Reason.CONVERGED], _REASON_CODE[Reason.ANALYTIC]], np.int8)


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
def validate_poses(poses, name: str = "poses", offset: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Check an (N, 4, 4) pose array with the rules of ``solver.parse_pose``
    (:func:`offsetik.solver.check_poses`, the one pose check of every entry point).

    Returns
    -------
    T : ndarray (N, 4, 4) of float64, C-contiguous
    repair : ndarray (N,) of bool
        Poses whose rotation is off orthonormal by more than ``ORTHO_TOL`` (but less than
        ``ORTHO_REPAIR_TOL``): ``arm.ik`` re-orthonormalises them with a warning.

    Raises
    ------
    InvalidInputError
        Wrong shape or type (complex, object, strings), NaN/inf, a translation beyond
        ``MAX_TRANSLATION``, a last row other than (0, 0, 0, 1), a rotation that is not
        orthonormal within ``ORTHO_REPAIR_TOL`` or has det < 0.  The message names the
        first bad pose (its index plus ``offset``).
    """
    T = real_array(poses, name, "an (N, 4, 4) array of poses")
    if T.ndim != 3 or T.shape[1:] != (4, 4):
        raise InvalidInputError(f"{name} must have shape (N, 4, 4), got {T.shape}")
    return _solver_mod.check_poses(T, name, offset)


def _check_options(tol, max_iter, seed):
    _solver_mod.check_options(tol, max_iter, seed)


def _check_qref(arm, q_ref, n: int):
    if q_ref is None:
        return None
    Q = real_array(q_ref, "q_ref", "(6,) or (N, 6) joint angles in radians")
    if Q.shape == (6,):
        Q = np.broadcast_to(Q, (n, 6))
    elif Q.shape != (n, 6):
        raise InvalidInputError(f"q_ref must have shape (6,) or ({n}, 6), got {Q.shape}")
    if not np.isfinite(Q).all():
        raise InvalidInputError("q_ref contains NaN or inf")
    solver = arm.solver
    far = np.flatnonzero(((Q < arm.lower - 2 * math.pi) | (Q > arm.upper + 2 * math.pi)).any(axis=1))
    if far.size:  # warn about the first one, as arm.ik would
        solver.check_reference(Q[far[0]], "q_ref" if Q.strides[0] == 0 else f"q_ref[{far[0]}]")
    return Q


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


def _kernel_stage(arm, T, Qr, tol, max_iter, seed, nearest, best_effort, workers):
    """The kernel's ik for every pose, failures diagnosed (threads over chunks when workers
    > 1; a StopToken ends the other threads' loops when the main thread is interrupted)."""
    k = arm.kernel
    code = _solver_mod.SEED_CODE[seed]
    stop = _core.StopToken()

    def run(a, b):
        qr = None if Qr is None else np.ascontiguousarray(Qr[a:b], dtype=float)
        return _core.ik_many(k, T[a:b], qr, tol, max_iter, code, nearest, best_effort, stop)

    parts = _run_chunks(run, _chunks(T.shape[0], workers), workers, stop=stop)
    if len(parts) == 1:
        return parts[0]
    return {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}


def _solve_serial(arm, T, repair, Qr, tol, max_iter, seed, best_effort, progress, offset=0,
                  total=None, nearest=True, workers=1):
    n = T.shape[0]
    out = _empty_out(n)
    details: dict = {}
    others: dict = {}
    total = n if total is None else total
    solver = arm.solver
    if n:
        st = _kernel_stage(arm, T, Qr, tol, max_iter, seed, nearest, best_effort, workers)
        status = st["status"]
        kernel = (status == int(_SOLVED)) | (status == int(_FAILED))
        kernel &= ~repair
        out["q"][kernel] = st["q"][kernel]
        out["iterations"][kernel] = st["iterations"][kernel]
        out["position_error"][kernel] = st["position_error"][kernel]
        out["orientation_error"][kernel] = st["orientation_error"][kernel]
        out["complete"][kernel] = st["complete"][kernel]
        out["singular"][kernel] = st["singular"][kernel]
        done = kernel & (status == int(_SOLVED))
        out["success"][done] = True
        out["reason"][done] = _KERNEL_REASON[st["reason"][done]]
        out["branch"][done] = st["branch"][done].astype(np.int16) + _KERNEL0
        failed = np.nonzero(kernel & (status == int(_FAILED)))[0]
        codes = st["branch"]
        for i in failed.tolist():  # the kernel's diagnosis, worded
            reason, detail = solver.failure_text(
                int(st["failure_kind"][i]), int(st["failure_joint"][i]), float(st["failure_violation"][i]),
                float(st["failure_excess"][i]), int(st["iterations"][i]), float(st["position_error"][i]),
                float(st["orientation_error"][i]), tol, max_iter)
            out["reason"][i] = _REASON_CODE[reason]
            c = int(codes[i])
            out["branch"][i] = c + _KERNEL0 if c >= 0 else (_BRANCH_CODE["least-squares"] if c == -1 else 0)
            details[i] = detail
        if progress is not None:
            progress(offset + int(kernel.sum()), total)
        for i in np.nonzero(~kernel)[0]:  # poses the kernel did not take: repaired by parse_pose
            r = solver.ik(T[i], None if Qr is None else Qr[i], tol=tol, max_iter=max_iter,
                          seed=seed, best_effort=best_effort, nearest=nearest, check_ref=False)
            _store(out, details, others, int(i), r)
    if progress is not None and n:
        progress(offset + n, total)
    return BatchIKResult(details=details, other_branches=others, **out)


@keyword_options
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
        Threads for the kernel's loop over poses (it releases the GIL).  ``None`` or 1:
        one thread.
    chunk : int, optional
        Ignored (kept for compatibility): the kernel works on :data:`CHUNK` poses at a time.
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
    return _solve_serial(arm, T, repair, Qr, tol, int(max_iter), seed, best_effort, progress,
                         nearest=bool(nearest), workers=_check_workers(workers))


def _chunks(n: int, workers: int) -> list:
    """Row ranges for the kernel's loops: at most CHUNK poses each; with threads, about
    eight ranges per thread so that they finish together."""
    size = CHUNK if workers <= 1 else max(1, min(CHUNK, -(-n // (8 * workers))))
    return [(a, min(n, a + size)) for a in range(0, n, size)]


def _run_chunks(fn, bounds, workers: int, progress=None, offset=0, total=None, stop=None):
    """fn(a, b) over the row ranges, on ``workers`` threads (the kernel releases the GIL).
    When the main thread is interrupted (Ctrl-C), ``stop`` (an ``offsetik._core.StopToken``
    the kernel calls poll) ends the other threads' loops before the interrupt propagates."""
    done = [0]

    def one(ab):
        out = fn(*ab)
        done[0] += ab[1] - ab[0]
        return out

    if workers > 1 and len(bounds) > 1:
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(workers) as ex:
            parts = []
            try:
                for part in ex.map(one, bounds):
                    parts.append(part)
                    if progress is not None:
                        progress(offset + done[0], total)
            except BaseException:
                if stop is not None:
                    stop.set()
                raise
            return parts
    parts = []
    for ab in bounds:
        parts.append(one(ab))
        if progress is not None:
            progress(offset + done[0], total)
    return parts


def _all_serial(arm, T, Qr, tol, max_iter, seed, progress, offset=0, total=None, workers=1):
    n = T.shape[0]
    total = n if total is None else total
    k = arm.kernel
    code = _solver_mod.SEED_CODE[seed]
    stop = _core.StopToken()

    def run(a, b):
        qr = None if Qr is None else np.ascontiguousarray(Qr[a:b], dtype=float)
        return _core.ik_all_many(k, T[a:b], qr, tol, max_iter, code, False, stop)

    parts = _run_chunks(run, _chunks(n, workers), workers, progress, offset, total, stop=stop) if n else []
    cat = (lambda key, dt: np.concatenate([p[key] for p in parts]).astype(dt, copy=False)) if parts else \
        (lambda key, dt: np.zeros((0, 6) if key == "q" else 0, dt))
    counts = cat("counts", np.int32)
    offsets = np.zeros(n + 1, np.int64)
    np.cumsum(counts, out=offsets[1:])
    branch = cat("branch", np.int16)
    pose_complete = cat("complete", bool)
    m = branch.shape[0]
    return BatchAllResult(
        solutions=cat("q", float).reshape(-1, 6), counts=counts, offsets=offsets,
        iterations=cat("iterations", np.int32), position_error=cat("position_error", float),
        orientation_error=cat("orientation_error", float),
        branch=branch + _KERNEL0,
        reason=np.full(m, _REASON_CODE[Reason.CONVERGED], np.int8), singular=cat("singular", bool),
        complete=np.repeat(pose_complete, counts), other_branches={})


@keyword_options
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
        Threads (``None`` or 1: one).
    chunk : int, optional
        Ignored (kept for compatibility).
    progress : callable(done, total), optional

    Returns
    -------
    BatchAllResult
    """
    T, _ = validate_poses(poses)
    _check_options(tol, max_iter, seed)
    Qr = _check_qref(arm, q_ref, T.shape[0])
    tol = float(tol)
    return _all_serial(arm, T, Qr, tol, int(max_iter), seed, progress, workers=_check_workers(workers))


def _check_workers(workers) -> int:
    if workers is None:
        return 1
    from .config import MAX_WORKERS

    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) \
            or not 1 <= workers <= MAX_WORKERS:
        raise InvalidInputError(f"workers must be a whole number in [1, {MAX_WORKERS}], got {workers!r}")
    return int(workers)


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
