"""Runs of the architecture on a world: the run folder, checkpoints, resume, observers.

``run(config, world)`` drives an :class:`~architecture.agent.Agent` until ``config.trials`` trials are done (or
``max_iterations``), writing the run folder of ``docs/contracts.md``. The caller builds the world; for an exact
resume the world must draw from the generator handed to :func:`run` (``run_rng(seed)``). SIGINT, SIGTERM and
SIGHUP finish the current iteration, checkpoint and return cleanly (``RunResult.stop_signal``; a second one stops
at once); :func:`resume` continues such a run and produces the same ``trials.csv`` as an uninterrupted run.
"""

from __future__ import annotations

import dataclasses
import json
import signal
import threading
import zlib
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType
from typing import Any

import numpy as np

from architecture.agent import Agent, StepResult
from architecture.bootstrap import build_memory
from architecture.checkpoint import (
    CheckpointConfig,
    CheckpointWriter,
    ChecksumError,
    load_memory_into,
    read_loop,
    restore_world_and_rng,
    select_intact_checkpoint,
)
from architecture.classifier import ClassifierConfig
from architecture.config import ConditionConfig, builtin_condition
from architecture.drives import Drive
from architecture.errors import (
    ArchitectureConfigError,
    ArchitectureError,
    RunFolderDamagedError,
    RunFolderExistsError,
    RunFolderMissingError,
)
from architecture.events import IterationRecord, RunObserver, RunStart, TrialRecord
from architecture.goals import Goal
from architecture.interrupts import STOP_SIGNALS, Interrupted
from architecture.nodes import CNode, PNode, Policy
from architecture.numeric_provenance import PROVENANCE_FILE, record_resume, record_start
from architecture.perceptual_class import PerceptualClassConfig, PerceptualClassStore
from architecture.run_files import (
    CHECKPOINT_FILE,
    CONFIG_FILE,
    DONE_FILE,
    EVENTS_FILE,
    ITERATIONS_FILE,
    ITERATIONS_HEADER,
    MEMORY_DIR,
    MEMORY_SNAPSHOT_FILE,
    TRIALS_FILE,
    TRIALS_HEADER,
    has_checkpoint,
)
from architecture.snapshot import memory_snapshot
from architecture.validation import Validator
from architecture.world_api import WorldLike


@dataclass(frozen=True)
class RunConfig:
    """One run.

    Attributes:
        condition: the experimental condition.
        seed: seed of the run's single generator.
        trials: the run ends after this many trials (750 in the paper).
        max_iterations: iteration cap (None = none).
        out_dir: the run folder (default ``runs/<condition>_seed<N>``).
        world: the world's name (recorded; the caller builds the world).
        world_config: the world's config as plain values (recorded in ``config.json``).
        classifier: the perceptual classes' network and training schedule.
        perceptual_class: point rules of the perceptual classes.
        stop_after_iterations: checkpoint and stop once this many iterations are done in total (tests of resume).
        checkpoint_every_trials: checkpoint every this many trial ends (1 = every trial end).
        memory_from: a ``memory/`` folder whose graph and classes the run starts from (lifelong transfer to a new
            world: trials are counted afresh, the iteration count and so the curriculum stage continue from the
            memory's unless ``restart_curriculum``).
        restart_curriculum: with ``memory_from``, start the iteration count (and the curriculum) at 0 on purpose.
        start_iteration: the iteration count the run started from (set by :func:`run` from ``memory_from``; 0 for
            a fresh memory). ``max_iterations`` and ``stop_after_iterations`` count from it.
        checkpoint_fsync: flush checkpoints to disk (survive a power loss, not just a killed process; slower).
    """

    condition: ConditionConfig = field(default_factory=lambda: builtin_condition("full"))
    seed: int = 0
    trials: int = 750
    max_iterations: int | None = None
    out_dir: str = ""
    world: str = "discrete"
    world_config: dict[str, Any] = field(default_factory=dict)
    classifier: ClassifierConfig = field(default_factory=ClassifierConfig)
    perceptual_class: PerceptualClassConfig = field(default_factory=PerceptualClassConfig)
    stop_after_iterations: int | None = None
    checkpoint_every_trials: int = 1
    memory_from: str = ""
    checkpoint_fsync: bool = False
    restart_curriculum: bool = False
    start_iteration: int = 0

    def __post_init__(self) -> None:
        check = Validator(ArchitectureConfigError)
        check.integer("run.seed", self.seed, 0)
        check.integer("run.trials", self.trials, 1)
        for name in ("max_iterations", "stop_after_iterations"):
            check.integer(f"run.{name}", getattr(self, name), 0, none_allowed=True)
        check.integer("run.checkpoint_every_trials", self.checkpoint_every_trials, 1)
        check.flag("run.checkpoint_fsync", self.checkpoint_fsync)
        check.integer("run.start_iteration", self.start_iteration, 0)
        if not isinstance(self.restart_curriculum, bool):
            raise ArchitectureConfigError(f"run.restart_curriculum={self.restart_curriculum!r}: expected true or false")

    @property
    def run_dir(self) -> Path:
        """The run folder."""
        return Path(self.out_dir) if self.out_dir else Path("runs") / f"{self.condition.name}_seed{self.seed}"

    def to_dict(self) -> dict[str, Any]:
        """Plain values for ``config.json`` (``condition`` holds the condition's name at the top level)."""
        return {"condition": self.condition.name, "seed": self.seed, "trials": self.trials,
                "max_iterations": self.max_iterations, "world": self.world, "world_config": self.world_config,
                "architecture": self.condition.to_dict(), "classifier": self.classifier.to_dict(),
                "perceptual_class": dataclasses.asdict(self.perceptual_class),
                "checkpoint_every_trials": self.checkpoint_every_trials, "memory_from": self.memory_from,
                "checkpoint_fsync": self.checkpoint_fsync,

                "restart_curriculum": self.restart_curriculum, "start_iteration": self.start_iteration}

    @staticmethod
    def from_dict(data: dict[str, Any], **overrides: Any) -> RunConfig:
        """Rebuilds a config written by :meth:`to_dict` (``overrides`` replace fields, e.g. ``trials``)."""
        values: dict[str, Any] = dict(
            condition=ConditionConfig.from_dict(data["architecture"]), seed=int(data["seed"]),
            trials=int(data["trials"]), max_iterations=data.get("max_iterations"), out_dir="",
            world=data.get("world", "discrete"), world_config=data.get("world_config", {}),
            classifier=ClassifierConfig.from_dict(data["classifier"]),
            perceptual_class=PerceptualClassConfig.from_dict(data["perceptual_class"]),
            checkpoint_every_trials=int(data.get("checkpoint_every_trials", 1)),
            memory_from=data.get("memory_from", ""), checkpoint_fsync=bool(data.get("checkpoint_fsync", False)),
            restart_curriculum=bool(data.get("restart_curriculum", False)),
            start_iteration=int(data.get("start_iteration", 0)))
        values.update(overrides)
        return RunConfig(**values)


@dataclass(frozen=True)
class RunResult:
    """How a run ended.

    Attributes:
        run_dir: the run folder. iterations: iterations done by this run (a transferred memory's earlier ones
        not counted). trials: trials done.
        done: the trial target was reached (``DONE`` written). interrupted: stopped by a signal or
        ``stop_after_iterations``.
        checkpoint_s: wall time this call spent writing checkpoints.
        training_s: wall time this call spent in training calls of the perceptual classes.
        stop_signal: the signal that stopped the run (None: not stopped by a signal).
    """

    run_dir: Path
    iterations: int
    trials: int
    done: bool
    interrupted: bool
    checkpoint_s: float = 0.0
    training_s: float = 0.0
    stop_signal: int | None = None


#: Called after every trial end with (trials done, trial target); the CLI draws its progress from it.
ProgressCallback = Callable[[int, int], None]


def run_rng(seed: int) -> np.random.Generator:
    """The run's single generator (hand it to the world and to :func:`run`)."""
    return np.random.default_rng(seed)


class _StopFlag:
    """Set by a stop signal (SIGINT, SIGTERM, SIGHUP); the loop checks it between iterations.

    A second stop signal while the first is being honoured raises :class:`~architecture.interrupts.Interrupted`
    at once (the last committed checkpoint stays whole: a checkpoint write is atomic even against a kill)."""

    def __init__(self) -> None:
        self.signum: int | None = None

    @property
    def stop(self) -> bool:
        return self.signum is not None

    def __call__(self, signum: int, frame: FrameType | None) -> None:
        if self.signum is not None:
            raise Interrupted(signum)
        self.signum = signum


@contextmanager
def _signal_handlers(flag: _StopFlag) -> Iterator[None]:
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {sig: signal.signal(sig, flag) for sig in STOP_SIGNALS}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


#: The run's append-only files, by the key of their committed length in a checkpoint's loop state.
_APPENDED = {"trials": (TRIALS_FILE, TRIALS_HEADER), "iterations": (ITERATIONS_FILE, ITERATIONS_HEADER),
             "events": (EVENTS_FILE, "")}


def check_run_files(run_dir: Path, loop: dict[str, Any]) -> None:
    """Checks that each append-only file of ``run_dir`` starts with the bytes a checkpoint committed.

    ``loop["files"]`` holds each file's committed length and CRC-32 (a checkpoint of an older writer has none:
    nothing is checked).

    Raises:
        ChecksumError: a file is missing, shorter than committed (cut short) or its committed bytes changed.
    """
    for key, (length, crc) in (loop.get("files") or {}).items():
        path = run_dir / _APPENDED[key][0]
        if not path.is_file():
            raise ChecksumError(f"{path}: missing, the checkpoint committed {length} bytes of it; put the file "
                                "back, or start the run anew with --overwrite")
        with path.open("rb") as handle:
            data = handle.read(length)
        if len(data) < length:
            raise ChecksumError(f"{path}: {len(data)} bytes, the checkpoint committed {length} (the file was cut "
                                "short); put the whole file back, or start the run anew with --overwrite")
        if zlib.crc32(data) != crc:
            raise ChecksumError(f"{path}: checksum mismatch of the {length} bytes the checkpoint committed (the "
                                "file was changed); put the file back, or start the run anew with --overwrite")


class _RunFiles:
    """The append-only files of a run folder, cut back to a checkpoint's committed bytes on resume.

    Each file's length and CRC-32 are kept up to date as lines are written (:meth:`committed`, saved in every
    checkpoint, checked by :func:`check_run_files` before a resume)."""

    def __init__(self, run_dir: Path, loop: dict[str, Any] | None) -> None:
        self.rows: dict[str, int] = {}
        self.handles = {}
        self._length: dict[str, int] = {}
        self._crc: dict[str, int] = {}
        for key, (name, header) in _APPENDED.items():
            path = run_dir / name
            if loop is None:
                path.write_bytes(header.encode())
                self.rows[key], self._length[key], self._crc[key] = 0, len(header), zlib.crc32(header.encode())
            elif loop.get("files"):  # cut back to the committed bytes (checked by check_run_files)
                length, crc = loop["files"][key]
                with path.open("r+b") as handle:
                    handle.truncate(length)
                self.rows[key], self._length[key], self._crc[key] = loop["rows"][key], length, crc
            else:  # an older writer's checkpoint: rows only
                lines = path.read_text().splitlines(keepends=True) if path.exists() else [header]
                data = "".join(lines[:loop["rows"][key] + (1 if header else 0)]).encode()
                path.write_bytes(data)
                self.rows[key], self._length[key], self._crc[key] = loop["rows"][key], len(data), zlib.crc32(data)
            self.handles[key] = path.open("ab")

    def write(self, key: str, line: str) -> None:
        data = line.encode()
        self.handles[key].write(data)
        self.rows[key] += 1
        self._length[key] += len(data)
        self._crc[key] = zlib.crc32(data, self._crc[key])

    def committed(self) -> dict[str, list[int]]:
        """Each file's length in bytes and CRC-32 so far, for a checkpoint (flush first)."""
        return {key: [self._length[key], self._crc[key]] for key in self._length}

    def flush(self) -> None:
        for handle in self.handles.values():
            handle.flush()

    def close(self) -> None:
        for handle in self.handles.values():
            handle.close()

    def abandon(self) -> None:
        """Closes the files after a failure (a full disk, say), ignoring what their unflushed rows raise: those
        rows lie after the committed bytes, which a resume cuts back to."""
        for handle in self.handles.values():
            try:
                handle.close()
            except OSError:
                pass


def _iteration_row(step: StepResult, counts: dict[str, int]) -> str:
    rewards = json.dumps({k: round(v, 3) for k, v in step.rewards.items()}, separators=(",", ":"))
    rewards = '"' + rewards.replace('"', '""') + '"'
    return (f"{step.iteration},{step.trial},{step.stage},{step.policy},{int(step.success)},{rewards},"
            f"{counts['goals']},{counts['pnodes']},{counts['cnodes']}\n")


def _counts(agent: Agent) -> dict[str, int]:
    memory = agent.memory
    return {"goals": memory.count(Goal), "pnodes": memory.count(PNode), "cnodes": memory.count(CNode)}


def _record(step: StepResult, agent: Agent, counts: dict[str, int]) -> IterationRecord:
    memory, act = agent.memory, step.activations
    return IterationRecord(
        iteration=step.iteration, trial=step.trial, iteration_in_trial=step.iteration_in_trial, stage=step.stage,
        policy=step.policy, success=step.success, percept_before=step.percept_before.copy(),
        percept_after=step.percept_after.copy(), sensors=dict(step.sensors), rewards=dict(step.rewards),
        goal_activations={g.name: act.get(g.name, 0.0) for g in memory.of_type(Goal)},
        drive_activations={d.name: act.get(d.name, 0.0) for d in memory.of_type(Drive)},
        policy_activations={p.name: act.get(p.name, 0.0) for p in memory.of_type(Policy)},
        node_counts=dict(counts), reason=step.reason)


def _make_agent(config: RunConfig, rng: np.random.Generator) -> Agent:
    store = PerceptualClassStore(config.classifier, config.perceptual_class, rng)
    return Agent(config.condition, build_memory(config.condition), store, rng)


def _loop(config: RunConfig, agent: Agent, world: WorldLike, rng: np.random.Generator, files: _RunFiles,
          writer: CheckpointWriter, observers: Sequence[RunObserver], progress: ProgressCallback | None) -> RunResult:
    run_dir = config.run_dir
    flag = _StopFlag()
    start = RunStart(config.condition.name, config.seed, config.to_dict(), config.world,
                     tuple(config.condition.task_policies), tuple(config.condition.percept_fields))
    for observer in observers:
        observer.on_run_start(start)

    def checkpoint() -> None:
        files.flush()
        writer.save(agent, world, rng, {"rows": dict(files.rows), "files": files.committed(),
                                        "stage": int(world.stage)})

    def done_here() -> int:
        return agent.iteration - config.start_iteration

    def finished() -> bool:
        capped = config.max_iterations is not None and done_here() >= config.max_iterations
        return agent.trial >= config.trials or capped

    interrupted = False
    training_before = agent.store.bank.train_seconds if isinstance(agent.store, PerceptualClassStore) else 0.0
    if progress is not None:
        progress(agent.trial, config.trials)
    try:
        with _signal_handlers(flag):
            while not finished():
                step = agent.step(world)
                counts = _counts(agent)
                files.write("iterations", _iteration_row(step, counts))
                for event in step.events:
                    files.write("events", json.dumps(dataclasses.asdict(event)) + "\n")
                if observers:
                    record = _record(step, agent, counts)
                    for observer in observers:
                        observer.on_iteration(record)
                        for event in step.events:
                            observer.on_memory_event(event)
                if step.trial_ended:
                    trial = TrialRecord(step.iteration, step.trial, step.iteration_in_trial, step.finished)
                    files.write("trials",
                                f"{trial.iteration},{trial.trial},{trial.iterations},{int(trial.finished)}\n")
                    for observer in observers:
                        observer.on_trial_end(trial)
                    if progress is not None:
                        progress(agent.trial, config.trials)
                    if agent.trial % config.checkpoint_every_trials == 0:
                        checkpoint()
                stop_after = config.stop_after_iterations
                stop_now = stop_after is not None and done_here() >= stop_after
                if (flag.stop or stop_now) and not finished():
                    interrupted = True
                    break
            # the end, still under the handlers: a stop signal now is recorded, a second one stops at once
            checkpoint()
            writer.close()
            (run_dir / MEMORY_SNAPSHOT_FILE).write_text(json.dumps(memory_snapshot(agent.memory, agent.store,
                                                                                   agent.iteration), indent=1))
            files.close()
            done = not interrupted and agent.trial >= config.trials
            if done:
                (run_dir / DONE_FILE).write_text(f"{done_here()} iterations, {agent.trial} trials\n")
            for observer in observers:
                observer.on_run_end()
    except BaseException:  # a full disk, a second stop signal, ...: the last committed checkpoint stays whole
        files.abandon()
        writer.abandon()
        raise
    training_s = agent.store.bank.train_seconds - training_before if isinstance(agent.store, PerceptualClassStore) \
        else 0.0
    return RunResult(run_dir, done_here(), agent.trial, done, interrupted, writer.seconds, training_s, flag.signum)


def _continue_from(config: RunConfig, agent: Agent, world: WorldLike) -> RunConfig:
    """Loads ``config.memory_from`` into ``agent``; returns ``config`` with the iteration count it continues from.

    Raises:
        RunFolderMissingError: ``memory_from`` holds no checkpoint.
        ArchitectureConfigError: the memory recorded a curriculum stage that ``world`` does not give at its
            iteration count (the two worlds' stage thresholds differ; ``restart_curriculum`` starts over instead).
    """
    folder = Path(config.memory_from)
    if not has_checkpoint(folder):
        raise RunFolderMissingError(f"memory={str(folder)!r}: not a memory folder (no checkpoint); give the "
                                    f"{MEMORY_DIR}/ folder of a run")
    keep = not config.restart_curriculum
    load_memory_into(agent, folder, with_loop=False, keep_iteration=keep)
    recorded = read_loop(folder).get("stage")
    if keep and recorded is not None:
        world.set_iteration(agent.iteration)
        if int(world.stage) != int(recorded):
            raise ArchitectureConfigError(
                f"memory={str(folder)!r}: recorded at iteration {agent.iteration} in curriculum stage {recorded}, "
                f"but this world puts that iteration in stage {int(world.stage)} (different stage thresholds); "
                "use restart_curriculum to start the curriculum over")
    return dataclasses.replace(config, start_iteration=agent.iteration)


#: The files a run writes into its folder (``docs/contracts.md``, "Run folder"); ``--overwrite`` deletes these.
RUN_FOLDER_FILES = (CONFIG_FILE, TRIALS_FILE, ITERATIONS_FILE, EVENTS_FILE, MEMORY_SNAPSHOT_FILE, DONE_FILE,
                    PROVENANCE_FILE)


def holds_run(run_dir: Path) -> bool:
    """True when ``run_dir`` holds a run worth keeping: a checkpoint (resumable or finished) or ``DONE``.

    A folder a run was started in but killed before its first checkpoint holds nothing to resume and is not one.
    """
    return has_checkpoint(run_dir / MEMORY_DIR) or (run_dir / DONE_FILE).is_file() \
        or (run_dir / MEMORY_DIR).is_dir() and any((run_dir / MEMORY_DIR).glob("checkpoint-*.json"))


def _describe_run(run_dir: Path) -> str:
    """``"finished, 120 trials"`` / ``"stopped at trial 37"`` for the refusal message (best effort)."""
    try:
        trials = int(read_loop(run_dir / MEMORY_DIR)["agent"]["trial"])
    except (ArchitectureError, OSError, ValueError, KeyError, TypeError):
        return "finished" if (run_dir / DONE_FILE).is_file() else "stopped"
    return f"finished, {trials} trials" if (run_dir / DONE_FILE).is_file() else f"stopped at trial {trials}"


def refuse_existing_run(run_dir: Path) -> None:
    """Raises :class:`RunFolderExistsError` when ``run_dir`` holds a run (:func:`holds_run`)."""
    if holds_run(run_dir):
        raise RunFolderExistsError(
            f"out={str(run_dir)!r}: already holds a run ({_describe_run(run_dir)}); continue it with "
            f"--resume {run_dir}, or start it anew with --overwrite (deletes that run's files)")


def clear_run_folder(run_dir: Path) -> None:
    """Deletes the files a run wrote into ``run_dir`` (:data:`RUN_FOLDER_FILES`), nothing else.

    ``memory/`` is left to the new run's checkpoint writer: it writes into the files the old manifest does not
    name and deletes the old checkpoint's files after its first commit."""
    for name in RUN_FOLDER_FILES:
        (run_dir / name).unlink(missing_ok=True)


def run(config: RunConfig, world: WorldLike, observers: Sequence[RunObserver] = (), *,
        rng: np.random.Generator | None = None, progress: ProgressCallback | None = None,
        overwrite: bool = False) -> RunResult:
    """Runs ``config`` on ``world`` from a fresh (or transferred, ``memory_from``) memory.

    A transferred memory continues at its iteration count and curriculum stage (``config.json`` records it as
    ``start_iteration``) unless ``config.restart_curriculum``; trials are counted afresh on the new world.

    Args:
        config: the run.
        world: the world, built by the caller; it should draw from ``rng``.
        observers: receive copies of every step; they never change the run.
        rng: the run's generator (``run_rng(config.seed)``); made from the seed when omitted.
        progress: called with (trials done, trial target) at the start and after every trial end.
        overwrite: delete a run already in the run folder (:func:`clear_run_folder`) instead of refusing.

    Raises:
        RunFolderExistsError: the run folder holds a run (:func:`holds_run`) and ``overwrite`` is off.
    """
    if overwrite:
        clear_run_folder(config.run_dir)
    else:
        refuse_existing_run(config.run_dir)
    rng = rng if rng is not None else run_rng(config.seed)
    agent = _make_agent(config, rng)
    if config.memory_from:
        config = _continue_from(config, agent, world)
    run_dir = config.run_dir
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / DONE_FILE).unlink(missing_ok=True)
    (run_dir / CONFIG_FILE).write_text(json.dumps(config.to_dict(), indent=1))
    record_start(run_dir)
    agent.start(world)
    files = _RunFiles(run_dir, None)
    writer = CheckpointWriter(run_dir / MEMORY_DIR, resume=False,
                              config=CheckpointConfig(fsync=config.checkpoint_fsync))
    return _loop(config, agent, world, rng, files, writer, observers, progress)


def resume(run_dir: str | Path, world: WorldLike, observers: Sequence[RunObserver] = (), *,
           rng: np.random.Generator | None = None, progress: ProgressCallback | None = None,
           stop_after_iterations: int | None = None, trials: int | None = None) -> RunResult:
    """Continues the run in ``run_dir`` from its last checkpoint (same ``trials.csv`` as an uninterrupted run).

    Args:
        run_dir: a run folder with ``config.json`` and ``memory/``.
        world: a world of the same kind, drawing from ``rng``; its state is replaced by the checkpoint's.
        observers: as :func:`run`.
        rng: the world's generator; its state is replaced by the checkpoint's.
        progress: as :func:`run`.
        stop_after_iterations: stop again after this many iterations in total.
        trials: a new trial target; above the recorded one it extends the run (``config.json`` is updated), below
            the trials already done it is refused. None keeps the recorded target.

    Raises:
        RunFolderMissingError: ``run_dir`` or its checkpoint does not exist.
        ArchitectureConfigError: ``trials`` is below the trials the run has already done.
    """
    folder = Path(run_dir)
    data = read_run_config(folder)
    memory = folder / MEMORY_DIR
    if not has_checkpoint(memory):
        raise RunFolderMissingError(f"resume={str(folder)!r}: the run folder has no checkpoint "
                                    f"({MEMORY_DIR}/{CHECKPOINT_FILE}); only a run that was started can be resumed")
    select_intact_checkpoint(memory, lambda manifest: check_run_files(folder, manifest["loop"]))
    done_trials = int(read_loop(memory)["agent"]["trial"])
    if trials is not None:
        Validator(ArchitectureConfigError).integer("run.trials", trials, max(done_trials, 1))
        if trials != int(data["trials"]):
            data = {**data, "trials": trials}
            (folder / CONFIG_FILE).write_text(json.dumps(data, indent=1))
            (folder / DONE_FILE).unlink(missing_ok=True)
    config = RunConfig.from_dict(data, out_dir=str(folder), stop_after_iterations=stop_after_iterations)
    record_resume(folder)
    rng = rng if rng is not None else run_rng(config.seed)
    agent = _make_agent(config, rng)
    load_memory_into(agent, memory, with_loop=True)
    restore_world_and_rng(memory, world, rng)
    files = _RunFiles(folder, read_loop(memory))
    writer = CheckpointWriter(memory, resume=True, config=CheckpointConfig(fsync=config.checkpoint_fsync))
    return _loop(config, agent, world, rng, files, writer, observers, progress)


def read_run_config(run_dir: str | Path) -> dict[str, Any]:
    """The ``config.json`` of a run folder as plain values.

    Raises:
        RunFolderMissingError: the folder or its ``config.json`` does not exist.
    """
    folder = Path(run_dir)
    if not folder.is_dir():
        raise RunFolderMissingError(f"resume={str(folder)!r}: no such run folder")
    path = folder / CONFIG_FILE
    if not path.is_file():
        raise RunFolderMissingError(f"resume={str(folder)!r}: not a run folder (no {CONFIG_FILE})")
    try:
        data = json.loads(path.read_text())
    except (ValueError, UnicodeDecodeError) as error:  # JSONDecodeError is a ValueError
        raise RunFolderDamagedError(f"resume={str(folder)!r}: {path} is not valid JSON ({error}); put the "
                                    "run's config.json back, or start the run anew with --overwrite") from None
    if not isinstance(data, dict) or not {"seed", "trials", "architecture"} <= set(data):
        raise RunFolderDamagedError(f"resume={str(folder)!r}: {path} is not a run config (no seed, trials and "
                                    "architecture); put the run's config.json back")
    return data
