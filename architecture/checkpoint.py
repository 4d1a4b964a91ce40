"""Lifelong memory on disk: the ``memory/`` folder of a run (``docs/contracts.md``, "Run folder").

Format ``emdb.memory.v2`` (written by :class:`CheckpointWriter`, read by :func:`load_memory_into`):

* ``checkpoint.json``: a symbolic link to the current manifest, ``checkpoint-a.json`` or ``checkpoint-b.json``;
  swapping the link is the single commit point (a link, not a file, is swapped because ext4 flushes a regular
  file renamed over another one, 1.3 ms per checkpoint here). The manifest holds the graph (every node's state),
  the run generator's state, the world's ``get_state()``, the loop state (counters, selection and motivation
  state, how many rows the run files held), the class flags and configs, and it names the data files below.
* ``bank/slot<k>-a.npy`` / ``-b.npy``: one classifier's weights, Adam moments (``(3, n_params)`` float32, the
  bank's :meth:`~architecture.classifier.ClassifierBank.slot_arrays`). A checkpoint writes only the slots
  created or trained since the previous one.
* ``points-<generation>.bin``: an append-only log of stored samples (``SAMPLE_DTYPE`` records: class id, label,
  point); the manifest says how many records belong to the checkpoint, so bytes after that are ignored.

Each manifest and each slot has two files used in turn (double buffering): a checkpoint rewrites, in place, the
one the committed manifest does not name, then swaps the link with ``os.replace``. So a kill at any moment leaves
the committed checkpoint whole, and no file is created or deleted per checkpoint (creating and deleting cost 4-10x
the rewrite here). Files of other names (an older writer's, a kill's leftovers) are deleted after the swap; the
unused halves of the pairs when the writer closes. Without ``fsync`` (the default) this survives a killed process,
not a power loss; :class:`CheckpointConfig` turns ``fsync`` on. The files of a committed checkpoint are rewritten
by the next checkpoint but one, so the readers repeat a read during which a checkpoint was committed
(:func:`_read_stably`): a live run's memory folder reads as one checkpoint.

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
import zlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO, TypeVar

import numpy as np

from architecture.agent import Agent
from architecture.classifier import ClassifierConfig
from architecture.errors import ArchitectureError
from architecture.memory import LongTermMemory
from architecture.nodes import Node
from architecture.perceptual_class import PerceptualClassConfig, PerceptualClassStore
from architecture.run_files import CHECKPOINT_FILE, LOOP_FILE
from architecture.run_files import has_checkpoint as has_checkpoint  # re-exported for readers of memory folders
from architecture.world_api import WorldLike

LOGGER = logging.getLogger("emdb.checkpoint")

FORMAT = "emdb.memory.v2"
MANIFEST_FILE = CHECKPOINT_FILE
MANIFEST_PREFIX = "checkpoint-"
PAIR_SUFFIXES = ("a", "b")
BANK_DIR = "bank"
POINTS_PREFIX = "points-"
# the previous format's files (read for old memory folders, written by export_memory)
GRAPH_FILE = "graph.json"
RNG_FILE = "rng.json"
WORLD_FILE = "world.json"
LEGACY_FILES = (GRAPH_FILE, RNG_FILE, WORLD_FILE, LOOP_FILE, "classifiers.pt", "points.npz")


# json.dumps(value, separators=(",", ":")) without building an encoder per call; plain values hold no cycles
_ENCODE = json.JSONEncoder(separators=(",", ":"), check_circular=False).encode
_GRAPH_PLACEHOLDER = "@graph@"


@functools.cache
def sample_dtype(dim: int) -> np.dtype[Any]:
    """The record of the samples log: class id (int32), label (uint8, 1 = point), the point (``dim`` float64)."""
    return np.dtype([("cid", "<i4"), ("positive", "u1"), ("x", "<f8", (dim,))])


class CheckpointError(ArchitectureError, RuntimeError):
    """A memory folder is missing, of an unknown format, or inconsistent (names the file and what is wrong)."""


class ChecksumError(CheckpointError, ValueError):
    """A file of a checkpoint does not hold the bytes the manifest committed (changed, cut short, garbled)."""


#: The manifest's own checksum: its last member, the CRC-32 of every byte before it (``,"crc32":"<8 hex>"}``).
_CRC_KEY = b',"crc32":"'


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
    """A committed classifier file, the Adam step count of the slot when it was written and the file's CRC-32."""

    file: str
    steps: int
    crc32: int | None = None

    def to_dict(self) -> dict[str, Any]:
        return {"file": self.file, "steps": self.steps, "crc32": self.crc32}

    @staticmethod
    def from_dict(data: dict[str, Any]) -> _SlotFile:
        crc = data.get("crc32")
        return _SlotFile(str(data["file"]), int(data["steps"]), None if crc is None else int(crc))


@dataclass(frozen=True)
class _NodeText:
    """A node's last encoding: the node it was read from, its state token and state, and the JSON text."""

    node: Node
    token: tuple[Any, ...]
    state: dict[str, Any]
    text: str


def _checked_manifest_text(path: Path, raw: bytes) -> str:
    """The manifest's text after checking its own CRC-32 (a manifest without one, of an older writer, passes).

    Raises:
        ChecksumError: the bytes before the checksum are not the ones written.
    """
    at = raw.rfind(_CRC_KEY)
    if at >= 0 and raw.endswith(b'"}') and len(raw) - at == len(_CRC_KEY) + 10:
        saved = raw[at + len(_CRC_KEY):-2].decode("ascii", "replace")
        if f"{zlib.crc32(memoryview(raw)[:at]):08x}" != saved:
            raise ChecksumError(f"{path}: checksum mismatch (the manifest was changed or garbled after it was "
                                "written)")
    return raw.decode()


def _read_manifest(folder: Path, name: str = MANIFEST_FILE) -> dict[str, Any] | None:
    """The manifest ``name`` of ``folder`` (default: the committed one), checksum checked; None if absent."""
    path = folder / name
    if not path.is_file():
        return None
    data: dict[str, Any] = json.loads(_checked_manifest_text(path, path.read_bytes()))
    if data.get("format") != FORMAT:
        raise CheckpointError(f"{path}: format={data.get('format')!r}, expected {FORMAT!r}")
    return data


def _store_of(agent: Agent) -> PerceptualClassStore:
    store = agent.store
    if not isinstance(store, PerceptualClassStore):
        raise CheckpointError(f"checkpoints need a PerceptualClassStore, the agent has {type(store).__name__}")
    return store


def _other_of_pair(stem: str, extension: str, current: str | None) -> str:
    """The name of the pair ``<stem>-a<extension>`` / ``-b`` that is not ``current``."""
    first = f"{stem}-{PAIR_SUFFIXES[0]}{extension}"
    return f"{stem}-{PAIR_SUFFIXES[1]}{extension}" if current == first else first


def _in_pair(stem: str, extension: str, name: str) -> bool:
    return name in {f"{stem}-{suffix}{extension}" for suffix in PAIR_SUFFIXES}


def _slot_stem(slot: int) -> str:
    return f"{BANK_DIR}/slot{slot:05d}"


def _rewrite(path: str, chunks: list[bytes | memoryview], *, fsync: bool) -> None:
    """Writes ``chunks`` as the whole content of ``path``, in place (created if missing, cut to length)."""
    descriptor = os.open(path, os.O_WRONLY | os.O_CREAT, 0o644)
    try:
        total = sum(memoryview(chunk).nbytes for chunk in chunks)
        written = os.writev(descriptor, chunks)
        if written < total:  # a short write (not expected for regular files): finish chunk by chunk
            remaining = memoryview(b"".join(chunks))[written:]
            while remaining:
                remaining = remaining[os.write(descriptor, remaining):]
        if os.fstat(descriptor).st_size > total:
            os.ftruncate(descriptor, total)
        if fsync:
            os.fsync(descriptor)
    finally:
        os.close(descriptor)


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
            checkpoint writes everything anew, into files the folder's current manifest does not name.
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
        self._points_crc = 0  # CRC-32 of the samples log's committed records
        self._points_file = f"{POINTS_PREFIX}{self._generation + 1:08d}.bin"
        link = folder / MANIFEST_FILE
        self._manifest_name: str | None = os.readlink(link) if link.is_symlink() else None
        self._foreign: set[str] = set()  # files of the folder's manifest while it is not continued
        self._swept = False
        self._configs: tuple[int, dict[str, Any], dict[str, Any]] | None = None
        self._header: tuple[int, bytes] | None = None
        self._node_json: dict[str, _NodeText] = {}
        self._graph_shape: tuple[LongTermMemory, int] | None = None  # the memory and shape _node_json was made on
        self._points_handle: BinaryIO | None = None
        _unlink(self._path(MANIFEST_FILE + ".tmp"))  # a link left by a kill between its creation and the swap
        self.seconds = 0.0
        """Wall time spent in :meth:`save` so far."""
        if resume and manifest is not None:
            classes = manifest["classes"]
            self._slots = [_SlotFile.from_dict(s) for s in classes["slots"]]
            self._sizes = [int(n) for n in classes["sizes"]]
            self._points_count = int(classes["points_count"])
            self._points_crc = int(classes.get("points_crc32", 0))
            self._points_file = str(classes["points_file"])
        elif manifest is not None:
            self._foreign = {str(s["file"]) for s in manifest["classes"]["slots"]}

    def _path(self, name: str) -> str:
        return self._root + "/" + name  # names are relative and made here

    @property
    def generation(self) -> int:
        """The number of the last committed checkpoint in the folder (0: none)."""
        return self._generation

    def _graph_json(self, memory: LongTermMemory) -> str:
        """``json.dumps(memory.state_dict())``, re-encoding only the nodes whose state changed since last time.

        While no node or link was added, a node whose ``state_is_static`` is not asked for anything and the
        others only for their :meth:`~architecture.nodes.Node.state_token`; after a change of the graph's shape
        every node's state is read and compared."""
        cache = self._node_json
        graph_shape = self._graph_shape
        same_shape = graph_shape is not None and graph_shape[0] is memory and graph_shape[1] == memory.structure_version
        self._graph_shape = (memory, memory.structure_version)
        texts = []
        for node in memory:
            cached = cache.get(node.name)
            if cached is not None and same_shape and cached.node is node:
                if node.state_is_static:
                    texts.append(cached.text)
                    continue
                token = node.state_token()
                if token == cached.token:
                    texts.append(cached.text)
                    continue
            else:
                token = node.state_token()
            state = node.to_state()
            if cached is None or cached.state != state:
                cached = _NodeText(node, token, state, _ENCODE(state))
            else:
                cached = _NodeText(node, token, cached.state, cached.text)
            cache[node.name] = cached
            texts.append(cached.text)
        return '{"nodes":[' + ",".join(texts) + "]}"

    def _slot_header(self, n_params: int) -> bytes:
        if self._header is None or self._header[0] != n_params:
            buffer = io.BytesIO()
            np.lib.format.write_array_header_1_0(
                buffer, {"descr": np.dtype(np.float32).str, "fortran_order": False, "shape": (3, n_params)})
            self._header = (n_params, buffer.getvalue())
        return self._header[1]

    def _write_slots(self, store: PerceptualClassStore) -> tuple[list[_SlotFile], list[str]]:
        bank = store.bank
        slots = list(self._slots[: bank.n])
        superseded: list[str] = []
        all_steps = bank.step_counts()
        for slot in range(bank.n):
            steps = int(all_steps[slot])
            if slot < len(slots) and slots[slot].steps == steps:
                continue
            stem = _slot_stem(slot)
            current = slots[slot].file if slot < len(slots) else None
            name = _other_of_pair(stem, ".npy", current)
            if name in self._foreign:
                name = _other_of_pair(stem, ".npy", name)
            # the (3, n_params) array of slot_arrays, without a copy
            chunks: list[bytes | memoryview] = [self._slot_header(bank.config.n_params)]
            chunks += [row.data for row in bank.slot_views(slot)]
            _rewrite(self._path(name), chunks, fsync=self.config.fsync)
            crc = 0
            for chunk in chunks:
                crc = zlib.crc32(chunk, crc)
            if current is not None:
                if not _in_pair(stem, ".npy", current):
                    superseded.append(current)
                slots[slot] = _SlotFile(name, steps, crc)
            else:
                slots.append(_SlotFile(name, steps, crc))
        return slots, superseded

    def _append_samples(self, store: PerceptualClassStore) -> tuple[list[int], int, int]:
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
        crc = self._points_crc
        for chunk in chunks:
            data = chunk.tobytes()
            handle.write(data)
            crc = zlib.crc32(data, crc)
            count += chunk.shape[0]
        handle.flush()  # in the kernel before the commit: a killed process loses only its own buffers
        if self.config.fsync:
            os.fsync(handle.fileno())
        return sizes, count, crc

    def close(self) -> None:
        """Closes the samples log and, if this writer committed a checkpoint, deletes the files that checkpoint
        does not name (the unused halves of the file pairs). The last checkpoint stays committed; a later
        :meth:`save` reopens the log."""
        if self._points_handle is not None:
            self._points_handle.close()
            self._points_handle = None
        if self._swept:  # this writer committed: its manifest names every file to keep
            self._sweep()

    def abandon(self) -> None:
        """Closes the samples log after a failure, ignoring what it raises (a full disk); deletes nothing: the
        committed checkpoint stays as it is, and a resume cuts the log back to its committed records."""
        if self._points_handle is not None:
            try:
                self._points_handle.close()
            except OSError:
                pass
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
        slots, superseded = self._write_slots(store)
        sizes, points_count, points_crc = self._append_samples(store)
        fault_hook("data_written")
        has_points, has_antipoints = store.point_flags()
        if self._configs is None or self._configs[0] != id(store):
            self._configs = (id(store), store.bank_config.to_dict(), dataclasses.asdict(store.class_config))
        manifest = {
            "format": FORMAT, "generation": generation,
            "classes": {
                "bank_config": self._configs[1], "class_config": self._configs[2], "capacity": store.bank.capacity,
                "slots": [s.to_dict() for s in slots],
                "has_points": has_points, "has_antipoints": has_antipoints,
                "points_file": self._points_file, "points_count": points_count, "points_crc32": points_crc,
                "sizes": sizes},
            "graph": _GRAPH_PLACEHOLDER,
            "rng": rng.bit_generator.state,
            "world": world.get_state(),
            "loop": {"agent": agent.state_dict(), **extra},
        }
        previous = self._manifest_name
        name = _other_of_pair(MANIFEST_PREFIX[:-1], ".json", previous)
        head, _, tail = _ENCODE(manifest).partition(f'"{_GRAPH_PLACEHOLDER}"')
        body = [head.encode(), self._graph_json(agent.memory).encode(), tail[:-1].encode()]  # tail ends with "}"
        crc = 0
        for chunk in body:
            crc = zlib.crc32(chunk, crc)
        _rewrite(self._path(name), [*body, _CRC_KEY + f'{crc:08x}"}}'.encode()], fsync=self.config.fsync)
        fault_hook("manifest_written")
        link = self._path(MANIFEST_FILE + ".tmp")  # absent: removed at start, renamed by every commit
        os.symlink(name, link)
        os.replace(link, self._path(MANIFEST_FILE))
        if self.config.fsync:
            _fsync_path(self.folder)
        fault_hook("committed")
        self._generation, self._slots, self._sizes, self._points_count = generation, slots, sizes, points_count
        self._points_crc = points_crc
        self._manifest_name = name
        if previous is not None and not _in_pair(MANIFEST_PREFIX[:-1], ".json", previous):
            superseded.append(previous)
        for old_name in superseded:
            _unlink(self._path(old_name))
        if not self._swept:
            self._sweep()
            self._swept = True
            self._foreign = set()
        self.seconds += time.perf_counter() - started

    def _sweep(self) -> None:
        """Deletes every data or old-format file the committed manifest does not name (left by a kill)."""
        keep = {s.file for s in self._slots}
        keep |= {self._points_file, str(self._manifest_name)}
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


#: How often a read of a memory folder is repeated when a running writer commits checkpoints during it.
READ_ATTEMPTS = 20

_Read = TypeVar("_Read")


def _committed(folder: Path) -> tuple[str, int] | None:
    """The committed manifest's file name and generation (-1: unreadable now); None without a manifest link."""
    try:
        target = os.readlink(folder / MANIFEST_FILE)
    except OSError:
        return None
    try:
        generation = int(json.loads((folder / target).read_text())["generation"])
    except (OSError, ValueError, KeyError, TypeError):
        generation = -1
    return target, generation


def _read_stably(folder: Path, read: Callable[[], _Read]) -> _Read:
    """``read()`` of a memory folder, repeated until no checkpoint was committed while it ran.

    A running writer rewrites the files of a committed checkpoint two commits later (the file pairs), so a read
    that overlaps commits may see torn files: such a read (one that raised ``OSError``, ``EOFError`` or
    ``ValueError`` included) is discarded and repeated. A folder without a manifest link (the old format) is
    read once.

    Raises:
        CheckpointError: a checkpoint was committed during each of :data:`READ_ATTEMPTS` reads, or a file of the
            committed checkpoint is damaged (named with the error).
    """
    for _ in range(READ_ATTEMPTS):
        before = _committed(folder)
        if before is None:
            return read()
        try:
            value = read()
        except (OSError, EOFError, ValueError) as error:
            if _committed(folder) == before:  # nothing was committed meanwhile: the folder itself is damaged
                raise CheckpointError(f"{folder}: the committed checkpoint {before[0]} (generation {before[1]}) "
                                      f"cannot be read: {type(error).__name__}: {error}") from error
            continue
        if before[1] >= 0 and _committed(folder) == before:
            return value
    raise CheckpointError(f"{folder}: a checkpoint was committed during each of {READ_ATTEMPTS} reads (a run is "
                          "writing this memory folder); read it once the run has stopped")


def _checkpoint_halves(folder: Path) -> list[str]:
    """The manifests of ``folder``: the committed one first (even if its file is gone), then the other halves,
    newest generation first."""
    try:
        committed: str | None = os.readlink(folder / MANIFEST_FILE)
    except OSError:
        committed = None
    others = [path.name for path in folder.glob(f"{MANIFEST_PREFIX}*.json") if path.name != committed]

    def generation(name: str) -> int:
        try:
            return int(json.loads((folder / name).read_bytes())["generation"])
        except (OSError, ValueError, KeyError, TypeError):
            return -1

    others.sort(key=generation, reverse=True)
    return ([committed] if committed is not None else []) + others


def verify_checkpoint(folder: Path, name: str) -> dict[str, Any]:
    """Reads the manifest ``name`` of ``folder`` and checks every file it names against its checksums.

    Returns:
        The manifest.

    Raises:
        CheckpointError: a file is missing, cut short or changed (:class:`ChecksumError`), naming it.
    """
    path = folder / name
    try:
        manifest = _read_manifest(folder, name)
        if manifest is None:
            raise CheckpointError(f"{path}: missing")
        _read_store_arrays(folder, manifest["classes"])
    except CheckpointError:
        raise
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise CheckpointError(f"{path}: cannot be read: {type(error).__name__}: {error}") from error
    return manifest


def select_intact_checkpoint(folder: Path, check: Callable[[dict[str, Any]], None] | None = None) -> None:
    """Makes sure the committed checkpoint of ``folder`` is intact, falling back to the other half if it is not.

    The committed manifest and every file it names are checked (:func:`verify_checkpoint`), and so is whatever
    ``check`` checks of the manifest (the run's files, say); it raises :class:`CheckpointError` when something
    does not match. If the committed checkpoint fails and the other half of the pair passes (after a kill both
    halves are on disk; a writer that closed cleanly has deleted the other), the link is pointed at that half, so
    the run resumes one checkpoint earlier, and a warning names what was wrong. An old-format folder (no manifest)
    is left as it is.

    Raises:
        CheckpointError: no half passes; the message names the committed checkpoint's damaged file.
    """
    errors: list[str] = []
    halves = _checkpoint_halves(folder)
    for name in halves:
        try:
            manifest = verify_checkpoint(folder, name)
            if check is not None:
                check(manifest)
        except CheckpointError as error:
            errors.append(str(error))
            continue
        if errors or not (folder / MANIFEST_FILE).is_symlink():  # another half, or the link itself was gone
            link = folder / (MANIFEST_FILE + ".tmp")
            link.unlink(missing_ok=True)
            os.symlink(name, link)
            os.replace(link, folder / MANIFEST_FILE)
            LOGGER.warning("%s; resuming from the other checkpoint half %s (generation %s) instead",
                           errors[0] if errors else f"{folder / MANIFEST_FILE}: missing", name,
                           manifest["generation"])
        return
    if errors:
        others = "".join(f"; the other checkpoint half: {error}" for error in errors[1:])
        raise CheckpointError(errors[0] + others)


def read_memory(folder: Path) -> MemoryFiles:
    """Reads the non-array parts of a memory folder of either format (consistently, even while a run writes it).

    Raises:
        CheckpointError: ``folder`` holds no checkpoint.
    """
    return _read_stably(folder, lambda: _read_memory_once(folder))


def _read_memory_once(folder: Path) -> MemoryFiles:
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


@dataclass(frozen=True)
class _StoreArrays:
    """The perceptual classes of a format-v2 checkpoint as read from its files (``PerceptualClassStore.restore``)."""

    slots: list[np.ndarray]
    steps: list[int]
    points: list[np.ndarray]
    labels: list[np.ndarray]


def _load_slot(path: Path, crc32: int | None = None) -> np.ndarray:
    """One slot file's ``(3, n_params)`` array, its CRC-32 checked when given (a ValueError names the file)."""
    raw = path.read_bytes()
    if crc32 is not None and zlib.crc32(raw) != crc32:
        raise ChecksumError(f"{path}: checksum mismatch (the classifier file was changed or garbled after the "
                            "checkpoint was written)")
    try:
        array: np.ndarray = np.load(io.BytesIO(raw), allow_pickle=False)
    except (ValueError, EOFError) as error:
        raise ValueError(f"{path}: {error}") from error
    return array


def _read_store_arrays(folder: Path, classes: dict[str, Any]) -> _StoreArrays:
    """Reads the slot files and the samples log that the manifest's ``classes`` entry names."""
    slots = [_load_slot(folder / s["file"], s.get("crc32")) for s in classes["slots"]]
    steps = [int(s["steps"]) for s in classes["slots"]]
    n = len(slots)
    dtype = sample_dtype(ClassifierConfig.from_dict(classes["bank_config"]).layer_sizes[0])
    count = int(classes["points_count"])
    path = folder / classes["points_file"]
    with path.open("rb") as handle:
        raw = handle.read(count * dtype.itemsize)
    if len(raw) != count * dtype.itemsize:
        raise ChecksumError(f"{path}: {len(raw) // dtype.itemsize} sample records, the manifest says {count} (the "
                            "samples log was cut short)")
    crc = classes.get("points_crc32")
    if crc is not None and zlib.crc32(raw) != int(crc):
        raise ChecksumError(f"{path}: checksum mismatch of the first {count} sample records (the samples log "
                            "was changed or garbled after the checkpoint was written)")
    records = np.frombuffer(raw, dtype=dtype)
    order = np.argsort(records["cid"], kind="stable")
    grouped = records[order]
    bounds = np.searchsorted(grouped["cid"], np.arange(n + 1))
    points = [grouped["x"][a:b] for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
    labels = [grouped["positive"][a:b].astype(bool) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
    sizes = [int(s) for s in classes["sizes"]]
    if [len(p) for p in points] != sizes:
        raise CheckpointError(f"{folder}: samples per class {[len(p) for p in points]} differ from the "
                              f"manifest's {sizes}")
    return _StoreArrays(slots, steps, points, labels)


def _restore_store(store: PerceptualClassStore, folder: Path, classes: dict[str, Any], arrays: _StoreArrays) -> None:
    """Checks the saved configs against ``store``'s and restores the classes read by :func:`_read_store_arrays`."""
    saved_bank = ClassifierConfig.from_dict(classes["bank_config"])
    if saved_bank != store.bank_config:
        raise CheckpointError(f"{folder}: classifier config mismatch: saved {saved_bank}, store has "
                              f"{store.bank_config}")
    saved_class = PerceptualClassConfig.from_dict(classes["class_config"])
    if not saved_class.same_rules(store.class_config):
        raise CheckpointError(f"{folder}: perceptual class config mismatch: saved {saved_class}, store has "
                              f"{store.class_config}")
    store.restore(arrays.slots, arrays.steps, int(classes["capacity"]), arrays.points, arrays.labels,
                  np.array(classes["has_points"], dtype=bool), np.array(classes["has_antipoints"], dtype=bool))


def _read_classes(folder: Path) -> tuple[dict[str, Any] | None, _StoreArrays | None]:
    """The manifest (format v2; None for the old format) and the classes' arrays it names, read once."""
    manifest = _read_manifest(folder)
    return manifest, None if manifest is None else _read_store_arrays(folder, manifest["classes"])


def _load_read_store(store: PerceptualClassStore, folder: Path, manifest: dict[str, Any] | None,
                     arrays: _StoreArrays | None) -> None:
    if manifest is None or arrays is None:
        store.load(folder)  # the old format (its writer never rewrites files in place)
    else:
        _restore_store(store, folder, manifest["classes"], arrays)


def load_store(store: PerceptualClassStore, folder: Path) -> None:
    """Loads the perceptual classes of a memory folder (either format) into ``store`` (configs must match)."""
    manifest, arrays = _read_stably(folder, lambda: _read_classes(folder))
    _load_read_store(store, folder, manifest, arrays)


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
    :class:`~architecture.torch_mlp.PerceptualMLP`), ``points.npz``, ``graph.json``, ``rng.json``,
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
    def read() -> tuple[MemoryFiles, _StoreArrays | None]:  # graph and classes of the same checkpoint
        files = _read_memory_once(folder)
        return files, None if files.manifest is None else _read_store_arrays(folder, files.manifest["classes"])

    files, arrays = _read_stably(folder, read)
    agent.memory = LongTermMemory.from_state_dict(files.graph)
    _load_read_store(_store_of(agent), folder, files.manifest, arrays)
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
