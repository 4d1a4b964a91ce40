"""Round trip: every message type written by the recorder reads back equal, on MCAP and sqlite3."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from architecture.events import IterationRecord, MemoryEvent, TrialRecord
from logs import topics
from logs.bagmeta import CLOCK_SIMULATED, CLOCK_SYNTHETIC
from logs.messages import named_values_dict
from logs.reader import iter_messages, open_bag, verify_bag
from logs.recorder import STATIC_FIXTURES, BagRecorder, RecorderConfig
from tests.helpers import Event, Frame, feed, run_events, run_start

ROBOT_URDF = "<robot name='stand_in'><link name='base_link'/></robot>"


def _record(path: Path, storage: str, twin: bool, seed: int = 3) -> list[Event]:
    recorder = BagRecorder(path, RecorderConfig(storage=storage, segment_trials=0, segment_seconds=0.0))
    if twin:
        recorder.use_simulated_clock(ROBOT_URDF)
    recorder.on_run_start(run_start("twin" if twin else "discrete"))
    events: list[Event] = list(run_events(seed, trials=3, iterations_per_trial=4,
                                          frames_per_iteration=3 if twin else 0))
    for event in events:
        feed(recorder, event)
    recorder.on_run_end()
    return events


def _by_topic(path: Path) -> dict[str, list[Any]]:
    grouped: dict[str, list[Any]] = {}
    for message in iter_messages(path):
        grouped.setdefault(message.topic, []).append(message)
    return grouped


def _check_cognitive(events: Sequence[object], grouped: dict[str, list[Any]]) -> None:
    iterations = [e for e in events if isinstance(e, IterationRecord)]
    assert [m.msg.iteration for m in grouped[topics.POLICY_TOPIC]] == [r.iteration for r in iterations]
    for record, percept, policy in zip(iterations, grouped[topics.PERCEPT_TOPIC], grouped[topics.POLICY_TOPIC],
                                       strict=True):
        assert percept.msg.trial == record.trial
        assert list(percept.msg.field_names) == [f"field_{i}" for i in range(10)]
        np.testing.assert_array_equal(percept.msg.before, record.percept_before)
        np.testing.assert_array_equal(percept.msg.after, record.percept_after)
        assert (policy.msg.policy, policy.msg.success, policy.msg.stage, policy.msg.iteration_in_trial) == (
            record.policy, record.success, record.stage, record.iteration_in_trial)
    for topic, attribute in ((topics.REWARD_SENSORS, "sensors"), (topics.REWARDS, "rewards"),
                             (topics.GOAL_ACTIVATIONS, "goal_activations"),
                             (topics.DRIVE_ACTIVATIONS, "drive_activations"),
                             (topics.POLICY_ACTIVATIONS, "policy_activations"),
                             (topics.NODE_COUNTS, "node_counts")):
        got = [named_values_dict(m.msg) for m in grouped[topic]]
        assert got == [{k: float(v) for k, v in getattr(r, attribute).items()} for r in iterations], topic
    memory = [e for e in events if isinstance(e, MemoryEvent)]
    assert [(m.msg.iteration, m.msg.kind, m.msg.node, m.msg.node_type, m.msg.target, m.msg.origin,
             m.msg.confidence) for m in grouped[topics.MEMORY_EVENTS]] == [
        (e.iteration, e.kind, e.node, e.node_type, e.target, e.origin, e.confidence) for e in memory]
    trials = [e for e in events if isinstance(e, TrialRecord)]
    assert [(m.msg.iteration, m.msg.trial, m.msg.iterations, m.msg.finished)
            for m in grouped[topics.TRIAL_END_TOPIC]] == [
        (t.iteration, t.trial, t.iterations, t.finished) for t in trials]


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_discrete_run_round_trips_cognitive_topics_only(tmp_path: Path, storage: str) -> None:
    events = _record(tmp_path / "bag", storage, twin=False)
    info = verify_bag(tmp_path / "bag")
    assert set(info.topics) == set(topics.COGNITIVE_TOPICS)
    grouped = _by_topic(tmp_path / "bag")
    _check_cognitive(events, grouped)
    # synthetic clock: iteration k is stamped k seconds
    assert [m.stamp_ns for m in grouped[topics.POLICY_TOPIC]] == [k * 10**9 for k in range(1, 13)]
    meta = info.metadata
    assert (meta.condition, meta.seed, meta.world, meta.clock) == ("synthetic", 7, "discrete", CLOCK_SYNTHETIC)
    assert meta.config == {"trials": 3, "nested": {"x": [1.5, 2.5]}}
    assert info.duration_s == pytest.approx(11.0)
    suffix = ".mcap" if storage == "mcap" else ".db3"
    assert [p.suffix for p in info.segments[0].storage] == [suffix]


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_twin_run_round_trips_scene_topics(tmp_path: Path, storage: str) -> None:
    events = _record(tmp_path / "bag", storage, twin=True)
    info = open_bag(tmp_path / "bag")
    # no scene model, no robot model and no camera in this stand-in run
    assert set(info.topics) == set(topics.ALL_TOPICS) - set(topics.CAMERA_TOPICS) - {
        topics.SCENE_MARKERS, topics.SCENE_ENTITIES, topics.ROBOT_MODEL}
    assert info.metadata.clock == CLOCK_SIMULATED
    grouped = _by_topic(tmp_path / "bag")
    _check_cognitive(events, grouped)
    assert [m.msg.data for m in grouped[topics.ROBOT_DESCRIPTION]] == [ROBOT_URDF]
    frames = [e for e in events if isinstance(e, Frame)]
    assert len(grouped[topics.JOINT_STATES]) == len(frames) == len(grouped[topics.TF])
    for frame, joints, tf in zip(frames, grouped[topics.JOINT_STATES], grouped[topics.TF], strict=True):
        assert joints.stamp_ns == tf.stamp_ns == round(frame.time_s * 1e9)
        assert list(joints.msg.name) == list(frame.joint_names)
        np.testing.assert_array_equal(joints.msg.position, frame.joint_positions)
        # the root of the (one-link) robot, then every body that is neither a link nor a fixed fixture
        assert [t.child_frame_id for t in tf.msg.transforms] == [
            name for name in frame.poses if name not in STATIC_FIXTURES]
        for transform in tf.msg.transforms:
            position, quat = frame.poses[transform.child_frame_id]
            assert transform.header.frame_id == "world"
            got = transform.transform
            np.testing.assert_array_equal([got.translation.x, got.translation.y, got.translation.z], position)
            np.testing.assert_array_equal([got.rotation.x, got.rotation.y, got.rotation.z, got.rotation.w], quat)
    [static] = grouped[topics.TF_STATIC]
    first = frames[0]
    assert [t.child_frame_id for t in static.msg.transforms] == [n for n in first.poses if n in STATIC_FIXTURES]
    for transform in static.msg.transforms:
        got = transform.transform.translation
        np.testing.assert_array_equal([got.x, got.y, got.z], first.poses[transform.child_frame_id][0])
    assert [m.msg.clock.sec * 10**9 + m.msg.clock.nanosec for m in grouped[topics.CLOCK_TOPIC]] == [
        round(f.time_s * 1e9) for f in frames]
    # cognitive messages carry the simulated time of the last frame before them
    policy_stamps = [m.stamp_ns for m in grouped[topics.POLICY_TOPIC]]
    assert policy_stamps == [round(frames[3 * k + 2].time_s * 1e9) for k in range(12)]


def test_mcap_decodes_with_the_independent_mcap_ros2_reader(tmp_path: Path) -> None:
    events = _record(tmp_path / "bag", "mcap", twin=True)
    [mcap_file] = (tmp_path / "bag").glob("*.mcap")
    counts: dict[str, int] = {}
    with mcap_file.open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None
        assert {chunk.compression for chunk in summary.chunk_indexes} == {"zstd"}
        policies = []
        for _schema, channel, _message, decoded in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == topics.POLICY_TOPIC:
                policies.append((decoded.iteration, decoded.policy, decoded.success))
            if channel.topic == topics.PERCEPT_TOPIC and decoded.iteration == 1:
                first = next(e for e in events if isinstance(e, IterationRecord))
                np.testing.assert_array_equal(decoded.after, first.percept_after)
    assert counts == {name: info.count for name, info in open_bag(tmp_path / "bag").topics.items()}
    assert policies == [(e.iteration, e.policy, e.success) for e in events if isinstance(e, IterationRecord)]


def test_recording_leaves_the_records_untouched(tmp_path: Path) -> None:
    events = list(run_events(5, trials=2, iterations_per_trial=3, frames_per_iteration=2))
    copies = [(e.percept_before.copy(), e.percept_after.copy()) for e in events if isinstance(e, IterationRecord)]
    recorder = BagRecorder(tmp_path / "bag")
    recorder.use_simulated_clock(ROBOT_URDF)
    recorder.on_run_start(run_start("twin"))
    for event in events:
        feed(recorder, event)
    recorder.on_run_end()
    after = [(e.percept_before, e.percept_after) for e in events if isinstance(e, IterationRecord)]
    for (b0, a0), (b1, a1) in zip(copies, after, strict=True):
        np.testing.assert_array_equal(b0, b1)
        np.testing.assert_array_equal(a0, a1)
