"""ROS 2 messages on the wire: rosbags' Humble type store plus the definitions it lacks, and CDR codecs.

The payload of every Zenoh sample and query is a CDR-serialised ROS 2 message (with its 4-byte encapsulation
header), exactly what zenoh-bridge-ros2dds forwards between DDS and Zenoh. ``control_msgs`` and ``vision_msgs``
are not in the rosbags store; their Humble definitions are registered from the ``.msg`` text shipped in
``skills/wire/msg`` (so they are CDR-compatible with a real robot's), as are the project's ``emdb_msgs`` services.
"""

from __future__ import annotations

from functools import lru_cache
from importlib import resources
from typing import Any, Final

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from skills.errors import SkillsError

#: ``.msg`` file stem -> ROS package, registered in this order (dependencies first).
CUSTOM_MESSAGES: Final[tuple[tuple[str, str], ...]] = (
    ("JointTrajectoryControllerState", "control_msgs"),
    ("ObjectHypothesis", "vision_msgs"),
    ("ObjectHypothesisWithPose", "vision_msgs"),
    ("BoundingBox3D", "vision_msgs"),
    ("Detection3D", "vision_msgs"),
    ("Detection3DArray", "vision_msgs"),
    ("ScaleReading", "emdb_msgs"),
    ("StepRequest", "emdb_msgs"),
    ("StepReply", "emdb_msgs"),
    ("ExecuteRequest", "emdb_msgs"),
    ("ExecuteReply", "emdb_msgs"),
    ("GraspRequest", "emdb_msgs"),
    ("GraspReply", "emdb_msgs"),
    ("CollisionQuery", "emdb_msgs"),
    ("SceneRequest", "emdb_msgs"),
    ("SceneReply", "emdb_msgs"),
)

JOINT_STATE: Final[str] = "sensor_msgs/msg/JointState"
JOINT_TRAJECTORY: Final[str] = "trajectory_msgs/msg/JointTrajectory"
CONTROLLER_STATE: Final[str] = "control_msgs/msg/JointTrajectoryControllerState"
TF_MESSAGE: Final[str] = "tf2_msgs/msg/TFMessage"
CLOCK: Final[str] = "rosgraph_msgs/msg/Clock"
STRING: Final[str] = "std_msgs/msg/String"
BOOL: Final[str] = "std_msgs/msg/Bool"
DETECTIONS: Final[str] = "vision_msgs/msg/Detection3DArray"
SCALE_READING: Final[str] = "emdb_msgs/msg/ScaleReading"
STEP_REQUEST: Final[str] = "emdb_msgs/msg/StepRequest"
STEP_REPLY: Final[str] = "emdb_msgs/msg/StepReply"
EXECUTE_REQUEST: Final[str] = "emdb_msgs/msg/ExecuteRequest"
EXECUTE_REPLY: Final[str] = "emdb_msgs/msg/ExecuteReply"
GRASP_REQUEST: Final[str] = "emdb_msgs/msg/GraspRequest"
GRASP_REPLY: Final[str] = "emdb_msgs/msg/GraspReply"
COLLISION_QUERY: Final[str] = "emdb_msgs/msg/CollisionQuery"
SCENE_REQUEST: Final[str] = "emdb_msgs/msg/SceneRequest"
SCENE_REPLY: Final[str] = "emdb_msgs/msg/SceneReply"


class MalformedMessage(SkillsError):
    """A payload is not a CDR message of the expected type (the message names the type and the error)."""


def msg_text(stem: str) -> str:
    """Returns the text of the shipped ``skills/wire/msg/<stem>.msg`` file."""
    return resources.files("skills.wire").joinpath("msg", f"{stem}.msg").read_text(encoding="utf-8")


@lru_cache(maxsize=1)
def wire_typestore() -> Typestore:
    """Returns the (cached, shared) type store: ROS 2 Humble plus :data:`CUSTOM_MESSAGES`."""
    store = get_typestore(Stores.ROS2_HUMBLE)
    for stem, package in CUSTOM_MESSAGES:
        name = f"{package}/msg/{stem}"
        if name not in store.fielddefs:
            store.register(get_types_from_msg(msg_text(stem), name))
    return store


def message_class(type_name: str) -> Any:
    """Returns the rosbags dataclass of ``type_name`` (e.g. ``sensor_msgs/msg/JointState``)."""
    return wire_typestore().types[type_name]


def encode(message: object, type_name: str) -> bytes:
    """Serialises ``message`` (a rosbags dataclass of ``type_name``) to CDR bytes."""
    return bytes(wire_typestore().serialize_cdr(message, type_name))


def decode(payload: bytes, type_name: str) -> Any:
    """Deserialises CDR ``payload`` as ``type_name``.

    Raises:
        MalformedMessage: the payload does not decode as ``type_name``.
    """
    try:
        return wire_typestore().deserialize_cdr(payload, type_name)
    except Exception as error:  # rosbags raises assorted errors on short or garbled data
        raise MalformedMessage(f"payload of {len(payload)} bytes is not a {type_name}: {error}") from error
