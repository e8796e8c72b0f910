"""Sub-commands of the ``offsetik`` command line, one module each.

Each module defines ``register(parser)`` and ``run(args) -> int``.
"""

from __future__ import annotations

import argparse

__all__ = ["add_robot_argument", "load_robot"]


def add_robot_argument(parser: argparse.ArgumentParser) -> None:
    """Add the ``ROBOT`` positional argument and ``--tip``/``--base`` options."""
    parser.add_argument("robot", metavar="ROBOT", help="a bundled robot name or a URDF path")
    parser.add_argument("--tip", default=None, help="tip link (default: tool0)")
    parser.add_argument("--base", default=None, help="base link (default: the URDF root)")


def load_robot(args: argparse.Namespace):
    """Load the arm named by ``args.robot``/``--tip``/``--base``."""
    from ..bundled import load

    return load(args.robot, tip=args.tip, base=args.base)
