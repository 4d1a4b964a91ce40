"""How often `pick_fruit` succeeds on the twin right after a reset, and why it fails when it does.

Resets the PyBullet twin (classification stage) with seeds 0..N-1, runs `pick_fruit` once after each reset and
counts the outcomes: success, no skill run (the task's precondition says there is no fruit to pick, as in the
discrete world), or the skill's failure reason (its text up to the first colon).

    python benchmarks/pick_success.py --resets 60
"""

from __future__ import annotations

import argparse
import collections
import time

from architecture.runtime import configure_process


def main() -> None:
    """Parses the arguments, runs the resets and prints the counts."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resets", type=int, default=60, help="number of resets (seeds 0..N-1; default 60)")
    args = parser.parse_args()
    if args.resets < 1:
        parser.error(f"--resets={args.resets}: expected an integer >= 1")
    configure_process()
    import numpy as np

    from twin.sim.config import TwinConfig
    from twin.sim.embodied import EmbodiedWorld
    from twin.world.config import WorldConfig
    from twin.world.task import Stage, iteration_for_stage

    world = EmbodiedWorld(WorldConfig(), np.random.default_rng(0), TwinConfig(echo_speech=False))
    world.set_iteration(iteration_for_stage(Stage.CLASSIFY, world.config))
    outcomes: collections.Counter[str] = collections.Counter()
    started = time.perf_counter()
    try:
        for seed in range(args.resets):
            world.reset(seed)
            observation = world.execute("pick_fruit")
            if world.last_skill is None:
                outcomes["no skill run (precondition)"] += 1
            elif observation.info["success"]:
                outcomes["success"] += 1
            else:
                outcomes[world.last_skill.reason.split(":")[0]] += 1
    finally:
        world.close()
    ran = args.resets - outcomes["no skill run (precondition)"]
    print(f"{args.resets} resets, {ran} picks run, {outcomes['success']} succeeded "
          f"({time.perf_counter() - started:.0f} s wall)")
    for reason, count in outcomes.most_common():
        print(f"{count:4d}  {reason}")


if __name__ == "__main__":
    main()
