"""Collision check of a robot configuration in the twin: moving arms vs fixtures, fruit, the robot body and each
other.

Uses ``getClosestPoints`` with a small penetration tolerance (``sim-stack.md`` section 1: position-only IK puts
the hand or elbow through the table in most cells, so every IK solution is checked before it is executed).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Final

from skills.kinematics import SIDES, Side
from twin.sim.bullet import pb
from twin.sim.scene import Scene

#: Arm links (by joint number) checked against fixtures and the other arm; from ``arm_X_5`` on also vs the body.
CHECKED_ARM_LINKS: Final[tuple[int, ...]] = (3, 4, 5, 6, 7)
BODY_CHECK_FROM: Final[int] = 5
OBSTACLES: Final[tuple[str, ...]] = ("table", "scale", "basket_accept", "basket_reject", "button")


def first_collision(scene: Scene, moving: Sequence[Side], allowed: Sequence[str], tolerance_m: float,
                    clearance_m: float = 0.0) -> str:
    """Describes the first collision of the robot as it is posed now, or returns "".

    Args:
        scene: the scene, with the robot already set to the candidate configuration.
        moving: arms whose links are checked against fixtures and the robot body.
        allowed: fixture and fruit names that may be touched (the driver adds the held fruit).
        tolerance_m: allowed penetration between robot links (body, other arm).
        clearance_m: distance the moving arms keep from fixtures that are not allowed (closer is a collision).
    """
    robot, client, joints = scene.robot, scene.client, scene.joint_index
    threshold = -tolerance_m
    links = {side: [joints[f"arm_{side}_{i}_joint"] for i in CHECKED_ARM_LINKS] for side in SIDES}
    body_links = (-1, joints["torso_lift_joint"])
    bodies = [(name, scene.fixtures[name]) for name in OBSTACLES if name not in allowed]
    bodies += [(name, body) for name, (body, _) in scene.fruits.items() if name not in allowed]
    for side in moving:
        for link in links[side]:
            for obstacle, body in bodies:
                if pb.getClosestPoints(robot, body, clearance_m, linkIndexA=link, physicsClientId=client):
                    return f"arm_{side} link {link} comes within {clearance_m * 1000:.0f} mm of the {obstacle}"
            if link < joints[f"arm_{side}_{BODY_CHECK_FROM}_joint"]:
                continue
            for body_link in body_links:
                if pb.getClosestPoints(robot, robot, threshold, linkIndexA=link, linkIndexB=body_link,
                                       physicsClientId=client):
                    return f"arm_{side} link {link} hits the robot body"
    for left in links["left"]:
        for right in links["right"]:
            if pb.getClosestPoints(robot, robot, threshold, linkIndexA=left, linkIndexB=right,
                                   physicsClientId=client):
                return f"the arms hit each other (arm_left link {left}, arm_right link {right})"
    return ""
