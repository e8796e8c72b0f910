"""Colours, sizes and small transforms shared by what the viewer draws."""

from __future__ import annotations

import numpy as np

#: Root of everything offsetik draws, under meshcat's ``/meshcat``.
ROOT = "offsetik"

_ARM_RGBA = (1.0, 0.45, 0.0, 1.0)  # orange: skeleton segments (same as the HSR's rods)
_JOINT_RGBA = (0.25, 0.25, 0.28, 1.0)  # dark grey: skeleton joints
_PLANNED_COLOR = 0xFFD400  # yellow line: the target path
_ACHIEVED_RGB = (0.0, 0.78, 0.33)  # green points: tool positions reached
_FAILED_RGB = (0.9, 0.1, 0.15)  # red points: samples that failed
_AXIS_RGB = ((0.9, 0.1, 0.1), (0.1, 0.75, 0.1), (0.1, 0.25, 0.95))
_OBSTACLE_COLOR = 0x8899AA  # blue-grey: scene obstacles
_COLLIDING_RGBA = (0.9, 0.1, 0.15, 1.0)  # red: a solution that collides
_CAMERA_DIRECTION = np.array([1.04, 0.75, 0.43])  # from the target towards the camera: three-quarter view
#: The default camera's distance from the arm's workspace centre, in radii of the ball the tool
#: reaches (meshcat's camera sees 75° vertically: from 1.15 radii the ball spans about the page's height).
FRAME_DISTANCE = 1.15
#: Configurations (drawn within the limits, fixed seed) whose tool positions bound that ball.
FRAME_SAMPLES = 256


def _translation(x, y, z) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T



def _hex(rgb) -> int:
    r, g, b = (int(round(255 * float(c))) for c in rgb[:3])
    return (r << 16) | (g << 8) | b




def _rotation_z_to(d: np.ndarray) -> np.ndarray:
    """A rotation whose z axis is the unit vector ``d``."""
    z = d / np.linalg.norm(d)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])
