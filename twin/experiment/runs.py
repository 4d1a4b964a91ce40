"""One run of the architecture on a world, started or resumed: the seam every command and study goes through.

:func:`execute_run` builds the world from the run's generator (through :func:`twin.env.factory.make_world`),
hands it to the architecture's runner and closes it. Observers (a bag recorder, say) are made by the caller from
the built world through ``observers_for``, so this module never needs to know about ``logs``.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from architecture.config import CONDITION_NAMES, ConditionConfig, builtin_condition, load_condition_tables
from architecture.events import RunObserver
from architecture.perceptual_class import PerceptualClassConfig
from architecture.run import (
    ProgressCallback,
    RunConfig,
    RunResult,
    read_run_config,
    refuse_existing_run,
    resume,
    run,
    run_rng,
)
from architecture.run_files import CONFIG_FILE, DONE_FILE, MEMORY_DIR, has_checkpoint
from twin.env.factory import WORLD_NAMES, make_world, resolve_layout
from twin.errors import ConfigError, check_int
from twin.world.base import World
from twin.world.config import LAYOUT_NAMES, WorldConfig

LOG = logging.getLogger("emdb.experiment")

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
        memory: a ``memory/`` folder (or a run folder holding one) to start from (lifelong transfer to this
            world); the run continues at the memory's iteration count and curriculum stage.
        extend: with ``resume``, take ``trials`` as the new target (otherwise the run keeps its own).
        condition_config: a condition given as a config (a study's variant); it replaces ``condition``.
        perceptual_class: point rules of the perceptual classes (None = the defaults).
        layout: the world's layout, ``reference`` or ``twin`` ("" = the condition file's ``[world]`` choice, else
            the world's own: reference for ``discrete``, twin for the twins).
        restart_curriculum: with ``memory``, start the curriculum (iteration count) over on purpose.
        overwrite: start anew in ``out`` even when it holds a run (its files are deleted); without it such a
            folder is refused.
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
    condition_config: ConditionConfig | None = None
    perceptual_class: PerceptualClassConfig | None = None
    layout: str = ""
    restart_curriculum: bool = False
    overwrite: bool = False

    def __post_init__(self) -> None:
        if self.overwrite and self.resume:
            raise ConfigError("overwrite with resume: --overwrite starts a run anew, --resume continues one; "
                              "give one of them")
        if self.world not in WORLD_NAMES:
            raise ConfigError(f"world={self.world!r}: unknown world; allowed: {', '.join(WORLD_NAMES)}")
        if self.layout not in ("", *LAYOUT_NAMES):
            raise ConfigError(f"layout={self.layout!r}: unknown layout; allowed: {', '.join(LAYOUT_NAMES)}")
        if self.layout == "reference" and self.world != "discrete":
            raise ConfigError(f"layout='reference' with world={self.world!r}: the twin has only the 'twin' layout")
        if self.restart_curriculum and not self.memory:
            raise ConfigError("restart_curriculum: only with memory (a run from a fresh memory starts at stage 1)")
        check_int("run.seed", self.seed, 0)
        check_int("run.trials", self.trials, 1)
        check_int("run.max_iterations", self.max_iterations, 1, none_allowed=True)


def resolve_condition(name_or_path: str) -> ConditionConfig:
    """A built-in condition by name, or a condition TOML file.

    Raises:
        ConfigError: neither a built-in name nor an existing file.
    """
    return resolve_run_file(name_or_path)[0]


def resolve_run_file(name_or_path: str) -> tuple[ConditionConfig, WorldConfig]:
    """A built-in condition (with default world settings) or a condition TOML file with its optional ``[world]``
    table (:meth:`twin.world.config.WorldConfig.from_dict` keys, e.g. ``layout_name = "twin"``).

    Raises:
        ConfigError: neither a built-in name nor an existing file, or a bad ``[world]`` table.
    """
    if name_or_path in CONDITION_NAMES:
        return builtin_condition(name_or_path), WorldConfig()
    if Path(name_or_path).is_file():
        condition, tables = load_condition_tables(name_or_path, ("world",))
        world = tables.get("world", {})
        if not isinstance(world, dict):
            raise ConfigError(f"condition={name_or_path!r}: world={world!r}: expected a table")
        return condition, WorldConfig.from_dict(world)
    raise ConfigError(f"condition={name_or_path!r}: neither a condition ({', '.join(CONDITION_NAMES)}) "
                      "nor a TOML file")


def memory_folder(path: str) -> str:
    """The ``memory/`` folder ``path`` names: itself, or the ``memory/`` of the run folder ``path``."""
    inner = Path(path) / MEMORY_DIR
    return str(inner) if not has_checkpoint(Path(path)) and has_checkpoint(inner) else path


def check_transfer(memory: str, condition: ConditionConfig, world_config: WorldConfig) -> None:
    """Checks that a memory can continue under ``condition`` on a world with ``world_config``.

    The memory's run folder (the parent of ``memory/``) records what it learned with; the percept bounds, the
    task policies and the percept fields must be equal (the classes and nodes mean nothing otherwise). A
    different layout is allowed, as a measured case, and logged as a warning.

    Raises:
        ConfigError: the percept bounds, the policies or the percept fields differ.
    """
    source = Path(memory).parent / CONFIG_FILE
    if not source.is_file():
        return
    saved = read_run_config(source.parent)
    old_world = WorldConfig.from_dict(saved.get("world_config") or {})
    if old_world.percept != world_config.percept:
        raise ConfigError(f"memory={memory!r}: learned with percept bounds {old_world.percept}, this world uses "
                          f"{world_config.percept}; the bounds must be equal for a memory to transfer")
    old_condition = saved.get("architecture", {})
    for key in ("task_policies", "percept_fields"):
        if key in old_condition and tuple(old_condition[key]) != tuple(getattr(condition, key)):
            raise ConfigError(f"memory={memory!r}: learned with {key} {tuple(old_condition[key])}, this run has "
                              f"{tuple(getattr(condition, key))}; they must be equal for a memory to transfer")
    if old_world.layout_name and world_config.layout_name and old_world.layout_name != world_config.layout_name:
        LOG.warning("memory %s was learned on the %s layout, continued on the %s layout: its perceptual classes "
                    "may not cover this world's percepts", memory, old_world.layout_name, world_config.layout_name)


def can_resume(run_dir: Path) -> bool:
    """True when ``run_dir`` holds an unfinished run with a checkpoint to continue from."""
    return (not (run_dir / DONE_FILE).is_file() and (run_dir / CONFIG_FILE).is_file()
            and has_checkpoint(run_dir / MEMORY_DIR))


def execute_run(spec: RunSpec, observers_for: ObserverFactory | None = None,
                progress: ProgressCallback | None = None, world_maker: WorldMaker = make_world) -> RunResult:
    """Runs (or resumes) one run as ``spec`` says and returns how it ended; the world is closed afterwards.

    ``world_maker`` builds the world (``emdb run --robot`` passes one whose body is served by another process).

    Raises:
        RunFolderMissingError: ``spec.resume`` names no run folder with a checkpoint.
        RunFolderExistsError: ``spec.out`` already holds a run and ``spec.overwrite`` is off.
    """
    if spec.out and not spec.resume and not spec.overwrite:  # before the world is built (run() checks again)
        refuse_existing_run(Path(spec.out))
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
    if spec.condition_config is not None:
        condition, world_config = spec.condition_config, WorldConfig()
    else:
        condition, world_config = resolve_run_file(spec.condition)
    if spec.layout:
        world_config = dataclasses.replace(world_config, layout_name=spec.layout)
    world_config = resolve_layout(spec.world, world_config)
    memory = memory_folder(spec.memory) if spec.memory else ""
    if memory:
        check_transfer(memory, condition, world_config)
    run_config = RunConfig(condition=condition, seed=spec.seed, trials=spec.trials,
                           max_iterations=spec.max_iterations, out_dir=spec.out, world=spec.world,
                           world_config=world_config.to_dict(), memory_from=memory,
                           perceptual_class=spec.perceptual_class or PerceptualClassConfig(),
                           restart_curriculum=spec.restart_curriculum)
    rng = run_rng(spec.seed)
    world = world_maker(spec.world, world_config, rng)
    try:
        observers = observers_for(world) if observers_for else ()
        return run(run_config, world, observers, rng=rng, progress=progress, overwrite=spec.overwrite)
    finally:
        world.close()


def run_one(condition: str | ConditionConfig, seed: int, trials: int, run_dir: Path, world: str = "discrete",
            perceptual_class: PerceptualClassConfig | None = None) -> bool:
    """Runs (or, when its folder holds a checkpoint, resumes) ``condition`` with ``seed`` into ``run_dir``.

    Args:
        condition: a condition name or TOML file, or a condition config.
        seed: run seed. trials: trial target. run_dir: the run folder. world: world name.
        perceptual_class: point rules of the perceptual classes (None = the defaults).

    Returns:
        True when the run reached its trial target (``DONE`` written).
    """
    resume_dir = str(run_dir) if can_resume(run_dir) else ""
    config = condition if isinstance(condition, ConditionConfig) else None
    name = condition.name if isinstance(condition, ConditionConfig) else condition
    spec = RunSpec(condition=name, seed=seed, trials=trials, out=str(run_dir), resume=resume_dir, world=world,
                   condition_config=config, perceptual_class=perceptual_class)
    return execute_run(spec).done


def check_resume_flags(resume_dir: str, given: Mapping[str, Any]) -> None:
    """Refuses flags given with a resume that conflict with the run being resumed.

    A resume continues a run as it was made, so a flag that names another value than the saved one (the
    condition, the seed, the world, ...) is an error, not something to ignore. ``given`` holds only the flags the
    user gave, by field name (``condition``, ``seed``, ``world``, ``layout``, ``memory``, ``max_iterations``,
    ``restart_curriculum``, ``out``, ``overwrite``).

    Raises:
        ConfigError: naming the flag, its value and the run's own value.
        RunFolderMissingError: ``resume_dir`` is not a run folder.
    """
    saved = read_run_config(resume_dir)
    world_config = WorldConfig.from_dict(saved.get("world_config") or {})
    for name, value in given.items():
        if name == "condition":
            same = resolve_condition(str(value)).to_dict() == ConditionConfig.from_dict(saved["architecture"]).to_dict()
            recorded: Any = saved.get("condition")
        elif name == "out":
            same = Path(str(value)).resolve() == Path(resume_dir).resolve()
            recorded = resume_dir
        elif name == "memory":
            recorded = saved.get("memory_from", "")
            same = bool(recorded) and Path(memory_folder(str(value))).resolve() == Path(recorded).resolve()
        elif name == "layout":
            recorded = world_config.layout_name
            same = value == recorded
        elif name == "overwrite":
            recorded, same = "a resume", not value
        else:
            recorded = saved.get(name)
            same = value == recorded
        if not same:
            flag = "--" + name.replace("_", "-")
            raise ConfigError(f"{flag} {value} with --resume {resume_dir}: the run was made with {name}="
                              f"{recorded!r}; a resume continues the run as it was made (drop {flag}, or start a "
                              "new run with --out)")
