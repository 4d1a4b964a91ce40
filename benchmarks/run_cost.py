"""What one run costs: CPU seconds, training calls and their mean window, for one condition and seed.

    .venv/bin/python benchmarks/run_cost.py full 1 [--trials 750] [--out DIR]

Wraps ``ClassifierBank.train`` with a counter and runs the condition once (``run_one``); prints the run's CPU time
(``time.process_time``, this process only), the number of training calls and their mean window size. Run it in
two checkouts to compare engines on the same trajectory's terms.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path
from typing import Any

from architecture.runtime import configure_process

configure_process()

from architecture.classifier import ClassifierBank  # noqa: E402
from twin.experiment.runs import run_one  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("condition")
    parser.add_argument("seed", type=int)
    parser.add_argument("--trials", type=int, default=750)
    parser.add_argument("--out", default="")
    args = parser.parse_args()
    counts = {"calls": 0, "points": 0}
    train = ClassifierBank.train

    def counted(bank: ClassifierBank, slot: int, points: Any, labels: Any, rng: Any) -> int:
        counts["calls"] += 1
        counts["points"] += len(labels)
        return train(bank, slot, points, labels, rng)

    ClassifierBank.train = counted  # type: ignore[method-assign,assignment]
    with tempfile.TemporaryDirectory() as scratch:
        out = Path(args.out) if args.out else Path(scratch) / "run"
        started = time.process_time()
        run_one(args.condition, args.seed, args.trials, out)
        cpu_s = time.process_time() - started
    print(f"{args.condition} seed {args.seed}, {args.trials} trials: {cpu_s:.1f} s CPU, {counts['calls']} training "
          f"calls, mean window {counts['points'] / max(1, counts['calls']):.0f} points")


if __name__ == "__main__":
    main()
