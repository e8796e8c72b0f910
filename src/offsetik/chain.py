"""The arm's chain in a URDF tree: its tip, its base, its locked joints and its 6 joints.

:func:`default_tip` finds the end of the serial chain when no tip is given,
:func:`chain_between` walks from the tip up to the base, and :func:`arm_chain` puts them
together with the ``locked`` joints and checks what offsetik solves: exactly 6 independent
revolute (or continuous) joints, within :data:`~offsetik.urdf.MAX_ANGLE`.  The tree itself is
:mod:`offsetik.urdf`'s (read and checked before any of this).
"""

from __future__ import annotations

import math
import numbers
import re
from dataclasses import dataclass

from .errors import ChainError, InvalidInputError, LinkNotFoundError, URDFParseError, UnsupportedJointError
from .urdf import MAX_ANGLE, MAX_DEPTH, UrdfJoint, UrdfTree, path_to_root

__all__ = ["ArmChain", "TipChoice", "arm_chain", "chain_between", "default_tip"]

_REVOLUTE = ("revolute", "continuous")
_GRIPPER = re.compile(r"gripper|finger|claw|jaw|hand", re.IGNORECASE)


def chain_between(tree: UrdfTree, base: str | None, tip: str) -> tuple[list, str]:
    """The joints from ``base`` to ``tip`` (base first) and the base link's name.

    Raises
    ------
    LinkNotFoundError
        ``tip`` or ``base`` is not a link of the file.
    ChainError
        ``base`` is not an ancestor of ``tip``, or the chain is deeper than :data:`MAX_DEPTH`.
    """
    if base is None:
        base = tree.root
    for role, name in (("tip", tip), ("base", base)):
        if name not in tree.link_elements:
            raise LinkNotFoundError(
                f"{role} link {name!r} is not in the URDF; its links are: {', '.join(tree.links)}",
                link=name, available=tree.links)
    depth = path_to_root(tree, tip)
    if len(depth) > MAX_DEPTH:
        raise URDFParseError(
            f"URDF {tree.path}: the chain from the root to {tip!r} is {len(depth)} links deep, more "
            f"than offsetik's limit of {MAX_DEPTH} (offsetik.urdf.MAX_DEPTH); merge its fixed links")
    chain, link = [], tip
    while link != base:
        joint = tree.parent_joint.get(link)
        if joint is None:
            raise ChainError(f"base link {base!r} is not an ancestor of tip link {tip!r}: "
                             f"walking up from {tip!r} reached the root {tree.root!r}")
        chain.append(joint)
        link = joint.parent
    chain.reverse()
    return chain, base


@dataclass(frozen=True)
class TipChoice:
    """The tip link chosen when none was given.

    Attributes
    ----------
    tip : str
        The link.
    reason : str
        One sentence saying why (printed by ``offsetik info``).
    """

    tip: str
    reason: str


def _gripper_like(j: UrdfJoint) -> bool:
    return j.mimic is not None or j.type == "prismatic" or bool(_GRIPPER.search(j.name)) \
        or bool(_GRIPPER.search(j.child))


def _arm_below(tree: UrdfTree, start: str) -> dict:
    """Link -> whether its subtree holds a revolute joint that is not gripper-like."""
    order, stack = [], [start]
    while stack:
        link = stack.pop()
        order.append(link)
        stack.extend(j.child for j in tree.children[link])
    below: dict = {}
    for link in reversed(order):
        below[link] = any(below[j.child] or (j.type in ("revolute", "continuous") and not _gripper_like(j))
                          for j in tree.children[link])
    return below


def default_tip(tree: UrdfTree, locked=(), base: str | None = None) -> TipChoice:
    """The end of the serial chain: the link reached through the arm's movable joints.

    Walking down from the root, fixed joints (and ``locked`` ones) extend the current
    candidate; a movable joint after at least one arm joint that belongs to a gripper
    (a mimic or prismatic joint, or one whose name or child says gripper, finger, hand, claw
    or jaw, with no other revolute joint below it) ends the arm there.  Among the ends found, those with 6 arm joints are preferred,
    then those with the most; one that is an ancestor of another is dropped.  ``tool0`` (the
    ROS-Industrial tool frame) is taken when it ends the same arm: when the end found lies
    beyond it through fixed joints (a camera on the flange), or to break a tie.

    Parameters
    ----------
    tree : UrdfTree
    locked : iterable of str
        Joints locked by the user (counted as fixed).
    base : str, optional
        Where the walk starts (default: the root).

    Raises
    ------
    ChainError
        When the choice is ambiguous; the message lists the candidates and asks for ``tip``.
    """
    locked = set(locked)
    start = tree.root if base is None or base not in tree.link_elements else base
    below = _arm_below(tree, start)
    # per link: (arm joints above it, candidate end, inside a gripper)
    state = {start: (0, start, False)}
    stack = [start]
    leaves = []
    while stack:
        link = stack.pop()
        count, cand, grip = state[link]
        if not tree.children[link]:
            leaves.append(link)
        for j in tree.children[link]:
            if grip:
                state[j.child] = (count, cand, True)
            elif j.type == "fixed" or j.name in locked:
                state[j.child] = (count, j.child, False)
            elif count > 0 and _gripper_like(j) and not below[j.child]:
                state[j.child] = (count, cand, True)
            else:
                state[j.child] = (count + (j.type in ("revolute", "continuous")), j.child, False)
            stack.append(j.child)
    ends = {}
    for leaf in leaves:
        count, cand, _ = state[leaf]
        if count > 0:
            ends[cand] = count
    if not ends and start != tree.root:  # nothing below the base: let the chain walk say why
        return default_tip(tree, locked)
    if not ends:
        raise ChainError(f"URDF {tree.path} has no revolute joints below {start!r}")
    best = [c for c, n in ends.items() if n == 6] or \
        [c for c, n in ends.items() if n == max(ends.values())]
    ancestors = set()
    for c in best:
        ancestors.update(path_to_root(tree, c)[1:])
    best = sorted(c for c in best if c not in ancestors)
    tool0 = state.get("tool0")
    if tool0 is not None and not tool0[2] and tool0[1] == "tool0" and \
            all(tool0[0] == ends[c] and (c == "tool0" or "tool0" in path_to_root(tree, c)
                                         or len(best) > 1) for c in best):
        best = ["tool0"]  # the ROS-Industrial tool frame, when it ends the same arm
    if len(best) > 1:
        listed = ", ".join(f"{c} ({ends[c]} joints)" for c in best)
        raise ChainError(f"URDF {tree.path}: the end of the arm is ambiguous; choose the tip link "
                         f"with tip=... (--tip): candidates are {listed}")
    tip = best[0]
    n = state[tip][0]
    return TipChoice(tip, f"tip {tip!r} chosen as the end of the serial chain ({n} movable joints "
                          f"from {start!r}); choose another with tip=... (--tip)")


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
            raise ChainError(f"cannot lock joint {name!r}: the URDF has no such joint; the chain "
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
