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
    EXECUTED_POLICY,
    JOINT_STATE,
    MEMORY_EVENT,
    NAMED_VALUES,
    PERCEPT,
    STRING,
    TF_MESSAGE,
    TRIAL_END,
    bag_typestore,
)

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
_NamedValues = _TYPES[NAMED_VALUES]
_MemoryEvent = _TYPES[MEMORY_EVENT]
_TrialEnd = _TYPES[TRIAL_END]

_EMPTY = np.zeros(0, dtype=np.float64)
#: Frame id of every pose in ``/tf`` (the contract's ``SceneFrame.poses`` are in frame ``world``).
WORLD_FRAME = "world"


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


def named_values_msg(iteration: int, trial: int, values: Mapping[str, float], stamp_ns: int) -> Any:
    """Returns a ``NamedValues`` message with the items of ``values`` in their mapping order."""
    return _NamedValues(header=header(stamp_ns), iteration=iteration, trial=trial, names=list(values),
                        values=_floats(list(values.values())) if values else _EMPTY.copy())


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
    """Returns the ``sensor_msgs/JointState`` of a frame (positions only; velocity and effort left empty)."""
    return _JointState(header=header(stamp_ns), name=list(frame.joint_names),
                       position=_floats(frame.joint_positions), velocity=_EMPTY, effort=_EMPTY)


def tf_msg(frame: FrameLike, stamp_ns: int) -> Any:
    """Returns the ``tf2_msgs/TFMessage`` of a frame: one transform ``world -> <name>`` per pose."""
    stamp = header(stamp_ns, WORLD_FRAME)
    transforms = []
    for name, (position, quat_xyzw) in frame.poses.items():
        transforms.append(_TransformStamped(
            header=stamp, child_frame_id=name,
            transform=_Transform(
                translation=_Vector3(x=float(position[0]), y=float(position[1]), z=float(position[2])),
                rotation=_Quaternion(x=float(quat_xyzw[0]), y=float(quat_xyzw[1]), z=float(quat_xyzw[2]),
                                     w=float(quat_xyzw[3])))))
    return _TFMessage(transforms=transforms)
