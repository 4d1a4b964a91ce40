"""One run of the architecture on a world, started or resumed: the seam every command and study goes through.

:func:`execute_run` builds the world from the run's generator (through :func:`twin.env.factory.make_world`),
hands it to the architecture's runner and closes it. Observers (a bag recorder, say) are made by the caller from
the built world through ``observers_for``, so this module never needs to know about ``logs``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from architecture.config import CONDITION_NAMES, ConditionConfig, builtin_condition
from architecture.config import load_condition as load_condition_file
from architecture.events import RunObserver
from architecture.run import ProgressCallback, RunConfig, RunResult, read_run_config, resume, run, run_rng
from architecture.run_files import CONFIG_FILE, DONE_FILE, LOOP_FILE, MEMORY_DIR
from twin.env.factory import WORLD_NAMES, make_world
from twin.errors import ConfigError, check_int
from twin.world.base import World
from twin.world.config import WorldConfig

#: Makes a run's observers once its world exists (the world is handed in so a recorder can attach to it).
ObserverFactory = Callable[[World], Sequence[RunObserver]]
#: Builds a run's world from its name, config and generator (default :func:`twin.env.factory.make_world`).
WorldMaker = Callable[[str, WorldConfig, np.random.Generator], World]


@dataclass(frozen=True)
class RunSpec:
    """What one run is: a condition on a world with a seed and a trial target, or the resume of a run folder.

    Attributes:
        condition: a condition name (``baseline``, ``no-subgoals``, ``top-down``, ``full``) or a TOML file.
        seed: run seed.
        trials: trial target (at least 1). With ``resume``, a target above the run's extends it.
        out: run folder ("" = ``runs/<condition>_seed<N>``).
        resume: a run folder to continue ("" = start a new run).
        world: world name (see :data:`twin.env.factory.WORLD_NAMES`).
        max_iterations: iteration cap (None = none).
        memory: a ``memory/`` folder to start from (lifelong transfer to this world).
        extend: with ``resume``, take ``trials`` as the new target (otherwise the run keeps its own).
    """

    condition: str = "full"
    seed: int = 0
    trials: int = 750
    out: str = ""
    resume: str = ""
    world: str = "discrete"
    max_iterations: int | None = None
    memory: str = ""
    extend: bool = False

    def __post_init__(self) -> None:
        if self.world not in WORLD_NAMES:
            raise ConfigError(f"world={self.world!r}: unknown world; allowed: {', '.join(WORLD_NAMES)}")
        check_int("run.seed", self.seed, 0)
        check_int("run.trials", self.trials, 1)
        check_int("run.max_iterations", self.max_iterations, 1, none_allowed=True)


def resolve_condition(name_or_path: str) -> ConditionConfig:
    """A built-in condition by name, or a condition TOML file.

    Raises:
        ConfigError: neither a built-in name nor an existing file.
    """
    if name_or_path in CONDITION_NAMES:
        return builtin_condition(name_or_path)
    if Path(name_or_path).is_file():
        return load_condition_file(name_or_path)
    raise ConfigError(f"condition={name_or_path!r}: neither a condition ({', '.join(CONDITION_NAMES)}) "
                      "nor a TOML file")


def can_resume(run_dir: Path) -> bool:
    """True when ``run_dir`` holds an unfinished run with a checkpoint to continue from."""
    return (not (run_dir / DONE_FILE).is_file() and (run_dir / CONFIG_FILE).is_file()
            and (run_dir / MEMORY_DIR / LOOP_FILE).is_file())


def execute_run(spec: RunSpec, observers_for: ObserverFactory | None = None,
                progress: ProgressCallback | None = None, world_maker: WorldMaker = make_world) -> RunResult:
    """Runs (or resumes) one run as ``spec`` says and returns how it ended; the world is closed afterwards.

    ``world_maker`` builds the world (``emdb run --robot`` passes one whose body is served by another process).

    Raises:
        RunFolderMissingError: ``spec.resume`` names no run folder with a checkpoint.
    """
    world_config = WorldConfig()
    if spec.resume:
        saved = read_run_config(spec.resume)
        rng = run_rng(int(saved["seed"]))
        world = world_maker(str(saved.get("world", spec.world)),
                            WorldConfig.from_dict(saved.get("world_config") or {}), rng)
        try:
            observers = observers_for(world) if observers_for else ()
            return resume(spec.resume, world, observers, rng=rng, progress=progress,
                          trials=spec.trials if spec.extend else None)
        finally:
            world.close()
    run_config = RunConfig(condition=resolve_condition(spec.condition), seed=spec.seed, trials=spec.trials,
                           max_iterations=spec.max_iterations, out_dir=spec.out, world=spec.world,
                           world_config=world_config.to_dict(), memory_from=spec.memory)
    rng = run_rng(spec.seed)
    world = world_maker(spec.world, world_config, rng)
    try:
        observers = observers_for(world) if observers_for else ()
        return run(run_config, world, observers, rng=rng, progress=progress)
    finally:
        world.close()


def run_one(condition: str, seed: int, trials: int, run_dir: Path, world: str = "discrete") -> bool:
    """Runs (or, when its folder holds a checkpoint, resumes) ``condition`` with ``seed`` into ``run_dir``.

    Returns:
        True when the run reached its trial target (``DONE`` written).
    """
    resume_dir = str(run_dir) if can_resume(run_dir) else ""
    spec = RunSpec(condition=condition, seed=seed, trials=trials, out=str(run_dir), resume=resume_dir, world=world)
    return execute_run(spec).done
