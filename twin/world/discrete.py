"""The discrete-event fruit shop: objects in polar coordinates, the eight policies as instant state changes.

Behaviour follows the paper-era reference simulator (``reference-world.md`` sections 1-5); the bookkeeping and
reward rules live in :class:`twin.world.task.FruitShopTask`, shared with the embodied twin. The geometry is the
reference's (default) or the twin's (:mod:`twin.world.arrangement`, the same draws as the twin's reset).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from twin.world.arrangement import FruitDraw, basket_xy, centre_spot_xy, draw_collection_fruits, draw_layout
from twin.world.base import Observation, PolicyOutcome, TaskWorld
from twin.world.config import WorldConfig
from twin.world.frames import polar_from_xy, rep_xy, sim_polar
from twin.world.percept import FruitView, SceneView, encode_percept
from twin.world.task import FruitShopTask, Situation, Stage


@dataclass
class Fruit:
    """A fruit on the table (or in a basket, or held: held fruits keep their stored coordinates).

    Attributes:
        distance_m: planar distance from the robot.
        angle_rad: bearing, positive = robot's right (SIM convention).
        size_m: maximum dimension.
    """

    distance_m: float
    angle_rad: float
    size_m: float

    def to_dict(self) -> dict[str, float]:
        """The fields as a dict (what ``dataclasses.asdict`` gives, without its recursive copy: a checkpoint
        writes every fruit)."""
        return {"distance_m": self.distance_m, "angle_rad": self.angle_rad, "size_m": self.size_m}


@dataclass(frozen=True)
class FixedSpots:
    """Where the discrete world's policies put a fruit, in SIM polar coordinates (from the chosen layout).

    Attributes:
        centre_distance_m: distance of the two table-centre spots.
        centre_angle_rad: |angle| of the centre spots.
        basket_distance_m: distance of both baskets.
        accept_angle_rad: angle of the accept basket (negative = the robot's left).
        reject_angle_rad: angle of the reject basket.
    """

    centre_distance_m: float
    centre_angle_rad: float
    basket_distance_m: float
    accept_angle_rad: float
    reject_angle_rad: float


def fixed_spots(config: WorldConfig) -> FixedSpots:
    """The spots of ``config``'s layout: the reference's constants, or the twin layout's positions in SIM polar."""
    if config.layout_name == "twin":
        twin = config.twin_layout
        centre = sim_polar(*centre_spot_xy(twin, "right"))
        accept, reject = sim_polar(*basket_xy(twin, True)), sim_polar(*basket_xy(twin, False))
        return FixedSpots(centre[0], centre[1], accept[0], accept[1], reject[1])
    layout = config.layout
    return FixedSpots(layout.centre_distance_m, layout.centre_angle_rad, layout.basket_distance_m,
                      layout.accept_basket_angle_rad, layout.reject_basket_angle_rad)


class DiscreteEventWorld(TaskWorld):
    """The fast fruit-shop world used for the paper's experiments.

    With ``config.layout_name == "twin"`` it takes the twin's layout: the twin's reset sampling and spots, so its
    percepts follow the PyBullet twin's distribution (a memory learned here transfers; ``docs/design.md``).

    Args:
        config: world constants.
        rng: the run's generator (handed down; never a global RNG). A fresh seeded one is made if omitted.
    """

    def __init__(self, config: WorldConfig | None = None, rng: np.random.Generator | None = None) -> None:
        self.config = config or WorldConfig()
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.task = FruitShopTask(self.config)
        self.fruits: list[Fruit] = []
        self.held: int | None = None
        self.left_hand = False
        self.right_hand = False
        self.button_light = False
        self.scale_distance_m = 0.0
        self.scale_angle_rad = 0.0
        self.spots = fixed_spots(self.config)
        self._policies: dict[str, Callable[[], PolicyOutcome]] = {
            "pick_fruit": self._pick,
            "test_fruit": self._test,
            "accept_fruit": self._accept,
            "discard_fruit": self._discard,
            "change_hands": self._change_hands,
            "place_fruit": self._place,
            "ask_nicely": self._ask_nicely,
            "press_button": self._press_button,
        }

    # ----------------------------------------------------------------- World contract
    def reset(self, seed: int | None = None) -> Observation:
        """Randomises a new trial: the reference's draws in its order (scale, fruits, extra fruit, holding, button),
        or with ``layout_name="twin"`` the twin's (:func:`twin.world.arrangement.draw_layout`)."""
        self._reseed(seed)
        self._release()
        self.task.reset()
        if self.config.layout_name == "twin":
            self._reset_twin_layout()
        else:
            self._reset_reference_layout()
        return self._observe("reset", PolicyOutcome(True))

    def _reset_reference_layout(self) -> None:
        layout, reset = self.config.layout, self.config.reset
        rng = self.rng
        sx = rng.uniform(*layout.weighing_x_m)
        sy = rng.uniform(*layout.weighing_y_m)
        self.scale_distance_m, self.scale_angle_rad = polar_from_xy(sx, sy)
        self.fruits = [self._collection_fruit() for _ in range(int(rng.integers(0, reset.max_initial_fruits + 1)))]
        if rng.uniform() < reset.extra_fruit_probability:
            size = rng.uniform(*layout.fruit_size_m)
            spots = self._extra_fruit_spots()
            distance, angle = spots[int(rng.integers(0, len(spots)))]
            self.fruits.append(Fruit(distance, angle, size))
        if rng.uniform() < reset.start_holding_probability and self.fruits:
            self._grasp_closest()
        self.button_light = bool(rng.uniform() < reset.button_on_probability)

    def _reset_twin_layout(self) -> None:
        drawn = draw_layout(self.rng, self.config.reset, self.config.twin_layout, self.stage)
        self.scale_distance_m, self.scale_angle_rad = sim_polar(*drawn.scale_xy_m)
        self.fruits = [self._fruit_at(f) for f in drawn.fruits]
        if drawn.hold_closest:
            self._grasp_closest()
        self.button_light = drawn.button_light

    def close(self) -> None:
        """Nothing to release."""

    # ----------------------------------------------------------------- perception
    def closest_fruit_index(self) -> int | None:
        """Index of the closest fruit over all fruits (baskets and held included); ties go to the lowest index."""
        if not self.fruits:
            return None
        distances = [f.distance_m for f in self.fruits]
        return distances.index(min(distances))

    def situation(self) -> Situation:
        """What the preconditions look at now."""
        held: Literal["left", "right"] | None = None
        if self.held is not None:
            held = "left" if self.left_hand else "right"
        return Situation(held_side=held, held_size_m=None if self.held is None else self.fruits[self.held].size_m,
                         closest_fruit=self.closest_fruit_index(), fruit_count=len(self.fruits),
                         scale_on_left=self.scale_angle_rad <= 0.0)

    def on_centre_spot(self, fruit: Fruit) -> bool:
        """True when ``fruit`` sits exactly on one of the two table-centre spots."""
        tol = self.config.position_tolerance
        return (math.isclose(fruit.distance_m, self.spots.centre_distance_m, abs_tol=tol)
                and math.isclose(abs(fruit.angle_rad), self.spots.centre_angle_rad, abs_tol=tol))

    def scene_view(self) -> SceneView:
        """Returns what perception sees now."""
        index = self.closest_fruit_index()
        fruit = None if index is None else self.fruits[index]
        return SceneView(
            fruit=None if fruit is None else FruitView(fruit.distance_m, fruit.angle_rad, fruit.size_m),
            scale_distance_m=self.scale_distance_m,
            scale_angle_rad=self.scale_angle_rad,
            scale_active=self.task.scale_active,
            scale_state=self.task.scale_state,
            left_holding=self.left_hand,
            right_holding=self.right_hand,
            button_light=self.button_light,
            fruit_on_centre_spot=fruit is not None and self.on_centre_spot(fruit),
        )

    def _observe(self, policy: str, outcome: PolicyOutcome) -> Observation:
        view = self.scene_view()
        sensors = self.task.sensors(view)
        info = {"policy": policy, "success": outcome.success, "reason": outcome.reason,
                "stage": int(self.stage), "state": self.get_state()}
        return Observation(encode_percept(view, self.config.percept), sensors.as_dict(), info)

    # ----------------------------------------------------------------- helpers
    def _collection_fruit(self) -> Fruit:
        layout, rng = self.config.layout, self.rng
        x = rng.uniform(*layout.collection_x_m)
        y = rng.uniform(*layout.collection_y_m)
        size = rng.uniform(*layout.fruit_size_m)
        distance, angle = polar_from_xy(x, y)
        return Fruit(distance, angle, size)

    @staticmethod
    def _fruit_at(drawn: FruitDraw) -> Fruit:
        distance, angle = sim_polar(*drawn.xy_m)
        return Fruit(distance, angle, drawn.size_m)

    def _extra_fruit_spots(self) -> list[tuple[float, float]]:
        spots = self.spots
        baskets = [(spots.basket_distance_m, spots.accept_angle_rad),
                   (spots.basket_distance_m, spots.reject_angle_rad),
                   (self.scale_distance_m, self.scale_angle_rad)]
        if self.stage == Stage.PLACE:
            return baskets
        centre = [(spots.centre_distance_m, -spots.centre_angle_rad),
                  (spots.centre_distance_m, spots.centre_angle_rad)]
        return centre + baskets

    def _grasp_closest(self) -> None:
        closest = self.closest_fruit_index()
        assert closest is not None
        self._grasp(closest)

    def _grasp(self, index: int) -> None:
        self.held = index
        right = self.fruits[index].angle_rad > 0.0
        self.right_hand, self.left_hand = right, not right

    def _release(self) -> None:
        self.held = None
        self.left_hand = self.right_hand = False

    def _move_held(self, distance_m: float, angle_rad: float) -> None:
        assert self.held is not None
        fruit = self.fruits[self.held]
        fruit.distance_m, fruit.angle_rad = distance_m, angle_rad
        self._release()

    # ----------------------------------------------------------------- the eight policies' effects
    # Each runs only after FruitShopTask.precondition_failure found nothing in the way.
    def _pick(self) -> PolicyOutcome:
        index = self.closest_fruit_index()
        assert index is not None
        self._grasp(index)
        self.task.on_pick(index)
        return PolicyOutcome(True)

    def _test(self) -> PolicyOutcome:
        index = self.held
        assert index is not None
        self._move_held(self.scale_distance_m, self.scale_angle_rad)
        self.task.on_test(index, self.rng)
        return PolicyOutcome(True)

    def _sort(self, accept: bool) -> PolicyOutcome:
        spots = self.spots
        angle = spots.accept_angle_rad if accept else spots.reject_angle_rad
        if self.task.scale_active:
            tested = self.task.tested_fruit
            assert tested is not None
            fruit = self.fruits[tested]
            fruit.distance_m, fruit.angle_rad = spots.basket_distance_m, angle
            self.task.on_sort_from_scale(accept)
        else:
            self._move_held(spots.basket_distance_m, angle)
        return PolicyOutcome(True)

    def _accept(self) -> PolicyOutcome:
        return self._sort(accept=True)

    def _discard(self) -> PolicyOutcome:
        return self._sort(accept=False)

    def _change_hands(self) -> PolicyOutcome:
        assert self.held is not None
        self.left_hand, self.right_hand = self.right_hand, self.left_hand
        fruit = self.fruits[self.held]
        fruit.angle_rad = -fruit.angle_rad
        return PolicyOutcome(True)

    def _place(self) -> PolicyOutcome:
        spots = self.spots  # across the midline (SIM positive = right), for the other hand to pick
        angle = spots.centre_angle_rad if self.left_hand else -spots.centre_angle_rad
        self._move_held(spots.centre_distance_m, angle)
        return PolicyOutcome(True)

    def _ask_nicely(self) -> PolicyOutcome:
        count = int(self.rng.integers(1, self.config.reset.ask_nicely_max_fruits + 1))
        if self.config.layout_name == "twin":
            scale_xy = rep_xy(self.scale_distance_m, self.scale_angle_rad)
            drawn = draw_collection_fruits(self.rng, self.config.twin_layout, count, [], scale_xy)
            self.fruits = [self._fruit_at(f) for f in drawn]
        else:
            self.fruits = [self._collection_fruit() for _ in range(count)]
        self.rng.uniform()  # the reference always draws the extra-fruit chance, and adds none
        return PolicyOutcome(True)

    def _press_button(self) -> PolicyOutcome:
        self.button_light = not self.button_light
        return PolicyOutcome(True)

    # ----------------------------------------------------------------- state
    def get_state(self) -> dict[str, Any]:
        """Returns the full world state (fruits, hands, scale, button, task bookkeeping) as plain values."""
        return {
            "fruits": [f.to_dict() for f in self.fruits],
            "held": self.held,
            "left_hand": self.left_hand,
            "right_hand": self.right_hand,
            "button_light": self.button_light,
            "scale_distance_m": self.scale_distance_m,
            "scale_angle_rad": self.scale_angle_rad,
            "task": self.task.get_state(),
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Restores a state produced by :meth:`get_state` (the generator is restored by its owner)."""
        self.fruits = [Fruit(**f) for f in state["fruits"]]
        self.held = state["held"]
        self.left_hand = bool(state["left_hand"])
        self.right_hand = bool(state["right_hand"])
        self.button_light = bool(state["button_light"])
        self.scale_distance_m = float(state["scale_distance_m"])
        self.scale_angle_rad = float(state["scale_angle_rad"])
        self.task.set_state(state["task"])
