"""Every solution of an offset-wrist arm by a one-dimensional search over θ6.

For the offset family (axis 4 meets axis 5 at O4, axis 5 meets axis 6 at O5) the target
fixes axis 6 and O5; the wrist centre O4 then lies on a circle around axis 6, one angle θ6
parameterising it: with ``G(θ6) = T·M⁻¹·exp(−[S6]θ6)`` the centre is ``G(θ6)·O4(0)``.  For
every θ6 the first three joints follow from the position subproblems (4 branches:
shoulder × elbow), and one scalar condition remains — axes 4 and 5 must keep their fixed
angle:

    f(θ6) = (R1 R2 R3 w4) · (R_G(θ6) w5) − w4 · w5 = 0.

Every root of ``f``, on every branch, is a solution of the real arm.  The search:

1. samples ``f`` on all 4 branches at :data:`GRID` values of θ6 (vectorised NumPy);
   where a branch does not exist (wrist centre out of reach of joints 1–3) its
   subproblems are clamped, which keeps ``f`` continuous through the points where two
   branches merge (elbow stretched, wrist centre at the shoulder offset's radius);
2. takes every sign change, and every local minimum of ``|f|`` (roots where ``f`` only
   touches zero, and pairs of roots closer than the grid step), refines them by
   vectorised bracketing (Illinois) and extremum search;
3. rebuilds the six angles of each root and polishes them by Newton on the full arm; a
   candidate that does not converge (a root of the clamped continuation, not a real
   configuration) is dropped, the rest are deduplicated.

A run of consecutive samples with ``f ≈ 0`` is a one-parameter family (a singular pose):
one representative is returned and flagged.
"""

from __future__ import annotations

import math

import numpy as np

from .subproblems import matmul, matTmul, matvec, rot, rotate_onto

__all__ = ["GRID", "OffsetScan"]

#: Samples of θ6 over one turn.
GRID = 256
#: Bracket refinement iterations (Illinois) for sign changes.
REFINE_ITERS = 40
#: Golden-section iterations for minima of |f|.
MIN_ITERS = 40
#: |f| below this at a refined minimum is a touching root.
TOUCH_TOL = 1e-7
#: At least FAMILY_MIN samples with |f| below FAMILY_TOL make a branch a one-parameter
#: family (a singular pose, e.g. a UR arm with θ5 = 0).
FAMILY_TOL = 1e-9
FAMILY_MIN = 8
_SIGNS1 = np.array([1.0, 1.0, -1.0, -1.0])
_SIGNS3 = np.array([1.0, -1.0, 1.0, -1.0])


class OffsetScan:
    """The θ6 search, built once per arm from its screw axes.

    Parameters
    ----------
    screws : ndarray, shape (6, 6)
        Space-frame screw axes at q = 0, base frame.
    home : ndarray, shape (4, 4)
        Tool pose at q = 0.
    o4 : array_like, shape (3,)
        Axis 4 ∩ axis 5 at q = 0.
    grid : int
        Samples of θ6 per turn.
    """

    def __init__(self, screws: np.ndarray, home: np.ndarray, o4, grid: int = GRID):
        S = np.asarray(screws, float)
        self.w = [S[3:, i] / np.linalg.norm(S[3:, i]) for i in range(6)]
        self.p = [np.cross(self.w[i], S[:3, i]) for i in range(6)]
        w1, w2, w3, w4, w5, w6 = self.w
        p1, p2, p3, _, _, p6 = self.p
        self.c0 = np.asarray(o4, float)
        self.RM = np.asarray(home, float)[:3, :3].copy()
        self.pM = np.asarray(home, float)[:3, 3].copy()
        self.grid = int(grid)
        self.theta = np.linspace(-math.pi, math.pi, self.grid, endpoint=False)
        self.cos = np.cos(self.theta)
        self.sin = np.sin(self.theta)
        # θ1 subproblem constants: (R1 w2)·v = δ1
        self.delta1 = float(w2 @ (self.c0 - p1))
        self.w12 = float(w1 @ w2)
        self.w2p = w2 - self.w12 * w1
        self.w1xw2 = np.cross(w1, w2)
        # θ3 subproblem constants
        x3 = (self.c0 - p3) - ((self.c0 - p3) @ w3) * w3
        y3 = (p3 - p2) - ((p3 - p2) @ w3) * w3
        self.nx3 = float(np.linalg.norm(x3))
        self.ny3 = float(np.linalg.norm(y3))
        self.phi3 = math.atan2(float(np.cross(w3, x3) @ y3), float(x3 @ y3))
        self.r3 = math.hypot(float(np.cross(w3, x3) @ y3), float(x3 @ y3))
        self.c0p3 = self.c0 - p3
        self.p3p2 = p3 - p2
        self.p1p2 = p1 - p2
        self.w45 = float(w4 @ w5)
        # θ6 circle constants: u0 = c0 − p6 split along w6
        u0 = self.c0 - p6
        self.u0_par = float(u0 @ w6) * w6
        self.u0_perp = u0 - self.u0_par
        self.w6xu0 = np.cross(w6, u0)
        self.w5_par = float(w5 @ w6) * w6
        self.w5_perp = w5 - self.w5_par
        self.w6xw5 = np.cross(w6, w5)
        # unit vector ⊥ w5 for θ5
        helper = np.array([1.0, 0, 0]) if abs(w5[0]) < 0.9 else np.array([0, 1.0, 0])
        x5 = np.cross(w5, helper)
        self.x5 = x5 / np.linalg.norm(x5)
        self._wt = [tuple(float(v) for v in x) for x in self.w]
        self._pt = [tuple(float(v) for v in x) for x in self.p]

    # ------------------------------------------------------------------ f(θ6)
    def _pose_constants(self, R: np.ndarray, p: np.ndarray):
        L = R @ self.RM.T
        K0 = L @ (self.u0_par + self.p[5] - self.pM) + p - self.p[0]  # minus p1: v = c_t − p1
        K1 = L @ self.u0_perp
        K2 = -(L @ self.w6xu0)
        B0 = L @ self.w5_par
        B1 = L @ self.w5_perp
        B2 = -(L @ self.w6xw5)
        return K0, K1, K2, B0, B1, B2

    def evaluate(self, consts, c: np.ndarray, s: np.ndarray, s1: np.ndarray, s3: np.ndarray,
                 full: bool = False):
        """f at θ6 values given by their cos ``c`` and sin ``s`` on branches (s1, s3).

        All array arguments share one shape (K,).  Returns f (K,), the reach excess (K,)
        and, with ``full``, the angles θ1, θ2, θ3 (each (K,)).
        """
        K0, K1, K2, B0, B1, B2 = consts
        w1, w2, w3, w4 = self.w[0], self.w[1], self.w[2], self.w[3]
        v = K0 + np.multiply.outer(c, K1) + np.multiply.outer(s, K2)  # c_t − p1
        vw1 = v @ w1
        A1 = v @ self.w2p
        B1_ = v @ self.w1xw2
        r1 = np.hypot(A1, B1_)
        phi1 = np.arctan2(B1_, A1)
        rhs1 = self.delta1 - self.w12 * vw1
        with np.errstate(divide="ignore", invalid="ignore"):
            x1 = np.where(r1 > 1e-15, rhs1 / r1, 0.0)
        exc = np.maximum(np.abs(rhs1) - r1, 0.0)
        g1 = np.arccos(np.clip(x1, -1.0, 1.0))
        t1 = phi1 + s1 * g1
        c1, n1 = np.cos(t1), np.sin(t1)
        # q = R1ᵀ v + (p1 − p2)
        q = _rod_many(w1, c1, -n1, v) + self.p1p2
        qp = q - np.multiply.outer(q @ w2, w2)
        D = np.sqrt(np.einsum("ij,ij->i", qp, qp))
        exc = exc + np.maximum(np.maximum(D - (self.nx3 + self.ny3), abs(self.nx3 - self.ny3) - D), 0.0)
        x3 = 0.5 * (D * D - self.nx3 * self.nx3 - self.ny3 * self.ny3) / self.r3
        g3 = np.arccos(np.clip(x3, -1.0, 1.0))
        t3 = self.phi3 + s3 * g3
        c3, n3 = np.cos(t3), np.sin(t3)
        a = _rod_one(w3, c3, n3, self.c0p3) + self.p3p2
        ap = a - np.multiply.outer(a @ w2, w2)
        t2 = np.arctan2(np.einsum("ij,ij->i", np.cross(ap, qp), np.broadcast_to(w2, ap.shape)),
                        np.einsum("ij,ij->i", ap, qp))
        c2, n2 = np.cos(t2), np.sin(t2)
        u = _rod_one(w3, c3, n3, w4)
        u = _rod_many(w2, c2, n2, u)
        u = _rod_many(w1, c1, n1, u)
        g = B0 + np.multiply.outer(c, B1) + np.multiply.outer(s, B2)
        f = np.einsum("ij,ij->i", u, g) - self.w45
        if full:
            return f, exc, t1, t2, t3
        return f, exc

    # ------------------------------------------------------------------ search
    def candidates(self, R: np.ndarray, p: np.ndarray, hint6: float | None = None):
        """Roots of f: a list of (θ6, branch index 0–3, family flag).

        Parameters
        ----------
        R, p : ndarray
            Target rotation (3, 3) and position (3,) in the base frame.
        hint6 : float, optional
            Preferred θ6 for the representative of a one-parameter family.

        Notes
        -----
        After the call, ``self.min_excess`` holds the smallest reach excess of joints 1–3
        over the circle (metres; > 0 means the wrist centre cannot be placed at all) and
        ``self.families`` the number of branches that are one-parameter families.
        """
        consts = self._pose_constants(R, p)
        n = self.grid
        c = np.tile(self.cos, 4)
        s = np.tile(self.sin, 4)
        s1 = np.repeat(_SIGNS1, n)
        s3 = np.repeat(_SIGNS3, n)
        f, exc = self.evaluate(consts, c, s, s1, s3)
        F = f.reshape(4, n)
        th = self.theta
        step = 2.0 * math.pi / n
        out = []
        lo_t, hi_t, lo_f, hi_f, br = [], [], [], [], []
        absF = np.abs(F)
        valid = exc.reshape(4, n) <= 1e-12
        # families: many samples with f ≈ 0 (a singular pose; the branch is a continuum)
        family_branches = set()
        for b in range(4):
            flat = (absF[b] < FAMILY_TOL) & valid[b]
            if flat.sum() >= FAMILY_MIN:
                family_branches.add(b)
                idx = np.nonzero(flat)[0]
                if hint6 is None:
                    i = int(idx[np.argmin(np.abs(th[idx]))])
                else:
                    dd = np.abs((th[idx] - hint6 + math.pi) % (2 * math.pi) - math.pi)
                    i = int(idx[np.argmin(dd)])
                t_rep = float(th[i]) if hint6 is None or dd.min() > step else float(hint6)
                out.append((t_rep, b, True))
        self.families = len(family_branches)
        Fn = np.roll(F, -1, axis=1)
        sign_change = (F * Fn) < 0.0
        zero = F == 0.0
        for b, i in zip(*np.nonzero(zero)):
            if b not in family_branches:
                out.append((float(th[i]), int(b), False))
        for b, i in zip(*np.nonzero(sign_change)):
            if b in family_branches:
                continue
            lo_t.append(th[i])
            hi_t.append(th[i] + step)
            lo_f.append(F[b, i])
            hi_f.append(Fn[b, i])
            br.append(b)
        self.min_excess = float(exc.min())
        # local minima of |f| with no sign change around them
        Fp = np.roll(F, 1, axis=1)
        absP, absN = np.abs(Fp), np.abs(Fn)
        is_min = (absF <= absP) & (absF <= absN) & (F * Fp > 0) & (F * Fn > 0)
        mins = [(b, i) for b, i in zip(*np.nonzero(is_min)) if b not in family_branches]
        if mins:
            mb = np.array([m[0] for m in mins])
            mi = np.array([m[1] for m in mins])
            sgn = np.sign(F[mb, mi])
            a_t = th[mi] - step
            b_t = th[mi] + step
            t_star, f_star = self._extremum(consts, a_t, b_t, mb, sgn)
            for k in range(len(mins)):
                if sgn[k] * f_star[k] <= 0.0:
                    # the extremum crosses zero: two roots, bracket both sides
                    fa = self._f(consts, np.array([a_t[k]]), np.array([mb[k]]))[0]
                    fb = self._f(consts, np.array([b_t[k]]), np.array([mb[k]]))[0]
                    lo_t += [a_t[k], t_star[k]]
                    hi_t += [t_star[k], b_t[k]]
                    lo_f += [fa, f_star[k]]
                    hi_f += [f_star[k], fb]
                    br += [mb[k], mb[k]]
                elif abs(f_star[k]) < TOUCH_TOL:
                    out.append((float(t_star[k]), int(mb[k]), False))
        if lo_t:
            roots = self._illinois(consts, np.array(lo_t, float), np.array(hi_t, float),
                                   np.array(lo_f, float), np.array(hi_f, float), np.array(br))
            for t, b in zip(roots, br):
                out.append((float(t), int(b), False))
        return out

    def _f(self, consts, t: np.ndarray, b: np.ndarray) -> np.ndarray:
        return self.evaluate(consts, np.cos(t), np.sin(t), _SIGNS1[b], _SIGNS3[b])[0]

    def _illinois(self, consts, a, b, fa, fb, br):
        """Vectorised Illinois (modified regula falsi) on brackets [a, b]."""
        side = np.zeros(a.shape, int)
        for _ in range(REFINE_ITERS):
            denom = fb - fa
            t = np.where(denom != 0.0, b - fb * (b - a) / np.where(denom != 0.0, denom, 1.0),
                         0.5 * (a + b))
            ft = self._f(consts, t, br)
            left = fa * ft < 0.0  # root in [a, t]
            # update
            b_new = np.where(left, t, b)
            fb_new = np.where(left, ft, fb)
            a_new = np.where(left, a, t)
            fa_new = np.where(left, fa, ft)
            fa_new = np.where(left & (side == -1), 0.5 * fa_new, fa_new)
            fb_new = np.where(~left & (side == 1), 0.5 * fb_new, fb_new)
            side = np.where(left, -1, 1)
            a, b, fa, fb = a_new, b_new, fa_new, fb_new
            if float(np.max(b - a)) < 1e-13 or float(np.max(np.abs(ft))) < 1e-15:
                break
        return np.where(np.abs(fa) < np.abs(fb), a, b)

    def _extremum(self, consts, a, b, br, sgn):
        """Golden-section search for the extremum of f towards zero (min of sgn·f) on [a, b].

        Stops early once every search has crossed zero (then a root pair is bracketed).
        """
        gr = 0.6180339887498949
        x1 = b - gr * (b - a)
        x2 = a + gr * (b - a)
        f1 = sgn * self._f(consts, x1, br)
        f2 = sgn * self._f(consts, x2, br)
        for _ in range(MIN_ITERS):
            left = f1 < f2  # the minimum lies in [a, x2]
            b = np.where(left, x2, b)
            a = np.where(left, a, x1)
            nx1 = np.where(left, b - gr * (b - a), x2)
            nx2 = np.where(left, x1, a + gr * (b - a))
            fn = sgn * self._f(consts, np.where(left, nx1, nx2), br)
            f1, f2 = np.where(left, fn, f2), np.where(left, f1, fn)
            x1, x2 = nx1, nx2
            if bool(np.all(np.minimum(f1, f2) < 0.0)) or float(np.max(b - a)) < 1e-10:
                break
        t = np.where(f1 < f2, x1, x2)
        return t, sgn * np.minimum(f1, f2)

    # ------------------------------------------------------------------ angles
    def joint_angles(self, R: np.ndarray, p: np.ndarray, t6: float, branch: int) -> np.ndarray:
        """The six angles of a root θ6 on a branch (θ4, θ5 from the rotation that remains)."""
        consts = self._pose_constants(R, p)
        _, _, t1, t2, t3 = self.evaluate(
            consts, np.array([math.cos(t6)]), np.array([math.sin(t6)]),
            _SIGNS1[[branch]], _SIGNS3[[branch]], full=True,
        )
        t1, t2, t3 = float(t1[0]), float(t2[0]), float(t3[0])
        w1, w2, w3, w4, w5, w6 = self._wt
        Rt = tuple(R.ravel().tolist())
        RMt = tuple(self.RM.ravel().tolist())
        # R_G = R · RMᵀ · R6ᵀ
        RG = matmul(matmul(Rt, _tr(RMt)), _tr(rot(w6, t6)))
        R123 = matmul(matmul(rot(w1, t1), rot(w2, t2)), rot(w3, t3))
        X = matTmul(R123, RG)
        t4, _ = rotate_onto(w4, w5, matvec(X, w5))
        R5 = matTmul(rot(w4, t4), X)
        x5 = tuple(self.x5.tolist())
        t5, _ = rotate_onto(w5, x5, matvec(R5, x5))
        return np.array([t1, t2, t3, t4, t5, t6])


def _tr(A: tuple) -> tuple:
    return (A[0], A[3], A[6], A[1], A[4], A[7], A[2], A[5], A[8])


def _rod_many(w, c, s, x):
    """Rotate each row of x (K, 3) about w by its own angle (cos c, sin s)."""
    wx = np.cross(w, x)
    wd = x @ w
    return x * c[:, None] + wx * s[:, None] + np.multiply.outer((1.0 - c) * wd, w)


def _rod_one(w, c, s, x):
    """Rotate one vector x (3,) about w by each angle (cos c, sin s): shape (K, 3)."""
    wx = np.cross(w, x)
    wd = float(x @ w)
    return np.multiply.outer(c, x) + np.multiply.outer(s, wx) + np.multiply.outer((1.0 - c) * wd, w)

