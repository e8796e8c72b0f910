"""Timed joint trajectories: a solved path, time-parameterised within joint limits.

(The result, :class:`~offsetik.timed.TimedTrajectory`, with its files and plot, is
:mod:`offsetik.timed`'s; importable from here as before.)

:meth:`offsetik.TrajectoryResult.timed` (the same as :func:`time_parameterize`) turns the
configurations of a tracked path into a :class:`TimedTrajectory` a controller can run:
time ``t``, joint positions ``q``, velocities ``qd`` and accelerations ``qdd``, sampled at
a fixed control period, starting and ending at rest, within

* joint velocity limits: the URDF's ``<limit velocity>`` times ``velocity_scale``, or given;
* joint acceleration limits: given per joint, from a MoveIt-style ``joint_limits.yaml``, or
  by default each joint's velocity limit reached in
  :data:`offsetik.config.TIMING_ACCELERATION_TIME` (0.5 s);
* optionally joint jerk limits and a tool speed limit (m/s) and tool angular speed limit
  (rad/s) along the path.

How
---
The geometric path is the joint-space cubic spline (not-a-knot) through the path's
configurations, parameterised by cumulative joint-space distance ``s`` (radians), so it
passes through every solved configuration exactly.  Where the spline between two points
leaves the Cartesian path (FK of its midpoint farther than
:data:`~offsetik.config.TIMING_PATH_TOL` from a cubic spline of the tool positions: near a
singularity the joints turn fast between points), the midpoint's pose is solved by
``arm.ik`` nearest the spline and added as a point.  Where the Cartesian path has a corner
(consecutive steps turn by more than :data:`~offsetik.config.TIMING_CORNER_ANGLE`), the
path is cut: each stretch gets its own spline and the arm stops at the corner.

The time-optimal speed along each stretch under the velocity, acceleration and tool speed
limits is computed by toppra (TOPP-RA, reachability analysis on a grid of ``s``; the
``timing`` extra), with the path acceleration constant between grid points.  The result
is sampled at ``dt``; each stretch is then slowed uniformly, as little as needed, until
every sample is within every limit (toppra enforces the limits at its grid points, the
samples fall between them), and the whole trajectory is stretched so that it ends on a
sample.  With jerk limits, the path position ``s(t)`` of each stretch is first averaged
over a moving window of ``max_j (range of qdd_j) / j_j`` seconds (an FIR filter: it turns the
piecewise-constant path acceleration into ramps, the classic way to jerk-limit a
time-optimal profile), then slowed the same way until the sampled jerk
``|qdd[k+1] − qdd[k]| / dt`` is within the limit.  Jerk-limited trajectories are therefore
not jerk-time-optimal, but every sample is within every limit.

A path with an unsolved point, or one that restarts (changes branch) at a point, is refused
with a :class:`~offsetik.errors.TimingError` naming the point; so is a path whose joint spline
still strays more than 1 µm (10 × TIMING_PATH_TOL) from the Cartesian path after the points
are added: there the solved configurations jump (the solutions fold near a singularity, in
steps too small for the tracker to call a restart) and no smooth joint motion between them
follows the path.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .caller import keyword_options
from .errors import InvalidInputError, MissingDependencyError, TimingError
from .timed import TimedTrajectory, period_ns

__all__ = ["TimedTrajectory", "time_parameterize"]

_INSTALL = 'pip install "offsetik[timing]"'
#: relative margin added when a stretch is slowed down, so that the sample that was at
#: the limit ends strictly within it
_SLACK = 1e-9
#: rounds of slowing down before giving up (each one at least reaches the worst sample)
_MAX_ROUNDS = 60


# ============================================================================ limits
def _per_joint(value, name: str, unit: str, allow_none: bool = True):
    if value is None:
        if allow_none:
            return None
        raise InvalidInputError(f"{name} is required ({unit})")
    from .checks import real_array

    arr = real_array(value, name, f"one number or 6 numbers ({unit})")
    if arr.ndim == 0:
        arr = np.full(6, float(arr))
    if arr.shape != (6,):
        raise InvalidInputError(f"{name} must be one number or 6 numbers ({unit}), got shape {arr.shape}")
    if not (np.isfinite(arr).all() and (arr > 0).all()):
        raise InvalidInputError(f"{name} must be positive and finite ({unit}), got {arr.tolist()}")
    return arr.copy()


def _positive(value, name: str, unit: str):
    if value is None:
        return None
    from .checks import real_scalar

    v = real_scalar(value, name, f"a positive number ({unit})")
    if not (math.isfinite(v) and v > 0):
        raise InvalidInputError(f"{name} must be a positive number ({unit}), got {value!r}")
    return v


def read_joint_limits(path, joint_names) -> dict:
    """Velocity, acceleration and jerk limits from a MoveIt-style ``joint_limits.yaml``.

    The file holds ``joint_limits: {<joint>: {max_velocity, max_acceleration, max_jerk,
    has_velocity_limits, has_acceleration_limits, has_jerk_limits}}`` (rad/s, rad/s², rad/s³);
    a limit counts when its ``has_*`` flag is true or absent.

    Returns
    -------
    dict
        ``velocity``, ``acceleration``, ``jerk``: (6,) arrays in ``joint_names`` order, or
        None where the file gives that limit for none of the joints.

    Raises
    ------
    InvalidInputError
        The file is missing or malformed, or gives a limit for some joints but not all.
    """
    import yaml

    from . import yamlfile
    from .config import SCENE_MAX_ALIAS_NODES

    p = Path(path)
    try:  # aliases bounded as in a scene file (offsetik.yamlfile)
        doc = yamlfile.load(p.read_text(encoding="utf-8"), max_alias_nodes=SCENE_MAX_ALIAS_NODES,
                            error=lambda msg: InvalidInputError(f"{p}: {msg}"))
    except (OSError, yaml.YAMLError) as exc:
        raise InvalidInputError(f"cannot read joint limits {p}: {exc}") from exc
    table = doc.get("joint_limits") if isinstance(doc, dict) else None
    if not isinstance(table, dict):
        raise InvalidInputError(f"{p}: no 'joint_limits:' mapping (MoveIt joint_limits.yaml layout)")
    out = {}
    for key in ("velocity", "acceleration", "jerk"):
        vals = []
        for name in joint_names:
            entry = table.get(name) or {}
            has = entry.get(f"has_{key}_limits", True)
            v = entry.get(f"max_{key}")
            vals.append(float(v) if has and v is not None else None)
        given = [v is not None for v in vals]
        if not any(given):
            out[key] = None
        elif not all(given):
            missing = [n for n, g in zip(joint_names, given) if not g]
            raise InvalidInputError(f"{p}: max_{key} is given for some joints but not for "
                                    f"{', '.join(missing)}")
        else:
            out[key] = _per_joint(vals, f"{p}: max_{key}", "per joint")
    return out


#: The fields of a TrajectoryResult that time_parameterize reads.
_TRACKED = ("q", "success", "reasons", "restarted", "joint_step", "robot", "poses", "tol")


def urdf_velocity_limits(arm) -> np.ndarray:
    """The URDF's ``<limit velocity>`` of the arm's 6 joints (rad/s), in chain order.

    Raises
    ------
    TimingError
        A joint has no positive velocity limit (give ``velocity=`` instead).
    """
    v = np.array(arm.velocity_limits, dtype=float)
    bad = [arm.joint_names[j] for j in range(6) if not (np.isfinite(v[j]) and v[j] > 0)]
    if bad:
        raise TimingError(f"the URDF gives no positive <limit velocity> for {', '.join(bad)}: "
                          "pass velocity= (rad/s per joint)")
    return v.copy()


# ============================================================================ the path
def _require_toppra():
    try:
        import logging

        import toppra
        import toppra.algorithm  # noqa: F401
        import toppra.constraint  # noqa: F401
    except ImportError as exc:
        raise MissingDependencyError(f"timed trajectories need toppra, which cannot be imported "
                                     f"({exc}): {_INSTALL}") from exc
    logging.getLogger("toppra").setLevel(logging.WARNING)
    return toppra


def _check_path(result) -> None:
    """Refuse unsolved points and restarts (branch changes), naming the first."""
    bad = np.flatnonzero(~np.asarray(result.success, dtype=bool))
    if len(bad):
        k = int(bad[0])
        raise TimingError(f"point {k} of the path was not solved ({result.reasons[k]}); "
                          f"{len(bad)} unsolved point(s) in all: only a fully solved path can be "
                          "timed (refine the path, or change its start)", point=k)
    jumps = np.flatnonzero(np.asarray(result.restarted, dtype=bool))
    if len(jumps):
        k = int(jumps[0])
        raise TimingError(f"the path changes branch at point {k} (restarted there after a failure; "
                          f"joints move {float(result.joint_step[k]):.3f} rad): a branch change "
                          "cannot be timed", point=k)


def _corners(poses: np.ndarray, angle: float) -> np.ndarray:
    """Indices k where the Cartesian path turns by more than ``angle`` between step k-1→k and k→k+1."""
    if len(poses) < 3:
        return np.zeros(0, dtype=int)
    dp = np.diff(poses[:, :3, 3], axis=0)
    R = poses[:, :3, :3]
    Rrel = np.einsum("nji,njk->nik", R[:-1], R[1:])  # R_k^T R_k+1
    cos = (np.trace(Rrel, axis1=1, axis2=2) - 1) / 2
    axis = np.stack([Rrel[:, 2, 1] - Rrel[:, 1, 2], Rrel[:, 0, 2] - Rrel[:, 2, 0],
                     Rrel[:, 1, 0] - Rrel[:, 0, 1]], axis=1)  # 2 sin θ · axis
    n = np.linalg.norm(axis, axis=1)
    th = np.arctan2(n / 2, cos)  # accurate for small angles too (arccos is not)
    scale = np.where(n > 1e-300, th / np.maximum(n, 1e-300), 0.0)
    w = np.einsum("nij,nj->ni", R[:-1], axis * scale[:, None])  # rotation vector, base frame
    v = np.hstack([dp, w])
    norm = np.linalg.norm(v, axis=1)
    moving = np.flatnonzero(norm > 0)  # steps that move the tool (a repeated pose does not)
    a, b = v[moving[:-1]], v[moving[1:]]
    c = np.einsum("ni,ni->n", a, b) / (norm[moving[:-1]] * norm[moving[1:]])
    turn = np.arccos(np.clip(c, -1, 1))
    return moving[1:][turn > angle]  # the point where the second step starts


def _grid(spline, s: np.ndarray) -> np.ndarray:
    """Grid points on [0, s[-1]]: at least TIMING_GRID_MIN, spacing h where
    0.5·|q''|·h² <= TIMING_GRID_ERROR (toppra's propose_gridpoints criterion), vectorised."""
    from . import config

    S = float(s[-1])
    dd = np.abs(spline(s, 2)).max(axis=1)
    curv = np.maximum(dd[:-1], dd[1:])  # per waypoint interval (q'' is linear in each)
    h_curv = np.sqrt(2 * config.TIMING_GRID_ERROR / np.maximum(curv, 1e-300))
    density = np.maximum((config.TIMING_GRID_MIN - 1) / S, 1.0 / h_curv)  # points per rad
    cum = np.concatenate([[0.0], np.cumsum(density * np.diff(s))])
    n = int(min(max(math.ceil(cum[-1]), config.TIMING_GRID_MIN - 1), config.TIMING_GRID_MAX - 1))
    g = np.interp(np.linspace(0.0, cum[-1], n + 1), cum, s)
    g[0], g[-1] = 0.0, S
    return np.unique(g)


class _Stretch:
    """One stretch of the path between stops: spline q(s) and toppra's profile on its grid,
    evaluated in the stretch's own time (before scaling)."""

    def __init__(self, Q: np.ndarray, first: int):
        from scipy.interpolate import CubicSpline

        self.first = first  # index of its first point in the path
        self.Q = Q
        d = np.linalg.norm(np.diff(Q, axis=0), axis=1)
        self.s_way = np.concatenate([[0.0], np.cumsum(d)])
        self.S = float(self.s_way[-1])
        self.spline = CubicSpline(self.s_way, Q, bc_type="not-a-knot")
        self.d1 = self.spline.derivative(1)
        self.d2 = self.spline.derivative(2)
        self.d3 = self.spline.derivative(3)
        self.window = 0.0

    def parameterize(self, toppra, v, a, tool, arm):
        import toppra.algorithm as algo
        import toppra.constraint as tc

        grid = _grid(self.spline, self.s_way)
        path = toppra.SplineInterpolator(self.s_way, self.Q)
        path.cspl, path.cspld, path.cspldd = self.spline, self.d1, self.d2  # the same spline
        cons = [tc.JointVelocityConstraint(v),
                tc.JointAccelerationConstraint(a, discretization_scheme=tc.DiscretizationType.Interpolation)]
        if tool is not None:
            cons.append(_ToolSpeedConstraint(arm, *tool))
        inst = algo.TOPPRA(cons, path, gridpoints=grid, solver_wrapper="seidel",
                           parametrizer="ParametrizeConstAccel")
        _, sd, _ = inst.compute_parameterization(0.0, 0.0)
        if sd is None or not np.isfinite(sd).all():
            k = self.first
            raise TimingError(f"toppra found no admissible speed on the stretch of the path from "
                              f"point {k} ({inst.problem_data.return_code}): the path is badly "
                              "conditioned there", point=k)
        sd = np.maximum(np.asarray(sd, dtype=float), 0.0)
        sd[0] = sd[-1] = 0.0
        ds = np.diff(grid)
        vs = sd[1:] + sd[:-1]
        if np.any(vs <= 0):
            i = int(np.flatnonzero(vs <= 0)[0])
            k = self.first + int(np.searchsorted(self.s_way, grid[i]))
            raise TimingError(f"the path must stop near point {k} (toppra's speed is 0 there): "
                              "a kink the path's points do not resolve; refine the path", point=k)
        self.g = grid
        self.sd = sd
        self.u = (sd[1:] ** 2 - sd[:-1] ** 2) / (2 * ds)
        dtau = 2 * ds / vs
        self.tau = np.concatenate([[0.0], np.cumsum(dtau)])
        self.T = float(self.tau[-1])
        # antiderivative of s(τ) at the grid times, for the moving average of jerk limits
        self.P = np.concatenate([[0.0], np.cumsum(grid[:-1] * dtau + sd[:-1] * dtau**2 / 2
                                                  + self.u * dtau**3 / 6)])
        self.duration = self.T

    def jerk_window(self, j: np.ndarray) -> float:
        """The moving-average window (s) that brings the profile's acceleration swings within
        the jerk limits: max over joints of (max qdd − min qdd) / j, qdd at the grid points
        on both sides of each jump of the path acceleration."""
        d1, d2 = self.d1(self.g), self.d2(self.g)
        x = self.sd**2
        lo = d2[:-1] * x[:-1, None] + d1[:-1] * self.u[:, None]  # start of each interval
        hi = d2[1:] * x[1:, None] + d1[1:] * self.u[:, None]  # its end
        acc = np.vstack([lo, hi, np.zeros((1, 6))])  # at rest before and after: 0
        return float(np.max((acc.max(axis=0) - acc.min(axis=0)) / j))

    def set_window(self, w: float) -> None:
        self.window = float(w)
        self.duration = self.T + self.window

    def _raw(self, tau):
        """s, ṡ, s̈ and ∫s of the unfiltered profile at times τ (clamped outside [0, T])."""
        i = np.clip(np.searchsorted(self.tau, tau, side="right") - 1, 0, len(self.u) - 1)
        d = np.clip(tau, 0.0, self.T) - self.tau[i]
        u = self.u[i]
        s = np.minimum(self.g[i] + self.sd[i] * d + 0.5 * u * d * d, self.S)
        sd = np.maximum(self.sd[i] + u * d, 0.0)
        P = self.P[i] + self.g[i] * d + self.sd[i] * d * d / 2 + u * d**3 / 6
        after = tau > self.T
        P = np.where(after, self.P[-1] + self.S * (tau - self.T), P)
        before = tau < 0
        P = np.where(before, 0.0, P)
        inside = ~(after | before)
        return (np.where(before, 0.0, np.where(after, self.S, s)), np.where(inside, sd, 0.0),
                np.where(inside, u, 0.0), P)

    def state(self, tau):
        """s, ṡ, s̈ at the stretch's own times τ ∈ [0, duration]."""
        tau = np.clip(tau, 0.0, self.duration)
        if self.window == 0.0:
            s, sd, sdd, _ = self._raw(tau)
            return s, sd, sdd
        w = self.window
        s1, sd1, sdd1, P1 = self._raw(tau)
        s0, sd0, sdd0, P0 = self._raw(tau - w)
        s = np.clip((P1 - P0) / w, 0.0, self.S)
        s = np.where(tau >= self.duration, self.S, s)
        return s, (s1 - s0) / w, (sd1 - sd0) / w


def _reference(P):
    """The Cartesian path of a stretch: a cubic spline of the tool positions in their own arc
    length (good to O(h⁴) on smooth paths) and that arc length at the points, or None when the
    tool stands still somewhere (nothing to compare with)."""
    from scipy.interpolate import CubicSpline

    c = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P[:, :3, 3], axis=0), axis=1))])
    if not np.all(np.diff(c) > 0):
        return None, c
    return CubicSpline(c, P[:, :3, 3]), c


def _deviation(arm, st, ref, c, at=(0.5,)) -> np.ndarray:
    """Per interval between points: the largest distance (m) of the FK of the joint spline at
    the fractions ``at`` of the interval (in s) from the Cartesian path near that interval."""
    frac = np.linspace(0.0, 1.0, 17)
    curve = ref(c[:-1, None] + frac[None, :] * np.diff(c)[:, None])  # (N-1, 17, 3)
    a, b = curve[:, :-1], curve[:, 1:]  # distance from the polyline through them
    ab = b - a
    worst = np.zeros(len(c) - 1)
    for f in at:
        q = st.spline(st.s_way[:-1] + f * np.diff(st.s_way))
        p = arm.fk_batch(q)[:, :3, 3]
        lam = np.clip(np.einsum("nki,nki->nk", p[:, None] - a, ab)
                      / np.maximum(np.einsum("nki,nki->nk", ab, ab), 1e-300), 0.0, 1.0)
        off = np.linalg.norm(a + lam[..., None] * ab - p[:, None], axis=2).min(axis=1)
        worst = np.maximum(worst, off)
    return worst


def _refined(arm, Q, P, first, tol):
    """The stretch's spline, with points added where it leaves the Cartesian path.

    Where the FK of the spline's midpoint between two points is more than
    TIMING_PATH_TOL from the Cartesian path (:func:`_reference`), the midpoint's pose (that
    position, the orientation halfway by SLERP) is solved by ``arm.ik`` nearest the spline's
    configuration and added, up to TIMING_REFINE_ROUNDS times.  A stretch whose spline is
    then still farther than TIMING_REFUSE_TOL from the Cartesian path (at a
    quarter, half or three quarters of an interval) is refused, naming the path point: the
    configurations jump there (the solutions fold near a singularity), so that no smooth
    joint motion between them follows the path."""
    from . import config
    from .poses import geodesic

    orig = np.arange(len(Q))  # the path point at or before each point of the stretch
    st = ref = c = mid = None  # the last round's stretch and its midpoint deviations, while Q stands
    for _ in range(config.TIMING_REFINE_ROUNDS):
        st = _Stretch(Q, first)
        ref, c = _reference(P)
        if len(Q) < 3 or ref is None:
            return st
        q_mid = st.spline(0.5 * (st.s_way[:-1] + st.s_way[1:]))
        mid = _deviation(arm, st, ref, c)
        bad = np.flatnonzero(mid > config.TIMING_PATH_TOL)
        if not len(bad):
            break
        newQ, newP, newO, bad_set = [Q[0]], [P[0]], [orig[0]], set(bad.tolist())
        for i in range(len(Q) - 1):
            if i in bad_set:
                T = np.eye(4)
                T[:3, 3] = ref(0.5 * (c[i] + c[i + 1]))
                T[:3, :3] = geodesic(P[i, :3, :3], P[i + 1, :3, :3], np.array([0.5]))[0]
                r = arm.ik(T, q_ref=q_mid[i], tol=tol)
                step = np.abs(Q[i + 1] - Q[i]).max()
                if r.success and max(np.abs(r.q - Q[i]).max(), np.abs(r.q - Q[i + 1]).max()) <= step:
                    newQ.append(r.q)
                    newP.append(T)
                    newO.append(orig[i])
            newQ.append(Q[i + 1])
            newP.append(P[i + 1])
            newO.append(orig[i + 1])
        if len(newQ) == len(Q):
            break
        Q, P, orig = np.array(newQ), np.array(newP), np.array(newO)
        st = mid = None
    if st is None:  # the last round added points: a new stretch
        st = _Stretch(Q, first)
        ref, c = _reference(P)
        if len(Q) < 3 or ref is None:
            return st
        mid = _deviation(arm, st, ref, c)
    dev = np.maximum(mid, _deviation(arm, st, ref, c, at=(0.25, 0.75)))
    if dev.max() > config.TIMING_REFUSE_TOL:
        i = int(np.argmax(dev))
        k = first + int(orig[i])
        raise TimingError(
            f"the path cannot be timed near point {k}: the joints move "
            f"{float(np.abs(Q[i + 1] - Q[i]).max()):.3g} rad for {float(c[i + 1] - c[i]):.3g} m of "
            f"tool motion there and no smooth joint motion between the solved points keeps to "
            f"the path (it strays {float(dev[i]):.2g} m, more than {config.TIMING_REFUSE_TOL:.2g} m, "
            "even with points added: the solutions fold near a singularity); start the path "
            "away from the singularity, or refine the path there", point=k)
    return st


class _ToolSpeedConstraint:
    """|v_tool| <= v_max and |ω_tool| <= ω_max as a bound on x = ṡ² at each grid point."""

    def __new__(cls, arm, v_max, w_max):
        import toppra.constraint as tc

        class ToolSpeed(tc.LinearConstraint):
            def __init__(self):
                super().__init__()
                self.dof = 6

            def get_dof(self):
                return 6

            def compute_constraint_params(self, path, gridpoints):
                Q = path(gridpoints)
                qs = path(gridpoints, 1)
                xmax = np.full(len(gridpoints), np.inf)
                for i, (q, d) in enumerate(zip(Q, qs)):
                    tw = arm.jacobian(np.ascontiguousarray(q)) @ d
                    if v_max is not None:
                        xmax[i] = min(xmax[i], (v_max / max(np.linalg.norm(tw[:3]), 1e-300)) ** 2)
                    if w_max is not None:
                        xmax[i] = min(xmax[i], (w_max / max(np.linalg.norm(tw[3:]), 1e-300)) ** 2)
                xbound = np.column_stack([np.zeros(len(gridpoints)), np.minimum(xmax, 1e12)])
                return None, None, None, None, None, None, xbound

        return ToolSpeed()


# ============================================================================ the function
@keyword_options
def time_parameterize(result, arm, *, dt: float | None = None, velocity_scale: float = 1.0,
                      velocity=None, acceleration=None, jerk=None, tool_speed=None,
                      tool_angular_speed=None, joint_limits=None) -> TimedTrajectory:
    """Time a solved path: the time-optimal trajectory within the limits, sampled at ``dt``.

    See the module docstring for the method.  ``TrajectoryResult.timed(arm, ...)`` calls this.

    Parameters
    ----------
    result : TrajectoryResult
        A solved path (every point solved, no restart).
    arm : Arm
        The arm it was solved for (velocity limits, joint names, the tool's Jacobian).
    dt : float, optional
        Control period in seconds (a whole number of nanoseconds); default
        :data:`offsetik.config.TIMING_DT` (8 ms).
    velocity_scale : float
        Factor on the velocity limits, in (0, 1] typically (e.g. 0.5: half speed).
    velocity : float or array_like (6,), optional
        Joint velocity limits (rad/s) instead of the URDF's ``<limit velocity>`` (or the
        joint_limits file's); ``velocity_scale`` still applies.
    acceleration : float or array_like (6,), optional
        Joint acceleration limits (rad/s²).  Default: the joint_limits file's, else
        ``v_max / TIMING_ACCELERATION_TIME`` (the velocity limit reached in 0.5 s).
    jerk : float or array_like (6,), optional
        Joint jerk limits (rad/s³); default: the joint_limits file's, else none.
    tool_speed : float, optional
        Largest linear speed of the tool along the path (m/s).
    tool_angular_speed : float, optional
        Largest angular speed of the tool (rad/s).
    joint_limits : str or Path, optional
        A MoveIt-style ``joint_limits.yaml`` (see :func:`read_joint_limits`).

    Returns
    -------
    TimedTrajectory

    Raises
    ------
    TimingError
        A point of the path is unsolved or restarted, or the configurations jump near a point
        so that no smooth joint motion keeps within 1 µm of the Cartesian path there
        (``.point`` names it); or the URDF has no velocity limit for a joint.
    InvalidInputError
        A limit or ``dt`` is malformed.
    MissingDependencyError
        toppra is not installed (``pip install "offsetik[timing]"``).
    """
    from . import config

    # what a TrajectoryResult (arm.track(...)) holds; read by name, so that this module does
    # not import offsetik.trajectory (whose TrajectoryResult.timed calls this function)
    if not all(hasattr(result, f) for f in _TRACKED):
        raise InvalidInputError(f"result must be a TrajectoryResult (arm.track(...)), got {type(result).__name__}")
    if result.robot and getattr(arm, "name", result.robot) != result.robot:
        raise InvalidInputError(f"the path was solved for {result.robot!r}, not {arm.name!r}")
    dt = config.TIMING_DT if dt is None else _positive(dt, "dt", "seconds")
    dt_ns = period_ns(dt)
    scale = _positive(velocity_scale, "velocity_scale", "a factor on the velocity limits")
    from_file = (read_joint_limits(joint_limits, arm.joint_names) if joint_limits is not None
                 else {"velocity": None, "acceleration": None, "jerk": None})
    v = _per_joint(velocity, "velocity", "rad/s")
    if v is None:
        v = from_file["velocity"] if from_file["velocity"] is not None else urdf_velocity_limits(arm)
    v = v * scale
    a = _per_joint(acceleration, "acceleration", "rad/s²")
    if a is None:
        a = (from_file["acceleration"] if from_file["acceleration"] is not None
             else v / config.TIMING_ACCELERATION_TIME)
    j = _per_joint(jerk, "jerk", "rad/s³")
    if j is None:
        j = from_file["jerk"]
    v_tool = _positive(tool_speed, "tool_speed", "m/s")
    w_tool = _positive(tool_angular_speed, "tool_angular_speed", "rad/s")
    tool = None if v_tool is None and w_tool is None else (v_tool, w_tool)
    _check_path(result)

    Q_all = np.asarray(result.q, dtype=float)
    keep = np.concatenate([[True], np.abs(np.diff(Q_all, axis=0)).max(axis=1) > config.TIMING_SAME_POINT])
    idx = np.flatnonzero(keep)
    Q = Q_all[idx]
    common = dict(joint_names=tuple(arm.joint_names), dt=dt, velocity_limit=v,
                  acceleration_limit=a, jerk_limit=j, tool_speed_limit=v_tool,
                  tool_angular_speed_limit=w_tool, lower=np.asarray(arm.lower, float).copy(),
                  upper=np.asarray(arm.upper, float).copy(), robot=str(arm.name))
    if len(Q) == 1:  # a path that does not move: one sample at rest
        z = np.zeros((1, 6))
        return TimedTrajectory(t=np.zeros(1), q=Q.copy(), qd=z, qdd=z.copy(), optimal_duration=0.0,
                               **common)
    toppra = _require_toppra()
    cuts = _corners(np.asarray(result.poses)[idx], config.TIMING_CORNER_ANGLE)
    bounds = [0, *cuts.tolist(), len(Q) - 1]
    stretches = []
    P = np.asarray(result.poses)[idx]
    for b0, b1 in zip(bounds[:-1], bounds[1:]):
        st = _refined(arm, Q[b0:b1 + 1], P[b0:b1 + 1], int(idx[b0]), result.tol)
        st.parameterize(toppra, v, a, tool, arm)
        if j is not None:
            st.set_window(st.jerk_window(j))
        stretches.append(st)
    optimum = float(sum(st.T for st in stretches))
    t, q, qd, qdd = _sample(stretches, dt, dt_ns, v, a, j, v_tool, w_tool, arm)
    return TimedTrajectory(t=t, q=q, qd=qd, qdd=qdd, optimal_duration=optimum, **common)


def _sample(stretches, dt, dt_ns, v, a, j, v_tool, w_tool, arm):
    """Sample the stretches at dt, slowing each one uniformly until every sample is within
    every limit, the total stretched to end on a sample."""
    k = np.ones(len(stretches))
    D = np.array([st.duration for st in stretches])
    for _ in range(_MAX_ROUNDS):
        total = float(np.dot(k, D))
        m = max(1, math.ceil(total / dt - 1e-9))
        k *= m * dt / total
        ends = np.cumsum(k * D)
        ends[-1] = m * dt
        starts = np.concatenate([[0.0], ends[:-1]])
        t = np.arange(m + 1, dtype=np.int64) * dt_ns / 1e9
        seg = np.minimum(np.searchsorted(ends, t, side="left"), len(stretches) - 1)
        q = np.empty((m + 1, 6))
        qd = np.empty_like(q)
        qdd = np.empty_like(q)
        for i, st in enumerate(stretches):
            sel = seg == i
            if not sel.any():
                continue
            tau = (t[sel] - starts[i]) / k[i]
            if i == len(stretches) - 1:
                tau[t[sel] >= ends[i]] = st.duration
            s, sd, sdd = st.state(tau)
            sd, sdd = sd / k[i], sdd / k[i] ** 2
            d1 = st.d1(s)
            q[sel] = st.spline(s)
            qd[sel] = d1 * sd[:, None]
            qdd[sel] = st.d2(s) * (sd * sd)[:, None] + d1 * sdd[:, None]
        qd[0] = 0.0
        qd[-1] = 0.0
        # the worst ratio of each stretch, as the power of the time scale it goes with
        rho = np.ones(len(stretches))
        rv = np.max(np.abs(qd) / v, axis=1)
        ra = np.sqrt(np.max(np.abs(qdd) / a, axis=1))
        worst = np.maximum(rv, ra)
        if j is not None and len(t) > 1:
            rj = np.cbrt(np.max(np.abs(np.diff(qdd, axis=0)) / (j * dt), axis=1))
            worst[1:] = np.maximum(worst[1:], rj)
        if v_tool is not None or w_tool is not None:
            for n in range(len(t)):
                tw = arm.jacobian(np.ascontiguousarray(q[n])) @ qd[n]
                if v_tool is not None:
                    worst[n] = max(worst[n], float(np.linalg.norm(tw[:3])) / v_tool)
                if w_tool is not None:
                    worst[n] = max(worst[n], float(np.linalg.norm(tw[3:])) / w_tool)
        np.maximum.at(rho, seg, worst)
        if np.all(rho <= 1.0):
            return t, q, qd, qdd
        k = np.where(rho > 1.0, k * rho * (1 + _SLACK), k)
    raise TimingError("the trajectory could not be brought within the limits at every sample "
                      f"after {_MAX_ROUNDS} rounds (a bug in offsetik: please report it)")
