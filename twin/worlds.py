"""World factory: the one place that maps a world name to a concrete World."""

from __future__ import annotations

from typing import Final

import numpy as np

from twin.config import WorldConfig
from twin.discrete import DiscreteEventWorld
from twin.errors import ConfigError
from twin.world import World

WORLD_NAMES: Final[tuple[str, ...]] = ("discrete", "twin")


def make_world(name: str, config: WorldConfig, rng: np.random.Generator) -> World:
    """Returns a new world called ``name`` built from ``config`` that draws from the run's generator ``rng``.

    Raises:
        ConfigError: ``name`` is not one of :data:`WORLD_NAMES`.
    """
    if name == "discrete":
        return DiscreteEventWorld(config, rng=rng)
    if name == "twin":
        from twin.embodied import EmbodiedWorld  # imports pybullet and pinocchio: only when asked for

        return EmbodiedWorld(config, rng=rng)
    raise ConfigError(f"world={name!r}: unknown world; allowed: {', '.join(WORLD_NAMES)}")
