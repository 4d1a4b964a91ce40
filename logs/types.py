"""The bag typestore: ROS 2 Humble standard types plus the project's own messages from ``logs/msg/*.msg``.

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


def msg_text(name: str) -> str:
    """Returns the text of the shipped ``logs/msg/<name>.msg`` file.

    Raises:
        FileNotFoundError: ``name`` is not one of :data:`MSG_NAMES`' files.
    """
    return resources.files("logs").joinpath("msg", f"{name}.msg").read_text(encoding="utf-8")


@lru_cache(maxsize=1)
def bag_typestore() -> Typestore:
    """Returns the (cached, shared) typestore: ROS 2 Humble plus every type of :data:`MSG_NAMES`."""
    store = get_typestore(Stores.ROS2_HUMBLE)
    types = {}
    for name in MSG_NAMES:
        types.update(get_types_from_msg(msg_text(name), f"{MSG_PACKAGE}/msg/{name}"))
    store.register(types)
    return store
