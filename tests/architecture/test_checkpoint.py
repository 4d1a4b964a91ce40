"""Checkpoints: killed with SIGKILL inside a checkpoint write, a run resumes to byte-identical files; the
incremental format writes only what changed; old-format memory folders are still read; the torch export."""

from __future__ import annotations

import dataclasses
import json
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from architecture.checkpoint import (
    BANK_DIR,
    MANIFEST_FILE,
    CheckpointError,
    CheckpointWriter,
    export_memory,
    has_checkpoint,
    open_store,
)
from architecture.classifier import PerceptualMLP
from architecture.run import resume, run, run_rng
from tests.architecture.checkpoint_kill_script import SEED, SHORT, short_config
from twin.env.factory import make_world

SCRIPT = Path(__file__).resolve().parent / "checkpoint_kill_script.py"
RUN_FILES = ("trials.csv", "iterations.csv", "events.jsonl")


@pytest.fixture(scope="module")
def whole(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """An uninterrupted run."""
    folder = tmp_path_factory.mktemp("whole")
    rng = run_rng(SEED)
    assert run(short_config(folder), make_world("discrete", SHORT, rng), rng=rng).done
    return folder


def _killed(run_dir: Path, mode: str, phase: str, nth: int) -> None:
    process = subprocess.run([sys.executable, str(SCRIPT), str(run_dir), mode, phase, str(nth)],
                             capture_output=True, text=True, timeout=120)
    assert process.returncode == -signal.SIGKILL, process.stderr


def _finish(run_dir: Path) -> None:
    rng = run_rng(SEED)
    assert resume(run_dir, make_world("discrete", SHORT, rng), rng=rng).done


def _referenced(memory: Path) -> set[str]:
    manifest = json.loads((memory / MANIFEST_FILE).read_text())
    classes = manifest["classes"]
    return ({s["file"] for s in classes["slots"]} | {classes["points_file"]}
            | {(memory / MANIFEST_FILE).resolve().name})


def test_sigkill_inside_checkpoints_resumes_byte_identical(tmp_path: Path, whole: Path) -> None:
    # one run killed three times, once in each phase of a checkpoint write: after the data files, after the
    # new manifest (not yet committed), right after the commit (before the sweep of superseded files)
    split = tmp_path / "split"
    _killed(split, "start", "data_written", 5)
    assert not (split / "DONE").exists() and has_checkpoint(split / "memory")
    rows = len((split / "trials.csv").read_text().splitlines())
    _killed(split, "resume", "manifest_written", 4)
    _killed(split, "resume", "committed", 3)
    assert len((split / "trials.csv").read_text().splitlines()) > rows
    _finish(split)
    for name in RUN_FILES:
        assert (split / name).read_bytes() == (whole / name).read_bytes(), name
    memory = split / "memory"
    on_disk = {str(p.relative_to(memory)) for p in memory.rglob("*") if p.is_file() and not p.is_symlink()}
    assert on_disk == _referenced(memory)  # what the kills left behind is swept


def test_checkpoints_write_only_changed_slots(tmp_path: Path, whole: Path) -> None:
    memory = whole / "memory"
    manifest = json.loads((memory / MANIFEST_FILE).read_text())
    slots = manifest["classes"]["slots"]
    generations = {int(s["file"].rsplit("-", 1)[1].split(".")[0]) for s in slots}
    assert len(slots) > 5 and len(generations) > 1  # slots not trained lately keep their older files
    assert manifest["generation"] > max(generations) or manifest["generation"] in generations
    store = open_store(memory)
    for slot, entry in enumerate(slots):
        arrays = np.load(memory / entry["file"])
        assert arrays.tobytes() == store.bank.slot_arrays(slot).tobytes()
        assert store.bank.steps(slot) == entry["steps"]
    writer = CheckpointWriter(memory, resume=True)
    assert writer.generation == manifest["generation"]
    assert sorted(p.name for p in (memory / BANK_DIR).iterdir()) == sorted(Path(s["file"]).name for s in slots)


def test_export_gives_torch_modules_and_an_old_format_folder_that_resumes(tmp_path: Path, whole: Path) -> None:
    # stop a run half way, export its memory in the old format and resume from that folder
    split = tmp_path / "split"
    rng = run_rng(SEED)
    config = dataclasses.replace(short_config(split), stop_after_iterations=150)
    stopped = run(config, make_world("discrete", SHORT, rng), rng=rng)
    assert stopped.interrupted
    exported = tmp_path / "exported"
    written = export_memory(split / "memory", exported)
    assert {p.name for p in written} >= {"classifiers.pt", "points.npz", "graph.json", "loop.json"}
    store = open_store(split / "memory")
    state = torch.load(exported / "classifiers.pt", weights_only=True)
    x = np.random.default_rng(0).uniform(size=(7, 10))
    for slot in range(store.n_classes):
        mlp = PerceptualMLP()
        mlp.load_state_dict(state["mlp"][slot])
        with torch.no_grad():
            logits = mlp.logits(torch.from_numpy(x.astype(np.float32))).numpy()
        np.testing.assert_allclose(logits, store.bank.logits(slot, x), rtol=0, atol=1e-5)
    legacy = open_store(exported)
    for slot in range(store.n_classes):
        assert legacy.bank.slot_arrays(slot).tobytes() == store.bank.slot_arrays(slot).tobytes()
        assert np.array_equal(legacy.positive_points(slot), store.positive_points(slot))
    # replace the new-format checkpoint by the old-format export: resume reads it and ends identical
    for path in sorted((split / "memory").rglob("*"), reverse=True):
        path.rmdir() if path.is_dir() and not path.is_symlink() else path.unlink()
    for path in exported.iterdir():
        (split / "memory" / path.name).write_bytes(path.read_bytes())
    assert has_checkpoint(split / "memory") and not (split / "memory" / MANIFEST_FILE).exists()
    _finish(split)
    for name in RUN_FILES:
        assert (split / name).read_bytes() == (whole / name).read_bytes(), name
    assert not (split / "memory" / "classifiers.pt").exists()  # rewritten in the new format


def test_export_refuses_its_own_folder(whole: Path) -> None:
    with pytest.raises(CheckpointError, match="memory folder itself"):
        export_memory(whole / "memory", whole / "memory")
