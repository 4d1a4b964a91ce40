"""Runs (or resumes) a short run and SIGKILLs itself inside the N-th checkpoint at a given writer phase.

Usage: ``python checkpoint_kill_script.py RUN_DIR start|resume PHASE N`` (PHASE ``none`` = never kill).
Used by ``tests/architecture/test_checkpoint.py``; the run matches ``short_config`` there.
"""

from __future__ import annotations

import os
import signal
import sys
from pathlib import Path

from architecture import runtime

runtime.configure_process()  # one thread, before numpy and torch load

import architecture.checkpoint as checkpoint  # noqa: E402
from architecture.config import builtin_condition  # noqa: E402
from architecture.run import RunConfig, resume, run, run_rng  # noqa: E402
from twin.env.factory import make_world  # noqa: E402
from twin.world.config import StageConfig, WorldConfig  # noqa: E402

SHORT = WorldConfig(stages=StageConfig(explore_scale_off_until=60, place_until=160, explore_scale_on_until=200))
SEED = 1
TRIALS = 24


def short_config(run_dir: Path) -> RunConfig:
    """The run every kill test uses (full condition, short curriculum)."""
    return RunConfig(condition=builtin_condition("full"), seed=SEED, trials=TRIALS, out_dir=str(run_dir),
                     world_config=SHORT.to_dict())


def main(argv: list[str]) -> None:
    run_dir, mode, phase, nth = Path(argv[1]), argv[2], argv[3], int(argv[4])
    seen = 0

    def hook(current: str) -> None:
        nonlocal seen
        if current == phase:
            seen += 1
            if seen == nth:
                os.kill(os.getpid(), signal.SIGKILL)

    checkpoint.fault_hook = hook
    rng = run_rng(SEED)
    world = make_world("discrete", SHORT, rng)
    if mode == "start":
        run(short_config(run_dir), world, rng=rng)
    else:
        resume(run_dir, world, rng=rng)


if __name__ == "__main__":
    main(sys.argv)
