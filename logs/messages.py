"""Pure builders of bag messages from run records and physics frames (no I/O, no state).

Every builder copies what it reads (``np.array(..., copy=True)``, new lists), so a message never aliases the run's
own arrays.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
import numpy.typing as npt

from logs.types import (
    CAMERA_INFO,
    CLOCK,
    COMPRESSED_IMAGE,
    EXECUTED_POLICY,
    JOINT_STATE,
    LOG,
    MEMORY_EVENT,
    NAMED_VALUE,
    NAMED_VALUES,
    PERCEPT,
    STRING,
    TF_MESSAGE,
    TRIAL_END,
    bag_typestore,
)
from twin.sim.tftree import Transform

if TYPE_CHECKING:
    from architecture.events import IterationRecord, MemoryEvent, TrialRecord

_TYPES = bag_typestore().types
_Time = _TYPES["builtin_interfaces/msg/Time"]
_Header = _TYPES["std_msgs/msg/Header"]
_String = _TYPES[STRING]
_JointState = _TYPES[JOINT_STATE]
_TFMessage = _TYPES[TF_MESSAGE]
_TransformStamped = _TYPES["geometry_msgs/msg/TransformStamped"]
_Transform = _TYPES["geometry_msgs/msg/Transform"]
_Vector3 = _TYPES["geometry_msgs/msg/Vector3"]
_Quaternion = _TYPES["geometry_msgs/msg/Quaternion"]
_Percept = _TYPES[PERCEPT]
_ExecutedPolicy = _TYPES[EXECUTED_POLICY]
_NamedValue = _TYPES[NAMED_VALUE]
_NamedValues = _TYPES[NAMED_VALUES]
_Clock = _TYPES[CLOCK]
_Log = _TYPES[LOG]
_CompressedImage = _TYPES[COMPRESSED_IMAGE]
_CameraInfo = _TYPES[CAMERA_INFO]
_RegionOfInterest = _TYPES["sensor_msgs/msg/RegionOfInterest"]
_MemoryEvent = _TYPES[MEMORY_EVENT]
_TrialEnd = _TYPES[TRIAL_END]

_EMPTY = np.zeros(0, dtype=np.float64)
#: Frame id of every pose in ``/tf`` (the contract's ``SceneFrame.poses`` are in frame ``world``).
WORLD_FRAME = "world"
#: ``rcl_interfaces/Log`` level of the run log lines (INFO).
LOG_INFO = 20
#: Logger name of the run log lines on ``/rosout``.
LOG_NAME = "emdb"


class FrameLike(Protocol):
    """What the recorder reads of a physics frame (``twin.sim.scene.SceneFrame``, see docs/contracts.md)."""

    @property
    def time_s(self) -> float: ...

    @property
    def joint_names(self) -> tuple[str, ...]: ...

    @property
    def joint_positions(self) -> npt.NDArray[np.float64]: ...

    @property
    def poses(self) -> Mapping[str, tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]]: ...

    @property
    def joint_velocities(self) -> npt.NDArray[np.float64]: ...

    @property
    def joint_efforts(self) -> npt.NDArray[np.float64]: ...

    @property
    def fruits(self) -> Mapping[str, tuple[int, Any]]: ...

    @property
    def button_light(self) -> bool: ...

    @property
    def scale_state(self) -> int: ...


def seconds_to_ns(time_s: float) -> int:
    """Returns ``time_s`` as integer nanoseconds (rounded to the nearest)."""
    return int(round(time_s * 1e9))


def header(stamp_ns: int, frame_id: str = "") -> Any:
    """Returns a ``std_msgs/Header`` stamped ``stamp_ns``."""
    sec, nanosec = divmod(stamp_ns, 1_000_000_000)
    return _Header(stamp=_Time(sec=sec, nanosec=nanosec), frame_id=frame_id)


def _floats(values: Any) -> npt.NDArray[np.float64]:
    return np.array(values, dtype=np.float64, copy=True).reshape(-1)


def string_msg(text: str) -> Any:
    """Returns a ``std_msgs/String`` holding ``text``."""
    return _String(data=text)


def percept_msg(record: IterationRecord, fields: tuple[str, ...], stamp_ns: int) -> Any:
    """Returns the ``Percept`` message of one iteration (percept before and after its policy)."""
    return _Percept(header=header(stamp_ns), iteration=record.iteration, trial=record.trial,
                    field_names=list(fields), before=_floats(record.percept_before),
                    after=_floats(record.percept_after))


def policy_msg(record: IterationRecord, stamp_ns: int) -> Any:
    """Returns the ``ExecutedPolicy`` message of one iteration (``reason`` is empty on success)."""
    return _ExecutedPolicy(header=header(stamp_ns), iteration=record.iteration, trial=record.trial,
                           iteration_in_trial=record.iteration_in_trial, stage=record.stage,
                           policy=record.policy, success=bool(record.success), reason=record.reason)


def named_values_msg(iteration: int, trial: int, values: Mapping[str, float], stamp_ns: int,
                     order: list[str] | None = None) -> Any:
    """Returns a ``NamedValues`` message of ``values`` as {name, value} entries.

    Args:
        iteration: global iteration.
        trial: trial of the iteration.
        values: the scalars by name.
        stamp_ns: stamp.
        order: the topic's stable name order; names of ``values`` not in it are appended to it (in place), and
            names in it without a value get NaN. None: the order of ``values``.
    """
    names = list(values) if order is None else order
    if order is not None:
        order.extend(name for name in values if name not in set(order))
    entries = [_NamedValue(name=name, value=float(values[name]) if name in values else float("nan"))
               for name in names]
    return _NamedValues(header=header(stamp_ns), iteration=iteration, trial=trial, values=entries)


def named_values_dict(msg: Any) -> dict[str, float]:
    """Returns the {name: value} entries of a ``NamedValues`` message, without the NaN (absent) ones."""
    return {entry.name: float(entry.value) for entry in msg.values if not np.isnan(entry.value)}


def memory_event_msg(event: MemoryEvent, stamp_ns: int) -> Any:
    """Returns the ``MemoryEvent`` message of one memory change."""
    return _MemoryEvent(header=header(stamp_ns), iteration=event.iteration, kind=event.kind, node=event.node,
                        node_type=event.node_type, target=event.target, origin=event.origin,
                        confidence=float(event.confidence))


def trial_end_msg(record: TrialRecord, stamp_ns: int) -> Any:
    """Returns the ``TrialEnd`` message of one finished (or cut-off) trial."""
    return _TrialEnd(header=header(stamp_ns), iteration=record.iteration, trial=record.trial,
                     iterations=record.iterations, finished=bool(record.finished))


def joint_state_msg(frame: FrameLike, stamp_ns: int) -> Any:
    """Returns the ``sensor_msgs/JointState`` of a frame: positions, and velocities and efforts when the frame
    has one per joint (else those arrays are empty, as JointState allows)."""
    count = len(frame.joint_names)
    velocity = _floats(frame.joint_velocities)
    effort = _floats(frame.joint_efforts)
    return _JointState(header=header(stamp_ns), name=list(frame.joint_names),
                       position=_floats(frame.joint_positions),
                       velocity=velocity if velocity.size == count else _EMPTY,
                       effort=effort if effort.size == count else _EMPTY)


def transform_stamped(stamp_ns: int, parent: str, child: str, position: Any, quat_xyzw: Any,
                      stamp_header: Any = None) -> Any:
    """Returns a ``geometry_msgs/TransformStamped`` parent -> child (``stamp_header`` reuses a built header)."""
    x, y, z = position.tolist() if isinstance(position, np.ndarray) else position
    qx, qy, qz, qw = quat_xyzw.tolist() if isinstance(quat_xyzw, np.ndarray) else quat_xyzw
    return _TransformStamped(
        header=stamp_header if stamp_header is not None else header(stamp_ns, parent), child_frame_id=child,
        transform=_Transform(translation=_Vector3(x=x, y=y, z=z), rotation=_Quaternion(x=qx, y=qy, z=qz, w=qw)))


def tf_message(stamp_ns: int, transforms: list[Transform]) -> Any:
    """Returns the ``tf2_msgs/TFMessage`` of parent -> child transforms (one header per parent frame)."""
    headers: dict[str, Any] = {}
    sec, nanosec = divmod(stamp_ns, 1_000_000_000)
    stamp = _Time(sec=sec, nanosec=nanosec)
    out = []
    for t in transforms:
        stamp_header = headers.get(t.parent)
        if stamp_header is None:
            stamp_header = headers[t.parent] = _Header(stamp=stamp, frame_id=t.parent)
        out.append(transform_stamped(stamp_ns, t.parent, t.child, t.translation, t.rotation_xyzw, stamp_header))
    return _TFMessage(transforms=out)


def world_transforms(frame: FrameLike, names: list[str]) -> list[Transform]:
    """Returns ``world -> name`` of every name of ``names`` that ``frame.poses`` holds."""
    return [Transform(WORLD_FRAME, name, np.asarray(frame.poses[name][0]), np.asarray(frame.poses[name][1]))
            for name in names if name in frame.poses]


def clock_msg(stamp_ns: int) -> Any:
    """Returns the ``rosgraph_msgs/Clock`` of simulated time ``stamp_ns``."""
    sec, nanosec = divmod(stamp_ns, 1_000_000_000)
    return _Clock(clock=_Time(sec=sec, nanosec=nanosec))


def log_msg(stamp_ns: int, text: str, function: str) -> Any:
    """Returns an INFO ``rcl_interfaces/Log`` line of logger ``emdb`` (``function`` names what produced it)."""
    sec, nanosec = divmod(stamp_ns, 1_000_000_000)
    return _Log(stamp=_Time(sec=sec, nanosec=nanosec), level=LOG_INFO, name=LOG_NAME, msg=text, file="",
                function=function, line=0)


def iteration_line(record: IterationRecord) -> str:
    """Returns the log line of one iteration."""
    outcome = "ok" if record.success else f"failed{': ' + record.reason if record.reason else ''}"
    return (f"iteration {record.iteration} (trial {record.trial}, #{record.iteration_in_trial}, stage "
            f"{record.stage}): {record.policy} {outcome}")


def memory_event_line(event: MemoryEvent) -> str:
    """Returns the log line of one memory event."""
    target = f" -> {event.target}" if event.target else ""
    origin = f" ({event.origin})" if event.origin else ""
    return f"memory: {event.kind} {event.node_type} {event.node}{target}{origin}"


def trial_end_line(record: TrialRecord) -> str:
    """Returns the log line of one trial end."""
    outcome = "reached its goal" if record.finished else "was cut off"
    return f"trial {record.trial} {outcome} after {record.iterations} iterations (iteration {record.iteration})"


def compressed_image_msg(stamp_ns: int, frame_id: str, jpeg: bytes) -> Any:
    """Returns a ``sensor_msgs/CompressedImage`` holding JPEG bytes."""
    return _CompressedImage(header=header(stamp_ns, frame_id), format="jpeg",
                            data=np.frombuffer(jpeg, dtype=np.uint8).copy())


def camera_info_msg(stamp_ns: int, frame_id: str, width_px: int, height_px: int, fx: float, fy: float,
                    cx: float, cy: float) -> Any:
    """Returns the ``sensor_msgs/CameraInfo`` of an undistorted pinhole camera."""
    return _CameraInfo(
        header=header(stamp_ns, frame_id), height=height_px, width=width_px, distortion_model="plumb_bob",
        d=np.zeros(5), k=np.array([fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]),
        r=np.array([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]),
        p=np.array([fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0]), binning_x=0, binning_y=0,
        roi=_RegionOfInterest(x_offset=0, y_offset=0, height=0, width=0, do_rectify=False))
