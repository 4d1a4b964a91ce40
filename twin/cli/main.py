"""``emdb``: sets the process up, parses the arguments and runs one subcommand; bad input is one line on stderr.

The user-facing errors are the four packages' exception roots (:class:`architecture.errors.ArchitectureError`,
:class:`skills.errors.SkillsError`, :class:`twin.errors.TwinError`, :class:`logs.errors.LogsError`): each is
reported as ``emdb <command>: <message>`` with exit code 1 and no traceback. So is an OS error (disk full,
read-only, permission denied, ...: the path and what to do, :mod:`twin.cli.failures`). A stop signal (SIGINT,
SIGTERM, SIGHUP) that arrives outside a command's own handling is one line too, with exit code 128 + the signal
number (130, 143, 129); the handlers are installed first thing, so this holds from the first moment.
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import sys
from collections.abc import Sequence

from architecture.interrupts import (
    exit_code,
    ignore_stop_signals,
    raise_on_stop_signals,
    restore_handlers,
    signal_name,
    signum_of,
)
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
    previous = raise_on_stop_signals()
    try:
        code = _main(argv)
    except KeyboardInterrupt as error:  # before a command took over (parsing, imports) or not caught by it
        ignore_stop_signals()
        command = _command_of(argv)
        print(f"emdb{command}: interrupted by {signal_name(signum_of(error))}", file=sys.stderr)
        code = exit_code(signum_of(error))
    if argv is None:  # the console script: the command is over, a signal now would only garble the exit
        ignore_stop_signals()
    else:  # called in-process (tests, scripts): the caller's handlers come back
        restore_handlers(previous)
    return code


def _command_of(argv: Sequence[str] | None) -> str:
    """`` <command>`` of the arguments (for a message before they were parsed), or ""."""
    words = list(sys.argv[1:] if argv is None else argv)
    return next((f" {word}" for word in words if not word.startswith("-")), "")


def _main(argv: Sequence[str] | None) -> int:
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
    except BrokenPipeError:  # the reader of stdout left (emdb inspect BAG | head): nothing to say, to no one
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return exit_code(signal.SIGPIPE)
    except OSError as error:
        from twin.cli.failures import os_error_line

        print(f"emdb {args.command}: {os_error_line(error)}", file=sys.stderr)
        return 1
    return code
