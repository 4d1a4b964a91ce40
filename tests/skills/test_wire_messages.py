"""The wire's ROS 2 messages: registered definitions, exact CDR round trips, malformed payloads."""

from __future__ import annotations

import numpy as np
import pytest

from skills.driver import Detection, JointState, JointTrajectory, TrajectoryPoint
from skills.wire import convert, keys
from skills.wire import messages as m
from skills.wire.messages import MalformedMessage, decode, encode, wire_typestore


def test_missing_standard_types_are_registered_from_msg_text() -> None:
    store = wire_typestore()
    for name in (m.CONTROLLER_STATE, m.DETECTIONS, "vision_msgs/msg/BoundingBox3D", m.SEND_GOAL_REQUEST,
                 m.GET_RESULT_RESPONSE, m.FEEDBACK_MESSAGE, m.CANCEL_REQUEST, m.ALLOWED_CONTACTS):
        assert name in store.fielddefs
    field_names = [f[0] for f in store.fielddefs[m.CONTROLLER_STATE][1]]
    assert field_names[:8] == ["header", "joint_names", "reference", "feedback", "error", "output", "desired",
                               "actual"]


def test_joint_state_round_trip_is_exact() -> None:
    rng = np.random.default_rng(3)
    state = JointState(12.345678901, "base_footprint", ("a", "b", "c"), rng.normal(size=3), rng.normal(size=3),
                       rng.normal(size=3))
    back = convert.joint_state_from_msg(decode(encode(convert.joint_state_msg(state), m.JOINT_STATE),
                                               m.JOINT_STATE))
    assert back.names == state.names
    assert np.array_equal(back.positions, state.positions)
    assert np.array_equal(back.velocities, state.velocities)
    assert back.stamp_s == pytest.approx(state.stamp_s, abs=1e-9)


def test_trajectory_split_per_controller_keeps_values_exact() -> None:
    names = ("torso_lift_joint", "arm_left_1_joint", "arm_left_2_joint")
    rng = np.random.default_rng(4)
    points = tuple(TrajectoryPoint(0.1 * (i + 1), rng.normal(size=3), rng.normal(size=3), rng.normal(size=3))
                   for i in range(5))
    trajectory = JointTrajectory(names, points, np.full(3, 0.01))
    part = ["arm_left_1_joint", "arm_left_2_joint"]
    assert keys.controller_of(part[0]) == "arm_left_controller"
    msg = convert.trajectory_msg(part, convert.split_trajectory(trajectory, part), 3.5)
    back = convert.points_from_msg(decode(encode(msg, m.JOINT_TRAJECTORY), m.JOINT_TRAJECTORY))
    assert len(back) == 5
    for original, got in zip(points, back, strict=True):
        assert np.array_equal(got.positions, original.positions[1:])
        assert got.velocities is not None and original.velocities is not None
        assert np.array_equal(got.velocities, original.velocities[1:])
        assert got.time_from_start_s == pytest.approx(original.time_from_start_s, abs=1e-9)


def test_detections_round_trip_as_vision_msgs() -> None:
    found = (Detection("fruit_0", "fruit", np.array([0.5, 0.1, 0.8]), np.array([0.0, 0.0, 0.6, 0.8]), 0.07, 0.056,
                       2.0),
             Detection("scale", "scale", np.array([0.49, 0.26, 0.765]), np.array([0.0, 0.0, 0.0, 1.0]), 0.18, 0.03,
                       2.0))
    msg = decode(encode(convert.detections_msg(found, 2.0), m.DETECTIONS), m.DETECTIONS)
    assert msg.detections[0].results[0].hypothesis.class_id == "fruit"
    back = convert.detections_from_msg(msg)
    assert [d.name for d in back] == ["fruit_0", "scale"]
    assert np.array_equal(back[0].position_m, found[0].position_m)
    assert back[0].size_m == 0.07 and back[0].height_m == 0.056


def test_malformed_payload_raises_a_typed_error() -> None:
    with pytest.raises(MalformedMessage, match="JointState"):
        decode(b"\x00\x01\x00\x00garbage", m.JOINT_STATE)
