"""The bag typestore: ROS 2 Humble standard types, the project's own messages from ``logs/msg/*.msg`` and Foxglove's
scene messages from ``logs/msg/foxglove_msgs/*.msg``.

The ``.msg`` files ship as package data and are registered from their text at run time, so a bag embeds their
definitions and any ROS 2 tool (or the independent ``mcap-ros2`` decoder) can read them without this package.
"""

from __future__ import annotations

from functools import lru_cache
from importlib import resources
from typing import Final

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

#: ROS package name of the project's own message types.
MSG_PACKAGE: Final[str] = "emdb_msgs"
#: The project's message names, one ``logs/msg/<name>.msg`` file each.
MSG_NAMES: Final[tuple[str, ...]] = ("Percept", "ExecutedPolicy", "NamedValue", "NamedValues", "MemoryEvent",
                                     "TrialEnd")
#: ROS package name of Foxglove's messages (``foxglove_msgs``, ROS 2 definitions).
FOXGLOVE_PACKAGE: Final[str] = "foxglove_msgs"
#: Foxglove's scene messages, one ``logs/msg/foxglove_msgs/<name>.msg`` file each (copied from the Foxglove SDK).
FOXGLOVE_NAMES: Final[tuple[str, ...]] = ("Color", "KeyValuePair", "ArrowPrimitive", "CubePrimitive",
                                          "SpherePrimitive", "CylinderPrimitive", "LinePrimitive",
                                          "TriangleListPrimitive", "TextPrimitive", "ModelPrimitive", "SceneEntity",
                                          "SceneEntityDeletion", "SceneUpdate")

PERCEPT: Final[str] = f"{MSG_PACKAGE}/msg/Percept"
EXECUTED_POLICY: Final[str] = f"{MSG_PACKAGE}/msg/ExecutedPolicy"
NAMED_VALUE: Final[str] = f"{MSG_PACKAGE}/msg/NamedValue"
NAMED_VALUES: Final[str] = f"{MSG_PACKAGE}/msg/NamedValues"
MEMORY_EVENT: Final[str] = f"{MSG_PACKAGE}/msg/MemoryEvent"
TRIAL_END: Final[str] = f"{MSG_PACKAGE}/msg/TrialEnd"

STRING: Final[str] = "std_msgs/msg/String"
JOINT_STATE: Final[str] = "sensor_msgs/msg/JointState"
TF_MESSAGE: Final[str] = "tf2_msgs/msg/TFMessage"
CLOCK: Final[str] = "rosgraph_msgs/msg/Clock"
MARKER_ARRAY: Final[str] = "visualization_msgs/msg/MarkerArray"
COMPRESSED_IMAGE: Final[str] = "sensor_msgs/msg/CompressedImage"
CAMERA_INFO: Final[str] = "sensor_msgs/msg/CameraInfo"
LOG: Final[str] = "rcl_interfaces/msg/Log"
SCENE_UPDATE: Final[str] = f"{FOXGLOVE_PACKAGE}/msg/SceneUpdate"


def msg_text(name: str, package: str = MSG_PACKAGE) -> str:
    """Returns the text of the shipped ``logs/msg/<name>.msg`` (``package`` emdb_msgs) or
    ``logs/msg/foxglove_msgs/<name>.msg`` (``package`` foxglove_msgs) file.

    Raises:
        FileNotFoundError: ``name`` is not one of :data:`MSG_NAMES`' (or :data:`FOXGLOVE_NAMES`') files.
    """
    folder = resources.files("logs").joinpath("msg")
    if package == FOXGLOVE_PACKAGE:
        folder = folder.joinpath(FOXGLOVE_PACKAGE)
    return folder.joinpath(f"{name}.msg").read_text(encoding="utf-8")


@lru_cache(maxsize=1)
def bag_typestore() -> Typestore:
    """Returns the (cached, shared) typestore: ROS 2 Humble plus every type of :data:`MSG_NAMES` and
    :data:`FOXGLOVE_NAMES`."""
    store = get_typestore(Stores.ROS2_HUMBLE)
    types = {}
    for name in MSG_NAMES:
        types.update(get_types_from_msg(msg_text(name), f"{MSG_PACKAGE}/msg/{name}"))
    for name in FOXGLOVE_NAMES:
        types.update(get_types_from_msg(msg_text(name, FOXGLOVE_PACKAGE), f"{FOXGLOVE_PACKAGE}/msg/{name}"))
    store.register(types)
    return store
