"""The Zenoh key layout: ROS 2 names without their leading slash, as zenoh-bridge-ros2dds maps them.

A topic ``/joint_states`` is key ``joint_states``; a controller's ``/arm_left_controller/joint_trajectory`` is
``arm_left_controller/joint_trajectory``; services become queryables on their names. What a real TIAGo++ has no
topic or service for (the simulator's lockstep clock, the hands' attach service, the scene operator) lives under
``emdb/``.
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
#: The setup's fake sensors.
SCALE: Final[str] = "scale/reading"
BUTTON_LIGHT: Final[str] = "button/light"
#: Services: speech (``std_msgs/String`` in, ``std_msgs/String`` out) and the rest of what has no real topic.
SAY: Final[str] = "emdb/say"
GRASP: Final[str] = "emdb/grasp"
COLLISION_CHECK: Final[str] = "emdb/check_collision"
SCENE: Final[str] = "emdb/scene"
STEP: Final[str] = "emdb/lockstep/step"
EXECUTE: Final[str] = "emdb/lockstep/execute"


def trajectory_key(controller: str) -> str:
    """The command topic of ``controller``."""
    return f"{controller}/joint_trajectory"


def controller_state_key(controller: str) -> str:
    """The state topic of ``controller`` (``~/controller_state`` of ros2_control's JointTrajectoryController)."""
    return f"{controller}/controller_state"


def controller_of(joint: str) -> str | None:
    """The controller that moves ``joint``, or None."""
    for controller, joints in CONTROLLERS.items():
        if joint in joints:
            return controller
    return None
