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
#: Illinois steps on every bracket before Newton polishes the roots on the full arm (the
#: roots are then good to ~1e-7 rad, well inside Newton's basin).
QUICK_ITERS = 2
#: Illinois steps, at most, when a root has to be refined to full precision (two roots so
#: close that Newton merged them, or a root Newton could not polish).
REFINE_ITERS = 40
#: Golden-section iterations for minima of |f|, at most.
MIN_ITERS = 30
#: Refinement stops once |f| < ROOT_TOL at every bracket (Newton polishes the rest).
ROOT_TOL = 1e-12
#: An arc through a branch merge is searched when f changes sign across it or |f| next
#: to the merge is below this.
MERGE_F = 0.1
#: Illinois steps, at most, for a root on an arc through a merge.
ARC_ITERS = 12
#: Extra samples (values of |u|) on each half of an arc through a merge: a root pair inside
#: a half shows among them (one evaluation for all, so more samples cost little).
ARC_SUB = np.arange(1, 8) / 8.0
#: Regula-falsi steps locating a merge point.
MERGE_ITERS = 5
#: A local minimum of |f| is searched when the parabola through its samples comes within
#: this fraction of its sampled value from zero.
MIN_MARGIN = 0.5
#: |f| below this at a refined minimum is a touching root.
TOUCH_TOL = 1e-7
#: At least FAMILY_MIN samples with |f| below FAMILY_TOL make a branch a one-parameter
#: family (a singular pose, e.g. a UR arm with θ5 = 0).
FAMILY_TOL = 1e-9
FAMILY_MIN = 8
#: A branch on which f vanishes (a family) but the wrist centre is out of reach on the
#: samples is represented by its point of least reach excess when that is below this
#: (metres), i.e. where the excess touches zero.
TOUCH_EXC = 1e-9
#: ``candidates(ref=...)``: a bracket whose joint 1–3 stays this much (radians) beyond the
#: window's half width from the reference at every sample is not searched ...
FAR_MARGIN = 0.2
#: ... provided that joint varies by less than this (radians) across the bracket (away
#: from merges and the shoulder singularity, where it varies fast, brackets are kept).
FAR_SPREAD = 0.05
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
        # the grid on all 4 branches at once: basis (1, cos, sin) and branch signs
        self._grid_basis = np.stack((np.ones(4 * self.grid), np.tile(self.cos, 4),
                                     np.tile(self.sin, 4)))
        self._grid_s1 = np.repeat(_SIGNS1, self.grid)
        self._grid_s3 = np.repeat(_SIGNS3, self.grid)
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
        self._radius = float(np.linalg.norm(self.u0_perp))
        self.w5_par = float(w5 @ w6) * w6
        self.w5_perp = w5 - self.w5_par
        self.w6xw5 = np.cross(w6, w5)
        # unit vector ⊥ w5 for θ5
        helper = np.array([1.0, 0, 0]) if abs(w5[0]) < 0.9 else np.array([0, 1.0, 0])
        x5 = np.cross(w5, helper)
        self.x5 = x5 / np.linalg.norm(x5)
        self._wt = [tuple(float(v) for v in x) for x in self.w]
        # matrix forms for the (3, K) evaluation
        self._Wv = np.array([self.w2p, self.w1xw2, w1])
        self._W1 = _skew(w1)
        self._W2 = _skew(w2)
        self._p1p2c = self.p1p2[:, None]
        self._w1c, self._w2c = w1[:, None], w2[:, None]
        self._w1r, self._w2r = w1[None, :], w2[None, :]
        # R3·k for a constant k is (k − w3 (w3·k)) cos + (w3 × k) sin + w3 (w3·k): columns
        # (cos, sin, constant) for k = c0 − p3 (plus p3 − p2) and for k = w4
        self._Amat = _rot_matrix(w3, self.c0p3, self.p3p2)
        self._Umat = _rot_matrix(w3, w4, np.zeros(3))
        # wrist centre and R_G·w5 on the basis (1, cos θ6, sin θ6), before the pose's L
        self._Kbase = np.column_stack([self.u0_par + p6 - self.pM, self.u0_perp, -self.w6xu0])
        self._Bbase = np.column_stack([self.w5_par, self.w5_perp, -self.w6xw5])

    # ------------------------------------------------------------------ f(θ6)
    def _pose_constants(self, R: np.ndarray, p: np.ndarray):
        """Per-pose constants as two 3×3 matrices acting on the basis (1, cos θ6, sin θ6):
        ``Kmat`` gives v(θ6) = wrist centre − p1 and ``Bmat`` gives R_G(θ6)·w5."""
        L = R @ self.RM.T
        Kmat = L @ self._Kbase
        Kmat[:, 0] += p - self.p[0]
        Bmat = L @ self._Bbase
        return Kmat, Bmat

    def evaluate(self, consts, c: np.ndarray, s: np.ndarray, s1, s3, full: bool = False):
        """f at θ6 values given by their cos ``c`` and sin ``s`` on branches (s1, s3).

        ``c`` and ``s`` have one shape (K,); ``s1`` and ``s3`` (±1) are scalars or (K,).
        Vectors are (3, K) arrays and every cross product with a constant axis is a 3×3
        matrix product, so one call costs a fixed ~75 NumPy operations whatever K is.

        Returns
        -------
        f : ndarray (K,)
        excess : ndarray (K,)
            Reach excess of joints 1–3 (metres, 0 where the branch exists).
        t1, t2, t3 : ndarray (K,)
            Only with ``full``.
        """
        Kmat, Bmat = consts
        basis = np.empty((3, c.shape[0]))
        basis[0] = 1.0
        basis[1] = c
        basis[2] = s
        return self._evaluate(Kmat @ basis, Bmat @ basis, s1, s3, full)

    def _evaluate(self, V, G, s1, s3, full):
        # (each line is one or two NumPy calls on (K,) or (3, K) arrays: at small K the
        # cost is the number of calls, so constant axes are pre-shaped as (3, 1) columns
        # and np.outer / np.clip / np.stack, which add Python-level overhead, are avoided;
        # the arithmetic, and so every bit of the result, is that of the plain formulas)
        mul, add, sub = np.multiply, np.add, np.subtract
        cos, sin = np.cos, np.sin
        P = self._Wv @ V  # rows: v·w2⊥, v·(w1×w2), v·w1
        A1, Bb, vw1 = P[0], P[1], P[2]
        r1 = np.hypot(A1, Bb)
        rhs1 = self.delta1 - self.w12 * vw1
        m1 = r1 - np.abs(rhs1)  # > 0 where the shoulder subproblem has its two solutions
        exc = np.maximum(-m1, 0.0)
        x = rhs1 / np.maximum(r1, 1e-300)
        t1 = np.arctan2(Bb, A1) + s1 * np.arccos(np.minimum(np.maximum(x, -1.0, out=x), 1.0,
                                                            out=x))
        c1, n1 = cos(t1), sin(t1)
        w1c, w2c = self._w1c, self._w2c
        # q = R1ᵀ v + (p1 − p2), then its component ⊥ w2
        q = mul(V, c1)
        q -= mul(self._W1 @ V, n1)
        q += mul(w1c, mul(vw1, 1.0 - c1))
        q += self._p1p2c
        q -= mul(w2c, self._w2r @ q)
        D2 = np.einsum("ik,ik->k", q, q)
        D = np.sqrt(D2)
        nx, ny = self.nx3, self.ny3
        m3 = np.minimum((nx + ny) - D, D - abs(nx - ny))  # > 0 where the elbow has two
        exc += np.maximum(-m3, 0.0)
        x = (0.5 / self.r3) * (D2 - nx * nx - ny * ny)
        t3 = self.phi3 + s3 * np.arccos(np.minimum(np.maximum(x, -1.0, out=x), 1.0, out=x))
        c3, n3 = cos(t3), sin(t3)
        b3 = np.empty((3, c3.shape[0]))
        b3[0] = c3
        b3[1] = n3
        b3[2] = 1.0
        a = self._Amat @ b3  # R3 (c0 − p3) + (p3 − p2)
        a -= mul(w2c, self._w2r @ a)
        t2 = np.arctan2(np.einsum("ik,ik->k", q, self._W2 @ a), np.einsum("ik,ik->k", a, q))
        c2, n2 = cos(t2), sin(t2)
        u = self._Umat @ b3  # R3 w4
        u = add(add(mul(u, c2), mul(self._W2 @ u, n2)), mul(w2c, mul(self._w2r @ u, 1.0 - c2)))
        u = add(add(mul(u, c1), mul(self._W1 @ u, n1)), mul(w1c, mul(self._w1r @ u, 1.0 - c1)))
        f = sub(np.einsum("ik,ik->k", u, G), self.w45)
        self._m1, self._m3 = m1, m3
        if full:
            return f, exc, t1, t2, t3
        return f, exc

    # ------------------------------------------------------------------ search
    def candidates(self, R: np.ndarray, p: np.ndarray, hint6: float | None = None,
                   window: tuple[float, float] | None = None, known=None, ref=None):
        """Roots of f: a list of (θ6, branch index 0–3, family flag).

        Parameters
        ----------
        R, p : ndarray
            Target rotation (3, 3) and position (3,) in the base frame.
        hint6 : float, optional
            Preferred θ6 for the representative of a one-parameter family.
        window : (centre, half_width), optional
            Search only θ6 within ``half_width`` of ``centre`` (radians): the grid samples
            of that arc (with two more on each side) are evaluated and searched exactly as
            the whole turn would be, so every root the full search finds in the arc is
            found, at a fraction of the cost.  Returns None when the arc holds samples of
            a one-parameter family (then search the whole turn).
        known : array_like (6,), optional
            With ``window``: a solution already known (within the arc).  Its branch is
            identified from its θ1–θ3 at its own θ6, and the sign-change bracket holding it
            is left out of the result (``self.known_found`` tells whether it was), so that
            only the other roots in the arc are refined.
        ref : array_like (6,), optional
            With ``window``: keep only roots that may lie within ``half_width`` of ``ref``
            in joint space.  A bracket is left out when, on all its samples, the branch
            exists and some joint 1–3 stays farther than ``half_width + FAR_MARGIN`` from
            ``ref`` while varying by less than ``FAR_SPREAD`` across the bracket.

        Notes
        -----
        After the call, ``self.min_excess`` holds the smallest reach excess of joints 1–3
        over the circle (metres; > 0 means the wrist centre cannot be placed at all) and
        ``self.families`` the number of branches that are one-parameter families, and
        ``self.unreachable`` whether the wrist centre certainly cannot be placed for any θ6.
        """
        consts = self._pose_constants(R, p)
        n = self.grid
        Kmat, Bmat = consts
        step = 2.0 * math.pi / n
        strip = None
        if window is not None:
            centre, half = float(window[0]), float(window[1])
            k0 = math.floor((centre - half + math.pi) / step) - 2
            k1 = math.ceil((centre + half + math.pi) / step) + 2
            if k1 - k0 + 1 < n:
                strip = (k0, k1)
        kb, kt = -1, 0.0
        if strip is None:
            known = ref = None
            f, exc = self._evaluate(Kmat @ self._grid_basis, Bmat @ self._grid_basis,
                                    self._grid_s1, self._grid_s3, False)
            th = self.theta
        else:
            # the arc's samples, at the grid's own θ6 values (not wrapped: f is 2π-periodic)
            th = -math.pi + step * np.arange(strip[0], strip[1] + 1)
            n = th.shape[0]
            extra = 0 if known is None else 4  # the known root's θ6 on every branch
            basis = np.empty((3, 4 * n + extra))
            basis[0] = 1.0
            basis[1, :4 * n] = np.tile(np.cos(th), 4)
            basis[2, :4 * n] = np.tile(np.sin(th), 4)
            s1 = np.repeat(_SIGNS1, n)
            s3 = np.repeat(_SIGNS3, n)
            if extra:
                known = np.asarray(known, float)
                basis[1, 4 * n:] = math.cos(known[5])
                basis[2, 4 * n:] = math.sin(known[5])
                s1 = np.concatenate((s1, _SIGNS1))
                s3 = np.concatenate((s3, _SIGNS3))
            f, exc, t1, t2, t3 = self._evaluate(Kmat @ basis, Bmat @ basis, s1, s3, True)
            if ref is not None:
                r = np.asarray(ref, float)[:3, None]
                T123 = np.stack((t1[:4 * n], t2[:4 * n], t3[:4 * n]))
                # per sample: the joints' distance (mod 2π) to ref, and their values
                far_d = np.abs((T123 - r + math.pi) % (2.0 * math.pi) - math.pi).reshape(3, 4, n)
                far_t = T123.reshape(3, 4, n)
                far_ok = (exc[:4 * n] == 0.0).reshape(4, n)
            if extra:
                # the known root's branch: the one whose joints 1–3 at its θ6 are its own
                ang = np.stack((t1[4 * n:], t2[4 * n:], t3[4 * n:]), axis=1) - known[:3]
                ang = np.abs((ang + math.pi) % (2.0 * math.pi) - math.pi).max(axis=1)
                ok = (ang < 1e-6) & (exc[4 * n:] == 0.0)
                kb = int(np.argmin(ang)) if ok.any() else -1
                # θ6 of the known root in the arc's coordinates
                kt = known[5] + 2.0 * math.pi * round((centre - known[5]) / (2.0 * math.pi))
                f, exc = f[:4 * n], exc[:4 * n]
                self._m1, self._m3 = self._m1[:4 * n], self._m3[:4 * n]
        F = f.reshape(4, n)
        self.known_found = False
        out = []
        lo_t, hi_t, lo_f, hi_f, br = [], [], [], [], []
        absF = np.abs(F)
        valid = exc.reshape(4, n) <= 1e-12
        if strip is not None:
            if bool(np.any(absF < FAMILY_TOL)):
                return None  # a family may cross the arc: the whole turn decides
            # the arc's ends have one neighbour only: nothing is detected there
            inner = np.ones((4, n), bool)
            inner[:, 0] = inner[:, -1] = False
        # families: many samples with f ≈ 0 (a singular pose; the branch is a continuum)
        family_branches = set()
        tiny = absF < FAMILY_TOL
        for b in np.nonzero(tiny.sum(axis=1) >= FAMILY_MIN)[0].tolist():
            flat = tiny[b] & valid[b]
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
            else:
                # f vanishes along the branch, but the wrist centre is out of reach at
                # (nearly) every sample: the family shrinks to where the reach excess
                # touches zero (a UR arm with θ5 = 0 and the elbow stretched).  Its
                # representative is that point, searched on the samples' best interval.
                family_branches.add(b)
                Eb = exc.reshape(4, n)[b]
                i = int(np.argmin(Eb))
                sb = np.array([b])
                m13 = (self._m1, self._m3)  # (the grid's margins, used below)
                t_min, e_min = self._extremum(
                    lambda x: self.evaluate(consts, np.cos(x), np.sin(x), _SIGNS1[sb],
                                            _SIGNS3[sb])[1],
                    np.array([th[i] - step]), np.array([th[i] + step]), np.ones(1))
                self._m1, self._m3 = m13
                if float(e_min[0]) < TOUCH_EXC:
                    out.append((float(t_min[0]), b, True))
        self.families = len(family_branches)
        Fn = _roll(F, -1)
        sign_change = (F * Fn) < 0.0
        if strip is not None:
            sign_change[:, -1] = False
        zero = F == 0.0
        for b, i in zip(*np.nonzero(zero)):
            if b not in family_branches:
                out.append((float(th[i]), int(b), False))
        for b, i in zip(*np.nonzero(sign_change)):
            if b in family_branches:
                continue
            if known is not None and b == kb and th[i] <= kt <= th[i] + step:
                self.known_found = True
                continue
            if ref is not None and _far(far_d, far_t, far_ok, b, i, i + 1, half):
                continue
            lo_t.append(th[i])
            hi_t.append(th[i] + step)
            lo_f.append(F[b, i])
            hi_f.append(Fn[b, i])
            br.append(b)
        # Branch merges: where a branch stops existing (elbow stretched or folded, wrist
        # centre at the shoulder offset's radius) it meets its partner branch, and f has a
        # square-root end there: a root next to the merge is invisible to sign changes on
        # either branch alone.  With θ6 = θm + (θi − θm)·u², u > 0 on one branch and u < 0
        # on its partner, f is smooth in u across the merge; its roots are bracketed in u.
        M1 = self._m1.reshape(4, n)
        M3 = self._m3.reshape(4, n)
        arcs = []
        for d in (1, -1):
            nb = _roll(valid, -d)
            ends = valid & ~nb
            if strip is not None:
                ends &= inner
            for b, i in zip(*np.nonzero(ends)):
                j = (i + d) % n
                partner = b ^ 2 if M1[b, j] < 0.0 else b ^ 1
                if partner < b or b in family_branches or partner in family_branches:
                    continue  # each pair once (b is the lower branch)
                if not valid[partner, i]:
                    continue
                fb, fp = F[b, i], F[partner, i]
                if ref is not None and _far_arc(far_d, far_t, b, partner, i, j, half):
                    continue
                if fb * fp < 0.0 or min(abs(fb), abs(fp)) < MERGE_F:
                    arcs.append((b, partner, i, j, d, partner == b ^ 2))
        merges = self._merge_roots(consts, th, F, M1, M3, arcs) if arcs else []
        self.min_excess = float(exc.min())
        # between two samples the wrist centre moves at most step·radius along its circle,
        # so the excess cannot dip to 0 between samples when it exceeds twice that
        # (an arc proves nothing about the rest of the circle)
        self.unreachable = (strip is None
                            and self.min_excess > 2.0 * step * self._radius + 1e-12)
        # local minima of |f| with no sign change around them: a root where f only touches
        # zero, or two roots closer than the grid step.  A parabola through the three
        # samples estimates the extremum; only those that may reach zero are searched.
        Fp = _roll(F, 1)
        absP, absN = np.abs(Fp), np.abs(Fn)
        is_min = (absF <= absP) & (absF <= absN) & (F * Fp > 0) & (F * Fn > 0)
        curv = Fp - 2.0 * F + Fn
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            f_est = F - (Fn - Fp) ** 2 / (8.0 * curv)
            # (the parabola can be poor at this scale: a sample closer to zero than the
            # curvature term |f''|·h² is searched whatever the parabola says)
            promising = is_min & ((np.sign(F) * f_est < MIN_MARGIN * absF) | (absF < np.abs(curv)))
        if strip is not None:
            promising &= inner
        # (b, i, interval start offset, interval end offset, f at start, f at end)
        mins = [(b, i, -1, 1, Fp[b, i], Fn[b, i]) for b, i in zip(*np.nonzero(promising))
                if b not in family_branches
                and not (ref is not None and _far(far_d, far_t, far_ok, b, i - 1, i + 1, half))]
        # at a branch end, |f| decreasing towards the last valid sample: a root pair may
        # hide between it and its valid neighbour (the sample beyond is clamped)
        vn, vp = _roll(valid, -1), _roll(valid, 1)
        end_hi = valid & ~vn & vp & (absF < absP) & (F * Fp > 0) & (absF < MERGE_F)
        end_lo = valid & ~vp & vn & (absF < absN) & (F * Fn > 0) & (absF < MERGE_F)
        if strip is not None:
            end_hi &= inner
            end_lo &= inner
        mins += [(b, i, -1, 0, Fp[b, i], F[b, i]) for b, i in zip(*np.nonzero(end_hi))
                 if b not in family_branches
                 and not (ref is not None and _far(far_d, far_t, far_ok, b, i - 1, i, half))]
        mins += [(b, i, 0, 1, F[b, i], Fn[b, i]) for b, i in zip(*np.nonzero(end_lo))
                 if b not in family_branches
                 and not (ref is not None and _far(far_d, far_t, far_ok, b, i, i + 1, half))]
        if mins:
            mb = np.array([m[0] for m in mins])
            mi = np.array([m[1] for m in mins])
            sgn = np.sign(F[mb, mi])
            a_t = th[mi] + step * np.array([m[2] for m in mins])
            b_t = th[mi] + step * np.array([m[3] for m in mins])
            t_star, f_star = self._extremum(lambda x: self._f(consts, x, mb), a_t, b_t, sgn)
            for k, m in enumerate(mins):
                if sgn[k] * f_star[k] <= 0.0:
                    # the extremum crosses zero: two roots, bracket both sides
                    lo_t += [a_t[k], t_star[k]]
                    hi_t += [t_star[k], b_t[k]]
                    lo_f += [m[4], f_star[k]]
                    hi_f += [f_star[k], m[5]]
                    br += [mb[k], mb[k]]
                elif abs(f_star[k]) < TOUCH_TOL:
                    out.append((float(t_star[k]), int(mb[k]), False))
        self._brackets = None
        self.bracket_of = {}
        if lo_t:
            a = np.array(lo_t, float)
            b = np.array(hi_t, float)
            fa = np.array(lo_f, float)
            fb = np.array(hi_f, float)
            bb = np.array(br)
            self._brackets = (consts, a, b, fa, fb, bb)
            roots = self._illinois(consts, a, b, fa, fb, bb, QUICK_ITERS)
            for k, (t, b_) in enumerate(zip(roots, br)):
                self.bracket_of[len(out)] = k
                out.append((float(t), int(b_), False))
        return out + merges

    def _merge_roots(self, consts, th, F, M1, M3, arcs):
        """Roots of f on the arcs through branch merges (see :meth:`candidates`)."""
        bs = np.array([a[0] for a in arcs])
        ps = np.array([a[1] for a in arcs])
        ti = th[[a[2] for a in arcs]]
        step = th[1] - th[0]
        tj = ti + np.array([a[4] for a in arcs]) * step
        shoulder = np.array([a[5] for a in arcs])
        Mg = np.where(shoulder, M1[bs, [a[2] for a in arcs]], M3[bs, [a[2] for a in arcs]])
        Mb = np.where(shoulder, M1[bs, [a[3] for a in arcs]], M3[bs, [a[3] for a in arcs]])
        # θm: where the margin crosses 0, by regula falsi on [θi, θj]
        lo, hi, mlo, mhi = ti.copy(), tj.copy(), Mg.copy(), Mb.copy()
        for _ in range(MERGE_ITERS):
            den = mhi - mlo
            t = np.where(den != 0.0, lo - mlo * (hi - lo) / np.where(den != 0.0, den, 1.0),
                         0.5 * (lo + hi))
            self.evaluate(consts, np.cos(t), np.sin(t), _SIGNS1[bs], _SIGNS3[bs])
            m = np.where(shoulder, self._m1, self._m3)
            inside = m > 0.0
            lo, mlo = np.where(inside, t, lo), np.where(inside, m, mlo)
            hi, mhi = np.where(inside, hi, t), np.where(inside, mhi, m)
            mhi = np.where(inside, 0.5 * mhi, mhi)  # Illinois
            mlo = np.where(inside, mlo, 0.5 * mlo)
        tm = lo  # the last point known to be inside: both branches exist there

        def f_arc(u):
            t = tm + (ti - tm) * u * u
            b = np.where(u >= 0.0, bs, ps)
            return self.evaluate(consts, np.cos(t), np.sin(t), _SIGNS1[b], _SIGNS3[b])[0]

        f_pos, f_neg = F[bs, [a[2] for a in arcs]], F[ps, [a[2] for a in arcs]]
        f0 = f_arc(np.zeros(len(arcs)))
        lo_u, hi_u, flo, fhi, idx = [], [], [], [], []
        out = []

        def bracket(k, a, b, fa_, fb_):
            lo_u.append(a)
            hi_u.append(b)
            flo.append(fa_)
            fhi.append(fb_)
            idx.append(k)

        # Each half of an arc (u < 0: the partner branch, u > 0: branch b) is sampled at
        # ARC_SUB more points: a root pair inside a half (f bulging towards zero between
        # the merge and the last grid sample) shows there as sign changes or a promising
        # minimum.  A half whose ends differ in sign and that shows nothing more keeps the
        # single bracket over the whole half.
        cross_neg = f_neg * f0 <= 0.0
        cross_pos = f0 * f_pos < 0.0
        flat = [k for k in range(len(arcs)) if not (cross_neg[k] or cross_pos[k])
                and abs(f0[k]) < MIN_MARGIN * min(abs(f_neg[k]), abs(f_pos[k]))]
        flat_set = set(flat)  # f dips towards zero at the merge: search its extremum
        halves = [(k, side) for k in range(len(arcs)) if k not in flat_set
                  for side in (-1.0, 1.0)]
        ext = []  # (half, sample) of the halves' promising minima
        if halves:
            hk = np.array([h[0] for h in halves])
            side = np.array([h[1] for h in halves])
            U = np.concatenate((np.zeros((len(halves), 1)), side[:, None] * ARC_SUB[None, :],
                                side[:, None]), axis=1)  # from the merge outwards
            kk, uu = np.repeat(hk, len(ARC_SUB)), U[:, 1:-1].ravel()
            t = tm[kk] + (ti[kk] - tm[kk]) * uu * uu
            b = np.where(uu >= 0.0, bs[kk], ps[kk])
            V = np.empty(U.shape)
            V[:, 0] = f0[hk]
            V[:, 1:-1] = self.evaluate(consts, np.cos(t), np.sin(t), _SIGNS1[b],
                                       _SIGNS3[b])[0].reshape(len(halves), -1)
            V[:, -1] = np.where(side > 0.0, f_pos[hk], f_neg[hk])
            changes, minima = _half_tests(V)
            for h, (k, sd) in enumerate(halves):
                crossed = cross_neg[k] if sd < 0.0 else cross_pos[k]
                if crossed and changes[h].sum() == 1 and not minima[h].any():
                    if sd < 0.0:
                        bracket(k, -1.0, 0.0, f_neg[k], f0[k])
                    else:
                        bracket(k, 0.0, 1.0, f0[k], f_pos[k])
                    continue
                for m in np.nonzero(changes[h])[0]:
                    lo_, hi_ = sorted(((U[h, m], V[h, m]), (U[h, m + 1], V[h, m + 1])))
                    bracket(k, lo_[0], hi_[0], lo_[1], hi_[1])
                ext += [(h, m) for m in np.nonzero(minima[h])[0]]
        if flat:
            fl = np.array(flat)
            sgn = np.sign(f0[fl])

            def f_sub(u):
                t = tm[fl] + (ti[fl] - tm[fl]) * u * u
                b = np.where(u >= 0.0, bs[fl], ps[fl])
                return self.evaluate(consts, np.cos(t), np.sin(t), _SIGNS1[b], _SIGNS3[b])[0]

            u_star, f_star = self._extremum(f_sub, -np.ones(len(fl)), np.ones(len(fl)), sgn)
            for m, k in enumerate(flat):
                if sgn[m] * f_star[m] <= 0.0:
                    bracket(k, -1.0, float(u_star[m]), f_neg[k], f_star[m])
                    bracket(k, float(u_star[m]), 1.0, f_star[m], f_pos[k])
                elif abs(f_star[m]) < TOUCH_TOL:
                    u = float(u_star[m])
                    out.append((float(tm[k] + (ti[k] - tm[k]) * u * u),
                                int(bs[k] if u >= 0.0 else ps[k]), False))
        if ext:
            mh = np.array([x[0] for x in ext])
            mm = np.array([x[1] for x in ext])
            k_ = hk[mh]
            ua, ub = U[mh, mm], U[mh, mm + 2]  # the minimum's neighbours
            fa_, fb_ = V[mh, mm], V[mh, mm + 2]
            swap = ua > ub
            a0, b0 = np.where(swap, ub, ua), np.where(swap, ua, ub)
            fa0, fb0 = np.where(swap, fb_, fa_), np.where(swap, fa_, fb_)
            sgn = np.sign(V[mh, mm + 1])

            def f_half(u):
                t = tm[k_] + (ti[k_] - tm[k_]) * u * u
                b = np.where(u >= 0.0, bs[k_], ps[k_])
                return self.evaluate(consts, np.cos(t), np.sin(t), _SIGNS1[b], _SIGNS3[b])[0]

            u_star, f_star = self._extremum(f_half, a0, b0, sgn)
            for m, k in enumerate(k_.tolist()):
                if sgn[m] * f_star[m] <= 0.0:
                    bracket(k, float(a0[m]), float(u_star[m]), fa0[m], f_star[m])
                    bracket(k, float(u_star[m]), float(b0[m]), f_star[m], fb0[m])
                elif abs(f_star[m]) < TOUCH_TOL:
                    u = float(u_star[m])
                    out.append((float(tm[k] + (ti[k] - tm[k]) * u * u),
                                int(bs[k] if u >= 0.0 else ps[k]), False))
        if not lo_u:
            return out
        a_ = np.array(lo_u)
        b_ = np.array(hi_u)
        fa = np.array(flo)
        fb = np.array(fhi)
        sel = np.array(idx)
        tm_s, ti_s, bs_s, ps_s = tm[sel], ti[sel], bs[sel], ps[sel]
        for _ in range(ARC_ITERS):
            u = b_ - fb * (b_ - a_) / np.where(fb != fa, fb - fa, 1.0)
            t = tm_s + (ti_s - tm_s) * u * u
            bb = np.where(u >= 0.0, bs_s, ps_s)
            fu = self.evaluate(consts, np.cos(t), np.sin(t), _SIGNS1[bb], _SIGNS3[bb])[0]
            left = fa * fu < 0.0
            b_, fb = np.where(left, u, b_), np.where(left, fu, fb)
            a_, fa = np.where(left, a_, u), np.where(left, fa, fu)
            fa = np.where(left, 0.5 * fa, fa)
            fb = np.where(left, fb, 0.5 * fb)
            if float(np.max(np.abs(fu))) < ROOT_TOL:
                break
        u = np.where(np.abs(fa) < np.abs(fb), a_, b_)
        t = tm_s + (ti_s - tm_s) * u * u
        bb = np.where(u >= 0.0, bs_s, ps_s)
        return out + [(float(x), int(y), False) for x, y in zip(t, bb)]

    def refine(self, indices) -> np.ndarray:
        """Refine the roots of the last :meth:`candidates` call with these indices to full
        precision (|f| < ROOT_TOL); candidates that were not bracketed keep their θ6."""
        consts, a, b, fa, fb, bb = self._brackets
        ks = np.array([self.bracket_of[i] for i in indices], int)
        return self._illinois(consts, a[ks], b[ks], fa[ks], fb[ks], bb[ks], REFINE_ITERS)

    def _f(self, consts, t: np.ndarray, b: np.ndarray) -> np.ndarray:
        return self.evaluate(consts, np.cos(t), np.sin(t), _SIGNS1[b], _SIGNS3[b])[0]

    def _illinois(self, consts, a, b, fa, fb, br, iters):
        """Vectorised Illinois (modified regula falsi) on brackets [a, b], at most ``iters`` steps."""
        side = np.zeros(a.shape, int)
        for _ in range(iters):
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

    def _extremum(self, fun, a, b, sgn):
        """Golden-section search for the extremum of f towards zero (min of sgn·f) on [a, b].

        Stops early once every search has crossed zero (then a root pair is bracketed).
        """
        gr = 0.6180339887498949
        x1 = b - gr * (b - a)
        x2 = a + gr * (b - a)
        f1 = sgn * fun(x1)
        f2 = sgn * fun(x2)
        for _ in range(MIN_ITERS):
            left = f1 < f2  # the minimum lies in [a, x2]
            b = np.where(left, x2, b)
            a = np.where(left, a, x1)
            nx1 = np.where(left, b - gr * (b - a), x2)
            nx2 = np.where(left, x1, a + gr * (b - a))
            fn = sgn * fun(np.where(left, nx1, nx2))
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
        Bmat = consts[1]
        undo = [(w, np.cos(t), -np.sin(t)) for w, t in ((w1, t1), (w2, t2), (w3, t3))]

        def undo123(x, y, z):
            for w, c, sn in undo:
                x, y, z = _rodrigues(*w, c, sn, x, y, z)
            return x, y, z

        g = tuple(Bmat[i, 0] + c6 * Bmat[i, 1] + s6 * Bmat[i, 2] for i in range(3))  # R_G w5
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


def _half_tests(V: np.ndarray, margin: float = None, slack: float = 0.0):
    """Sign changes and promising minima among the samples of arc halves.

    ``V`` (H, n): f at equally spaced u along each half, from the merge outwards.  Returns
    ``changes`` (H, n − 1), a sign change between samples m and m + 1, and ``minima``
    (H, n − 2), an interior sample m + 1 whose |f| is a local minimum without a sign change
    and whose parabola through it and its neighbours comes within ``margin`` (default
    :data:`MIN_MARGIN`) of its value from zero — the tests the θ6 grid applies.  ``slack``
    widens the minimum test relatively (for a caller that must catch every case the exact
    test could take, under round-off).
    """
    margin = MIN_MARGIN if margin is None else margin
    changes = V[:, :-1] * V[:, 1:] < 0.0
    P, C, N = V[:, :-2], V[:, 1:-1], V[:, 2:]
    aC = np.abs(C)
    is_min = ((aC <= np.abs(P) * (1.0 + slack)) & (aC <= np.abs(N) * (1.0 + slack))
              & (C * P > 0.0) & (C * N > 0.0))
    curv = P - 2.0 * C + N
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        f_est = C - (N - P) ** 2 / (8.0 * curv)
        minima = is_min & (np.sign(C) * f_est < margin * aC)
    return changes, minima


def _roll(A: np.ndarray, shift: int) -> np.ndarray:
    """``np.roll(A, shift, axis=1)`` for shift ±1, without np.roll's Python overhead."""
    if shift == -1:
        return np.concatenate((A[:, 1:], A[:, :1]), axis=1)
    return np.concatenate((A[:, -1:], A[:, :-1]), axis=1)


def _far(dist, ang, ok, b, i0, i1, half) -> bool:
    """Whether no root in samples i0..i1 of branch b can lie within ``half`` of the
    reference (see ``OffsetScan.candidates``, ``ref``)."""
    if not ok[b, i0:i1 + 1].all():
        return False
    for j in range(3):
        a = ang[j, b, i0:i1 + 1]
        spread = abs((float(a.max() - a.min()) + math.pi) % (2.0 * math.pi) - math.pi)
        if float(dist[j, b, i0:i1 + 1].min()) > half + FAR_MARGIN and spread < FAR_SPREAD:
            return True
    return False


def _far_arc(dist, ang, b, partner, i, j, half) -> bool:
    """Whether no root on the arc through the merge of branches b and ``partner`` (valid
    sample i, clamped sample j) can lie within ``half`` of the reference.  Towards a merge
    each joint moves monotonically to its value there, which the clamped sample j takes,
    so its values on the arc lie between those at i on both branches and at j."""
    for k in range(3):
        d = (dist[k, b, i], dist[k, partner, i], dist[k, b, j], dist[k, partner, j])
        if min(d) <= half + FAR_MARGIN:
            continue
        a = np.array((ang[k, b, i], ang[k, partner, i], ang[k, b, j], ang[k, partner, j]))
        a = (a - a[0] + math.pi) % (2.0 * math.pi) - math.pi
        if float(a.max() - a.min()) < FAR_SPREAD:
            return True
    return False


def _skew(w: np.ndarray) -> np.ndarray:
    """The matrix of x ↦ w × x."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _rot_matrix(w: np.ndarray, k: np.ndarray, extra: np.ndarray) -> np.ndarray:
    """Columns (cos, sin, constant) of R(w, θ)·k + extra."""
    par = float(w @ k) * w
    return np.column_stack([k - par, np.cross(w, k), par + extra])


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
