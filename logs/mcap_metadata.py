"""Adds a Metadata record to a closed MCAP file (rosbags writes only its own ``rosbag2`` one).

The record goes at the end of the data section (before DataEnd), and the summary is rewritten with a MetadataIndex
for it, the statistics' metadata count raised by one and the summary offsets recomputed; chunks and their indexes do
not move. Foxglove lists the record under the file's metadata, and the ``mcap`` readers find it through the index.
The file's CRCs of the summary and data end are written as 0 ("not computed"), as rosbags does.
"""

from __future__ import annotations

import struct
from pathlib import Path
from typing import Final

from logs.bagmeta import BagError

MAGIC: Final[bytes] = b"\x89MCAP0\r\n"
_FOOTER: Final[int] = 0x02
_METADATA: Final[int] = 0x0C
_METADATA_INDEX: Final[int] = 0x0D
_SUMMARY_OFFSET: Final[int] = 0x0E
_DATA_END: Final[int] = 0x0F
_STATISTICS: Final[int] = 0x0B
_FOOTER_BYTES: Final[int] = 1 + 8 + 20
_DATA_END_BYTES: Final[int] = 1 + 8 + 4
_METADATA_COUNT_AT: Final[int] = 8 + 2 + 4 + 4


def _string(text: str) -> bytes:
    raw = text.encode("utf-8")
    return struct.pack("<I", len(raw)) + raw


def _record(opcode: int, content: bytes) -> bytes:
    return struct.pack("<BQ", opcode, len(content)) + content


def _records(blob: bytes) -> list[tuple[int, bytes]]:
    out, at = [], 0
    while at < len(blob):
        opcode, length = struct.unpack_from("<BQ", blob, at)
        out.append((opcode, blob[at + 9:at + 9 + length]))
        at += 9 + length
    return out


def add_metadata(path: Path, name: str, values: dict[str, str]) -> None:
    """Appends a Metadata record ``name`` holding ``values`` to the closed MCAP file at ``path``.

    Raises:
        BagError: the file does not end with an MCAP footer, or its data section does not end with DataEnd.
    """
    blob = path.read_bytes()
    if not blob.endswith(MAGIC) or len(blob) < 2 * len(MAGIC) + _FOOTER_BYTES:
        raise BagError(f"{path}: not a closed MCAP file (no trailing magic)")
    footer_at = len(blob) - len(MAGIC) - _FOOTER_BYTES
    opcode, length = struct.unpack_from("<BQ", blob, footer_at)
    if opcode != _FOOTER or length != 20:
        raise BagError(f"{path}: not a closed MCAP file (no footer)")
    summary_start, summary_offset_start, _ = struct.unpack_from("<QQI", blob, footer_at + 9)
    data_end_at = summary_start - _DATA_END_BYTES
    if summary_start == 0 or blob[data_end_at] != _DATA_END:
        raise BagError(f"{path}: the MCAP data section does not end with DataEnd")
    summary = _records(blob[summary_start:summary_offset_start])
    entries = b"".join(_string(k) + _string(v) for k, v in values.items())
    metadata = _record(_METADATA, _string(name) + struct.pack("<I", len(entries)) + entries)
    out = bytearray(blob[:data_end_at])
    metadata_at = len(out)
    out += metadata
    out += _record(_DATA_END, struct.pack("<I", 0))
    new_summary: list[tuple[int, bytes]] = []
    for opcode, content in summary:
        if opcode == _STATISTICS:
            count = struct.unpack_from("<I", content, _METADATA_COUNT_AT)[0]
            content = content[:_METADATA_COUNT_AT] + struct.pack("<I", count + 1) + content[_METADATA_COUNT_AT + 4:]
        new_summary.append((opcode, content))
    index = (_METADATA_INDEX, struct.pack("<QQ", metadata_at, len(metadata)) + _string(name))
    last_index = max((i for i, (op, _) in enumerate(new_summary) if op == _METADATA_INDEX), default=None)
    if last_index is None:
        new_summary.append(index)
    else:
        new_summary.insert(last_index + 1, index)
    new_summary_start = len(out)
    groups: dict[int, list[int]] = {}
    for opcode, content in new_summary:
        start = len(out)
        out += _record(opcode, content)
        group = groups.setdefault(opcode, [start, 0])
        group[1] = len(out) - group[0]
    new_offset_start = len(out)
    for opcode, (start, size) in groups.items():
        out += _record(_SUMMARY_OFFSET, struct.pack("<BQQ", opcode, start, size))
    out += _record(_FOOTER, struct.pack("<QQI", new_summary_start, new_offset_start, 0))
    out += MAGIC
    temp = path.with_suffix(path.suffix + ".tmp")
    temp.write_bytes(bytes(out))
    temp.replace(path)


def read_metadata(path: Path, name: str) -> dict[str, str] | None:
    """Returns the map of the first Metadata record called ``name`` in a closed MCAP file (None when it has none).

    Raises:
        BagError: the file is not a closed MCAP file.
    """
    blob = path.read_bytes()
    if not blob.endswith(MAGIC) or len(blob) < 2 * len(MAGIC) + _FOOTER_BYTES:
        raise BagError(f"{path}: not a closed MCAP file (no trailing magic)")
    footer_at = len(blob) - len(MAGIC) - _FOOTER_BYTES
    summary_start, summary_offset_start, _ = struct.unpack_from("<QQI", blob, footer_at + 9)
    for opcode, content in _records(blob[summary_start:summary_offset_start]):
        if opcode != _METADATA_INDEX:
            continue
        offset, _length = struct.unpack_from("<QQ", content, 0)
        (size,) = struct.unpack_from("<I", content, 16)
        if content[20:20 + size].decode("utf-8") != name:
            continue
        _, record = _records(blob[offset:offset + _length])[0]
        (name_size,) = struct.unpack_from("<I", record, 0)
        at = 4 + name_size + 4
        values = {}
        while at < len(record):
            (key_size,) = struct.unpack_from("<I", record, at)
            key = record[at + 4:at + 4 + key_size].decode("utf-8")
            at += 4 + key_size
            (value_size,) = struct.unpack_from("<I", record, at)
            values[key] = record[at + 4:at + 4 + value_size].decode("utf-8")
            at += 4 + value_size
        return values
    return None
