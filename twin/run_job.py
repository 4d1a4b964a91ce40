"""One run of the experiment in this process: builds the world and hands it to the architecture's runner.

A run folder with a checkpoint (``memory/loop.json``) but no ``DONE`` is resumed, so an interrupted
reproduction continues where it stopped; otherwise the run starts fresh.
"""

from __future__ import annotations

from pathlib import Path

from architecture.config import builtin_condition
from architecture.run import DONE_FILE, MEMORY_DIR, RunConfig, resume, run, run_rng
from twin.config import WorldConfig
from twin.worlds import make_world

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
    world_config = WorldConfig()
    rng = run_rng(seed)
    environment = make_world(world, world_config, rng)
    try:
        if can_resume(run_dir):
            result = resume(run_dir, environment, rng=rng, progress=progress)
        else:
            config = RunConfig(condition=builtin_condition(condition), seed=seed, trials=trials,
                               out_dir=str(run_dir), world=world, world_config=world_config.to_dict(),
                               progress=progress)
            result = run(config, environment, rng=rng)
    finally:
        environment.close()
    return result.done
