"""Stand-in runs for the executor tests, in a module that imports only the standard library (fast to spawn)."""

from __future__ import annotations

import os
import signal
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Job:
    """A stand-in run: ``behaviour`` says what the worker does on each attempt."""

    run_dir: Path
    behaviour: str
    trials: int = 3


def job(spec: Job) -> None:
    """Counts its attempts in the run folder, then dies, raises or finishes (writes DONE) as told."""
    spec.run_dir.mkdir(parents=True, exist_ok=True)
    attempts = spec.run_dir / "attempts.txt"
    count = len(attempts.read_text().splitlines()) + 1 if attempts.exists() else 1
    with attempts.open("a") as handle:
        handle.write(f"{os.getpid()}\n")
    if spec.behaviour == "raise":
        raise RuntimeError("this run always fails")
    if spec.behaviour == "die-always" or (spec.behaviour == "die-once" and count == 1):
        os.kill(os.getpid(), signal.SIGKILL)
    (spec.run_dir / "trials.csv").write_text("iteration,trial,iterations,finished\n" + "1,0,1,1\n" * spec.trials)
    (spec.run_dir / "DONE").write_text("done\n")


def attempts(run_dir: Path) -> int:
    path = run_dir / "attempts.txt"
    return len(path.read_text().splitlines()) if path.exists() else 0
