"""``emdb reproduce``: the paper's experiment — 3 conditions × N seeds as one-thread processes, then the outputs.

The runs go through :mod:`twin.experiment.executor` (local ``spawn`` processes by default, or Ray). A run whose
folder holds ``DONE`` is skipped; an incomplete folder is handed to the runner, which resumes it from its
checkpoint. Progress is reported through a callback (runs done and trials done over all runs, read from each
run's ``trials.csv``); the library never prints.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from architecture.run import read_run_config
from architecture.run_files import CONFIG_FILE
from twin.errors import ConfigError, TwinError, check_int
from twin.experiment.executor import ExecutorConfig, describe_runs, pending, run_tasks
from twin.experiment.report import CONDITION_ORDER, AnalysisConfig
from twin.experiment.run_folder import is_done, load_run, run_folder_name
from twin.experiment.runs import run_one

if TYPE_CHECKING:
    from twin.experiment.analysis import AnalysisOutputs

RUNS_SUBDIR = "runs"
LOG = logging.getLogger("emdb.reproduce")


@dataclass(frozen=True)
class RunSpec:
    """One run of the experiment.

    Attributes:
        condition: condition name.
        seed: run seed.
        trials: trial target of the run.
        run_dir: its run folder.
        world: world kind handed to the runner (``discrete``).
    """

    condition: str
    seed: int
    trials: int
    run_dir: Path
    world: str = "discrete"


@dataclass(frozen=True)
class ReproduceConfig:
    """The reproduction: which runs, how many processes, where the outputs go.

    Attributes:
        out_dir: output folder (figures, tables, summary, report; run folders under ``runs/``).
        seeds: seeds per condition (0 .. seeds-1).
        jobs: worker processes (None = the machine's core count).
        trials: trials per run (750 in the paper).
        conditions: conditions to run, from ``baseline``, ``top-down``, ``full``.
        world: world kind for every run.
        ray_address: None = local worker processes; ``"local"`` = a local Ray instance; else a Ray cluster.
        analysis: analysis choices and the issue's thresholds.
    """

    out_dir: Path = Path("runs/reproduction")
    seeds: int = 10
    jobs: int | None = None
    trials: int = 750
    conditions: tuple[str, ...] = CONDITION_ORDER
    world: str = "discrete"
    ray_address: str | None = None
    analysis: AnalysisConfig = field(default_factory=AnalysisConfig)

    def __post_init__(self) -> None:
        for name in ("seeds", "trials"):
            check_int(f"reproduce.{name}", getattr(self, name), 1)
        check_int("reproduce.jobs", self.jobs, 1, none_allowed=True)
        if not self.conditions:
            raise ConfigError("reproduce.conditions=(): name at least one condition")
        for name in self.conditions:
            if name not in CONDITION_ORDER:
                raise ConfigError(f"reproduce.conditions: {name!r} is unknown; allowed: {', '.join(CONDITION_ORDER)}")

    @property
    def runs_dir(self) -> Path:
        """Folder holding one folder per run."""
        return self.out_dir / RUNS_SUBDIR

    @property
    def worker_count(self) -> int:
        """``jobs``, or the core count when it is None."""
        return self.jobs if self.jobs is not None else max(1, os.cpu_count() or 1)


class ReproductionError(TwinError, RuntimeError):
    """Some runs failed; the message names them and their errors."""


RunFunction = Callable[[RunSpec], None]
#: Called about once a second with (runs done, runs in all, trials done, trials in all).
ReproduceProgress = Callable[[int, int, int, int], None]


def execute_run(spec: RunSpec) -> None:
    """Runs (or resumes) one run into ``spec.run_dir`` with the architecture's runner; called in a worker."""
    run_one(spec.condition, spec.seed, spec.trials, spec.run_dir, spec.world)


def plan_runs(config: ReproduceConfig) -> list[RunSpec]:
    """Every (condition, seed) run of ``config``, conditions in the given order, seeds ascending."""
    return [RunSpec(condition, seed, config.trials, config.runs_dir / run_folder_name(condition, seed),
                    config.world)
            for condition in config.conditions for seed in range(config.seeds)]


def check_run_folders(specs: Sequence[RunSpec]) -> None:
    """Refuses run folders made with another condition, seed or trial target (a reused ``--out``).

    Such a folder would otherwise be resumed to its own target, or skipped as done, and analysed as this
    reproduction's run.

    Raises:
        ReproductionError: naming the first mismatching folder, the saved and the planned value.
    """
    for spec in specs:
        if not (spec.run_dir / CONFIG_FILE).is_file():
            continue
        saved = read_run_config(spec.run_dir)
        planned = {"condition": spec.condition, "seed": spec.seed, "trials": spec.trials}
        found = {"condition": saved.get("condition"), "seed": saved.get("seed"), "trials": saved.get("trials")}
        for key, value in planned.items():
            if found[key] != value:
                raise ReproductionError(f"{spec.run_dir}: made with {key}={found[key]!r}, this reproduction has "
                                        f"{key}={value!r}; use another --out (or the same settings)")


def pending_runs(specs: Sequence[RunSpec]) -> list[RunSpec]:
    """The runs whose folder has no ``DONE`` marker (new or interrupted runs)."""
    return pending(specs)


def run_all(specs: Sequence[RunSpec], jobs: int, run_function: RunFunction = execute_run,
            poll_s: float = 1.0, progress: ReproduceProgress | None = None,
            ray_address: str | None = None) -> list[tuple[RunSpec, str]]:
    """Runs every spec not yet done through the executor (``jobs`` local processes, or Ray), reporting progress.

    Returns:
        The failed runs with their error text (empty when all succeeded).
    """
    executor = ExecutorConfig(jobs=jobs, ray_address=ray_address, poll_s=poll_s)
    return run_tasks(specs, run_function, executor, progress)


def reproduce(config: ReproduceConfig, run_function: RunFunction = execute_run,
              progress: ReproduceProgress | None = None) -> ReproduceOutcome:
    """Runs the missing runs, analyses every completed run and writes the outputs (figures, tables, report).

    Raises:
        ReproductionError: a run failed (the outputs are still written from the runs that completed).
    """
    from twin.experiment.analysis import analyse  # matplotlib loads only when a reproduction runs

    specs = plan_runs(config)
    check_run_folders(specs)
    config.runs_dir.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    failures = run_all(specs, config.worker_count, run_function, progress=progress, ray_address=config.ray_address)
    elapsed_s = time.perf_counter() - started
    completed = [load_run(spec.run_dir) for spec in specs if is_done(spec.run_dir)]
    LOG.info("%d of %d runs complete; running took %.1f s with %d processes", len(completed), len(specs),
             elapsed_s, config.worker_count)
    failed = {spec.run_dir for spec, _ in failures}
    stopped = [spec for spec in specs if not is_done(spec.run_dir) and spec.run_dir not in failed]
    if stopped:
        raise ReproductionError(f"runs stopped before their trial target: {describe_runs([s.run_dir for s in specs])}")
    if not completed:
        raise ReproductionError("no run completed: " + "; ".join(f"{s.run_dir.name}: {e}" for s, e in failures))
    outputs = analyse(completed, config.out_dir, config.trials, config.analysis)
    if failures:
        raise ReproductionError("runs failed: " + "; ".join(f"{s.run_dir.name}: {e}" for s, e in failures))
    return ReproduceOutcome(outputs, len(completed), len(specs), elapsed_s)


@dataclass(frozen=True)
class ReproduceOutcome:
    """What a reproduction produced.

    Attributes:
        outputs: the analysis outputs (figures, tables, checks, report).
        completed_runs: runs that reached their target. planned_runs: runs of the plan.
        running_s: wall time spent running (not analysing).
    """

    outputs: AnalysisOutputs
    completed_runs: int
    planned_runs: int
    running_s: float
