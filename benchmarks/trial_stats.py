"""Prints the mean iterations per trial over trials 651-750 of run folders (``trials.csv``), as the report does.

Usage: ``python benchmarks/trial_stats.py RUN_DIR [RUN_DIR ...] [--first 651] [--last 750]`` (1-based, inclusive).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from twin.run_results import read_trials
from twin.trial_stats import trial_matrix, window_means


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("runs", nargs="+", type=Path, help="run folders")
    parser.add_argument("--first", type=int, default=651, help="first trial of the window (1-based)")
    parser.add_argument("--last", type=int, default=750, help="last trial of the window (1-based, inclusive)")
    args = parser.parse_args()
    series = [read_trials(run / "trials.csv")[0] for run in args.runs]
    means = window_means(trial_matrix(series, args.last), args.first, args.last)
    for run, mean in zip(args.runs, means, strict=True):
        print(f"{run}: {mean:.2f}")
    spread = f" (sd over runs {np.nanstd(means, ddof=1):.2f})" if len(means) > 1 else ""
    print(f"mean over {len(means)} runs: {np.nanmean(means):.2f}{spread} for trials {args.first}-{args.last}")


if __name__ == "__main__":
    main()
