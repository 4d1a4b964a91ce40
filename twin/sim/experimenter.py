"""The simulated experimenter: lays out the twin's scene (teleporting objects), as a person does for the robot.

Nothing here is a robot skill: a real setup replaces these calls by an operator prompt (``docs/real-robot.md``).
"""

from __future__ import annotations

from skills.base import SkillContext, SkillFailure
from skills.geometry import closest_fruit, find, side_of
from skills.hand import held_centre_m
from skills.kinematics import SIDES, Side, chain_joint_names
from skills.motion import LIFT_FALLBACKS_M, ready_configuration, solve
from twin.sim.driver import PyBulletDriver
from twin.sim.reset import Arrangement, FruitPlacement
from twin.sim.scene import FruitSpec, Scene, move_scale, place_fruit, remove_fruits, spawn_fruit

#: Settling time after a layout, so fruit rest and the scale reads steadily.
SETTLE_S = 0.3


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
        """Drops any grasp and teleports both arms to their parking configurations."""
        self.driver.release_all()
        for side in SIDES:
            self.driver.reset_joints(chain_joint_names(side), ready_configuration(self.context, side))

    def arrange(self, arrangement: Arrangement) -> None:
        """Rebuilds the scene: robot parked, scale moved, fruit created, optional start grasp, light, settle."""
        self.home()
        remove_fruits(self.scene)
        move_scale(self.scene, *arrangement.scale_xy_m)
        for placement in arrangement.fruits:
            self.add(placement)
        if arrangement.hold_closest:
            closest = closest_fruit(self.driver.detect())
            assert closest is not None
            self.hold(closest.name, side_of(float(closest.position_m[1])))
        self.driver.set_button_light(arrangement.button_light)
        self.driver.advance(SETTLE_S)

    def rest_position(self, placement: FruitPlacement) -> tuple[float, float, float]:
        """Centre of a fruit resting on its spot's surface (table, scale plate or basket floor)."""
        scene = self.scene
        floor = {"scale": scene.scale_top_z_m, "basket_accept": scene.basket_floor_z_m,
                 "basket_reject": scene.basket_floor_z_m}.get(placement.spot, scene.table_top_z_m)
        return (placement.xy_m[0], placement.xy_m[1], floor + placement.spec.height_m / 2 + 0.001)

    def add(self, placement: FruitPlacement) -> str:
        """Creates the fruit of ``placement`` resting on its spot; returns its name."""
        return spawn_fruit(self.scene, placement.spec, self.rest_position(placement))

    def add_fruit(self, spec: FruitSpec, xy_m: tuple[float, float]) -> str:
        """Creates a fruit resting on the table at ``xy_m``."""
        return self.add(FruitPlacement(spec, "table", xy_m))

    def move(self, name: str, xy_m: tuple[float, float]) -> None:
        """Picks fruit ``name`` up by hand and sets it down upright on the table at ``xy_m``; lets it settle."""
        spec = self.scene.fruits[name][1]
        place_fruit(self.scene, name, self.rest_position(FruitPlacement(spec, "table", xy_m)))
        self.driver.advance(SETTLE_S)

    def hold(self, name: str, side: Side) -> bool:
        """Puts fruit ``name`` into ``side``'s palm (power grasp) at carry height above where it lies.

        Returns:
            False when no carry pose above the fruit is reachable (the fruit then stays where it is).
        """
        fruit = find(self.driver.detect(), name)
        assert fruit is not None
        motion = self.context.motion
        x, y = float(fruit.position_m[0]), float(fruit.position_m[1])
        for drop in LIFT_FALLBACKS_M:
            try:
                q = solve(self.context, side, (x, y, motion.carry_height_m - drop),
                          seed=ready_configuration(self.context, side))
            except SkillFailure:
                continue
            self.driver.reset_joints(chain_joint_names(side), q)
            palm = self.context.kinematics.chains[side].palm_pose(q)
            place_fruit(self.scene, name, held_centre_m(palm.translation, palm.rotation[:, 0], fruit))
            return self.driver.attach(side, name).ok
        return False
