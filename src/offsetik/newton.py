"""Newton iteration on the real arm (the paper's Eqs. 11–20).

Each iteration: forward kinematics and the frame Jacobian from Pinocchio in one call
(``computeFrameJacobian``, LOCAL_WORLD_ALIGNED: expressed in the world frame at the tip),
the error ``dX = [dP; dAng]`` with ``dAng = R_s · log(R_sᵀ R_d)`` (the equivalent
angle-axis, robust at φ → 0 and φ → π through Pinocchio's ``log3``), and the step
``dθ = J⁻¹ dX`` from an LU factorisation that is reused across calls.  Near a
singularity (reciprocal condition number below :data:`RCOND_MIN`) the step is a damped
least-squares one instead.  Steps are capped at :data:`MAX_STEP` radians so that a far
seed cannot jump across branches.

The loop stops when ``e = ‖dP‖ + ‖dAng‖ < tol`` (metres + radians) or after ``max_iter``.
Nothing is allocated per iteration beyond the small arrays Pinocchio returns.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["MAX_STEP", "Newton", "RCOND_MIN"]

#: Largest joint step (radians, max norm) taken in one iteration.
MAX_STEP = 0.5
#: Below this reciprocal condition number the Jacobian is treated as singular.
RCOND_MIN = 1e-9
#: Above this error (metres + radians) each step is checked against MAX_STEP.
_CHECK_STEP = 0.05
#: Damping of the least-squares step near singularities (metres/radians).
DAMPING = 1e-4


class Newton:
    """Newton solver bound to one arm; build once, call :meth:`solve` per pose.

    Parameters
    ----------
    arm : Arm
        The arm (its Pinocchio model and data are reused).
    """

    def __init__(self, arm):
        import eigenpy
        import pinocchio as pin

        self.arm = arm
        self._pin = pin
        self._model = arm.model
        self._data = arm.data
        self._fid = arm._tip_id
        self._lwa = pin.LOCAL_WORLD_ALIGNED
        self._plain = arm._plain
        self._lu = eigenpy.PartialPivLU(np.eye(6))
        self._dx = np.zeros(6)
        self._eye6 = np.eye(6)

    def rcond(self, q) -> float:
        """Reciprocal condition number (LU estimate) of the Jacobian at ``q``."""
        pin = self._pin
        arm = self.arm
        if self._plain:
            J = pin.computeFrameJacobian(self._model, self._data, q, self._fid, self._lwa)
        else:
            J = pin.computeFrameJacobian(self._model, self._data, arm._to_pin(q), self._fid,
                                         self._lwa)[:, arm._idx_v]
        self._lu.compute(J)
        return float(self._lu.rcond())

    def solve(self, q0, Rt: np.ndarray, pt: np.ndarray, tol: float = 1e-10,
              max_iter: int = 30):
        """Iterate from ``q0`` towards the world-frame target (``Rt``, ``pt``).

        Parameters
        ----------
        q0 : ndarray, shape (6,)
            Start configuration (radians); not modified.
        Rt : ndarray, shape (3, 3)
            Target rotation in Pinocchio's world frame.
        pt : ndarray, shape (3,)
            Target position in Pinocchio's world frame (metres).
        tol : float
            Stop when ‖dP‖ + ‖dAng‖ < tol (metres + radians).
        max_iter : int
            Largest number of steps.

        Returns
        -------
        q : ndarray, shape (6,)
            Final configuration (not wrapped).
        iterations : int
            Steps taken.
        position_error : float
            ‖dP‖ at ``q`` (metres).
        orientation_error : float
            ‖dAng‖ at ``q`` (radians).
        """
        pin = self._pin
        model, data, fid, lwa = self._model, self._data, self._fid, self._lwa
        arm = self.arm
        q = np.array(q0, dtype=float)
        dx = self._dx
        lu = self._lu
        log3 = pin.log3
        it = 0
        while True:
            if self._plain:
                J = pin.computeFrameJacobian(model, data, q, fid, lwa)
            else:
                J = pin.computeFrameJacobian(model, data, arm._to_pin(q), fid, lwa)[:, arm._idx_v]
            M = data.oMf[fid]
            R = M.rotation
            dp = pt - M.translation
            rv = log3(R.T @ Rt)
            perr = math.sqrt(dp[0] * dp[0] + dp[1] * dp[1] + dp[2] * dp[2])
            oerr = math.sqrt(rv[0] * rv[0] + rv[1] * rv[1] + rv[2] * rv[2])
            if perr + oerr < tol or it >= max_iter:
                return q, it, perr, oerr
            dx[:3] = dp
            dx[3:] = R @ rv
            lu.compute(J)
            if lu.rcond() > RCOND_MIN:
                dq = lu.solve(dx)
            else:
                JJt = J @ J.T
                JJt += (DAMPING * DAMPING) * self._eye6
                dq = J.T @ np.linalg.solve(JJt, dx)
            if perr + oerr > _CHECK_STEP:
                # far from the target: cap the step (near it, steps are tiny)
                m = float(np.abs(dq).max())
                if not math.isfinite(m):
                    return q, it, perr, oerr
                if m > MAX_STEP:
                    dq *= MAX_STEP / m
            elif not math.isfinite(dq[0] + dq[1] + dq[2] + dq[3] + dq[4] + dq[5]):
                return q, it, perr, oerr
            q += dq
            it += 1
