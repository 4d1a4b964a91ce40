"""Equivalence of two engines: final levels of the same seeds, per condition, from two reproduction folders.

    .venv/bin/python benchmarks/engine_equivalence.py OLD_REPRODUCTION NEW_REPRODUCTION [--seeds 20]

Each folder is an ``emdb reproduce --seeds N`` output (``runs/<condition>_seed<k>``). Per condition: the mean final
level (iterations per trial over trials 651-750) of seeds 0..N-1 under each engine, its standard error over
seeds, the difference, and whether the new mean lies within two standard errors of the old one (the old mean's
SE, and the SE of the difference, sqrt(se_old^2 + se_new^2)). Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from twin.experiment.run_folder import read_trials
from twin.experiment.stats import trial_matrix, window_means

CONDITIONS = ("baseline", "top-down", "full")


def final_level(run_dir: Path, first: int = 651, last: int = 750) -> float:
    """Mean iterations per trial over trials ``first..last`` (1-based, inclusive) of one run, as the report
    computes it (:func:`twin.experiment.stats.window_means`)."""
    iterations, _ = read_trials(run_dir / "trials.csv")
    return float(window_means(trial_matrix([iterations], last), first, last)[0])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("old", type=Path)
    parser.add_argument("new", type=Path)
    parser.add_argument("--seeds", type=int, default=20)
    args = parser.parse_args()
    print("| condition | earlier engine: mean ± SE | fixed-order engine: mean ± SE | difference | "
          "within 2 SE of the earlier mean | within 2 SE of the difference |")
    print("| --- | --- | --- | --- | --- | --- |")
    for condition in CONDITIONS:
        levels = []
        for root in (args.old, args.new):
            values = [final_level(root / "runs" / f"{condition}_seed{seed}") for seed in range(args.seeds)]
            levels.append(np.array(values))
        means = [float(v.mean()) for v in levels]
        ses = [float(v.std(ddof=1) / math.sqrt(len(v))) for v in levels]
        difference = means[1] - means[0]
        combined = math.hypot(*ses)
        print(f"| {condition} | {means[0]:.2f} ± {ses[0]:.2f} | {means[1]:.2f} ± {ses[1]:.2f} | {difference:+.2f} | "
              f"{'yes' if abs(difference) <= 2 * ses[0] else 'no'} ({abs(difference) / ses[0]:.1f} SE) | "
              f"{'yes' if abs(difference) <= 2 * combined else 'no'} ({abs(difference) / combined:.1f} SE) |")


if __name__ == "__main__":
    main()
