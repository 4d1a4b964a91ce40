"""Record a run on the PyBullet twin as a ROS 2 bag, then replay the bag to an animated GIF.

    python examples/record_and_replay.py --trials 2 --out runs/example_bag
"""

from __future__ import annotations

import argparse
from pathlib import Path

from architecture.runtime import configure_process

configure_process()  # one thread per process, before numpy and torch load

from logs.attach import recorder_for  # noqa: E402
from logs.inspect import describe_bag  # noqa: E402
from logs.reader import open_bag  # noqa: E402
from logs.recorder import RecorderConfig  # noqa: E402
from logs.replay import ReplayConfig, replay_bag  # noqa: E402
from twin.experiment.runs import RunSpec, execute_run  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("runs/example_bag"))
    parser.add_argument("--speed", type=float, default=1000.0, help="replay speed (large = as fast as it renders)")
    args = parser.parse_args()
    bag = args.out / "bag"
    execute_run(RunSpec(condition="baseline", seed=args.seed, trials=args.trials, out=str(args.out / "run"),
                        world="twin"),
                observers_for=lambda world: [recorder_for(str(bag), world, RecorderConfig())])
    print(describe_bag(open_bag(bag)))
    summary = replay_bag(ReplayConfig(bag=bag, speed=args.speed, video=args.out / "replay.gif", fps=5.0))
    print(f"replayed: {summary}")


if __name__ == "__main__":
    main()
