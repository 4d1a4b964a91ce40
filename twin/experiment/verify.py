"""``emdb verify``: re-make published runs and compare their files' sha256 with the published ones.

A published folder (a reproduction's ``summary.json`` or a study's ``study.json``) lists, per run, its condition,
seed, trial target, world and the sha256 of ``trials.csv`` and ``iterations.csv``
(:mod:`twin.experiment.run_hashes`). The engine's bits do not depend on the CPU, so re-running any of those runs on
any machine must give the same bytes; :func:`verify` re-runs the chosen seeds into a scratch folder (resumable:
runs already DONE there are kept) and reports, file by file, whether the hashes match.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from twin.errors import TwinError
from twin.experiment.executor import ExecutorConfig, run_tasks
from twin.experiment.reproduce import RunSpec, execute_run
from twin.experiment.run_hashes import HASHED_FILES, run_file_hashes
from twin.experiment.study import StudyRun, execute_study_run, load_study, plan_study

#: The files that hold a published set's hashes, in the order they are looked for in a folder.
PUBLISHED_FILES = ("summary.json", "study.json")


class VerifyError(TwinError, ValueError):
    """The published folder has no hashes, or the chosen seeds are not among its runs."""


@dataclass(frozen=True)
class FileCheck:
    """One file of one re-made run: the published and the re-made sha256."""

    run: str
    file: str
    published: str
    remade: str

    @property
    def matches(self) -> bool:
        """Whether the re-made file has the published bytes."""
        return self.published == self.remade


def read_published(path: Path) -> tuple[dict[str, Any], Path]:
    """The published JSON of ``path`` (a folder holding one of :data:`PUBLISHED_FILES`, or such a file).

    Raises:
        VerifyError: no such file, unreadable JSON, or no ``run_files_sha256`` in it.
    """
    candidates = [path] if path.is_file() else [path / name for name in PUBLISHED_FILES]
    for candidate in candidates:
        if candidate.is_file():
            try:
                data: dict[str, Any] = json.loads(candidate.read_text())
            except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
                raise VerifyError(f"{candidate}: not readable as JSON ({error})") from None
            if not isinstance(data.get("run_files_sha256"), dict):
                raise VerifyError(f"{candidate}: has no run_files_sha256 (made before the hashes were published; "
                                  "re-make it with this version)")
            return data, candidate
    raise VerifyError(f"{path}: no {' or '.join(PUBLISHED_FILES)} there")


def _chosen(records: dict[str, Any], seeds: Sequence[int] | None) -> dict[str, Any]:
    chosen = {name: record for name, record in records.items() if seeds is None or record["seed"] in seeds}
    if not chosen:
        have = sorted({record["seed"] for record in records.values()})
        raise VerifyError(f"seeds {list(seeds or [])}: none of the published runs has them (published seeds: {have})")
    return chosen


def _study_runs(data: dict[str, Any], chosen: dict[str, Any], scratch: Path) -> list[StudyRun]:
    seeds = sorted({record["seed"] for record in chosen.values()})
    study = load_study(str(data["study"]), trials=int(data["trials"]), seeds=seeds)
    return [run for run in plan_study(study, scratch) if run.run_dir.name in chosen]


def verify(path: Path, scratch: Path, executor: ExecutorConfig, seeds: Sequence[int] | None = None
           ) -> list[FileCheck]:
    """Re-makes the published runs of ``path`` with the chosen seeds under ``scratch`` and compares their files.

    Raises:
        VerifyError: see :func:`read_published`; a run failed.
    """
    data, source = read_published(path)
    chosen = _chosen(data["run_files_sha256"], seeds)
    if source.name == "study.json":
        study_runs = _study_runs(data, chosen, scratch)
        failures: list[tuple[Any, str]] = list(run_tasks(study_runs, execute_study_run, executor))
        dirs = {run.run_dir.name: run.run_dir for run in study_runs}
    else:
        specs = [RunSpec(record["condition"], int(record["seed"]), int(record["trials"]), scratch / "runs" / name,
                         str(record["world"])) for name, record in chosen.items()]
        failures = list(run_tasks(specs, execute_run, executor))
        dirs = {spec.run_dir.name: spec.run_dir for spec in specs}
    if failures:
        raise VerifyError("; ".join(f"{task.run_dir.name}: {error}" for task, error in failures))
    checks = []
    for name, record in sorted(chosen.items()):
        remade = run_file_hashes(dirs[name])
        for file in HASHED_FILES:
            checks.append(FileCheck(name, file, str(record["sha256"].get(file, "")), remade.get(file, "")))
    return checks
