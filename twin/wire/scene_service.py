"""The served twin's scene operator: what the experimenter (or a person, on a real setup) does to the scene.

Requests arrive on ``emdb/scene`` as an op name and a JSON object; none is a robot skill. The conformance
suite's :class:`skills.operator.SceneOperator` ops (``home``, ``remove_objects``, ``place_fruit``,
``set_button_light``) and the run's experimenter ops (``arrange``, ``add``, ``reset_joints``, ``set_state``,
``describe``) call the same twin functions as the in-process world, in the same order.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from skills.kinematics import SIDES
from twin.sim.bullet import pb
from twin.sim.embodied import EmbodiedWorld
from twin.sim.reset import Arrangement, FruitPlacement
from twin.sim.scene import FruitSpec, remove_fruits, spawn_fruit


def placement_to_json(placement: FruitPlacement) -> dict[str, Any]:
    """A JSON object of ``placement``."""
    spec = placement.spec
    return {"shape": spec.shape, "size_m": spec.size_m, "mass_kg": spec.mass_kg, "spot": placement.spot,
            "xy_m": list(placement.xy_m)}


def placement_from_json(data: dict[str, Any]) -> FruitPlacement:
    """The :class:`FruitPlacement` of :func:`placement_to_json`'s object."""
    return FruitPlacement(FruitSpec(data["shape"], float(data["size_m"]), float(data["mass_kg"])), data["spot"],
                          (float(data["xy_m"][0]), float(data["xy_m"][1])))


def arrangement_to_json(arrangement: Arrangement) -> dict[str, Any]:
    """A JSON object of ``arrangement``."""
    return {"scale_xy_m": list(arrangement.scale_xy_m),
            "fruits": [placement_to_json(p) for p in arrangement.fruits],
            "hold_closest": arrangement.hold_closest, "button_light": arrangement.button_light}


def arrangement_from_json(data: dict[str, Any]) -> Arrangement:
    """The :class:`Arrangement` of :func:`arrangement_to_json`'s object."""
    return Arrangement((float(data["scale_xy_m"][0]), float(data["scale_xy_m"][1])),
                       tuple(placement_from_json(p) for p in data["fruits"]), bool(data["hold_closest"]),
                       bool(data["button_light"]))


class SceneService:
    """Carries out scene requests on a twin.

    Args:
        world: the served twin.
    """

    def __init__(self, world: EmbodiedWorld) -> None:
        self.world = world

    def handle(self, op: str, args: dict[str, Any]) -> str:
        """Carries out ``op`` with ``args``; returns its text answer ("" or a name or a JSON object).

        Raises:
            ValueError: an unknown op or bad arguments.
        """
        world = self.world
        try:
            if op == "home":
                world.experimenter.home()
            elif op == "remove_objects":
                self._remove(args.get("names"))
            elif op == "place_fruit":
                spec = FruitSpec(args["shape"], float(args["size_m"]), float(args["mass_kg"]))
                return spawn_fruit(world.scene, spec, [float(v) for v in args["position_m"]])
            elif op == "set_button_light":
                world.driver.set_button_light(bool(args["on"]))
            elif op == "arrange":
                world.arrange(arrangement_from_json(args))
            elif op == "add":
                return world.experimenter.add(placement_from_json(args))
            elif op == "move_fruit":
                world.experimenter.move(str(args["name"]), (float(args["xy_m"][0]), float(args["xy_m"][1])))
            elif op == "reset_joints":
                world.driver.reset_joints(tuple(args["names"]), np.array(args["positions"], dtype=np.float64))
            elif op == "set_state":
                world.set_state(args)
            elif op == "describe":
                return json.dumps(self.describe())
            else:
                raise ValueError(f"scene op {op!r}: expected home, remove_objects, place_fruit, set_button_light, "
                                 "arrange, add, move_fruit, reset_joints, set_state or describe")
        except (KeyError, TypeError) as error:
            raise ValueError(f"scene op {op!r}: bad arguments {args!r}: {error}") from error
        return ""

    def describe(self) -> dict[str, Any]:
        """The scene's fruits (specs, in creation order) and fixture geometry."""
        scene = self.world.scene
        return {"fruits": [{"name": name, "shape": spec.shape, "size_m": spec.size_m, "mass_kg": spec.mass_kg}
                           for name, (_, spec) in scene.fruits.items()],
                "fixture_xy_m": {k: list(v) for k, v in scene.fixture_xy_m.items()},
                "table_top_z_m": scene.table_top_z_m}

    def _remove(self, names: list[str] | None) -> None:
        world = self.world
        scene = world.scene
        doomed = set(scene.fruits if names is None else names)
        for side in SIDES:
            if world.driver.held_object(side) in doomed:
                world.driver.release(side)
        if names is None:
            remove_fruits(scene)
            return
        for name in doomed & set(scene.fruits):
            pb.removeBody(scene.fruits.pop(name)[0], physicsClientId=scene.client)
