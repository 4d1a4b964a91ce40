"""``emdb verify``: re-make published runs and say, file by file, whether their sha256 match."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from twin.cli.study import add_executor_arguments, executor_from_args
from twin.errors import ConfigError


def parse_seeds(text: str) -> list[int]:
    """``"0-2"`` -> [0, 1, 2]; ``"0,3,5"`` -> [0, 3, 5]; ranges and lists combine (``"0-2,7"``).

    Raises:
        ConfigError: a part is not a non-negative integer or an ascending range.
    """
    seeds: list[int] = []
    for part in text.split(","):
        low, dash, high = part.strip().partition("-")
        try:
            first, last = int(low), int(high) if dash else int(low)
        except ValueError:
            raise ConfigError(f"--seeds={text!r}: expected seeds like 0-2 or 0,3,5 (non-negative integers)") from None
        if first < 0 or last < first:
            raise ConfigError(f"--seeds={text!r}: {part!r} is not an ascending range of non-negative seeds")
        seeds.extend(range(first, last + 1))
    return sorted(set(seeds))


def _main(args: argparse.Namespace) -> int:
    from twin.experiment.verify import verify

    published = Path(args.path)
    scratch = Path(args.out) if args.out else Path("runs") / "verify" / published.resolve().name
    seeds = parse_seeds(args.seeds) if args.seeds else None
    checks = verify(published, scratch, executor_from_args(args), seeds)
    for check in checks:
        verdict = "MATCH" if check.matches else "DIFFERS"
        print(f"{verdict:8s} {check.run}/{check.file}  published {check.published[:16]}  re-made {check.remade[:16]}")
    matched = sum(check.matches for check in checks)
    print(f"{matched} of {len(checks)} files match (re-made runs in {scratch})")
    return 0 if matched == len(checks) else 1


def register(subparsers: Any) -> None:
    """Adds the ``verify`` subcommand."""
    parser = subparsers.add_parser(
        "verify", help="re-run published runs and compare their files' sha256 with the published ones",
        description="Reads summary.json (a reproduction) or study.json (a study) in PATH, re-makes the runs of the "
                    "chosen seeds into --out (runs already done there are kept) and prints, per trials.csv and "
                    "iterations.csv, whether the sha256 matches the published one. Exit 0 when all match.")
    parser.add_argument("path", help="a published folder (e.g. docs/results) or its summary.json / study.json")
    parser.add_argument("--seeds", default="", help="seeds to check, e.g. 0-2 or 0,3 (default: all published)")
    parser.add_argument("--out", default="", help="where the re-made runs go (default: runs/verify/<name>)")
    add_executor_arguments(parser)
    parser.set_defaults(func=_main)
