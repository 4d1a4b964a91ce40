"""``emdb reproduce``: the paper's experiment — 3 conditions × N seeds as one-thread processes, then the outputs.

Each run is a separate process from a ``spawn`` pool (the child imports :mod:`twin` first, which sets the thread
variables before numpy or torch load). A run whose folder holds ``DONE`` is skipped; an incomplete folder is
handed to the runner, which resumes it from its checkpoint. Progress is shown with tqdm: runs done and trials
done over all runs (read from each run's ``trials.csv``).
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from twin.errors import ConfigError, EmdbError
from twin.report import CONDITION_ORDER, AnalysisConfig
from twin.run_results import TRIALS_FILE, is_done, load_run, run_folder_name
from twin.validation import check_int

if TYPE_CHECKING:
    from twin.analysis import AnalysisOutputs

RUNS_SUBDIR = "runs"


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
        show: open Fig. 4 at the end when a display exists.
        world: world kind for every run.
        analysis: analysis choices and the issue's thresholds.
    """

    out_dir: Path = Path("runs/reproduction")
    seeds: int = 10
    jobs: int | None = None
    trials: int = 750
    conditions: tuple[str, ...] = CONDITION_ORDER
    show: bool = True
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


class ReproductionError(EmdbError, RuntimeError):
    """Some runs failed; the message names them and their errors."""


RunFunction = Callable[[RunSpec], None]


def execute_run(spec: RunSpec) -> None:
    """Runs (or resumes) one run into ``spec.run_dir`` with the architecture's runner; called in a worker."""
    from twin.run_job import run_one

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


def _progress_bars(total_runs: int, done_runs: int, total_trials: int):  # type: ignore[no-untyped-def]
    from tqdm import tqdm

    runs_bar = tqdm(total=total_runs, initial=done_runs, desc="runs", unit="run", position=0)
    trials_bar = tqdm(total=total_trials, desc="trials", unit="trial", position=1, smoothing=0.05)
    return runs_bar, trials_bar


def _ignore_sigint_when_idle() -> None:
    """Worker start-up: Ctrl-C is ignored between runs; a run installs its own checkpointing handlers."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """On Ctrl-C: asks every worker to checkpoint and stop (SIGINT), starts no new run, waits for them."""
    print("\ninterrupted: the runs are writing their checkpoints ...", flush=True)
    for child in multiprocessing.active_children():
        if child.pid is not None:
            os.kill(child.pid, signal.SIGINT)
    pool.shutdown(wait=True, cancel_futures=True)


def run_all(specs: Sequence[RunSpec], jobs: int, run_function: RunFunction = execute_run,
            poll_s: float = 1.0) -> list[tuple[RunSpec, str]]:
    """Runs every spec not yet done in a spawn pool of ``jobs`` processes, with progress bars.

    Returns:
        The failed runs with their error text (empty when all succeeded).
    """
    todo = pending_runs(specs)
    total_trials = sum(spec.trials for spec in specs)
    runs_bar, trials_bar = _progress_bars(len(specs), len(specs) - len(todo), total_trials)
    failures: list[tuple[RunSpec, str]] = []

    def refresh() -> None:
        done = sum(min(spec.trials, trials_written(spec.run_dir)) for spec in specs)
        trials_bar.update(done - trials_bar.n)

    try:
        refresh()
        if todo:
            context = multiprocessing.get_context("spawn")
            with ProcessPoolExecutor(max_workers=min(jobs, len(todo)), mp_context=context,
                                     initializer=_ignore_sigint_when_idle) as pool:
                futures: dict[Future[None], RunSpec] = {pool.submit(run_function, spec): spec for spec in todo}
                remaining = set(futures)
                try:
                    while remaining:
                        finished, remaining = wait(remaining, timeout=poll_s, return_when=FIRST_COMPLETED)
                        for future in finished:
                            error = future.exception()
                            if error is not None:
                                failures.append((futures[future], f"{type(error).__name__}: {error}"))
                            runs_bar.update(1)
                        refresh()
                except KeyboardInterrupt:
                    _stop_workers(pool)
        refresh()
    finally:
        trials_bar.close()
        runs_bar.close()
    return failures


def show_figure(path: Path, show: bool) -> None:
    """Prints ``path``; with ``show`` and a display (``DISPLAY`` set) also opens it in a matplotlib window."""
    print(f"Fig. 4: {path}")
    if not show or not os.environ.get("DISPLAY"):
        return
    import matplotlib.image as mpimg
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(figsize=(10, 5.6))
    axes.imshow(mpimg.imread(path))
    axes.axis("off")
    figure.tight_layout()
    plt.show()


def reproduce(config: ReproduceConfig, run_function: RunFunction = execute_run) -> AnalysisOutputs:
    """Runs the missing runs, analyses every completed run, writes the outputs and shows Fig. 4.

    Raises:
        ReproductionError: a run failed (the outputs are still written from the runs that completed).
    """
    from twin.analysis import analyse  # matplotlib loads only when a reproduction runs

    specs = plan_runs(config)
    config.runs_dir.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    failures = run_all(specs, config.worker_count, run_function)
    elapsed_s = time.perf_counter() - started
    completed = [load_run(spec.run_dir) for spec in specs if is_done(spec.run_dir)]
    print(f"{len(completed)} of {len(specs)} runs complete; running took {elapsed_s:.1f} s "
          f"with {config.worker_count} processes")
    failed = {spec.run_dir for spec, _ in failures}
    stopped = [spec for spec in specs if not is_done(spec.run_dir) and spec.run_dir not in failed]
    if stopped:
        raise ReproductionError(
            f"{len(stopped)} of {len(specs)} runs stopped before their trial target (interrupted); each kept a "
            "checkpoint and resumes where it stopped when the same command runs again")
    if not completed:
        raise ReproductionError("no run completed: " + "; ".join(f"{s.run_dir.name}: {e}" for s, e in failures))
    outputs = analyse(completed, config.out_dir, config.trials, config.analysis)
    for check in outputs.checks:
        result = "n/a" if check.passed is None else ("PASS" if check.passed else "FAIL")
        print(f"  [{result}] {check.name}: {check.detail}")
    print(f"Report: {outputs.files['report']}")
    show_figure(outputs.fig4, config.show)
    if failures:
        raise ReproductionError("runs failed: " + "; ".join(f"{s.run_dir.name}: {e}" for s, e in failures))
    return outputs
