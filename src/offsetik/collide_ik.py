"""Collision-aware IK: the solve layer's filters on the kernel's answers.

``arm.ik(T, q_ref, scene=...)``, ``arm.ik_all(T, scene=...)``, the batches with ``scene`` and
``track`` with ``scene`` keep the kernel as the only IK numerics: the kernel answers, and the
answers that collide (:mod:`offsetik.collision`, with itself or with the scene) are dropped
or replaced by the nearest collision-free solution of the same pose.  A solve without
``scene`` never comes here and costs what it did.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .collision import check_margin
from .errors import InvalidInputError
from .results import Reason
from .scene import Scene

__all__ = ["filter_batch_all", "filter_batch_ik", "filter_solutions", "ik_free"]


def _check_scene(scene) -> None:
    if not isinstance(scene, Scene):
        raise InvalidInputError(f"scene must be an offsetik.Scene, got {type(scene).__name__}")


def _mark(r, pairs):
    """``r`` as a colliding solution: success False, reason COLLISION, the pairs named."""
    return replace(r, success=False, reason=Reason.COLLISION, collision=pairs,
                   detail=f"collides: {', '.join(str(c) for c in pairs[:3])}")


def filter_solutions(arm, results, scene, margin, colliding: bool = False) -> list:
    """The collision-free ones of ``results`` (every solution, colliding ones marked, with
    ``colliding``), order kept.  See :meth:`offsetik.Arm.ik_all`."""
    margin = check_margin(margin)
    _check_scene(scene)
    cm = arm.collision_model
    out = []
    for r in results:
        if not cm.collides(r.q, scene, margin):
            out.append(r)
        elif colliding:
            out.append(_mark(r, cm.collisions(r.q, scene, margin)))
    return out


def ik_free(arm, T, q_ref, scene, margin, **options):
    """The nearest (or first, without ``q_ref``) collision-free in-limit solution.

    The kernel's answer is kept when it is free; otherwise every solution of the pose (turns
    expanded, nearest ``q_ref`` first) is checked.  See :meth:`offsetik.Arm.ik`.
    """
    margin = check_margin(margin)
    _check_scene(scene)
    solver = arm.solver
    r = solver.ik(T, q_ref, **options)
    cm = arm.collision_model
    if not r.success or not cm.collides(r.q, scene, margin):
        return r
    sols = solver.ik_all(T, q_ref, tol=options["tol"], max_iter=options["max_iter"],
                         seed=options["seed"], expand_turns=q_ref is not None)
    if q_ref is not None:
        qr = arm.check_q(q_ref, "q_ref")
        sols.sort(key=lambda s: float(np.linalg.norm(s.q - qr)))
    for s in sols:
        if not cm.collides(s.q, scene, margin):
            return s
    pairs = cm.collisions(r.q, scene, margin)
    n = len({tuple(np.round(s.q, 9)) for s in sols})
    return replace(r, success=False, reason=Reason.COLLISION, collision=pairs,
                   detail=f"all {n} in-limit solutions collide; the "
                          f"{'nearest' if q_ref is not None else 'first'} one: "
                          f"{', '.join(str(c) for c in pairs[:3])}")


def filter_batch_all(arm, result, scene, margin):
    """An :class:`~offsetik.batch.BatchAllResult` with only its collision-free solutions
    (pose by pose what ``arm.ik_all(T, scene=scene)`` keeps).  See ``Arm.ik_all_batch``."""
    margin = check_margin(margin)
    _check_scene(scene)
    cm = arm.collision_model
    keep = np.array([not cm.collides(q, scene, margin) for q in result.solutions], dtype=bool)
    pose = np.repeat(np.arange(len(result.counts)), result.counts)
    counts = np.bincount(pose[keep], minlength=len(result.counts)).astype(result.counts.dtype)
    offsets = np.zeros_like(result.offsets)
    offsets[1:] = np.cumsum(counts)
    new_row = np.cumsum(keep) - 1
    others = {int(new_row[k]): v for k, v in result.other_branches.items() if keep[k]}
    return replace(result, solutions=result.solutions[keep], counts=counts, offsets=offsets,
                   iterations=result.iterations[keep], position_error=result.position_error[keep],
                   orientation_error=result.orientation_error[keep], branch=result.branch[keep],
                   reason=result.reason[keep], singular=result.singular[keep],
                   complete=result.complete[keep], other_branches=others)


def filter_batch_ik(arm, result, poses, q_ref, scene, margin, options):
    """A :class:`~offsetik.batch.BatchIKResult` whose colliding answers are replaced by what
    ``arm.ik(T, q_ref, scene=scene)`` returns for that pose.  See ``Arm.ik_batch``."""
    from .batch import BRANCHES, REASONS

    margin = check_margin(margin)
    _check_scene(scene)
    cm = arm.collision_model
    opts = {"tol": options.get("tol", 1e-10), "max_iter": options.get("max_iter", 30),
            "seed": options.get("seed", "exact"), "best_effort": options.get("best_effort", False),
            "nearest": options.get("nearest", True)}
    T_all = np.asarray(poses, dtype=float)
    Qr = None if q_ref is None else np.broadcast_to(np.asarray(q_ref, dtype=float), (len(T_all), 6))
    fields = ("q", "success", "iterations", "position_error", "orientation_error", "singular",
              "complete")
    arrays = {k: getattr(result, k).copy() for k in fields + ("reason", "branch", "per_pose")}
    details, others = dict(result.details), dict(result.other_branches)
    for i in np.flatnonzero(result.success).tolist():
        if not cm.collides(result.q[i], scene, margin):
            continue
        r = ik_free(arm, T_all[i], None if Qr is None else Qr[i], scene, margin, **opts)
        for k in fields:
            arrays[k][i] = getattr(r, k)
        arrays["reason"][i] = REASONS.index(r.reason)
        arrays["branch"][i] = BRANCHES.index(r.branch) if r.branch in BRANCHES else -1
        arrays["per_pose"][i] = True
        others.pop(i, None)
        if arrays["branch"][i] < 0:
            others[i] = r.branch
        details.pop(i, None)
        if r.detail:
            details[i] = r.detail
    return replace(result, details=details, other_branches=others, **arrays)
