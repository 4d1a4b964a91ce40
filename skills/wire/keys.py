"""The Zenoh key layout: ROS 2 names without their leading slash, as zenoh-bridge-ros2dds maps them.

A topic ``/joint_states`` is key ``joint_states``; a controller's ``/arm_left_controller/joint_trajectory`` is
``arm_left_controller/joint_trajectory``; services become queryables on their names; an action ``/<name>`` becomes
the queryables ``<name>/_action/send_goal``, ``get_result`` and ``cancel_goal`` and the publications
``<name>/_action/feedback`` and ``status`` (the bridge's ``route_action_srv``). The simulator's own controls (its
lockstep clock, contact monitor and reset, as Gazebo offers its world controls) live under ``sim/``; the lab beside
the robot (scale, light, the experimenter's hands) under ``lab/``; what a real TIAGo++ has no interface for and the
twin still serves (speech, the hands' attach service, the collision check) under ``emdb/``.
"""

from __future__ import annotations

from typing import Final

#: TIAGo++'s joint trajectory controllers and the joints each moves (the twin's hands have no movable joints).
CONTROLLERS: Final[dict[str, tuple[str, ...]]] = {
    "torso_controller": ("torso_lift_joint",),
    "head_controller": ("head_1_joint", "head_2_joint"),
    "arm_left_controller": tuple(f"arm_left_{i}_joint" for i in range(1, 8)),
    "arm_right_controller": tuple(f"arm_right_{i}_joint" for i in range(1, 8)),
    "hand_left_controller": ("hand_left_thumb_joint", "hand_left_index_joint", "hand_left_mrl_joint"),
    "hand_right_controller": ("hand_right_thumb_joint", "hand_right_index_joint", "hand_right_mrl_joint"),
}

JOINT_STATES: Final[str] = "joint_states"
TF: Final[str] = "tf"
TF_STATIC: Final[str] = "tf_static"
CLOCK: Final[str] = "clock"
ROBOT_DESCRIPTION: Final[str] = "robot_description"
#: What a perception node publishes: every object's class, pose and box size.
DETECTIONS: Final[str] = "perception/detections"
#: The lab beside the robot: its scale's reading, its button's light, and the experimenter's hands (a service a
#: person at a terminal answers on a real setup; each change is logged).
SCALE: Final[str] = "lab/scale/reading"
BUTTON_LIGHT: Final[str] = "lab/button/light"
LAB_EXPERIMENTER: Final[str] = "lab/experimenter"
LAB_OPS: Final[frozenset[str]] = frozenset(("lay_out", "add", "move_fruit", "place_in_hand", "place_fruit",
                                            "remove_objects", "set_button_light", "describe"))
#: The simulator's reset of the world (Gazebo's reset): the robot's home pose by teleport, a checkpoint restored.
SIM_RESET: Final[str] = "sim/reset"
SIM_RESET_OPS: Final[frozenset[str]] = frozenset(("home", "set_state"))
#: The robot's speech action (``/tts``, as TIAGo's TTS action server; a stand-in type, ``emdb_msgs/action/Say``).
TTS: Final[str] = "tts"
#: What the twin still serves under emdb/: the hands' attach service (until the fingers move, issue 28) and the
#: collision check.
GRASP: Final[str] = "emdb/grasp"
COLLISION_CHECK: Final[str] = "emdb/check_collision"
#: The simulator's controls: let simulated time pass (lockstep), and the objects its contact monitor lets be touched.
SIM_STEP: Final[str] = "sim/step"
SIM_ALLOWED_CONTACTS: Final[str] = "sim/allowed_contacts"
#: Realtime simulator only: pause (``std_msgs/Bool`` true) or resume the physics and its clock.
SIM_PAUSE: Final[str] = "sim/pause"
#: Each controller's trajectory action, ``/<controller>/follow_joint_trajectory``.
FOLLOW_JOINT_TRAJECTORY: Final[str] = "follow_joint_trajectory"
ACTION_QUERIES: Final[tuple[str, ...]] = ("send_goal", "get_result", "cancel_goal")
ACTION_TOPICS: Final[tuple[str, ...]] = ("feedback", "status")


def trajectory_key(controller: str) -> str:
    """The command topic of ``controller``."""
    return f"{controller}/joint_trajectory"


def controller_state_key(controller: str) -> str:
    """The state topic of ``controller`` (``~/controller_state`` of ros2_control's JointTrajectoryController)."""
    return f"{controller}/controller_state"


def action_key(controller: str, part: str) -> str:
    """The key of ``part`` (send_goal, get_result, cancel_goal, feedback, status) of ``controller``'s action."""
    return named_action_key(f"{controller}/{FOLLOW_JOINT_TRAJECTORY}", part)


def named_action_key(action: str, part: str) -> str:
    """The key of ``part`` of the action named ``action`` (``<action>/_action/<part>``, as the bridge maps it)."""
    if part not in ACTION_QUERIES + ACTION_TOPICS:
        raise ValueError(f"action part {part!r}: expected one of {', '.join(ACTION_QUERIES + ACTION_TOPICS)}")
    return f"{action}/_action/{part}"


def controller_of(joint: str) -> str | None:
    """The controller that moves ``joint``, or None."""
    for controller, joints in CONTROLLERS.items():
        if joint in joints:
            return controller
    return None
