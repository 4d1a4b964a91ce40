"""Unreadable, truncated and foreign bags raise BagError naming the file and the problem."""

from __future__ import annotations

from pathlib import Path

import pytest
from rosbags.rosbag2 import StoragePlugin, Writer

from logs.bagmeta import BagError
from logs.reader import open_bag, verify_bag
from logs.recorder import BagRecorder, RecorderConfig
from logs.types import bag_typestore
from tests.helpers import STAND_IN_URDF, feed, run_events, run_start


def _record(path: Path, storage: str) -> Path:
    recorder = BagRecorder(path, RecorderConfig(storage=storage, segment_trials=0, segment_seconds=0.0))
    recorder.use_simulated_clock(STAND_IN_URDF)
    recorder.on_run_start(run_start("twin"))
    for event in run_events(4, trials=6, iterations_per_trial=5, frames_per_iteration=5):
        feed(recorder, event)
    recorder.on_run_end()
    [storage_file] = path.glob("bag_0.*")
    return storage_file


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
@pytest.mark.parametrize("fraction", [0.3, 0.97])
def test_truncated_storage_file_is_named_in_the_error(tmp_path: Path, storage: str, fraction: float) -> None:
    storage_file = _record(tmp_path / "bag", storage)
    data = storage_file.read_bytes()
    storage_file.write_bytes(data[: int(len(data) * fraction)])
    with pytest.raises(BagError, match=str(storage_file).replace(".", r"\.")) as caught:
        verify_bag(tmp_path / "bag")
    assert "truncated" in str(caught.value) or "magic" in str(caught.value) or "malformed" in str(caught.value)


def test_corrupt_mcap_chunk_is_an_error(tmp_path: Path) -> None:
    storage_file = _record(tmp_path / "bag", "mcap")
    data = bytearray(storage_file.read_bytes())
    middle = len(data) // 2
    data[middle:middle + 64] = bytes(64)
    storage_file.write_bytes(bytes(data))
    with pytest.raises(BagError, match="bag_0.mcap"):
        verify_bag(tmp_path / "bag")


def test_foreign_bag_without_emdb_metadata_is_rejected(tmp_path: Path) -> None:
    store = bag_typestore()
    with Writer(tmp_path / "foreign", version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection("/chatter", "std_msgs/msg/String", typestore=store)
        writer.write(conn, 1, store.serialize_cdr(store.types["std_msgs/msg/String"](data="hi"),
                                                  "std_msgs/msg/String"))
    with pytest.raises(BagError, match=r"foreign/foreign.mcap: not an e-MDB bag"):
        open_bag(tmp_path / "foreign")


def test_missing_path_plain_file_and_empty_folder(tmp_path: Path) -> None:
    with pytest.raises(BagError, match="no such bag folder"):
        open_bag(tmp_path / "nothing")
    (tmp_path / "file.mcap").write_bytes(b"not a bag")
    with pytest.raises(BagError, match="file.mcap: cannot open the bag"):
        open_bag(tmp_path / "file.mcap")
    (tmp_path / "file.txt").write_text("x")
    with pytest.raises(BagError, match="file.txt: not a bag folder nor a storage file"):
        open_bag(tmp_path / "file.txt")
    (tmp_path / "empty").mkdir()
    with pytest.raises(BagError, match="empty: no readable bag file"):
        open_bag(tmp_path / "empty")


def test_garbage_metadata_and_missing_storage(tmp_path: Path) -> None:
    storage_file = _record(tmp_path / "bag", "mcap")
    storage_file.unlink()
    with pytest.raises(BagError, match="bag_0.mcap: listed in .*metadata.yaml but missing"):
        open_bag(tmp_path / "bag")
    (tmp_path / "bag" / "metadata.yaml").write_text(": : not yaml [")
    with pytest.raises(BagError, match="metadata.yaml"):
        open_bag(tmp_path / "bag")


def test_only_unclosed_files_is_an_error_naming_them(tmp_path: Path) -> None:
    (tmp_path / "bag" / "bag_0").mkdir(parents=True)  # the staging folder of the open first file
    (tmp_path / "bag" / "bag_0" / "bag_0.mcap").write_bytes(b"\x89MCAP0\r\n")
    with pytest.raises(BagError, match="bag_0 were never closed"):
        open_bag(tmp_path / "bag")
    (tmp_path / "old" / "segment_0000").mkdir(parents=True)  # the older layout
    with pytest.raises(BagError, match="segment_0000 were never closed"):
        open_bag(tmp_path / "old")
