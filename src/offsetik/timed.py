"""A timed joint trajectory (:class:`TimedTrajectory`: what :mod:`offsetik.timing` makes), its
files (CSV, ROS ``JointTrajectory`` JSON, ``.npz``) and its plot.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InvalidInputError, MissingDependencyError, PoseFileError

__all__ = ["TimedTrajectory", "period_ns"]

_FORMAT = "offsetik.TimedTrajectory"
_VERSION = 1


def period_ns(dt: float) -> int:
    """The control period ``dt`` (seconds) as a whole number of nanoseconds.

    Raises
    ------
    InvalidInputError
        ``dt`` is not a positive whole number of nanoseconds.
    """
    ns = round(dt * 1e9)
    if ns < 1 or abs(ns - dt * 1e9) > 1e-6 * max(1.0, ns):
        raise InvalidInputError(f"dt must be a positive whole number of nanoseconds (s), got {dt!r}")
    return ns


@dataclass(frozen=True, eq=False)
class TimedTrajectory:
    """A joint trajectory sampled at a fixed period: what a controller runs.

    Attributes
    ----------
    t : ndarray, shape (M,)
        Sample times in seconds, ``t[k] = k · dt`` (from 0 to the duration).
    q : ndarray, shape (M, 6)
        Joint positions (radians).
    qd : ndarray, shape (M, 6)
        Joint velocities (rad/s); zero at both ends.
    qdd : ndarray, shape (M, 6)
        Joint accelerations (rad/s²).
    joint_names : tuple of str
        The 6 joint names, in column order.
    dt : float
        The control period (s).
    velocity_limit : ndarray, shape (6,)
        The velocity limit used per joint (rad/s).
    acceleration_limit : ndarray, shape (6,)
        The acceleration limit used per joint (rad/s²).
    jerk_limit : ndarray, shape (6,), or None
        The jerk limit used per joint (rad/s³), if any.
    tool_speed_limit : float or None
        The tool's linear speed limit (m/s), if any.
    tool_angular_speed_limit : float or None
        The tool's angular speed limit (rad/s), if any.
    lower, upper : ndarray, shape (6,)
        The joint position limits of the arm (radians), for plots.
    optimal_duration : float
        toppra's time-optimal duration of the path under the velocity, acceleration and tool
        speed limits (s), before sampling: ``duration`` is at least this.
    robot : str
        The arm's name.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    joint_names: tuple
    dt: float
    velocity_limit: np.ndarray
    acceleration_limit: np.ndarray
    jerk_limit: np.ndarray | None = None
    tool_speed_limit: float | None = None
    tool_angular_speed_limit: float | None = None
    lower: np.ndarray | None = None
    upper: np.ndarray | None = None
    optimal_duration: float = float("nan")
    robot: str = ""

    def __post_init__(self):
        from .checks import real_array

        for name in ("t", "q", "qd", "qdd", "velocity_limit", "acceleration_limit",
                     "jerk_limit", "lower", "upper"):
            arr = getattr(self, name)
            if arr is None:
                continue
            arr = real_array(arr, name, "real numbers")  # InvalidInputError for garbage dtypes
            if not isinstance(getattr(self, name), np.ndarray) or arr is not getattr(self, name):
                object.__setattr__(self, name, arr)
            arr.setflags(write=False)
        object.__setattr__(self, "joint_names", tuple(str(n) for n in self.joint_names))

    def __len__(self) -> int:
        return len(self.t)

    @property
    def duration(self) -> float:
        """Time of the last sample (s)."""
        return float(self.t[-1])

    def __repr__(self) -> str:
        """One line: the robot, samples, period and duration (``print`` shows no arrays)."""
        return (f"TimedTrajectory({self.robot!r}: {len(self)} samples every {1e3 * self.dt:g} ms, "
                f"{self.duration:.4g} s, time-optimal {self.optimal_duration:.4g} s)")

    def summary(self) -> dict:
        """Plain-Python figures (JSON-serialisable): ``samples``, ``dt`` (s), ``duration`` (s),
        ``optimal_duration`` (s), and the peak ratios ``max |qd|/v_max`` and
        ``max |qdd|/a_max`` over joints and samples (≤ 1)."""
        return {
            "robot": self.robot,
            "samples": len(self),
            "dt": self.dt,
            "duration": self.duration,
            "optimal_duration": self.optimal_duration,
            "peak_velocity_ratio": float(np.max(np.abs(self.qd) / self.velocity_limit)),
            "peak_acceleration_ratio": float(np.max(np.abs(self.qdd) / self.acceleration_limit)),
        }

    # ------------------------------------------------------------------ files
    def save(self, path) -> Path:
        """Write the trajectory; the format follows the suffix.

        * ``.csv``: ``#`` comment lines with the metadata (robot, dt, the limits), then a
          header ``t [s], q.<joint> [rad] …, qd.<joint> [rad/s] …, qdd.<joint> [rad/s^2] …``
          and one row per sample.
        * ``.json``: the layout of ROS ``trajectory_msgs/JointTrajectory`` (``joint_names``,
          ``points`` with ``positions``, ``velocities``, ``accelerations``, ``effort`` and
          ``time_from_start`` as ``{sec, nanosec}``), plus an ``offsetik`` object with the
          metadata.
        * ``.npz``: the arrays and metadata under their attribute names (no pickle).

        Floats are written in their shortest exact form (``repr``): :meth:`load` reads any of
        the three back bit for bit.  The file is written atomically.

        Parameters
        ----------
        path : str or Path

        Returns
        -------
        Path
            The file written.

        Raises
        ------
        InvalidInputError
            The suffix is not ``.csv``, ``.json`` or ``.npz``.
        OutputFileError
            The file cannot be written.
        """
        from .files import atomic_file

        p = Path(path)
        kind = p.suffix.lower()
        if kind == ".npz":
            with atomic_file(p) as fh:
                np.savez(fh, **self._npz_fields())
        elif kind == ".csv":
            with atomic_file(p, "w") as fh:
                self._write_csv(fh)
        elif kind == ".json":
            with atomic_file(p, "w") as fh:
                json.dump(self.to_ros(), fh)
        else:
            raise InvalidInputError(f"{p}: a timed trajectory is saved as .csv, .json or .npz, "
                                    f"not {kind or 'a file without suffix'!r}")
        return p

    def _meta(self) -> dict:
        def opt(a):
            return None if a is None else [float(x) for x in a]

        return {
            "format": _FORMAT,
            "version": _VERSION,
            "robot": self.robot,
            "dt": float(self.dt),
            "velocity_limit": opt(self.velocity_limit),
            "acceleration_limit": opt(self.acceleration_limit),
            "jerk_limit": opt(self.jerk_limit),
            "tool_speed_limit": self.tool_speed_limit,
            "tool_angular_speed_limit": self.tool_angular_speed_limit,
            "lower": opt(self.lower),
            "upper": opt(self.upper),
            "optimal_duration": float(self.optimal_duration),
        }

    def to_ros(self) -> dict:
        """The trajectory as a ROS ``trajectory_msgs/JointTrajectory`` dict (what ``.json`` holds).

        ``time_from_start`` is ``{"sec": int, "nanosec": int}``; the sample times are whole
        nanoseconds (``dt`` is), so it is exact.  An ``offsetik`` key holds the metadata.
        """
        dt_ns = period_ns(self.dt)
        points = []
        for k in range(len(self.t)):
            ns = k * dt_ns
            points.append({
                "positions": self.q[k].tolist(),
                "velocities": self.qd[k].tolist(),
                "accelerations": self.qdd[k].tolist(),
                "effort": [],
                "time_from_start": {"sec": ns // 10**9, "nanosec": ns % 10**9},
            })
        return {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
                "joint_names": list(self.joint_names), "points": points, "offsetik": self._meta()}

    def _npz_fields(self) -> dict:
        nan = np.float64("nan")

        def opt(x):
            return nan if x is None else np.float64(x)

        return {
            "t": self.t, "q": self.q, "qd": self.qd, "qdd": self.qdd,
            "joint_names": np.array(self.joint_names, dtype=str),
            "dt": np.float64(self.dt),
            "velocity_limit": self.velocity_limit,
            "acceleration_limit": self.acceleration_limit,
            "jerk_limit": np.zeros(0) if self.jerk_limit is None else self.jerk_limit,
            "tool_speed_limit": opt(self.tool_speed_limit),
            "tool_angular_speed_limit": opt(self.tool_angular_speed_limit),
            "lower": np.zeros(0) if self.lower is None else self.lower,
            "upper": np.zeros(0) if self.upper is None else self.upper,
            "optimal_duration": np.float64(self.optimal_duration),
            "robot": np.array(self.robot),
            "format": np.array(_FORMAT),
            "version": np.int64(_VERSION),
        }

    def _write_csv(self, fh) -> None:
        meta = self._meta()
        fh.write(f"# {_FORMAT} {_VERSION}\n")
        units = {"dt": "s", "velocity_limit": "rad/s", "acceleration_limit": "rad/s^2",
                 "jerk_limit": "rad/s^3", "tool_speed_limit": "m/s",
                 "tool_angular_speed_limit": "rad/s", "lower": "rad", "upper": "rad",
                 "optimal_duration": "s"}
        for key in ("robot", *units):
            v = meta[key]
            text = ("none" if v is None else " ".join(repr(float(x)) for x in v)
                    if isinstance(v, list) else repr(v) if isinstance(v, float) else str(v))
            fh.write(f"# {key}{f' [{units[key]}]' if key in units else ''}: {text}\n")
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["t [s]", *(f"q.{n} [rad]" for n in self.joint_names),
                    *(f"qd.{n} [rad/s]" for n in self.joint_names),
                    *(f"qdd.{n} [rad/s^2]" for n in self.joint_names)])
        data = np.column_stack([self.t, self.q, self.qd, self.qdd])
        for row in data.tolist():
            w.writerow([repr(x) for x in row])

    @classmethod
    def load(cls, path) -> "TimedTrajectory":
        """Read a trajectory written by :meth:`save` (``.csv``, ``.json`` or ``.npz``).

        A ``.json`` file without the ``offsetik`` metadata (any ROS JointTrajectory with
        positions, velocities and accelerations at a fixed period) is read too; its limits
        are then NaN.

        Raises
        ------
        PoseFileError
            The file is missing, of another kind, or malformed (the message says where).
        """
        p = Path(path)
        if not p.is_file():
            raise PoseFileError(f"timed trajectory file not found: {p}")
        kind = p.suffix.lower()
        try:
            if kind == ".npz":
                return cls._from_npz(p)
            if kind == ".csv":
                return cls._from_csv(p)
            if kind == ".json":
                with open(p, encoding="utf-8") as fh:
                    return cls.from_ros(json.load(fh), source=str(p))
        except PoseFileError:
            raise
        except (OSError, ValueError, KeyError, TypeError, IndexError) as exc:
            raise PoseFileError(f"{p}: not a timed trajectory file ({type(exc).__name__}: {exc})") from exc
        raise PoseFileError(f"{p}: a timed trajectory is a .csv, .json or .npz file, not {kind!r}")

    @classmethod
    def _from_npz(cls, p: Path) -> "TimedTrajectory":
        import zipfile

        try:
            with np.load(p, allow_pickle=False) as data:
                if not hasattr(data, "files") or str(data.get("format", "")) != _FORMAT:
                    raise PoseFileError(f"{p}: not a timed trajectory (.npz written by "
                                        "TimedTrajectory.save or `offsetik track --timed --out`)")
                d = {k: np.array(data[k]) for k in data.files}
        except zipfile.BadZipFile as exc:
            raise PoseFileError(f"{p}: not an .npz archive: {exc}") from exc

        def opt_arr(a):
            return None if a.size == 0 else a

        def opt(x):
            return None if math.isnan(float(x)) else float(x)

        return cls._checked(
            p, t=d["t"], q=d["q"], qd=d["qd"], qdd=d["qdd"],
            joint_names=tuple(str(n) for n in d["joint_names"]), dt=float(d["dt"]),
            velocity_limit=d["velocity_limit"], acceleration_limit=d["acceleration_limit"],
            jerk_limit=opt_arr(d["jerk_limit"]), tool_speed_limit=opt(d["tool_speed_limit"]),
            tool_angular_speed_limit=opt(d["tool_angular_speed_limit"]),
            lower=opt_arr(d["lower"]), upper=opt_arr(d["upper"]),
            optimal_duration=float(d["optimal_duration"]), robot=str(d["robot"]))

    @classmethod
    def _from_csv(cls, p: Path) -> "TimedTrajectory":
        meta = {}
        with open(p, encoding="utf-8", newline="") as fh:
            lines = fh.read().splitlines()
        body = []
        for line in lines:
            if line.startswith("#"):
                key, sep, value = line[1:].partition(":")
                if sep:
                    meta[key.split("[")[0].strip()] = value.strip()
            elif line.strip():
                body.append(line)
        if not body:
            raise PoseFileError(f"{p}: no header line (t [s], q.<joint> [rad], ...)")
        rows = list(csv.reader(body))
        header = rows[0]
        if len(header) != 19 or not header[0].startswith("t"):
            raise PoseFileError(f"{p}: the header must name t and 6 joints' q, qd, qdd "
                                f"(19 columns), got {len(header)} columns")
        names = tuple(h.split(".", 1)[1].rsplit(" [", 1)[0] for h in header[1:7])
        data = np.array([[float(x) for x in r] for r in rows[1:]], dtype=float).reshape(-1, 19)

        def vec(key):
            v = meta.get(key, "none")
            return None if v == "none" else np.array([float(x) for x in v.split()])

        def num(key):
            v = meta.get(key, "none")
            return None if v == "none" else float(v)

        dt = num("dt")
        if dt is None:
            dt = float(data[1, 0] - data[0, 0]) if len(data) > 1 else float("nan")
        nan6 = np.full(6, np.nan)
        vel, acc = vec("velocity_limit"), vec("acceleration_limit")
        opt_d = num("optimal_duration")
        return cls._checked(
            p, t=data[:, 0], q=data[:, 1:7], qd=data[:, 7:13], qdd=data[:, 13:19],
            joint_names=names, dt=dt, velocity_limit=nan6 if vel is None else vel,
            acceleration_limit=nan6 if acc is None else acc, jerk_limit=vec("jerk_limit"),
            tool_speed_limit=num("tool_speed_limit"),
            tool_angular_speed_limit=num("tool_angular_speed_limit"), lower=vec("lower"),
            upper=vec("upper"), optimal_duration=float("nan") if opt_d is None else opt_d,
            robot=meta.get("robot", ""))

    @classmethod
    def from_ros(cls, doc: dict, source: str = "message") -> "TimedTrajectory":
        """Build a trajectory from a ROS ``JointTrajectory`` dict (as :meth:`to_ros` makes).

        Raises
        ------
        PoseFileError
            A field is missing or has the wrong length.
        """
        if not isinstance(doc, dict) or "points" not in doc or "joint_names" not in doc:
            raise PoseFileError(f"{source}: not a JointTrajectory (needs joint_names and points)")
        pts = doc["points"]
        if not pts:
            raise PoseFileError(f"{source}: the trajectory has no points")
        from .checks import real_array

        def num(x, what):  # real numbers only (no strings, bools, objects), as a file error
            rows = x if isinstance(x, list) else [x]
            if any(isinstance(v, (bool, np.bool_)) for r in rows for v in (r if isinstance(r, list) else [r])):
                raise PoseFileError(f"{source}: {what} must be numbers, got a boolean")  # NumPy reads True as 1.0
            try:
                return real_array(x, what, "numbers")
            except InvalidInputError as exc:
                raise PoseFileError(f"{source}: {exc}") from None

        def count(x, what):  # a whole number of seconds or nanoseconds
            if isinstance(x, bool) or not isinstance(x, (int, np.integer)):
                raise PoseFileError(f"{source}: {what} must be a whole number, got {x!r:.60}")
            return int(x)

        try:
            ns = np.array([count(pt["time_from_start"]["sec"], "time_from_start.sec") * 10**9
                           + count(pt["time_from_start"].get("nanosec", pt["time_from_start"].get("nsec", 0)),
                                   "time_from_start.nanosec")
                           for pt in pts], dtype=np.int64)
            rows = {key: num([pt[key] for pt in pts], key) for key in ("positions", "velocities", "accelerations")}
        except (KeyError, TypeError, AttributeError, OverflowError) as exc:
            raise PoseFileError(f"{source}: a point lacks or misshapes a JointTrajectory field "
                                f"({type(exc).__name__}: {str(exc):.80})") from None
        meta = doc.get("offsetik") or {}
        nan6 = np.full(6, np.nan)

        def vec(key, default=None):
            v = meta.get(key)
            return default if v is None else num(v, key).copy()

        dt = meta.get("dt")
        if dt is None:
            dt = float(ns[1] - ns[0]) / 1e9 if len(ns) > 1 else float("nan")
        return cls._checked(
            source, t=ns / 1e9,
            q=rows["positions"], qd=rows["velocities"], qdd=rows["accelerations"],
            joint_names=tuple(doc["joint_names"]), dt=float(dt),
            velocity_limit=vec("velocity_limit", nan6),
            acceleration_limit=vec("acceleration_limit", nan6), jerk_limit=vec("jerk_limit"),
            tool_speed_limit=meta.get("tool_speed_limit"),
            tool_angular_speed_limit=meta.get("tool_angular_speed_limit"),
            lower=vec("lower"), upper=vec("upper"),
            optimal_duration=float(meta.get("optimal_duration", float("nan"))),
            robot=str(meta.get("robot", "")))

    @classmethod
    def _checked(cls, source, **fields) -> "TimedTrajectory":
        m = len(fields["t"])
        for key in ("q", "qd", "qdd"):
            a = fields[key]
            if a.shape != (m, 6) or not np.isfinite(a).all():
                raise PoseFileError(f"{source}: {key} must be finite ({m}, 6), got shape {a.shape}")
        if m == 0 or not np.isfinite(fields["t"]).all() or np.any(np.diff(fields["t"]) <= 0):
            raise PoseFileError(f"{source}: the times must be finite and increasing")
        if len(fields["joint_names"]) != 6:
            raise PoseFileError(f"{source}: 6 joint names expected, got {len(fields['joint_names'])}")
        for key in ("velocity_limit", "acceleration_limit", "jerk_limit", "lower", "upper"):
            a = fields[key]
            if a is not None and np.shape(a) != (6,):
                raise PoseFileError(f"{source}: {key} must have 6 values, got {np.shape(a)}")
        return cls(**fields)

    # ------------------------------------------------------------------ plots
    def plot(self, path=None, *, title: str | None = None):
        """q, qd and qdd (and the sampled jerk, with a jerk limit) against time, each joint in
        its colour, its limits dashed in the same colour.

        Parameters
        ----------
        path : str or Path, optional
            Save the figure there (PNG, SVG or PDF by suffix).
        title : str, optional
            Figure title (default: robot, duration, dt).

        Returns
        -------
        matplotlib.figure.Figure

        Raises
        ------
        MissingDependencyError
            matplotlib is not installed (``pip install "offsetik[plots]"``).
        """
        try:
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure
        except ImportError as exc:
            raise MissingDependencyError('the plot needs matplotlib: pip install "offsetik[plots]"') from exc
        jerk = self.jerk_limit is not None and len(self.t) > 1
        rows = [("q [rad]", self.q, (self.lower, self.upper)),
                ("qd [rad/s]", self.qd, (-self.velocity_limit, self.velocity_limit)),
                ("qdd [rad/s²]", self.qdd, (-self.acceleration_limit, self.acceleration_limit))]
        if jerk:
            rows.append(("jerk [rad/s³] (sampled)", np.diff(self.qdd, axis=0) / self.dt,
                         (-self.jerk_limit, self.jerk_limit)))
        fig = Figure(figsize=(9, 2.3 * len(rows) + 0.6), dpi=100, layout="constrained")
        FigureCanvasAgg(fig)
        axes = fig.subplots(len(rows), 1, sharex=True)
        colours = [f"C{j}" for j in range(6)]
        for ax, (label, values, (lo, hi)) in zip(axes, rows):
            t = self.t if len(values) == len(self.t) else 0.5 * (self.t[1:] + self.t[:-1])
            for j in range(6):
                ax.plot(t, values[:, j], color=colours[j], lw=1.2,
                        label=self.joint_names[j] if ax is axes[0] else None)
                for lim in (lo, hi):
                    if lim is not None and np.isfinite(lim[j]):
                        ax.axhline(lim[j], color=colours[j], lw=0.8, ls="--", alpha=0.7)
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        axes[-1].set_xlabel("t [s]")
        axes[0].legend(ncol=3, fontsize=8, loc="best")
        fig.suptitle(title or f"{self.robot}: {self.duration:.3f} s at dt = {self.dt * 1e3:g} ms "
                              "(dashed: limits)")
        if path is not None:
            fig.savefig(path)
        return fig
