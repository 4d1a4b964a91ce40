"""No request of any shape stops ``emdb serve``: the two that used to kill it, and malformed payloads on every key."""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from skills.driver import JointTrajectory, TrajectoryPoint
from skills.wire import actions as a
from skills.wire import convert, keys
from skills.wire import messages as m
from skills.wire.messages import decode, encode, message_class
from skills.wire.session import zenoh_config
from skills.zenoh_driver import ZenohDriver, ZenohDriverConfig
from tests.twin.wire.served import Served

zenoh = pytest.importorskip("zenoh")
pytestmark = pytest.mark.slow

#: Payloads that are not the key's type: garbage, nothing, a truncated header, a valid CDR of another type.
BAD_PAYLOADS = (b"\x00\x01\x00\x00garbage", b"", b"\x00\x01", encode(message_class(m.BOOL)(data=True), m.BOOL))


@pytest.fixture
def intruder(served: Served) -> Iterator[object]:
    session = zenoh.open(zenoh_config("client", connect=(served.endpoint,), connect_timeout_s=5.0))
    time.sleep(0.3)
    yield session
    session.close()


def queried_keys() -> list[str]:
    found = [keys.SIM_STEP, keys.SIM_ALLOWED_CONTACTS, keys.SIM_RESET, keys.LAB_EXPERIMENTER, keys.GRASP,
             keys.COLLISION_CHECK, *(keys.named_action_key(keys.TTS, p) for p in keys.ACTION_QUERIES)]
    for controller in keys.CONTROLLERS:
        found += [keys.action_key(controller, part) for part in keys.ACTION_QUERIES]
    return found


def still_moves(served: Served) -> None:
    driver = ZenohDriver(ZenohDriverConfig(endpoint=served.endpoint, reply_timeout_s=5.0))
    driver.connect(timeout_s=20.0)
    try:
        names = ("arm_left_4_joint",)
        start = driver.joint_state(names).positions
        trajectory = JointTrajectory(names, (TrajectoryPoint(0.5, start - 0.05),), np.full(1, 0.02))
        assert driver.execute(trajectory).status == "reached"
    finally:
        driver.close()
    assert served.process.poll() is None


def test_the_two_requests_that_killed_the_server_get_error_replies(served: Served, intruder: object) -> None:
    session: Any = intruder
    request = encode(message_class(m.SCENE_REQUEST)(op="remove_objects", text="null"), m.SCENE_REQUEST)
    replies = list(session.get(keys.LAB_EXPERIMENTER, payload=request, timeout=5.0))
    assert replies and replies[0].err is not None
    assert "expected a JSON object" in replies[0].err.payload.to_bytes().decode()
    # A goal whose point has no positions: the controller rejects it (accepted false), nothing moves.
    point = message_class("trajectory_msgs/msg/JointTrajectoryPoint")(
        positions=np.zeros(0), velocities=np.zeros(0), accelerations=np.zeros(0), effort=np.zeros(0),
        time_from_start=convert.ros_duration(1.0))
    goal = a.send_goal_request(bytes(range(16)), ["arm_left_1_joint"],
                               [TrajectoryPoint(1.0, np.zeros(1))], 0.0, None, 0.5)
    message = decode(goal, m.SEND_GOAL_REQUEST)
    message.goal.trajectory.points = [point]
    key = keys.action_key("arm_left_controller", "send_goal")
    [reply] = list(session.get(key, payload=encode(message, m.SEND_GOAL_REQUEST), timeout=5.0))
    assert reply.ok is not None and not decode(reply.ok.payload.to_bytes(), m.SEND_GOAL_RESPONSE).accepted
    trajectory = convert.trajectory_msg(["arm_left_1_joint"], [], 0.0)
    trajectory.points = [point]
    session.put(keys.trajectory_key("arm_left_controller"), encode(trajectory, m.JOINT_TRAJECTORY))
    still_moves(served)
    assert "positions has 0 values for 1 joints" in served.log.read_text()


def test_malformed_payloads_on_every_key_get_error_replies(served: Served, intruder: object) -> None:
    session: Any = intruder
    for key in queried_keys():
        for payload in BAD_PAYLOADS:
            replies = list(session.get(key, payload=payload, timeout=5.0))
            assert replies, f"no reply on {key}"
            ok = replies[0].ok
            if ok is not None:  # only a rejection may come back as a reply: a refused goal
                assert key.endswith("send_goal") and not decode(ok.payload.to_bytes(), m.SEND_GOAL_RESPONSE).accepted
            else:
                assert replies[0].err is not None
    for controller in keys.CONTROLLERS:
        for payload in BAD_PAYLOADS:
            session.put(keys.trajectory_key(controller), payload)
    still_moves(served)
    assert "failed message" not in served.log.read_text()  # every bad request was foreseen, none hit the catch-all
