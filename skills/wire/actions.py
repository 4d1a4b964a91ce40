"""The FollowJointTrajectory action on the wire: goal, result, feedback and cancel messages, for both ends.

A ROS 2 action behind zenoh-bridge-ros2dds is three queryables and two publications under
``<controller>/follow_joint_trajectory/_action/`` (:func:`skills.wire.keys.action_key`); their payloads are the CDR
of the rosidl-generated service and message types (``..._SendGoal_Request`` holds the goal's 16-byte UUID and the
goal, and so on). Status codes are ``action_msgs/GoalStatus``'s, result codes ``FollowJointTrajectory_Result``'s.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Final

import numpy as np

from skills.driver import TrajectoryPoint
from skills.wire import convert
from skills.wire import messages as m
from skills.wire.messages import decode, encode, message_class

# action_msgs/msg/GoalStatus
STATUS_ACCEPTED: Final[int] = 1
STATUS_EXECUTING: Final[int] = 2
STATUS_CANCELING: Final[int] = 3
STATUS_SUCCEEDED: Final[int] = 4
STATUS_CANCELED: Final[int] = 5
STATUS_ABORTED: Final[int] = 6
TERMINAL_STATUSES: Final[frozenset[int]] = frozenset((STATUS_SUCCEEDED, STATUS_CANCELED, STATUS_ABORTED))

# control_msgs/action/FollowJointTrajectory_Result
SUCCESSFUL: Final[int] = 0
INVALID_GOAL: Final[int] = -1
INVALID_JOINTS: Final[int] = -2
OLD_HEADER_TIMESTAMP: Final[int] = -3
PATH_TOLERANCE_VIOLATED: Final[int] = -4
GOAL_TOLERANCE_VIOLATED: Final[int] = -5

# action_msgs/srv/CancelGoal_Response
CANCEL_ERROR_NONE: Final[int] = 0
CANCEL_ERROR_REJECTED: Final[int] = 1
CANCEL_ERROR_UNKNOWN_GOAL_ID: Final[int] = 2
CANCEL_ERROR_GOAL_TERMINATED: Final[int] = 3

ZERO_UUID: Final[bytes] = bytes(16)


class GoalRejected(ValueError):
    """A goal the controller does not accept (the message says which field and why)."""


@dataclass(frozen=True)
class ControllerGoal:
    """A FollowJointTrajectory goal as a controller reads it.

    Attributes:
        names: the goal's joints (a subset of the controller's).
        points: the trajectory points (times from the header stamp).
        stamp_s: the header stamp (0: start on receipt).
        goal_tolerance: position tolerance per joint at the end (inf: not checked).
        path_tolerance: position tolerance per joint along the way (inf: not checked).
        goal_time_tolerance_s: how long after the last point the joints may take to get within ``goal_tolerance``.
    """

    names: tuple[str, ...]
    points: tuple[TrajectoryPoint, ...]
    stamp_s: float
    goal_tolerance: np.ndarray
    path_tolerance: np.ndarray
    goal_time_tolerance_s: float


def uuid_msg(uuid: bytes) -> Any:
    """``unique_identifier_msgs/UUID`` of 16 bytes."""
    return message_class("unique_identifier_msgs/msg/UUID")(uuid=np.frombuffer(uuid, dtype=np.uint8).copy())


def uuid_bytes(msg: Any) -> bytes:
    """The 16 bytes of a ``unique_identifier_msgs/UUID``."""
    return bytes(np.asarray(msg.uuid, dtype=np.uint8).tobytes())


def goal_info(uuid: bytes, time_s: float) -> Any:
    """``action_msgs/GoalInfo``."""
    return message_class("action_msgs/msg/GoalInfo")(goal_id=uuid_msg(uuid), stamp=convert.ros_time(time_s))


def _tolerances(names: Sequence[str], values: Sequence[float] | np.ndarray | None) -> list[Any]:
    if values is None:
        return []
    tolerance = message_class("control_msgs/msg/JointTolerance")
    return [tolerance(name=n, position=float(v), velocity=0.0, acceleration=0.0)
            for n, v in zip(names, values, strict=True)]


def send_goal_request(uuid: bytes, names: Sequence[str], points: Sequence[TrajectoryPoint], start_s: float,
                      goal_tolerance: Sequence[float] | np.ndarray | None, goal_time_tolerance_s: float,
                      path_tolerance: Sequence[float] | np.ndarray | None = None) -> bytes:
    """CDR of a ``FollowJointTrajectory_SendGoal_Request`` (``start_s``: the header stamp, 0 = on receipt)."""
    multi = message_class("trajectory_msgs/msg/MultiDOFJointTrajectory")(header=convert.header(0.0, ""),
                                                                         joint_names=[], points=[])
    goal = message_class(m.FJT_GOAL)(
        trajectory=convert.trajectory_msg(names, points, start_s), multi_dof_trajectory=multi,
        path_tolerance=_tolerances(names, path_tolerance), component_path_tolerance=[],
        goal_tolerance=_tolerances(names, goal_tolerance), component_goal_tolerance=[],
        goal_time_tolerance=convert.ros_duration(goal_time_tolerance_s))
    return encode(message_class(m.SEND_GOAL_REQUEST)(goal_id=uuid_msg(uuid), goal=goal), m.SEND_GOAL_REQUEST)


def _tolerance_vector(entries: Sequence[Any], names: tuple[str, ...], field: str) -> np.ndarray:
    """Per-joint position tolerance; ROS semantics: 0 (or absent) = the default (not checked), < 0 = no limit."""
    vector = np.full(len(names), np.inf)
    for entry in entries:
        if entry.name not in names:
            raise GoalRejected(f"{field}: joint {entry.name!r} is not in the goal's joints {list(names)}")
        value = float(entry.position)
        if not np.isfinite(value):
            raise GoalRejected(f"{field}[{entry.name}].position={value!r}: expected a finite number")
        if value > 0:
            vector[names.index(entry.name)] = value
    return vector


def trajectory_goal(trajectory: Any, joints: Sequence[str]) -> tuple[tuple[str, ...], tuple[TrajectoryPoint, ...]]:
    """The joints and points of a ``trajectory_msgs/JointTrajectory`` sent to a controller of ``joints``.

    Raises:
        GoalRejected: joints not of this controller or repeated, no points, point arrays that do not match the
            joints, non-finite values, or times not increasing.
    """
    names = tuple(str(n) for n in trajectory.joint_names)
    if not names:
        raise GoalRejected("trajectory.joint_names is empty: expected some of " + ", ".join(joints))
    unknown = [n for n in names if n not in joints]
    if unknown or len(set(names)) != len(names):
        raise GoalRejected(f"trajectory.joint_names={list(names)}: expected distinct joints of {list(joints)}")
    if not trajectory.points:
        raise GoalRejected("trajectory.points is empty: expected at least one point")
    points: list[TrajectoryPoint] = []
    previous = 0.0
    for k, point in enumerate(trajectory.points):
        time_s = convert.seconds(point.time_from_start)
        arrays = {"positions": point.positions, "velocities": point.velocities,
                  "accelerations": point.accelerations}
        for field_name, values in arrays.items():
            if len(values) not in ((len(names),) if field_name == "positions" else (0, len(names))):
                raise GoalRejected(f"trajectory.points[{k}].{field_name} has {len(values)} values for "
                                   f"{len(names)} joints")
            if not np.all(np.isfinite(np.asarray(values, dtype=np.float64))):
                raise GoalRejected(f"trajectory.points[{k}].{field_name}: expected finite numbers")
        if time_s <= previous and not (k == 0 and time_s == 0.0):
            raise GoalRejected(f"trajectory.points[{k}].time_from_start={time_s:.9f} s: expected times increasing "
                               f"after {previous:.9f} s")
        previous = time_s
        points.append(TrajectoryPoint(
            time_s, np.array(point.positions, dtype=np.float64),
            np.array(point.velocities, dtype=np.float64) if len(point.velocities) else None,
            np.array(point.accelerations, dtype=np.float64) if len(point.accelerations) else None))
    return names, tuple(points)


def parse_goal(payload: bytes, joints: Sequence[str]) -> tuple[bytes, ControllerGoal]:
    """The UUID and the goal of a send_goal request to a controller of ``joints``.

    Raises:
        MalformedMessage: the payload is not a SendGoal request.
        GoalRejected: a multi-DOF part, a bad trajectory (:func:`trajectory_goal`) or bad tolerances.
    """
    request = decode(payload, m.SEND_GOAL_REQUEST)
    uuid = uuid_bytes(request.goal_id)
    if len(uuid) != 16:
        raise GoalRejected(f"goal_id has {len(uuid)} bytes: expected 16")
    goal = request.goal
    if goal.multi_dof_trajectory.joint_names or goal.multi_dof_trajectory.points:
        raise GoalRejected("multi_dof_trajectory: this controller moves no multi-DOF joints (expected it empty)")
    names, points = trajectory_goal(goal.trajectory, joints)
    return uuid, ControllerGoal(names, points, convert.seconds(goal.trajectory.header.stamp),
                                _tolerance_vector(goal.goal_tolerance, names, "goal_tolerance"),
                                _tolerance_vector(goal.path_tolerance, names, "path_tolerance"),
                                convert.seconds(goal.goal_time_tolerance))


def send_goal_response(accepted: bool, time_s: float) -> bytes:
    """CDR of a ``FollowJointTrajectory_SendGoal_Response``."""
    return encode(message_class(m.SEND_GOAL_RESPONSE)(accepted=accepted, stamp=convert.ros_time(time_s)),
                  m.SEND_GOAL_RESPONSE)


def get_result_request(uuid: bytes) -> bytes:
    """CDR of a ``FollowJointTrajectory_GetResult_Request``."""
    return encode(message_class(m.GET_RESULT_REQUEST)(goal_id=uuid_msg(uuid)), m.GET_RESULT_REQUEST)


def get_result_response(status: int, error_code: int, error_string: str) -> bytes:
    """CDR of a ``FollowJointTrajectory_GetResult_Response``."""
    result = message_class(m.FJT_RESULT)(error_code=error_code, error_string=error_string)
    return encode(message_class(m.GET_RESULT_RESPONSE)(status=status, result=result), m.GET_RESULT_RESPONSE)


def cancel_request(uuid: bytes = ZERO_UUID, time_s: float = 0.0) -> bytes:
    """CDR of a ``CancelGoal_Request`` (zero id and zero stamp: every goal)."""
    return encode(message_class(m.CANCEL_REQUEST)(goal_info=goal_info(uuid, time_s)), m.CANCEL_REQUEST)


def cancel_response(return_code: int, canceling: Sequence[tuple[bytes, float]]) -> bytes:
    """CDR of a ``CancelGoal_Response`` listing the goals now canceling."""
    return encode(message_class(m.CANCEL_RESPONSE)(
        return_code=return_code, goals_canceling=[goal_info(u, t) for u, t in canceling]), m.CANCEL_RESPONSE)


def status_array(goals: Sequence[tuple[bytes, float, int]]) -> bytes:
    """CDR of an ``action_msgs/GoalStatusArray`` of (uuid, accepted at, status)."""
    status = message_class("action_msgs/msg/GoalStatus")
    return encode(message_class(m.GOAL_STATUS_ARRAY)(
        status_list=[status(goal_info=goal_info(u, t), status=s) for u, t, s in goals]), m.GOAL_STATUS_ARRAY)


def feedback_message(uuid: bytes, time_s: float, names: Sequence[str], desired: np.ndarray, actual: np.ndarray,
                     velocity: np.ndarray) -> bytes:
    """CDR of a ``FollowJointTrajectory_FeedbackMessage``: desired, actual (with velocities) and their error."""
    point = message_class("trajectory_msgs/msg/JointTrajectoryPoint")
    multi = message_class("trajectory_msgs/msg/MultiDOFJointTrajectoryPoint")
    empty = np.zeros(0)

    def make(positions: np.ndarray, velocities: np.ndarray = empty) -> Any:
        return point(positions=np.asarray(positions, dtype=np.float64),
                     velocities=np.asarray(velocities, dtype=np.float64), accelerations=empty, effort=empty,
                     time_from_start=convert.ros_duration(0.0))

    def nothing() -> Any:
        return multi(transforms=[], velocities=[], accelerations=[], time_from_start=convert.ros_duration(0.0))

    feedback = message_class(m.FJT_FEEDBACK)(
        header=convert.header(time_s), joint_names=list(names), desired=make(desired), actual=make(actual, velocity),
        error=make(np.asarray(desired) - np.asarray(actual)), multi_dof_joint_names=[], multi_dof_desired=nothing(),
        multi_dof_actual=nothing(), multi_dof_error=nothing())
    return encode(message_class(m.FEEDBACK_MESSAGE)(goal_id=uuid_msg(uuid), feedback=feedback), m.FEEDBACK_MESSAGE)
