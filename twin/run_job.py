"""One run of the experiment in this process: builds the world and hands it to the architecture's runner.

A run folder with a checkpoint (``memory/loop.json``) but no ``DONE`` is resumed, so an interrupted
reproduction continues where it stopped; otherwise the run starts fresh.
"""

from __future__ import annotations

from pathlib import Path

from architecture.run import DONE_FILE, MEMORY_DIR
from twin.commands.run import RunCommandConfig, run_command

LOOP_FILE = "loop.json"


def can_resume(run_dir: Path) -> bool:
    """True when ``run_dir`` holds an unfinished run with a checkpoint to continue from."""
    return (not (run_dir / DONE_FILE).is_file() and (run_dir / "config.json").is_file()
            and (run_dir / MEMORY_DIR / LOOP_FILE).is_file())


def run_one(condition: str, seed: int, trials: int, run_dir: Path, world: str = "discrete",
            progress: bool = False) -> bool:
    """Runs (or resumes) ``condition`` with ``seed`` for ``trials`` trials into ``run_dir``.

    Returns:
        True when the run reached its trial target (``DONE`` written).
    """
    result = run_command(RunCommandConfig(condition=condition, seed=seed, trials=trials, out=str(run_dir),
                                          resume=str(run_dir) if can_resume(run_dir) else "", world=world,
                                          progress=progress))
    return result.done
