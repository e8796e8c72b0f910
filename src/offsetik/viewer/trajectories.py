"""Trajectories in the viewer: reading them, drawing the path, animating the arm along it,
and the time readout of a timed trajectory."""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..caller import keyword_options
from ..errors import InvalidInputError
from .style import _ACHIEVED_RGB, _CAMERA_DIRECTION, _FAILED_RGB, _PLANNED_COLOR, ROOT, _translation

if TYPE_CHECKING:
    from .core import Viewer  # annotations only: core imports this module, not the reverse

__all__ = ["load_trajectory"]

# ============================================================================ inputs
def _as_q_array(q, name="q") -> np.ndarray:
    from ..checks import real_array

    Q = real_array(q, name, "an (N, 6) array of joint angles (radians)")
    if Q.ndim == 1 and Q.shape == (6,):
        Q = Q[None]
    if Q.ndim != 2 or Q.shape[1] != 6 or Q.shape[0] == 0:
        raise InvalidInputError(
            f"{name} must have shape (N, 6) with N >= 1 (one row per sample), got {Q.shape}"
        )
    return Q


def _as_poses(T, name="T") -> np.ndarray:
    from ..checks import real_array

    P = real_array(getattr(T, "homogeneous", T), name, "4x4 homogeneous pose(s)")
    if P.shape[-2:] != (4, 4) or not np.isfinite(P).all():
        raise InvalidInputError(f"{name} must be finite 4x4 pose(s), got shape {P.shape}")
    return P


def load_trajectory(source):
    """Joint vectors, target poses and success flags of a solved trajectory.

    Parameters
    ----------
    source : path, mapping, TrajectoryResult-like or array_like
        An ``.npz`` file (as saved from :class:`offsetik.trajectory.TrajectoryResult`) or a
        mapping with key ``q`` (N, 6, radians) and optionally ``poses`` (N, 4, 4, metres)
        and ``success`` (N,); an object with those attributes; or an (N, 6) array of q.

    Returns
    -------
    q : ndarray, shape (N, 6)
    poses : ndarray, shape (N, 4, 4), or None
    success : ndarray of bool, shape (N,), or None
    """
    if isinstance(source, (str, os.PathLike)):
        path = Path(source)
        if not path.is_file():
            raise InvalidInputError(f"trajectory file not found: {path}")
        try:
            with np.load(path, allow_pickle=False) as data:
                fields = {k: np.array(data[k]) for k in data.files}
        except (OSError, ValueError) as exc:
            raise InvalidInputError(f"cannot read trajectory file {path}: {exc}") from exc
        if "q" not in fields:
            raise InvalidInputError(
                f"trajectory file {path} has no 'q' array (it has: {', '.join(fields) or 'none'})"
            )
        source = fields
    if isinstance(source, dict) or hasattr(source, "files"):
        get = source.get if isinstance(source, dict) else (
            lambda k: source[k] if k in source.files else None)
        q, poses, success = get("q"), get("poses"), get("success")
    elif hasattr(source, "q"):
        q = source.q
        poses = getattr(source, "poses", None)
        success = getattr(source, "success", None)
    else:
        q, poses, success = source, None, None
    from ..checks import real_array

    q = real_array(q, "trajectory q", "an (N, 6) array of radians")
    if q.ndim != 2 or q.shape[1] != 6 or q.shape[0] == 0:
        raise InvalidInputError(f"trajectory q must have shape (N, 6), N >= 1; got {q.shape}")
    n = q.shape[0]
    if poses is not None:
        poses = _as_poses(poses, "trajectory poses")
        if poses.shape != (n, 4, 4):
            raise InvalidInputError(f"trajectory poses must have shape ({n}, 4, 4), got {poses.shape}")
    if success is not None:
        success = np.asarray(success).astype(bool).reshape(-1)
        if success.shape != (n,):
            raise InvalidInputError(f"trajectory success must have shape ({n},), got {success.shape}")
    return q, poses, success


def show_trajectory(viewer, q, poses=None, success=None, *, fps: float = 30.0,
                    play: bool = True, repetitions: int = 1) -> None:
    """:meth:`Viewer.show_trajectory` (see there) drawing into ``viewer``."""
    import meshcat.geometry as mg

    Q, poses, success = load_trajectory(
        {"q": q, "poses": poses, "success": success})
    valid = np.isfinite(Q).all(axis=1)
    if not valid.any():
        raise InvalidInputError("the trajectory has no finite joint vector to show")
    if success is None:
        success = valid
    if fps <= 0:
        raise InvalidInputError(f"fps must be positive, got {fps}")
    tool = np.full((len(Q), 3), np.nan)
    for i in np.flatnonzero(valid):
        tool[i] = viewer._world(viewer.arm.fk(Q[i]))[:3, 3]
    base = f"{ROOT}/trajectory"
    viewer.vis[base].delete()
    planned = (np.einsum("ij,njk->nik", viewer._T_world_base, poses)[:, :3, 3]
               if poses is not None else tool[valid])
    viewer.vis[f"{base}/planned"].set_object(mg.Line(
        mg.PointsGeometry(np.ascontiguousarray(planned.T, dtype=np.float32)),
        mg.LineBasicMaterial(color=_PLANNED_COLOR, linewidth=2)))
    size = 0.007 * viewer._reach
    for name, mask, rgb in (("achieved", valid & success, _ACHIEVED_RGB),
                            ("failed", valid & ~success, _FAILED_RGB)):
        if mask.any():
            pts = np.ascontiguousarray(tool[mask].T, dtype=np.float32)
            colors = np.tile(np.array(rgb, dtype=np.float32)[:, None], (1, pts.shape[1]))
            viewer.vis[f"{base}/{name}"].set_object(
                mg.Points(mg.PointsGeometry(pts, color=colors), mg.PointsMaterial(size=size)))
    # hold the previous valid sample where a row is NaN
    idx = np.maximum.accumulate(np.where(valid, np.arange(len(Q)), -1))
    idx[idx < 0] = np.flatnonzero(valid)[0]
    frames = Q[idx]
    viewer._triad(f"{base}/tool", 0.08 * viewer._reach)
    viewer.vis[f"{base}/tool"].set_transform(viewer._world(viewer.arm.fk(frames[0])))
    viewer._animation = None  # replaced below: no need to pause the previous one
    viewer.show(frames[0])
    _animate(viewer, np.arange(len(Q), dtype=float), frames, fps=float(fps), play=play,
                  repetitions=repetitions, tool_path=f"{base}/tool")


def play(viewer, timed, *, rate: float = 1.0, play: bool = True, repetitions: int = 1,
         readout: bool = True) -> None:
    """:meth:`Viewer.play` (see there) drawing into ``viewer``."""
    import meshcat.geometry as mg

    from ..timing import TimedTrajectory

    traj = timed if isinstance(timed, TimedTrajectory) else TimedTrajectory.load(timed)
    if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0):
        raise InvalidInputError(f"rate must be a positive number (1 = real time), got {rate!r}")
    if tuple(traj.joint_names) != tuple(viewer.arm.joint_names):
        raise InvalidInputError(f"the trajectory's joints {list(traj.joint_names)} are not "
                                f"{viewer.arm.name}'s {list(viewer.arm.joint_names)}")
    step = max(1, int(round(PLAY_FRAME / traj.dt)))  # keyframes at most every PLAY_FRAME s
    idx = np.unique(np.append(np.arange(0, len(traj.t), step), len(traj.t) - 1))
    frames, times = np.asarray(traj.q)[idx], np.asarray(traj.t)[idx]
    base = f"{ROOT}/trajectory"
    viewer.vis[base].delete()
    tool = np.array([viewer._world(T)[:3, 3] for T in viewer.arm.fk_batch(frames)])
    viewer.vis[f"{base}/planned"].set_object(mg.Line(
        mg.PointsGeometry(np.ascontiguousarray(tool.T, dtype=np.float32)),
        mg.LineBasicMaterial(color=_PLANNED_COLOR, linewidth=2)))
    viewer._triad(f"{base}/tool", 0.08 * viewer._reach)
    viewer.vis[f"{base}/tool"].set_transform(viewer._world(viewer.arm.fk(frames[0])))
    extra = {}
    if readout:
        above = viewer._centre + (0.0, 0.0, CLOCK_HEIGHT * viewer._radius)  # in the default view
        extra = _clock(viewer.vis[f"{base}/clock"], traj.duration, viewer._reach, float(rate), above)
    viewer._animation = None
    viewer.show(frames[0])
    _animate(viewer, times, frames, fps=float(rate), play=play, repetitions=repetitions,
                  tool_path=f"{base}/tool", extra=extra)


def _animate(viewer, times, frames, fps, play, repetitions, tool_path=None, extra=None) -> None:
    """Send an animation of the robot (and a tool triad) through ``frames`` at ``times``."""
    import pinocchio as pin
    from meshcat.animation import Animation, AnimationClip, AnimationTrack

    viz = viewer.visualizer
    model, data, geom, gdata = viz.model, viz.data, viz.visual_model, viz.visual_data
    nodes = [viewer.vis[viz.getViewerNodeName(g, pin.GeometryType.VISUAL)].path
             for g in geom.geometryObjects]
    pos = [[] for _ in nodes]
    quat = [[] for _ in nodes]
    tool_pos, tool_quat = [], []
    for q in frames:
        pin.forwardKinematics(model, data, viewer._to_pin(q))
        pin.updateGeometryPlacements(model, data, geom, gdata)
        for k, M in enumerate(gdata.oMg):
            pos[k].append(M.translation.tolist())
            quat[k].append(pin.Quaternion(M.rotation).coeffs().tolist())  # x, y, z, w
        if tool_path is not None:
            Tw = viewer._world(viewer.arm.fk(q))
            tool_pos.append(Tw[:3, 3].tolist())
            tool_quat.append(pin.Quaternion(Tw[:3, :3]).coeffs().tolist())
    t = [float(x) for x in times]

    def clip(p, qt):
        return AnimationClip(tracks={
            "position": AnimationTrack("position", "vector3", list(t), p),
            "quaternion": AnimationTrack("quaternion", "quaternion", list(t), qt),
        }, fps=fps)

    anim = Animation(default_framerate=fps)
    for path, p, qt in zip(nodes, pos, quat):
        anim.clips[path] = clip(p, qt)
    if tool_path is not None:
        anim.clips[viewer.vis[tool_path].path] = clip(tool_pos, tool_quat)
    for path, c in (extra or {}).items():
        anim.clips[path] = c
    viewer.vis.set_animation(anim, play=play, repetitions=repetitions)
    viewer._animation = (anim, repetitions)
    viewer._playing = bool(play)

# ------------------------------------------------------------------ capability maps

#: Viewer.play: keyframes of the arm at most this often (s); three.js interpolates between.
PLAY_FRAME = 0.01
#: The time readout's resolution (s) and segments of each digit 0-9 (a top, b top right,
#: c bottom right, d bottom, e bottom left, f top left, g middle).
CLOCK_STEP = 0.01
#: The readout's height above the workspace centre, in radii of the ball the tool reaches.
CLOCK_HEIGHT = 0.75
SEVEN_SEGMENTS = ("abcdef", "bc", "abdeg", "abcdg", "bcfg", "acdfg", "acdefg", "abc", "abcdefg",
                  "abcdfg")


def _clock(node, duration: float, reach: float, fps: float, at) -> dict:
    """A seven-segment time readout under ``node`` (boxes facing the default camera, centred on
    the point ``at``, world frame) and its animation: {path: AnimationClip} toggling each
    segment's ``visible``."""
    import meshcat.geometry as mg
    from meshcat.animation import AnimationClip, AnimationTrack

    k = np.arange(int(math.floor(duration / CLOCK_STEP + 1e-9)) + 1)
    hundredths = k * int(round(CLOCK_STEP * 100))
    n_int = max(1, len(str(int(hundredths[-1]) // 100)))
    h = 0.08 * reach  # digit height
    w, th = 0.55 * h, 0.12 * h
    seg = {"a": (0, h / 2, w, th), "d": (0, -h / 2, w, th), "g": (0, 0, w, th),
           "b": (w / 2, h / 4, th, h / 2), "c": (w / 2, -h / 4, th, h / 2),
           "f": (-w / 2, h / 4, th, h / 2), "e": (-w / 2, -h / 4, th, h / 2)}
    phi = math.atan2(_CAMERA_DIRECTION[1], _CAMERA_DIRECTION[0])
    T = np.eye(4)
    T[:3, 0] = (-math.sin(phi), math.cos(phi), 0.0)
    T[:3, 1] = (0.0, 0.0, 1.0)
    T[:3, 2] = (math.cos(phi), math.sin(phi), 0.0)
    mat = mg.MeshLambertMaterial(color=0x202020)
    clips = {}
    digits = [(f"i{p}", 10 ** (p + 2)) for p in range(n_int - 1, -1, -1)] + [("f0", 10), ("f1", 1)]
    pitch = 1.6 * w
    T[:3, 3] = np.asarray(at, float) - 0.5 * (len(digits) - 0.5) * pitch * T[:3, 0]  # centred on at
    node.set_transform(T)
    for col, (name, div) in enumerate(digits):
        x0 = (col + (0.5 if name.startswith("f") else 0.0)) * pitch
        value = (hundredths // div) % 10
        # leading zeros of the integer part are blank, except the units digit
        blank = (hundredths < div) & (div > 100) if name.startswith("i") else np.zeros(len(k), bool)
        for letter, (x, y, sx, sy) in seg.items():
            on = np.isin(value, [d for d in range(10) if letter in SEVEN_SEGMENTS[d]]) & ~blank
            part = node[f"{name}/{letter}"]
            part.set_object(mg.Box([sx, sy, th / 2]), mat)
            part.set_transform(_translation(x0 + x, y, 0.0))
            change = np.flatnonzero(np.diff(on.astype(int))) + 1
            keys = np.concatenate([[0], change])
            times = (k[keys] * CLOCK_STEP).tolist()
            values = [bool(v) for v in on[keys]]
            if times[-1] < duration:
                times.append(float(duration))
                values.append(values[-1])
            clips[part.path] = AnimationClip(
                tracks={"visible": AnimationTrack("visible", "boolean", times, values)}, fps=fps)
    point = node["point"]
    point.set_object(mg.Box([th, th, th / 2]), mat)
    point.set_transform(_translation((n_int - 0.5 + 0.25) * pitch, -h / 2, 0.0))
    return clips
