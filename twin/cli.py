"""The ``emdb`` command line: the composition root. Each subcommand lives in ``twin/commands/``."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from architecture.classifier import ClassifierConfigError
from architecture.config import ArchitectureConfigError
from twin.commands import bag, bench, demo, reproduce, run, snapshot
from twin.errors import EmdbError

#: Errors that mean bad input (a config value, a name, a file): reported in one line, without a traceback.
USER_ERRORS = (EmdbError, ArchitectureConfigError, ClassifierConfigError)

COMMANDS = (reproduce, run, demo, bench, snapshot, bag)


def build_parser() -> argparse.ArgumentParser:
    """Returns the parser with one subparser per module in :data:`COMMANDS`."""
    parser = argparse.ArgumentParser(
        prog="emdb",
        description="e-MDB sub-goal generation on a fruit-shop world: runs, the paper's experiment, the "
                    "PyBullet TIAGo++ twin and ROS 2 bag logs.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in COMMANDS:
        module.register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Parses ``argv`` and runs the chosen subcommand; returns its exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not hasattr(args, "func"):
        parser.print_help()
        return 2
    try:
        code: int = args.func(args)
    except USER_ERRORS as error:
        print(f"emdb {args.command}: {error}", file=sys.stderr)
        return 1
    return code


if __name__ == "__main__":
    sys.exit(main())
