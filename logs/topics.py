"""Topic names of an e-MDB bag and the message type each one carries (shared by recorder, reader, plot, replay)."""

from __future__ import annotations

from typing import Final

from logs.types import (
    CAMERA_INFO,
    CLOCK,
    COMPRESSED_IMAGE,
    EXECUTED_POLICY,
    JOINT_STATE,
    LOG,
    MARKER_ARRAY,
    MEMORY_EVENT,
    NAMED_VALUES,
    PERCEPT,
    SCENE_UPDATE,
    STRING,
    TF_MESSAGE,
    TRIAL_END,
)

ROBOT_DESCRIPTION: Final[str] = "/robot_description"
JOINT_STATES: Final[str] = "/joint_states"
TF: Final[str] = "/tf"
TF_STATIC: Final[str] = "/tf_static"
CLOCK_TOPIC: Final[str] = "/clock"
SCENE_MARKERS: Final[str] = "/scene/markers"
#: The scene as ``foxglove_msgs/msg/SceneUpdate`` (the markers restated as Foxglove entities).
SCENE_ENTITIES: Final[str] = "/scene/entities"
#: The robot as ``foxglove_msgs/msg/SceneUpdate``: an entity per link, meshes embedded.
ROBOT_MODEL: Final[str] = "/scene/robot"
CAMERA_IMAGE: Final[str] = "/xtion/rgb/image_raw/compressed"
CAMERA_INFO_TOPIC: Final[str] = "/xtion/rgb/camera_info"
ROSOUT: Final[str] = "/rosout"
RUN_METADATA: Final[str] = "/emdb/run_metadata"
PERCEPT_TOPIC: Final[str] = "/percept"
POLICY_TOPIC: Final[str] = "/executed_policy"
REWARD_SENSORS: Final[str] = "/reward_sensors"
REWARDS: Final[str] = "/rewards"
GOAL_ACTIVATIONS: Final[str] = "/activations/goals"
DRIVE_ACTIVATIONS: Final[str] = "/activations/drives"
POLICY_ACTIVATIONS: Final[str] = "/activations/policies"
NODE_COUNTS: Final[str] = "/node_counts"
MEMORY_EVENTS: Final[str] = "/memory_events"
TRIAL_END_TOPIC: Final[str] = "/trial_end"

#: Topics recorded on every run (discrete world and twin) and their message types.
COGNITIVE_TOPICS: Final[dict[str, str]] = {
    RUN_METADATA: STRING,
    ROSOUT: LOG,
    PERCEPT_TOPIC: PERCEPT,
    POLICY_TOPIC: EXECUTED_POLICY,
    REWARD_SENSORS: NAMED_VALUES,
    REWARDS: NAMED_VALUES,
    GOAL_ACTIVATIONS: NAMED_VALUES,
    DRIVE_ACTIVATIONS: NAMED_VALUES,
    POLICY_ACTIVATIONS: NAMED_VALUES,
    NODE_COUNTS: NAMED_VALUES,
    MEMORY_EVENTS: MEMORY_EVENT,
    TRIAL_END_TOPIC: TRIAL_END,
}
#: Topics recorded on twin runs only (physics frames and the robot model).
SCENE_TOPICS: Final[dict[str, str]] = {
    ROBOT_DESCRIPTION: STRING,
    JOINT_STATES: JOINT_STATE,
    TF: TF_MESSAGE,
    TF_STATIC: TF_MESSAGE,
    CLOCK_TOPIC: CLOCK,
    SCENE_MARKERS: MARKER_ARRAY,
    SCENE_ENTITIES: SCENE_UPDATE,
    ROBOT_MODEL: SCENE_UPDATE,
}
#: Topics of the head camera (twin runs with the camera on).
CAMERA_TOPICS: Final[dict[str, str]] = {
    CAMERA_IMAGE: COMPRESSED_IMAGE,
    CAMERA_INFO_TOPIC: CAMERA_INFO,
}
#: Topics offered transient local (depth 1), so a replay serves late subscribers as a latched publisher would.
LATCHED_TOPICS: Final[frozenset[str]] = frozenset({ROBOT_DESCRIPTION, TF_STATIC, RUN_METADATA, ROBOT_MODEL})
#: Every topic an e-MDB bag may hold.
ALL_TOPICS: Final[dict[str, str]] = {**SCENE_TOPICS, **CAMERA_TOPICS, **COGNITIVE_TOPICS}
#: The activation topics, keyed by what they hold (for plots).
ACTIVATION_TOPICS: Final[dict[str, str]] = {
    "goals": GOAL_ACTIVATIONS,
    "drives": DRIVE_ACTIVATIONS,
    "policies": POLICY_ACTIVATIONS,
}
