"""Compares two recorded bags message by message: same topics, stamps and decoded contents, in order.

Used for the layout issue's behaviour check (a twin run recorded before and after a refactor decodes to the same
messages). Machine-specific text (the absolute path of the checkout inside ``/robot_description`` mesh paths) is
normalised with ``--strip PREFIX`` (repeatable).

    python benchmarks/compare_bags.py BAG_A BAG_B --strip /old/checkout --strip /new/checkout
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from logs.reader import iter_messages


def plain(value: Any, strip: Sequence[str]) -> Any:
    """A decoded message as nested plain values (arrays as lists, strings with the prefixes replaced)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: plain(getattr(value, f.name), strip) for f in dataclasses.fields(value)}
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [plain(item, strip) for item in value]
    if isinstance(value, str):
        for prefix in strip:
            value = value.replace(prefix, "<ROOT>")
        return value
    return value


def compare(bag_a: Path, bag_b: Path, strip: Sequence[str]) -> tuple[int, list[str]]:
    """Returns (messages compared, differences found) of the two bags, in recording order."""
    first = list(iter_messages(bag_a))
    second = list(iter_messages(bag_b))
    differences: list[str] = []
    if len(first) != len(second):
        differences.append(f"message count {len(first)} != {len(second)}")
    for index, (a, b) in enumerate(zip(first, second, strict=False)):
        if (a.topic, a.stamp_ns) != (b.topic, b.stamp_ns):
            differences.append(f"#{index}: {a.topic}@{a.stamp_ns} != {b.topic}@{b.stamp_ns}")
        elif plain(a.msg, strip) != plain(b.msg, strip):
            differences.append(f"#{index}: {a.topic}@{a.stamp_ns}: contents differ")
        if len(differences) >= 20:
            break
    return min(len(first), len(second)), differences


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("bag_a", type=Path)
    parser.add_argument("bag_b", type=Path)
    parser.add_argument("--strip", action="append", default=[], help="text to normalise (e.g. a checkout path)")
    args = parser.parse_args()
    count, differences = compare(args.bag_a, args.bag_b, args.strip)
    for line in differences:
        print(line)
    print(f"{count} messages compared, {len(differences)} differences")
    return 1 if differences else 0


if __name__ == "__main__":
    sys.exit(main())
