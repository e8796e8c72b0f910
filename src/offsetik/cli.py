"""The ``offsetik`` command line.

Each sub-command lives in its own module under :mod:`offsetik.commands` and provides
``register(parser)`` (adds its arguments) and ``run(args) -> int``.  The command modules
import only the standard library and NumPy at module level; the heavy parts (Pinocchio,
meshcat) are imported when a command runs, so ``offsetik --help`` stays fast.  A command
whose module cannot be imported (a missing optional dependency) is left out with a
warning instead of breaking the others.

Every error, a usage error included (a misspelt option, a missing argument), is one line on
stderr, ``offsetik COMMAND: error: ...``, and exit code 1; a misspelt option, command, robot or
link gets a "did you mean".  Warnings are one line too, ``offsetik COMMAND: warning: ...``.
"""

from __future__ import annotations

import argparse
import difflib
import importlib
import logging
import sys
import warnings

from . import __version__
from .caller import did_you_mean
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
    "demo": "solve the paper's Pose A -> Pose B trajectory (on the HSR-BR606, or ROBOT)",
    "track": "solve a Cartesian path point by point",
    "view": "show an arm, a pose or a solved trajectory in the browser (meshcat)",
    "batch": "solve a file of poses in chunks",
    "reach": "sample the workspace and count solutions per cell",
}


class UsageError(Exception):
    """A command line argparse refuses: ``prog`` (``offsetik solve``) and the message."""

    def __init__(self, prog: str, message: str):
        super().__init__(message)
        self.prog = prog


class _Parser(argparse.ArgumentParser):
    """argparse, with its errors raised as :class:`UsageError` (one line, exit 1) instead of
    the usage text and exit 2."""

    def error(self, message):  # noqa: D102 (argparse's hook)
        raise UsageError(self.prog, _suggest_choice(message))


def _suggest_choice(message: str) -> str:
    """argparse's "invalid choice: 'solv' (choose from ...)" with a "did you mean"."""
    import re

    m = re.search(r"invalid choice: '([^']*)' \(choose from (.*)\)", message)
    if not m:
        return message
    choices = [c.strip().strip("'") for c in m.group(2).split(",")]
    close = difflib.get_close_matches(m.group(1), choices, n=1)
    return message + (f"; did you mean {close[0]!r}?" if close else "")


def _unknown_options(parser: argparse.ArgumentParser, extras: list[str]) -> str:
    """The message for arguments no option of ``parser`` took."""
    flags = [s for a in parser._actions for s in a.option_strings]
    parts = []
    for word in extras:
        if word.startswith("-"):
            name = word.split("=", 1)[0]
            hint = did_you_mean(name, flags)
            parts.append(f"unknown option {name}{hint.replace(chr(39), '')}")
        else:
            parts.append(f"unexpected argument {word!r}")
    return "; ".join(parts) + f" (see {parser.prog} --help)"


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
    parser = _Parser(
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
        p.set_defaults(command_module=module, _parser=p)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code (0 success, 1 failure or usage error)."""
    parser = build_parser()
    try:
        args, extras = parser.parse_known_args(argv)
        if extras:
            sub = getattr(args, "_parser", parser)
            raise UsageError(sub.prog, _unknown_options(sub, extras))
    except UsageError as exc:
        print(f"{exc.prog}: error: {_one_line(exc)}", file=sys.stderr)
        return 1
    logging.basicConfig(
        level=logging.WARNING - 10 * min(args.verbose, 2),
        format="%(levelname)s %(name)s: %(message)s",
    )
    if args.command is None:
        print(f"offsetik: error: give a command: {', '.join(_available())} "
              "(offsetik COMMAND --help for its options)", file=sys.stderr)
        return 1
    previous = warnings.showwarning
    warnings.showwarning = _one_line_warning(args.command)
    try:
        from .commands import check_scene_margin

        check_scene_margin(args)
        return int(args.command_module.run(args) or 0)
    except UsageError as exc:  # a command's own use of its parser's error
        print(f"{exc.prog}: error: {_one_line(exc)}", file=sys.stderr)
        return 1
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
    finally:
        warnings.showwarning = previous


def _one_line_warning(command: str):
    """``warnings.showwarning`` for the command line: ``offsetik CMD: warning: message`` on one
    line, without the source line Python would print (the console script's ``sys.exit(main())``)."""
    def show(message, category, filename, lineno, file=None, line=None):
        print(f"offsetik {command}: warning: {_one_line(message)}", file=file or sys.stderr)

    return show


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
