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


def native_layout(name: str) -> str:
    """The layout a world uses unless told otherwise: the twin's for the twins, the reference's for ``discrete``."""
    return "reference" if name == "discrete" else "twin"


def resolve_layout(name: str, config: WorldConfig) -> WorldConfig:
    """``config`` with its layout made explicit for world ``name`` ("" becomes :func:`native_layout`)."""
    return config if config.layout_name else dataclasses.replace(config, layout_name=native_layout(name))


def make_world(name: str, config: WorldConfig, rng: np.random.Generator,
               twin_config: TwinConfig | None = None) -> World:
    """Returns a new world called ``name`` built from ``config`` that draws from the run's generator ``rng``.

    ``twin_config`` overrides the twin's settings (physics, IK solver) for ``twin`` and ``twin-gui``; the twin's
    layout is ``config.twin_layout`` (one description for both worlds), so a ``twin_config`` must carry the same.

    Raises:
        ConfigError: ``name`` is not one of :data:`WORLD_NAMES`, ``twin-gui`` without a display, a twin world
            with ``config.layout_name`` other than ``twin``, or a ``twin_config`` whose layout differs from it.
    """
    if name == "discrete":
        return DiscreteEventWorld(config, rng=rng)
    if name in ("twin", "twin-gui"):
        if config.layout_name not in ("", "twin"):
            raise ConfigError(f"world.layout_name={config.layout_name!r}: the {name} world has only the 'twin' "
                              "layout")
        from twin.sim.embodied import EmbodiedWorld  # imports pybullet and pinocchio: only when asked for

        settings = twin_config or TwinConfig(layout=config.twin_layout)
        if settings.layout != config.twin_layout:
            raise ConfigError("twin.layout differs from world.twin_layout: the twin's layout is given once, in "
                              "world.twin_layout")
        if name == "twin-gui":
            settings = dataclasses.replace(settings, gui=True)
        return EmbodiedWorld(config, rng=rng, twin_config=settings)
    raise ConfigError(f"world={name!r}: unknown world; allowed: {', '.join(WORLD_NAMES)}")
