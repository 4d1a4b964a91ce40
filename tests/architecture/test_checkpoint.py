"""Checkpoints: killed with SIGKILL inside a checkpoint write, a run resumes to byte-identical files; the
incremental format writes only what changed; old-format memory folders are still read; the torch export."""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import signal
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from architecture import checkpoint
from architecture.agent import Agent
from architecture.bootstrap import build_memory
from architecture.checkpoint import (
    BANK_DIR,
    MANIFEST_FILE,
    CheckpointError,
    CheckpointWriter,
    _store_of,
    export_memory,
    has_checkpoint,
    load_memory_into,
    open_store,
    read_loop,
    read_memory,
    restore_world_and_rng,
)
from architecture.nodes import History
from architecture.perceptual_class import PerceptualClassStore
from architecture.run import resume, run, run_rng
from architecture.torch_mlp import PerceptualMLP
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


def test_checkpoints_write_only_changed_slots(tmp_path: Path, whole: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    memory = whole / "memory"
    manifest = json.loads((memory / MANIFEST_FILE).read_text())
    slots = manifest["classes"]["slots"]
    assert len(slots) > 5
    store = open_store(memory)
    for slot, entry in enumerate(slots):
        arrays = np.load(memory / entry["file"])
        assert arrays.tobytes() == store.bank.slot_arrays(slot).tobytes()
        assert store.bank.steps(slot) == entry["steps"]
    writer = CheckpointWriter(memory, resume=True)
    assert writer.generation == manifest["generation"]
    # a closed writer leaves only the committed halves of the file pairs
    assert sorted(p.name for p in (memory / BANK_DIR).iterdir()) == sorted(Path(s["file"]).name for s in slots)
    assert sorted(p.name for p in memory.glob("checkpoint-*.json")) == [(memory / MANIFEST_FILE).resolve().name]

    # each checkpoint rewrites exactly the slots created or trained since the previous one, into the half of
    # the slot's pair the committed manifest does not name
    rewritten: list[str] = []
    rewrite = checkpoint._rewrite

    def recorded_rewrite(path: str, *args: Any, **kwargs: Any) -> None:
        rewritten.append(path)
        rewrite(path, *args, **kwargs)

    monkeypatch.setattr(checkpoint, "_rewrite", recorded_rewrite)
    save = CheckpointWriter.save
    steps_before: list[int] = []
    counts: list[int] = []

    def checked_save(self: CheckpointWriter, agent: Agent, *args: Any) -> None:
        bank = _store_of(agent).bank
        steps = [int(n) for n in bank.step_counts()]
        expected = {k for k in range(bank.n) if k >= len(steps_before) or steps[k] != steps_before[k]}
        committed = {k: s.file for k, s in enumerate(self._slots)}
        rewritten.clear()
        save(self, agent, *args)
        slot_files = [Path(p).relative_to(self.folder).as_posix() for p in rewritten if f"/{BANK_DIR}/" in p]
        assert {int(Path(f).name[4:9]) for f in slot_files} == expected and len(slot_files) == len(expected)
        assert all(f != committed.get(int(Path(f).name[4:9])) for f in slot_files)
        steps_before[:] = steps
        counts.append(len(slot_files))

    monkeypatch.setattr(CheckpointWriter, "save", checked_save)
    rng = run_rng(SEED)
    assert run(short_config(tmp_path / "run"), make_world("discrete", SHORT, rng), rng=rng).done
    assert 0 in counts and max(counts) >= 1 and sum(counts) < len(counts) * max(counts)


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


def test_every_manifest_holds_the_graph_as_the_memory_states_it(tmp_path: Path,
                                                                monkeypatch: pytest.MonkeyPatch) -> None:
    # the writer re-encodes only nodes whose state token changed; each committed graph must still be the
    # memory's whole state_dict at that moment
    save = CheckpointWriter.save
    checked: list[int] = []

    def checked_save(self: CheckpointWriter, agent: Agent, *args: Any) -> None:
        save(self, agent, *args)
        manifest = json.loads((self.folder / MANIFEST_FILE).read_text())
        assert manifest["graph"] == json.loads(json.dumps(agent.memory.state_dict())), manifest["generation"]
        checked.append(manifest["generation"])

    monkeypatch.setattr(CheckpointWriter, "save", checked_save)
    rng = run_rng(SEED)
    assert run(short_config(tmp_path / "run"), make_world("discrete", SHORT, rng), rng=rng).done
    assert len(checked) > 20 and checked == sorted(checked)


def test_history_counts_its_entries_and_appends() -> None:
    history = History([True, False, True], maxlen=3)
    assert (history.true_count, history.appended, len(history)) == (2, 3, 3)
    history.append(False)  # evicts the oldest True
    history.extend([True, True])
    assert list(history) == [False, True, True]
    assert (history.true_count, history.appended) == (2, 6)
    assert history == History([False, True, True], maxlen=3) and history != History([False, True, True])


def test_a_fresh_run_leaves_the_folders_committed_checkpoint_whole(tmp_path: Path, whole: Path,
                                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    # a run started again (overwrite) in a finished run's folder writes its first checkpoint into files the
    # committed manifest does not name: stopped (here by an exception) after its data files, the old checkpoint
    # is intact
    again = tmp_path / "again"
    shutil.copytree(whole, again, symlinks=True)
    memory = again / "memory"
    named = _referenced(memory)
    before = {name: (memory / name).read_bytes() for name in named}

    def fail(phase: str) -> None:
        if phase == "data_written":
            raise RuntimeError("stopped inside the first checkpoint")

    monkeypatch.setattr(checkpoint, "fault_hook", fail)
    rng = run_rng(SEED)
    with pytest.raises(RuntimeError, match="first checkpoint"):
        run(short_config(again), make_world("discrete", SHORT, rng), rng=rng, overwrite=True)
    assert _referenced(memory) == named
    assert {name: (memory / name).read_bytes() for name in named} == before
    monkeypatch.setattr(checkpoint, "fault_hook", lambda phase: None)
    rng = run_rng(SEED)
    assert run(short_config(again), make_world("discrete", SHORT, rng), rng=rng, overwrite=True).done
    for name in RUN_FILES:
        assert (again / name).read_bytes() == (whole / name).read_bytes(), name
    on_disk = {str(p.relative_to(memory)) for p in memory.rglob("*") if p.is_file() and not p.is_symlink()}
    assert on_disk == _referenced(memory)


def test_rewrite_finishes_a_short_write(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "file"
    path.write_bytes(b"x" * 100)  # longer than the new content: cut to length
    writev = os.writev
    monkeypatch.setattr(os, "writev", lambda fd, chunks: writev(fd, [bytes(chunks[0])[:3]]))
    rows = np.arange(6, dtype=np.float32).reshape(2, 3)
    checkpoint._rewrite(str(path), [b"head", *(row.data for row in rows)], fsync=False)
    assert path.read_bytes() == b"head" + rows.tobytes()


def test_a_folder_with_per_generation_names_resumes_and_is_renamed(tmp_path: Path, whole: Path) -> None:
    # the previous writer named files by generation (checkpoint-<g>.json, bank/slot<k>-<g>.npy); a stopped run
    # in that layout resumes to identical files; the manifest and every slot trained since use the pairs' names
    split = tmp_path / "split"
    rng = run_rng(SEED)
    config = dataclasses.replace(short_config(split), stop_after_iterations=150)
    assert run(config, make_world("discrete", SHORT, rng), rng=rng).interrupted
    memory = split / "memory"
    manifest = json.loads((memory / MANIFEST_FILE).read_text())
    generation = int(manifest["generation"])
    for entry in manifest["classes"]["slots"]:
        old_name = entry["file"].replace("-a.npy", f"-{generation:08d}.npy").replace("-b.npy", f"-{generation:08d}.npy")
        (memory / entry["file"]).rename(memory / old_name)
        entry["file"] = old_name
    current = (memory / MANIFEST_FILE).resolve()
    (memory / MANIFEST_FILE).unlink()
    current.unlink()
    old_manifest = f"checkpoint-{generation:08d}.json"
    (memory / old_manifest).write_text(json.dumps(manifest))
    (memory / MANIFEST_FILE).symlink_to(old_manifest)
    _finish(split)
    for name in RUN_FILES:
        assert (split / name).read_bytes() == (whole / name).read_bytes(), name
    on_disk = {str(p.relative_to(memory)) for p in memory.rglob("*") if p.is_file() and not p.is_symlink()}
    assert on_disk == _referenced(memory)
    assert (memory / MANIFEST_FILE).resolve().name in {"checkpoint-a.json", "checkpoint-b.json"}
    renamed = [name for name in on_disk if name.startswith(BANK_DIR) and f"-{generation:08d}." not in name]
    assert renamed and all(name.endswith(("-a.npy", "-b.npy")) for name in renamed)


def _stopped_run_with_a_writer(run_dir: Path) -> tuple[Agent, Callable[[], None]]:
    """A run stopped half way, its mind loaded, and a call that commits one more checkpoint of it (as a live run's
    writer would, with one more iteration each time)."""
    config = dataclasses.replace(short_config(run_dir), stop_after_iterations=150)
    rng = run_rng(SEED)
    world = make_world("discrete", SHORT, rng)
    assert run(config, world, rng=rng).interrupted
    memory = run_dir / "memory"
    agent = Agent(config.condition, build_memory(config.condition),
                  PerceptualClassStore(config.classifier, config.perceptual_class, rng), rng)
    load_memory_into(agent, memory, with_loop=True)
    restore_world_and_rng(memory, world, rng)
    writer = CheckpointWriter(memory, resume=True)
    rows = read_loop(memory)["rows"]

    def commit() -> None:
        agent.step(world)
        writer.save(agent, world, rng, {"rows": rows, "stage": int(world.stage)})

    return agent, commit


def test_a_read_during_commits_is_repeated_until_it_is_consistent(tmp_path: Path,
                                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    # a live run's writer rewrites a committed checkpoint's files two commits later; a reader that overlaps
    # commits must not mix checkpoints: here two commits happen while the first read loads its slot files
    agent, commit = _stopped_run_with_a_writer(tmp_path / "run")
    memory = tmp_path / "run" / "memory"
    load = np.load
    calls = 0

    def load_during_commits(*args: Any, **kwargs: Any) -> Any:
        nonlocal calls
        calls += 1
        if calls == 1:
            commit()
            commit()
        return load(*args, **kwargs)

    monkeypatch.setattr(np, "load", load_during_commits)
    store = _store_of(agent)
    reader = Agent(agent.condition, build_memory(agent.condition),
                   PerceptualClassStore(store.bank_config, store.class_config, run_rng(0)), run_rng(0))
    load_memory_into(reader, memory, with_loop=True)
    assert calls > store.n_classes  # the first read was discarded and repeated
    assert reader.iteration == agent.iteration
    assert json.dumps(reader.memory.state_dict()) == json.dumps(agent.memory.state_dict())
    for slot in range(store.n_classes):
        assert _store_of(reader).bank.slot_arrays(slot).tobytes() == store.bank.slot_arrays(slot).tobytes()


def test_a_folder_that_keeps_changing_is_refused_with_a_clear_error(tmp_path: Path,
                                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    _, commit = _stopped_run_with_a_writer(tmp_path / "run")
    read = checkpoint._read_memory_once

    def read_during_a_commit(folder: Path) -> checkpoint.MemoryFiles:
        commit()
        return read(folder)

    monkeypatch.setattr(checkpoint, "_read_memory_once", read_during_a_commit)
    with pytest.raises(CheckpointError, match=f"committed during each of {checkpoint.READ_ATTEMPTS} reads"):
        read_memory(tmp_path / "run" / "memory")


def test_a_writer_that_never_committed_deletes_nothing_when_closed(tmp_path: Path, whole: Path) -> None:
    memory = tmp_path / "memory"
    shutil.copytree(whole / "memory", memory, symlinks=True)
    before = sorted(p.relative_to(memory) for p in memory.rglob("*"))
    for continued in (False, True):
        CheckpointWriter(memory, resume=continued).close()
    assert sorted(p.relative_to(memory) for p in memory.rglob("*")) == before
    assert open_store(memory).n_classes == len(json.loads((memory / MANIFEST_FILE).read_text())["classes"]["slots"])


def test_a_damaged_memory_folder_raises_its_own_error(tmp_path: Path, whole: Path) -> None:
    memory = tmp_path / "memory"
    shutil.copytree(whole / "memory", memory, symlinks=True)
    (memory / MANIFEST_FILE).resolve().write_text('{"format": "emdb.memory.v2", "gener')  # cut short
    damaged = r"checkpoint-[ab]\.json \(generation -1\) cannot be read: JSONDecodeError"
    with pytest.raises(CheckpointError, match=damaged):
        read_memory(memory)
    shutil.copytree(whole / "memory", tmp_path / "memory2", symlinks=True)
    slot = json.loads((tmp_path / "memory2" / MANIFEST_FILE).read_text())["classes"]["slots"][0]["file"]
    (tmp_path / "memory2" / slot).write_bytes((tmp_path / "memory2" / slot).read_bytes()[:1000])
    damaged_slot = rf"generation \d+\) cannot be read: ChecksumError: .*{slot}: checksum mismatch"
    with pytest.raises(CheckpointError, match=damaged_slot):
        open_store(tmp_path / "memory2")
