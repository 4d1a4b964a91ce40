"""The twin's collision check: screening pairs by their boxes gives the exhaustive check's answer."""

from __future__ import annotations

import collections

import numpy as np

from skills.kinematics import SIDES, chain_joint_names
from tests.helpers import twin_world
from twin.sim.bullet import pb
from twin.sim.collision import boxes_apart, first_collision


def test_boxes_apart_only_beyond_the_distance() -> None:
    unit = np.array([[[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]]])
    others = np.array([[[1.1, 0.0, 0.0], [2.0, 1.0, 1.0]],  # 10 cm away along x
                       [[1.04, 0.0, 0.0], [2.0, 1.0, 1.0]],  # 4 cm: within 5 cm (+ the safety)
                       [[0.5, 0.5, 0.5], [2.0, 2.0, 2.0]],  # overlapping
                       [[0.0, 0.0, -2.0], [1.0, 1.0, -0.01]]])  # 1 cm below
    assert boxes_apart(unit, others, 0.05).tolist() == [[True, False, False, False]]
    assert boxes_apart(unit, others, -0.01).tolist() == [[True, True, False, True]]  # penetration: gap 0 + safety


def test_screened_check_answers_as_the_exhaustive_one_over_random_arm_poses() -> None:
    world = twin_world(seed=3)
    try:
        world.reset(3)
        scene, driver = world.scene, world.driver
        config = driver.config.motion
        generator = np.random.default_rng(11)
        joints = {side: [scene.joint_index[name] for name in chain_joint_names(side)] for side in SIDES}
        lower = {side: np.array([pb.getJointInfo(scene.robot, j, physicsClientId=scene.client)[8]
                                 for j in joints[side]]) for side in SIDES}
        upper = {side: np.array([pb.getJointInfo(scene.robot, j, physicsClientId=scene.client)[9]
                                 for j in joints[side]]) for side in SIDES}
        answers: collections.Counter[str] = collections.Counter()
        for _ in range(300):
            for side in SIDES:
                for index, value in zip(joints[side], generator.uniform(lower[side], upper[side]), strict=True):
                    pb.resetJointState(scene.robot, index, float(value), physicsClientId=scene.client)
            for allowed in ((), ("table",)):
                exhaustive = first_collision(scene, SIDES, allowed, config.collision_tolerance_m,
                                             config.clearance_m, screen_boxes=False)
                assert first_collision(scene, SIDES, allowed, config.collision_tolerance_m, config.clearance_m) \
                    == exhaustive
                answers[exhaustive.split(" ")[0] if exhaustive else "clear"] += 1
        # Random poses hit fixtures, the body, each other, and are sometimes clear: every branch was compared.
        assert answers["clear"] > 0 and sum(answers.values()) - answers["clear"] > 100, answers
    finally:
        world.close()
