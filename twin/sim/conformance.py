"""The twin's side of the driver conformance suite: its :class:`SimOperator` and the factory
``twin.sim.conformance:factory`` (``pytest --driver twin.sim.conformance:factory``, ``emdb check-driver``).

The operator is the simulated experimenter: it teleports fruits and the arms, as a person arranges a real setup.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Final

import numpy as np

from skills.operator import DriverUnderTest, FruitRequest
from twin.sim.config import TwinConfig
from twin.sim.embodied import EmbodiedWorld
from twin.sim.scene import FruitSpec, place_fruit, remove_fruits, spawn_fruit
from twin.world.config import WorldConfig

#: A fruit whose bottom is within this of the table or the scale plate rests there; otherwise it is pinned.
RESTING_M: Final[float] = 0.003


class SimOperator:
    """Arranges an :class:`EmbodiedWorld`'s scene for the suite (no person needed).

    A fruit placed in the air is held there by a fixed constraint to the world until it is grasped or removed.
    """

    def __init__(self, world: EmbodiedWorld) -> None:
        self.world = world

    @property
    def needs_person(self) -> bool:
        """The simulator answers every request."""
        return False

    def home(self) -> None:
        """Drops any grasp and teleports both arms to their parking configurations."""
        self.world.experimenter.home()

    def remove_objects(self, names: Sequence[str] | None = None) -> None:
        """Deletes the named fruits (all when None); the remaining fruits are recreated where they are, so their
        names are renumbered (``fruit_<i>`` follows creation order)."""
        driver, scene = self.world.driver, self.world.scene
        keep = [] if names is None else [(spec, d.position_m) for d in driver.detect()
                                         if d.name in scene.fruits and d.name not in names
                                         for spec in (scene.fruits[d.name][1],)]
        driver.release_all()
        remove_fruits(scene)
        for spec, position in keep:
            place_fruit(scene, spawn_fruit(scene, spec, position), position)

    def place_fruit(self, fruit: FruitRequest, position_m: Sequence[float]) -> str:
        """Creates the fruit with its centre at ``position_m`` (at rest; in the air it is pinned there)."""
        spec = FruitSpec(fruit.shape, fruit.size_m, fruit.mass_kg)
        name = spawn_fruit(self.world.scene, spec, position_m)
        place_fruit(self.world.scene, name, position_m)
        resting = abs(self.world.scene.table_top_z_m + spec.height_m / 2 - float(position_m[2])) <= RESTING_M
        if not resting and not self._on_scale(spec, position_m):
            self.world.driver.pin(name)
        return name

    def _on_scale(self, spec: FruitSpec, position_m: Sequence[float]) -> bool:
        return abs(self.world.scene.scale_top_z_m + spec.height_m / 2 - float(position_m[2])) <= RESTING_M

    def set_button_light(self, on: bool) -> None:
        """Sets the light."""
        self.world.driver.set_button_light(on)


def factory() -> DriverUnderTest:
    """A headless twin (no fruit, arms parked) with its operator."""
    world = EmbodiedWorld(WorldConfig(), np.random.default_rng(0), TwinConfig(echo_speech=False))
    return DriverUnderTest(world.driver, SimOperator(world), world.close)
