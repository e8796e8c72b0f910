"""The ``offsetik`` command line.

Each sub-command lives in its own module under :mod:`offsetik.commands` and provides
``register(parser)`` (adds its arguments) and ``run(args) -> int``.  The command modules
import only the standard library and NumPy at module level; the heavy parts (Pinocchio,
meshcat) are imported when a command runs, so ``offsetik --help`` stays fast.  A command
whose module cannot be imported (a missing optional dependency) is left out with a
warning instead of breaking the others.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys

from . import __version__
from .errors import OffsetIKError

__all__ = ["main"]

#: command name -> module under offsetik.commands
COMMANDS = {
    "info": "info",
    "solve": "solve",
    "demo": "demo",
    "track": "track",
    "view": "view",
    "batch": "batch",
    "reach": "reach",
}

_HELP = {
    "info": "show a robot's joints, limits, axes and wrist type",
    "solve": "solve the IK of one pose",
    "demo": "solve the paper's Pose A -> Pose B trajectory on the HSR-BR606",
    "track": "solve a Cartesian path point by point",
    "view": "show an arm, a pose or a solved trajectory in the browser (meshcat)",
    "batch": "solve a file of poses in chunks",
    "reach": "sample the workspace and count solutions per cell",
}


def _available():
    """Commands whose module is present in this install."""
    import importlib.util

    return {
        name: mod
        for name, mod in COMMANDS.items()
        if importlib.util.find_spec(f"offsetik.commands.{mod}") is not None
    }


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every available sub-command registered."""
    parser = argparse.ArgumentParser(
        prog="offsetik",
        description="Inverse kinematics for 6-DOF arms with offset wrists.",
    )
    parser.add_argument("--version", action="version", version=f"offsetik {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more logging")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, mod in _available().items():
        try:
            module = importlib.import_module(f"offsetik.commands.{mod}")
        except ImportError as exc:  # an optional dependency of one command is missing
            logging.getLogger(__name__).warning("command %r unavailable: %s", name, exc)
            continue
        p = sub.add_parser(name, help=_HELP.get(name), description=_HELP.get(name))
        module.register(p)
        p.set_defaults(_module=module)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code (0 success, 1 failure, 2 usage)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.WARNING - 10 * min(args.verbose, 2),
        format="%(levelname)s %(name)s: %(message)s",
    )
    if args.command is None:
        parser.print_help()
        return 2
    try:
        from .commands import check_scene_margin

        check_scene_margin(args)
        return int(args._module.run(args) or 0)
    except OffsetIKError as exc:
        print(f"offsetik {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except OSError as exc:  # a file the command reads or writes
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        print(f"offsetik {args.command}: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 1
    except (MemoryError, RecursionError) as exc:
        print(f"offsetik {args.command}: error: the input is too large or too deeply nested "
              f"({type(exc).__name__})", file=sys.stderr)
        return 1
    except Exception as exc:  # a bug: still one line, and a non-zero exit
        if args.verbose:
            raise
        print(f"offsetik {args.command}: internal error: {type(exc).__name__}: {_one_line(exc)} "
              "(please report it; run with -v for the traceback)", file=sys.stderr)
        return 1


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
