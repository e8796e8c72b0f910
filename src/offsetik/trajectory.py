"""Tracking a Cartesian path point by point on one solution branch.

:func:`track` solves each pose of a path with the previous solution as the reference
configuration, so consecutive solutions stay on one branch, and reports every point it could
not solve continuously instead of raising.  The outcome is a :class:`TrajectoryResult`, a
frozen value that saves to and loads from ``.npz`` (the viewer reads that file).

How a path is tracked
---------------------
For point ``k`` with pose ``T_k``, let ``q_good`` be the last successfully solved
configuration (``q_start`` before the first success, if given) and ``gap`` the number of
failed points since it.  The step allowed is ``limit = max_step · (gap + 1)`` (the path may
have moved on while points were failing).

1. Continuation: Newton on the real arm from ``q_good``
   (:meth:`offsetik.solver.Solver.follow`), accepted when it converges within the limits
   and no joint moves more than ``limit``.  Otherwise ``arm.ik(T_k, q_ref=q_good)``, which
   returns the in-limit solution nearest ``q_good``, accepted under the same step rule.
2. Otherwise, right after a gap (``gap > 0``) the point *restarts* the path: the solution of
   step 1 if it succeeded, else ``arm.ik(T_k)`` without a reference (skipped when step 1
   found that the pose has no in-limit solution at all: out of reach, or outside the joint
   limits), is accepted and flagged in ``restarted``.  Continuity cannot be asked across a
   gap.
3. Otherwise the point fails: ``success`` is False, ``q`` is the best attempt (the jumping
   solution, or the solver's nearest configuration; never NaN) and ``reasons[k]`` says why:
   the solver's reason, or a *joint jump* (the nearest solution is more than ``limit``
   away, so the path crosses a singularity or a branch boundary there).

Points restarted after a gap also have ``restarted[k]`` set.

Without ``q_start`` the first point uses the solver's default branch (``arm.ik(T_0)``);
when that branch cannot carry the whole path, every other solution of point 0
(``arm.ik_all(T_0)``) is tried and the one that tracks furthest without a failure is taken
(``TrajectoryResult.start`` says which, and why).

Near a singularity, where two branches meet, the continuation starts Newton from the point
the joint-space velocity of the last two solved points predicts (``2 q_k−1 − q_k−2``), so
the motion continues on the branch it was moving along instead of bouncing onto the other.
"""

from __future__ import annotations

import math
import sys
import time
import warnings
import zipfile
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .caller import keyword_options
from .errors import InvalidInputError, PoseFileError
from .results import Reason

__all__ = ["DEFAULT_MAX_STEP", "ProgressBar", "TrajectoryResult", "track"]

#: Default continuity threshold (radians): the largest change of any joint between two
#: consecutive points that still counts as the same smooth motion.
DEFAULT_MAX_STEP = 0.5

#: Paths at least this long get a progress bar when ``progress=True`` is not forced off
#: (used by the command line).
PROGRESS_MIN_POINTS = 200

#: Failure reasons that are about the pose itself (no in-limit solution exists), not about
#: the reference: retrying without a reference cannot help.
_POSE_VERDICTS = (Reason.OUT_OF_REACH, Reason.OUTSIDE_LIMITS)
#: The reason recorded for a point that continuation solved (see Solver.follow).
_FOLLOWED_REASON = Reason.CONVERGED.value

_FORMAT = "offsetik.TrajectoryResult"
_VERSION = 1

_ARRAY_KEYS = (
    "q",
    "poses",
    "success",
    "iterations",
    "position_error",
    "orientation_error",
    "time",
    "joint_step",
    "restarted",
)


@dataclass(frozen=True)
class TrajectoryResult:
    """The solution of a path, point by point; true when every point was solved (``all_solved``).

    Attributes
    ----------
    q : ndarray, shape (N, 6)
        Joint angles (radians) of every point; for a failed point the best attempt (never NaN).
    success : ndarray of bool, shape (N,)
        Whether the point was solved within ``tol`` and continuously (see ``max_step``).
    iterations : ndarray of int, shape (N,)
        Newton iterations of the accepted (or best) solve.
    position_error : ndarray, shape (N,)
        ‖p_target − p(q)‖ in metres, by forward kinematics.
    orientation_error : ndarray, shape (N,)
        Rotation angle between target and reached orientation, radians.
    time : ndarray, shape (N,)
        Wall time spent on each point in seconds (all attempts included).
    total_time : float
        Wall time of the whole call in seconds.
    max_joint_step : float
        Largest change of any joint (radians) between two consecutive successful points
        (and between ``q_start`` and point 0 when both apply): the smoothness of the motion.
    poses : ndarray, shape (N, 4, 4)
        The target poses (metres).
    reasons : tuple of str
        For each point the solver's reason (``"converged"``) or why it failed.
    joint_step : ndarray, shape (N,)
        ``max |q[k] − q[k−1]|`` (radians) for every point; point 0 is compared with
        ``q_start`` when one was given, else 0.
    restarted : ndarray of bool, shape (N,)
        Points solved right after a failed stretch (the path was restarted there).
    branch : tuple of str
        The solver's branch label of each point's solution.
    tol : float
        The tolerance the points were solved to (metres + radians).
    max_step : float
        The continuity threshold used (radians).
    robot : str
        Name of the arm.
    start : str
        How point 0's solution was chosen: ``"q_start"``, ``"default branch …"``, or, when
        the default branch could not carry the whole path, which solution of point 0 was
        taken instead (the one that tracks furthest) and why.
    """

    q: np.ndarray
    success: np.ndarray
    iterations: np.ndarray
    position_error: np.ndarray
    orientation_error: np.ndarray
    time: np.ndarray
    total_time: float
    max_joint_step: float
    poses: np.ndarray
    reasons: tuple[str, ...]
    joint_step: np.ndarray = field(default=None)  # type: ignore[assignment]
    restarted: np.ndarray = field(default=None)  # type: ignore[assignment]
    branch: tuple[str, ...] = ()
    tol: float = 1e-10
    max_step: float = DEFAULT_MAX_STEP
    robot: str = ""
    start: str = ""

    def __post_init__(self):
        n = len(self.q)
        if self.joint_step is None:
            object.__setattr__(self, "joint_step", np.zeros(n))
        if self.restarted is None:
            object.__setattr__(self, "restarted", np.zeros(n, dtype=bool))
        if not self.branch:
            object.__setattr__(self, "branch", ("",) * n)
        for name in _ARRAY_KEYS:
            arr = getattr(self, name)
            if isinstance(arr, np.ndarray):
                arr.setflags(write=False)

    # ------------------------------------------------------------------ derived values
    def __len__(self) -> int:
        return len(self.q)

    def __bool__(self) -> bool:
        """Truth follows :attr:`all_solved` (not the length): ``if arm.track(poses):`` is true
        only when every point was solved."""
        return self.all_solved

    @property
    def n_points(self) -> int:
        """Number of points of the path."""
        return len(self.q)

    @property
    def n_solved(self) -> int:
        """Number of points solved."""
        return int(np.count_nonzero(self.success))

    @property
    def all_solved(self) -> bool:
        """Whether every point was solved."""
        return bool(np.all(self.success))

    @property
    def failed(self) -> np.ndarray:
        """Indices of the points that failed."""
        return np.flatnonzero(~self.success)

    @property
    def error(self) -> np.ndarray:
        """The paper's synthetical error per point, ``position_error + orientation_error``."""
        return self.position_error + self.orientation_error

    def __repr__(self) -> str:
        """One line: the robot, points solved, errors and time (``print(traj)`` shows no arrays;
        they are the attributes, ``summary()`` has the figures)."""
        s = self.summary()
        errors = (f", max error {s['max_position_error']:.2g} m / {s['max_orientation_error']:.2g} rad"
                  if self.n_solved else "")
        return (f"TrajectoryResult({self.robot!r}: {s['solved']} of {s['points']} points solved"
                f"{errors}, max joint step {s['max_joint_step']:.3g} rad, {s['total_time']:.3g} s)")

    def summary(self) -> dict:
        """Plain-Python statistics of the result (JSON-serialisable).

        Returns
        -------
        dict
            ``robot, points, solved, failed, failed_indices`` (first 50), ``restarts``,
            ``max/mean position_error`` (m), ``max/mean orientation_error`` (rad),
            ``max/mean iterations``, ``max_joint_step`` (rad), ``max_step`` (rad), ``tol``,
            ``total_time`` and ``mean_time_per_point`` (s).  Error and iteration statistics
            are over the solved points (NaN when none was solved).
        """
        ok = self.success

        def stat(arr, fn):
            return float(fn(arr[ok])) if ok.any() else float("nan")

        failed = self.failed
        return {
            "robot": self.robot,
            "points": self.n_points,
            "solved": self.n_solved,
            "failed": int(len(failed)),
            "failed_indices": [int(i) for i in failed[:50]],
            "restarts": int(np.count_nonzero(self.restarted)),
            "max_position_error": stat(self.position_error, np.max),
            "mean_position_error": stat(self.position_error, np.mean),
            "max_orientation_error": stat(self.orientation_error, np.max),
            "mean_orientation_error": stat(self.orientation_error, np.mean),
            "max_iterations": int(self.iterations[ok].max()) if ok.any() else 0,
            "mean_iterations": stat(self.iterations, np.mean),
            "max_joint_step": float(self.max_joint_step),
            "max_step": float(self.max_step),
            "tol": float(self.tol),
            "total_time": float(self.total_time),
            "mean_time_per_point": float(np.mean(self.time)) if len(self.time) else 0.0,
            "start": self.start,
        }

    # ------------------------------------------------------------------ timing
    def timed(self, arm, *, dt: float | None = None, velocity_scale: float = 1.0, velocity=None,
              acceleration=None, jerk=None, tool_speed=None, tool_angular_speed=None,
              joint_limits=None):
        """The time-optimal joint trajectory along this path within the arm's limits, sampled
        at ``dt`` (:func:`offsetik.timing.time_parameterize`; needs the ``timing`` extra).

        Parameters
        ----------
        arm : Arm
            The arm the path was solved for.
        dt : float, optional
            Control period (s); default 0.008.
        velocity_scale : float
            Factor on the velocity limits (the URDF's ``<limit velocity>`` by default).
        velocity, acceleration, jerk : float or array_like (6,), optional
            Joint limits in rad/s, rad/s², rad/s³ (acceleration default: v_max / 0.5 s;
            jerk: none).
        tool_speed, tool_angular_speed : float, optional
            Tool speed limits along the path (m/s, rad/s).
        joint_limits : str or Path, optional
            A MoveIt-style ``joint_limits.yaml`` giving velocity/acceleration/jerk limits.

        Returns
        -------
        TimedTrajectory

        Raises
        ------
        TimingError
            A point is unsolved or the path changes branch there (``.point``).
        """
        from .timing import time_parameterize

        return time_parameterize(self, arm, dt=dt, velocity_scale=velocity_scale,
                                 velocity=velocity, acceleration=acceleration, jerk=jerk,
                                 tool_speed=tool_speed, tool_angular_speed=tool_angular_speed,
                                 joint_limits=joint_limits)

    # ------------------------------------------------------------------ files
    def save(self, path) -> Path:
        """Write the result to a NumPy ``.npz`` file (``.npz`` is appended if missing).

        Keys of the file: the arrays ``q`` (N, 6) rad, ``poses`` (N, 4, 4) m, ``success``
        (N,) bool, ``iterations`` (N,) int, ``position_error`` (N,) m,
        ``orientation_error`` (N,) rad, ``time`` (N,) s, ``joint_step`` (N,) rad,
        ``restarted`` (N,) bool, ``reasons`` and ``branch`` (N,) unicode strings; the
        scalars ``total_time`` (s), ``max_joint_step`` (rad), ``max_step`` (rad), ``tol``,
        ``robot`` and ``start`` (str), ``format`` (``"offsetik.TrajectoryResult"``) and ``version`` (1).
        Nothing is pickled: ``numpy.load(path)`` reads it without ``allow_pickle``.  The
        file is written atomically (:func:`offsetik.files.atomic_file`): an existing file of
        that name is replaced only once the new one is complete.

        Parameters
        ----------
        path : str or Path

        Returns
        -------
        Path
            The file written.

        Raises
        ------
        OutputFileError
            The folder is missing or read-only, or ``path`` is a directory.
        """
        p = Path(path)
        if p.suffix != ".npz":
            p = p.with_name(p.name + ".npz")
        from .files import atomic_file

        arrays = {name: np.asarray(getattr(self, name)) for name in _ARRAY_KEYS}
        with atomic_file(p) as fh:  # the previous file stays until this one is complete
            np.savez(
                fh,
                **arrays,
                reasons=np.array(self.reasons, dtype=str),
                branch=np.array(self.branch, dtype=str),
                total_time=np.float64(self.total_time),
                max_joint_step=np.float64(self.max_joint_step),
                max_step=np.float64(self.max_step),
                tol=np.float64(self.tol),
                robot=np.array(self.robot),
                start=np.array(self.start),
                format=np.array(_FORMAT),
                version=np.int64(_VERSION),
            )
        return p

    @classmethod
    def load(cls, path) -> "TrajectoryResult":
        """Read a result written by :meth:`save`.

        Raises
        ------
        PoseFileError
            The file is missing, is not an ``.npz`` archive, or lacks a key of the format.
        """
        p = Path(path)
        if not p.is_file():
            raise PoseFileError(f"trajectory file not found: {p}")
        try:
            with np.load(p, allow_pickle=False) as data:
                if not isinstance(data, np.lib.npyio.NpzFile):
                    raise PoseFileError(
                        f"{p}: a single array, not an offsetik trajectory file (.npz written "
                        "by TrajectoryResult.save or `offsetik track --out`)")
                files = set(data.files)
                needed = set(_ARRAY_KEYS) | {"reasons", "total_time", "max_joint_step"}
                missing = sorted(needed - files)
                if missing:
                    raise PoseFileError(
                        f"{p}: not an offsetik trajectory file: missing key(s) {', '.join(missing)} "
                        "(write it with TrajectoryResult.save or `offsetik track --out`)"
                    )
                values = {name: np.array(data[name]) for name in _ARRAY_KEYS}
                reasons = tuple(str(s) for s in data["reasons"])
                branch = tuple(str(s) for s in data["branch"]) if "branch" in files else ()
                scalars = {
                    k: float(data[k]) for k in ("total_time", "max_joint_step") if k in files
                }
                tol = float(data["tol"]) if "tol" in files else float("nan")
                max_step = float(data["max_step"]) if "max_step" in files else DEFAULT_MAX_STEP
                robot = str(data["robot"]) if "robot" in files else ""
                start = str(data["start"]) if "start" in files else ""
        except PoseFileError:
            raise
        except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
            raise PoseFileError(f"{p}: cannot read as a .npz trajectory file (truncated or "
                                f"not one): {exc}") from exc
        if values["q"].ndim != 2 or values["q"].shape[1] != 6 or not np.isfinite(values["q"]).all():
            raise PoseFileError(f"{p}: not an offsetik trajectory file: q must be finite (N, 6) "
                                f"joint angles, got shape {values['q'].shape}")
        values["success"] = values["success"].astype(bool)
        values["restarted"] = values["restarted"].astype(bool)
        return cls(
            **values,
            reasons=reasons,
            branch=branch,
            tol=tol,
            max_step=max_step,
            robot=robot,
            start=start,
            **scalars,
        )


class ProgressBar:
    """A one-line text progress bar, redrawn at most every ``interval`` seconds.

    Call it as ``bar(done, total)``; it is the ``progress`` callback :func:`track` uses with
    ``progress=True`` (and the ``batch`` and ``reach`` commands use).  It shows the elapsed
    time, the rate and an estimate of the time left, and finishes the line when
    ``done == total``.

    Parameters
    ----------
    label : str
        Text before the bar.
    stream : file-like, optional
        Where to write (default ``sys.stderr``).
    width : int
        Characters of the bar.
    interval : float
        Minimum seconds between redraws.
    """

    def __init__(self, label: str = "track", stream=None, width: int = 30, interval: float = 0.1):
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.width = int(width)
        self.interval = float(interval)
        self._t0 = time.perf_counter()
        self._last = -math.inf

    def __call__(self, done: int, total: int) -> None:
        """Redraw the bar for ``done`` of ``total`` points (throttled to ``interval``)."""
        now = time.perf_counter()
        final = done >= total
        if not final and now - self._last < self.interval:
            return
        self._last = now
        frac = done / total if total else 1.0
        fill = int(round(frac * self.width))
        bar = "#" * fill + "." * (self.width - fill)
        elapsed = now - self._t0
        rate = done / max(elapsed, 1e-9)
        eta = (total - done) / rate if rate > 0 else 0.0
        self.stream.write(
            f"\r{self.label} [{bar}] {done}/{total} {100 * frac:3.0f}% {elapsed:6.1f} s, "
            f"{rate:,.0f}/s, eta {eta:5.0f} s"
        )
        if final:
            self.stream.write("\n")
        self.stream.flush()


def _resolve_progress(progress, n: int):
    if progress is None or progress is False:
        return None
    if progress is True:
        return ProgressBar()
    if callable(progress):
        return progress
    raise InvalidInputError(
        f"progress must be None, True/False or a callable progress(done, total), got {progress!r}"
    )


def _track_poses(poses) -> np.ndarray:
    """The path as a float (N, 4, 4) array, checked by the pose check of ``arm.ik``
    (:func:`offsetik.solver.check_poses`); rotations off orthonormal by rounding are
    re-orthonormalised with one warning for the whole path."""
    from .checks import real_array
    from .solver import OrthonormalizationWarning, check_poses

    T = real_array(poses, "poses", "an (N, 4, 4) array of poses")
    if T.shape == (4, 4):
        T = T[None]
    if T.ndim != 3 or T.shape[1:] != (4, 4):
        raise InvalidInputError(f"poses must have shape (N, 4, 4), got shape {T.shape}")
    if T.shape[0] == 0:
        raise InvalidInputError("poses is empty: give at least one pose")
    T, repair = check_poses(T, "poses")
    T = T.copy()
    if repair.any():
        U, _, Vt = np.linalg.svd(T[repair, :3, :3])
        T[repair, :3, :3] = U @ Vt
        warnings.warn(f"{int(repair.sum())} pose rotation(s) of the path were slightly off "
                      "orthonormal and have been re-orthonormalised",
                      OrthonormalizationWarning, stacklevel=4)
    return T


def _step(q: np.ndarray, q_ref: np.ndarray | None) -> float:
    if q_ref is None:
        return 0.0
    # plain floats: six values, called several times per point
    return max(abs(a - b) for a, b in zip(q.tolist(), q_ref.tolist()))


@keyword_options
def track(
    arm,
    poses,
    q_start=None,
    *,
    tol: float = 1e-10,
    max_step: float | None = None,
    progress=None,
    max_iter: int = 30,
    seed: str = "exact",
    nearest: bool = True,
    best_effort: bool = False,
    scene=None,
    margin: float = 0.0,
) -> TrajectoryResult:
    """Solve a path of poses point by point, each seeded by the previous solution.

    See the module docstring for the exact rules.  Never raises for an unreachable or
    discontinuous point: it is reported in the result (``success[k]`` False, ``reasons[k]``)
    and the next point restarts from the last good configuration, or without a reference
    if that fails.

    Parameters
    ----------
    arm : Arm
        The robot.
    poses : array_like, shape (N, 4, 4)
        Target poses of the tip in the base frame (metres), e.g. from :mod:`offsetik.paths`.
    q_start : array_like, shape (6,), optional
        Configuration the motion starts from (radians): the reference of point 0, and the
        origin of its continuity check.  Default: the solver's default branch for point 0.
    tol : float
        Tolerance of every solve, metres + radians (``position_error + orientation_error``).
    max_step : float, optional
        Largest joint change (radians) between consecutive points that counts as continuous;
        default :data:`DEFAULT_MAX_STEP` (0.5 rad).  ``math.inf`` disables the check.
    progress : None, bool or callable
        ``True`` draws a :class:`ProgressBar` on stderr; a callable is called as
        ``progress(done, total)`` after every point; ``None``/``False`` is silent.
    max_iter, seed, nearest, best_effort :
        Passed on to ``arm.ik`` for every point (see :meth:`offsetik.model.Arm.ik`).
    scene : Scene, optional
        Keep every point on a collision-free solution (``arm.ik`` with ``scene``); a point
        where none is left fails with reason COLLISION.
    margin : float
        With ``scene``: closer than this (metres) counts as a collision.

    Returns
    -------
    TrajectoryResult

    Raises
    ------
    InvalidInputError
        ``poses``, ``q_start``, ``tol``, ``max_step`` or ``progress`` is malformed.
    """
    T_all = _track_poses(poses)
    n = len(T_all)
    q0 = None if q_start is None else arm.check_q(q_start, "q_start")
    from .solver import check_options

    check_options(tol, max_iter, seed)
    tol = float(tol)
    if q0 is not None:
        arm.solver.check_reference(q0, "q_start")
    if max_step is None:
        max_step = DEFAULT_MAX_STEP
    try:
        max_step = float(max_step)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"max_step must be a positive number of radians, got {max_step!r}") from exc
    if not max_step > 0:
        raise InvalidInputError(f"max_step must be a positive number of radians, got {max_step!r}")
    callback = _resolve_progress(progress, n)
    ik_options = {"max_iter": max_iter}
    if seed != "exact" or not nearest or best_effort:
        ik_options.update(seed=seed, nearest=nearest, best_effort=best_effort)
    if scene is not None:
        ik_options.update(scene=scene, margin=margin)
    res = _track_points(arm, T_all, q0, tol, max_step, callback, ik_options)
    if q0 is not None:
        return replace(res, start="q_start")
    label = res.branch[0] if res.success[0] else ""
    if res.all_solved or not res.success[0]:
        return replace(res, start=f"default branch {label}" if label else "")
    stop = int(res.failed[0])
    best, reach, count = _best_start(arm, T_all, res.q[0], stop, tol, max_step, ik_options)
    if best is None:
        return replace(res, start=f"default branch {label} (no other solution of point 0 "
                                  f"carries the path past point {stop})")
    out = _track_points(arm, T_all, None, tol, max_step, None, ik_options, first=best)
    return replace(out, start=(
        f"{best.branch}: of the {count} solutions of point 0, the one that carries the path "
        f"furthest ({'the whole path' if reach == n else f'to point {reach}'}; the default "
        f"branch {label} stops at point {stop})"))


def _best_start(arm, T_all, q_default, stop, tol, max_step, ik_options):
    """The solution of point 0 that tracks the path furthest without a failure, if it goes
    beyond ``stop`` (where the default start failed): (IKResult, points, solutions) or
    (None, stop, solutions)."""
    opts = {k: v for k, v in ik_options.items() if k in ("max_iter", "seed", "scene", "margin")}
    sols = arm.ik_all(T_all[0], tol=tol, **opts)
    best, reach = None, stop
    for s in sols:
        if np.abs((s.q - q_default + math.pi) % (2 * math.pi) - math.pi).max() < 1e-6:
            continue  # the default start itself
        k = _track_points(arm, T_all, None, tol, max_step, None, ik_options, first=s,
                          until_failure=True)
        if k > reach:
            best, reach = s, k
            if k == len(T_all):
                break
    return best, reach, len(sols)


def _track_points(arm, T_all, q0, tol, max_step, callback, ik_options, first=None,
                  until_failure=False):
    """The tracking loop of :func:`track` (its arguments checked); ``first``: the
    solution to take for point 0 (an IKResult of ``arm.ik_all(T_all[0])``) when ``q0`` is
    None.  With ``until_failure``, returns the number of points solved before the first
    failure instead of a result."""
    n = len(T_all)
    Q = np.zeros((n, 6))
    success = np.zeros(n, dtype=bool)
    iterations = np.zeros(n, dtype=np.int64)
    perr = np.zeros(n)
    oerr = np.zeros(n)
    times = np.zeros(n)
    steps = np.zeros(n)
    restarted = np.zeros(n, dtype=bool)
    reasons: list[str] = []
    branches: list[str] = []

    solver = arm.solver
    if "scene" in ik_options:
        def ik(T, q_ref, **kw):  # every point's solution collision-free (arm.ik with the scene)
            return arm.ik(T, q_ref, **kw)
    else:
        def ik(T, q_ref, **kw):  # q_start was checked by track
            return solver.ik(T, q_ref, check_ref=False, **kw)

    # continuation (Newton from the last good point) when only max_iter is customised
    follow = solver.follow if set(ik_options) <= {"max_iter"} else None
    q_good = q0
    q_last = None  # the good point before q_good, when the two are consecutive
    q_prev = q0  # q of the previous point, good or not, for joint_step
    gap = 0
    t_start = time.perf_counter()
    T_c = np.ascontiguousarray(T_all, dtype=float) if follow is not None else None
    k = 0
    while k < n:
        if follow is not None and q_good is not None and gap == 0 and not (k == 0 and first is not None):
            # the points continuation accepts, in one kernel call (the rules of the loop below)
            k1, qs, its, pes, oes, dqs, dts = solver.follow_path(
                T_c, k, q_good, q_last, max_step, tol=tol, **ik_options)
            if k1 > k:
                Q[k:k1] = qs
                success[k:k1] = True
                iterations[k:k1] = its
                perr[k:k1] = pes
                oerr[k:k1] = oes
                steps[k:k1] = dqs
                times[k:k1] = dts
                reasons.extend([_FOLLOWED_REASON] * (k1 - k))
                branches.extend(["continuation"] * (k1 - k))
                q_last = Q[k1 - 2].copy() if k1 - k >= 2 else q_good
                q_good = Q[k1 - 1].copy()
                q_prev = q_good
                if callback is not None:
                    for j in range(k, k1):
                        callback(j + 1, n)
                k = k1
                if k >= n:
                    break
        t0 = time.perf_counter()
        T = T_all[k]
        limit = max_step * (gap + 1)
        accepted = None
        reason = ""
        r1 = None
        # predictor: where the joint-space velocity of the last two points leads, so that
        # where two branches meet (near a singularity) the one the motion continues wins
        pred = q_good if q_last is None or gap else q_good + (q_good - q_last)
        if k == 0 and first is not None:
            r1 = first
        elif q_good is not None and follow is not None:
            r1 = follow(T, pred, limit + (0.0 if pred is q_good else _step(pred, q_good)), tol=tol,
                        **ik_options)
            if r1 is not None and _step(r1.q, q_good) > limit:
                r1 = None
        if r1 is None:
            r1 = ik(T, pred, tol=tol, **ik_options)
            if q_good is not None and r1.success and _step(r1.q, q_good) > limit and pred is not q_good:
                r1 = ik(T, q_good, tol=tol, **ik_options)  # the nearest to the last point
        if r1.success and (q_good is None or _step(r1.q, q_good) <= limit):
            accepted = r1
        if accepted is None and gap > 0:
            if r1.success:
                accepted = r1
            elif q_good is not None and r1.reason not in _POSE_VERDICTS:
                r2 = ik(T, None, tol=tol, **ik_options)
                if r2.success:
                    accepted = r2
        if accepted is not None:
            res = accepted
            ok = True
            reason = res.reason.value
            if gap > 0:
                restarted[k] = True
                reason = f"restarted after {gap} failed point(s): {reason}"
        else:
            res = r1
            ok = False
            if r1.success:
                j = int(np.argmax(np.abs(r1.q - q_good)))
                reason = (
                    f"joint jump: joint {j + 1} would move {abs(r1.q[j] - q_good[j]):.3f} rad "
                    f"(> max_step {limit:.3f} rad) from the previous point; no solution on the "
                    "same branch, so the path crosses a singularity or a branch boundary here: "
                    "refine the path near this point or raise max_step"
                )
            else:
                reason = r1.message()
        q = np.asarray(res.q, dtype=float)
        if not np.isfinite(q).all():
            q = q_good.copy() if q_good is not None else np.clip(np.zeros(6), arm.lower, arm.upper)
        Q[k] = q
        success[k] = ok
        iterations[k] = int(res.iterations)
        perr[k] = float(res.position_error)
        oerr[k] = float(res.orientation_error)
        steps[k] = _step(q, q_prev)
        reasons.append(reason)
        branches.append(str(getattr(res, "branch", "")))
        if until_failure and not ok:
            return k
        q_prev = q
        if ok:
            q_last = q_good if gap == 0 else None
            q_good = q
            gap = 0
        else:
            gap += 1
        times[k] = time.perf_counter() - t0
        if callback is not None:
            callback(k + 1, n)
        k += 1
    total = time.perf_counter() - t_start
    if until_failure:
        return n

    smooth = success.copy()
    smooth[1:] &= success[:-1] & ~restarted[1:]
    if q0 is None:
        smooth[0] = False
    else:
        smooth[0] = success[0] and not restarted[0]
    max_joint_step = float(steps[smooth].max()) if smooth.any() else 0.0
    return TrajectoryResult(
        q=Q,
        success=success,
        iterations=iterations,
        position_error=perr,
        orientation_error=oerr,
        time=times,
        total_time=total,
        max_joint_step=max_joint_step,
        poses=T_all,
        reasons=tuple(reasons),
        joint_step=steps,
        restarted=restarted,
        branch=tuple(branches),
        tol=tol,
        max_step=max_step,
        robot=str(getattr(arm, "name", "")),
    )
