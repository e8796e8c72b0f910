"""Paden–Kahan style geometric subproblems on plain Python floats.

The analytic steps of the solver are built from three questions about rotating a vector
about an axis (unit vectors ``w``; all functions are pure, allocation-light and work on
3-tuples so that the per-pose path avoids NumPy's per-call overhead):

* :func:`rotate_onto` — the angle that turns ``u`` onto ``v`` about ``w`` (subproblem 1);
* :func:`angles_for_dot` — the angles that make ``R(w, θ) u · v = δ`` (subproblem 4,
  "rotate a vector so that its projection on another takes a given value");
* :func:`angles_for_distance` — the angles that put a rotated point at a given distance
  from another axis (subproblem 3), expressed through :func:`angles_for_dot`.

Each returns the solutions together with how far the target is from being attainable
(0 when it is), so callers can both detect "out of reach" and still produce the nearest
configuration.
"""

from __future__ import annotations

import math

__all__ = [
    "angles_for_distance",
    "angles_for_dot",
    "cross",
    "dot",
    "rot",
    "rotate_onto",
]

Vec = tuple  # a 3-tuple of floats
_EPS = 1e-12


def dot(a: Vec, b: Vec) -> float:
    """Dot product of two 3-vectors."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a: Vec, b: Vec) -> Vec:
    """Cross product of two 3-vectors."""
    return (
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    )


def sub(a: Vec, b: Vec) -> Vec:
    """a − b."""
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def add(a: Vec, b: Vec) -> Vec:
    """a + b."""
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def scale(a: Vec, s: float) -> Vec:
    """s·a."""
    return (a[0] * s, a[1] * s, a[2] * s)


def perp(a: Vec, w: Vec) -> Vec:
    """Component of ``a`` perpendicular to the unit vector ``w``."""
    k = dot(a, w)
    return (a[0] - k * w[0], a[1] - k * w[1], a[2] - k * w[2])


def rot(w: Vec, theta: float) -> tuple:
    """Rotation matrix about unit axis ``w`` by ``theta`` as a row-major 9-tuple."""
    c = math.cos(theta)
    s = math.sin(theta)
    v = 1.0 - c
    x, y, z = w
    return (
        c + x * x * v, x * y * v - z * s, x * z * v + y * s,
        x * y * v + z * s, c + y * y * v, y * z * v - x * s,
        x * z * v - y * s, y * z * v + x * s, c + z * z * v,
    )


def matmul(A: tuple, B: tuple) -> tuple:
    """Product of two row-major 3×3 matrices (9-tuples)."""
    a0, a1, a2, a3, a4, a5, a6, a7, a8 = A
    b0, b1, b2, b3, b4, b5, b6, b7, b8 = B
    return (
        a0 * b0 + a1 * b3 + a2 * b6, a0 * b1 + a1 * b4 + a2 * b7, a0 * b2 + a1 * b5 + a2 * b8,
        a3 * b0 + a4 * b3 + a5 * b6, a3 * b1 + a4 * b4 + a5 * b7, a3 * b2 + a4 * b5 + a5 * b8,
        a6 * b0 + a7 * b3 + a8 * b6, a6 * b1 + a7 * b4 + a8 * b7, a6 * b2 + a7 * b5 + a8 * b8,
    )


def matTmul(A: tuple, B: tuple) -> tuple:
    """Aᵀ·B for row-major 3×3 matrices."""
    a0, a1, a2, a3, a4, a5, a6, a7, a8 = A
    b0, b1, b2, b3, b4, b5, b6, b7, b8 = B
    return (
        a0 * b0 + a3 * b3 + a6 * b6, a0 * b1 + a3 * b4 + a6 * b7, a0 * b2 + a3 * b5 + a6 * b8,
        a1 * b0 + a4 * b3 + a7 * b6, a1 * b1 + a4 * b4 + a7 * b7, a1 * b2 + a4 * b5 + a7 * b8,
        a2 * b0 + a5 * b3 + a8 * b6, a2 * b1 + a5 * b4 + a8 * b7, a2 * b2 + a5 * b5 + a8 * b8,
    )


def matvec(A: tuple, v: Vec) -> Vec:
    """A·v for a row-major 3×3 matrix."""
    return (
        A[0] * v[0] + A[1] * v[1] + A[2] * v[2],
        A[3] * v[0] + A[4] * v[1] + A[5] * v[2],
        A[6] * v[0] + A[7] * v[1] + A[8] * v[2],
    )


def matTvec(A: tuple, v: Vec) -> Vec:
    """Aᵀ·v for a row-major 3×3 matrix."""
    return (
        A[0] * v[0] + A[3] * v[1] + A[6] * v[2],
        A[1] * v[0] + A[4] * v[1] + A[7] * v[2],
        A[2] * v[0] + A[5] * v[1] + A[8] * v[2],
    )


def rotate_onto(w: Vec, u: Vec, v: Vec) -> tuple[float, float]:
    """Subproblem 1: the angle θ about ``w`` that turns ``u`` towards ``v``.

    Only the components perpendicular to ``w`` matter.

    Returns
    -------
    theta : float
        The angle in (−π, π].
    size : float
        ``|u⊥|·|v⊥|``; near 0 the angle is undetermined (``u`` or ``v`` lies on the axis)
        and ``theta`` is 0.
    """
    wx, wy, wz = w
    ux, uy, uz = u
    vx, vy, vz = v
    # with u⊥ = u − (w·u) w: w·(u⊥ × v⊥) = w·(u × v) and u⊥·v⊥ = u·v − (w·u)(w·v)
    s = wx * (uy * vz - uz * vy) + wy * (uz * vx - ux * vz) + wz * (ux * vy - uy * vx)
    c = ux * vx + uy * vy + uz * vz - (wx * ux + wy * uy + wz * uz) * (wx * vx + wy * vy + wz * vz)
    size = math.hypot(s, c)
    if size < _EPS:
        return 0.0, size
    return math.atan2(s, c), size


def angles_for_dot(w: Vec, u: Vec, v: Vec, delta: float) -> tuple[float, float, float]:
    """Subproblem 4: angles θ about ``w`` with ``(R(w, θ) u) · v = δ``.

    Returns
    -------
    theta_a, theta_b : float
        The two solutions (equal when the target is at the edge of the attainable range,
        or when the equation does not depend on θ).
    excess : float
        How far ``δ`` lies outside the attainable range ``[a − r, a + r]`` (0 when it is
        inside).  When it is outside, both angles are those of the nearest attainable value.
    """
    wx, wy, wz = w
    ux, uy, uz = u
    vx, vy, vz = v
    wu = wx * ux + wy * uy + wz * uz
    wv = wx * vx + wy * vy + wz * vz
    a = wu * wv
    A = ux * vx + uy * vy + uz * vz - a  # u⊥·v
    B = (wy * uz - wz * uy) * vx + (wz * ux - wx * uz) * vy + (wx * uy - wy * ux) * vz
    r = math.hypot(A, B)
    phi = math.atan2(B, A)
    rhs = delta - a
    if r < _EPS:
        return phi, phi, abs(rhs)
    x = rhs / r
    excess = 0.0
    if x > 1.0:
        excess = rhs - r
        x = 1.0
    elif x < -1.0:
        excess = -r - rhs
        x = -1.0
    g = math.acos(x)
    return phi + g, phi - g, excess


def angles_for_distance(w: Vec, x: Vec, y: Vec, distance: float) -> tuple[float, float, float]:
    """Subproblem 3 in the plane ⊥ ``w``: θ such that ``|y + R(w, θ) x| = distance``.

    Parameters
    ----------
    w : unit axis of the rotation.
    x : the rotated vector (from the rotation axis to the moving point, ⊥ ``w``).
    y : the fixed vector (from the reference axis to the rotation axis, ⊥ ``w``).
    distance : the wanted distance from the reference axis.

    Returns
    -------
    theta_a, theta_b, excess : as :func:`angles_for_dot`, with ``excess`` in units of
        squared distance divided by 2 (the caller converts it).
    """
    delta = 0.5 * (distance * distance - dot(x, x) - dot(y, y))
    return angles_for_dot(w, x, y, delta)


def wrap(theta: float) -> float:
    """Angle wrapped into (−π, π]."""
    t = math.fmod(theta + math.pi, 2.0 * math.pi)
    if t <= 0.0:
        t += 2.0 * math.pi
    return t - math.pi
