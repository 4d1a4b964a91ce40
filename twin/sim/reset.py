"""Reset randomisation of the twin: the shared draws of :mod:`twin.world.arrangement`, given physical bodies.

The sampling itself (positions, shapes, sizes, spots, draw order) lives in the world layer so the discrete world
can take the same layout; here each drawn fruit only gets its mass from the layout's density.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from twin.sim.scene import FruitSpec, fruit_spec
from twin.world.arrangement import (
    EXTRA_SPOTS,
    FruitDraw,
    LayoutDraw,
    Spot,
    centre_spot_xy,
    draw_collection_fruits,
    draw_layout,
)
from twin.world.config import WorldConfig
from twin.world.task import Stage
from twin.world.twin_layout import TwinLayout

__all__ = ["EXTRA_SPOTS", "Arrangement", "FruitPlacement", "Spot", "centre_spot_xy", "collection_fruits",
           "draw_arrangement"]


@dataclass(frozen=True)
class FruitPlacement:
    """A fruit to create: its spec, the spot kind and the planar position of its centre (REP-103)."""

    spec: FruitSpec
    spot: Spot
    xy_m: tuple[float, float]


#: A full scene layout to apply at reset: the drawn layout with every fruit's physical spec.
Arrangement = LayoutDraw[FruitPlacement]


def _placement(fruit: FruitDraw, layout: TwinLayout) -> FruitPlacement:
    return FruitPlacement(fruit_spec(fruit.shape, fruit.size_m, layout.fruit_density_kg_m3), fruit.spot, fruit.xy_m)


def collection_fruits(rng: np.random.Generator, layout: TwinLayout, count: int,
                      taken: list[tuple[float, float, float]], scale_xy: tuple[float, float]) -> list[FruitPlacement]:
    """Draws ``count`` fruits on free spots of the collection area (``taken`` is extended with them)."""
    return [_placement(f, layout) for f in draw_collection_fruits(rng, layout, count, taken, scale_xy)]


def draw_arrangement(rng: np.random.Generator, config: WorldConfig, layout: TwinLayout, stage: Stage) -> Arrangement:
    """Draws a reset layout (:func:`twin.world.arrangement.draw_layout`) with the fruits' physical specs."""
    drawn = draw_layout(rng, config.reset, layout, stage)
    return Arrangement(drawn.scale_xy_m, tuple(_placement(f, layout) for f in drawn.fruits), drawn.hold_closest,
                       drawn.button_light)
