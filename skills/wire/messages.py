"""ROS 2 messages on the wire: rosbags' Humble type store plus the definitions it lacks, and CDR codecs.

The payload of every Zenoh sample and query is a CDR-serialised ROS 2 message (with its 4-byte encapsulation
header), exactly what zenoh-bridge-ros2dds forwards between DDS and Zenoh (a service's or an action's request and
response are the CDR of the rosidl-generated ``_Request``/``_Response`` types, the goal UUID inside). ``control_msgs``
(FollowJointTrajectory and the controller state), ``action_msgs``' CancelGoal service and ``vision_msgs`` are not
in the rosbags store; their Humble definitions are registered from the ``.msg`` text shipped in ``skills/wire/msg``
(so they are CDR-compatible with a real robot's), as are the project's ``emdb_msgs`` (the simulator's controls and
the twin's remaining services).
"""

from __future__ import annotations

from functools import lru_cache
from importlib import resources
from typing import Any, Final

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from skills.errors import SkillsError

#: ``.msg`` file stem -> its full ROS type name, registered in this order (dependencies first).
CUSTOM_MESSAGES: Final[tuple[tuple[str, str], ...]] = (
    ("JointTrajectoryControllerState", "control_msgs/msg/JointTrajectoryControllerState"),
    ("JointTolerance", "control_msgs/msg/JointTolerance"),
    ("JointComponentTolerance", "control_msgs/msg/JointComponentTolerance"),
    ("FollowJointTrajectory_Goal", "control_msgs/action/FollowJointTrajectory_Goal"),
    ("FollowJointTrajectory_Result", "control_msgs/action/FollowJointTrajectory_Result"),
    ("FollowJointTrajectory_Feedback", "control_msgs/action/FollowJointTrajectory_Feedback"),
    ("FollowJointTrajectory_SendGoal_Request", "control_msgs/action/FollowJointTrajectory_SendGoal_Request"),
    ("FollowJointTrajectory_SendGoal_Response", "control_msgs/action/FollowJointTrajectory_SendGoal_Response"),
    ("FollowJointTrajectory_GetResult_Request", "control_msgs/action/FollowJointTrajectory_GetResult_Request"),
    ("FollowJointTrajectory_GetResult_Response", "control_msgs/action/FollowJointTrajectory_GetResult_Response"),
    ("FollowJointTrajectory_FeedbackMessage", "control_msgs/action/FollowJointTrajectory_FeedbackMessage"),
    ("CancelGoal_Request", "action_msgs/srv/CancelGoal_Request"),
    ("CancelGoal_Response", "action_msgs/srv/CancelGoal_Response"),
    ("Say_Goal", "emdb_msgs/action/Say_Goal"),
    ("Say_Result", "emdb_msgs/action/Say_Result"),
    ("Say_SendGoal_Request", "emdb_msgs/action/Say_SendGoal_Request"),
    ("Say_GetResult_Response", "emdb_msgs/action/Say_GetResult_Response"),
    ("ObjectHypothesis", "vision_msgs/msg/ObjectHypothesis"),
    ("ObjectHypothesisWithPose", "vision_msgs/msg/ObjectHypothesisWithPose"),
    ("BoundingBox3D", "vision_msgs/msg/BoundingBox3D"),
    ("Detection3D", "vision_msgs/msg/Detection3D"),
    ("Detection3DArray", "vision_msgs/msg/Detection3DArray"),
    ("ScaleReading", "emdb_msgs/msg/ScaleReading"),
    ("StepRequest", "emdb_msgs/msg/StepRequest"),
    ("StepReply", "emdb_msgs/msg/StepReply"),
    ("AllowedContacts", "emdb_msgs/msg/AllowedContacts"),
    ("GraspRequest", "emdb_msgs/msg/GraspRequest"),
    ("GraspReply", "emdb_msgs/msg/GraspReply"),
    ("CollisionQuery", "emdb_msgs/msg/CollisionQuery"),
    ("SceneRequest", "emdb_msgs/msg/SceneRequest"),
    ("SceneReply", "emdb_msgs/msg/SceneReply"),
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
ALLOWED_CONTACTS: Final[str] = "emdb_msgs/msg/AllowedContacts"
#: The FollowJointTrajectory action's types (``control_msgs/action/FollowJointTrajectory`` on a real robot).
FJT: Final[str] = "control_msgs/action/FollowJointTrajectory"
FJT_GOAL: Final[str] = f"{FJT}_Goal"
FJT_RESULT: Final[str] = f"{FJT}_Result"
FJT_FEEDBACK: Final[str] = f"{FJT}_Feedback"
SEND_GOAL_REQUEST: Final[str] = f"{FJT}_SendGoal_Request"
SEND_GOAL_RESPONSE: Final[str] = f"{FJT}_SendGoal_Response"
GET_RESULT_REQUEST: Final[str] = f"{FJT}_GetResult_Request"
GET_RESULT_RESPONSE: Final[str] = f"{FJT}_GetResult_Response"
FEEDBACK_MESSAGE: Final[str] = f"{FJT}_FeedbackMessage"
CANCEL_REQUEST: Final[str] = "action_msgs/srv/CancelGoal_Request"
CANCEL_RESPONSE: Final[str] = "action_msgs/srv/CancelGoal_Response"
GOAL_STATUS_ARRAY: Final[str] = "action_msgs/msg/GoalStatusArray"
#: The speech action (a stand-in for PAL's TTS action): its send_goal request and get_result response; the
#: send_goal response and get_result request have FollowJointTrajectory's layout (accepted + stamp; a UUID).
SAY_SEND_GOAL_REQUEST: Final[str] = "emdb_msgs/action/Say_SendGoal_Request"
SAY_GET_RESULT_RESPONSE: Final[str] = "emdb_msgs/action/Say_GetResult_Response"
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
    for stem, name in CUSTOM_MESSAGES:
        if name not in store.fielddefs:
            # rosbags files ``pkg/srv/Name`` under ``pkg/srv/msg/Name``: keep the ROS name (CDR has no type names)
            [definition] = get_types_from_msg(msg_text(stem), name).values()
            store.register({name: definition})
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
