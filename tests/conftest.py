"""Shared fixtures."""

from __future__ import annotations

import numpy as np
import pytest

import architecture.runtime  # noqa: F401  (one thread per process before numpy work)
from twin.config import WorldConfig
from twin.discrete import DiscreteEventWorld, Fruit
from twin.gym_env import iteration_for_stage
from twin.task import Stage


def make_world(stage: Stage = Stage.CLASSIFY, seed: int = 0) -> DiscreteEventWorld:
    """A discrete world held in ``stage`` with an empty, deterministic scene (scale on the right)."""
    config = WorldConfig()
    world = DiscreteEventWorld(config, rng=np.random.default_rng(seed))
    world.set_iteration(iteration_for_stage(stage, config))
    world.fruits = []
    world.held = None
    world.left_hand = world.right_hand = False
    world.button_light = False
    world.scale_distance_m, world.scale_angle_rad = 0.6, 0.3
    return world


def fruit(angle_rad: float = 0.3, distance_m: float = 1.0, size_m: float = 0.05) -> Fruit:
    """A fruit in the collection area."""
    return Fruit(distance_m=distance_m, angle_rad=angle_rad, size_m=size_m)


@pytest.fixture
def world() -> DiscreteEventWorld:
    return make_world()
