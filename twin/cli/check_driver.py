"""``emdb check-driver package.module:factory``: runs the driver conformance suite (``tests/conformance``)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from twin.errors import TwinError

#: The suite, relative to the repository root (a source checkout; it is not part of an installed wheel).
SUITE = Path(__file__).resolve().parents[2] / "tests" / "conformance"


def _main(args: argparse.Namespace) -> int:
    import pytest  # only for this command

    from skills.operator import load_factory

    load_factory(args.factory)  # a malformed or missing factory is one line, not a pytest traceback
    if not SUITE.is_dir():
        raise TwinError(f"the conformance suite {SUITE} is missing: check-driver needs a source checkout")
    options = [str(SUITE), "--driver", args.factory, "-q", "-p", "no:cacheprovider"]
    if args.no_operator:
        options += ["-m", "not operator"]
    return int(pytest.main(options))


def register(subparsers: Any) -> None:
    """Adds ``emdb check-driver``."""
    parser = subparsers.add_parser("check-driver", help="run the driver conformance suite against a driver factory")
    parser.add_argument("factory", help="the driver factory, package.module:factory (e.g. skills.fake_driver:factory)")
    parser.add_argument("--no-operator", action="store_true",
                        help="skip the tests that need the operator to place objects (marked 'operator')")
    parser.set_defaults(func=_main)
