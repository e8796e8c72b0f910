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


__all__ = ["GRID", "OffsetScan"]

#: Samples of θ6 over one turn.
GRID = 256
#: Bracket refinement iterations (Illinois) for sign changes, at most.
REFINE_ITERS = 30
#: Golden-section iterations for minima of |f|, at most.
MIN_ITERS = 30
#: Refinement stops once |f| < ROOT_TOL at every bracket (Newton polishes the rest).
ROOT_TOL = 1e-12
#: A local minimum of |f| is searched when the parabola through its samples comes within
#: this fraction of its sampled value from zero.
MIN_MARGIN = 0.5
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
        self._w2p = tuple(float(v) for v in self.w2p)
        self._w1xw2 = tuple(float(v) for v in self.w1xw2)
        self._p1p2 = tuple(float(v) for v in self.p1p2)
        # R3·k for a constant k is (k − w3 (w3·k)) cos + (w3 × k) sin + w3 (w3·k): the
        # coefficients of cos, of sin and the constant, for k = c0 − p3 (plus p3 − p2) and k = w4
        self._a_consts = _rot_coeffs(w3, self.c0p3, self.p3p2)
        self._u_consts = _rot_coeffs(w3, w4, np.zeros(3))

    # ------------------------------------------------------------------ f(θ6)
    def _pose_constants(self, R: np.ndarray, p: np.ndarray):
        """Per-pose constants: v(θ6) = K0 + cos·K1 + sin·K2 (wrist centre − p1) and
        R_G(θ6)·w5 = B0 + cos·B1 + sin·B2, as tuples of floats."""
        L = R @ self.RM.T
        K0 = L @ (self.u0_par + self.p[5] - self.pM) + p - self.p[0]
        K1 = L @ self.u0_perp
        K2 = -(L @ self.w6xu0)
        B0 = L @ self.w5_par
        B1 = L @ self.w5_perp
        B2 = -(L @ self.w6xw5)
        return tuple(tuple(float(x) for x in v) for v in (K0, K1, K2, B0, B1, B2))

    def evaluate(self, consts, c: np.ndarray, s: np.ndarray, s1, s3, full: bool = False):
        """f at θ6 values given by their cos ``c`` and sin ``s`` on branches (s1, s3).

        ``c`` and ``s`` have one shape (K,); ``s1`` and ``s3`` (±1) are scalars or (K,).
        Vectors are handled component by component (no (K, 3) temporaries, no np.cross).

        Returns
        -------
        f : ndarray (K,)
        excess : ndarray (K,)
            Reach excess of joints 1–3 (metres, 0 where the branch exists).
        t1, t2, t3 : ndarray (K,)
            Only with ``full``.
        """
        (k0x, k0y, k0z), (k1x, k1y, k1z), (k2x, k2y, k2z), B0, B1, B2 = consts
        vx = k0x + c * k1x + s * k2x
        vy = k0y + c * k1y + s * k2y
        vz = k0z + c * k1z + s * k2z
        (w1x, w1y, w1z), (w2x, w2y, w2z), (w3x, w3y, w3z) = self._wt[:3]
        ax, ay, az = self._w2p
        bx, by, bz = self._w1xw2
        A1 = vx * ax + vy * ay + vz * az
        Bb = vx * bx + vy * by + vz * bz
        r1 = np.hypot(A1, Bb)
        phi1 = np.arctan2(Bb, A1)
        vw1 = vx * w1x + vy * w1y + vz * w1z
        rhs1 = self.delta1 - self.w12 * vw1
        safe = np.where(r1 > 1e-15, r1, 1.0)
        exc = np.maximum(np.abs(rhs1) - r1, 0.0)
        t1 = phi1 + s1 * np.arccos(np.clip(rhs1 / safe, -1.0, 1.0))
        c1, n1 = np.cos(t1), np.sin(t1)
        # q = R1ᵀ v + (p1 − p2) = v c1 − (w1 × v) n1 + w1 (w1·v)(1 − c1) + (p1 − p2)
        h = vw1 * (1.0 - c1)
        ox, oy, oz = self._p1p2
        qx = vx * c1 - (w1y * vz - w1z * vy) * n1 + w1x * h + ox
        qy = vy * c1 - (w1z * vx - w1x * vz) * n1 + w1y * h + oy
        qz = vz * c1 - (w1x * vy - w1y * vx) * n1 + w1z * h + oz
        qw2 = qx * w2x + qy * w2y + qz * w2z
        qx = qx - qw2 * w2x
        qy = qy - qw2 * w2y
        qz = qz - qw2 * w2z
        D2 = qx * qx + qy * qy + qz * qz
        D = np.sqrt(D2)
        nx, ny = self.nx3, self.ny3
        exc = exc + np.maximum(np.maximum(D - (nx + ny), abs(nx - ny) - D), 0.0)
        t3 = self.phi3 + s3 * np.arccos(np.clip(0.5 * (D2 - nx * nx - ny * ny) / self.r3, -1.0, 1.0))
        c3, n3 = np.cos(t3), np.sin(t3)
        # a = R3 (c0 − p3) + (p3 − p2), then its component ⊥ w2
        (ka, kb, kc), (ja, jb, jc), (ha, hb, hc) = self._a_consts
        ax_ = ka * c3 + ja * n3 + ha
        ay_ = kb * c3 + jb * n3 + hb
        az_ = kc * c3 + jc * n3 + hc
        aw2 = ax_ * w2x + ay_ * w2y + az_ * w2z
        ax_ = ax_ - aw2 * w2x
        ay_ = ay_ - aw2 * w2y
        az_ = az_ - aw2 * w2z
        trip = (w2x * (ay_ * qz - az_ * qy) + w2y * (az_ * qx - ax_ * qz)
                + w2z * (ax_ * qy - ay_ * qx))
        t2 = np.arctan2(trip, ax_ * qx + ay_ * qy + az_ * qz)
        c2, n2 = np.cos(t2), np.sin(t2)
        # u = R1 R2 R3 w4
        (ka, kb, kc), (ja, jb, jc), (ha, hb, hc) = self._u_consts
        ux = ka * c3 + ja * n3 + ha
        uy = kb * c3 + jb * n3 + hb
        uz = kc * c3 + jc * n3 + hc
        ux, uy, uz = _rodrigues(w2x, w2y, w2z, c2, n2, ux, uy, uz)
        ux, uy, uz = _rodrigues(w1x, w1y, w1z, c1, n1, ux, uy, uz)
        gx = B0[0] + c * B1[0] + s * B2[0]
        gy = B0[1] + c * B1[1] + s * B2[1]
        gz = B0[2] + c * B1[2] + s * B2[2]
        f = ux * gx + uy * gy + uz * gz - self.w45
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
        # local minima of |f| with no sign change around them: a root where f only touches
        # zero, or two roots closer than the grid step.  A parabola through the three
        # samples estimates the extremum; only those that may reach zero are searched.
        Fp = np.roll(F, 1, axis=1)
        absP, absN = np.abs(Fp), np.abs(Fn)
        is_min = (absF <= absP) & (absF <= absN) & (F * Fp > 0) & (F * Fn > 0)
        curv = Fp - 2.0 * F + Fn
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            f_est = F - (Fn - Fp) ** 2 / (8.0 * curv)
            promising = is_min & (np.sign(F) * f_est < MIN_MARGIN * absF)
        mins = [(b, i) for b, i in zip(*np.nonzero(promising)) if b not in family_branches]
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
                    lo_t += [a_t[k], t_star[k]]
                    hi_t += [t_star[k], b_t[k]]
                    lo_f += [Fp[mb[k], mi[k]], f_star[k]]
                    hi_f += [f_star[k], Fn[mb[k], mi[k]]]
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
            if float(np.max(np.abs(ft))) < ROOT_TOL:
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
    def joint_angles(self, R: np.ndarray, p: np.ndarray, t6, branch):
        """The six angles of roots θ6 on their branches.

        θ1–θ3 come from the position subproblems; θ4 turns w5 onto X·w5 and θ5 takes up
        the rest, with X = (R1 R2 R3)ᵀ R_G(θ6).

        Returns
        -------
        q : ndarray, shape (K, 6)
        excess : ndarray, shape (K,)
            Reach excess (metres) at each root: > 0 marks a root of the clamped
            continuation of a branch, not a configuration of the arm.
        """
        t6 = np.atleast_1d(np.asarray(t6, float))
        b = np.atleast_1d(np.asarray(branch, int))
        consts = self._pose_constants(R, p)
        c6, s6 = np.cos(t6), np.sin(t6)
        _, exc, t1, t2, t3 = self.evaluate(consts, c6, s6, _SIGNS1[b], _SIGNS3[b], full=True)
        (w1, w2, w3, w4, w5, w6) = self._wt
        B0, B1, B2 = consts[3:]
        undo = [(w, np.cos(t), -np.sin(t)) for w, t in ((w1, t1), (w2, t2), (w3, t3))]

        def undo123(x, y, z):
            for w, c, sn in undo:
                x, y, z = _rodrigues(*w, c, sn, x, y, z)
            return x, y, z

        g = tuple(B0[i] + c6 * B1[i] + s6 * B2[i] for i in range(3))  # R_G w5
        Xw5 = undo123(*g)
        t4 = _angle_about(w4, w5, Xw5)
        L = R @ self.RM.T
        x5 = tuple(float(v) for v in self.x5)
        y = _rodrigues(*w6, c6, -s6, *(np.full_like(c6, v) for v in x5))  # R6ᵀ x5
        y = tuple(L[i, 0] * y[0] + L[i, 1] * y[1] + L[i, 2] * y[2] for i in range(3))
        y = undo123(*y)
        y = _rodrigues(*w4, np.cos(t4), -np.sin(t4), *y)
        t5 = _angle_about(w5, x5, y)
        return np.column_stack([t1, t2, t3, t4, t5, t6]), exc


def _rot_coeffs(w: np.ndarray, k: np.ndarray, extra: np.ndarray):
    par = float(w @ k) * w
    cos_c = k - par
    sin_c = np.cross(w, k)
    const = par + extra
    return tuple(tuple(float(x) for x in col) for col in (cos_c, sin_c, const))


def _rodrigues(wx, wy, wz, c, s, x, y, z):
    """Rotate the vector field (x, y, z) about the unit axis (wx, wy, wz) by angles (cos c, sin s)."""
    h = (wx * x + wy * y + wz * z) * (1.0 - c)
    return (
        x * c + (wy * z - wz * y) * s + wx * h,
        y * c + (wz * x - wx * z) * s + wy * h,
        z * c + (wx * y - wy * x) * s + wz * h,
    )


def _angle_about(w, u, v):
    """Angles about unit ``w`` turning the constant vector ``u`` towards the field ``v``
    (components ⊥ w; ``v`` given as (x, y, z) arrays)."""
    wx, wy, wz = w
    ku = u[0] * wx + u[1] * wy + u[2] * wz
    ux, uy, uz = u[0] - ku * wx, u[1] - ku * wy, u[2] - ku * wz
    vx, vy, vz = v
    kv = vx * wx + vy * wy + vz * wz
    vx, vy, vz = vx - kv * wx, vy - kv * wy, vz - kv * wz
    trip = wx * (uy * vz - uz * vy) + wy * (uz * vx - ux * vz) + wz * (ux * vy - uy * vx)
    return np.arctan2(trip, ux * vx + uy * vy + uz * vz)
