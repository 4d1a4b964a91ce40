"""The file names of a run folder (``docs/contracts.md``, "Run folder"): the one definition, read by every package.

``architecture.run`` writes these files; ``twin.experiment`` reads them. The module has no heavy imports so that
readers of run folders need not load torch.
"""

from __future__ import annotations

from typing import Final

CONFIG_FILE: Final = "config.json"
TRIALS_FILE: Final = "trials.csv"
ITERATIONS_FILE: Final = "iterations.csv"
EVENTS_FILE: Final = "events.jsonl"
MEMORY_SNAPSHOT_FILE: Final = "memory.json"
MEMORY_DIR: Final = "memory"
DONE_FILE: Final = "DONE"
#: The checkpoint's loop state inside ``MEMORY_DIR``; a run folder with it and without ``DONE`` can be resumed.
LOOP_FILE: Final = "loop.json"
TRIALS_HEADER: Final = "iteration,trial,iterations,finished\n"
ITERATIONS_HEADER: Final = "iteration,trial,stage,policy,success,rewards,n_goals,n_pnodes,n_cnodes\n"
