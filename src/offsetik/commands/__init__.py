"""Sub-commands of the ``offsetik`` command line, one module each.

Each module defines ``register(parser)`` and ``run(args) -> int``.
"""

from __future__ import annotations

import argparse

__all__ = ["add_pose_arguments", "add_progress_arguments", "add_robot_argument",
           "add_scene_argument", "add_solver_arguments", "check_radians", "check_scene_margin",
           "check_solver_arguments", "load_robot", "load_scene", "pose_from_args", "quat_matrix",
           "refuse_unused", "rpy_matrix", "solver_defaults"]


def add_robot_argument(parser: argparse.ArgumentParser, default: str | None = None) -> None:
    """Add the ``ROBOT`` positional argument (optional when it has a ``default``) and
    ``--tip``/``--base``/``--lock``/``--package-dir``."""
    if default is None:
        parser.add_argument("robot", metavar="ROBOT", help="a bundled robot name or a URDF path")
    else:
        parser.add_argument("robot", metavar="ROBOT", nargs="?", default=default,
                            help=f"a bundled robot name or a URDF path (default {default})")
    parser.add_argument("--tip", default=None,
                        help="tip link (default: a bundled robot's tool0; for a URDF, the end of "
                             "the serial chain)")
    parser.add_argument("--base", default=None, help="base link (default: the URDF root)")
    parser.add_argument("--lock", metavar="NAME=VALUE", action="append", default=[], type=_lock_pair,
                        help="fix a chain joint at VALUE radians (repeat for several), e.g. "
                             "--lock joint3=0 to make a 7-joint arm a 6-joint chain")
    parser.add_argument("--package-dir", metavar="DIR", action="append", default=[], dest="package_dirs",
                        help="a folder holding the packages of package://NAME/... meshes (the "
                             "folder with NAME/ in it); repeat for several; searched before "
                             "ROS_PACKAGE_PATH and the URDF's parent folders")


def _lock_pair(text: str) -> tuple[str, float]:
    """``NAME=VALUE`` of ``--lock`` as (name, radians)."""
    import math

    name, sep, value = text.partition("=")
    try:
        v = float(value)
    except ValueError:
        v = math.nan
    if not sep or not name or not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE with VALUE in radians, got {text!r}")
    return name, v


def add_progress_arguments(parser) -> None:
    """Add ``--progress`` / ``--no-progress`` (``args.progress``: True, False or None for
    "when stderr is a terminal and the job is long")."""
    bar = parser.add_mutually_exclusive_group()
    bar.add_argument("--progress", dest="progress", action="store_true", default=None,
                     help="always draw a progress bar on stderr")
    bar.add_argument("--no-progress", dest="progress", action="store_false",
                     help="never draw a progress bar")


def solver_defaults() -> dict:
    """The defaults of the solve options ``tol`` (metres + radians), ``max_iter`` and ``seed``:
    those of :meth:`offsetik.Arm.ik`, read from its signature (one source)."""
    import inspect

    from ..model import Arm

    params = inspect.signature(Arm.ik).parameters
    return {k: params[k].default for k in ("tol", "max_iter", "seed")}


def add_solver_arguments(parser, *, max_iter: bool = True, seed: bool = True) -> None:
    """Add the solver flags ``--tol``, ``--max-iter`` and ``--seed`` (each command that solves
    takes them, with the API's defaults: :func:`solver_defaults`); ``parser`` may be an
    argument group.  Check them with :func:`check_solver_arguments`."""
    from ..solver import SEEDS

    d = solver_defaults()
    parser.add_argument("--tol", type=float, default=d["tol"],
                        help=f"tolerance on |dP| + |dAng|, metres + radians (default {d['tol']:g})")
    if max_iter:
        parser.add_argument("--max-iter", type=int, default=d["max_iter"],
                            help=f"Newton iterations per start (default {d['max_iter']})")
    if seed:
        parser.add_argument("--seed", choices=SEEDS, default=d["seed"],
                            help=f"analytic seed (default {d['seed']})")


def check_solver_arguments(args: argparse.Namespace) -> None:
    """Refuse a bad ``--tol``/``--max-iter``/``--seed`` before any work, naming the flag
    (:class:`~offsetik.errors.InvalidInputError`)."""
    from ..errors import InvalidInputError
    from ..solver import check_options

    d = solver_defaults()
    try:
        check_options(args.tol, getattr(args, "max_iter", d["max_iter"]), getattr(args, "seed", d["seed"]))
    except InvalidInputError as exc:
        text = str(exc)
        raise InvalidInputError("--" + ("max-iter" + text[8:] if text.startswith("max_iter") else text)) from exc


def add_scene_argument(parser, help: str | None = None, aliases: tuple[str, ...] = ()) -> None:
    """Add ``--scene FILE`` and ``--margin M`` (collision-aware solving), ``help`` replacing
    the scene's help text where the command uses it otherwise, ``aliases`` other names of
    ``--margin``."""
    parser.add_argument("--scene", metavar="FILE", default=None,
                        help=help or "obstacles (YAML/JSON scene file, base frame): keep to "
                                     "solutions that collide neither with the arm itself nor "
                                     "with them")
    parser.add_argument("--margin", *aliases, dest="margin", type=float, default=None, metavar="M",
                        help="with --scene: closer than this (metres) counts as a collision "
                             "(default 0)")
    parser.set_defaults(_scene_margin="margin")


def check_scene_margin(args: argparse.Namespace) -> None:
    """Refuse a collision margin given without ``--scene`` (nothing would be checked) or out of
    range; without one, the margin is 0.  Run before the command, for every command."""
    from ..errors import InvalidInputError

    dest = getattr(args, "_scene_margin", None)
    if dest is None:
        return
    value = getattr(args, dest)
    flag = "--" + dest.replace("_", "-")
    if value is None:
        setattr(args, dest, 0.0)
        return
    if getattr(args, "scene", None) is None:
        raise InvalidInputError(f"{flag} needs --scene FILE: {value:g} m is a collision margin, "
                                "and without a scene no collision is checked")
    from ..collision import check_margin

    try:
        setattr(args, dest, check_margin(value))
    except InvalidInputError:
        raise InvalidInputError(f"{flag} must be a distance >= 0 in metres, got {value:g}") from None


def load_scene(args: argparse.Namespace):
    """The :class:`~offsetik.Scene` of ``--scene`` (None without it)."""
    if getattr(args, "scene", None) is None:
        return None
    from ..collision import Scene

    return Scene.load(args.scene)


def load_robot(args: argparse.Namespace, announce: bool = True):
    """Load the arm named by ``args.robot``/``--tip``/``--base``/``--lock``; when the tip was
    chosen by offsetik (a URDF without ``--tip``), say which on stderr."""
    import sys

    from ..bundled import load

    arm = load(args.robot, tip=args.tip, base=args.base,
               locked=dict(getattr(args, "lock", None) or ()) or None,
               package_dirs=list(getattr(args, "package_dirs", None) or ()) or None)
    if announce and arm.tip_choice and not getattr(args, "json", False):
        print(f"offsetik: {arm.tip_choice}", file=sys.stderr)
    return arm


def add_pose_arguments(parser, required: bool = True) -> None:
    """Add ``--xyz X Y Z`` and ``--rpy R P Y`` | ``--quat W X Y Z``: the one way a target
    pose is given on the command line (``solve``, ``view``)."""
    parser.add_argument("--xyz", nargs=3, type=float, required=required, metavar=("X", "Y", "Z"),
                        help="target position of the tip in the base frame (metres)")
    rot = parser.add_mutually_exclusive_group()
    rot.add_argument("--rpy", nargs=3, type=float, metavar=("R", "P", "Y"),
                     help="target orientation as roll, pitch, yaw (radians, or degrees with "
                          "--deg; R = Rz(Y) Ry(P) Rx(R))")
    rot.add_argument("--quat", nargs=4, type=float, metavar=("W", "X", "Y", "Z"),
                     help="target orientation as a unit quaternion")


def pose_from_args(args, degrees: bool = False):
    """The (4, 4) pose of ``--xyz`` and ``--rpy``/``--quat``, or
    :class:`~offsetik.errors.InvalidInputError` naming what is missing (the orientation: a
    pose has one) or a value that is not finite, or an ``--rpy`` that can only be degrees
    given without ``--deg``."""
    import math

    import numpy as np

    from ..errors import InvalidInputError

    for flag in ("xyz", "rpy", "quat"):
        vals = getattr(args, flag, None)
        if vals is not None and not all(math.isfinite(v) for v in vals):
            raise InvalidInputError(f"--{flag} values must be finite numbers, got {' '.join(map(str, vals))}")
    if getattr(args, "quat", None) is None and getattr(args, "rpy", None) is None:
        raise InvalidInputError("give the target's orientation too: --rpy R P Y (radians, or "
                                "degrees with --deg) or --quat W X Y Z; --rpy 0 0 0 is the base "
                                "frame's orientation")
    check_radians(getattr(args, "rpy", None), "--rpy", degrees)
    T = np.eye(4)
    T[:3, 3] = args.xyz
    if getattr(args, "quat", None) is not None:
        T[:3, :3] = quat_matrix(*args.quat)
    else:
        T[:3, :3] = rpy_matrix(*(np.radians(args.rpy) if degrees else args.rpy))
    return T


def check_radians(values, flag: str, degrees: bool, arm=None) -> None:
    """Refuse angles given without ``--deg`` that can only be degrees: an ``--rpy`` angle
    beyond a turn (2π rad), or a joint angle (``arm`` given) more than a turn outside that
    joint's limits.  The error says to add ``--deg``."""
    import math

    from ..errors import InvalidInputError

    if values is None or degrees:
        return
    for k, v in enumerate(values):
        if arm is None:
            if abs(v) > 2 * math.pi:
                raise InvalidInputError(
                    f"{flag} {' '.join(f'{x:g}' for x in values)}: angles are radians unless --deg, "
                    f"and {v:g} rad is {abs(v) / (2 * math.pi):.1f} turns: add --deg for degrees")
        else:
            lo, hi = float(arm.lower[k]), float(arm.upper[k])
            if not lo - 2 * math.pi <= v <= hi + 2 * math.pi:
                raise InvalidInputError(
                    f"{flag}: {v:g} rad for {arm.joint_names[k]} is more than a turn outside its "
                    f"limits [{lo:.4g}, {hi:.4g}] rad; angles are radians unless --deg: add --deg "
                    "for degrees")


def refuse_unused(args, unused: dict, why: str) -> None:
    """Refuse options that would do nothing: ``unused`` maps an option (``"--radius"``) to
    whether it was given; ``why`` says when they apply ("with --path circle")."""
    from ..errors import InvalidInputError

    given = [flag for flag, was_given in unused.items() if was_given]
    if given:
        raise InvalidInputError(f"{', '.join(given)} {'does' if len(given) == 1 else 'do'} nothing "
                                f"here: {'it applies' if len(given) == 1 else 'they apply'} {why}")


def rpy_matrix(r: float, p: float, y: float):
    """Rotation Rz(y)·Ry(p)·Rx(r) (URDF's rpy convention), the ``--rpy`` of every command."""
    import math

    import numpy as np

    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def quat_matrix(w: float, x: float, y: float, z: float):
    """Rotation matrix of a unit quaternion (w, x, y, z), the ``--quat`` of every command
    (:class:`~offsetik.errors.InvalidInputError` for a norm more than 1e-6 from 1)."""
    import math

    import numpy as np

    from ..errors import InvalidInputError

    n = math.sqrt(w * w + x * x + y * y + z * z)
    if not math.isfinite(n) or abs(n - 1.0) > 1e-6:
        raise InvalidInputError(f"--quat must be a unit quaternion, its norm is {n:.6g}")
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])
