"""``emdb run``: one run of the architecture on a world (or ``--resume`` of a stopped one).

The world is built by :func:`twin.worlds.make_world` (name, world config, the run's generator); that factory is
the seam where other worlds (the PyBullet twin) plug in.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from architecture.config import CONDITION_NAMES, ConditionConfig, builtin_condition
from architecture.config import load_condition as load_condition_file
from architecture.run import RunConfig, RunResult, resume, run, run_rng
from twin.config import WorldConfig
from twin.errors import ConfigError
from twin.run_results import read_trials
from twin.worlds import WORLD_NAMES, make_world

LAST_TRIALS = 100  # trials summarised when a run ends (the paper's final window is the last 100 of 750)


@dataclass(frozen=True)
class RunCommandConfig:
    """Arguments of ``emdb run``.

    Attributes:
        condition: a condition name (``baseline``, ``no-subgoals``, ``top-down``, ``full``) or a TOML file.
        seed: run seed.
        trials: trial target.
        out: run folder ("" = ``runs/<condition>_seed<N>``).
        resume: a run folder to continue ("" = start a new run).
        world: world name (see ``twin.worlds.WORLD_NAMES``).
        max_iterations: iteration cap (None = none).
        memory: a ``memory/`` folder to start from (lifelong transfer to this world).
        progress: show a progress bar.
        bag: record the run as a ROS 2 bag in this folder ("" = no bag; see ``logs.recorder``).
        bag_storage: bag storage, ``mcap`` (zstd chunks) or ``sqlite3``.
        bag_segment_trials: start a new bag segment every this many trials (0 = never by trials).
    """

    condition: str = "full"
    seed: int = 0
    trials: int = 750
    out: str = ""
    resume: str = ""
    world: str = "discrete"
    max_iterations: int | None = None
    memory: str = ""
    progress: bool = True
    bag: str = ""
    bag_storage: str = "mcap"
    bag_segment_trials: int = 10

    def __post_init__(self) -> None:
        if self.world not in WORLD_NAMES:
            raise ConfigError(f"world={self.world!r}: unknown world; allowed: {', '.join(WORLD_NAMES)}")


def resolve_condition(name_or_path: str) -> ConditionConfig:
    """A built-in condition by name, or a condition TOML file."""
    if name_or_path in CONDITION_NAMES:
        return builtin_condition(name_or_path)
    if Path(name_or_path).is_file():
        return load_condition_file(name_or_path)
    raise ConfigError(f"condition={name_or_path!r}: neither a condition ({', '.join(CONDITION_NAMES)}) "
                      "nor a TOML file")


def _observers(config: RunCommandConfig, world: object) -> list[Any]:
    """The run's observers: a bag recorder when ``config.bag`` is set (it also records a twin's frames)."""
    if not config.bag:
        return []
    from logs.attach import recorder_for
    from logs.recorder import RecorderConfig

    return [recorder_for(config.bag, world, RecorderConfig(storage=config.bag_storage,
                                                           segment_trials=config.bag_segment_trials))]


def run_command(config: RunCommandConfig) -> RunResult:
    """Runs (or resumes) one run as ``config`` says and returns how it ended."""
    world_config = WorldConfig()
    if config.resume:
        import json

        saved = json.loads((Path(config.resume) / "config.json").read_text())
        seed = int(saved["seed"])
        rng = run_rng(seed)
        world = make_world(str(saved.get("world", config.world)), WorldConfig.from_dict(saved.get("world_config")
                                                                                         or {}), rng)
        try:
            return resume(config.resume, world, _observers(config, world), rng=rng, progress=config.progress)
        finally:
            world.close()
    run_config = RunConfig(condition=resolve_condition(config.condition), seed=config.seed, trials=config.trials,
                           max_iterations=config.max_iterations, out_dir=config.out, world=config.world,
                           world_config=world_config.to_dict(), progress=config.progress, memory_from=config.memory)
    rng = run_rng(config.seed)
    world = make_world(config.world, world_config, rng)
    try:
        return run(run_config, world, _observers(config, world), rng=rng)
    finally:
        world.close()


def config_from_args(args: argparse.Namespace) -> RunCommandConfig:
    """Converts the parsed arguments into a :class:`RunCommandConfig`."""
    return RunCommandConfig(condition=args.condition, seed=args.seed, trials=args.trials, out=args.out or "",
                            resume=args.resume or "", world=args.world, max_iterations=args.max_iterations,
                            memory=args.memory or "", progress=args.progress, bag=args.bag or "",
                            bag_storage=args.bag_storage, bag_segment_trials=args.bag_segment_trials)


def _main(args: argparse.Namespace) -> int:
    result = run_command(config_from_args(args))
    state = "done" if result.done else ("interrupted (resume with --resume)" if result.interrupted else "stopped")
    print(f"{result.run_dir}: {result.trials} trials, {result.iterations} iterations, {state}")
    trials_file = Path(result.run_dir) / "trials.csv"
    if trials_file.exists():
        iterations = read_trials(trials_file)[0]
        if iterations.size:
            last = iterations[-LAST_TRIALS:]
            print(f"mean iterations per trial over the last {last.size} trials: {last.mean():.2f}")
    return 0


def register(subparsers: Any) -> None:
    """Adds the ``run`` subcommand."""
    defaults = RunCommandConfig()
    parser = subparsers.add_parser(
        "run", help="run the architecture on a world (one condition, one seed)",
        description="Runs one condition until --trials trials, writing a run folder (config.json, trials.csv, "
                    "iterations.csv, memory.json, events.jsonl, memory/). Ctrl-C checkpoints; --resume continues.")
    parser.add_argument("--condition", default=defaults.condition,
                        help=f"{', '.join(CONDITION_NAMES)} or a condition TOML file (default: %(default)s)")
    parser.add_argument("--seed", type=int, default=defaults.seed, help="run seed (default: %(default)s)")
    parser.add_argument("--trials", type=int, default=defaults.trials, help="trial target (default: %(default)s)")
    parser.add_argument("--out", default="", help="run folder (default: runs/<condition>_seed<N>)")
    parser.add_argument("--resume", default="", metavar="RUN_DIR", help="continue the run in RUN_DIR")
    parser.add_argument("--world", choices=WORLD_NAMES, default=defaults.world, help="world (default: %(default)s)")
    parser.add_argument("--max-iterations", type=int, default=None, help="iteration cap (default: none)")
    parser.add_argument("--memory", default="", metavar="DIR",
                        help="start from the memory/ folder DIR (graph and classes) on this world")
    parser.add_argument("--no-progress", dest="progress", action="store_false", help="hide the progress bar")
    parser.add_argument("--bag", default="", metavar="PATH",
                        help="record the run as a ROS 2 bag folder PATH (must not exist; default: no bag)")
    parser.add_argument("--bag-storage", choices=("mcap", "sqlite3"), default=defaults.bag_storage,
                        help="bag storage (default: %(default)s, zstd chunk compression)")
    parser.add_argument("--bag-segment-trials", type=int, default=defaults.bag_segment_trials,
                        help="new bag segment every N trials, 0 = never (default: %(default)s)")
    parser.set_defaults(func=_main)
