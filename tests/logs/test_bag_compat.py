"""Bags other ROS 2 tools accept: Humble's metadata fields and types, and ``rosbags-convert`` round trips.

The metadata check encodes what rosbag2 on Humble (``rosbag2_storage`` metadata YAML decoding) reads: the fields
below with these YAML types, and ``offered_qos_profiles`` as a YAML *string* holding a list of QoS maps with integer
enums (version 9 writes a list instead, which Humble's decoder rejects with "bad conversion"). Keys Humble does not
know (``type_description_hash``, ``ros_distro``, ``custom_data``) are ignored by its decoder.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from ruamel.yaml import YAML

from logs import topics
from logs.messages import named_values_dict
from logs.reader import iter_messages, open_bag
from logs.recorder import BagRecorder, RecorderConfig
from tests.helpers import STAND_IN_URDF, feed, run_events, run_start

QOS_KEYS = {"history", "depth", "reliability", "durability", "deadline", "lifespan", "liveliness",
            "liveliness_lease_duration", "avoid_ros_namespace_conventions"}
TRANSIENT_LOCAL = 1
VOLATILE = 2


def _record(path: Path, storage: str = "mcap", version: int = 8, split_trials: int = 0) -> None:
    recorder = BagRecorder(path, RecorderConfig(storage=storage, bag_version=version, segment_trials=split_trials,
                                                segment_seconds=0.0))
    recorder.use_simulated_clock(STAND_IN_URDF)
    recorder.on_run_start(run_start("twin"))
    for event in run_events(2, trials=2, iterations_per_trial=3, frames_per_iteration=2):
        feed(recorder, event)
    recorder.on_run_end()


def _metadata(segment: Path) -> dict[str, Any]:
    document = YAML(typ="safe").load((segment / "metadata.yaml").read_text(encoding="utf-8"))
    info: dict[str, Any] = document["rosbag2_bagfile_information"]
    return info


def _is_int(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _check_duration(value: object, key: str) -> None:
    assert isinstance(value, dict) and set(value) == {key} and _is_int(value[key]), value


def _check_qos_list(profiles: object, yaml_ints: bool) -> list[dict[str, Any]]:
    assert isinstance(profiles, list) and profiles, profiles
    for qos in profiles:
        assert set(qos) == QOS_KEYS
        for key in ("history", "reliability", "durability", "liveliness"):
            assert _is_int(qos[key]) if yaml_ints else isinstance(qos[key], str), (key, qos[key])
        assert _is_int(qos["depth"]) and isinstance(qos["avoid_ros_namespace_conventions"], bool)
        for key in ("deadline", "lifespan", "liveliness_lease_duration"):
            assert set(qos[key]) == {"sec", "nsec"} and all(_is_int(v) for v in qos[key].values())
    return profiles


@pytest.mark.parametrize("split_trials", [0, 1])
@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_default_metadata_has_the_fields_and_types_humble_reads(tmp_path: Path, storage: str,
                                                                split_trials: int) -> None:
    _record(tmp_path / "bag", storage, split_trials=split_trials)
    segment = tmp_path / "bag"
    meta = _metadata(segment)
    assert meta["version"] == 8
    assert len(meta["relative_file_paths"]) == (2 if split_trials else 1)
    assert meta["storage_identifier"] == storage
    assert isinstance(meta["relative_file_paths"], list)
    assert all(isinstance(p, str) and (segment / p).is_file() for p in meta["relative_file_paths"])
    _check_duration(meta["duration"], "nanoseconds")
    _check_duration(meta["starting_time"], "nanoseconds_since_epoch")
    assert _is_int(meta["message_count"])
    assert isinstance(meta["compression_format"], str) and isinstance(meta["compression_mode"], str)
    assert meta["compression_mode"] == ""  # zstd chunk compression is inside the MCAP file, not rosbag2's
    files = meta["files"]
    assert isinstance(files, list) and len(files) == len(meta["relative_file_paths"])
    for entry in files:
        assert isinstance(entry["path"], str) and _is_int(entry["message_count"])
        _check_duration(entry["starting_time"], "nanoseconds_since_epoch")
        _check_duration(entry["duration"], "nanoseconds")
    total = 0
    durability = {}
    for item in meta["topics_with_message_count"]:
        topic = item["topic_metadata"]
        assert isinstance(topic["name"], str) and isinstance(topic["type"], str) and "/msg/" in topic["type"]
        assert topic["serialization_format"] == "cdr"
        assert isinstance(topic["offered_qos_profiles"], str), "Humble parses offered_qos_profiles from a string"
        [qos] = _check_qos_list(YAML(typ="safe").load(topic["offered_qos_profiles"]), yaml_ints=True)
        durability[topic["name"]] = (qos["durability"], qos["depth"])
        assert _is_int(item["message_count"])
        total += item["message_count"]
    assert total == meta["message_count"]
    assert all(isinstance(k, str) and isinstance(v, str) for k, v in meta["custom_data"].items())
    for latched in (topics.ROBOT_DESCRIPTION, topics.TF_STATIC, topics.RUN_METADATA):
        assert durability[latched] == (TRANSIENT_LOCAL, 1), latched
    assert durability[topics.TF][0] == VOLATILE


def test_mcap_channels_offer_the_same_qos_string(tmp_path: Path) -> None:
    from mcap.reader import make_reader

    _record(tmp_path / "bag")
    segment = tmp_path / "bag"
    by_topic = {t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"]
                for t in _metadata(segment)["topics_with_message_count"]}
    [mcap_file] = segment.glob("*.mcap")
    with mcap_file.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    for channel in summary.channels.values():
        assert channel.metadata["offered_qos_profiles"] == by_topic[channel.topic]


def test_version_9_on_request_writes_the_qos_as_a_list(tmp_path: Path) -> None:
    _record(tmp_path / "bag", version=9)
    meta = _metadata(tmp_path / "bag")
    assert meta["version"] == 9
    for item in meta["topics_with_message_count"]:
        _check_qos_list(item["topic_metadata"]["offered_qos_profiles"], yaml_ints=False)
    assert open_bag(tmp_path / "bag").message_count == meta["message_count"]


def _convert(src: Path, dst: Path) -> None:
    convert = Path(sys.executable).with_name("rosbags-convert")
    done = subprocess.run([str(convert), "--src", str(src), "--dst", str(dst)], capture_output=True, text=True,
                          check=False)
    assert done.returncode == 0, done.stderr


def _content(path: Path) -> tuple[dict[str, Any], list[tuple[str, int, str]]]:
    info = open_bag(path)
    listing = []
    for message in iter_messages(info):
        msg = message.msg
        if message.topic in (topics.GOAL_ACTIVATIONS, topics.NODE_COUNTS):
            text = repr(sorted(named_values_dict(msg).items()))
        elif message.topic == topics.TF:
            text = repr([(t.child_frame_id, t.transform.translation.x) for t in msg.transforms])
        elif message.topic in (topics.ROSOUT,):
            text = msg.msg
        else:
            text = type(msg).__name__
        listing.append((message.topic, message.stamp_ns, text))
    return info.metadata.__dict__, listing


def test_rosbags_convert_to_ros1_and_back_and_to_sqlite3_keeps_messages_and_run_metadata(tmp_path: Path) -> None:
    _record(tmp_path / "bag")
    segment = tmp_path / "bag"
    original_meta, original = _content(segment)
    _convert(segment, tmp_path / "run.bag")
    _convert(tmp_path / "run.bag", tmp_path / "back")
    _convert(segment, tmp_path / "sqlite")
    sqlite_yaml = _metadata(tmp_path / "sqlite")
    assert not (sqlite_yaml.get("custom_data") or {}).get("emdb.format"), "expected the conversion to drop it"
    for converted in (tmp_path / "back", tmp_path / "sqlite"):
        meta, listing = _content(converted)
        assert meta == original_meta  # from /emdb/run_metadata, since custom_data did not survive
        assert sorted(listing) == sorted(original)


def test_run_metadata_is_an_mcap_metadata_record_the_mcap_reader_finds(tmp_path: Path) -> None:
    from mcap.reader import make_reader

    from logs.reader import read_segment_info

    _record(tmp_path / "bag")
    segment = tmp_path / "bag"
    [mcap_file] = segment.glob("*.mcap")
    with mcap_file.open("rb") as stream:
        reader = make_reader(stream)
        records = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.statistics.metadata_count == len(records) == 2  # rosbags' own and the run's
        messages = sum(1 for _ in reader.iter_messages())
    assert records["emdb.run"] == _metadata(segment)["custom_data"]
    assert messages == open_bag(tmp_path / "bag").message_count
    # with custom_data gone from metadata.yaml, the record is where the reader finds the run metadata
    yaml_path = segment / "metadata.yaml"
    text = yaml_path.read_text(encoding="utf-8").replace("emdb.format", "other.format")
    yaml_path.write_text(text, encoding="utf-8")
    assert read_segment_info(segment).metadata.seed == 7
