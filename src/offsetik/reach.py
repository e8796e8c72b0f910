"""Reachability and capability maps, computed on Dask and stored in Zarr.

A capability map (Zacharias et al., 2007; ROS's *reuleaux*) samples the workspace on a grid of
voxels and, at every voxel centre, a fixed set of tool orientations.  Each (position ×
orientation) pose is solved with :meth:`Arm.ik_all <offsetik.model.Arm.ik_all>` (every
in-limit solution; with a :class:`~offsetik.Scene`, only the collision-free ones), and per
voxel the map keeps:

``reachable``
    how many of the K orientations have at least one in-limit solution;
``index``
    the reachability index, ``reachable / K`` (0 to 1);
``solutions``
    the total number of in-limit solutions over the K orientations;
``solutions_per_reachable``
    ``solutions / reachable`` (0 where nothing is reachable);
``manipulability`` (optional)
    the largest Yoshikawa manipulability ``|det J|`` over every solution at the voxel
    (geometric Jacobian, metres and radians; 0 where nothing is reachable).

Orientations
------------
:func:`so3_orientations` gives K rotations spread uniformly over SO(3) by the super-Fibonacci
spiral of Alexa (CVPR 2022, "Super-Fibonacci spirals: fast, low-discrepancy sampling of SO(3)"):
deterministic, any K, low discrepancy with respect to the Haar measure.
:func:`cone_orientations` gives K rotations whose tool z axis lies within a half-angle of a
given direction (a Fibonacci spiral on the spherical cap, the spin about the tool axis by the
golden ratio), for "which approach directions reach this fixture" maps.

Computation
-----------
The voxels are cut into chunks; a chunk of C voxels is one call of the batch kernel on C·K poses
(:func:`offsetik.batch.ik_all_batch`).  The chunks are the blocks of a :mod:`dask.array`
computation run on a ``dask.distributed.Client`` (a local cluster by default, or the one you
pass).  The arm (its URDF text, tip, base and SRDF), the orientation set and the scene, if any,
go to every worker once, by a :class:`~distributed.diagnostics.plugin.WorkerPlugin`; each
worker process loads the arm once (a cache keyed by the SHA-256 of the URDF, tip, base,
orientations and scene) and every task then only carries its voxel numbers.  With a scene,
each chunk's solutions are filtered on its worker, after the kernel call
(``arm.ik_all_batch(..., scene=)``).  Results come back to the client, which writes them chunk
by chunk into the Zarr store, each chunk's checksum after its data and its done flag last: a
map whose computation was interrupted (Ctrl-C, a lost client, ``max_chunks``) is completed
with ``resume=True`` without recomputing the chunks already written.  A worker that dies has its
chunks recomputed by Dask on another worker; the kernel is deterministic, so the store is
identical, byte for byte, to that of an uninterrupted run.  A chunk that raises is reported as
:class:`~offsetik.errors.MapChunkError` naming its voxel range.

Store layout (a Zarr group; :mod:`offsetik.mapstore`)
----------------------------------------------------
``stats``  (V, S) float32, chunks (C, S)
    one row per voxel (flat index, x slowest, z fastest), one column per statistic
    (names in the ``columns`` attribute);
``checksums``  (number of chunks, 32) uint8
    per chunk the SHA-256 of the map's inputs (arm, grid, orientations, scene, options), the
    chunk's number and its statistics, written after them;
``done``  (number of chunks,) uint8
    1 when the chunk's row block and checksum are written;
``orientations``  (K, 3, 3) float64
    the rotations of the tool, in the base frame.

Integrity: :func:`load_map` verifies every chunk marked done against its checksum, the
orientations against their hash and the attributes against theirs (``attrs_sha256``); a
chunk or array deleted, truncated or edited raises :class:`~offsetik.errors.MapStoreError`
naming the chunk (its voxel range) and the command that recomputes it, and a map is
``complete`` only when every chunk verifies.  ``resume=True`` runs the same checks, clears
and recomputes what fails, restores what it can (done flags, edited attributes and
orientations) and reports each repair (:attr:`CapabilityMap.repairs`).

The group's attributes hold the grid (``origin``, ``voxel``, ``shape``), the orientation
set's description, the robot's name, tip and base, the SHA-256 of its URDF, offsetik's
version, ``tol``, ``max_iter``, the chunk size and, for a collision-aware map, the scene's
content hash ``scene_sha256``, its obstacles' names and ``collision_margin`` (None, None, 0
without a scene), ``locked``: the joints the arm was loaded with locked (name: radians;
the workers load it with the same locks), ``command``: the command line that makes it (when
it was made by one; its errors say to run it with ``--out STORE --resume``), and
``attrs_sha256``, the hash of all the others.  :func:`load_map` reads a store back as a
:class:`CapabilityMap`.

Dask and Zarr are in the optional extra ``scale`` (``pip install "offsetik[scale]"``); this
module imports them only when a map is computed or read.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
import time
from pathlib import Path

import numpy as np

from . import mapjobs
from .checks import RepairPolicy
from .config import ORTHO_TOL
from .errors import InvalidInputError, MissingDependencyError
from .mapjobs import COLUMNS, LOADS  # noqa: F401  (the columns; reach.LOADS as before)
from .mapstore import FORMAT

__all__ = [
    "COLUMNS",
    "FORMAT",
    "ORIENTATIONS",
    "CapabilityMap",
    "VoxelGrid",
    "capability_map",
    "cone_orientations",
    "load_map",
    "local_cluster",
    "plot_slice",
    "so3_orientations",
    "workspace_box",
]

#: Poses (voxels × orientations) aimed at per chunk when ``chunk`` is not given: one kernel call
#: of about 10-25 s on one core, long enough that Dask's per-task cost (~1 ms) is negligible.
POSES_PER_CHUNK = 40000
#: ... and at least this many chunks when the map is large enough, so that every worker of a
#: cluster gets work.
MIN_CHUNKS = 256
#: ... but not below this many poses per chunk (about a second of one core).
MIN_POSES_PER_CHUNK = 2000
#: Seconds to wait for a local cluster's workers to stop before closing its scheduler.
SHUTDOWN_WAIT = 10.0
#: Super-Fibonacci constants (Alexa 2022): φ = √2 and ψ, the real root of ψ⁴ = ψ + 4.
#: Orientations given as rotations: used as given, up to ORTHO_TOL (1e-9) from orthonormal
#: (a map stores them, and its digest is of them).
ORIENTATIONS = RepairPolicy(exact=ORTHO_TOL, repair=ORTHO_TOL)
_PHI = math.sqrt(2.0)
_PSI = 1.533751168755204288118041
#: Golden ratio (cone spin).
_GOLDEN = (1.0 + math.sqrt(5.0)) / 2.0


def _need_scale():
    """Import dask.array, distributed and zarr, or say what to install."""
    try:
        import dask  # noqa: F401
        import dask.array  # noqa: F401
        import zarr  # noqa: F401
    except ImportError as exc:
        raise MissingDependencyError(
            f"capability maps need Dask and Zarr ({exc.name} is missing): "
            'pip install "offsetik[scale]"') from exc
    import dask.array as da
    import zarr

    return da, zarr


# ============================================================================ sampling
def workspace_box(arm, samples: int = 4000, margin: float = 0.05, rng=0) -> np.ndarray:
    """Bounding box (2, 3) of the tip positions of random in-limit configurations, grown by
    ``margin`` times its size on each side (metres).

    Parameters
    ----------
    arm : Arm
    samples : int
        Random configurations drawn.
    margin : float
        Growth on each side, as a fraction of the box's size.
    rng : int or numpy.random.Generator
        Seed; the same seed gives the same box.

    Returns
    -------
    ndarray (2, 3)
        ``[lower, upper]`` corners.
    """
    if not (margin >= 0):
        raise InvalidInputError(f"margin must be >= 0, got {margin}")
    Q = arm.random_q(int(samples), np.random.default_rng(rng))
    P = arm.fk_batch(Q)[:, :3, 3]
    lo, hi = P.min(axis=0), P.max(axis=0)
    pad = margin * (hi - lo)
    return np.stack([lo - pad, hi + pad])


def _check_count(n, what: str) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise InvalidInputError(f"{what} must be a whole number >= 1, got {n!r}")
    return int(n)


def so3_orientations(n: int) -> np.ndarray:
    """``n`` rotations spread uniformly over SO(3) (super-Fibonacci spiral, Alexa 2022).

    Sample i (i = 0 … n−1) is the unit quaternion ``(r sin α, r cos α, R sin β, R cos β)``
    with ``s = i + ½``, ``r = √(s/n)``, ``R = √(1 − s/n)``, ``α = 2π s/φ``, ``β = 2π s/ψ``
    (φ = √2, ψ⁴ = ψ + 4), taken as ``(x, y, z, w)``.  Deterministic: the same ``n`` always
    gives the same set.

    Parameters
    ----------
    n : int

    Returns
    -------
    ndarray (n, 3, 3)
        Rotation matrices.
    """
    from .paths import quaternion_to_matrix

    n = _check_count(n, "the number of orientations")
    s = np.arange(n, dtype=float) + 0.5
    r = np.sqrt(s / n)
    R = np.sqrt(1.0 - s / n)
    a = 2.0 * math.pi * s / _PHI
    b = 2.0 * math.pi * s / _PSI
    xyzw = np.column_stack([r * np.sin(a), r * np.cos(a), R * np.sin(b), R * np.cos(b)])
    return np.ascontiguousarray(quaternion_to_matrix(xyzw[:, [3, 0, 1, 2]]))


def cone_orientations(n: int, axis=(0.0, 0.0, -1.0), half_angle: float = math.pi / 4) -> np.ndarray:
    """``n`` rotations whose tool z axis lies within ``half_angle`` of ``axis``.

    The z axes follow a Fibonacci spiral on the spherical cap (uniform in area: ``cos θ``
    evenly spaced in ``[cos half_angle, 1]``, the azimuth advancing by the golden angle); the
    spin about the tool axis advances by 2π/golden-ratio per sample.

    Parameters
    ----------
    n : int
    axis : array_like (3,)
        Direction of the cone's axis in the base frame (need not be unit length); the
        default points down.
    half_angle : float
        Radians, in (0, π].

    Returns
    -------
    ndarray (n, 3, 3)
    """
    from .checks import real_array, real_scalar

    n = _check_count(n, "the number of orientations")
    a = real_array(axis, "the cone axis", "a non-zero 3-vector")
    half_angle = real_scalar(half_angle, "the cone half-angle", "radians in (0, pi]")
    if a.shape != (3,) or not np.isfinite(a).all() or np.linalg.norm(a) < 1e-12:
        raise InvalidInputError(f"the cone axis must be a non-zero 3-vector, got {axis!r}")
    if not (0.0 < half_angle <= math.pi):
        raise InvalidInputError(f"the cone half-angle must be in (0, pi] radians, got {half_angle!r}")
    a = a / np.linalg.norm(a)
    s = np.arange(n, dtype=float) + 0.5
    cos_t = 1.0 - (1.0 - math.cos(half_angle)) * s / n
    sin_t = np.sqrt(np.maximum(0.0, 1.0 - cos_t**2))
    az = 2.0 * math.pi * s / _GOLDEN**2
    spin = 2.0 * math.pi * s / _GOLDEN
    # frame of the cone: e3 = axis, e1, e2 completing it
    helper = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(a, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(a, e1)
    z = (sin_t * np.cos(az))[:, None] * e1 + (sin_t * np.sin(az))[:, None] * e2 + cos_t[:, None] * a
    # x axis: a reference orthogonal to z, turned by the spin about z
    ref = np.where(np.abs(z @ e1)[:, None] < 0.9, e1, e2)
    x0 = ref - (ref * z).sum(1)[:, None] * z
    x0 /= np.linalg.norm(x0, axis=1)[:, None]
    y0 = np.cross(z, x0)
    x = np.cos(spin)[:, None] * x0 + np.sin(spin)[:, None] * y0
    y = np.cross(z, x)
    return np.ascontiguousarray(np.stack([x, y, z], axis=2))


@dataclasses.dataclass(frozen=True)
class VoxelGrid:
    """A regular grid of voxel centres.

    Voxel ``(i, j, k)`` has its centre at ``origin + voxel * (i, j, k)``; its flat index is
    ``(i * ny + j) * nz + k`` (x slowest).

    Attributes
    ----------
    origin : tuple of float
        Centre of voxel (0, 0, 0), metres.
    voxel : float
        Edge length, metres.
    shape : tuple of int
        Voxels along x, y, z.
    """

    origin: tuple
    voxel: float
    shape: tuple

    @classmethod
    def from_box(cls, box, voxel: float) -> "VoxelGrid":
        """The grid of ``voxel``-sized cells covering ``box`` ((2, 3), metres), centred on it."""
        from .checks import real_array

        b = real_array(box, "the region", "a (2, 3) box [lower, upper] in metres")
        if b.shape != (2, 3) or not np.isfinite(b).all() or (b[1] < b[0]).any():
            raise InvalidInputError(f"the region must be a (2, 3) box [lower, upper] with lower <= upper, got {box!r}")
        if not (isinstance(voxel, (int, float, np.floating)) and math.isfinite(voxel) and voxel > 0):
            raise InvalidInputError(f"the voxel size must be > 0 metres, got {voxel!r}")
        voxel = float(voxel)
        shape = np.maximum(1, np.ceil((b[1] - b[0]) / voxel - 1e-9)).astype(int)
        origin = 0.5 * (b[0] + b[1]) - 0.5 * (shape - 1) * voxel
        return cls(tuple(float(v) for v in origin), voxel, tuple(int(v) for v in shape))

    @property
    def size(self) -> int:
        """Number of voxels."""
        return int(np.prod(self.shape))

    def centres(self, ids=None) -> np.ndarray:
        """Centres (M, 3) of the voxels with flat indices ``ids`` (default: all), metres."""
        ids = np.arange(self.size) if ids is None else np.asarray(ids, dtype=np.int64)
        ijk = np.stack(np.unravel_index(ids, self.shape), axis=1).astype(float)
        return np.asarray(self.origin) + self.voxel * ijk

    def attrs(self) -> dict:
        """The grid as JSON-ready attributes."""
        return {"origin": list(self.origin), "voxel": self.voxel, "shape": list(self.shape)}


# ============================================================================ the map
@dataclasses.dataclass(frozen=True)
class CapabilityMap:
    """A capability map read from its Zarr store (see :func:`load_map`).

    Attributes
    ----------
    path : Path
        The store.
    grid : VoxelGrid
    orientations : ndarray (K, 3, 3)
    columns : tuple of str
        Names of the columns of ``stats``.
    stats : ndarray (V, S) float32
        One row per voxel (flat index); rows of chunks not yet computed are 0.
    done : ndarray (number of chunks,) of bool
        The chunks written and verified against their checksums.
    chunk : int
        Voxels per chunk.
    attrs : dict
        The store's attributes (robot, urdf_sha256, offsetik_version, tol, ...).
    computed_chunks : tuple of int
        Chunks computed by the :func:`capability_map` call that returned this map (empty
        from :func:`load_map`).
    repairs : tuple of str
        What the resuming :func:`capability_map` call found failing its checks in the store
        and what it did (chunk recomputed, done flag restored, attributes rewritten), one
        line each; empty from :func:`load_map`, which raises instead.
    """

    path: Path
    grid: VoxelGrid
    orientations: np.ndarray
    columns: tuple
    stats: np.ndarray
    done: np.ndarray
    chunk: int
    attrs: dict
    computed_chunks: tuple = dataclasses.field(default=(), compare=False)
    repairs: tuple = dataclasses.field(default=(), compare=False)

    @property
    def complete(self) -> bool:
        """True when every chunk is computed and verifies against its checksum."""
        return bool(self.done.all())

    @property
    def robot(self) -> str:
        """The robot's name."""
        return str(self.attrs["robot"])

    def column(self, name: str) -> np.ndarray:
        """One statistic (V,) as float64 (``"index"``, ``"reachable"``, ...)."""
        if name not in self.columns:
            raise InvalidInputError(f"the map has no column {name!r}; it has {', '.join(self.columns)}")
        return self.stats[:, self.columns.index(name)].astype(float)

    def volume(self, name: str = "index") -> np.ndarray:
        """One statistic on the grid, shape ``grid.shape`` (indexed ``[i, j, k]``)."""
        return self.column(name).reshape(self.grid.shape)

    def voxel_done(self) -> np.ndarray:
        """(V,) bool: the voxels whose chunk is computed."""
        return np.repeat(self.done, self.chunk)[: self.grid.size]

    def centres(self) -> np.ndarray:
        """Voxel centres (V, 3), metres."""
        return self.grid.centres()


def _urdf_text(arm) -> str:
    return Path(arm.urdf_path).read_text(encoding="utf-8")


def _rotations(orientations, cone) -> tuple[np.ndarray, dict]:
    if isinstance(orientations, (int, np.integer)) and not isinstance(orientations, bool):
        if cone is None:
            return so3_orientations(int(orientations)), {"method": "super-fibonacci", "n": int(orientations)}
        axis, half = cone
        R = cone_orientations(int(orientations), axis, half)
        return R, {"method": "cone", "n": int(orientations),
                   "axis": [float(v) for v in np.asarray(axis, float)], "half_angle": float(half)}
    if cone is not None:
        raise InvalidInputError("cone= needs orientations given as a count, not as rotations")
    from .checks import check_rotations, real_array

    R = real_array(orientations, "orientations", "a count or (K, 3, 3) rotations")
    if R.ndim != 3 or R.shape[1:] != (3, 3) or R.shape[0] < 1 or not np.isfinite(R).all():
        raise InvalidInputError(f"orientations must be a count or (K, 3, 3) rotations, got shape {np.shape(orientations)}")
    R = check_rotations(R, ORIENTATIONS, lambda i: f"orientations[{i}]")
    return np.ascontiguousarray(R), {"method": "given", "n": int(R.shape[0])}


def local_cluster(workers: int | None = None):
    """A ``distributed.LocalCluster`` for maps: ``workers`` single-threaded worker processes
    (default: one per core) on the loopback interface, the dashboard on a free port.

    Parameters
    ----------
    workers : int, optional

    Returns
    -------
    distributed.LocalCluster
        Close it (or use it as a context manager) when done.
    """
    from distributed import LocalCluster

    n = (os.cpu_count() or 1) if workers is None else _check_count(workers, "workers")
    return LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                        dashboard_address=":0")


def _open_client(client, workers):
    """(client, owned): the client to use and whether we started (and must close) it."""
    if client is None:
        from distributed import Client

        return Client(local_cluster(workers)), True
    if isinstance(client, str):
        from distributed import Client

        return Client(client), True
    return client, False


def _close(cl) -> None:
    """Close a client we opened, and its local cluster if we started one.

    The workers are stopped first, while the scheduler still answers: closing a
    ``LocalCluster`` stops the scheduler first, and a worker whose heartbeat is in flight
    then prints a "Failed to communicate with scheduler during heartbeat" traceback on
    stderr (dask/distributed#7105) after a run that went well.
    """
    cluster = getattr(cl, "cluster", None)
    if cluster is not None:
        try:
            cluster.scale(0)
            deadline = time.monotonic() + SHUTDOWN_WAIT
            while cl.scheduler_info().get("workers") and time.monotonic() < deadline:
                time.sleep(0.05)
        except Exception:  # noqa: BLE001 - closing below is what matters
            pass
    cl.close()
    if cluster is not None:
        cluster.close()


#: Attributes a store written before scenes existed lacks, and what they meant there.
_ATTR_DEFAULTS = {"scene_sha256": None, "collision_margin": 0.0, "locked": {}}


def _same_map(old: dict, new: dict) -> list:
    from .mapstore import DEFINING

    return [k for k in DEFINING if old.get(k, _ATTR_DEFAULTS.get(k)) != new.get(k)]


def capability_map(arm, region=None, voxel: float = 0.05, orientations=50, *, out,
                   cone=None, manipulability: bool = False, client=None, chunk: int | None = None,
                   workers: int | None = None, resume: bool = False, overwrite: bool = False,
                   scene=None, margin: float = 0.0, tol: float = 1e-10,
                   max_iter: int = 30, retries: int = 2, max_chunks: int | None = None,
                   progress=None, command: str | None = None) -> CapabilityMap:
    """Compute a reachability / capability map of ``arm`` into a Zarr store.

    Parameters
    ----------
    arm : Arm
    region : array_like (2, 3) or VoxelGrid, optional
        The box ``[lower, upper]`` (metres) to cover with voxels, or a ready grid.  Default:
        :func:`workspace_box` of the arm.
    voxel : float
        Voxel edge, metres (ignored when ``region`` is a :class:`VoxelGrid`).
    orientations : int or array_like (K, 3, 3)
        A count (:func:`so3_orientations`, or :func:`cone_orientations` with ``cone``) or the
        rotations themselves.
    out : str or Path
        The Zarr store (a directory) to write.
    cone : (axis, half_angle), optional
        Restrict the orientations to tool z axes within ``half_angle`` radians of ``axis``.
    manipulability : bool
        Also store the best ``|det J|`` per voxel (one Jacobian per solution: slower).
    client : distributed.Client, str or "serial", optional
        Where to compute: a client you made, a scheduler address (``"tcp://host:8786"``), or
        ``"serial"`` (this process, one chunk after the other, without Dask).  Default: a
        :func:`local_cluster` of ``workers`` processes, closed at the end.
    chunk : int, optional
        Voxels per chunk (one kernel call of ``chunk × K`` poses).  Default: about
        :data:`POSES_PER_CHUNK` poses per chunk, and at least :data:`MIN_CHUNKS` chunks.
    workers : int, optional
        Worker processes of the local cluster started when ``client`` is None (default: one
        per core).
    resume : bool
        Continue the map already in ``out``: only the chunks not yet written are computed.
        The store must hold the same map (arm and its locked joints, grid, orientations,
        scene, tolerance, chunk size).  Every chunk already written is verified against its
        checksum first; one that fails (deleted, truncated, edited) is recomputed, and the
        returned map's ``repairs`` says so.
    overwrite : bool
        Replace an existing store at ``out``.
    scene : Scene, optional
        Count only the solutions that collide neither with the arm itself nor with the
        scene's obstacles (an empty ``Scene()``: self-collisions only), as
        ``arm.ik_all(T, scene=scene)`` keeps them.  The scene goes to each worker once, with
        the arm; its content hash (:meth:`Scene.sha256 <offsetik.Scene.sha256>`) is stored
        as ``scene_sha256`` (None without a scene), and ``resume`` refuses a store made with
        another scene or margin.  The statistics (and the manipulability) are then those of
        the collision-free solutions.
    margin : float
        With ``scene``: closer than this (metres) counts as a collision (attribute
        ``collision_margin``).
    tol, max_iter :
        As for :meth:`Arm.ik_all <offsetik.model.Arm.ik_all>`.
    retries : int
        Times Dask re-runs a chunk that raised before giving up (a worker that dies does not
        count: its chunks are recomputed elsewhere, up to Dask's
        ``distributed.scheduler.allowed-failures``).
    max_chunks : int, optional
        Compute at most this many of the missing chunks, then return (the map is incomplete;
        continue it with ``resume=True``).
    progress : callable(done, total), optional
        Called with the chunks written so far and the chunks to compute.
    command : str, optional
        The command line that makes this map, without ``--out`` (``offsetik reach`` passes
        its own), recorded in the store (attribute ``command``): a
        :class:`~offsetik.errors.MapStoreError` names it, with ``--out STORE --resume``, as
        what recomputes a damaged chunk.

    Returns
    -------
    CapabilityMap
        The map as stored (``computed_chunks``: the chunks this call computed).

    Raises
    ------
    InvalidInputError
        Bad region, voxel, orientations or options; ``margin`` without ``scene``; ``out``
        exists without ``resume`` or ``overwrite``.
    MapMismatchError
        ``resume`` on a store of a different map (another arm, grid, orientation set, scene,
        margin, tolerance or chunk size); its ``differs`` names the attributes.
    MapChunkError
        A chunk failed (the message names its voxel range).
    MapStoreError
        ``resume`` on a store whose layout is damaged (an array or the group's metadata
        unreadable or edited): recompute it with ``overwrite=True``.
    MissingDependencyError
        Dask or Zarr is not installed.
    """
    from . import __version__, mapstore
    from .collision import check_margin
    from .scene import Scene
    from .solver import check_options

    da, zarr = _need_scale()
    check_options(tol, max_iter, "exact")
    margin = check_margin(margin)
    if scene is not None and not isinstance(scene, Scene):
        raise InvalidInputError(f"scene must be an offsetik.Scene, got {type(scene).__name__}")
    if scene is None and margin != 0.0:
        raise InvalidInputError(f"margin={margin} is a collision margin: it needs scene= "
                                "(an empty Scene() checks self-collisions only)")
    retries = int(retries)
    if retries < 0:
        raise InvalidInputError(f"retries must be >= 0, got {retries}")
    if max_chunks is not None:
        max_chunks = _check_count(max_chunks, "max_chunks")
    if workers is not None and client is not None:
        raise InvalidInputError("workers= sizes the local cluster started when client is None; "
                                "it cannot be used with a client or scheduler address")
    grid = region if isinstance(region, VoxelGrid) else \
        VoxelGrid.from_box(workspace_box(arm) if region is None else region, voxel)
    R, orient_attrs = _rotations(orientations, cone)
    K = R.shape[0]
    if chunk is None:
        chunk = max(-(-MIN_POSES_PER_CHUNK // K), min(POSES_PER_CHUNK // K, -(-grid.size // MIN_CHUNKS)))
    else:
        chunk = _check_count(chunk, "chunk")
    chunk = min(chunk, grid.size)
    columns = mapjobs.columns(bool(manipulability))
    urdf = _urdf_text(arm)
    urdf_sha = hashlib.sha256(urdf.encode("utf-8")).hexdigest()
    rot_sha = hashlib.sha256(R.tobytes()).hexdigest()
    attrs = {
        "format": FORMAT, "robot": arm.name, "tip": arm.tip, "base": arm.base,
        "urdf_sha256": urdf_sha, "offsetik_version": __version__, "grid": grid.attrs(),
        "orientation_set": orient_attrs, "orientations_sha256": rot_sha, "tol": float(tol),
        "max_iter": int(max_iter), "chunk": int(chunk), "columns": list(columns),
        "voxels": grid.size, "manipulability": bool(manipulability),
        "scene_sha256": None if scene is None else scene.sha256(),
        "scene_obstacles": None if scene is None else [o.name for o in scene],
        "collision_margin": float(margin),
        # joints the arm was loaded with locked (name: radians); the workers lock them too
        "locked": {k: float(v) for k, v in sorted(getattr(arm, "locked_values", {}).items())},
    }
    if command is not None:
        attrs["command"] = str(command)
    path = Path(out)
    exists = path.exists()
    repairs: list = []
    if exists and resume:
        root, done, repairs = mapstore.reopen(zarr, path, attrs, grid.size, R, chunk, len(columns),
                                              _same_map)
    elif exists and not overwrite:
        raise InvalidInputError(f"{path} exists: pass resume=True (--resume) to continue that map, "
                                "overwrite=True to replace it, or choose another path")
    else:
        root = mapstore.create(zarr, path, attrs, grid.size, R, chunk, len(columns))
        done = np.zeros(-(-grid.size // chunk), dtype=bool)
    todo = [int(i) for i in np.nonzero(~done)[0]]
    if max_chunks is not None:
        todo = todo[:max_chunks]
    if todo:
        _compute(da, root, todo, grid, chunk, R, urdf, arm, attrs, rot_sha, tol, max_iter,
                 bool(manipulability), client, workers, retries, progress, scene, margin)
    return dataclasses.replace(load_map(path), computed_chunks=tuple(todo), repairs=tuple(repairs))


def _compute(da, root, todo, grid, chunk, R, urdf, arm, attrs, rot_sha, tol, max_iter, manip,
             client, workers, retries, progress, scene, margin):
    """Run the missing chunks on Dask and write each into the store as it arrives."""
    from .mapstore import inputs_digest, sealed, write_chunk
    from .urdf import package_roots

    srdf = None if arm.srdf_path is None else Path(arm.srdf_path).read_text(encoding="utf-8")
    key = hashlib.sha256("\0".join([attrs["urdf_sha256"], arm.tip, str(arm.base), rot_sha,
                                    str(attrs["scene_sha256"]), repr(float(margin)), str(srdf),
                                    repr(sorted(attrs["locked"].items()))])
                         .encode()).hexdigest()
    # what a worker needs, sent once (the plugin): the arm, the orientations, the scene (a
    # small picklable description: obstacles, sizes, poses; meshes by path)
    payload = {"urdf": urdf, "tip": arm.tip, "base": arm.base, "rotations": R,
               "urdf_path": str(arm.urdf_path), "srdf": srdf,
               "package_dirs": [str(d) for d in package_roots(arm.urdf_path, arm.package_dirs)],
               "scene": scene, "margin": float(margin), "locked": dict(attrs["locked"])}
    ids = da.arange(grid.size, chunks=chunk, dtype=np.int64)
    sel = ids.blocks[todo]
    ncol = len(mapjobs.columns(manip))
    stats = sel.map_blocks(mapjobs.block_stats, key=key, grid=grid, tol=float(tol), max_iter=int(max_iter),
                           manipulability=manip, new_axis=1, chunks=(sel.chunks[0], (ncol,)),
                           dtype=np.float32, meta=np.zeros((0, ncol), np.float32))
    inputs = inputs_digest(sealed(attrs))
    total = len(todo)

    def write(j, block):
        c = todo[j]
        write_chunk(root, c, c * chunk, block, inputs)

    if progress is not None:
        progress(0, total)
    if isinstance(client, str) and client == "serial":
        # the reference run: the same block function, called in this process without Dask
        mapjobs.register(key, payload)
        for j, c in enumerate(todo):
            a = c * chunk
            ids_j = np.arange(a, min(a + chunk, grid.size), dtype=np.int64)
            write(j, mapjobs.block_stats(ids_j, key=key, grid=grid, tol=float(tol), max_iter=int(max_iter),
                                  manipulability=manip))
            if progress is not None:
                progress(j + 1, total)
        return
    from distributed import as_completed, futures_of

    cl, owned = _open_client(client, workers)
    futures = []
    try:
        from ._dask_plugin import ArmPlugin

        cl.register_plugin(ArmPlugin(key, payload))
        futures = futures_of(cl.persist(stats, retries=retries))
        index = {f.key: f.key[1] for f in futures}  # block keys are (name, j, 0)
        n = 0
        for fut, block in as_completed(futures, with_results=True):
            write(index[fut.key], block)
            n += 1
            if progress is not None:
                progress(n, total)
    finally:
        pending = [f for f in futures if not f.done()]
        if pending:  # a chunk failed (or Ctrl-C): do not leave the others running
            cl.cancel(pending)
        if owned:
            if futures:  # release the results held on the workers before they stop
                cl.cancel(futures)
            _close(cl)


def load_map(path) -> CapabilityMap:
    """Read a capability map store written by :func:`capability_map`.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    CapabilityMap

    Raises
    ------
    InvalidInputError
        ``path`` is not a capability map store.
    MapStoreError
        The store fails its checks: a chunk marked done whose statistics do not match its
        checksum (deleted, truncated or edited), edited attributes or orientations, an array
        of the wrong shape or whose metadata cannot be read.  The message names the chunk
        (and its voxel range) or the array, and the command that recomputes it.
    """
    from . import mapstore

    _, zarr = _need_scale()
    p = Path(path)
    if not p.exists():
        raise InvalidInputError(f"no capability map at {p}")
    attrs, R, stats, done = mapstore.read(zarr, p)
    g = attrs["grid"]
    grid = VoxelGrid(tuple(float(v) for v in g["origin"]), float(g["voxel"]), tuple(int(v) for v in g["shape"]))
    return CapabilityMap(path=p, grid=grid, orientations=R, columns=tuple(attrs["columns"]),
                         stats=stats, done=done, chunk=int(attrs["chunk"]), attrs=attrs)


def plot_slice(cmap: CapabilityMap, path, *, z: float = 0.0, column: str = "index") -> Path:
    """Save a PNG of one horizontal slice of a map (matplotlib), for reports.

    The slice is the layer of voxels whose centre height is nearest ``z``; each voxel is a
    square coloured by ``column`` (the reachability index by default, on 0 … 1), voxels of
    chunks not yet computed are grey, and a colour bar gives the scale.

    Parameters
    ----------
    cmap : CapabilityMap
    path : str or Path
        The PNG to write.
    z : float
        Height of the slice in the base frame, metres.
    column : str
        The statistic to plot.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    MissingDependencyError
        matplotlib is not installed.
    """
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as exc:
        raise MissingDependencyError('the slice plot needs matplotlib: pip install "offsetik[plots]"') from exc
    g = cmap.grid
    k = int(np.clip(round((z - g.origin[2]) / g.voxel), 0, g.shape[2] - 1))
    vol = cmap.volume(column)[:, :, k]
    known = cmap.voxel_done().reshape(g.shape)[:, :, k]
    data = np.ma.masked_array(vol, mask=~known)
    h = 0.5 * g.voxel
    x0, y0 = g.origin[0] - h, g.origin[1] - h
    extent = (x0, x0 + g.shape[0] * g.voxel, y0, y0 + g.shape[1] * g.voxel)
    fig = Figure(figsize=(6.0, 5.0), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    colours = __import__("matplotlib").colormaps["viridis"].with_extremes(bad="0.75")
    vmax = 1.0 if column == "index" else max(float(vol.max()), 1e-12)
    im = ax.imshow(data.T, origin="lower", extent=extent, cmap=colours, vmin=0.0, vmax=vmax,
                   interpolation="nearest")
    fig.colorbar(im, ax=ax, label="reachability index" if column == "index" else column)
    zc = g.origin[2] + k * g.voxel
    K = cmap.orientations.shape[0]
    ax.set_title(f"{cmap.robot}: {column} at z = {zc:.3f} m ({K} orientations)")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    out = Path(path)
    fig.savefig(out)
    return out
