"""The layout of a split rosbag2 bag: its files' names and the root ``metadata.yaml`` listing every closed file.

A bag at ``PATH`` is split the way rosbag2 splits one: ``PATH/<name>_0.mcap``, ``PATH/<name>_1.mcap``, ... (``<name>``
is the folder's own name) and one ``PATH/metadata.yaml`` whose ``relative_file_paths`` and ``files`` list each file
with its start, duration and message count, and whose ``topics_with_message_count`` sums the files' counts. That is
what ``ros2 bag info``/``ros2 bag play`` (Humble: ``rosbag2_storage/metadata_io.cpp`` reads exactly these keys and
ignores the others) and rosbags' reader take.

The open file is written by rosbags into a staging folder ``PATH/<name>_<i>/`` (its storage file already bears the
final name); when it closes, the storage file moves to ``PATH/`` and ``metadata.yaml`` is rewritten atomically
(written beside, then renamed over), so after a SIGKILL every closed file is listed and the metadata is never half
written. A staging folder left behind is the open file of a killed process.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Mapping, Sequence
from io import StringIO
from pathlib import Path
from typing import Any, Final

from ruamel.yaml import YAML
from ruamel.yaml.error import YAMLError

from logs.bagmeta import BagError

METADATA_FILE: Final[str] = "metadata.yaml"
#: Top-level key of a rosbag2 ``metadata.yaml``.
INFO_KEY: Final[str] = "rosbag2_bagfile_information"
#: Storage file suffixes of the two storage plugins.
STORAGE_SUFFIXES: Final[frozenset[str]] = frozenset({".mcap", ".db3"})


def file_stem(bag: Path, index: int) -> str:
    """Returns the name (without suffix) of file ``index`` of the bag at ``bag``: ``<bag name>_<index>``."""
    return f"{bag.name}_{index}"


def read_info(folder: Path) -> dict[str, Any]:
    """Returns the ``rosbag2_bagfile_information`` map of ``folder/metadata.yaml``.

    Raises:
        BagError: the file is missing, not YAML, or not a rosbag2 metadata file (names the file).
    """
    path = folder / METADATA_FILE
    try:
        document = YAML(typ="safe").load(path.read_text(encoding="utf-8"))
        info = document[INFO_KEY]
    except (OSError, YAMLError, KeyError, TypeError) as err:
        raise BagError(f"{path}: not a rosbag2 metadata file: {type(err).__name__}: {err}") from err
    if not isinstance(info, dict):
        raise BagError(f"{path}: {INFO_KEY} is not a map")
    return info


def merge_infos(files: Sequence[Mapping[str, Any]], custom_data: Mapping[str, str] | None) -> dict[str, Any]:
    """Returns the metadata of one bag made of the single-file bags ``files`` (in order), as rosbag2 lists a split
    bag: every file's path and ``files`` entry, the summed counts per topic (each topic's metadata from the first
    file holding it), the bag's start and duration over all files, and ``custom_data``.

    Raises:
        BagError: ``files`` is empty.
    """
    if not files:
        raise BagError("a bag needs at least one closed file")
    first = files[0]
    topics: dict[str, dict[str, Any]] = {}
    for info in files:
        for entry in info["topics_with_message_count"]:
            name = entry["topic_metadata"]["name"]
            prior = topics.get(name)
            if prior is None:
                topics[name] = {"topic_metadata": dict(entry["topic_metadata"]),
                                "message_count": int(entry["message_count"])}
            else:
                prior["message_count"] += int(entry["message_count"])
    counted = [info for info in files if int(info["message_count"])]
    start = min((int(i["starting_time"]["nanoseconds_since_epoch"]) for i in counted), default=0)
    end = max((int(i["starting_time"]["nanoseconds_since_epoch"]) + int(i["duration"]["nanoseconds"])
               for i in counted), default=0)
    return {
        "version": first["version"],
        "storage_identifier": first["storage_identifier"],
        "relative_file_paths": [path for info in files for path in info["relative_file_paths"]],
        "duration": {"nanoseconds": end - start},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": sum(int(info["message_count"]) for info in files),
        "topics_with_message_count": list(topics.values()),
        "compression_format": first.get("compression_format", ""),
        "compression_mode": first.get("compression_mode", ""),
        "files": [dict(entry) for info in files for entry in info["files"]],
        "custom_data": dict(custom_data) if custom_data else None,
        "ros_distro": first.get("ros_distro", "rosbags"),
    }


def write_info(folder: Path, info: Mapping[str, Any]) -> None:
    """Writes ``folder/metadata.yaml`` atomically: the text goes to a temporary file that is synced and renamed over
    the old one, so a reader (or a process killed meanwhile) sees either the old or the new file whole."""
    yaml = YAML(typ="safe")
    yaml.default_flow_style = False
    text = StringIO()
    yaml.dump({INFO_KEY: dict(info)}, text)
    target = folder / METADATA_FILE
    temp = folder / f".{METADATA_FILE}.tmp"
    with temp.open("w", encoding="utf-8") as stream:
        stream.write(text.getvalue())
        stream.flush()
        os.fsync(stream.fileno())
    temp.replace(target)


def publish_file(staging: Path, bag: Path) -> dict[str, Any]:
    """Moves the storage file of the closed single-file bag ``staging`` into ``bag`` and removes ``staging``;
    returns the staging bag's metadata (its paths already name the moved file).

    Raises:
        BagError: ``staging`` holds no single storage file, or the move fails.
    """
    info = read_info(staging)
    names = list(info["relative_file_paths"])
    if len(names) != 1 or not (staging / names[0]).is_file():
        raise BagError(f"{staging}: expected one storage file, its metadata lists {names}")
    try:
        (staging / names[0]).replace(bag / names[0])
        shutil.rmtree(staging)
    except OSError as err:
        raise BagError(f"{staging}: cannot move {names[0]} into {bag}: {err}") from err
    return info
