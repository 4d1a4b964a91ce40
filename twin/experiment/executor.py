"""One executor for many runs, with two backends: local worker processes (the default) or Ray.

A *task* is one run: a picklable spec with a ``run_dir`` (its run folder) and a ``trials`` target, handed to a
picklable top-level function that writes that folder (starting or resuming the run). Results are never sent back
through the backend: whoever planned the runs reads the run folders afterwards, so both backends produce the
same files (the runs are deterministic given their seed).

* ``local``: at most ``jobs`` ``spawn`` worker processes, each calling
  :func:`architecture.runtime.configure_process` once and then running one run at a time, as many as it is
  sent (a process start with its imports and the engine's numba cache load costs about 2.3 s, paid once
  per worker instead of once per run). A run does not depend on what ran before it in the process (the runner
  builds everything from the seed; checked: the same files as one process per run). A worker that dies
  without finishing (killed, out of memory) loses only its current run, which is started again in a new worker
  (it resumes from its last checkpoint) up to ``retries`` times. A stop signal (Ctrl-C, SIGTERM, SIGHUP; see
  :func:`stop_local_workers`) starts nothing new, asks every worker to stop (a running run checkpoints first) and
  waits at most ``stop_wait_s`` for them; a second stop signal, or the wait running out, kills them (a checkpoint
  is atomic even against a kill). No worker outlives the parent: each gets SIGTERM when the parent dies.
* ``ray``: every run is one Ray task (``num_cpus=1``) with ``max_retries=retries``, so Ray restarts a run whose
  worker died. ``ray_address="local"`` starts a private Ray instance on this machine (dashboard off, bound to
  loopback only, token authentication with a private token: :func:`start_ray`, ``jobs`` CPUs);
  any other address joins that cluster (the run folders must then lie on
  a file system every node sees). Ray is an optional extra (``pip install 'emdb-twin[ray]'``).

Progress goes to a callback (runs done, runs in all, trials done, trials in all), read from each run's
``trials.csv`` about once per ``poll_s``; the library never prints.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import secrets
import signal
import sys
import tempfile
import threading
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from multiprocessing.connection import Connection
from multiprocessing.process import BaseProcess
from pathlib import Path
from typing import Any, Protocol, TypeVar

from architecture.interrupts import STOP_SIGNALS
from architecture.run_files import MEMORY_DIR, TRIALS_FILE, has_checkpoint
from architecture.runtime import configure_process, numeric_environment
from twin.errors import ConfigError, TwinError, check_int, check_number
from twin.experiment.run_folder import is_done

LOG = logging.getLogger("emdb.executor")
#: ``ray_address`` value that starts a private local Ray instance.
LOCAL_RAY = "local"


class RunTask(Protocol):
    """What the executor needs of a run spec: its folder and its trial target."""

    @property
    def run_dir(self) -> Path: ...

    @property
    def trials(self) -> int: ...


Task = TypeVar("Task", bound=RunTask)
#: Called about once per poll with (runs done, runs in all, trials done, trials in all).
ExecutorProgress = Callable[[int, int, int, int], None]


class RayMissingError(TwinError, ImportError):
    """``--ray`` was asked for but Ray is not installed."""


@dataclass(frozen=True)
class ExecutorConfig:
    """Where and how the runs execute.

    Attributes:
        jobs: runs at the same time on the local backend, and the CPUs of a local Ray instance (None = the
            machine's core count). Ignored when joining a Ray cluster (the cluster's CPUs decide).
        ray_address: None = local worker processes; ``"local"`` = start a local Ray instance; otherwise the
            address of a running Ray cluster (``host:port`` or ``ray://host:port``).
        retries: how often a run whose worker died is started again.
        poll_s: seconds between progress reports.
        stop_wait_s: after a stop signal, seconds to wait for the runs to checkpoint and stop before they are
            killed.
    """

    jobs: int | None = None
    ray_address: str | None = None
    retries: int = 2
    poll_s: float = 1.0
    stop_wait_s: float = 30.0

    def __post_init__(self) -> None:
        check_int("executor.jobs", self.jobs, 1, none_allowed=True)
        check_int("executor.retries", self.retries, 0)
        check_number("executor.poll_s", self.poll_s, 0.0, low_open=True)
        check_number("executor.stop_wait_s", self.stop_wait_s, 0.0)
        if self.ray_address is not None and (not isinstance(self.ray_address, str) or not self.ray_address):
            raise ConfigError(f"executor.ray_address={self.ray_address!r}: expected 'local' or a cluster address")

    @property
    def worker_count(self) -> int:
        """``jobs``, or the core count when it is None."""
        return self.jobs if self.jobs is not None else max(1, os.cpu_count() or 1)

    @property
    def backend(self) -> str:
        """``local`` or ``ray``."""
        return "local" if self.ray_address is None else "ray"


def trials_written(run_dir: Path) -> int:
    """Rows of ``trials.csv`` in ``run_dir`` (0 when absent): the trials the run has finished so far."""
    path = run_dir / TRIALS_FILE
    if not path.is_file():
        return 0
    with path.open("rb") as handle:
        return max(0, sum(1 for _ in handle) - 1)


def pending(specs: Sequence[Task]) -> list[Task]:
    """The specs whose run folder has no ``DONE`` marker (new or interrupted runs)."""
    return [spec for spec in specs if not is_done(spec.run_dir)]


def describe_runs(run_dirs: Sequence[Path]) -> str:
    """What the run folders hold now, e.g. ``1 of 6 runs complete, 2 stopped with a checkpoint (...), 3 not
    started``: read from the folders, so it is true whatever stopped the runs."""
    done = sum(1 for path in run_dirs if is_done(path))
    stopped = sum(1 for path in run_dirs if not is_done(path) and has_checkpoint(path / MEMORY_DIR))
    parts = [f"{done} of {len(run_dirs)} runs complete"]
    if stopped:
        parts.append(f"{stopped} stopped with a checkpoint (the same command resumes them)")
    rest = len(run_dirs) - done - stopped
    if rest:
        parts.append(f"{rest} not started (or stopped before their first checkpoint)")
    return ", ".join(parts)


class _Reporter:
    """Counts finished runs and reports progress over every spec (done ones included)."""

    def __init__(self, specs: Sequence[RunTask], progress: ExecutorProgress | None, already_done: int) -> None:
        self.specs = specs
        self.progress = progress
        self.runs_done = already_done
        self.total_trials = sum(spec.trials for spec in specs)

    def refresh(self) -> None:
        if self.progress is not None:
            trials = sum(min(spec.trials, trials_written(spec.run_dir)) for spec in self.specs)
            self.progress(self.runs_done, len(self.specs), trials, self.total_trials)


def run_tasks(specs: Sequence[Task], function: Callable[[Task], object], config: ExecutorConfig,
              progress: ExecutorProgress | None = None) -> list[tuple[Task, str]]:
    """Runs ``function(spec)`` for every spec whose folder is not DONE, on the configured backend.

    Returns:
        The failed runs with their error text (empty when all succeeded). A run stopped by Ctrl-C is not a
        failure: its folder keeps a checkpoint and it resumes on the next call.

    Raises:
        RayMissingError: the Ray backend was chosen and Ray is not installed.
    """
    todo = pending(specs)
    reporter = _Reporter(specs, progress, len(specs) - len(todo))
    reporter.refresh()
    if todo:
        if config.backend == "ray":
            failures = _run_ray(todo, function, config, reporter)
        else:
            failures = _run_local(todo, function, config, reporter)
    else:
        failures = []
    reporter.refresh()
    return failures


# ---------------------------------------------------------------------------------------------- local backend
def _die_with_parent() -> None:
    """Asks Linux to send this process SIGTERM when its parent dies (``prctl(PR_SET_PDEATHSIG)``); exits at once
    if the parent is already gone. Elsewhere a no-op."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
    parent = multiprocessing.parent_process()
    if parent is not None and os.getppid() != parent.pid:
        os._exit(1)


#: ``prctl`` option: the signal a process gets when its parent dies (``linux/prctl.h``).
PR_SET_PDEATHSIG = 1


def _worker(function: Callable[[Any], object], connection: Connection) -> None:
    """Body of a local worker: one thread, stop signals left to the run's own handler; runs the specs it is sent.

    For each spec it receives it runs ``function(spec)`` and answers None (finished) or the error text (the run
    raised); None instead of a spec, or a closed pipe, ends it. It has a process group of its own, so Ctrl-C and
    a hang-up of the terminal reach only the parent, which alone decides (:func:`stop_local_workers`): one
    SIGTERM, which a run answers with a checkpoint and a clean return and which ends the worker outside a run.
    """
    os.setpgid(0, 0)
    _die_with_parent()
    configure_process()
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the run installs its checkpointing handler while it runs
    for signum in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(signum, signal.SIG_DFL)
    while True:
        try:
            spec = connection.recv()
        except EOFError:
            break
        if spec is None:
            break
        try:
            function(spec)
        except BaseException as error:  # noqa: BLE001 - every failure goes back to the parent as text
            connection.send(f"{type(error).__name__}: {error}\n{traceback.format_exc(limit=3)}".strip())
        else:
            connection.send(None)
    connection.close()


@dataclass
class _Worker:
    process: BaseProcess
    connection: Connection
    spec: Any = None
    attempt: int = 0

    @property
    def busy(self) -> bool:
        return self.spec is not None


def _start_worker(context: Any, function: Callable[[Any], object], index: int) -> _Worker:
    parent_end, child_end = context.Pipe(duplex=True)
    process = context.Process(target=_worker, args=(function, child_end), daemon=False, name=f"emdb-worker-{index}")
    process.start()
    child_end.close()
    return _Worker(process, parent_end)


def _send_next(worker: _Worker, queue: list[tuple[Any, int]]) -> None:
    """Sends the first queued (spec, attempt) to an idle worker."""
    worker.spec, worker.attempt = queue.pop(0)
    worker.connection.send(worker.spec)


def _answer(worker: _Worker) -> tuple[bool, str | None]:
    """(answered, error text) of a busy worker: (True, None) finished, (True, text) raised, (False, None) no answer
    yet; a worker that died raises :class:`EOFError`."""
    if worker.connection.poll():
        answer = worker.connection.recv()  # EOFError when the worker died
        return True, None if answer is None else str(answer)
    if not worker.process.is_alive():
        raise EOFError
    return False, None


def _stop_workers(workers: Sequence[_Worker]) -> None:
    for worker in workers:
        try:
            worker.connection.send(None)
        except (BrokenPipeError, OSError):
            pass
    for worker in workers:
        worker.process.join()
        worker.connection.close()


def _run_local(todo: Sequence[Task], function: Callable[[Task], object], config: ExecutorConfig,
               reporter: _Reporter) -> list[tuple[Task, str]]:
    context = multiprocessing.get_context("spawn")
    queue: list[tuple[Task, int]] = [(spec, 0) for spec in todo]
    workers: list[_Worker] = []
    failures: list[tuple[Task, str]] = []
    started = 0
    last = 0.0
    try:
        while queue or any(worker.busy for worker in workers):
            for worker in workers:
                if queue and not worker.busy:
                    _send_next(worker, queue)
            while queue and len(workers) < config.worker_count:
                workers.append(_start_worker(context, function, started))
                started += 1
                _send_next(workers[-1], queue)
            for worker in [w for w in workers if w.busy]:
                try:
                    answered, error = _answer(worker)
                except EOFError:  # the worker died with its run: a new worker takes the retry
                    worker.process.join()
                    worker.connection.close()
                    workers.remove(worker)
                    code = worker.process.exitcode
                    if worker.attempt < config.retries:
                        LOG.warning("%s: worker died (exit code %s); starting the run again (retry %d of %d)",
                                    worker.spec.run_dir.name, code, worker.attempt + 1, config.retries)
                        queue.insert(0, (worker.spec, worker.attempt + 1))
                    else:
                        failures.append((worker.spec, f"worker died {worker.attempt + 1} times (last exit code "
                                                      f"{code})"))
                        reporter.runs_done += 1
                    continue
                if answered:
                    if error is not None:
                        failures.append((worker.spec, error))
                    reporter.runs_done += 1
                    worker.spec = None
            now = time.monotonic()
            if now - last >= config.poll_s:
                reporter.refresh()
                last = now
            time.sleep(min(0.05, config.poll_s))
    except KeyboardInterrupt:
        stop_local_workers(workers, config.stop_wait_s)
        raise
    _stop_workers(workers)
    return failures


class _Again:
    """A stop-signal handler that only records that another stop signal came."""

    def __init__(self) -> None:
        self.seen = False

    def __call__(self, signum: int, frame: Any) -> None:
        self.seen = True


@contextmanager
def _watching_for_another_stop() -> Iterator[_Again]:
    """While stopping: the stop signals only set ``seen`` of the yielded watcher (in the main thread; elsewhere
    the handlers stay as they are), and the previous handlers come back afterwards."""
    again = _Again()
    previous = {signum: signal.signal(signum, again) for signum in STOP_SIGNALS} \
        if threading.current_thread() is threading.main_thread() else {}
    try:
        yield again
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def stop_local_workers(workers: Sequence[_Worker], wait_s: float) -> None:
    """Stops every worker after a stop signal: SIGTERM to each (a running run checkpoints and returns, a worker
    between runs ends), answers drained so none blocks on its pipe, then at most ``wait_s`` of waiting; a second
    stop signal, or the time running out, SIGKILLs the rest. Returns when every worker has exited."""
    with _watching_for_another_stop() as again:
        LOG.warning("stopping: the running runs write their checkpoints (a second Ctrl-C stops them at once) ...")
        for worker in workers:
            if worker.process.is_alive() and worker.process.pid is not None:
                os.kill(worker.process.pid, signal.SIGTERM)
        deadline = time.monotonic() + wait_s
        while any(worker.process.is_alive() for worker in workers):
            if again.seen or time.monotonic() > deadline:
                for worker in workers:
                    if worker.process.is_alive():
                        worker.process.kill()
                break
            for worker in workers:
                _drain(worker)
            time.sleep(0.02)
        for worker in workers:
            worker.process.join()
            worker.connection.close()


def _drain(worker: _Worker) -> None:
    """Reads what a stopping worker answered and tells it to end (its pipe never fills)."""
    try:
        while worker.connection.poll():
            worker.connection.recv()
            worker.connection.send(None)
    except (EOFError, OSError):
        pass


# ------------------------------------------------------------------------------------------------ Ray backend
def _ray_module() -> Any:
    try:
        import ray
    except ImportError:
        raise RayMissingError("the Ray backend needs Ray: pip install 'emdb-twin[ray]'") from None
    return ray


def _ray_body(function: Callable[[Any], object], spec: Any) -> None:
    """Body of a Ray task: one thread per process, then the run."""
    configure_process()
    function(spec)


#: The environment variables of Ray's token authentication (Ray 2.52 and later; the default from Ray 2.61).
RAY_AUTH_MODE_VARIABLE = "RAY_AUTH_MODE"
RAY_AUTH_TOKEN_VARIABLE = "RAY_AUTH_TOKEN"
RAY_AUTH_TOKEN_PATH_VARIABLE = "RAY_AUTH_TOKEN_PATH"


#: Ray's switch for clusters (named for Windows and macOS, read on Linux too): at 0 Ray takes 127.0.0.1 as the
#: node address instead of turning it into this machine's network address, and then its GCS, raylet, object
#: manager and worker gRPC servers and its runtime-env agent bind 127.0.0.1 instead of every interface.
RAY_CLUSTER_VARIABLE = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"


def _loopback_ray() -> None:
    """Makes the local Ray instance about to start bind loopback only (:data:`RAY_CLUSTER_VARIABLE`).

    The variable is set for this process and every process it starts; Ray reads it when ``ray`` is first
    imported, so if that happened already, the constant it was read into is set as well.
    """
    os.environ[RAY_CLUSTER_VARIABLE] = "0"
    constants = sys.modules.get("ray._private.ray_constants")
    if constants is not None:
        constants.ENABLE_RAY_CLUSTER = False  # type: ignore[attr-defined]


def _private_ray_token() -> None:
    """Gives the local Ray instance about to start a token of its own: token authentication on
    (``RAY_AUTH_MODE=token``, whatever the environment said) and a fresh random token in a file only this user
    can read (``RAY_AUTH_TOKEN_PATH``; ``RAY_AUTH_TOKEN`` is dropped, it would take precedence). Every process of
    the instance inherits these variables from this driver.

    Why: a local instance binds loopback only (:func:`_loopback_ray`), but any user of this machine can reach
    loopback, and without a token anyone reaching a port could run code here. With it, a request without the
    token is refused.
    """
    folder = Path(tempfile.mkdtemp(prefix="emdb-ray-"))  # mode 0700
    token = folder / "auth_token"
    descriptor = os.open(token, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(descriptor, "w") as handle:
        handle.write(secrets.token_hex(32))
    os.environ[RAY_AUTH_MODE_VARIABLE] = "token"
    os.environ[RAY_AUTH_TOKEN_PATH_VARIABLE] = str(token)
    os.environ.pop(RAY_AUTH_TOKEN_VARIABLE, None)


def start_ray(config: ExecutorConfig) -> Any:
    """Starts (``ray_address="local"``) or joins the Ray instance of ``config``; returns the ``ray`` module.

    A local instance has the dashboard off, listens on 127.0.0.1 only (:func:`_loopback_ray`: Ray 2.61 turns
    ``_node_ip_address="127.0.0.1"`` into the machine's network address and then listens on every interface),
    uses token authentication with a token of its own (:func:`_private_ray_token`), has ``jobs`` CPUs and gives
    its workers the driver's import path. Every worker gets the one-thread
    variables and the BLAS kernel pin (read from this machine's CPU: a remote cluster's nodes need the same
    AVX-512 subsets). Joining a cluster takes its security from the cluster and this environment
    (``RAY_AUTH_MODE``, ``RAY_AUTH_TOKEN_PATH``; ``docs/scaling.md``). Raises :class:`RayMissingError` when Ray is
    not installed.
    """
    if config.ray_address == LOCAL_RAY:
        _loopback_ray()
    ray = _ray_module()
    if ray.is_initialized():
        return ray
    env = numeric_environment()
    if config.ray_address == LOCAL_RAY:  # the workers see the driver's import path, as spawn children do
        env["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p and Path(p).is_dir())
    runtime_env = {"env_vars": env}
    if config.ray_address == LOCAL_RAY:
        _private_ray_token()
        ray.init(num_cpus=config.worker_count, include_dashboard=False, _node_ip_address="127.0.0.1",
                 runtime_env=runtime_env, log_to_driver=False, configure_logging=False)
    else:
        ray.init(address=config.ray_address, runtime_env=runtime_env, log_to_driver=False,
                 configure_logging=False)
    return ray


def _run_ray(todo: Sequence[Task], function: Callable[[Task], object], config: ExecutorConfig,
             reporter: _Reporter) -> list[tuple[Task, str]]:
    ray = _ray_module()
    started_here = not ray.is_initialized()
    start_ray(config)
    remote = ray.remote(num_cpus=1, max_retries=config.retries, retry_exceptions=False)(_ray_body)
    refs = {remote.remote(function, spec): spec for spec in todo}
    remaining = list(refs)
    failures: list[tuple[Task, str]] = []
    try:
        while remaining:
            finished, remaining = ray.wait(remaining, num_returns=1, timeout=config.poll_s)
            for ref in finished:
                try:
                    ray.get(ref)
                except Exception as error:  # noqa: BLE001 - a failed run is reported, the others go on
                    failures.append((refs[ref], _ray_error_text(error)))
                reporter.runs_done += 1
            reporter.refresh()
    except KeyboardInterrupt:
        _stop_ray_tasks(ray, remaining, config.stop_wait_s)
        raise
    finally:
        if started_here and config.ray_address == LOCAL_RAY:
            ray.shutdown()
    return failures


def _stop_ray_tasks(ray: Any, refs: Sequence[Any], wait_s: float) -> None:
    """Cancels the unfinished tasks (a running run gets a KeyboardInterrupt: it checkpoints and returns) and waits
    at most ``wait_s`` for them; a second stop signal, or the time running out, cancels them by force."""
    with _watching_for_another_stop() as again:
        LOG.warning("stopping: the running runs write their checkpoints (a second Ctrl-C stops them at once) ...")
        for ref in refs:
            ray.cancel(ref, force=False)
        deadline = time.monotonic() + wait_s
        left = list(refs)
        while left and not again.seen and time.monotonic() < deadline:
            _, left = ray.wait(left, num_returns=len(left), timeout=0.2)
        for ref in left:
            ray.cancel(ref, force=True)


def _ray_error_text(error: BaseException) -> str:
    cause = getattr(error, "cause", None)
    if isinstance(cause, BaseException):
        return f"{type(cause).__name__}: {cause}"
    return f"{type(error).__name__}: {str(error).splitlines()[0] if str(error) else ''}"
