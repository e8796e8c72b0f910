"""Vectorised forward kinematics and Jacobian from the product of exponentials.

The arm's screw axes at q = 0 (``arm.screw_axes``, base frame) and its home pose
``M = arm.fk(zeros)`` give

    fk(q) = exp([S1] q1) · … · exp([S6] q6) · M,

which :class:`POE` evaluates for many joint vectors at once with NumPy only.  Everything is
written component by component on (K,) arrays: a rotation is nine arrays, a vector three,
and the constant parts (axis directions, points on the axes, the home pose) are folded in
as Python floats, so that multiplications by 0 and 1 of axis-aligned joints cost nothing
and no (K, 3) temporaries or ``np.cross`` calls appear.

Conventions are those of :class:`~offsetik.model.Arm`: poses of the tip in the base frame,
the geometric Jacobian expressed in the base frame at the tip's origin, linear part first
(``[v; ω] = J(q) · dq``).

:func:`log3` is the SO(3) logarithm in the same component-wise form, written after
Pinocchio's ``log3`` (same renormalisation, same branches) so that a Newton iteration built
on it follows the per-pose solver step for step.
"""

from __future__ import annotations

import math
import weakref

import numpy as np

from .errors import InvalidInputError

__all__ = ["POE", "fk", "fk_jacobian", "jacobian", "log3", "poe_of"]

#: Constants (axis components, points, home pose entries) smaller than this in magnitude
#: are taken as exact zeros (they come from cos(π/2)-like round-off in the URDF origins).
SNAP = 1e-15

_EPS = float(np.finfo(float).eps)
#: Pinocchio's TaylorSeriesExpansion<double>::precision<2>() = eps^(1/3).
_PREC2 = _EPS ** (1.0 / 3.0)


# --------------------------------------------------------------------------- algebra
# Entries are either Python floats (constants, folded) or symbols/arrays.  The kinematics
# below is traced once per arm with symbols (:class:`_Sym`), which records straight-line
# NumPy code with every constant folded in; the recorded function is what runs.
class _Sym:
    """A named (K,) array in generated code; arithmetic on it emits code lines."""

    __slots__ = ("name",)

    def __init__(self, name: str):
        self.name = name

    def __repr__(self) -> str:
        return self.name


class _Tape:
    def __init__(self):
        self.lines: list[str] = []
        self.n = 0

    def emit(self, expr: str) -> _Sym:
        name = f"t{self.n}"
        self.n += 1
        self.lines.append(f"    {name} = {expr}")
        return _Sym(name)


_TAPE: list = [None]


def _is_const(x) -> bool:
    return isinstance(x, float)


def _lit(x) -> str:
    return repr(float(x)) if _is_const(x) else x.name


def _op(a, b, sym: str):
    tape = _TAPE[0]
    if isinstance(a, _Sym) or isinstance(b, _Sym):
        return tape.emit(f"{_lit(a)} {sym} {_lit(b)}")
    if sym == "+":
        return a + b
    if sym == "-":
        return a - b
    return a * b


def _neg(a):
    if isinstance(a, _Sym):
        return _TAPE[0].emit(f"-{a.name}")
    return -a


def _add(a, b):
    if _is_const(a):
        if a == 0.0:
            return b
        if _is_const(b):
            return a + b
    elif _is_const(b) and b == 0.0:
        return a
    return _op(a, b, "+")


def _sub(a, b):
    if _is_const(b):
        if b == 0.0:
            return a
        if _is_const(a):
            return a - b
    elif _is_const(a) and a == 0.0:
        return _neg(b)
    return _op(a, b, "-")


def _mul(a, b):
    if _is_const(a):
        if _is_const(b):
            return a * b
        if a == 0.0:
            return 0.0
        if a == 1.0:
            return b
        if a == -1.0:
            return _neg(b)
        return _op(a, b, "*")
    if _is_const(b):
        if b == 0.0:
            return 0.0
        if b == 1.0:
            return a
        if b == -1.0:
            return _neg(a)
    return _op(a, b, "*")


def _lin(xs, ks):
    """Σ k_i x_i for constant coefficients ``ks`` (terms with k = 0 or x = 0 skipped)."""
    out = 0.0
    for x, k in zip(xs, ks):
        if k == 0.0:
            continue
        out = _add(out, _mul(x, k))
    return out


def _dot3(a, b):
    return _add(_add(_mul(a[0], b[0]), _mul(a[1], b[1])), _mul(a[2], b[2]))


def _cross3(a, b):
    return (
        _sub(_mul(a[1], b[2]), _mul(a[2], b[1])),
        _sub(_mul(a[2], b[0]), _mul(a[0], b[2])),
        _sub(_mul(a[0], b[1]), _mul(a[1], b[0])),
    )


def _free_dead(lines: list, ret: str) -> list:
    """Insert ``del`` statements after the last use of each temporary, so that the
    generated code keeps only live arrays (NumPy then reuses their memory)."""
    import re

    pat = re.compile(r"\bt\d+\b")
    last = {}
    for k, line in enumerate(lines):
        lhs, rhs = line.split(" = ", 1)
        for name in pat.findall(rhs):
            last[name] = k
    keep = set(pat.findall(ret))
    out = []
    for k, line in enumerate(lines):
        out.append(line)
        lhs = line.split(" = ", 1)[0].strip()
        dead = [n for n, j in last.items() if j == k and n not in keep]
        if lhs not in last and lhs not in keep:
            dead.append(lhs)
        if dead:
            out.append("    del " + ", ".join(sorted(set(dead))))
    return out


def _snap(x: float) -> float:
    x = float(x)
    return 0.0 if abs(x) < SNAP else x


def _full(x, k: int) -> np.ndarray:
    """An entry as a (k,) array (constants broadcast)."""
    if _is_const(x):
        return np.full(k, x)
    return x


# --------------------------------------------------------------------------- model
class POE:
    """Product-of-exponentials kinematics of a 6R arm, vectorised over joint vectors.

    Parameters
    ----------
    screws : ndarray, shape (6, 6)
        Space-frame screw axes at q = 0, columns (v, ω), base frame.  ω is the axis
        direction (normalised here; a non-unit ω scales the joint angle).
    home : ndarray, shape (4, 4)
        Tip pose at q = 0.
    """

    def __init__(self, screws, home):
        S = np.asarray(screws, dtype=float)
        M = np.asarray(home, dtype=float)
        if S.shape != (6, 6) or M.shape != (4, 4):
            raise InvalidInputError(f"POE needs (6, 6) screws and a (4, 4) home pose, got {S.shape}, {M.shape}")
        self.n = 6
        self.w = []  # unit axes
        self.pt = []  # point of each axis closest to the base origin
        self.scale = []  # |ω|
        self._rot = []  # per joint: 3×3 of (a, b, d): Rot = a + b cos + d sin
        for i in range(6):
            v, om = S[:3, i], S[3:, i]
            nrm = float(np.linalg.norm(om))
            if nrm < 1e-12:
                raise InvalidInputError(f"screw axis {i + 1} has no rotation part: offsetik handles revolute joints only")
            w = om / nrm
            p = np.cross(w, v / nrm)
            wt = tuple(_snap(x) for x in w)
            self.w.append(wt)
            self.pt.append(tuple(_snap(x) for x in p))
            self.scale.append(nrm)
            wx, wy, wz = wt
            skew = ((0.0, -wz, wy), (wz, 0.0, -wx), (-wy, wx, 0.0))
            coeffs = []
            for j in range(3):
                row = []
                for k in range(3):
                    ww = wt[j] * wt[k]
                    row.append((_snap(ww), _snap((1.0 if j == k else 0.0) - ww), _snap(skew[j][k])))
                coeffs.append(tuple(row))
            self._rot.append(tuple(coeffs))
        self.RM = tuple(tuple(_snap(x) for x in M[j, :3]) for j in range(3))
        self.pM = tuple(_snap(x) for x in M[:3, 3])
        self.home = M.copy()
        self.screws = S.copy()
        self._fns: dict = {}

    @classmethod
    def from_arm(cls, arm) -> POE:
        """The POE model of an :class:`~offsetik.model.Arm` (its screw axes and home pose)."""
        return cls(arm.screw_axes, arm.fk(np.zeros(6)))

    # ------------------------------------------------------------------ core
    def evaluate(self, qs, jacobian: bool = True):
        """Component-wise FK (and Jacobian) for joint angles given as 6 arrays of shape (K,).

        Parameters
        ----------
        qs : sequence of 6 ndarrays (K,)
            Joint angles, one array per joint (a (6, K) array works).
        jacobian : bool
            Also compute the Jacobian.

        Returns
        -------
        R : 3 × 3 nested tuple of entries
            Tip rotation (entries are (K,) arrays or float constants).
        p : 3-tuple of entries
            Tip position.
        J : 6 × 6 nested tuple of entries, or None
            Rows (v_x, v_y, v_z, ω_x, ω_y, ω_z), columns joints.
        """
        fn = self._fns.get(jacobian)
        if fn is None:
            fn = self._fns[jacobian] = self._compile(jacobian)
        return fn(qs[0], qs[1], qs[2], qs[3], qs[4], qs[5])

    def _compile(self, jacobian: bool):
        """Trace the kinematics with symbols and compile the straight-line NumPy code."""
        tape = _Tape()
        _TAPE[0] = tape
        try:
            cs = []
            for i in range(6):
                arg = f"q{i}" if self.scale[i] == 1.0 else f"q{i} * {self.scale[i]!r}"
                cs.append((tape.emit(f"_cos({arg})"), tape.emit(f"_sin({arg})")))
            R, p, J = self._trace(cs, jacobian)
        finally:
            _TAPE[0] = None
        lit = lambda x: repr(float(x)) if _is_const(x) else x.name
        Rs = "(" + ", ".join("(" + ", ".join(lit(x) for x in row) + ",)" for row in R) + ",)"
        ps = "(" + ", ".join(lit(x) for x in p) + ",)"
        Js = "None" if J is None else (
            "(" + ", ".join("(" + ", ".join(lit(x) for x in row) + ",)" for row in J) + ",)")
        ret = f"    return {Rs}, {ps}, {Js}"
        code = "def _kin(q0, q1, q2, q3, q4, q5):\n" + "\n".join(_free_dead(tape.lines, ret)) + \
            "\n" + ret + "\n"
        scope = {"_cos": np.cos, "_sin": np.sin}
        # straight-line arithmetic generated above from the arm's constants (no input text)
        exec(compile(code, f"<offsetik.poe kinematics jacobian={jacobian}>", "exec"), scope)  # noqa: S102
        fn = scope["_kin"]
        fn.source = code
        return fn

    def _trace(self, cs, jacobian: bool):
        """The product of exponentials on entries (floats or symbols); see :meth:`evaluate`."""
        R = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
        t = (0.0, 0.0, 0.0)
        axes = []
        points = []
        for i in range(6):
            w, pt, rc = self.w[i], self.pt[i], self._rot[i]
            c, s = cs[i]
            if jacobian:
                axes.append(tuple(_lin(R[j], w) for j in range(3)))
            # point of axis i in the current frame: R_{i-1} pt + t_{i-1}
            pp = tuple(_add(_lin(R[j], pt), t[j]) for j in range(3))
            if jacobian:
                points.append(pp)
            Rn = []
            for j in range(3):
                row = []
                for k in range(3):
                    a = _lin(R[j], (rc[0][k][0], rc[1][k][0], rc[2][k][0]))
                    b = _lin(R[j], (rc[0][k][1], rc[1][k][1], rc[2][k][1]))
                    d = _lin(R[j], (rc[0][k][2], rc[1][k][2], rc[2][k][2]))
                    row.append(_add(_add(a, _mul(b, c)), _mul(d, s)))
                Rn.append(tuple(row))
            R = tuple(Rn)
            # t_i = p' − R_i pt (exp fixes the points of its own axis)
            t = tuple(_sub(pp[j], _lin(R[j], pt)) for j in range(3))
        p_tip = tuple(_add(_lin(R[j], self.pM), t[j]) for j in range(3))
        R_tip = tuple(
            tuple(_lin(R[j], (self.RM[0][k], self.RM[1][k], self.RM[2][k])) for k in range(3))
            for j in range(3)
        )
        if not jacobian:
            return R_tip, p_tip, None
        lin_cols = []
        for i in range(6):
            r = tuple(_sub(p_tip[j], points[i][j]) for j in range(3))
            lin_cols.append(_cross3(axes[i], r))
        J = tuple(
            tuple((lin_cols[i][j] if j < 3 else axes[i][j - 3]) for i in range(6))
            for j in range(6)
        )
        return R_tip, p_tip, J

    # ------------------------------------------------------------------ arrays
    def _columns(self, q):
        try:
            Q = np.asarray(q, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"q must be an (N, 6) array of joint angles, got {type(q).__name__}") from exc
        single = Q.ndim == 1
        if single:
            Q = Q[None, :]
        if Q.ndim != 2 or Q.shape[1] != 6:
            raise InvalidInputError(f"q must have shape (N, 6) or (6,), got {np.shape(q)}")
        if not np.isfinite(Q).all():
            raise InvalidInputError("q contains NaN or inf")
        cols = [np.ascontiguousarray(Q[:, i]) for i in range(6)]
        return cols, Q.shape[0], single

    def fk(self, q) -> np.ndarray:
        """Tip poses for joint vectors ``q`` (N, 6) → (N, 4, 4) (a (6,) q gives (4, 4))."""
        cols, k, single = self._columns(q)
        R, p, _ = self.evaluate(cols, jacobian=False)
        T = _assemble_T(R, p, k)
        return T[0] if single else T

    def jacobian(self, q) -> np.ndarray:
        """Geometric Jacobians (N, 6, 6): base frame, at the tip, linear part first."""
        cols, k, single = self._columns(q)
        _, _, J = self.evaluate(cols, jacobian=True)
        out = _assemble(J, k, 6, 6)
        return out[0] if single else out

    def fk_jacobian(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Both :meth:`fk` and :meth:`jacobian` from one pass."""
        cols, k, single = self._columns(q)
        R, p, J = self.evaluate(cols, jacobian=True)
        T = _assemble_T(R, p, k)
        Jo = _assemble(J, k, 6, 6)
        return (T[0], Jo[0]) if single else (T, Jo)


def _assemble(E, k: int, rows: int, cols: int) -> np.ndarray:
    out = np.empty((k, rows, cols))
    for i in range(rows):
        for j in range(cols):
            out[:, i, j] = E[i][j]
    return out


def _assemble_T(R, p, k: int) -> np.ndarray:
    T = np.zeros((k, 4, 4))
    for i in range(3):
        for j in range(3):
            T[:, i, j] = R[i][j]
        T[:, i, 3] = p[i]
    T[:, 3, 3] = 1.0
    return T


# --------------------------------------------------------------------------- per arm
_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def poe_of(arm) -> POE:
    """The :class:`POE` model of ``arm``, built once and cached per arm object."""
    model = _CACHE.get(arm)
    if model is None:
        model = POE.from_arm(arm)
        _CACHE[arm] = model
    return model


def fk(arm, q) -> np.ndarray:
    """Vectorised ``arm.fk``: (N, 6) joint vectors → (N, 4, 4) poses of the tip in the base frame."""
    return poe_of(arm).fk(q)


def jacobian(arm, q) -> np.ndarray:
    """Vectorised ``arm.jacobian``: (N, 6) → (N, 6, 6), base frame at the tip, linear part first."""
    return poe_of(arm).jacobian(q)


def fk_jacobian(arm, q) -> tuple[np.ndarray, np.ndarray]:
    """Both at once: ((N, 4, 4), (N, 6, 6))."""
    return poe_of(arm).fk_jacobian(q)


# --------------------------------------------------------------------------- SO(3) log
def log3(R):
    """Component-wise SO(3) logarithm, following Pinocchio's ``log3``.

    Parameters
    ----------
    R : 3 × 3 nested sequence of (K,) arrays
        Rotation matrices (rows of entries).

    Returns
    -------
    (x, y, z) : tuple of 3 ndarrays (K,)
        The rotation vectors (angle in [0, π]).

    Notes
    -----
    As in Pinocchio, the matrix is first re-orthonormalised (columns 0 and 1 normalised,
    column 2 = c0 × c1, column 0 = c1 × c2); the angle is acos((tr − 1)/2) away from 0 and
    π, with series near them, and the axis near π is read from the largest diagonal term.
    """
    (r00, r01, _), (r10, r11, _), (r20, r21, _) = R  # column 2 is rebuilt from 0 and 1
    # renormalise: columns c0 = (r00, r10, r20), c1 = (r01, r11, r21)
    n0 = np.sqrt(r00 * r00 + r10 * r10 + r20 * r20)
    a0, a1, a2 = r00 / n0, r10 / n0, r20 / n0
    n1 = np.sqrt(r01 * r01 + r11 * r11 + r21 * r21)
    b0, b1, b2 = r01 / n1, r11 / n1, r21 / n1
    c0 = a1 * b2 - a2 * b1
    c1 = a2 * b0 - a0 * b2
    c2 = a0 * b1 - a1 * b0
    a0 = b1 * c2 - b2 * c1
    a1 = b2 * c0 - b0 * c2
    a2 = b0 * c1 - b1 * c0
    # Rn = [[a0, b0, c0], [a1, b1, c1], [a2, b2, c2]]
    tr = a0 + b1 + c2
    cos_value = (tr - 1.0) / 2.0
    acos_exp = np.sqrt(2.0 * (1.0 - cos_value) + _EPS * _EPS)
    with np.errstate(invalid="ignore"):
        theta = np.where(
            tr <= 3.0 - _PREC2,
            np.where(tr >= -1.0 + _PREC2, np.arccos(np.clip(cos_value, -1.0, 1.0)), math.pi - acos_exp),
            acos_exp,
        )
    ax = 0.5 * (b2 - c1)  # (R21 − R12)/2
    ay = 0.5 * (c0 - a2)  # (R02 − R20)/2
    az = 0.5 * (a1 - b0)  # (R10 − R01)/2
    nsq = ax * ax + ay * ay + az * az
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(theta >= _PREC2, theta / np.sin(theta),
                     1.0 + nsq / 6.0 + nsq * nsq * 3.0 / 40.0)
    x, y, z = t * ax, t * ay, t * az
    sing = cos_value < -1.0 + _PREC2
    if np.any(sing):
        idx = np.nonzero(sing)[0]
        Rn = np.empty((idx.size, 3, 3))
        for (i, j), e in zip(((0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (1, 2), (2, 0), (2, 1), (2, 2)),
                             (a0, b0, c0, a1, b1, c1, a2, b2, c2)):
            Rn[:, i, j] = e[idx]
        v = _log3_singular(Rn)
        x = x.copy()
        y = y.copy()
        z = z.copy()
        x[idx], y[idx], z[idx] = v[:, 0], v[:, 1], v[:, 2]
    return x, y, z


def _log3_singular(Rn: np.ndarray) -> np.ndarray:
    """Pinocchio's θ ≈ π branch of log3 for (m, 3, 3) re-orthonormalised matrices."""
    tr = Rn[:, 0, 0] + Rn[:, 1, 1] + Rn[:, 2, 2]
    out = np.empty((Rn.shape[0], 3))
    for m in range(Rn.shape[0]):
        R = Rn[m]
        val = 2.0 * np.diag(R) - tr[m] + 1.0
        res = []
        for i0 in range(3):
            i1, i2 = (i0 + 1) % 3, (i0 + 2) % 3
            s = math.sqrt(val[i0] + _EPS + _EPS * _EPS) * (1.0 if R[i2, i1] >= R[i1, i2] else -1.0)
            axis = np.zeros(3)
            axis[i0] = s / 2.0
            axis[i1] = 1.0 / (2 * s) * (R[i1, i0] + R[i0, i1])
            axis[i2] = 1.0 / (2 * s) * (R[i2, i0] + R[i0, i2])
            w = 1.0 / (2 * s) * (R[i2, i1] - R[i1, i2])
            nrm = math.sqrt(float(axis @ axis))
            angle = 2.0 * math.atan2(nrm, w)
            res.append((angle, axis / nrm))
        if val[0] >= val[1]:
            k = 0 if val[0] >= val[2] else 2
        else:
            k = 1 if val[1] >= val[2] else 2
        angle, axis = res[k]
        out[m] = angle * axis
    return out
