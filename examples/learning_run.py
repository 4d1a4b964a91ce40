"""One learning run of the e-MDB architecture on the discrete world, from Python, with its Fig. 4 curve.

Runs a condition (``full`` = top-down + bottom-up sub-goals) for a number of trials, writes the run folder, and
draws iterations per trial (a moving average) into a PNG next to it.

    python examples/learning_run.py --condition full --trials 750 --out runs/example
"""

from __future__ import annotations

import argparse
from pathlib import Path

from architecture.runtime import configure_process

configure_process()  # one thread per process, before numpy and torch load

import numpy as np  # noqa: E402

from twin.experiment.figures.fig4 import plot_iterations_per_trial  # noqa: E402
from twin.experiment.run_folder import read_trials  # noqa: E402
from twin.experiment.runs import RunSpec, execute_run  # noqa: E402
from twin.experiment.stats import TrialCurve  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--condition", default="full", help="baseline, top-down, full or a TOML file")
    parser.add_argument("--trials", type=int, default=750)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("runs/example"))
    parser.add_argument("--smoothing", type=int, default=25, help="moving-average window in trials")
    args = parser.parse_args()

    result = execute_run(RunSpec(condition=args.condition, seed=args.seed, trials=args.trials, out=str(args.out)),
                         progress=lambda done, total: print(f"\r{done}/{total} trials", end="", flush=True))
    print()
    iterations = read_trials(Path(result.run_dir) / "trials.csv")[0].astype(np.float64)
    window = max(1, min(args.smoothing, iterations.size))
    smoothed = np.convolve(iterations, np.ones(window) / window, mode="same")
    curve = TrialCurve(mean=smoothed, sem=np.zeros_like(smoothed), seeds=np.ones(iterations.size, dtype=np.int64))
    figure = plot_iterations_per_trial({args.condition: curve}, [], window, args.out / "fig4.png")
    last = iterations[-100:]
    print(f"{result.trials} trials, {result.iterations} iterations; mean over the last {last.size} trials "
          f"{last.mean():.2f} iterations per trial; curve: {figure}")


if __name__ == "__main__":
    main()
