"""offsetik: inverse kinematics for 6-DOF arms with offset wrists.

The public API, re-exported here::

    import offsetik
    arm = offsetik.load("hsr_br606")          # or offsetik.Arm.from_urdf("my_arm.urdf")
    T = arm.fk(q)                              # (4, 4) pose of the tip, metres
    J = arm.jacobian(q)                        # (6, 6) geometric Jacobian, linear part first
"""

from __future__ import annotations

from .bundled import bundled_robots, load
from .description import DHRow, DHTable, load_dh_table
from .errors import (
    ChainError,
    DescriptionError,
    InvalidInputError,
    LinkNotFoundError,
    OffsetIKError,
    RobotNotFoundError,
    URDFParseError,
    UnsupportedGeometryError,
    UnsupportedJointError,
)
from .model import Arm, JointInfo

__version__ = "0.1.0"

__all__ = sorted(
    [
        "Arm",
        "ChainError",
        "DHRow",
        "DHTable",
        "DescriptionError",
        "InvalidInputError",
        "JointInfo",
        "LinkNotFoundError",
        "OffsetIKError",
        "RobotNotFoundError",
        "URDFParseError",
        "UnsupportedGeometryError",
        "UnsupportedJointError",
        "bundled_robots",
        "load",
        "load_dh_table",
    ]
)
