"""``emdb reproduce``: the paper's experiment — 3 conditions × N seeds as one-thread processes, then the outputs.

Each run is a separate process from a ``spawn`` pool (the child inherits the one-thread variables the CLI set and
calls :func:`architecture.runtime.configure_process` at start). A run whose folder holds ``DONE`` is skipped; an
incomplete folder is handed to the runner, which resumes it from its checkpoint. Progress is reported through a
callback (runs done and trials done over all runs, read from each run's ``trials.csv``); the library never prints.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from architecture.run_files import TRIALS_FILE
from architecture.runtime import configure_process
from twin.errors import ConfigError, TwinError, check_int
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
        analysis: analysis choices and the issue's thresholds.
    """

    out_dir: Path = Path("runs/reproduction")
    seeds: int = 10
    jobs: int | None = None
    trials: int = 750
    conditions: tuple[str, ...] = CONDITION_ORDER
    world: str = "discrete"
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


def pending_runs(specs: Sequence[RunSpec]) -> list[RunSpec]:
    """The runs whose folder has no ``DONE`` marker (new or interrupted runs)."""
    return [spec for spec in specs if not is_done(spec.run_dir)]


def trials_written(run_dir: Path) -> int:
    """Rows of ``trials.csv`` in ``run_dir`` (0 when absent): the trials the run has finished so far."""
    path = run_dir / TRIALS_FILE
    if not path.is_file():
        return 0
    with path.open("rb") as handle:
        return max(0, sum(1 for _ in handle) - 1)


def _start_worker() -> None:
    """Worker start-up: one thread, and Ctrl-C ignored between runs (a run installs its own checkpointing handlers)."""
    configure_process()
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """On Ctrl-C: asks every worker to checkpoint and stop (SIGINT), starts no new run, waits for them."""
    LOG.warning("interrupted: the runs are writing their checkpoints ...")
    for child in multiprocessing.active_children():
        if child.pid is not None:
            os.kill(child.pid, signal.SIGINT)
    pool.shutdown(wait=True, cancel_futures=True)


def run_all(specs: Sequence[RunSpec], jobs: int, run_function: RunFunction = execute_run,
            poll_s: float = 1.0, progress: ReproduceProgress | None = None) -> list[tuple[RunSpec, str]]:
    """Runs every spec not yet done in a spawn pool of ``jobs`` processes, reporting to ``progress``.

    Returns:
        The failed runs with their error text (empty when all succeeded).
    """
    todo = pending_runs(specs)
    total_trials = sum(spec.trials for spec in specs)
    failures: list[tuple[RunSpec, str]] = []
    runs_done = len(specs) - len(todo)

    def refresh() -> None:
        if progress is not None:
            done = sum(min(spec.trials, trials_written(spec.run_dir)) for spec in specs)
            progress(runs_done, len(specs), done, total_trials)

    refresh()
    if todo:
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=min(jobs, len(todo)), mp_context=context,
                                 initializer=_start_worker) as pool:
            futures: dict[Future[None], RunSpec] = {pool.submit(run_function, spec): spec for spec in todo}
            remaining = set(futures)
            try:
                while remaining:
                    finished, remaining = wait(remaining, timeout=poll_s, return_when=FIRST_COMPLETED)
                    for future in finished:
                        error = future.exception()
                        if error is not None:
                            failures.append((futures[future], f"{type(error).__name__}: {error}"))
                        runs_done += 1
                    refresh()
            except KeyboardInterrupt:
                _stop_workers(pool)
    refresh()
    return failures


def reproduce(config: ReproduceConfig, run_function: RunFunction = execute_run,
              progress: ReproduceProgress | None = None) -> ReproduceOutcome:
    """Runs the missing runs, analyses every completed run and writes the outputs (figures, tables, report).

    Raises:
        ReproductionError: a run failed (the outputs are still written from the runs that completed).
    """
    from twin.experiment.analysis import analyse  # matplotlib loads only when a reproduction runs

    specs = plan_runs(config)
    config.runs_dir.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    failures = run_all(specs, config.worker_count, run_function, progress=progress)
    elapsed_s = time.perf_counter() - started
    completed = [load_run(spec.run_dir) for spec in specs if is_done(spec.run_dir)]
    LOG.info("%d of %d runs complete; running took %.1f s with %d processes", len(completed), len(specs),
             elapsed_s, config.worker_count)
    failed = {spec.run_dir for spec, _ in failures}
    stopped = [spec for spec in specs if not is_done(spec.run_dir) and spec.run_dir not in failed]
    if stopped:
        raise ReproductionError(
            f"{len(stopped)} of {len(specs)} runs stopped before their trial target (interrupted); each kept a "
            "checkpoint and resumes where it stopped when the same command runs again")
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
