"""Peak joint velocity and effort of the eight skills on the twin, as the markdown table of `docs/benchmarks.md`.

Runs `twin.cli.bench.limits.bench_limits` (its fixed skill sequence after each seed's reset, classification stage)
and prints, per policy: executions, successes, median simulated time and the peak ratios to the URDF limits.

    python benchmarks/limits_table.py --seeds 0 1 2
"""

from __future__ import annotations

import argparse
import statistics
import time

from architecture.runtime import configure_process


def main() -> None:
    """Parses the seeds, runs the bench and prints the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="reset seeds (default 0 1 2)")
    args = parser.parse_args()
    configure_process()
    from twin.cli.bench.limits import bench_limits
    from twin.world.policies import POLICY_NAMES

    started = time.perf_counter()
    bench = bench_limits(tuple(args.seeds))
    print(f"seeds {args.seeds}: {time.perf_counter() - started:.0f} s wall\n")
    print("| policy | executed | succeeded | median simulated time | peak velocity / limit (joint) | "
          "peak effort / limit |")
    print("| --- | --- | --- | --- | --- | --- |")
    for policy in POLICY_NAMES:
        runs = bench.executed.get(policy, 0)
        if not runs:
            print(f"| {policy} | 0 | — | — | — | — |")
            continue
        median = statistics.median(bench.sim_s[policy])
        joint = bench.worst_joint.get(policy, "—")
        print(f"| {policy} | {runs} | {bench.succeeded.get(policy, 0)} | {median:.2f} s | "
              f"{bench.velocity_ratio[policy]:.3f} ({joint}) | {bench.effort_ratio[policy]:.3f} |")


if __name__ == "__main__":
    main()
