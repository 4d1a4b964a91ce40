"""Prints the mean iterations per trial over trials 650-750 of run folders (``trials.csv``).

Usage: ``python benchmarks/trial_stats.py RUN_DIR [RUN_DIR ...]`` (trials are 1-based: rows 650..750).
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np


def window_mean(run_dir: Path, first: int = 650, last: int = 750) -> float:
    """Mean ``iterations`` of trials ``first..last`` (1-based, inclusive) of one run folder."""
    with (run_dir / "trials.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    values = np.array([float(r["iterations"]) for r in rows])
    return float(values[first - 1:last].mean())


def main(paths: list[str]) -> None:
    means = [window_mean(Path(p)) for p in paths]
    for path, mean in zip(paths, means, strict=True):
        print(f"{path}: {mean:.2f}")
    print(f"mean over {len(means)} runs: {np.mean(means):.2f} (sd {np.std(means):.2f})")


if __name__ == "__main__":
    main(sys.argv[1:])
