"""Conversions between the driver contract's data (``skills.driver``) and ROS 2 messages (rosbags dataclasses).

Floats cross the wire as CDR float64, so every conversion here is exact (``decode(encode(x)) == x``); times are
split into ``builtin_interfaces/Time`` seconds and nanoseconds and rounded to the nanosecond.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Final, cast

import numpy as np

from skills.driver import BASE_FRAME, OBJECT_KINDS, Detection, JointState, JointTrajectory, ObjectKind, TrajectoryPoint
from skills.wire.messages import message_class

Array = np.ndarray

_NS: Final[int] = 1_000_000_000


def ros_time(time_s: float) -> Any:
    """``builtin_interfaces/Time`` of ``time_s`` seconds (rounded to the nanosecond, >= 0)."""
    total = max(0, round(time_s * _NS))
    return message_class("builtin_interfaces/msg/Time")(sec=total // _NS, nanosec=total % _NS)


def ros_duration(duration_s: float) -> Any:
    """``builtin_interfaces/Duration`` of ``duration_s`` seconds (rounded to the nanosecond, >= 0)."""
    total = max(0, round(duration_s * _NS))
    return message_class("builtin_interfaces/msg/Duration")(sec=total // _NS, nanosec=total % _NS)


def seconds(stamp: Any) -> float:
    """Seconds of a ``Time`` or ``Duration`` message: the whole nanoseconds divided once (correctly rounded).

    So a time of whole nanoseconds (``whole_ns``) crosses the wire unchanged: ``seconds(ros_duration(t)) == t``.
    """
    return (int(stamp.sec) * _NS + int(stamp.nanosec)) / _NS


def header(time_s: float, frame_id: str = BASE_FRAME) -> Any:
    """A ``std_msgs/Header``."""
    return message_class("std_msgs/msg/Header")(stamp=ros_time(time_s), frame_id=frame_id)


def _floats(values: Sequence[float] | Array | None) -> Array:
    return np.asarray([] if values is None else values, dtype=np.float64)


# ---------------------------------------------------------------------------------------------- joints


def joint_state_msg(state: JointState) -> Any:
    """``sensor_msgs/JointState`` of ``state``."""
    return message_class("sensor_msgs/msg/JointState")(
        header=header(state.stamp_s, state.frame_id), name=list(state.names), position=_floats(state.positions),
        velocity=_floats(state.velocities), effort=_floats(state.efforts))


def joint_state_from_msg(msg: Any) -> JointState:
    """:class:`JointState` of a ``sensor_msgs/JointState`` (missing velocities or efforts become zeros)."""
    count = len(msg.name)
    velocity = msg.velocity if len(msg.velocity) == count else np.zeros(count)
    effort = msg.effort if len(msg.effort) == count else np.zeros(count)
    return JointState(seconds(msg.header.stamp), msg.header.frame_id or BASE_FRAME, tuple(msg.name),
                      np.array(msg.position, dtype=np.float64), np.array(velocity, dtype=np.float64),
                      np.array(effort, dtype=np.float64))


# ---------------------------------------------------------------------------------------------- trajectories


def trajectory_point_msg(point: TrajectoryPoint) -> Any:
    """``trajectory_msgs/JointTrajectoryPoint`` of ``point`` (absent velocities/accelerations: empty arrays)."""
    return message_class("trajectory_msgs/msg/JointTrajectoryPoint")(
        positions=_floats(point.positions), velocities=_floats(point.velocities),
        accelerations=_floats(point.accelerations), effort=_floats(None),
        time_from_start=ros_duration(point.time_from_start_s))


def trajectory_msg(names: Sequence[str], points: Sequence[TrajectoryPoint], start_s: float) -> Any:
    """``trajectory_msgs/JointTrajectory`` for ``names``; ``start_s`` is the header stamp (0: start on receipt)."""
    return message_class("trajectory_msgs/msg/JointTrajectory")(
        header=header(start_s), joint_names=list(names), points=[trajectory_point_msg(p) for p in points])


def split_trajectory(trajectory: JointTrajectory, names: Sequence[str]) -> list[TrajectoryPoint]:
    """The points of ``trajectory`` restricted to ``names`` (a controller's share of a whole-body trajectory)."""
    index = [trajectory.joint_names.index(n) for n in names]

    def part(values: Array | None) -> Array | None:
        return None if values is None else values[index]

    return [TrajectoryPoint(p.time_from_start_s, p.positions[index], part(p.velocities), part(p.accelerations))
            for p in trajectory.points]


def points_from_msg(msg: Any) -> list[TrajectoryPoint]:
    """:class:`TrajectoryPoint` list of a ``trajectory_msgs/JointTrajectory`` (empty arrays become None)."""
    count = len(msg.joint_names)
    points = []
    for point in msg.points:
        velocities = point.velocities if len(point.velocities) == count else None
        accelerations = point.accelerations if len(point.accelerations) == count else None
        points.append(TrajectoryPoint(seconds(point.time_from_start), np.array(point.positions, dtype=np.float64),
                                      None if velocities is None else np.array(velocities, dtype=np.float64),
                                      None if accelerations is None else np.array(accelerations, dtype=np.float64)))
    return points


def controller_state_msg(time_s: float, names: Sequence[str], reference: Array, feedback: Array,
                         velocity: Array) -> Any:
    """``control_msgs/JointTrajectoryControllerState``: reference (= desired), feedback (= actual) and error."""
    point = message_class("trajectory_msgs/msg/JointTrajectoryPoint")
    multi = message_class("trajectory_msgs/msg/MultiDOFJointTrajectoryPoint")

    def make(positions: Array, velocities: Array | None = None) -> Any:
        return point(positions=_floats(positions), velocities=_floats(velocities), accelerations=_floats(None),
                     effort=_floats(None), time_from_start=ros_duration(0.0))

    def empty_multi() -> Any:
        return multi(transforms=[], velocities=[], accelerations=[], time_from_start=ros_duration(0.0))

    ref, fb = make(reference), make(feedback, velocity)
    return message_class("control_msgs/msg/JointTrajectoryControllerState")(
        header=header(time_s), joint_names=list(names), reference=ref, feedback=fb,
        error=make(np.asarray(reference) - np.asarray(feedback)), output=make(reference), desired=ref, actual=fb,
        multi_dof_joint_names=[], multi_dof_reference=empty_multi(), multi_dof_feedback=empty_multi(),
        multi_dof_error=empty_multi(), multi_dof_output=empty_multi(), multi_dof_desired=empty_multi(),
        multi_dof_actual=empty_multi())


# ---------------------------------------------------------------------------------------------- perception


def detections_msg(detections: Sequence[Detection], time_s: float) -> Any:
    """``vision_msgs/Detection3DArray``: per object its name (``id``), class (``class_id``), pose and box size.

    The box size is (size_m, size_m, height_m): ``Detection.size_m`` is the largest horizontal dimension.
    """
    classes = message_class
    items = []
    for found in detections:
        position = classes("geometry_msgs/msg/Point")(x=float(found.position_m[0]), y=float(found.position_m[1]),
                                                      z=float(found.position_m[2]))
        q = found.orientation_xyzw
        orientation = classes("geometry_msgs/msg/Quaternion")(x=float(q[0]), y=float(q[1]), z=float(q[2]),
                                                              w=float(q[3]))
        pose = classes("geometry_msgs/msg/Pose")(position=position, orientation=orientation)
        hypothesis = classes("vision_msgs/msg/ObjectHypothesisWithPose")(
            hypothesis=classes("vision_msgs/msg/ObjectHypothesis")(class_id=found.kind, score=1.0),
            pose=classes("geometry_msgs/msg/PoseWithCovariance")(pose=pose, covariance=np.zeros(36)))
        size = classes("geometry_msgs/msg/Vector3")(x=found.size_m, y=found.size_m, z=found.height_m)
        items.append(classes("vision_msgs/msg/Detection3D")(
            header=header(found.stamp_s, found.frame_id), results=[hypothesis],
            bbox=classes("vision_msgs/msg/BoundingBox3D")(center=pose, size=size), id=found.name))
    return classes("vision_msgs/msg/Detection3DArray")(header=header(time_s), detections=items)


def detections_from_msg(msg: Any) -> tuple[Detection, ...]:
    """:class:`Detection` tuple of a ``vision_msgs/Detection3DArray`` (objects of unknown classes are skipped)."""
    found = []
    for item in msg.detections:
        kind = str(item.results[0].hypothesis.class_id) if item.results else ""
        if kind not in OBJECT_KINDS:
            continue
        pose = item.bbox.center
        object_kind = cast(ObjectKind, kind)
        found.append(Detection(
            item.id, object_kind, np.array([pose.position.x, pose.position.y, pose.position.z]),
            np.array([pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w]),
            float(item.bbox.size.x), float(item.bbox.size.z), seconds(item.header.stamp),
            item.header.frame_id or BASE_FRAME))
    return tuple(found)
