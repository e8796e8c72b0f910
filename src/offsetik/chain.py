"""The arm's chain in a URDF tree: its tip, its base, its locked joints and its 6 joints.

:func:`arm_chain` puts together the default tip (:func:`offsetik.urdf.default_tip`), the
walk from the tip up to the base (:func:`offsetik.urdf.chain_between`) and the ``locked`` joints and checks what offsetik solves: exactly 6 independent
revolute (or continuous) joints, within :data:`~offsetik.urdf.MAX_ANGLE`.  The tree itself is
:mod:`offsetik.urdf`'s (read and checked before any of this).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

from .caller import did_you_mean
from .errors import ChainError, InvalidInputError, URDFParseError, UnsupportedJointError
from .urdf import MAX_ANGLE, UrdfTree, chain_between, default_tip

__all__ = ["ArmChain", "arm_chain"]

_REVOLUTE = ("revolute", "continuous")


@dataclass(frozen=True)
class ArmChain:
    """The arm's chain in a URDF tree, chosen and checked (:func:`arm_chain`).

    Attributes
    ----------
    tip, base : str
        The chain's two ends (links).
    tip_choice : str or None
        When no tip was given: which link was chosen, and why.
    joints : tuple of UrdfJoint
        Every joint from ``base`` to ``tip``, base first.
    moving : tuple of UrdfJoint
        The 6 revolute (or continuous) joints the arm moves.
    locked : dict of str to float
        The chain joints locked by the caller, at their values (radians).
    """

    tip: str
    base: str
    tip_choice: str | None
    joints: tuple
    moving: tuple
    locked: dict


def arm_chain(tree: UrdfTree, tip: str | None = None, base: str | None = None,
              locked: dict | None = None) -> ArmChain:
    """Choose and check the 6-revolute-joint chain of an arm in ``tree``.

    Parameters
    ----------
    tree : UrdfTree
    tip, base : str, optional
        As for :meth:`offsetik.Arm.from_urdf` (default: :func:`default_tip`, the root).
    locked : dict of str to float, optional
        Chain joints fixed at a value (radians).

    Raises
    ------
    InvalidInputError
        ``locked`` is not a dict of joint names to finite numbers.
    LinkNotFoundError, ChainError, UnsupportedJointError, URDFParseError
        As :meth:`offsetik.Arm.from_urdf` says.
    """
    path = tree.path
    locked = _check_locked_arg(locked)
    tip_choice = None
    if tip is None:
        choice = default_tip(tree, locked, base)
        tip = choice.tip
        tip_choice = choice.reason
    chain, base = chain_between(tree, base, tip)
    locked = _lock_values(tree, chain, base, tip, locked)
    moving = [j for j in chain if j.movable and j.name not in locked]
    kinds = {}
    for j in moving:
        kinds[j.type] = kinds.get(j.type, 0) + 1
    bad = [j for j in moving if j.type not in _REVOLUTE]
    if bad:
        names = ", ".join(f"{j.name} ({j.type})" for j in bad)
        raise UnsupportedJointError(
            f"the chain {base!r} -> {tip!r} has non-revolute joints: {names}; "
            "offsetik solves 6-revolute arms (choose a tip/base that excludes them, or lock "
            "them with locked={name: value})"
        )
    mimic = [j for j in moving if j.mimic is not None]
    if mimic:
        raise UnsupportedJointError(
            f"the chain {base!r} -> {tip!r} has mimic joints: "
            f"{', '.join(j.name for j in mimic)}; a chain joint must be independent"
        )
    if len(moving) != 6:
        found = ", ".join(f"{n} {k}" for k, n in sorted(kinds.items())) or "none"
        names = ", ".join(j.name for j in moving) or "-"
        more = (f"; lock {len(moving) - 6} of them with locked={{name: value}} "
                "(--lock NAME=VALUE)") if len(moving) > 6 else ""
        raise ChainError(
            f"the chain {base!r} -> {tip!r} has {len(moving)} moving joints ({found}: "
            f"{names}); offsetik needs exactly 6 revolute joints{more}"
        )
    for j in moving:
        if j.type == "revolute" and max(abs(j.lower), abs(j.upper)) > MAX_ANGLE:
            raise URDFParseError(
                f"URDF {path}: joint {j.name!r} has the limits [{j.lower:g}, {j.upper:g}] rad, "
                f"beyond {MAX_ANGLE:g} rad (offsetik.urdf.MAX_ANGLE); if it turns freely, "
                "make it continuous"
            )
        if j.type == "revolute" and j.lower == j.upper:
            raise URDFParseError(
                f"URDF {path}: joint {j.name!r} has the range [{j.lower:g}, {j.upper:g}] rad: it "
                "cannot move (a <limit> without lower and upper is [0, 0] by the URDF "
                "specification); give its limits, make it continuous, or lock it"
            )
    return ArmChain(tip, base, tip_choice, tuple(chain), tuple(moving), locked)


def _check_locked_arg(locked) -> dict:
    """``locked`` as a dict of joint name -> finite float (InvalidInputError otherwise)."""
    if locked is None:
        return {}
    if not isinstance(locked, dict):
        raise InvalidInputError(f"locked must be a dict of joint name -> angle (radians), got {locked!r}")
    out = {}
    for name, value in locked.items():
        if not isinstance(name, str):
            raise InvalidInputError(f"locked: joint names must be strings, got {name!r}")
        if isinstance(value, bool) or not isinstance(value, numbers.Real) \
                or not math.isfinite(value):
            raise InvalidInputError(f"locked: the value of joint {name!r} must be a finite number "
                                    f"(radians), got {value!r}")
        out[name] = float(value)
    return out


def _lock_values(tree, chain, base: str, tip: str, locked: dict) -> dict:
    """Check that every locked joint is a movable joint of the chain, within its limits."""
    on_chain = {j.name: j for j in chain if j.movable}
    known = {j.name: j for j in tree.joints}
    for name, value in locked.items():
        listed = ", ".join(on_chain) or "-"
        if name not in known:
            raise ChainError(f"cannot lock joint {name!r}: the URDF has no such joint"
                             f"{did_you_mean(str(name), on_chain or known)}; the chain "
                             f"{base!r} -> {tip!r} has {listed}")
        if name not in on_chain:
            why = "it is fixed" if not known[name].movable else "it is not on the chain"
            raise ChainError(f"cannot lock joint {name!r}: {why} {base!r} -> {tip!r}, whose movable "
                             f"joints are {listed}")
        j = on_chain[name]
        if j.lower is not None and not (j.lower <= value <= j.upper):
            raise ChainError(f"cannot lock joint {name!r} at {value:g} rad: outside its limits "
                             f"[{j.lower:g}, {j.upper:g}]")
    return dict(locked)
