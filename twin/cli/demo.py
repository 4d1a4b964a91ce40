"""``emdb demo``: a short discrete-event run of the scripted classifier with a progress bar and a summary."""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import Any

import numpy as np

from twin.cli.progress import Progress
from twin.env.factory import make_world
from twin.errors import check_int
from twin.world.config import WorldConfig
from twin.world.scripted import ScriptedClassifier, run_scripted_trial
from twin.world.task import Stage, iteration_for_stage


@dataclass(frozen=True)
class DemoConfig:
    """Settings of a demo run.

    Attributes:
        trials: trials to run.
        seed: seed of the run's generator.
        world: world name (see ``twin.env.factory``).
        max_steps: step cap per trial.
        progress: show a progress bar.
    """

    trials: int = 200
    seed: int = 0
    world: str = "discrete"
    max_steps: int = 20
    progress: bool = True

    def __post_init__(self) -> None:
        check_int("demo.trials", self.trials, 1)
        check_int("demo.max_steps", self.max_steps, 1)


@dataclass(frozen=True)
class DemoSummary:
    """Outcome of a demo run: steps per trial and how many trials classified a fruit."""

    steps_per_trial: tuple[int, ...]
    classified: int

    @property
    def mean_steps(self) -> float:
        """Mean steps per trial."""
        return float(np.mean(self.steps_per_trial))


def run_demo(config: DemoConfig) -> DemoSummary:
    """Runs the scripted classifier for ``config.trials`` trials in the classify stage."""
    world_config = WorldConfig()
    world = make_world(config.world, world_config, np.random.default_rng(config.seed))
    world.set_iteration(iteration_for_stage(Stage.CLASSIFY, world_config))
    policy = ScriptedClassifier(world_config.percept)
    steps: list[int] = []
    classified = 0
    try:
        with Progress("demo", enabled=config.progress) as progress:
            for trial in range(config.trials):
                outcome = run_scripted_trial(world, policy, config.max_steps)
                steps.append(outcome.steps)
                classified += outcome.classified
                progress.update(trial + 1, config.trials)
    finally:
        world.close()
    return DemoSummary(tuple(steps), classified)


def _main(args: argparse.Namespace) -> int:
    summary = run_demo(DemoConfig(trials=args.trials, seed=args.seed, world=args.world,
                                  progress=not args.no_progress))
    print(f"{len(summary.steps_per_trial)} trials on the {args.world} world: {summary.classified} classified, "
          f"{summary.mean_steps:.2f} steps per trial (scripted policy)")
    return 0


def register(subparsers: Any) -> None:
    """Adds ``emdb demo``."""
    parser = subparsers.add_parser("demo", help="a short scripted run on a world, with a summary")
    parser.add_argument("--trials", type=int, default=200, help="trials to run (default 200)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the run (default 0)")
    parser.add_argument("--world", default="discrete", help="world: discrete or twin (default discrete)")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    parser.set_defaults(func=_main)
