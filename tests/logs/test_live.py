"""The live view: a Foxglove WebSocket client subscribes and receives /joint_states and /tf while a run goes on."""

from __future__ import annotations

import json
import re
import struct
import subprocess
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import pytest
from websockets.sync.client import ClientConnection, connect

from logs import topics
from logs.errors import LogsConfigError
from logs.live import LEGACY_SUBPROTOCOL, SUBPROTOCOL, LiveView, ViewEndpoint
from logs.recorder import BagRecorder, RecorderConfig
from logs.types import bag_typestore
from tests.helpers import STAND_IN_URDF, feed, run_events, run_start

TIMEOUT_S = 10.0
#: What the client offers: the protocol's two subprotocol names (foxglove-sdk accepts the second only).
OFFERED = [LEGACY_SUBPROTOCOL, SUBPROTOCOL]
MESSAGE_DATA = 0x01


def _read_until(ws: ClientConnection, done: Callable[[], bool], handle: Callable[[str | bytes], None],
                deadline: float, between: Callable[[], None]) -> None:
    """Hands every frame to ``handle`` until ``done()``, calling ``between`` before each read; fails at
    ``deadline``."""
    while not done():
        assert time.monotonic() < deadline, "the expected frames did not arrive in time"
        between()
        try:
            handle(ws.recv(timeout=0.2))
        except TimeoutError:
            continue


def _advertised(ws: ClientConnection, wanted: set[str], deadline: float,
                between: Callable[[], None] = lambda: None) -> dict[str, dict[str, Any]]:
    """Reads text frames until every topic of ``wanted`` is advertised; returns the channels by topic."""
    channels: dict[str, dict[str, Any]] = {}

    def handle(frame: str | bytes) -> None:
        if isinstance(frame, str) and (op := json.loads(frame))["op"] == "advertise":
            channels.update({c["topic"]: c for c in op["channels"]})

    _read_until(ws, lambda: wanted <= set(channels), handle, deadline, between)
    return channels


def _subscribe(ws: ClientConnection, channels: dict[str, dict[str, Any]], names: Iterable[str]) -> dict[int, str]:
    subscriptions = {index: name for index, name in enumerate(names, start=1)}
    ws.send(json.dumps({"op": "subscribe", "subscriptions": [
        {"id": index, "channelId": channels[name]["id"]} for index, name in subscriptions.items()]}))
    return subscriptions


def _received(ws: ClientConnection, subscriptions: dict[int, str], deadline: float,
              between: Callable[[], None] = lambda: None) -> dict[str, Any]:
    """Reads binary frames until one message of every subscription arrived; returns them decoded, by topic."""
    store = bag_typestore()
    got: dict[str, Any] = {}

    def handle(frame: str | bytes) -> None:
        if isinstance(frame, bytes) and frame[0] == MESSAGE_DATA:
            subscription, _log_time = struct.unpack_from("<IQ", frame, 1)
            topic = subscriptions[subscription]
            got[topic] = store.deserialize_cdr(frame[13:], topics.ALL_TOPICS[topic])

    _read_until(ws, lambda: set(got) == set(subscriptions.values()), handle, deadline, between)
    return got


def test_endpoint_parsing_and_its_errors() -> None:
    assert ViewEndpoint.parse("9000") == ViewEndpoint("127.0.0.1", 9000)
    assert ViewEndpoint.parse("0.0.0.0:1") == ViewEndpoint("0.0.0.0", 1)
    assert ViewEndpoint() == ViewEndpoint("127.0.0.1", 8765)
    with pytest.raises(LogsConfigError, match=r"--view 'host:x': the port 'x' is not an integer"):
        ViewEndpoint.parse("host:x")
    with pytest.raises(LogsConfigError, match=r"view.port=70000: allowed an integer from 0 to 65535"):
        ViewEndpoint.parse("70000")


def test_a_client_receives_joint_states_and_tf_of_a_recording_run(tmp_path: Path) -> None:
    view = LiveView(ViewEndpoint(port=0))
    try:
        recorder = BagRecorder(tmp_path / "bag", RecorderConfig(segment_trials=0), sink=view)
        recorder.use_simulated_clock(STAND_IN_URDF)
        recorder.on_run_start(run_start("twin"))
        events = iter(run_events(3, trials=200, iterations_per_trial=5, frames_per_iteration=3))

        def step() -> None:
            for _ in range(5):
                feed(recorder, next(events))

        deadline = time.monotonic() + TIMEOUT_S
        with connect(f"ws://127.0.0.1:{view.port}", subprotocols=OFFERED,  # type: ignore[arg-type]
                     open_timeout=TIMEOUT_S, close_timeout=1) as ws:
            assert ws.subprotocol == SUBPROTOCOL
            channels = _advertised(ws, {topics.JOINT_STATES, topics.TF, topics.ROBOT_DESCRIPTION}, deadline, step)
            assert channels[topics.JOINT_STATES]["encoding"] == "cdr"
            assert channels[topics.JOINT_STATES]["schemaName"] == "sensor_msgs/msg/JointState"
            assert channels[topics.JOINT_STATES]["schemaEncoding"] == "ros2msg"
            subscriptions = _subscribe(ws, channels, [topics.JOINT_STATES, topics.TF, topics.ROBOT_DESCRIPTION])
            got = _received(ws, subscriptions, deadline, step)
        recorder.on_run_end()
    finally:
        view.close()
    assert len(got[topics.JOINT_STATES].name) == len(got[topics.JOINT_STATES].position) > 0
    assert {t.child_frame_id for t in got[topics.TF].transforms}
    assert got[topics.ROBOT_DESCRIPTION].data == STAND_IN_URDF  # latched: sent again to the late subscriber


def _listening(port: int) -> list[str]:
    done = subprocess.run(["ss", "-ltnH", f"sport = :{port}"], capture_output=True, text=True, timeout=10,
                          check=True)
    return [line.split()[3] for line in done.stdout.splitlines() if line.strip()]


@pytest.mark.slow
def test_emdb_run_view_serves_a_twin_run_on_loopback(tmp_path: Path) -> None:
    process = subprocess.Popen(
        [sys.executable, "-m", "twin.cli", "run", "--world", "twin", "--trials", "1", "--max-iterations", "3",
         "--out", str(tmp_path / "run"), "--no-progress", "--view", "127.0.0.1:0", "--camera-rate", "0"],
        stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True, cwd=Path(__file__).resolve().parents[2])
    try:
        assert process.stderr is not None
        port = None
        deadline = time.monotonic() + 60
        for line in process.stderr:
            assert time.monotonic() < deadline, "no live view line in time"
            found = re.search(r"live view: ws://127\.0\.0\.1:(\d+)", line)
            if found:
                port = int(found.group(1))
                break
        assert port is not None, "the run ended without starting its live view"
        assert _listening(port) == [f"127.0.0.1:{port}"]  # loopback only
        deadline = time.monotonic() + 120
        with connect(f"ws://127.0.0.1:{port}", subprotocols=OFFERED,  # type: ignore[arg-type]
                     open_timeout=TIMEOUT_S, close_timeout=1) as ws:
            channels = _advertised(ws, {topics.JOINT_STATES, topics.TF}, deadline)
            got = _received(ws, _subscribe(ws, channels, [topics.JOINT_STATES, topics.TF]), deadline)
        assert "head_1_joint" in got[topics.JOINT_STATES].name
        assert "base_footprint" in {t.child_frame_id for t in got[topics.TF].transforms}
    finally:
        process.terminate()
        process.wait(timeout=60)
