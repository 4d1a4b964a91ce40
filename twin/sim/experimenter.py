"""The simulated experimenter: lays out the twin's fruit, scale and light with their hands, as a person does.

Nothing here is a robot skill and nothing here moves the robot: the robot parks itself and holds out its hand by
trajectories (:class:`twin.sim.embodied.EmbodiedWorld`). Every change the experimenter makes is logged on
``emdb.lab``. A real setup replaces these calls by a person at a terminal (``docs/real-robot.md``); :meth:`home`
(teleporting the arms) is the simulator's own reset, used when a scene is built and by the conformance harness.
"""

from __future__ import annotations

import logging

from skills.base import SkillContext
from skills.geometry import find
from skills.hand import held_centre_m
from skills.kinematics import SIDES, Side, chain_joint_names
from skills.motion import chain_q, ready_configuration
from twin.sim.driver import PyBulletDriver
from twin.sim.reset import Arrangement, FruitPlacement
from twin.sim.scene import FruitSpec, Scene, move_scale, place_fruit, remove_fruits, spawn_fruit

#: Settling time after a layout, so fruit rest and the scale reads steadily.
SETTLE_S = 0.3
LOG = logging.getLogger("emdb.lab")


class SimExperimenter:
    """Builds layouts in a PyBullet scene.

    Args:
        scene: the scene.
        driver: its driver (grasps, joints, light).
        context: the skill context (kinematics and IK for putting a fruit in a hand).
    """

    def __init__(self, scene: Scene, driver: PyBulletDriver, context: SkillContext) -> None:
        self.scene = scene
        self.driver = driver
        self.context = context

    def home(self) -> None:
        """The simulator's reset of the robot: drops any grasp and teleports both arms to their parking poses."""
        self.driver.release_all()
        for side in SIDES:
            self.driver.reset_joints(chain_joint_names(side), ready_configuration(self.context, side))

    def lay_out(self, arrangement: Arrangement) -> None:
        """Clears the table, moves the scale, puts the arrangement's fruit down and sets the light (no settling)."""
        remove_fruits(self.scene)
        move_scale(self.scene, *arrangement.scale_xy_m)
        LOG.info("experimenter: cleared the table, scale at (%.3f, %.3f)", *arrangement.scale_xy_m)
        for placement in arrangement.fruits:
            self.add(placement)
        self.driver.set_button_light(arrangement.button_light)

    def rest_position(self, placement: FruitPlacement) -> tuple[float, float, float]:
        """Centre of a fruit resting on its spot's surface (table, scale plate or basket floor)."""
        scene = self.scene
        floor = {"scale": scene.scale_top_z_m, "basket_accept": scene.basket_floor_z_m,
                 "basket_reject": scene.basket_floor_z_m}.get(placement.spot, scene.table_top_z_m)
        return (placement.xy_m[0], placement.xy_m[1], floor + placement.spec.height_m / 2 + 0.001)

    def add(self, placement: FruitPlacement) -> str:
        """Creates the fruit of ``placement`` resting on its spot; returns its name."""
        name = spawn_fruit(self.scene, placement.spec, self.rest_position(placement))
        LOG.info("experimenter: put %s (%s, %.3f m) on %s at (%.3f, %.3f)", name, placement.spec.shape,
                 placement.spec.size_m, placement.spot, *placement.xy_m)
        return name

    def add_fruit(self, spec: FruitSpec, xy_m: tuple[float, float]) -> str:
        """Creates a fruit resting on the table at ``xy_m``."""
        return self.add(FruitPlacement(spec, "table", xy_m))

    def move(self, name: str, xy_m: tuple[float, float]) -> None:
        """Picks fruit ``name`` up by hand and sets it down upright on the table at ``xy_m``; lets it settle."""
        spec = self.scene.fruits[name][1]
        self.driver.unpin(name)
        place_fruit(self.scene, name, self.rest_position(FruitPlacement(spec, "table", xy_m)))
        LOG.info("experimenter: moved %s to (%.3f, %.3f) on the table", name, *xy_m)
        self.driver.advance(SETTLE_S)

    def place_in_hand(self, name: str, side: Side) -> None:
        """Puts fruit ``name`` into ``side``'s palm where the robot holds it out (a power grasp's position)."""
        fruit = find(self.driver.detect(), name)
        if fruit is None:
            raise KeyError(f"no fruit {name!r} to put into the {side} hand")
        palm = self.context.kinematics.chains[side].palm_pose(chain_q(self.context, side))
        place_fruit(self.scene, name, held_centre_m(palm.translation, palm.rotation[:, 0], fruit))
        LOG.info("experimenter: put %s into the %s hand", name, side)
