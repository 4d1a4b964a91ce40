"""The sha256 of every run's result files, as published in ``summary.json`` and ``study.json``.

The engine's bits do not depend on the CPU, so a published run can be checked file by file anywhere:
``emdb verify`` re-runs published runs and compares these hashes (:mod:`twin.experiment.verify`).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Final

from architecture.run_files import CONFIG_FILE

#: The files of a run folder whose bytes are published (the trial and iteration records).
HASHED_FILES: Final[tuple[str, ...]] = ("trials.csv", "iterations.csv")
_CHUNK_BYTES: Final = 1 << 20


def file_sha256(path: Path) -> str:
    """Hex sha256 of a file's bytes."""
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        while chunk := handle.read(_CHUNK_BYTES):
            digest.update(chunk)
    return digest.hexdigest()


def run_file_hashes(run_dir: Path) -> dict[str, str]:
    """``{file name: sha256}`` of the :data:`HASHED_FILES` the run folder holds."""
    return {name: file_sha256(run_dir / name) for name in HASHED_FILES if (run_dir / name).is_file()}


def published_record(run_dir: Path) -> dict[str, Any]:
    """What ``emdb verify`` needs to re-make a run and check it: its condition, seed, trial target and world
    (from ``config.json``) and the sha256 of its :data:`HASHED_FILES`."""
    path = run_dir / CONFIG_FILE
    config: dict[str, Any] = json.loads(path.read_text()) if path.is_file() else {}
    return {"condition": config.get("condition"), "seed": config.get("seed"), "trials": config.get("trials"),
            "world": config.get("world", "discrete"), "sha256": run_file_hashes(run_dir)}


def hashes_of_runs(run_dirs: Sequence[Path]) -> dict[str, dict[str, Any]]:
    """``{run folder name: published_record}`` for every folder, sorted by name."""
    return {run_dir.name: published_record(run_dir) for run_dir in sorted(run_dirs, key=lambda p: p.name)}
