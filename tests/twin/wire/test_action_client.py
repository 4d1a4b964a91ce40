"""A new user's client against ``emdb serve``: FollowJointTrajectory goals through the bridge's key layout.

The client side uses only eclipse-zenoh and rosbags' Humble type store (the control_msgs and action_msgs service
types registered here from their ROS 2 definitions): no project code, as against a real TIAGo++ behind
zenoh-bridge-ros2dds. The server runs with the realtime clock, as a robot does.
"""

from __future__ import annotations

import json
import threading
import time
import uuid as uuidlib
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from tests.twin.wire.served import Served, start_server

zenoh = pytest.importorskip("zenoh")
pytestmark = pytest.mark.slow

FJT = "control_msgs/action/FollowJointTrajectory"
DEFINITIONS = {  # control_msgs 4.x (Humble) and the rosidl action services, as the ROS 2 sources define them
    "control_msgs/msg/JointTolerance": "string name\nfloat64 position\nfloat64 velocity\nfloat64 acceleration\n",
    "control_msgs/msg/JointComponentTolerance": "string joint_name\nuint16 component\nfloat64 position\n"
                                                "float64 velocity\nfloat64 acceleration\n",
    f"{FJT}_Goal": "trajectory_msgs/JointTrajectory trajectory\n"
                   "trajectory_msgs/MultiDOFJointTrajectory multi_dof_trajectory\n"
                   "control_msgs/JointTolerance[] path_tolerance\n"
                   "control_msgs/JointComponentTolerance[] component_path_tolerance\n"
                   "control_msgs/JointTolerance[] goal_tolerance\n"
                   "control_msgs/JointComponentTolerance[] component_goal_tolerance\n"
                   "builtin_interfaces/Duration goal_time_tolerance\n",
    f"{FJT}_Result": "int32 error_code\nstring error_string\n",
    f"{FJT}_Feedback": "std_msgs/Header header\nstring[] joint_names\ntrajectory_msgs/JointTrajectoryPoint desired\n"
                       "trajectory_msgs/JointTrajectoryPoint actual\ntrajectory_msgs/JointTrajectoryPoint error\n"
                       "string[] multi_dof_joint_names\n"
                       "trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_desired\n"
                       "trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_actual\n"
                       "trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_error\n",
    f"{FJT}_SendGoal_Request": f"unique_identifier_msgs/UUID goal_id\n{FJT}_Goal goal\n",
    f"{FJT}_SendGoal_Response": "bool accepted\nbuiltin_interfaces/Time stamp\n",
    f"{FJT}_GetResult_Request": "unique_identifier_msgs/UUID goal_id\n",
    f"{FJT}_GetResult_Response": f"int8 status\n{FJT}_Result result\n",
    f"{FJT}_FeedbackMessage": f"unique_identifier_msgs/UUID goal_id\n{FJT}_Feedback feedback\n",
    "action_msgs/action/CancelGoal_Request": "action_msgs/GoalInfo goal_info\n",
    "action_msgs/action/CancelGoal_Response": "int8 return_code\naction_msgs/GoalInfo[] goals_canceling\n",
}
SUCCEEDED, CANCELED, ABORTED = 4, 5, 6
SUCCESSFUL, INVALID_GOAL, PATH_TOLERANCE_VIOLATED = 0, -1, -4
TORSO = "torso_controller/follow_joint_trajectory/_action"
ARM = "arm_left_controller/follow_joint_trajectory/_action"


def typestore() -> Any:
    store = get_typestore(Stores.ROS2_HUMBLE)
    for name, text in DEFINITIONS.items():
        store.register(get_types_from_msg(text, name))
    return store


STORE = typestore()
T = STORE.types


def duration(seconds: float) -> Any:
    ns = round(seconds * 1e9)
    return T["builtin_interfaces/msg/Duration"](sec=ns // 10**9, nanosec=ns % 10**9)


def goal_request(goal_id: bytes, names: list[str], points: list[tuple[float, list[float]]],
                 goal_tolerance: float = 0.0, path_tolerance: float = 0.0) -> bytes:
    stamp = T["builtin_interfaces/msg/Time"](sec=0, nanosec=0)
    header = T["std_msgs/msg/Header"](stamp=stamp, frame_id="")
    empty = np.zeros(0)
    trajectory = T["trajectory_msgs/msg/JointTrajectory"](header=header, joint_names=names, points=[
        T["trajectory_msgs/msg/JointTrajectoryPoint"](positions=np.array(q), velocities=empty, accelerations=empty,
                                                      effort=empty, time_from_start=duration(t))
        for t, q in points])

    def tolerances(value: float) -> list[Any]:
        return [T["control_msgs/msg/JointTolerance"](name=n, position=value, velocity=0.0, acceleration=0.0)
                for n in names] if value else []

    goal = T[f"{FJT}_Goal"](
        trajectory=trajectory,
        multi_dof_trajectory=T["trajectory_msgs/msg/MultiDOFJointTrajectory"](header=header, joint_names=[],
                                                                              points=[]),
        path_tolerance=tolerances(path_tolerance), component_path_tolerance=[],
        goal_tolerance=tolerances(goal_tolerance), component_goal_tolerance=[], goal_time_tolerance=duration(1.0))
    request = T[f"{FJT}_SendGoal_Request"](goal_id=uuid_msg(goal_id), goal=goal)
    return bytes(STORE.serialize_cdr(request, f"{FJT}_SendGoal_Request"))


def uuid_msg(goal_id: bytes) -> Any:
    return T["unique_identifier_msgs/msg/UUID"](uuid=np.frombuffer(goal_id, dtype=np.uint8).copy())


def ask(session: Any, key: str, payload: bytes, reply_type: str, timeout_s: float = 5.0) -> Any:
    replies = [r for r in session.get(key, payload=payload, timeout=timeout_s) if r.ok is not None]
    assert replies, f"no reply on {key}"
    return STORE.deserialize_cdr(replies[0].ok.payload.to_bytes(), reply_type)


def result_of(session: Any, prefix: str, goal_id: bytes, timeout_s: float = 20.0) -> Any:
    request = bytes(STORE.serialize_cdr(T[f"{FJT}_GetResult_Request"](goal_id=uuid_msg(goal_id)),
                                        f"{FJT}_GetResult_Request"))
    return ask(session, f"{prefix}/get_result", request, f"{FJT}_GetResult_Response", timeout_s)


class Client:
    """A plain Zenoh client: the latest joint states and every action feedback message, by goal id."""

    def __init__(self, endpoint: str) -> None:
        config = zenoh.Config()
        for key, value in {"mode": "client", "connect/endpoints": [endpoint], "scouting/multicast/enabled": False,
                           "scouting/gossip/enabled": False}.items():
            config.insert_json5(key, json.dumps(value))
        self.session = zenoh.open(config)
        self.lock = threading.Lock()
        self.positions: dict[str, float] = {}
        self.feedback: dict[bytes, list[Any]] = {}
        self.statuses: list[Any] = []
        self.handles = [self.session.declare_subscriber("joint_states", self._on_state),
                        self.session.declare_subscriber("*/follow_joint_trajectory/_action/feedback",
                                                        self._on_feedback),
                        self.session.declare_subscriber(f"{TORSO}/status", self._on_status)]

    def _on_state(self, sample: Any) -> None:
        msg = STORE.deserialize_cdr(sample.payload.to_bytes(), "sensor_msgs/msg/JointState")
        with self.lock:
            self.positions = dict(zip(msg.name, (float(p) for p in msg.position), strict=True))

    def _on_feedback(self, sample: Any) -> None:
        msg = STORE.deserialize_cdr(sample.payload.to_bytes(), f"{FJT}_FeedbackMessage")
        with self.lock:
            self.feedback.setdefault(bytes(msg.goal_id.uuid.tobytes()), []).append(msg.feedback)

    def _on_status(self, sample: Any) -> None:
        msg = STORE.deserialize_cdr(sample.payload.to_bytes(), "action_msgs/msg/GoalStatusArray")
        with self.lock:
            self.statuses.append(msg)

    def position(self, joint: str) -> float:
        deadline = time.monotonic() + 10.0
        while joint not in self.positions:
            assert time.monotonic() < deadline, "no joint_states"
            time.sleep(0.05)
        with self.lock:
            return self.positions[joint]

    def send(self, prefix: str, goal_id: bytes, names: list[str], points: list[tuple[float, list[float]]],
             **tolerances: float) -> bool:
        reply = ask(self.session, f"{prefix}/send_goal", goal_request(goal_id, names, points, **tolerances),
                    f"{FJT}_SendGoal_Response")
        return bool(reply.accepted)

    def close(self) -> None:
        for handle in self.handles:
            handle.undeclare()
        self.session.close()


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Served]:
    server = start_server(tmp_path_factory.mktemp("serve") / "serve.log", None, "--clock", "realtime")
    yield server
    server.stop()


@pytest.fixture
def client(served: Served) -> Iterator[Client]:
    made = Client(served.endpoint)
    yield made
    made.close()


def test_a_torso_goal_succeeds_with_feedback_and_the_torso_at_its_goal(client: Client) -> None:
    start = client.position("torso_lift_joint")
    target = start + 0.08 if start < 0.2 else start - 0.08
    goal_id = uuidlib.uuid4().bytes
    assert client.send(TORSO, goal_id, ["torso_lift_joint"], [(0.8, [(start + target) / 2]), (1.6, [target])],
                       goal_tolerance=0.005)
    result = result_of(client.session, TORSO, goal_id)
    assert result.status == SUCCEEDED and result.result.error_code == SUCCESSFUL, result.result.error_string
    time.sleep(0.2)  # the joint states after the result
    assert abs(client.position("torso_lift_joint") - target) <= 0.005
    seen = client.feedback.get(goal_id, [])
    assert len(seen) >= 5 and list(seen[-1].joint_names) == ["torso_lift_joint"]
    assert any(abs(f.desired.positions[0] - start) > 0.01 for f in seen)  # the reference moved along the path
    assert any(s.status == SUCCEEDED for msg in client.statuses for g in msg.status_list for s in [g]
               if bytes(g.goal_info.goal_id.uuid.tobytes()) == goal_id)


def test_a_new_goal_preempts_and_cancel_goal_cancels(client: Client) -> None:
    start = client.position("torso_lift_joint")
    far = 0.3 if start < 0.15 else 0.0
    first, second = uuidlib.uuid4().bytes, uuidlib.uuid4().bytes
    assert client.send(TORSO, first, ["torso_lift_joint"], [(4.0, [far])])
    time.sleep(0.3)
    assert client.send(TORSO, second, ["torso_lift_joint"], [(4.0, [start])])
    preempted = result_of(client.session, TORSO, first, 5.0)
    assert preempted.status == CANCELED and preempted.result.error_code == INVALID_GOAL
    time.sleep(0.3)
    cancel = T["action_msgs/action/CancelGoal_Request"](goal_info=T["action_msgs/msg/GoalInfo"](
        goal_id=uuid_msg(second), stamp=T["builtin_interfaces/msg/Time"](sec=0, nanosec=0)))
    answer = ask(client.session, f"{TORSO}/cancel_goal",
                 bytes(STORE.serialize_cdr(cancel, "action_msgs/action/CancelGoal_Request")),
                 "action_msgs/action/CancelGoal_Response")
    assert answer.return_code == 0 and len(answer.goals_canceling) == 1
    assert result_of(client.session, TORSO, second, 5.0).status == CANCELED


def test_bad_goals_are_rejected_and_a_path_violation_aborts(client: Client) -> None:
    assert not client.send(TORSO, uuidlib.uuid4().bytes, ["arm_left_1_joint"], [(1.0, [0.0])])
    assert not client.send(TORSO, uuidlib.uuid4().bytes, ["torso_lift_joint"], [(1.0, [])])
    # The twin's Hey5 fingers are fixed (issue 28): their controller refuses goals rather than fail later.
    assert not client.send("hand_left_controller/follow_joint_trajectory/_action", uuidlib.uuid4().bytes,
                           ["hand_left_thumb_joint"], [(1.0, [0.5])])
    joint = "arm_left_4_joint"
    start = client.position(joint)
    goal_id = uuidlib.uuid4().bytes
    # A 0.3 rad move in 1 s with a 0.1 mrad path tolerance: the arm's tracking lag exceeds it.
    assert client.send(ARM, goal_id, [joint], [(1.0, [start - 0.3])], path_tolerance=0.0001)
    result = result_of(client.session, ARM, goal_id, 10.0)
    assert result.status == ABORTED and result.result.error_code == PATH_TOLERANCE_VIOLATED
    assert joint in result.result.error_string


def test_garbage_on_every_action_key_gets_an_error_and_the_server_lives(client: Client, served: Served) -> None:
    for part in ("send_goal", "get_result", "cancel_goal"):
        replies = list(client.session.get(f"{TORSO}/{part}", payload=b"\x00\x01\x00\x00garbage", timeout=5.0))
        assert replies and replies[0].err is not None
    assert served.process.poll() is None
    assert "malformed message" in served.log.read_text()


def test_latched_topics_tf_tree_and_liveliness_as_the_bridge_offers_them(client: Client) -> None:
    import zenoh.ext

    session = client.session
    assert not [r for r in session.get("robot_description", timeout=1.0) if r.ok is not None]  # no plain get
    got: dict[str, Any] = {}
    history = zenoh.ext.HistoryConfig(detect_late_publishers=True, max_samples=1)

    def keep(key: str, kind: str) -> Any:
        def on_sample(sample: Any) -> None:
            got.setdefault(key, STORE.deserialize_cdr(sample.payload.to_bytes(), kind))
        return on_sample

    subscribers = [zenoh.ext.declare_advanced_subscriber(session, key, keep(key, kind), history=history)
                   for key, kind in (("robot_description", "std_msgs/msg/String"),
                                     ("tf_static", "tf2_msgs/msg/TFMessage"))]
    tf: list[Any] = []
    subscribers.append(session.declare_subscriber("tf", lambda sample: tf.append(
        STORE.deserialize_cdr(sample.payload.to_bytes(), "tf2_msgs/msg/TFMessage"))))
    try:
        deadline = time.monotonic() + 5.0
        while (len(got) < 2 or not tf) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert "<robot" in got["robot_description"].data
        assert got["tf_static"].transforms  # the fixed joints of the URDF
        edges = {(t.header.frame_id, t.child_frame_id) for t in tf[-1].transforms}
        assert ("torso_fixed_link", "torso_lift_link") in edges  # parent -> child, not all in base_footprint
        assert sum(parent == "base_footprint" for parent, _ in edges) < len(edges) / 2
        tokens = [str(r.ok.key_expr) for r in session.liveliness().get("@/*/@ros2_lv/**", timeout=2.0)
                  if r.ok is not None]
        assert any("/AS/torso_controller§follow_joint_trajectory/control_msgs§action§FollowJointTrajectory" in t
                   for t in tokens), tokens[:5]
        assert any("/MP/joint_states/sensor_msgs§msg§JointState/" in t for t in tokens)
    finally:
        for subscriber in subscribers:
            subscriber.undeclare()  # type: ignore[no-untyped-call]


def test_the_simulators_pause_stops_its_clock_and_resume_restarts_it(client: Client) -> None:
    clock: list[float] = []

    def on_clock(sample: Any) -> None:
        msg = STORE.deserialize_cdr(sample.payload.to_bytes(), "rosgraph_msgs/msg/Clock")
        clock.append(msg.clock.sec + msg.clock.nanosec * 1e-9)

    subscriber = client.session.declare_subscriber("clock", on_clock)

    def pause(on: bool) -> None:
        flag = bytes(STORE.serialize_cdr(T["std_msgs/msg/Bool"](data=on), "std_msgs/msg/Bool"))
        assert [r for r in client.session.get("sim/pause", payload=flag, timeout=5.0) if r.ok is not None]

    try:
        pause(True)
        time.sleep(0.3)
        frozen = clock[-1] if clock else 0.0
        time.sleep(0.5)
        assert not clock or max(clock[-5:]) <= frozen + 1e-9
        pause(False)
        time.sleep(0.5)
        assert clock and clock[-1] > frozen + 0.3
    finally:
        pause(False)
        subscriber.undeclare()  # type: ignore[no-untyped-call]
