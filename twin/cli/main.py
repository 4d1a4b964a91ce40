"""``emdb``: sets the process up, parses the arguments and runs one subcommand; bad input is one line on stderr.

The user-facing errors are the four packages' exception roots (:class:`architecture.errors.ArchitectureError`,
:class:`skills.errors.SkillsError`, :class:`twin.errors.TwinError`, :class:`logs.errors.LogsError`): each is
reported as ``emdb <command>: <message>`` with exit code 1 and no traceback.
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Sequence

from architecture.runtime import configure_process


def build_parser() -> argparse.ArgumentParser:
    """Returns the parser with one subparser per command module."""
    from twin.cli import bag, bench, check_driver, demo, reproduce, run, serve, snapshot, stats, study, verify

    parser = argparse.ArgumentParser(
        prog="emdb",
        description="e-MDB sub-goal generation on a fruit-shop world: runs, the paper's experiment, the "
                    "PyBullet TIAGo++ twin and ROS 2 bag logs.",
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="log debug messages of the emdb logger")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in (reproduce, study, verify, run, demo, bench, snapshot, bag, stats, check_driver, serve):
        module.register(subparsers)
    return parser


def user_errors() -> tuple[type[Exception], ...]:
    """The exception roots whose errors mean bad input (a config value, a name, a file)."""
    from architecture.errors import ArchitectureError
    from logs.errors import LogsError
    from skills.errors import SkillsError
    from twin.errors import TwinError

    return (ArchitectureError, SkillsError, TwinError, LogsError)


def main(argv: Sequence[str] | None = None) -> int:
    """Parses ``argv`` and runs the chosen subcommand; returns its exit code."""
    configure_process()
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO, format="%(message)s",
                        stream=sys.stderr)
    if not hasattr(args, "func"):
        parser.print_help()
        return 2
    try:
        code: int = args.func(args)
    except user_errors() as error:
        print(f"emdb {args.command}: {error}", file=sys.stderr)
        return 1
    return code
