"""Robots that come with offsetik, loaded by name.

``hsr_br606`` is generated from its MDH table and shipped in ``robots/`` (inside the
wheel as ``offsetik/robots``).  ``ur3``, ``ur5`` and ``ur10`` are read from the
``example-robot-data`` package, whose data directory is found through
:mod:`importlib.metadata` (its PyPI wheel installs data but no Python loader).
"""

from __future__ import annotations

import importlib.metadata
from pathlib import Path
from typing import TYPE_CHECKING

from .caller import did_you_mean, keyword_options
from .errors import RobotNotFoundError

if TYPE_CHECKING:
    from .model import Arm

__all__ = ["bundled_robots", "load", "resolve_robot", "robots_dir"]

#: name -> (source, relative path, tip link)
_ROBOTS = {
    "hsr_br606": ("offsetik", "hsr_br606.urdf", "tool0"),
    "ur3": ("example-robot-data", "robots/ur_description/urdf/ur3_robot.urdf", "tool0"),
    "ur5": ("example-robot-data", "robots/ur_description/urdf/ur5_robot.urdf", "tool0"),
    "ur10": ("example-robot-data", "robots/ur_description/urdf/ur10_robot.urdf", "tool0"),
}


def bundled_robots() -> tuple[str, ...]:
    """Names accepted by :func:`load`, sorted."""
    return tuple(sorted(_ROBOTS))


def robots_dir() -> Path:
    """Folder holding offsetik's own robot files (URDF and their DH tables).

    In a wheel install this is ``offsetik/robots`` inside the package; in a source
    checkout (editable install) it is the repository's top-level ``robots/``.
    """
    here = Path(__file__).resolve().parent
    packaged = here / "robots"
    if packaged.is_dir():
        return packaged
    source = here.parents[1] / "robots"
    if source.is_dir():
        return source
    raise RobotNotFoundError(
        f"offsetik's robots folder is missing (looked in {packaged} and {source}); "
        "reinstall offsetik"
    )


def example_robot_data_dir() -> Path:
    """The ``share/example-robot-data`` folder of the installed example-robot-data package."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as exc:
        raise RobotNotFoundError(
            "example-robot-data is not installed: pip install example-robot-data"
        ) from exc
    for f in dist.files or ():
        parts = Path(str(f)).parts
        if "example-robot-data" in parts and parts[-1].endswith(".urdf"):
            idx = parts.index("example-robot-data")
            return Path(dist.locate_file(Path(*parts[: idx + 1]))).resolve()
    raise RobotNotFoundError("example-robot-data is installed but ships no URDF files")


def resolve_robot(name: str) -> tuple[Path, str, list[str]]:
    """URDF path, default tip link and mesh package folders of a bundled robot.

    Raises
    ------
    RobotNotFoundError
        If ``name`` is not a bundled robot (the message lists the valid names).
    """
    key = name.lower().replace("-", "_")
    if key not in _ROBOTS:
        raise RobotNotFoundError(
            f"no bundled robot {name!r}{did_you_mean(key, bundled_robots())}; choose one of "
            f"{', '.join(bundled_robots())} or give a URDF path (a file that exists, or a name "
            "ending in .urdf)"
        )
    source, rel, tip = _ROBOTS[key]
    if source == "offsetik":
        return robots_dir() / rel, tip, [str(robots_dir())]
    share = example_robot_data_dir()
    path = share / rel
    if not path.exists():
        raise RobotNotFoundError(f"{path} is missing from example-robot-data")
    # package://example-robot-data/... resolves against the folder that holds it
    return path, tip, [str(share.parent)]


def bundled_srdf(name: str) -> Path | None:
    """The SRDF (disabled self-collision pairs) shipped for a bundled robot, if any."""
    path, _, _ = resolve_robot(name)
    srdf = path.parent.parent / "srdf" / path.name.replace("_robot.urdf", ".srdf")
    return srdf if srdf.is_file() else None


@keyword_options
def load(name: str, tip: str | None = None, base: str | None = None, locked: dict | None = None,
         package_dirs: list[str] | None = None) -> Arm:
    """Load a bundled robot, or any URDF file, as an :class:`~offsetik.Arm`.

    Parameters
    ----------
    name : str
        A bundled name (``hsr_br606``, ``ur3``, ``ur5``, ``ur10``) or a path to a URDF file.
    tip, base : str, optional
        Override the chain's end links (default: a bundled robot's ``tool0``; for a URDF
        path, the end of the serial chain; the base is the root link).
    locked : dict of str to float, optional
        Chain joints fixed at a value (radians), as for :meth:`offsetik.Arm.from_urdf`.
    package_dirs : list of str, optional
        Folders holding the packages of ``package://NAME/...`` meshes, searched before
        ``ROS_PACKAGE_PATH`` (see :meth:`offsetik.Arm.from_urdf`); a bundled robot's own
        folder is always searched.

    Returns
    -------
    Arm
    """
    from .model import Arm

    p = Path(name)
    if p.suffix.lower() == ".urdf" or p.exists():
        return Arm.from_urdf(p, tip=tip, base=base, locked=locked, package_dirs=package_dirs)
    path, default_tip, pkg = resolve_robot(name)
    return Arm.from_urdf(path, tip=default_tip if tip is None else tip, base=base,
                         package_dirs=[*(package_dirs or ()), *pkg], locked=locked,
                         srdf=bundled_srdf(name))
