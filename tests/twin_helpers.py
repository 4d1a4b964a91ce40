"""Shared builders for the twin tests: a quiet twin world and matching twin / discrete situations."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from twin.config import WorldConfig
from twin.discrete import DiscreteEventWorld, Fruit
from twin.embodied import EmbodiedWorld
from twin.gym_env import iteration_for_stage
from twin.scene import fruit_spec
from twin.task import Stage
from twin.twin_config import TwinConfig
from twin.twin_reset import Arrangement, FruitPlacement

SimSide = Literal["left", "right"]


def twin_world(seed: int = 0, stage: Stage = Stage.CLASSIFY) -> EmbodiedWorld:
    """A headless twin held in ``stage`` that does not print speech."""
    world = EmbodiedWorld(WorldConfig(), np.random.default_rng(seed), TwinConfig(echo_speech=False))
    world.set_iteration(iteration_for_stage(stage, world.config))
    return world


@dataclass(frozen=True)
class Situation:
    """A semantic scene: one fruit on the table on ``fruit_side`` and the scale on ``scale_side``.

    Sides are the robot's (SIM convention: right = positive angle; REP-103: right = -y).
    """

    fruit_side: SimSide
    scale_side: SimSide
    size_m: float = 0.06
    button_light: bool = False


def _sign(side: SimSide) -> float:
    return 1.0 if side == "right" else -1.0


def arrange_discrete(world: DiscreteEventWorld, situation: Situation) -> None:
    """Lays ``situation`` out in the discrete world (collection fruit at 1.0 m, scale at 0.6 m)."""
    world.task.reset()
    world.fruits = [Fruit(1.0, _sign(situation.fruit_side) * 0.3, situation.size_m)]
    world.held = None
    world.left_hand = world.right_hand = False
    world.button_light = situation.button_light
    world.scale_distance_m, world.scale_angle_rad = 0.6, _sign(situation.scale_side) * 0.4


def arrange_twin(world: EmbodiedWorld, situation: Situation) -> None:
    """Lays ``situation`` out in the twin (collection fruit at 0.66 m, scale inside its reachable band)."""
    world.task.reset()
    layout = world.twin_config.layout
    fruit_y = -_sign(situation.fruit_side)  # REP-103: the robot's right is -y
    angle = 0.6
    fruit_xy = (0.66 * math.cos(angle), fruit_y * 0.66 * math.sin(angle))
    scale_xy = (float(np.mean(layout.scale_x_m)), -_sign(situation.scale_side) * float(np.mean(layout.scale_lateral_m)))
    spec = fruit_spec("sphere", situation.size_m, layout.fruit_density_kg_m3)
    world.arrange(Arrangement(scale_xy, (FruitPlacement(spec, "table", fruit_xy),), False, situation.button_light))


def discrete_world(stage: Stage = Stage.CLASSIFY) -> DiscreteEventWorld:
    """A discrete world held in ``stage``."""
    config = WorldConfig()
    world = DiscreteEventWorld(config, rng=np.random.default_rng(0))
    world.set_iteration(iteration_for_stage(stage, config))
    return world
