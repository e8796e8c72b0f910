"""Result values returned by the solvers.

Results are frozen dataclasses: a solve never raises for an unreachable pose, it returns a
result with ``success=False`` and a :class:`Reason` whose text says what happened and what
to do.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

__all__ = ["IKResult", "Reason"]


class Reason(str, enum.Enum):
    """Why a solve ended the way it did.  The value is a message for the user."""

    CONVERGED = "converged"
    ANALYTIC = "solved in closed form (spherical wrist)"
    MAX_ITER = "did not converge within max_iter iterations: increase max_iter or give a q_ref"
    OUT_OF_REACH = "pose out of reach"
    OUTSIDE_LIMITS = "solutions exist but violate the joint limits"
    NO_SOLUTION = "no solution found from any seed"
    BEST_EFFORT = "no exact solution: returning the least-squares nearest configuration"
    COLLISION = "every solution collides: move the obstacle or the target, or lower the margin"

    def __str__(self) -> str:  # pragma: no cover - trivial
        return self.value


@dataclass(frozen=True)
class IKResult:
    """One inverse-kinematics solution (or the best failed attempt).

    Its truth value is :attr:`success`, so ``if arm.ik(T):`` tests whether the pose was solved.

    Attributes
    ----------
    q : ndarray, shape (6,)
        Joint angles in radians (within the joint limits when ``success``).
    success : bool
        True when ``position_error`` and ``orientation_error`` are below the tolerance and
        ``q`` is within limits.
    iterations : int
        Newton iterations spent after the seed (0 when the seed was already exact).
    position_error : float
        ‖p_target − p(q)‖ in metres, measured by forward kinematics.
    orientation_error : float
        Angle of R(q)ᵀ R_target in radians.
    branch : str
        Which seed or branch the solution came from (e.g. ``"virtual:3"``, ``"scan:5"``).
    reason : Reason
        Why the solve ended this way.
    detail : str
        Facts behind ``reason``, not repeating it (``"short by 0.12 m (best residual …)"``,
        ``"the nearest violates joint3 (q[2]) by 0.05 rad"``), empty when there is nothing to add.
    singular : bool
        True when the solution sits on a singularity (e.g. the wrist axes 4 and 6 aligned):
        it is one representative of a family of solutions.
    complete : bool
        For results of ``ik_all``: whether the solver guarantees that no solution was
        missed (False for ``general`` wrists, where only seeded Newton is available).
    collision : tuple of Collision
        With ``scene=``: the colliding pairs of this solution (empty when it is free; a
        colliding one has ``success=False`` and reason COLLISION).
    """

    q: np.ndarray
    success: bool
    iterations: int
    position_error: float
    orientation_error: float
    branch: str = ""
    reason: Reason = Reason.CONVERGED
    detail: str = ""
    singular: bool = False
    complete: bool = True
    collision: tuple = ()
    extra: dict = field(default_factory=dict, compare=False, repr=False)

    def __bool__(self) -> bool:
        """Truth follows :attr:`success`: ``if arm.ik(T):`` is true only for a solved pose."""
        return bool(self.success)

    @property
    def error(self) -> float:
        """The paper's synthetical error e = ‖dP‖ + ‖dAng‖ (metres + radians)."""
        return self.position_error + self.orientation_error

    def message(self) -> str:
        """One line: the reason, then its detail (``"solutions exist but violate the joint
        limits: the nearest violates joint3 (q[2]) by 0.05 rad"``).  A pose a complete search
        found no configuration for is said to be out of reach, whatever the reason's code."""
        if self.reason is Reason.NO_SOLUTION and self.complete:
            return (f"{Reason.OUT_OF_REACH.value}: no configuration reaches this position and "
                    f"orientation together (the complete search finds none"
                    + (f"; {self.detail})" if self.detail else ")"))
        return f"{self.reason.value}: {self.detail}" if self.detail else self.reason.value


def new_solved(q, success, iterations, position_error, orientation_error, branch, reason,
               singular, complete=True) -> IKResult:
    """The :class:`IKResult` of a solved pose, built without the frozen ``__init__``'s
    per-field ``object.__setattr__`` (the solver's hot path; equal to ``IKResult(...)`` with
    the other fields at their defaults)."""
    r = object.__new__(IKResult)
    r.__dict__.update(q=q, success=success, iterations=iterations,
                      position_error=position_error, orientation_error=orientation_error,
                      branch=branch, reason=reason, detail="", singular=singular,
                      complete=complete, collision=(), extra={})
    return r
