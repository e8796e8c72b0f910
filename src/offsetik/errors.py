"""The exception hierarchy of offsetik.

Every error the library raises on purpose derives from :class:`OffsetIKError`, so
``except offsetik.OffsetIKError`` catches them all.  Errors about bad arguments also
derive from :class:`ValueError`, errors about files from :class:`OSError` where that
fits, so code written against the standard exceptions keeps working.

Each message says what is wrong and, where there is one, what to do about it.
"""

from __future__ import annotations

__all__ = [
    "ChainError",
    "DescriptionError",
    "InvalidInputError",
    "LinkNotFoundError",
    "MapChunkError",
    "MapMismatchError",
    "MapStoreError",
    "MissingDependencyError",
    "OffsetIKError",
    "OutputFileError",
    "PoseFileError",
    "RobotNotFoundError",
    "SceneError",
    "TimingError",
    "URDFParseError",
    "UnknownOptionError",
    "UnsupportedGeometryError",
    "UnsupportedJointError",
    "ViewerError",
]


class OffsetIKError(Exception):
    """Root of every exception raised by offsetik."""


class DescriptionError(OffsetIKError, ValueError):
    """A robot description (a DH/MDH table file) is malformed."""


class URDFParseError(OffsetIKError, ValueError):
    """A URDF file or string could not be read or parsed."""


class RobotNotFoundError(OffsetIKError, LookupError):
    """A bundled robot name is unknown, or its files are not where they should be."""


class LinkNotFoundError(OffsetIKError, LookupError):
    """A link named as ``tip`` or ``base`` does not exist in the URDF.

    Attributes
    ----------
    link : str
        The name that was asked for.
    available : tuple of str
        The link names the URDF does have.
    """

    def __init__(self, message: str, link: str = "", available: tuple[str, ...] = ()):
        super().__init__(message)
        self.link = link
        self.available = tuple(available)


class ChainError(OffsetIKError, ValueError):
    """The chain from ``base`` to ``tip`` is not a 6-revolute-joint serial chain."""


class UnsupportedJointError(ChainError):
    """The chain contains a joint type the solver cannot use (e.g. prismatic)."""


class InvalidInputError(OffsetIKError, ValueError):
    """An argument (a joint vector, a pose, an option) has the wrong shape, type or value."""


class UnknownOptionError(InvalidInputError, TypeError):
    """A keyword option that the function does not take (a typo, or an option of another call).

    Attributes
    ----------
    option : str
        The name that was given.
    valid : tuple of str
        The options the function does take.
    """

    def __init__(self, message: str, option: str = "", valid: tuple[str, ...] = ()):
        super().__init__(message)
        self.option = option
        self.valid = tuple(valid)


class UnsupportedGeometryError(OffsetIKError, ValueError):
    """The arm's kinematic structure is outside what an analytic step can solve.

    The message names the structure that was found and the one that is needed.
    """


class PoseFileError(OffsetIKError, ValueError):
    """A pose file (CSV, ``.npy`` or JSON) is missing, malformed or holds invalid poses.

    The message names the file, the line or entry at fault and what was expected.
    """


class SceneError(InvalidInputError):
    """A scene (obstacles, or a scene file) is malformed.

    Attributes
    ----------
    key : str
        The offending key (``"table.box"``, ``"post.pose"``, ``"path"``).
    value : object
        Its value as given.
    path : Path or None
        The scene file, when the scene was read from one.
    """

    def __init__(self, message: str, key: str = "", value=None, path=None):
        super().__init__(message)
        self.key = key
        self.value = value
        self.path = path


class MissingDependencyError(OffsetIKError, ImportError):
    """An optional dependency (meshcat, for the viewer) is not installed; the message says what to install."""


class ViewerError(OffsetIKError, RuntimeError):
    """The meshcat viewer's server did not start, or does not answer."""


class KernelError(OffsetIKError, RuntimeError):
    """The compiled kernel refused its input or failed (a bug in offsetik: please report it)."""


class MapChunkError(OffsetIKError, RuntimeError):
    """A chunk of a capability map (:mod:`offsetik.reach`) failed; the message names its voxel range."""


class OutputFileError(OffsetIKError, OSError):
    """An output file cannot be written (missing or read-only folder, a directory or the
    input in the way); the message names the path and what to do."""


class MapMismatchError(InvalidInputError):
    """``resume`` was asked of a capability map store that holds a different map (another
    arm, grid, orientation set, scene, margin, tolerance or chunk size).

    Attributes
    ----------
    differs : tuple of str
        The store attributes that differ (``"scene_sha256"``, ``"grid"``, ...).
    """

    def __init__(self, message: str, differs=()):
        super().__init__(message)
        self.differs = tuple(differs)


class MapStoreError(OffsetIKError, OSError):
    """A store of computed results fails its integrity check: a capability map's Zarr store
    (:mod:`offsetik.reach`) or the ``OUT.parts/`` folder of ``offsetik batch`` holds a chunk,
    an array or an attribute that was deleted, truncated or edited after it was written.

    The message names the store, the chunk (its voxel or pose range) or the array at fault,
    and the command that recomputes it.

    Attributes
    ----------
    path : Path or None
        The store.
    chunks : tuple of int
        The chunks that fail (empty when the fault is in the store's metadata).
    command : str
        What to run to recompute them (``offsetik reach ... --resume``, or ``--overwrite``
        when the store's layout itself is damaged).
    """

    def __init__(self, message: str, path=None, chunks=(), command: str = ""):
        super().__init__(message)
        self.path = path
        self.chunks = tuple(int(c) for c in chunks)
        self.command = command


class TimingError(InvalidInputError):
    """A path cannot be timed (:meth:`offsetik.TrajectoryResult.timed`): a point was not
    solved, the path changes branch (restarts) at a point, its solutions fold near a
    singularity so that no joint spline stays on the Cartesian path (``TIMING_REFUSE_TOL``),
    or a limit is malformed.

    Attributes
    ----------
    point : int or None
        Index of the path point at fault, when there is one.
    """

    def __init__(self, message: str, point: int | None = None):
        super().__init__(message)
        self.point = point
