"""The served twin's lab and simulator resets: what the experimenter (or a person, on a real setup) does to the scene.

Requests arrive on ``lab/experimenter`` (the experimenter's hands: ``lay_out``, ``add``, ``move_fruit``,
``place_in_hand``, and the conformance operator's ``place_fruit``, ``remove_objects``, ``set_button_light``; and
``describe``) or ``sim/reset`` (the simulator's ``home`` and ``set_state``) as an op name and a JSON object; none
is a robot skill and none moves the robot, except the simulator's resets. They call the same twin functions as
the in-process world, in the same order.
"""

from __future__ import annotations

import json
from typing import Any

from skills.kinematics import SIDES
from skills.operator import FruitRequest
from skills.wire.keys import LAB_OPS, SIM_RESET_OPS
from twin.sim.bullet import pb
from twin.sim.conformance import SimOperator
from twin.sim.embodied import EmbodiedWorld
from twin.sim.reset import Arrangement, FruitPlacement
from twin.sim.scene import FruitSpec, fixture_urdf_texts, remove_fruits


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
        experimenter = world.experimenter
        try:
            if op == "home":
                experimenter.home()
            elif op == "set_state":
                world.set_state(args)
            elif op == "lay_out":
                experimenter.lay_out(arrangement_from_json(args))
            elif op == "add":
                return experimenter.add(placement_from_json(args))
            elif op == "move_fruit":
                experimenter.move(str(args["name"]), (float(args["xy_m"][0]), float(args["xy_m"][1])))
            elif op == "place_in_hand":
                side = str(args["side"])
                if side not in SIDES:
                    raise ValueError(f"place_in_hand side={side!r}: expected left or right")
                experimenter.place_in_hand(str(args["name"]), side)
            elif op == "remove_objects":
                self._remove(args.get("names"))
            elif op == "place_fruit":  # as the in-process operator: a fruit put in the air is held there
                request = FruitRequest(float(args["size_m"]), args["shape"], float(args["mass_kg"]))
                return SimOperator(world).place_fruit(request, [float(v) for v in args["position_m"]])
            elif op == "set_button_light":
                world.driver.set_button_light(bool(args["on"]))
            elif op == "describe":
                return json.dumps(self.describe())
            else:
                raise ValueError(f"scene op {op!r}: expected one of {', '.join(sorted(LAB_OPS | SIM_RESET_OPS))}")
        except (KeyError, TypeError, IndexError) as error:
            raise ValueError(f"scene op {op!r}: bad arguments {args!r}: {error}") from error
        return ""

    def describe(self) -> dict[str, Any]:
        """The scene's fruits (specs, in creation order) and fixture geometry: where the fixtures stand and, as the
        lab's scene model for a collision check on the mind's side, each fixture's URDF and pose."""
        scene = self.world.scene
        texts = fixture_urdf_texts(scene.layout)
        models = []
        for name, body in scene.fixtures.items():
            position, orientation = pb.getBasePositionAndOrientation(body, physicsClientId=scene.client)
            models.append({"name": name, "urdf": texts[name], "position_m": list(position),
                           "orientation_xyzw": list(orientation)})
        return {"fruits": [{"name": name, "shape": spec.shape, "size_m": spec.size_m, "mass_kg": spec.mass_kg}
                           for name, (_, spec) in scene.fruits.items()],
                "fixture_xy_m": {k: list(v) for k, v in scene.fixture_xy_m.items()},
                "table_top_z_m": scene.table_top_z_m, "fixture_models": models}

    def _remove(self, names: list[str] | None) -> None:
        if names is not None and (not isinstance(names, list) or not all(isinstance(n, str) for n in names)):
            raise ValueError(f"remove_objects names={names!r}: expected a list of fruit names or null")
        world = self.world
        scene = world.scene
        doomed = set(scene.fruits if names is None else names)
        for side in SIDES:
            if world.driver.held_object(side) in doomed:
                world.driver.release(side)
        for name in doomed:
            world.driver.unpin(name)  # an operator's hand holding it in the air lets go
        if names is None:
            remove_fruits(scene)
            return
        for name in doomed & set(scene.fruits):
            pb.removeBody(scene.fruits.pop(name)[0], physicsClientId=scene.client)
