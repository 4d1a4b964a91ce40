"""Reading e-MDB bags: every closed segment of a bag folder, its topics, counts, duration and run metadata.

A bag folder is either a segmented bag written by :class:`logs.recorder.BagRecorder` (``segment_NNNN/`` folders) or a
single rosbag2 folder (one segment on its own). The run metadata comes from ``metadata.yaml`` ``custom_data`` or, when a
conversion dropped that, from the MCAP ``emdb.run`` Metadata record or the ``/emdb/run_metadata`` topic. A segment
folder without ``metadata.yaml`` was still open when its process died; it is listed in :attr:`BagInfo.incomplete` and
not read. Everything else that is wrong (a missing path, a truncated or corrupt storage file, a foreign bag without
e-MDB metadata, counts that disagree with the metadata) raises :class:`BagError` naming the file and the problem.
"""

from __future__ import annotations

import struct
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rosbags.highlevel import AnyReader
from ruamel.yaml import YAML
from ruamel.yaml.error import YAMLError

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
    """One closed segment (a complete rosbag2 folder).

    Attributes:
        path: the segment folder.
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
    """A bag folder: its closed segments in order and the folders left incomplete by a killed process."""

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


def _segment_folders(path: Path) -> tuple[list[Path], list[Path]]:
    if not path.exists():
        raise BagError(f"{path}: no such bag folder")
    if not path.is_dir():
        raise BagError(f"{path}: not a bag folder (expected a folder holding metadata.yaml or segment_NNNN/)")
    if (path / "metadata.yaml").exists():
        return [path], []
    folders = sorted(p for p in path.iterdir() if p.is_dir() and p.name.startswith(SEGMENT_PREFIX))
    complete = [p for p in folders if (p / "metadata.yaml").exists()]
    incomplete = [p for p in folders if not (p / "metadata.yaml").exists()]
    if not complete:
        detail = (f"its segments {', '.join(p.name for p in incomplete)} were never closed" if incomplete
                  else "it holds neither metadata.yaml nor segment_NNNN/ folders")
        raise BagError(f"{path}: no readable bag segment: {detail}")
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
    for db3 in folder.glob("*.db3"):
        _check_sqlite_size(db3)
    reader = AnyReader([folder])
    try:
        reader.open()
    except _READ_ERRORS as err:
        raise BagError(f"{_storage_name(folder)}: cannot open the bag: {type(err).__name__}: {err}") from err
    return reader


def _storage_name(folder: Path) -> Path:
    files = sorted(p for p in folder.iterdir() if p.suffix in {".mcap", ".db3"}) if folder.is_dir() else []
    return files[0] if len(files) == 1 else folder


def _custom_data(folder: Path) -> dict[str, str] | None:
    """Returns ``rosbag2_bagfile_information.custom_data`` of a segment's ``metadata.yaml``."""
    path = folder / "metadata.yaml"
    try:
        document = YAML(typ="safe").load(path.read_text(encoding="utf-8"))
        data = document["rosbag2_bagfile_information"].get("custom_data")
    except (OSError, YAMLError, KeyError, TypeError, AttributeError) as err:
        raise BagError(f"{path}: not a rosbag2 metadata file: {type(err).__name__}: {err}") from err
    if data is not None and not isinstance(data, dict):
        raise BagError(f"{path}: custom_data is not a map")
    return data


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


def read_segment_info(folder: Path, foreign: bool = False) -> SegmentInfo:
    """Returns what the ``metadata.yaml`` and storage summary of one closed segment say.

    Args:
        folder: the segment folder.
        foreign: accept a bag without e-MDB run metadata (it gets a placeholder of world ``foreign``).

    Raises:
        BagError: the storage cannot be opened (missing, truncated, corrupt) or the bag is not an e-MDB bag (and
            ``foreign`` is False).
    """
    custom = _custom_data(folder)
    reader = _open_reader(folder)
    try:
        if not custom or "emdb.format" not in custom:
            custom = next((found for mcap in sorted(folder.glob("*.mcap"))
                           if (found := _mcap_metadata(mcap)) is not None), None)
        metadata = (RunMetadata.from_custom_data(custom, folder) if custom and "emdb.format" in custom
                    else _topic_metadata(reader, folder, foreign))
        topic_infos = {name: TopicInfo(name, info.msgtype or "", info.msgcount)
                       for name, info in reader.topics.items()}
        count = reader.message_count
        start_ns = reader.start_time if count else 0
        end_ns = reader.end_time - 1 if count else 0
        storage = tuple(sorted(p for p in folder.iterdir() if p.suffix in {".mcap", ".db3"}))
    finally:
        reader.close()
    return SegmentInfo(folder, storage, metadata, topic_infos, count, start_ns, end_ns)


def open_bag(path: Path | str, foreign: bool = False) -> BagInfo:
    """Returns the segments, topics, counts and metadata of the bag at ``path`` (reads no message bodies, except
    the ``/emdb/run_metadata`` message when ``custom_data`` lacks the run metadata).

    Args:
        path: the bag folder.
        foreign: also accept bags this package did not write (placeholder metadata of world ``foreign``).

    Raises:
        BagError: no such folder, no closed segment, or a segment is unreadable (or foreign, unless ``foreign``).
    """
    folder = Path(path)
    complete, incomplete = _segment_folders(folder)
    segments = tuple(read_segment_info(p, foreign) for p in complete)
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
