"""The virtual wrist: the arm with its wrist offset removed, solved in closed form.

Following the paper, the offset between axis 4 ∩ 5 (O4) and axis 5 ∩ 6 (O5) is removed
by translating axes 5 and 6 and the tool by O4 − O5 (for the HSR-BR606 this is −d5 along
Y4).  Axes 4, 5, 6 of this *virtual arm* meet at O4, so its inverse kinematics splits:

* position of O4 from joints 1–3, by geometric subproblems — for any arm whose axes 2
  and 3 are parallel and axis 1 is not parallel to them (HSR-BR606, UR, FANUC CRX, most
  industrial arms), whatever the offsets between the axes;
* orientation from the three concurrent wrist axes, generically (not only Eq. 8 of the
  paper), with the wrist-singular case handled without dividing by a vanishing sine.

Everything is built from the arm's screw axes at q = 0, never from a DH table.  The
per-pose path works on Python floats (see :mod:`offsetik.subproblems`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import UnsupportedGeometryError
from .subproblems import (
    angles_for_dot,
    dot,
    matmul,
    matvec,
    perp,
    rotate_onto,
    sub,
    wrap,
)

__all__ = ["AnalyticSolution", "VirtualArm"]

_PAR = 1e-9
#: |R5·w6 × w4| below this means axes 4 and 6 are aligned: the wrist is singular.
WRIST_SINGULAR = 1e-9


def _t(v) -> tuple:
    return tuple(float(x) for x in v)


@dataclass(frozen=True)
class AnalyticSolution:
    """One branch of the virtual arm's closed-form IK.

    Attributes
    ----------
    q : tuple of float
        Six joint angles (radians, wrapped into (−π, π]).
    branch : int
        0–7: bit 2 = shoulder (θ1) choice, bit 1 = elbow (θ3), bit 0 = wrist flip (θ5).
    excess : float
        How far (metres) the wrist centre is out of reach of joints 1–3 (0 when reachable).
        When positive, ``q`` is the nearest configuration, not an exact solution.
    singular : bool
        Axes 4 and 6 are aligned: θ4 and θ6 are one-parameter family (θ4 was taken from
        the hint).
    """

    q: tuple
    branch: int
    excess: float
    singular: bool


class VirtualArm:
    """Closed-form IK of the arm with its wrist offset removed.

    Parameters
    ----------
    screws : ndarray, shape (6, 6)
        Space-frame screw axes of the real arm at q = 0 (columns (v, ω), base frame).
    home : ndarray, shape (4, 4)
        Tool pose of the real arm at q = 0.
    center : array_like, shape (3,)
        Where the virtual wrist axes meet (O4).
    shifts : sequence of 3 array_like
        Translations applied to axes 4, 5, 6 to make them pass through ``center``; the tool
        moves with axis 6.

    Raises
    ------
    UnsupportedGeometryError
        When joints 1–3 are not of the supported structure (axis 2 ∥ axis 3, axis 1 not
        parallel to them) or the wrist axes are degenerate (two consecutive axes parallel).
    """

    def __init__(self, screws: np.ndarray, home: np.ndarray, center, shifts):
        S = np.asarray(screws, float)
        w = [S[3:, i] / np.linalg.norm(S[3:, i]) for i in range(6)]
        pts = [np.cross(w[i], S[:3, i]) for i in range(6)]
        for k in range(3):
            pts[3 + k] = pts[3 + k] + np.asarray(shifts[k], float)
        if np.linalg.norm(np.cross(w[1], w[2])) > _PAR:
            raise UnsupportedGeometryError(
                "the analytic seed needs axes 2 and 3 parallel (as on HSR, UR, FANUC CRX and "
                f"most industrial arms); this arm's axes 2 and 3 meet at "
                f"{math.degrees(math.asin(min(1.0, np.linalg.norm(np.cross(w[1], w[2]))))):.3f} deg"
            )
        if np.linalg.norm(np.cross(w[0], w[1])) < _PAR:
            raise UnsupportedGeometryError(
                "the analytic seed needs axis 1 not parallel to axes 2 and 3 (a shoulder); "
                "this arm has axes 1, 2, 3 all parallel (a planar 3R position structure)"
            )
        for a, b in ((3, 4), (4, 5)):
            if np.linalg.norm(np.cross(w[a], w[b])) < _PAR:
                raise UnsupportedGeometryError(
                    f"wrist axes {a + 1} and {b + 1} are parallel: not a wrist the virtual-wrist "
                    "method can decouple"
                )
        self.w = tuple(_t(x) for x in w)
        self.p = tuple(_t(x) for x in pts)
        self.c0 = _t(center)
        M = np.asarray(home, float)
        self.RM = _t(M[:3, :3].ravel())
        self.pM = _t(M[:3, 3] + np.asarray(shifts[2], float))
        # constants of the position subproblems
        w1, w2, w3 = self.w[:3]
        p1, p2, p3 = self.p[:3]
        self._delta1 = dot(w2, sub(self.c0, p1))
        self._x3 = perp(sub(self.c0, p3), w3)
        self._y3 = perp(sub(p3, p2), w3)
        self._nx3 = math.sqrt(dot(self._x3, self._x3))
        self._ny3 = math.sqrt(dot(self._y3, self._y3))
        self._c0_p3 = sub(self.c0, p3)
        self._p3_p2 = sub(p3, p2)
        # a unit vector ⊥ w6 for θ6, and w4·w5 for the offset-wrist condition
        w6 = np.array(self.w[5])
        helper = np.array([1.0, 0, 0]) if abs(w6[0]) < 0.9 else np.array([0, 1.0, 0])
        x6 = np.cross(w6, helper)
        self._x6 = _t(x6 / np.linalg.norm(x6))

    # ---------------------------------------------------------------- position
    def position(self, ct: tuple, hint1: float = 0.0):
        """Joints 1–3 putting the wrist centre at ``ct`` (base frame).

        Returns
        -------
        list of (θ1, θ2, θ3, excess)
            Four branches (shoulder × elbow); ``excess`` in metres, 0 when reachable.
        """
        v, t1a, t1b, e1 = self._shoulder(ct, hint1)
        out = []
        for t1 in (t1a, t1b):
            q, t3a, t3b, e3 = self._elbow(v, t1)
            for t3 in (t3a, t3b):
                out.append((t1, self._theta2(q, t3), t3, e1 + e3))
        return out

    def _shoulder(self, ct: tuple, hint1: float):
        """v = c_t − p1 and the two θ1 of the shoulder subproblem (with its excess)."""
        w1 = self.w[0]
        v = sub(ct, self.p[0])
        t1a, t1b, e1 = angles_for_dot(w1, self.w[1], v, self._delta1)
        vp = perp(v, w1)
        if dot(vp, vp) < 1e-24:
            t1a = t1b = hint1  # wrist centre on axis 1: shoulder singular, θ1 is free
        return v, t1a, t1b, e1

    def _elbow(self, v: tuple, t1: float):
        """For one θ1: q = R1ᵀ v + p1 − p2 and the two θ3 of the elbow (with its excess)."""
        w1, w2, w3 = self.w[:3]
        p1, p2 = self.p[0], self.p[1]
        q = _rv(w1, math.cos(t1), -math.sin(t1), v)
        q = (q[0] + p1[0] - p2[0], q[1] + p1[1] - p2[1], q[2] + p1[2] - p2[2])  # q − p2
        qp = perp(q, w2)
        D = math.sqrt(dot(qp, qp))
        e3 = max(0.0, D - (self._nx3 + self._ny3), abs(self._nx3 - self._ny3) - D)
        t3a, t3b, _ = angles_for_dot(
            w3, self._x3, self._y3,
            0.5 * (D * D - self._nx3 * self._nx3 - self._ny3 * self._ny3),
        )
        return q, t3a, t3b, e3

    def _theta2(self, q: tuple, t3: float) -> float:
        """θ2 turning R3 (c0 − p3) + (p3 − p2) onto q."""
        a = _rv(self.w[2], math.cos(t3), math.sin(t3), self._c0_p3)
        a = (a[0] + self._p3_p2[0], a[1] + self._p3_p2[1], a[2] + self._p3_p2[2])
        return rotate_onto(self.w[1], a, q)[0]

    # ---------------------------------------------------------------- orientation
    def orientation(self, Rw: tuple, hint4: float = 0.0):
        """Wrist angles with R(w4, θ4) R(w5, θ5) R(w6, θ6) = ``Rw`` (row-major 9-tuple).

        Returns
        -------
        list of (θ4, θ5, θ6, singular)
            Two branches (wrist flip).
        """
        t6v = matvec(Rw, self.w[5])
        z = matvec(Rw, self._x6)
        return [r[:4] for r in self._wrist_angles(t6v, z, hint4, (0, 1))]

    def _wrist_angles(self, t6v: tuple, z: tuple, hint4: float, flips):
        """θ4, θ5, θ6 from the images of w6 (``t6v``) and x6 (``z``) under R4 R5 R6."""
        w4, w5, w6 = self.w[3:]
        t5a, t5b, _ = angles_for_dot(w5, w6, w4, dot(w4, t6v))
        out = []
        for j in flips:
            t5 = t5b if j else t5a
            c5, s5 = math.cos(t5), math.sin(t5)
            t4, size = rotate_onto(w4, _rv(w5, c5, s5, w6), t6v)
            singular = size < WRIST_SINGULAR
            if singular:
                t4 = hint4
            y = _rv(w4, math.cos(t4), -math.sin(t4), z)
            y = _rv(w5, c5, -s5, y)
            t6, _ = rotate_onto(w6, self._x6, y)
            out.append((t4, t5, t6, singular, j))
        return out

    # ---------------------------------------------------------------- full
    def wrist_centre(self, Rt: tuple, pt: tuple) -> tuple[tuple, tuple]:
        """R_G = Rt·RMᵀ and the wrist-centre target c_t = R_G·c0 + pt − R_G·pM."""
        RG = matmul(Rt, _transpose(self.RM))
        pM = matvec(RG, self.pM)
        c = matvec(RG, self.c0)
        return RG, (c[0] + pt[0] - pM[0], c[1] + pt[1] - pM[1], c[2] + pt[2] - pM[2])

    def solve(self, Rt: tuple, pt: tuple, hint=None) -> list[AnalyticSolution]:
        """All 8 branches for a tool pose of the virtual arm.

        Parameters
        ----------
        Rt : 9-tuple
            Target rotation, row-major.
        pt : 3-tuple
            Target position (metres).
        hint : sequence of 6 floats, optional
            Angles used where a joint is free (shoulder or wrist singularity).

        Returns
        -------
        list of AnalyticSolution
            Always 8 entries, in branch order; out-of-reach branches carry ``excess > 0``.
        """
        h1 = hint[0] if hint is not None else 0.0
        h4 = hint[3] if hint is not None else 0.0
        RG, ct = self.wrist_centre(Rt, pt)
        out = []
        for k, (t1, t2, t3, exc) in enumerate(self.position(ct, h1)):
            out.extend(self._wrist(RG, t1, t2, t3, exc, h4, 2 * k, (0, 1)))
        return out

    def solve_branch(self, Rt: tuple, pt: tuple, branch: int, hint=None) -> AnalyticSolution:
        """One branch (0–7) of :meth:`solve`, computing only what that branch needs."""
        h1 = hint[0] if hint is not None else 0.0
        h4 = hint[3] if hint is not None else 0.0
        RG, ct = self.wrist_centre(Rt, pt)
        t1, t2, t3, exc = self.position_branch(ct, branch >> 2, (branch >> 1) & 1, h1)
        return self._wrist(RG, t1, t2, t3, exc, h4, branch & 6, (branch & 1,))[0]

    def position_branch(self, ct: tuple, i1: int, i3: int, hint1: float = 0.0):
        """Joints 1–3 of one (shoulder ``i1``, elbow ``i3``) branch: (θ1, θ2, θ3, excess)."""
        v, t1a, t1b, e1 = self._shoulder(ct, hint1)
        t1 = t1b if i1 else t1a
        q, t3a, t3b, e3 = self._elbow(v, t1)
        t3 = t3b if i3 else t3a
        return t1, self._theta2(q, t3), t3, e1 + e3

    def _wrist(self, RG, t1, t2, t3, exc, h4, base_branch, flips):
        w1, w2, w3 = self.w[:3]
        g6 = matvec(RG, self.w[5])
        g6 = _rv(w1, math.cos(t1), -math.sin(t1), g6)
        g6 = _rv(w2, math.cos(t2), -math.sin(t2), g6)
        g6 = _rv(w3, math.cos(t3), -math.sin(t3), g6)
        z = matvec(RG, self._x6)
        z = _rv(w1, math.cos(t1), -math.sin(t1), z)
        z = _rv(w2, math.cos(t2), -math.sin(t2), z)
        z = _rv(w3, math.cos(t3), -math.sin(t3), z)
        out = []
        for t4, t5, t6, singular, j in self._wrist_angles(g6, z, h4, flips):
            q = (wrap(t1), wrap(t2), wrap(t3), wrap(t4), wrap(t5), wrap(t6))
            out.append(AnalyticSolution(q, base_branch + j, exc, singular))
        return out


def _rv(w: tuple, c: float, s: float, v: tuple) -> tuple:
    """Rotate vector ``v`` about unit axis ``w`` by the angle with cosine ``c``, sine ``s``."""
    wx, wy, wz = w
    x, y, z = v
    h = (wx * x + wy * y + wz * z) * (1.0 - c)
    return (
        x * c + (wy * z - wz * y) * s + wx * h,
        y * c + (wz * x - wx * z) * s + wy * h,
        z * c + (wx * y - wy * x) * s + wz * h,
    )


def _transpose(A: tuple) -> tuple:
    return (A[0], A[3], A[6], A[1], A[4], A[7], A[2], A[5], A[8])

