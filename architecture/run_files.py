"""The file names of a run folder (``docs/contracts.md``, "Run folder"): the one definition, read by every package.

``architecture.run`` writes these files; ``twin.experiment`` reads them. The module has no heavy imports so that
readers of run folders need not load torch.
"""

from __future__ import annotations

from pathlib import Path
from typing import Final

CONFIG_FILE: Final = "config.json"
TRIALS_FILE: Final = "trials.csv"
ITERATIONS_FILE: Final = "iterations.csv"
EVENTS_FILE: Final = "events.jsonl"
MEMORY_SNAPSHOT_FILE: Final = "memory.json"
MEMORY_DIR: Final = "memory"
DONE_FILE: Final = "DONE"
#: The checkpoint inside ``MEMORY_DIR`` (``architecture.checkpoint``, format v2: a link to the current manifest);
#: a run folder with it (or the previous format's ``LOOP_FILE``) and without ``DONE`` can be resumed.
CHECKPOINT_FILE: Final = "checkpoint.json"
#: The previous checkpoint format's loop state inside ``MEMORY_DIR`` (still read).
LOOP_FILE: Final = "loop.json"
TRIALS_HEADER: Final = "iteration,trial,iterations,finished\n"
ITERATIONS_HEADER: Final = "iteration,trial,stage,policy,success,rewards,n_goals,n_pnodes,n_cnodes\n"


def has_checkpoint(memory_dir: Path) -> bool:
    """True when ``memory_dir`` holds a checkpoint of either format.

    A missing manifest link (or one whose target is gone) still counts when a checkpoint half is there (the
    resume falls back to it, ``architecture.checkpoint.select_intact_checkpoint``)."""
    link = memory_dir / CHECKPOINT_FILE
    if link.is_file() or (memory_dir / LOOP_FILE).is_file():
        return True
    return any(memory_dir.glob("checkpoint-[ab].json"))
