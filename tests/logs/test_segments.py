"""Splitting a bag into files, kill safety, signal handling and close semantics of the recorder."""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import pytest

from logs import topics
from logs.bagmeta import BagError
from logs.errors import LogsConfigError, LogsError
from logs.reader import iter_messages, open_bag, verify_bag
from logs.recorder import BagRecorder, RecorderConfig
from tests.helpers import STAND_IN_URDF, feed, run_events, run_start

SCRIPT = Path(__file__).with_name("record_script.py")


def _record(path: Path, config: RecorderConfig, trials: int = 5, frames: int = 0) -> None:
    recorder = BagRecorder(path, config)
    if frames:
        recorder.use_simulated_clock(STAND_IN_URDF)
    recorder.on_run_start(run_start("twin" if frames else "discrete"))
    for event in run_events(2, trials=trials, iterations_per_trial=4, frames_per_iteration=frames):
        feed(recorder, event)
    recorder.on_run_end()


def test_splits_every_n_trials_into_files_of_one_bag_each_readable_alone(tmp_path: Path) -> None:
    from rosbags.rosbag2 import Reader

    _record(tmp_path / "bag", RecorderConfig(segment_trials=2, segment_seconds=0.0), trials=5)
    assert sorted(p.name for p in (tmp_path / "bag").iterdir()) == [
        "bag_0.mcap", "bag_1.mcap", "bag_2.mcap", "metadata.yaml"]
    info = open_bag(tmp_path / "bag")
    assert [s.path.name for s in info.segments] == ["bag_0.mcap", "bag_1.mcap", "bag_2.mcap"]
    trial_ends = []
    for index, segment in enumerate(info.segments):
        alone = verify_bag(segment.path)
        assert alone.metadata.seed == 7 and alone.metadata.segment == index
        trial_ends.append([m.msg.trial for m in iter_messages(segment.path, [topics.TRIAL_END_TOPIC])])
    assert trial_ends == [[1, 2], [3, 4], [5]]
    assert info.topics[topics.POLICY_TOPIC].count == 20
    with Reader(tmp_path / "bag") as whole:  # rosbags' own reader plays the files straight through
        stamps = [stamp for _, stamp, _ in whole.messages()]
        assert whole.message_count == len(stamps) == info.message_count
    assert stamps == sorted(stamps)
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    decoded = 0
    for segment in info.segments:
        with segment.path.open("rb") as stream:
            decoded += sum(1 for _ in make_reader(stream, decoder_factories=[DecoderFactory()])
                           .iter_decoded_messages())
    assert decoded == info.message_count


def test_splits_by_bag_time_and_repeats_robot_description(tmp_path: Path) -> None:
    # 4 frames of 0.1 s per iteration, 4 iterations per trial: 1.6 s per trial; rotate every 1 s of bag time
    _record(tmp_path / "bag", RecorderConfig(segment_trials=0, segment_seconds=1.0), trials=2, frames=4)
    info = verify_bag(tmp_path / "bag")
    assert len(info.segments) >= 3
    for segment in info.segments:
        assert segment.topics[topics.ROBOT_DESCRIPTION].count == 1
        assert segment.end_ns - segment.start_ns <= 1.0e9 + 1
    assert info.topics[topics.JOINT_STATES].count == 2 * 4 * 4


def test_close_is_idempotent_and_later_events_are_ignored(tmp_path: Path) -> None:
    recorder = BagRecorder(tmp_path / "bag", RecorderConfig(segment_trials=0))
    recorder.on_run_start(run_start())
    events = list(run_events(1, trials=1, iterations_per_trial=3))
    for event in events:
        feed(recorder, event)
    recorder.close()
    recorder.on_run_end()
    recorder.close()
    feed(recorder, events[0])
    assert recorder.closed and len(recorder.closed_segments) == 1
    assert open_bag(tmp_path / "bag").topics[topics.POLICY_TOPIC].count == 3


def test_close_requested_mid_write_runs_after_the_write(tmp_path: Path) -> None:
    recorder = BagRecorder(tmp_path / "bag", RecorderConfig(segment_trials=0))
    recorder.on_run_start(run_start())
    events = list(run_events(1, trials=1, iterations_per_trial=2))
    feed(recorder, events[0])
    with recorder._writing():  # what a signal handler calling on_run_end in the middle of a write sees
        recorder.on_run_end()
        assert not recorder.closed
    assert recorder.closed
    assert open_bag(tmp_path / "bag").topics[topics.POLICY_TOPIC].count == 1


def test_refuses_to_overwrite_and_validates_its_config(tmp_path: Path) -> None:
    (tmp_path / "bag").mkdir()
    (tmp_path / "bag" / "something").write_text("x")
    with pytest.raises(BagError, match="not overwriting"):
        BagRecorder(tmp_path / "bag")
    with pytest.raises(LogsConfigError, match="bag.storage='hdf5'"):
        RecorderConfig(storage="hdf5")
    with pytest.raises(LogsConfigError, match="bag.segment_trials=-1"):
        RecorderConfig(segment_trials=-1)
    with pytest.raises(LogsConfigError, match="bag.joint_rate_hz=0"):
        RecorderConfig(joint_rate_hz=0)
    assert issubclass(BagError, LogsError)


def _start(bag: Path, *flags: str) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, str(SCRIPT), str(bag), *flags], stdout=subprocess.PIPE, text=True)


def _wait_for(process: subprocess.Popen[str], line: str) -> None:
    assert process.stdout is not None
    for got in process.stdout:
        if got.strip() == line:
            return
    raise AssertionError(f"the recording process ended before printing {line!r}")


def test_sigkill_leaves_a_bag_whose_metadata_lists_every_closed_file(tmp_path: Path) -> None:
    from logs.bagfolder import read_info

    process = _start(tmp_path / "bag")
    try:
        _wait_for(process, "writing 3")
        process.send_signal(signal.SIGKILL)
    finally:
        process.wait(timeout=30)
    listed = read_info(tmp_path / "bag")
    assert listed["relative_file_paths"] == ["bag_0.mcap", "bag_1.mcap", "bag_2.mcap"]
    assert [f["path"] for f in listed["files"]] == listed["relative_file_paths"]
    info = verify_bag(tmp_path / "bag")
    assert len(info.segments) == 3
    assert [f["message_count"] for f in listed["files"]] == [s.message_count for s in info.segments]
    assert [p.name for p in info.incomplete] == ["bag_3"]  # the staging folder of the open file
    trials = [m.msg.trial for m in iter_messages(info, [topics.TRIAL_END_TOPIC])]
    assert trials == list(range(1, len(info.segments) + 1))
    for segment in info.segments:
        assert verify_bag(segment.path).topics[topics.POLICY_TOPIC].count == 5


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_sigterm_and_sigint_close_the_current_file(tmp_path: Path, signum: int) -> None:
    process = _start(tmp_path / "bag", "--handle-signals")
    try:
        _wait_for(process, "writing 2")
        process.send_signal(signum)
        _wait_for(process, "stopped")
    finally:
        assert process.wait(timeout=30) == 0
    info = verify_bag(tmp_path / "bag")
    assert info.incomplete == ()
    assert len(info.segments) == 3  # the two closed ones plus the one open at the signal
    assert info.segments[2].topics[topics.JOINT_STATES].count >= 1
    assert info.topics[topics.JOINT_STATES].count == info.topics[topics.TF].count


def test_frames_before_run_start_are_kept_and_written_first(tmp_path: Path) -> None:
    import numpy as np

    from tests.helpers import frame

    rng = np.random.default_rng(0)
    recorder = BagRecorder(tmp_path / "bag")
    recorder.use_simulated_clock(STAND_IN_URDF)
    early = [frame(rng, 0.1 * k) for k in range(1, 4)]  # the world's first reset runs before on_run_start
    for f in early:
        recorder.on_frame(f)
    recorder.on_run_start(run_start("twin"))
    recorder.on_frame(frame(rng, 0.5))
    recorder.on_run_end()
    stamps = [m.stamp_ns for m in iter_messages(tmp_path / "bag", [topics.JOINT_STATES])]
    assert stamps == [round(f.time_s * 1e9) for f in early] + [500_000_000]


def test_the_older_layout_of_segment_folders_still_reads(tmp_path: Path) -> None:
    import shutil

    for index in range(2):  # each segment_NNNN/ of that layout was a complete single-file bag
        _record(tmp_path / f"part{index}", RecorderConfig(segment_trials=0, segment_seconds=0.0), trials=2)
        shutil.copytree(tmp_path / f"part{index}", tmp_path / "old" / f"segment_000{index}")
    (tmp_path / "old" / "segment_0002").mkdir()  # the one a killed process left open
    info = verify_bag(tmp_path / "old")
    assert [s.path.name for s in info.segments] == ["segment_0000", "segment_0001"]
    assert [p.name for p in info.incomplete] == ["segment_0002"]
    assert info.topics[topics.TRIAL_END_TOPIC].count == 4
