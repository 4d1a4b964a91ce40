"""Runs conditions x seeds of the experiment as one-thread processes and prints the trials 650-750 means.

Usage: ``python benchmarks/run_seeds.py --out runs/seeds --seeds 10 --jobs 2 [--conditions baseline full top-down]``.
Each run goes to ``<out>/<condition>_seed<N>``; finished runs (``DONE``) are not run again.
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np


def run_one(condition: str, seed: int, trials: int, out: str) -> tuple[str, int, float]:
    """Runs one condition/seed on the discrete world; returns (condition, seed, wall time in s)."""
    import architecture.runtime  # noqa: F401  (one thread)
    from architecture.config import builtin_condition
    from architecture.run import RunConfig, run, run_rng
    from twin.config import WorldConfig
    from twin.worlds import make_world

    run_dir = Path(out) / f"{condition}_seed{seed}"
    if (run_dir / "DONE").is_file():
        return condition, seed, 0.0
    start = time.perf_counter()
    rng = run_rng(seed)
    world_config = WorldConfig()
    config = RunConfig(condition=builtin_condition(condition), seed=seed, trials=trials, out_dir=str(run_dir),
                       world_config=world_config.to_dict(), progress=False)
    run(config, make_world("discrete", world_config, rng), rng=rng)
    return condition, seed, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="runs/seeds")
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--trials", type=int, default=750)
    parser.add_argument("--conditions", nargs="+", default=["baseline", "full", "top-down"])
    args = parser.parse_args()
    from benchmarks.trial_stats import window_mean

    jobs = [(c, s) for c in args.conditions for s in range(args.seeds)]
    with ProcessPoolExecutor(args.jobs) as pool:
        futures = [pool.submit(run_one, c, s, args.trials, args.out) for c, s in jobs]
        for future in futures:
            condition, seed, wall = future.result()
            print(f"{condition} seed {seed}: {wall:.1f} s", flush=True)
    for condition in args.conditions:
        means = [window_mean(Path(args.out) / f"{condition}_seed{s}") for s in range(args.seeds)]
        print(f"{condition}: trials 650-750 mean {np.mean(means):.2f} (sd {np.std(means):.2f}, "
              f"min {np.min(means):.2f}, max {np.max(means):.2f}) per seed {[round(m, 2) for m in means]}")


if __name__ == "__main__":
    main()
