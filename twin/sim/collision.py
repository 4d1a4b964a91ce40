"""Collision check of a robot configuration in the twin: moving arms vs fixtures, fruit, the robot body and each
other.

Uses ``getClosestPoints`` with a small penetration tolerance (``sim-stack.md`` section 1: position-only IK puts
the hand or elbow through the table in most cells, so every IK solution is checked before it is executed). A pair
whose axis-aligned boxes (``getAABB``, which contain the collision shapes with their margins) lie farther apart
than the query's distance is not queried: it cannot give a point, so the answer is the exhaustive one (a box costs
2 us, a closest-point query 5 us, and most of the ~100 pairs of a check are far apart).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Final

import numpy as np

from skills.collision_model import BODY_CHECK_FROM, CHECKED_ARM_LINKS
from skills.kinematics import SIDES, Side
from twin.sim.bullet import pb
from twin.sim.scene import Scene

OBSTACLES: Final[tuple[str, ...]] = ("table", "scale", "basket_accept", "basket_reject", "button")
#: Extra distance (m) two boxes must be apart, beyond the query's distance, before their pair is skipped.
BOX_SAFETY_M: Final[float] = 1e-3


def link_boxes(client: int, body: int, links: Sequence[int]) -> np.ndarray:
    """World-axis-aligned boxes of ``links`` of ``body`` as posed now: shape (len(links), 2, 3), min then max."""
    return np.array([pb.getAABB(body, link, physicsClientId=client) for link in links])


def body_box(client: int, body: int) -> np.ndarray:
    """The box (2, 3) around all links of ``body`` (base included) as posed now."""
    boxes = link_boxes(client, body, range(-1, pb.getNumJoints(body, physicsClientId=client)))
    return np.array([boxes[:, 0].min(axis=0), boxes[:, 1].max(axis=0)])


def boxes_apart(a: np.ndarray, b: np.ndarray, distance_m: float) -> np.ndarray:
    """For boxes ``a`` (n, 2, 3) and ``b`` (m, 2, 3): an (n, m) table, True where the two boxes are more than
    ``distance_m`` (+ :data:`BOX_SAFETY_M`) apart along an axis, so no two points of the shapes inside them are
    within ``distance_m`` of each other."""
    gap = max(distance_m, 0.0) + BOX_SAFETY_M
    a_min, a_max = a[:, None, 0], a[:, None, 1]
    b_min, b_max = b[None, :, 0], b[None, :, 1]
    apart: np.ndarray = np.any((a_min - b_max > gap) | (b_min - a_max > gap), axis=2)
    return apart


def first_collision(scene: Scene, moving: Sequence[Side], allowed: Sequence[str], tolerance_m: float,
                    clearance_m: float = 0.0, screen_boxes: bool = True) -> str:
    """Describes the first collision of the robot as it is posed now, or returns "".

    Args:
        scene: the scene, with the robot already set to the candidate configuration.
        moving: arms whose links are checked against fixtures and the robot body.
        allowed: fixture and fruit names that may be touched (the driver adds the held fruit).
        tolerance_m: allowed penetration between robot links (body, other arm).
        clearance_m: distance the moving arms keep from fixtures that are not allowed (closer is a collision).
        screen_boxes: skip the pairs whose boxes are apart (the same answer; False queries every pair).
    """
    robot, client, joints = scene.robot, scene.client, scene.joint_index
    threshold = -tolerance_m
    links = {side: [joints[f"arm_{side}_{i}_joint"] for i in CHECKED_ARM_LINKS] for side in SIDES}
    body_links = (-1, joints["torso_lift_joint"])
    bodies = [(name, scene.fixtures[name]) for name in OBSTACLES if name not in allowed]
    bodies += [(name, body) for name, (body, _) in scene.fruits.items() if name not in allowed]
    n_links = len(CHECKED_ARM_LINKS)
    if screen_boxes:
        arm_boxes = {side: link_boxes(client, robot, links[side]) for side in SIDES}
        obstacle_boxes = np.array([body_box(client, body) for _, body in bodies]).reshape(-1, 2, 3)
        near_obstacle = {side: ~boxes_apart(arm_boxes[side], obstacle_boxes, clearance_m) for side in moving}
        near_body = {side: ~boxes_apart(arm_boxes[side], link_boxes(client, robot, body_links), threshold)
                     for side in moving}
        near_arms = ~boxes_apart(arm_boxes["left"], arm_boxes["right"], threshold)
    else:
        near_obstacle = {side: np.ones((n_links, len(bodies)), dtype=bool) for side in moving}
        near_body = {side: np.ones((n_links, len(body_links)), dtype=bool) for side in moving}
        near_arms = np.ones((n_links, n_links), dtype=bool)
    for side in moving:
        for row, link in enumerate(links[side]):
            for column, (obstacle, body) in enumerate(bodies):
                if near_obstacle[side][row, column] and pb.getClosestPoints(
                        robot, body, clearance_m, linkIndexA=link, physicsClientId=client):
                    return f"arm_{side} link {link} comes within {clearance_m * 1000:.0f} mm of the {obstacle}"
            if link < joints[f"arm_{side}_{BODY_CHECK_FROM}_joint"]:
                continue
            for column, body_link in enumerate(body_links):
                if near_body[side][row, column] and pb.getClosestPoints(
                        robot, robot, threshold, linkIndexA=link, linkIndexB=body_link, physicsClientId=client):
                    return f"arm_{side} link {link} hits the robot body"
    for row, left in enumerate(links["left"]):
        for column, right in enumerate(links["right"]):
            if near_arms[row, column] and pb.getClosestPoints(robot, robot, threshold, linkIndexA=left,
                                                              linkIndexB=right, physicsClientId=client):
                return f"the arms hit each other (arm_left link {left}, arm_right link {right})"
    return ""
