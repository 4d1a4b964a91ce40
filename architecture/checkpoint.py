"""Lifelong memory on disk: the ``memory/`` folder of a run (``docs/contracts.md``, "Run folder").

Format ``emdb.memory.v2`` (written by :class:`CheckpointWriter`, read by :func:`load_memory_into`):

* ``checkpoint.json``: a symbolic link to the current manifest ``checkpoint-<generation>.json``; swapping the
  link is the single commit point (a link, not a file, is swapped because ext4 flushes a regular file renamed
  over another one, 1.3 ms per checkpoint here). The manifest holds the graph (every node's state), the
  run generator's state, the world's ``get_state()``, the loop state (counters, selection and motivation state,
  how many rows the run files held), the class flags and configs, and it names the data files below.
* ``bank/slot<k>-<generation>.npy``: one classifier's weights, Adam moments (``(3, n_params)`` float32, the
  bank's :meth:`~architecture.classifier.ClassifierBank.slot_arrays`). A checkpoint writes a new file only for
  the slots created or trained since the previous one.
* ``points-<generation>.bin``: an append-only log of stored samples (``SAMPLE_DTYPE`` records: class id, label,
  point); the manifest says how many records belong to the checkpoint, so bytes after that are ignored.

A checkpoint is atomic against a kill at any moment: new data files and the new manifest get names no committed
manifest uses, the link is swapped with ``os.replace``, and files the new manifest no longer names are deleted
only after the swap. Without ``fsync`` (the default) this survives a killed process, not a
power loss; :class:`CheckpointConfig` turns ``fsync`` on.

The previous format (``graph.json``, ``classifiers.pt`` + ``points.npz``, ``rng.json``, ``world.json``,
``loop.json``) is still read; :func:`export_memory` writes it (the torch ``PerceptualMLP`` file) from either.
"""

from __future__ import annotations

import dataclasses
import functools
import io
import json
import logging
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from architecture.agent import Agent
from architecture.classifier import ClassifierConfig
from architecture.errors import ArchitectureError
from architecture.memory import LongTermMemory
from architecture.perceptual_class import PerceptualClassConfig, PerceptualClassStore
from architecture.run_files import CHECKPOINT_FILE, LOOP_FILE
from architecture.run_files import has_checkpoint as has_checkpoint  # re-exported for readers of memory folders
from architecture.world_api import WorldLike

LOGGER = logging.getLogger("emdb.checkpoint")

FORMAT = "emdb.memory.v2"
MANIFEST_FILE = CHECKPOINT_FILE
MANIFEST_PREFIX = "checkpoint-"
BANK_DIR = "bank"
POINTS_PREFIX = "points-"
# the previous format's files (read for old memory folders, written by export_memory)
GRAPH_FILE = "graph.json"
RNG_FILE = "rng.json"
WORLD_FILE = "world.json"
LEGACY_FILES = (GRAPH_FILE, RNG_FILE, WORLD_FILE, LOOP_FILE, "classifiers.pt", "points.npz")


_SEPARATORS = (",", ":")
_GRAPH_PLACEHOLDER = "@graph@"


@functools.cache
def sample_dtype(dim: int) -> np.dtype[Any]:
    """The record of the samples log: class id (int32), label (uint8, 1 = point), the point (``dim`` float64)."""
    return np.dtype([("cid", "<i4"), ("positive", "u1"), ("x", "<f8", (dim,))])


class CheckpointError(ArchitectureError, RuntimeError):
    """A memory folder is missing, of an unknown format, or inconsistent (names the file and what is wrong)."""


@dataclass(frozen=True)
class CheckpointConfig:
    """How checkpoints are written.

    Attributes:
        fsync: flush every new file, the manifest and the folder to disk before and after the swap, so a
            checkpoint also survives a power loss (about 8 ms per file on the project's machine, which at one
            checkpoint per trial would double a run's time). Off: atomic against a killed process only.
    """

    fsync: bool = False


#: Called by the writer between its phases with the phase's name; tests replace it to kill the process
#: inside a checkpoint ("data_written", "manifest_written", "committed").
FaultHook = Callable[[str], None]


def _no_fault(phase: str) -> None:
    """The default :data:`fault_hook`: does nothing."""


fault_hook: FaultHook = _no_fault


@dataclass
class _SlotFile:
    """A committed classifier file and the Adam step count of the slot when it was written."""

    file: str
    steps: int


def _read_manifest(folder: Path) -> dict[str, Any] | None:
    path = folder / MANIFEST_FILE
    if not path.is_file():
        return None
    data: dict[str, Any] = json.loads(path.read_text())
    if data.get("format") != FORMAT:
        raise CheckpointError(f"{path}: format={data.get('format')!r}, expected {FORMAT!r}")
    return data


def _store_of(agent: Agent) -> PerceptualClassStore:
    store = agent.store
    if not isinstance(store, PerceptualClassStore):
        raise CheckpointError(f"checkpoints need a PerceptualClassStore, the agent has {type(store).__name__}")
    return store


def _unlink(path: str) -> None:
    """Removes ``path`` if it exists."""
    try:
        os.unlink(path)
    except FileNotFoundError:
        pass


def _fsync_path(path: Path) -> None:
    descriptor = os.open(path, os.O_RDONLY)
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)


class CheckpointWriter:
    """Writes a run's checkpoints into one ``memory/`` folder, each time only what changed since the last.

    Args:
        folder: the memory folder (created if missing).
        resume: continue the checkpoint already in ``folder`` (its files are reused); otherwise the first
            checkpoint writes everything anew, under names the folder's current manifest does not use.
        config: how to write.
    """

    def __init__(self, folder: Path, *, resume: bool, config: CheckpointConfig | None = None) -> None:
        self.folder = folder
        self._root = str(folder)  # file names joined as strings: pathlib's joins were 15 % of a checkpoint
        self.config = config if config is not None else CheckpointConfig()
        folder.mkdir(parents=True, exist_ok=True)
        (folder / BANK_DIR).mkdir(exist_ok=True)
        manifest = _read_manifest(folder)
        self._generation = 0 if manifest is None else int(manifest["generation"])
        self._slots: list[_SlotFile] = []
        self._sizes: list[int] = []
        self._points_count = 0
        self._points_file = f"{POINTS_PREFIX}{self._generation + 1:08d}.bin"
        self._swept = False
        self._configs: tuple[int, dict[str, Any], dict[str, Any]] | None = None
        self._header: tuple[int, bytes] | None = None
        self._node_json: dict[str, tuple[dict[str, Any], str]] = {}
        self._graph_shape: tuple[LongTermMemory, int] | None = None  # the memory and shape _node_json was made on
        self._points_handle: BinaryIO | None = None
        _unlink(self._path(MANIFEST_FILE + ".tmp"))  # a link left by a kill between its creation and the swap
        self.seconds = 0.0
        """Wall time spent in :meth:`save` so far."""
        if resume and manifest is not None:
            classes = manifest["classes"]
            self._slots = [_SlotFile(str(s["file"]), int(s["steps"])) for s in classes["slots"]]
            self._sizes = [int(n) for n in classes["sizes"]]
            self._points_count = int(classes["points_count"])
            self._points_file = str(classes["points_file"])

    def _path(self, name: str) -> str:
        return self._root + "/" + name  # names are relative and made here

    @property
    def generation(self) -> int:
        """The number of the last committed checkpoint in the folder (0: none)."""
        return self._generation

    def _graph_json(self, memory: LongTermMemory) -> str:
        """``json.dumps(memory.state_dict())``, re-encoding only the nodes whose state changed since last time.

        A node whose ``state_is_static`` is not even asked for its state while no node or link was added."""
        cache = self._node_json
        graph_shape = self._graph_shape
        same_shape = graph_shape is not None and graph_shape[0] is memory and graph_shape[1] == memory.structure_version
        self._graph_shape = (memory, memory.structure_version)
        texts = []
        for node in memory:
            cached = cache.get(node.name)
            if cached is not None and same_shape and node.state_is_static:
                texts.append(cached[1])
                continue
            state = node.to_state()
            if cached is None or cached[0] != state:
                cached = (state, json.dumps(state, separators=_SEPARATORS))
                cache[node.name] = cached
            texts.append(cached[1])
        return '{"nodes":[' + ",".join(texts) + "]}"

    def _slot_header(self, n_params: int) -> bytes:
        if self._header is None or self._header[0] != n_params:
            buffer = io.BytesIO()
            np.lib.format.write_array_header_1_0(
                buffer, {"descr": np.dtype(np.float32).str, "fortran_order": False, "shape": (3, n_params)})
            self._header = (n_params, buffer.getvalue())
        return self._header[1]

    def _write_slots(self, store: PerceptualClassStore, generation: int) -> tuple[list[_SlotFile], list[str]]:
        bank = store.bank
        slots = list(self._slots[: bank.n])
        superseded: list[str] = []
        all_steps = bank.step_counts()
        for slot in range(bank.n):
            steps = int(all_steps[slot])
            if slot < len(slots) and slots[slot].steps == steps:
                continue
            name = f"{BANK_DIR}/slot{slot:05d}-{generation:08d}.npy"
            with open(self._path(name), "wb") as handle:
                handle.write(self._slot_header(bank.config.n_params))
                for row in bank.slot_views(slot):  # the (3, n_params) array of slot_arrays, without a copy
                    handle.write(row.data)
                if self.config.fsync:
                    handle.flush()
                    os.fsync(handle.fileno())
            if slot < len(slots):
                superseded.append(slots[slot].file)
                slots[slot] = _SlotFile(name, steps)
            else:
                slots.append(_SlotFile(name, steps))
        return slots, superseded

    def _append_samples(self, store: PerceptualClassStore) -> tuple[list[int], int]:
        dtype = sample_dtype(store.bank_config.layer_sizes[0])
        sizes = store.sample_counts()
        chunks = []
        for cid, size in enumerate(sizes):
            start = self._sizes[cid] if cid < len(self._sizes) else 0
            if size > start:
                points, labels = store.samples(cid, start)
                chunk = np.empty(size - start, dtype=dtype)
                chunk["cid"], chunk["positive"], chunk["x"] = cid, labels, points
                chunks.append(chunk)
        count = self._points_count
        handle = self._points_handle
        if handle is None:  # opened once per writer; bytes after the committed count (a kill's) are cut then
            path = self._path(self._points_file)
            handle = open(path, "r+b" if os.path.exists(path) else "wb")  # noqa: SIM115
            handle.truncate(count * dtype.itemsize)
            self._points_handle = handle
        handle.seek(count * dtype.itemsize)
        for chunk in chunks:
            handle.write(chunk.tobytes())
            count += chunk.shape[0]
        handle.flush()  # in the kernel before the commit: a killed process loses only its own buffers
        if self.config.fsync:
            os.fsync(handle.fileno())
        return sizes, count

    def close(self) -> None:
        """Closes the samples log (the last checkpoint stays committed; a later :meth:`save` reopens it)."""
        if self._points_handle is not None:
            self._points_handle.close()
            self._points_handle = None

    def save(self, agent: Agent, world: WorldLike, rng: np.random.Generator, extra: dict[str, Any]) -> None:
        """Commits a new checkpoint of the whole lifelong memory plus the world, generator and loop state.

        Args:
            agent: the mind (its store must be a :class:`PerceptualClassStore`).
            world: its ``get_state()`` is saved.
            rng: the run's generator (its bit generator's state is saved).
            extra: more loop values (the runner's file row counts), stored beside the agent's state.
        """
        started = time.perf_counter()
        store = _store_of(agent)
        generation = self._generation + 1
        slots, superseded = self._write_slots(store, generation)
        sizes, points_count = self._append_samples(store)
        fault_hook("data_written")
        has_points, has_antipoints = store.point_flags()
        if self._configs is None or self._configs[0] != id(store):
            self._configs = (id(store), store.bank_config.to_dict(), dataclasses.asdict(store.class_config))
        manifest = {
            "format": FORMAT, "generation": generation,
            "classes": {
                "bank_config": self._configs[1], "class_config": self._configs[2], "capacity": store.bank.capacity,
                "slots": [{"file": s.file, "steps": s.steps} for s in slots],
                "has_points": has_points, "has_antipoints": has_antipoints,
                "points_file": self._points_file, "points_count": points_count, "sizes": sizes},
            "graph": _GRAPH_PLACEHOLDER,
            "rng": rng.bit_generator.state,
            "world": world.get_state(),
            "loop": {"agent": agent.state_dict(), **extra},
        }
        name = f"{MANIFEST_PREFIX}{generation:08d}.json"
        with open(self._path(name), "w") as handle:
            head, _, tail = json.dumps(manifest, separators=_SEPARATORS).partition(f'"{_GRAPH_PLACEHOLDER}"')
            handle.write(head)
            handle.write(self._graph_json(agent.memory))
            handle.write(tail)
            if self.config.fsync:
                handle.flush()
                os.fsync(handle.fileno())
        fault_hook("manifest_written")
        link = self._path(MANIFEST_FILE + ".tmp")  # absent: removed at start, renamed by every commit
        os.symlink(name, link)
        os.replace(link, self._path(MANIFEST_FILE))
        if self.config.fsync:
            _fsync_path(self.folder)
        fault_hook("committed")
        self._generation, self._slots, self._sizes, self._points_count = generation, slots, sizes, points_count
        superseded.append(f"{MANIFEST_PREFIX}{generation - 1:08d}.json")
        for old_name in superseded:
            _unlink(self._path(old_name))
        if not self._swept:
            self._sweep()
            self._swept = True
        self.seconds += time.perf_counter() - started

    def _sweep(self) -> None:
        """Deletes every data or old-format file the committed manifest does not name (left by a kill)."""
        keep = {s.file for s in self._slots}
        keep |= {self._points_file, f"{MANIFEST_PREFIX}{self._generation:08d}.json"}
        for path in sorted((self.folder / BANK_DIR).glob("*.npy")):
            if f"{BANK_DIR}/{path.name}" not in keep:
                path.unlink()
        for pattern in (f"{POINTS_PREFIX}*.bin", f"{MANIFEST_PREFIX}*.json"):
            for path in sorted(self.folder.glob(pattern)):
                if path.name not in keep:
                    path.unlink()
        for name in LEGACY_FILES:
            (self.folder / name).unlink(missing_ok=True)
        LOGGER.debug("swept %s (generation %d)", self.folder, self._generation)


@dataclass(frozen=True)
class MemoryFiles:
    """A memory folder read into plain values (either format).

    Attributes:
        graph: the memory's ``state_dict``. loop: the loop state (``agent`` and the runner's ``rows``).
        rng: the generator's state. world: the world's state.
    """

    graph: dict[str, Any]
    loop: dict[str, Any]
    rng: dict[str, Any]
    world: dict[str, Any]
    manifest: dict[str, Any] | None


def read_memory(folder: Path) -> MemoryFiles:
    """Reads the non-array parts of a memory folder of either format.

    Raises:
        CheckpointError: ``folder`` holds no checkpoint.
    """
    manifest = _read_manifest(folder)
    if manifest is not None:
        return MemoryFiles(manifest["graph"], manifest["loop"], manifest["rng"], manifest["world"], manifest)
    if not (folder / LOOP_FILE).is_file():
        raise CheckpointError(f"{folder}: no {MANIFEST_FILE} (or old-format {LOOP_FILE}): not a memory folder")

    def load(name: str) -> dict[str, Any]:
        path = folder / name
        data: dict[str, Any] = json.loads(path.read_text()) if path.is_file() else {}
        return data

    return MemoryFiles(load(GRAPH_FILE), load(LOOP_FILE), load(RNG_FILE), load(WORLD_FILE), None)


def read_loop(folder: Path) -> dict[str, Any]:
    """The loop state of a checkpoint (the agent's state and the runner's ``rows``)."""
    return read_memory(folder).loop


def _load_store_v2(store: PerceptualClassStore, folder: Path, classes: dict[str, Any]) -> None:
    saved_bank = ClassifierConfig.from_dict(classes["bank_config"])
    if saved_bank != store.bank_config:
        raise CheckpointError(f"{folder}: classifier config mismatch: saved {saved_bank}, store has "
                              f"{store.bank_config}")
    saved_class = PerceptualClassConfig.from_dict(classes["class_config"])
    if not saved_class.same_rules(store.class_config):
        raise CheckpointError(f"{folder}: perceptual class config mismatch: saved {saved_class}, store has "
                              f"{store.class_config}")
    slots = [np.load(folder / s["file"], allow_pickle=False) for s in classes["slots"]]
    steps = [int(s["steps"]) for s in classes["slots"]]
    n = len(slots)
    dtype = sample_dtype(store.bank_config.layer_sizes[0])
    count = int(classes["points_count"])
    records = np.fromfile(folder / classes["points_file"], dtype=dtype, count=count)
    if records.shape[0] != count:
        raise CheckpointError(f"{folder / classes['points_file']}: {records.shape[0]} sample records, the "
                              f"manifest says {count}")
    order = np.argsort(records["cid"], kind="stable")
    grouped = records[order]
    bounds = np.searchsorted(grouped["cid"], np.arange(n + 1))
    points = [grouped["x"][a:b] for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
    labels = [grouped["positive"][a:b].astype(bool) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
    sizes = [int(s) for s in classes["sizes"]]
    if [len(p) for p in points] != sizes:
        raise CheckpointError(f"{folder}: samples per class {[len(p) for p in points]} differ from the "
                              f"manifest's {sizes}")
    store.restore(slots, steps, int(classes["capacity"]), points, labels,
                  np.array(classes["has_points"], dtype=bool), np.array(classes["has_antipoints"], dtype=bool))


def load_store(store: PerceptualClassStore, folder: Path) -> None:
    """Loads the perceptual classes of a memory folder (either format) into ``store`` (configs must match)."""
    manifest = _read_manifest(folder)
    if manifest is None:
        store.load(folder)
    else:
        _load_store_v2(store, folder, manifest["classes"])


def open_store(folder: Path) -> PerceptualClassStore:
    """A new store holding the perceptual classes of a memory folder, with the configs the folder saved.

    Its generator is a fixed one, used only if classes are created or trained afterwards.
    """
    manifest = _read_manifest(folder)
    if manifest is not None:
        classes = manifest["classes"]
        bank_config = ClassifierConfig.from_dict(classes["bank_config"])
        class_config = PerceptualClassConfig.from_dict(classes["class_config"])
    else:
        import torch

        from architecture.perceptual_class import BANK_FILE, POINTS_FILE

        bank_config = ClassifierConfig.from_dict(torch.load(folder / BANK_FILE, weights_only=True)["config"])
        with np.load(folder / POINTS_FILE, allow_pickle=False) as data:
            class_config = PerceptualClassConfig.from_dict(json.loads(str(data["class_config"])))
    store = PerceptualClassStore(bank_config, class_config, np.random.default_rng(0))
    load_store(store, folder)
    return store


def export_memory(folder: Path, out: Path) -> list[Path]:
    """Writes a memory folder (either format) in the previous format into ``out``.

    ``out`` gets ``classifiers.pt`` (the torch file: ``torch.load(path)["mlp"][k]`` loads into
    :class:`~architecture.classifier.PerceptualMLP`), ``points.npz``, ``graph.json``, ``rng.json``,
    ``world.json`` and ``loop.json``; it must not be ``folder`` itself.

    Returns:
        The written files.
    """
    if out.resolve() == folder.resolve():
        raise CheckpointError(f"export_memory: out={out} is the memory folder itself; choose another folder")
    files = read_memory(folder)
    store = open_store(folder)
    out.mkdir(parents=True, exist_ok=True)
    store.save(out)
    written = [out / "classifiers.pt", out / "points.npz"]
    for name, value in ((GRAPH_FILE, files.graph), (RNG_FILE, files.rng), (WORLD_FILE, files.world),
                        (LOOP_FILE, files.loop)):
        (out / name).write_text(json.dumps(value))
        written.append(out / name)
    return written


def load_memory_into(agent: Agent, folder: Path, *, with_loop: bool, keep_iteration: bool = False) -> None:
    """Loads graph, classes and motivation state of a memory folder (either format) into ``agent``.

    With ``with_loop`` the loop counters, perception and selection state are restored too (a resume); without,
    the agent takes its perception from a new world (lifelong transfer) and counts trials afresh; its iteration
    count (which sets the curriculum stage) continues from the memory's with ``keep_iteration``, else it restarts
    at 0 (the curriculum restarts).
    """
    files = read_memory(folder)
    agent.memory = LongTermMemory.from_state_dict(files.graph)
    load_store(_store_of(agent), folder)
    state = files.loop["agent"]
    if with_loop:
        agent.load_state_dict(state)
        return
    fresh = agent.state_dict()
    for key in ("goals_from_drives", "learned_goals", "novelty", "external", "internal", "prospection"):
        fresh[key] = state[key]
    if keep_iteration:
        fresh["iteration"] = state["iteration"]
    fresh["policies_to_test"] = agent.policy_names()
    agent.load_state_dict(fresh)


def restore_world_and_rng(folder: Path, world: WorldLike, rng: np.random.Generator) -> None:
    """Puts the world state and the generator state of a checkpoint (either format) back."""
    files = read_memory(folder)
    world.set_state(files.world)
    rng.bit_generator.state = files.rng
