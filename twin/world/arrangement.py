"""Reset sampling on the twin's layout, shared by the PyBullet twin and the discrete world (``layout_name="twin"``).

Draw order (all from the run's generator): scale side and position; the number of collection fruits and, per
fruit, shape, size and a collision-free spot; the extra-fruit chance, its shape, size and spot; the
start-holding chance; the button light. Spot choices for the extra fruit are the discrete world's (centre spots
excluded in the place stage). Positions are planar REP-103 (x forward, y left); a world turns them into what it
stores (the twin: bodies in PyBullet; the discrete world: SIM polar coordinates via :mod:`twin.world.frames`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final, Generic, Literal, TypeVar

import numpy as np

from twin.world.config import ResetConfig
from twin.world.task import Stage
from twin.world.twin_layout import TwinLayout

FruitShape = Literal["sphere", "cylinder"]
Spot = Literal["centre_left", "centre_right", "basket_accept", "basket_reject", "scale", "table"]
#: Extra-fruit spots, in the discrete world's order (centre SIM-left, centre SIM-right, accept, reject, scale).
EXTRA_SPOTS: Final[tuple[Spot, ...]] = ("centre_left", "centre_right", "basket_accept", "basket_reject", "scale")
MAX_SPOT_TRIES: Final[int] = 200


@dataclass(frozen=True)
class FruitDraw:
    """A drawn fruit: its shape, largest dimension, spot kind and the planar position of its centre (REP-103)."""

    shape: FruitShape
    size_m: float
    spot: Spot
    xy_m: tuple[float, float]


FruitT = TypeVar("FruitT")


@dataclass(frozen=True)
class LayoutDraw(Generic[FruitT]):
    """A reset of the twin layout: as drawn here (``LayoutDraw[FruitDraw]``) or with the fruits' physical specs
    (the twin's ``Arrangement``, ``LayoutDraw[FruitPlacement]``).

    Attributes:
        scale_xy_m: scale centre.
        fruits: fruits in creation order.
        hold_closest: the robot starts holding the closest fruit.
        button_light: the light starts on.
    """

    scale_xy_m: tuple[float, float]
    fruits: tuple[FruitT, ...]
    hold_closest: bool
    button_light: bool


def centre_spot_xy(layout: TwinLayout, side: Literal["left", "right"]) -> tuple[float, float]:
    """Planar position of the centre spot on ``side`` of the midline (REP-103: left = +y)."""
    sign = 1.0 if side == "left" else -1.0
    return (layout.centre_distance_m * math.cos(layout.centre_angle_rad),
            sign * layout.centre_distance_m * math.sin(layout.centre_angle_rad))


def basket_xy(layout: TwinLayout, accept: bool) -> tuple[float, float]:
    """Planar position of the accept basket (robot's left, +y) or the reject basket (its right)."""
    return (layout.basket_x_m, layout.basket_lateral_m if accept else -layout.basket_lateral_m)


def spot_xy(spot: Spot, layout: TwinLayout, scale_xy: tuple[float, float]) -> tuple[float, float]:
    """Planar position of a named spot (``table`` and ``scale`` give the scale centre)."""
    if spot == "centre_left":  # the SIM's left = REP-103 +y
        return centre_spot_xy(layout, "left")
    if spot == "centre_right":
        return centre_spot_xy(layout, "right")
    if spot in ("basket_accept", "basket_reject"):
        return basket_xy(layout, spot == "basket_accept")
    return scale_xy


def _draw_shape_size(rng: np.random.Generator, layout: TwinLayout) -> tuple[FruitShape, float]:
    shape: FruitShape = "sphere" if rng.uniform() < layout.sphere_probability else "cylinder"
    return shape, float(rng.uniform(*layout.fruit_size_m))


def _clear(xy: tuple[float, float], radius: float, taken: list[tuple[float, float, float]],
           scale_xy: tuple[float, float], layout: TwinLayout) -> bool:
    gap = layout.fruit_clearance_m
    if xy[0] - radius < layout.table_front_x_m + gap:
        return False
    half = layout.scale_size_m / 2 + radius + gap
    if abs(xy[0] - scale_xy[0]) < half and abs(xy[1] - scale_xy[1]) < half:
        return False
    return all(math.hypot(xy[0] - x, xy[1] - y) >= radius + r + gap for x, y, r in taken)


def collection_xy(rng: np.random.Generator, layout: TwinLayout, radius: float,
                  taken: list[tuple[float, float, float]], scale_xy: tuple[float, float]) -> tuple[float, float]:
    """Draws a free spot of the collection area for a fruit of ``radius`` (``taken``: other fruits' x, y, radius).

    Up to :data:`MAX_SPOT_TRIES` draws; an exhausted search keeps the last draw.
    """
    xy = (0.0, 0.0)
    for _ in range(MAX_SPOT_TRIES):
        sign = 1.0 if rng.uniform() < 0.5 else -1.0
        distance = float(rng.uniform(*layout.collection_distance_m))
        angle = sign * float(rng.uniform(*layout.collection_angle_rad))
        xy = (distance * math.cos(angle), distance * math.sin(angle))
        if _clear(xy, radius, taken, scale_xy, layout):
            return xy
    return xy  # an exhausted search keeps the last draw (fruit may touch; physics separates them)


def draw_collection_fruits(rng: np.random.Generator, layout: TwinLayout, count: int,
                           taken: list[tuple[float, float, float]],
                           scale_xy: tuple[float, float]) -> list[FruitDraw]:
    """Draws ``count`` fruits on free spots of the collection area (``taken`` is extended with them)."""
    fruits = []
    for _ in range(count):
        shape, size = _draw_shape_size(rng, layout)
        xy = collection_xy(rng, layout, size / 2, taken, scale_xy)
        taken.append((xy[0], xy[1], size / 2))
        fruits.append(FruitDraw(shape, size, "table", xy))
    return fruits


def draw_layout(rng: np.random.Generator, reset: ResetConfig, layout: TwinLayout,
                stage: Stage) -> LayoutDraw[FruitDraw]:
    """Draws a reset of the twin layout (see the module docstring for the draw order)."""
    sign = 1.0 if rng.uniform() < 0.5 else -1.0
    scale_xy = (float(rng.uniform(*layout.scale_x_m)), sign * float(rng.uniform(*layout.scale_lateral_m)))
    taken: list[tuple[float, float, float]] = []
    fruits = draw_collection_fruits(rng, layout, int(rng.integers(0, reset.max_initial_fruits + 1)), taken,
                                    scale_xy)
    if rng.uniform() < reset.extra_fruit_probability:
        shape, size = _draw_shape_size(rng, layout)
        spots = EXTRA_SPOTS[2:] if stage == Stage.PLACE else EXTRA_SPOTS
        spot = spots[int(rng.integers(0, len(spots)))]
        fruits.append(FruitDraw(shape, size, spot, spot_xy(spot, layout, scale_xy)))
    hold = bool(rng.uniform() < reset.start_holding_probability) and bool(fruits)
    light = bool(rng.uniform() < reset.button_on_probability)
    return LayoutDraw(scale_xy, tuple(fruits), hold, light)
