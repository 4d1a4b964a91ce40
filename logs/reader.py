"""Reading e-MDB bags: every closed file of a bag, its topics, counts, duration and run metadata.

A bag is a split rosbag2 bag written by :class:`logs.recorder.BagRecorder` (``<bag>/metadata.yaml`` listing
``<name>_0.mcap``, ``<name>_1.mcap``, ..., see :mod:`logs.bagfolder`), any single rosbag2 folder, one storage file of
either (read alone), or the older layout of ``segment_NNNN/`` folders, each a complete bag. The run metadata comes from
the MCAP ``emdb.run`` Metadata record of each file, ``metadata.yaml`` ``custom_data`` or, when a conversion dropped
both, the ``/emdb/run_metadata`` topic. A storage file not listed in ``metadata.yaml`` and a staging folder without
``metadata.yaml`` were still open when their process died; they are listed in :attr:`BagInfo.incomplete` and not
read. Everything else that is wrong (a missing path, a truncated or corrupt storage file, a foreign bag without
e-MDB metadata, counts that disagree with the metadata) raises :class:`BagError` naming the file and the problem.
"""

from __future__ import annotations

import struct
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rosbags.highlevel import AnyReader

from logs.bagfolder import METADATA_FILE, STORAGE_SUFFIXES, read_info
from logs.bagmeta import BagError, RunMetadata
from logs.mcap_metadata import read_metadata
from logs.recorder import MCAP_METADATA_NAME, SEGMENT_PREFIX
from logs.topics import RUN_METADATA

#: What rosbags and the storage libraries under it (sqlite3, zstd, struct parsing) raise on unreadable files:
#: a corrupt file can fail anywhere inside them, so every ordinary exception counts as "unreadable".
_READ_ERRORS = (Exception,)


@dataclass(frozen=True)
class TopicInfo:
    """One topic of a bag: its message type and how many messages it holds."""

    name: str
    msgtype: str
    count: int


@dataclass(frozen=True)
class SegmentInfo:
    """One closed file of a bag (or one complete rosbag2 folder of the older segmented layout).

    Attributes:
        path: the storage file (or the folder).
        storage: files it stores its messages in.
        metadata: the run metadata of its ``metadata.yaml``.
        topics: its topics by name.
        message_count: messages in the segment.
        start_ns: stamp of its first message (0 when empty).
        end_ns: stamp of its last message (0 when empty).
    """

    path: Path
    storage: tuple[Path, ...]
    metadata: RunMetadata
    topics: dict[str, TopicInfo]
    message_count: int
    start_ns: int
    end_ns: int


@dataclass(frozen=True)
class BagInfo:
    """A bag: its closed files (``segments``) in order and the files left open by a killed process."""

    path: Path
    segments: tuple[SegmentInfo, ...]
    incomplete: tuple[Path, ...]

    @property
    def metadata(self) -> RunMetadata:
        """The run metadata (of the first segment; every segment holds the same run fields)."""
        return self.segments[0].metadata

    @property
    def topics(self) -> dict[str, TopicInfo]:
        """Topics over all segments with summed counts."""
        merged: dict[str, TopicInfo] = {}
        for segment in self.segments:
            for name, info in segment.topics.items():
                prior = merged.get(name)
                merged[name] = TopicInfo(name, info.msgtype, info.count + (prior.count if prior else 0))
        return merged

    @property
    def message_count(self) -> int:
        """Messages over all segments."""
        return sum(segment.message_count for segment in self.segments)

    @property
    def start_ns(self) -> int:
        """Stamp of the first message of the bag."""
        return min((s.start_ns for s in self.segments if s.message_count), default=0)

    @property
    def end_ns(self) -> int:
        """Stamp of the last message of the bag."""
        return max((s.end_ns for s in self.segments if s.message_count), default=0)

    @property
    def duration_s(self) -> float:
        """Bag time from the first to the last message, in seconds."""
        return (self.end_ns - self.start_ns) / 1e9


@dataclass(frozen=True)
class BagMessage:
    """One decoded message: its topic, stamp, the message object and the index of its segment."""

    topic: str
    stamp_ns: int
    msg: Any
    segment: int


@dataclass(frozen=True)
class _Unit:
    """One readable part of a bag: a storage file of a split bag, or a complete rosbag2 folder (older layout).

    Attributes:
        path: the storage file, or the folder.
        expected_count: the messages the bag's ``metadata.yaml`` lists for the file (None: not listed).
        custom_data: the bag's ``custom_data`` (None when it has none or the unit is a folder).
    """

    path: Path
    expected_count: int | None = None
    custom_data: dict[str, str] | None = None


def _listed_files(folder: Path) -> tuple[list[_Unit], list[Path]]:
    """The files ``folder/metadata.yaml`` lists, and the storage files and staging folders it does not (left by a
    process killed while they were open)."""
    info = read_info(folder)
    custom = info.get("custom_data")
    if custom is not None and not isinstance(custom, dict):
        raise BagError(f"{folder / METADATA_FILE}: custom_data is not a map")
    try:
        names = [str(name) for name in info["relative_file_paths"]]
        counts = {str(entry["path"]): int(entry["message_count"]) for entry in info.get("files") or []}
    except (KeyError, TypeError, ValueError) as err:
        raise BagError(f"{folder / METADATA_FILE}: malformed file list: {type(err).__name__}: {err}") from err
    units = [_Unit(folder / Path(name).name, counts.get(name), custom) for name in names]
    listed = {unit.path.name for unit in units}
    unlisted = sorted(p for p in folder.iterdir() if (p.suffix in STORAGE_SUFFIXES and p.name not in listed)
                      or (p.is_dir() and not (p / METADATA_FILE).exists()))
    return units, unlisted


def _units(path: Path) -> tuple[list[_Unit], list[Path]]:
    """Returns the readable parts of the bag at ``path`` (a bag folder or one of its storage files) and the parts
    never closed."""
    if not path.exists():
        raise BagError(f"{path}: no such bag folder")
    if path.is_file():
        if path.suffix not in STORAGE_SUFFIXES:
            raise BagError(f"{path}: not a bag folder nor a storage file (expected a folder holding metadata.yaml, "
                           f"or a {' or '.join(sorted(STORAGE_SUFFIXES))} file)")
        if (path.parent / METADATA_FILE).exists():
            units, _ = _listed_files(path.parent)
            for unit in units:
                if unit.path == path:
                    return [unit], []
        return [_Unit(path)], []
    if (path / METADATA_FILE).exists():
        return _listed_files(path)
    folders = sorted(p for p in path.iterdir() if p.is_dir() and p.name.startswith(SEGMENT_PREFIX))
    complete = [_Unit(p) for p in folders if (p / METADATA_FILE).exists()]
    incomplete = [p for p in folders if not (p / METADATA_FILE).exists()]
    if not complete:
        staging = sorted(p for p in path.iterdir() if p.is_dir())
        detail = (f"its files {', '.join(p.name for p in incomplete or staging)} were never closed"
                  if incomplete or staging else "it holds neither metadata.yaml nor segment_NNNN/ folders")
        raise BagError(f"{path}: no readable bag file: {detail}")
    return complete, incomplete


def _check_sqlite_size(path: Path) -> None:
    """Raises BagError when a ``.db3`` file is shorter than its header's page size x page count."""
    with path.open("rb") as stream:
        head = stream.read(100)
    if len(head) < 100 or not head.startswith(b"SQLite format 3\x00"):
        raise BagError(f"{path}: not an SQLite database (header missing)")
    page_size = struct.unpack(">H", head[16:18])[0]
    page_size = 65536 if page_size == 1 else page_size
    pages = struct.unpack(">I", head[28:32])[0]
    if path.stat().st_size < page_size * pages:
        raise BagError(f"{path}: truncated: {path.stat().st_size} bytes, its header says "
                       f"{pages} pages of {page_size} bytes")


def _open_reader(folder: Path) -> AnyReader:
    for db3 in ([folder] if folder.suffix == ".db3" else folder.glob("*.db3")):
        _check_sqlite_size(db3)
    reader = AnyReader([folder])
    try:
        reader.open()
    except _READ_ERRORS as err:
        raise BagError(f"{_storage_name(folder)}: cannot open the bag: {type(err).__name__}: {err}") from err
    return reader


def _storage_files(unit: Path) -> tuple[Path, ...]:
    if not unit.is_dir():
        return (unit,)
    return tuple(sorted(p for p in unit.iterdir() if p.suffix in STORAGE_SUFFIXES))


def _storage_name(unit: Path) -> Path:
    files = _storage_files(unit)
    return files[0] if len(files) == 1 else unit


def _mcap_metadata(path: Path) -> dict[str, str] | None:
    """Returns the ``emdb.run`` MCAP Metadata record of ``path`` (None when absent or unreadable here; a broken
    file is reported by the storage reader)."""
    try:
        return read_metadata(path, MCAP_METADATA_NAME)
    except (BagError, struct.error, UnicodeDecodeError, IndexError):
        return None


#: World name of the placeholder metadata of a foreign bag (one this package did not write).
FOREIGN_WORLD = "foreign"


def _topic_metadata(reader: AnyReader, folder: Path, foreign: bool) -> RunMetadata:
    """Returns the run metadata of the segment's first ``/emdb/run_metadata`` message.

    Raises:
        BagError: the segment has neither e-MDB ``custom_data`` nor that topic (a foreign bag), unless ``foreign``.
    """
    conns = [c for c in reader.connections if c.topic == RUN_METADATA]
    for conn, _, raw in reader.messages(connections=conns) if conns else ():
        message: Any = reader.deserialize(raw, conn.msgtype)
        return RunMetadata.from_json(str(message.data), folder)
    if foreign:
        return RunMetadata(condition="", seed=0, world=FOREIGN_WORLD)
    return RunMetadata.from_custom_data(None, folder)


def _unit_info(unit: _Unit, foreign: bool) -> SegmentInfo:
    """Returns what the storage summary (and the bag's metadata) say of one readable part of a bag.

    Raises:
        BagError: the storage cannot be opened (missing, truncated, corrupt), holds fewer messages than the bag's
            ``metadata.yaml`` lists for it, or the bag is not an e-MDB bag (and ``foreign`` is False).
    """
    path = unit.path
    if not path.exists():
        raise BagError(f"{path}: listed in {path.parent / METADATA_FILE} but missing")
    custom = read_info(path).get("custom_data") if path.is_dir() else None
    reader = _open_reader(path)
    try:
        record = next((found for mcap in _storage_files(path) if mcap.suffix == ".mcap"
                       if (found := _mcap_metadata(mcap)) is not None), None)
        # the file's own record, its folder's custom_data, its /emdb/run_metadata (each names the file's index),
        # and last the bag's custom_data (index 0)
        custom = next((c for c in (record, custom) if c and "emdb.format" in c), None)
        root = unit.custom_data if unit.custom_data and "emdb.format" in unit.custom_data else None
        if custom is not None:
            metadata = RunMetadata.from_custom_data(custom, path)
        else:
            metadata = _topic_metadata(reader, path, foreign or root is not None)
            if metadata.world == FOREIGN_WORLD and root is not None:
                metadata = RunMetadata.from_custom_data(root, path)
        topic_infos = {name: TopicInfo(name, info.msgtype or "", info.msgcount)
                       for name, info in reader.topics.items()}
        count = reader.message_count
        start_ns = reader.start_time if count else 0
        end_ns = reader.end_time - 1 if count else 0
    finally:
        reader.close()
    if unit.expected_count is not None and count != unit.expected_count:
        raise BagError(f"{path}: truncated: holds {count} messages, {path.parent / METADATA_FILE} lists "
                       f"{unit.expected_count}")
    return SegmentInfo(path, _storage_files(path), metadata, topic_infos, count, start_ns, end_ns)


def read_segment_info(path: Path, foreign: bool = False) -> SegmentInfo:
    """Returns what the storage summary of one storage file (or one complete rosbag2 folder) says.

    Args:
        path: the storage file or folder.
        foreign: accept a bag without e-MDB run metadata (it gets a placeholder of world ``foreign``).

    Raises:
        BagError: as :func:`open_bag`.
    """
    units, _ = _units(path)
    return _unit_info(units[0], foreign)


def open_bag(path: Path | str, foreign: bool = False) -> BagInfo:
    """Returns the files, topics, counts and metadata of the bag at ``path`` (reads no message bodies, except
    the ``/emdb/run_metadata`` message when neither ``custom_data`` nor the MCAP record holds the run metadata).

    Args:
        path: the bag folder, or one storage file of it (then only that file is read).
        foreign: also accept bags this package did not write (placeholder metadata of world ``foreign``).

    Raises:
        BagError: no such path, no closed file, or a file is unreadable, truncated (or foreign, unless
            ``foreign``).
    """
    folder = Path(path)
    units, incomplete = _units(folder)
    segments = tuple(_unit_info(unit, foreign) for unit in units)
    return BagInfo(folder, segments, tuple(incomplete))


def iter_messages(bag: BagInfo | Path | str, topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
    """Yields the decoded messages of every closed segment in segment order, by stamp within a segment.

    Args:
        bag: a bag opened with :func:`open_bag`, or its path.
        topics: only these topics (all when None).

    Raises:
        BagError: a message cannot be read or decoded, or a segment holds fewer messages than its metadata says
            (a truncated storage file).
    """
    info = bag if isinstance(bag, BagInfo) else open_bag(bag)
    wanted = None if topics is None else set(topics)
    for index, segment in enumerate(info.segments):
        reader = _open_reader(segment.path)
        try:
            conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
            if not conns:  # rosbags reads every connection when given none
                continue
            expected = sum(segment.topics[c.topic].count for c in conns if c.topic in segment.topics)
            seen = 0
            try:
                for conn, stamp_ns, raw in reader.messages(connections=conns):
                    msg = reader.deserialize(raw, conn.msgtype)
                    seen += 1
                    yield BagMessage(conn.topic, stamp_ns, msg, index)
            except _READ_ERRORS as err:
                raise BagError(f"{_storage_name(segment.path)}: unreadable after {seen} messages: "
                               f"{type(err).__name__}: {err}") from err
            if seen != expected:
                raise BagError(f"{_storage_name(segment.path)}: truncated: holds {seen} messages of the "
                               f"selected topics, its metadata says {expected}")
        finally:
            reader.close()


def verify_bag(path: Path | str) -> BagInfo:
    """Opens the bag and decodes every message once; returns its info when all of it reads back.

    Raises:
        BagError: as :func:`open_bag` and :func:`iter_messages`.
    """
    info = open_bag(path)
    for _ in iter_messages(info):
        pass
    return info
