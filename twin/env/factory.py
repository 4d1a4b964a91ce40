"""World factory: the one place that maps a world name to a concrete World."""

from __future__ import annotations

import dataclasses
from typing import Final

import numpy as np

from twin.errors import ConfigError
from twin.sim.config import TwinConfig
from twin.world.base import World
from twin.world.config import WorldConfig
from twin.world.discrete import DiscreteEventWorld

#: ``twin`` runs the PyBullet twin headless (DIRECT); ``twin-gui`` opens its window (needs a display).
WORLD_NAMES: Final[tuple[str, ...]] = ("discrete", "twin", "twin-gui")


def make_world(name: str, config: WorldConfig, rng: np.random.Generator,
               twin_config: TwinConfig | None = None) -> World:
    """Returns a new world called ``name`` built from ``config`` that draws from the run's generator ``rng``.

    ``twin_config`` overrides the twin's settings (layout, physics, IK solver) for ``twin`` and ``twin-gui``.

    Raises:
        ConfigError: ``name`` is not one of :data:`WORLD_NAMES`, or ``twin-gui`` without a display.
    """
    if name == "discrete":
        return DiscreteEventWorld(config, rng=rng)
    if name in ("twin", "twin-gui"):
        from twin.sim.embodied import EmbodiedWorld  # imports pybullet and pinocchio: only when asked for

        settings = twin_config or TwinConfig()
        if name == "twin-gui":
            settings = dataclasses.replace(settings, gui=True)
        return EmbodiedWorld(config, rng=rng, twin_config=settings)
    raise ConfigError(f"world={name!r}: unknown world; allowed: {', '.join(WORLD_NAMES)}")
