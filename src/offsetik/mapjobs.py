"""The per-process side of a capability map (:mod:`offsetik.reach`): the jobs, the arm each
process loads once, and the function each chunk of voxels runs.

A map's Dask workers get the job (the URDF text, tip, base, orientations, scene) from the
worker plugin (:mod:`offsetik._dask_plugin`, which calls :func:`register` and :func:`job`);
a serial run registers it in the client's process.  :func:`block_stats` is what Dask runs
per chunk.  This module imports neither :mod:`offsetik.reach` nor the plugin: no cycle.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import MapChunkError

__all__ = ["COLUMNS", "JOBS", "LOADS", "PAYLOADS", "block_stats", "columns", "job", "register",
           "solve_voxels"]

#: The statistics a capability map stores per voxel.
COLUMNS = ("reachable", "index", "solutions", "solutions_per_reachable", "manipulability")
#: job key -> (arm, rotations): what each process has loaded (once per process).
JOBS: dict = {}
#: job key -> payload, registered by the worker plugin (or in this process for serial runs).
PAYLOADS: dict = {}
#: What this process did for maps: arms loaded (``count``: once per worker) and chunks
#: computed (``blocks``).
LOADS = {"count": 0, "blocks": 0}


def register(key: str, payload: dict) -> None:
    """Register a map job's payload in this process (the worker plugin, or a serial run)."""
    PAYLOADS[key] = payload


def job(key: str):
    """(arm, rotations, scene, margin) of map job ``key``, loaded once in this process.

    Raises
    ------
    MapChunkError
        No payload was registered for ``key`` in this process.
    """
    job = JOBS.get(key)
    if job is None:
        payload = PAYLOADS.get(key)
        if payload is None:
            raise MapChunkError(f"this worker has no arm for map job {key[:12]}: the worker "
                                "plugin that ships it was not registered (use capability_map)")
        job = _load(payload)
        JOBS[key] = job
    return job


def _load(payload: dict):
    """(arm, rotations, scene, margin) of a map job, loaded in this process.

    The arm is read from the client's URDF file when this process sees it with the same
    contents (a local cluster: meshes resolve as on the client), otherwise from the shipped
    text, with the client's package folders for ``package://`` meshes."""
    import tempfile

    from .model import Arm

    scene = payload.get("scene")
    with tempfile.TemporaryDirectory(prefix="offsetik-map-") as tmp:
        path = Path(tmp) / "robot.urdf"
        original = payload.get("urdf_path")
        if original is not None and Path(original).is_file() \
                and Path(original).read_text(encoding="utf-8") == payload["urdf"]:
            path = Path(original)
        else:
            path.write_text(payload["urdf"], encoding="utf-8")
        srdf = None
        if payload.get("srdf") is not None:
            srdf = Path(tmp) / "robot.srdf"
            srdf.write_text(payload["srdf"], encoding="utf-8")
        arm = Arm.from_urdf(path, tip=payload["tip"], base=payload["base"],
                            package_dirs=payload.get("package_dirs"), srdf=srdf,
                            locked=payload.get("locked") or None)
        if scene is not None:
            arm.collision_model  # reads the URDF's collision geometry and the SRDF: now
    LOADS["count"] += 1
    R = np.asarray(payload["rotations"], dtype=float)
    R.setflags(write=False)
    return arm, R, scene, float(payload.get("margin", 0.0))


def block_stats(ids, *, key: str, grid, tol: float, max_iter: int,
                 manipulability: bool) -> np.ndarray:
    """Statistics (n, S) float32 of the voxels ``ids`` (their centres: ``grid.centres(ids)``):
    one call of the batch kernel.

    Raises
    ------
    MapChunkError
        Naming the voxels of the chunk and the cause.
    """
    ids = np.asarray(ids)
    if ids.size == 0:
        return np.zeros((0, len(columns(manipulability))), np.float32)
    lo, hi = int(ids[0]), int(ids[-1])
    LOADS["blocks"] += 1
    try:
        arm, R, scene, margin = job(key)
        return solve_voxels(arm, R, grid.centres(ids), tol, max_iter, manipulability, scene, margin)
    except MapChunkError:
        raise
    except Exception as exc:  # report which chunk failed, keep the cause
        raise MapChunkError(f"the chunk of voxels {lo}..{hi} failed: {type(exc).__name__}: {exc}") from exc


def solve_voxels(arm, R, P, tol, max_iter, manipulability, scene=None, margin=0.0) -> np.ndarray:
    """The statistics of the voxels at ``P``: one batch solve of every (voxel, orientation)
    pose, with ``scene`` its collision-free solutions only."""
    n, K = P.shape[0], R.shape[0]
    T = np.zeros((n, K, 4, 4))
    T[:, :, :3, :3] = R[None]
    T[:, :, :3, 3] = P[:, None, :]
    T[:, :, 3, 3] = 1.0
    res = arm.ik_all_batch(T.reshape(-1, 4, 4), tol=tol, max_iter=max_iter, scene=scene,
                           margin=margin)
    c = res.counts.reshape(n, K).astype(np.int64)
    reachable = (c > 0).sum(axis=1)
    sols = c.sum(axis=1)
    cols = [reachable, reachable / K, sols, np.where(reachable > 0, sols / np.maximum(reachable, 1), 0.0)]
    if manipulability:
        best = np.zeros(n)
        if res.total:
            m = np.array([abs(np.linalg.det(arm.jacobian(q))) for q in res.solutions])
            voxel_of = np.repeat(np.arange(n * K), res.counts) // K
            np.maximum.at(best, voxel_of, m)
        cols.append(best)
    return np.column_stack(cols).astype(np.float32)


def columns(manipulability: bool) -> tuple:
    """The statistics a map stores (:data:`COLUMNS`, without the last unless ``manipulability``)."""
    return COLUMNS if manipulability else COLUMNS[:-1]
