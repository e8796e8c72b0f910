"""The Dask worker plugin of :mod:`offsetik.reach` (imported only when a map runs on Dask).

It reads :mod:`offsetik.mapjobs` (the per-process side of a map), not :mod:`offsetik.reach`,
which imports it: no cycle."""

from __future__ import annotations

from distributed.diagnostics.plugin import WorkerPlugin

from . import mapjobs


class ArmPlugin(WorkerPlugin):
    """Gives each worker a map's arm (URDF text, tip, base) and orientations, and loads the arm
    once in that worker process; the map's tasks then carry only their voxel numbers.

    Parameters
    ----------
    key : str
        The map job's key (a SHA-256 of the URDF, tip, base and orientations).
    payload : dict
        ``urdf`` (text), ``tip``, ``base`` and ``rotations`` (K, 3, 3).
    """

    def __init__(self, key: str, payload: dict):
        self.key = key
        self.payload = payload
        # same job, same name: registering it again (a resumed map) replaces nothing new
        self.name = f"offsetik-map-{key[:16]}"

    def setup(self, worker) -> None:
        """Register the job and load the arm in this worker process."""
        mapjobs.register(self.key, self.payload)
        mapjobs.job(self.key)
