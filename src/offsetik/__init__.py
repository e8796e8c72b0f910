"""offsetik: inverse kinematics for 6-DOF arms with offset wrists.

The public API, re-exported here::

    import offsetik
    arm = offsetik.load("hsr_br606")          # or offsetik.Arm.from_urdf("my_arm.urdf")
    T = arm.fk(q)                              # (4, 4) pose of the tip, metres
    r = arm.ik(T)                              # IKResult; arm.ik_all(T) for every solution
    traj = arm.track(offsetik.paths.line(T0, T1, 100))

Importing offsetik loads NumPy only; Pinocchio is imported when an arm is loaded, meshcat
when a viewer starts.
"""

from __future__ import annotations

from . import paths
from .bundled import bundled_robots, load
from .collision import Collision, CollisionGeometryWarning, Scene
from .description import DHRow, DHTable, load_dh_table
from .errors import (
    ChainError,
    DescriptionError,
    InvalidInputError,
    LinkNotFoundError,
    MapChunkError,
    MapMismatchError,
    MapStoreError,
    MissingDependencyError,
    OffsetIKError,
    OutputFileError,
    PoseFileError,
    RobotNotFoundError,
    SceneError,
    TimingError,
    URDFParseError,
    UnknownOptionError,
    UnsupportedGeometryError,
    UnsupportedJointError,
    ViewerError,
)
from .model import Arm, JointInfo
from .paths import PoseNormalizationWarning, load_poses, save_poses
from .results import IKResult, Reason
from .solver import OrthonormalizationWarning, ReferenceWarning
from .timed import TimedTrajectory
from .trajectory import TrajectoryResult
from .viewer import MeshNotFoundWarning, Viewer, view_trajectory
from .wrist import SolverClass, WristGeometry

__version__ = "0.1.0"

__all__ = [
    "Arm",
    "ChainError",
    "Collision",
    "CollisionGeometryWarning",
    "DHRow",
    "DHTable",
    "DescriptionError",
    "IKResult",
    "InvalidInputError",
    "JointInfo",
    "LinkNotFoundError",
    "MapChunkError",
    "MapMismatchError",
    "MapStoreError",
    "MeshNotFoundWarning",
    "MissingDependencyError",
    "OffsetIKError",
    "OrthonormalizationWarning",
    "OutputFileError",
    "PoseFileError",
    "PoseNormalizationWarning",
    "Reason",
    "ReferenceWarning",
    "RobotNotFoundError",
    "Scene",
    "SceneError",
    "SolverClass",
    "TimedTrajectory",
    "TimingError",
    "TrajectoryResult",
    "URDFParseError",
    "UnknownOptionError",
    "UnsupportedGeometryError",
    "UnsupportedJointError",
    "Viewer",
    "ViewerError",
    "WristGeometry",
    "bundled_robots",
    "load",
    "load_dh_table",
    "load_poses",
    "paths",
    "save_poses",
    "view_trajectory",
]
