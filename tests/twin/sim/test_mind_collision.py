"""The mind-side collision check (Pinocchio + coal from robot_description and the lab's scene model) agrees with
the twin's PyBullet check on random arm configurations among the furniture and the fruit."""

from __future__ import annotations

import numpy as np
import pytest

from skills.collision_model import CollisionModel, default_mesh_dirs, detected_fruit, pose_matrix, urdf_object
from skills.kinematics import chain_joint_names
from twin.sim.bullet import pb
from twin.sim.config import TwinConfig
from twin.sim.embodied import EmbodiedWorld
from twin.sim.scene import fixture_urdf_texts, robot_description
from twin.world.config import WorldConfig

pytestmark = pytest.mark.slow

CONFIGS_PER_ARM = 150
MIN_AGREEMENT = 0.97


def test_the_mind_side_check_agrees_with_the_twins() -> None:
    world = EmbodiedWorld(WorldConfig(), np.random.default_rng(0), TwinConfig(echo_speech=False))
    try:
        world.reset(3)
        scene, driver = world.scene, world.driver
        motion = world.twin_config.motion
        model = CollisionModel(robot_description(), default_mesh_dirs(), motion.collision_tolerance_m,
                               motion.clearance_m)
        texts = fixture_urdf_texts(scene.layout)
        obstacles = [urdf_object(name, texts[name], pose_matrix(*pb.getBasePositionAndOrientation(
            body, physicsClientId=scene.client))) for name, body in scene.fixtures.items()]
        obstacles += [detected_fruit(d) for d in driver.detect() if d.kind == "fruit"]
        state = driver.joint_state()
        measured = dict(zip(state.names, state.positions, strict=True))
        generator = np.random.default_rng(1)
        verdicts = []
        for side in ("left", "right"):
            names = chain_joint_names(side)
            limits = driver.joint_limits(names)
            for _ in range(CONFIGS_PER_ARM):
                q = generator.uniform(limits.lower, limits.upper)
                q[0] = measured[names[0]]
                twin = driver.check_collision(names, q) != ""
                mind = model.first_collision({**measured, **dict(zip(names, q, strict=True))}, (side,),
                                             obstacles) != ""
                verdicts.append((twin, mind))
        agreement = np.mean([a == b for a, b in verdicts])
        collisions = sum(a for a, _ in verdicts)
        assert 0.1 * len(verdicts) < collisions < 0.9 * len(verdicts)  # both answers occur
        assert agreement >= MIN_AGREEMENT, f"agreement {agreement:.3f} over {len(verdicts)} configurations"
    finally:
        world.close()
