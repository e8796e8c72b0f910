"""Wrist geometry read from the joint axes of any arm.

The last three joint axes, as lines in space at the zero configuration, decide which
solver applies:

``spherical``
    axes 4, 5 and 6 meet in one point (Pieper): closed form.
``offset``
    axis 4 meets axis 5 at O4, axis 5 meets axis 6 at O5 ≠ O4: the offset wrist of the
    HSR-BR606 (|O5 − O4| = d5 = 91 mm), of the UR arms and of most cobots.
``general``
    anything else; the distances between the axes are reported.

Distances are compared with :data:`LINE_TOL` (metres) and directions with
:data:`PARALLEL_TOL` (sine of the angle).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["LINE_TOL", "NEAR_ANGLE", "NEAR_LENGTH", "PARALLEL_TOL", "SolverClass", "WristGeometry",
           "classify_solver", "classify_wrist", "line_distance", "near_structure"]

#: Two axis lines closer than this (metres) are taken to intersect.
LINE_TOL = 1e-7
#: Two axis directions whose cross product is below this are taken to be parallel.
PARALLEL_TOL = 1e-9
#: Structure missed by less than this (radians) is reported as "nearly" there (a vendor
#: file's rounding, e.g. ``rpy="3.1416"``): :func:`near_structure`.
NEAR_ANGLE = 1e-3
#: ... and by less than this (metres) for axes that nearly meet.
NEAR_LENGTH = 1e-3


def line_distance(p1, w1, p2, w2) -> tuple[float, np.ndarray | None]:
    """Distance between two lines and, if they are not parallel, their closest-point midpoint.

    Parameters
    ----------
    p1, w1, p2, w2 : array_like, shape (3,)
        A point and a unit direction of each line.

    Returns
    -------
    distance : float
        Shortest distance between the lines (metres).
    midpoint : ndarray or None
        Midpoint of the common perpendicular; None for parallel lines.

    Raises
    ------
    InvalidInputError
        An argument is not 3 finite real numbers.
    """
    from .checks import real_array
    from .errors import InvalidInputError

    p1, w1, p2, w2 = (real_array(x, k, "a 3-vector") for x, k in
                      ((p1, "p1"), (w1, "w1"), (p2, "p2"), (w2, "w2")))
    for k, x in (("p1", p1), ("w1", w1), ("p2", p2), ("w2", w2)):
        if x.shape != (3,) or not np.isfinite(x).all():
            raise InvalidInputError(f"{k} must be 3 finite numbers, got shape {x.shape}")
    n = np.cross(w1, w2)
    nn = float(np.linalg.norm(n))
    d = p2 - p1
    if nn < PARALLEL_TOL:
        return float(np.linalg.norm(d - np.dot(d, w1) * w1)), None
    dist = abs(float(np.dot(d, n))) / nn
    # closest points p1 + s w1 and p2 + t w2
    b = float(np.dot(w1, w2))
    e, f = float(np.dot(w1, d)), float(np.dot(w2, d))
    den = 1.0 - b * b
    s = (e - b * f) / den
    t = (b * e - f) / den
    return dist, 0.5 * ((p1 + s * w1) + (p2 + t * w2))


@dataclass(frozen=True)
class WristGeometry:
    """Geometry of axes 4, 5, 6 at the zero configuration (base frame, metres).

    Attributes
    ----------
    kind : {"spherical", "offset", "general"}
        The wrist family (see the module docstring).
    distances : tuple of float
        Distances between axes (4,5), (5,6) and (4,6), metres.
    center : ndarray, shape (3,)
        The wrist centre the virtual wrist uses: O4 = axis 4 ∩ axis 5 for ``offset`` and
        ``spherical``; the point nearest to the three axes for ``general``.
    o5 : ndarray or None
        Axis 5 ∩ axis 6 (``offset`` and ``spherical``).
    offset : ndarray, shape (3,)
        O5 − O4 for ``offset`` (zero for ``spherical``); for ``general`` the shift applied to
        axis 6 by the virtual wrist.
    offset_length : float
        ``|offset|`` in metres (0.091 for the HSR-BR606).
    moved : tuple of float
        For ``general``: how far the virtual wrist moved axes 4, 5, 6 (metres).
    tolerance : float
        The line-intersection tolerance used (metres).
    """

    kind: str
    distances: tuple[float, float, float]
    center: np.ndarray
    o5: np.ndarray | None
    offset: np.ndarray
    offset_length: float
    moved: tuple[float, float, float] = (0.0, 0.0, 0.0)
    tolerance: float = LINE_TOL

    @property
    def summary(self) -> str:
        """One line for people: the kind and its numbers."""
        d45, d56, d46 = self.distances
        if self.kind == "spherical":
            return f"axes 4, 5, 6 meet at {np.round(self.center, 6).tolist()} m"
        if self.kind == "offset":
            return (
                f"axis 4 meets 5 at O4={np.round(self.center, 6).tolist()} m, axis 5 meets 6 "
                f"at O5={np.round(self.o5, 6).tolist()} m; offset {self.offset_length * 1e3:.3f} mm "
                f"along axis 5"
            )
        return (
            f"axes do not meet: distances 4-5 {d45 * 1e3:.3f} mm, 5-6 {d56 * 1e3:.3f} mm, "
            f"4-6 {d46 * 1e3:.3f} mm; virtual wrist moves them by "
            f"{', '.join(f'{m * 1e3:.3f}' for m in self.moved)} mm"
        )

    def as_dict(self) -> dict:
        """A JSON-friendly description."""
        return {
            "kind": self.kind,
            "summary": self.summary,
            "distances_m": [float(x) for x in self.distances],
            "center_m": [float(x) for x in self.center],
            "o5_m": None if self.o5 is None else [float(x) for x in self.o5],
            "offset_m": [float(x) for x in self.offset],
            "offset_length_m": float(self.offset_length),
            "moved_m": [float(x) for x in self.moved],
            "tolerance_m": self.tolerance,
        }


def classify_wrist(arm, tol: float = LINE_TOL) -> WristGeometry:
    """Classify the wrist of ``arm`` from its joint axes at the zero configuration.

    Parameters
    ----------
    arm : Arm
        The arm.
    tol : float
        Distance (metres) below which two axes are taken to intersect.

    Returns
    -------
    WristGeometry
    """
    joints = arm.joints
    (p4, w4), (p5, w5), (p6, w6) = ((j.point, j.axis) for j in joints[3:6])
    d45, m45 = line_distance(p4, w4, p5, w5)
    d56, m56 = line_distance(p5, w5, p6, w6)
    d46, _ = line_distance(p4, w4, p6, w6)
    scale = max(1.0, float(np.linalg.norm(arm.fk(np.zeros(6))[:3, 3])))
    tol = tol * scale
    if d45 < tol and d56 < tol and m45 is not None and m56 is not None:
        offset = m56 - m45
        length = float(np.linalg.norm(offset))
        if length < tol:
            return WristGeometry("spherical", (d45, d56, d46), m45, m56, np.zeros(3), 0.0,
                                 tolerance=tol)
        return WristGeometry("offset", (d45, d56, d46), m45, m56, offset, length, tolerance=tol)
    # general: the point nearest (least squares) to the three lines
    A = np.zeros((3, 3))
    b = np.zeros(3)
    for p, w in ((p4, w4), (p5, w5), (p6, w6)):
        P = np.eye(3) - np.outer(w, w)
        A += P
        b += P @ p
    c = np.linalg.lstsq(A, b, rcond=None)[0]
    moved = []
    for p, w in ((p4, w4), (p5, w5), (p6, w6)):
        r = c - p
        moved.append(float(np.linalg.norm(r - np.dot(r, w) * w)))
    r6 = c - p6
    shift6 = r6 - np.dot(r6, w6) * w6
    return WristGeometry(
        "general", (d45, d56, d46), c, None, -shift6, float(np.linalg.norm(shift6)),
        moved=tuple(moved), tolerance=tol,
    )


def _meeting_distance(lines) -> float:
    """Largest distance from the least-squares nearest point of three lines to each of them."""
    A = np.zeros((3, 3))
    b = np.zeros(3)
    for p, w in lines:
        P = np.eye(3) - np.outer(w, w)
        A += P
        b += P @ p
    if np.linalg.cond(A) > 1e12:
        return math.inf
    c = np.linalg.solve(A, b)
    return max(float(np.linalg.norm((c - p) - np.dot(c - p, w) * w)) for p, w in lines)


def near_structure(arm) -> tuple[str, ...]:
    """The special structure an arm *nearly* has: relations between its axes that miss by
    less than :data:`NEAR_ANGLE` / :data:`NEAR_LENGTH` but more than the exact tolerances.

    A file written with 4-5 digits (``rpy="3.1416"``) misses its drawing's structure by
    about 1e-5 rad; offsetik solves the arm as written (the general 6R elimination, every
    solution of the file's own geometry), and this says by how much the file departs from
    the drawing.

    Returns
    -------
    tuple of str
        One sentence per near relation, with the amount (degrees, millimetres).
    """
    lines = [(np.asarray(j.point, float), np.asarray(j.axis, float)) for j in arm.joints]
    out = []
    sin23 = float(np.linalg.norm(np.cross(lines[1][1], lines[2][1])))
    if PARALLEL_TOL <= sin23 < NEAR_ANGLE:
        out.append(f"axes 2 and 3 are {math.degrees(math.asin(sin23)):.3g}° from parallel")
    for (i, j) in ((3, 4), (4, 5)):
        d, _ = line_distance(*lines[i], *lines[j])
        sin = float(np.linalg.norm(np.cross(lines[i][1], lines[j][1])))
        if sin >= NEAR_ANGLE and LINE_TOL <= d < NEAR_LENGTH:
            out.append(f"axes {i + 1} and {j + 1} miss meeting by {d * 1e3:.3g} mm")
    for group, name in (((0, 1, 2), "1, 2, 3"), ((3, 4, 5), "4, 5, 6")):
        d = _meeting_distance([lines[k] for k in group])
        if LINE_TOL <= d < NEAR_LENGTH:
            out.append(f"axes {name} miss meeting in one point by {d * 1e3:.3g} mm")
    return tuple(out)


@dataclass(frozen=True)
class SolverClass:
    """Which solver applies to an arm, decided at load time from its geometry.

    Attributes
    ----------
    kind : {"analytic", "general", "numeric"}
        ``"analytic"``: the virtual-wrist closed form (spherical wrist), made complete by
        the θ6 search on offset wrists, or Pieper's position quartic (three consecutive axes
        meeting at either end, the other three of any geometry); ``"general"``: the general 6R elimination, an
        eigenvalue problem whose real roots are every solution (any other 6R chain:
        skew wrists, rounded vendor geometry, 7-DOF arms with a joint locked);
        ``"numeric"``: a multi-start Newton, for a geometry on which the elimination's
        load-time self-test failed.
    complete : bool
        Whether ``ik_all`` is guaranteed to return every solution (``IKResult.complete``).
    reason : str
        Why, in one sentence.
    method : str
        The kernel's method: ``"spherical"``, ``"three parallel"`` (the UR family's closed
        form), ``"offset"``, ``"pieper"``, ``"general"`` or ``"numeric"``.
    details : dict
        For ``"general"``: the elimination's arrangement (``shift``, ``rev``, ``eig``,
        ``mult``) and its self-test (``tested``, ``recovered``, ``score``).
    nearly : tuple of str
        Structure the arm nearly has (:func:`near_structure`): solved as written, this says
        how far the file is from its drawing.
    """

    kind: str
    complete: bool
    reason: str
    method: str = ""
    details: dict = field(default_factory=dict, compare=False)
    nearly: tuple = ()

    @property
    def label(self) -> str:
        """Short name for people: "analytic + complete", "general 6R + complete" or "numeric only"."""
        return {"analytic": "analytic + complete", "general": "general 6R + complete",
                "numeric": "numeric only"}[self.kind]

    def as_dict(self) -> dict:
        """A JSON-friendly description."""
        return {"kind": self.kind, "label": self.label, "complete": self.complete,
                "reason": self.reason, "method": self.method, "details": dict(self.details),
                "nearly": list(self.nearly)}


def classify_solver(wrist: WristGeometry, info: dict, nearly: tuple = ()) -> SolverClass:
    """The :class:`SolverClass` of an arm from its wrist and the kernel's class (``info``,
    from ``offsetik._core.solver_info``: the kernel decides which method applies).

    Parameters
    ----------
    wrist : WristGeometry
    info : dict
        ``kind`` ("spherical", "offset", "general", "numeric"), ``seeds`` (the virtual-wrist
        seeds apply) and, for general arms, the elimination's arrangement and self-test.
    nearly : tuple of str
        :func:`near_structure` of the arm.
    """
    import dataclasses

    sc = _classify(wrist, info)
    return dataclasses.replace(sc, nearly=tuple(nearly)) if nearly else sc


def _classify(wrist: WristGeometry, info: dict) -> SolverClass:
    method = info["kind"]
    details = {k: v for k, v in info.items() if k not in ("kind", "seeds", "complete", "three_parallel")}
    if method == "spherical":
        return SolverClass("analytic", True, "spherical wrist: closed form, every solution", method)
    if method == "offset" and info.get("three_parallel"):
        return SolverClass("analytic", True, "axes 2, 3, 4 parallel and axes 5, 6 meeting (the UR "
                                             "family): closed form by subproblems, every solution "
                                             "(the θ6 search within 1e-4 of its singularities)",
                           "three parallel")
    if method == "offset":
        return SolverClass("analytic", True, "offset wrist: the analytic seed made complete by "
                                             "the θ6 search, every solution", method)
    if method == "pieper":
        where = "axes 1, 2, 3 (a spherical shoulder, solved on the reversed chain)" \
            if info.get("reversed") else "axes 4, 5, 6 (a spherical wrist)"
        return SolverClass("analytic", True, f"{where} meet in one point (Pieper): the position "
                                             "quartic of the other three joints, every solution",
                           method, {"reversed": bool(info.get("reversed"))})
    if method == "general":
        why = ("general wrist (axes 4, 5, 6 do not meet as an offset wrist's do)" if info["seeds"]
               else "joints 1-3 are not a shoulder with axes 2 and 3 parallel")
        return SolverClass("general", True,
                           f"{why}: the general 6R elimination (an eigenvalue problem whose real "
                           "roots are every solution), polished by Newton", method, details)
    return SolverClass("numeric", False,
                       "no arrangement of the general 6R elimination passed its self-test on this "
                       "geometry: ik and ik_all use a multi-start Newton, which may miss solutions "
                       "(complete=False)", method, details)
