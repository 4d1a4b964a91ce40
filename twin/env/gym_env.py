"""Gymnasium environment ``emdb/FruitShop-v0`` over any fruit-shop world (the paper's Table I actions)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from architecture.world_api import ObservationLike
from twin.env.factory import make_world
from twin.errors import ConfigError, check_int
from twin.world.base import World
from twin.world.config import WorldConfig
from twin.world.percept import PERCEPT_SIZE
from twin.world.policies import POLICY_NAMES
from twin.world.task import Stage, iteration_for_stage

ENV_ID = "emdb/FruitShop-v0"


class FruitShopEnv(gym.Env[np.ndarray, np.int64]):
    """The fruit-classification task as a Gymnasium environment.

    Actions are ``Discrete(8)`` in :data:`twin.world.policies.POLICY_NAMES` order; observations are the 10-D percept as
    float32. Reward is 1.0 on a correct classification (the classify sensor) and 0 otherwise; the episode
    terminates on a correct classification and is truncated after ``max_steps`` steps. The raw world state is in
    ``info["state"]``.

    Args:
        world: world name for :func:`twin.env.factory.make_world` (``"discrete"`` or ``"twin"``).
        stage: curriculum stage the world is held in (default: the final stage, scale on).
        max_steps: steps before truncation (the paper's 20-iteration cap).
        config: world constants.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, world: str = "discrete", stage: int = int(Stage.CLASSIFY), max_steps: int = 20,
                 config: WorldConfig | None = None) -> None:
        check_int("max_steps", max_steps, 1)
        if stage not in {int(s) for s in Stage}:
            raise ConfigError(f"stage={stage!r}: allowed {[int(s) for s in Stage]}")
        self.world_name = world
        self.config = config or WorldConfig()
        self.stage = Stage(stage)
        self.max_steps = max_steps
        self.action_space = spaces.Discrete(len(POLICY_NAMES))
        self.observation_space = spaces.Box(0.0, 1.0, shape=(PERCEPT_SIZE,), dtype=np.float32)
        self._world: World | None = None
        self._steps = 0

    def _make_world(self) -> World:
        world = make_world(self.world_name, self.config, self.np_random)
        world.set_iteration(iteration_for_stage(self.stage, self.config))
        return world

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Resets the world; ``seed`` re-seeds the environment's generator (same seed, same episode)."""
        super().reset(seed=seed)
        if self._world is None or seed is not None:
            if self._world is not None:
                self._world.close()
            self._world = self._make_world()
        self._steps = 0
        return self._convert(self._world.reset())

    def step(self, action: np.int64 | int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Executes the policy with index ``action``."""
        if self._world is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        if not self.action_space.contains(int(action)):
            raise ValueError(f"action={action!r}: allowed 0..{len(POLICY_NAMES) - 1}")
        observation = self._world.execute(POLICY_NAMES[int(action)])
        self._steps += 1
        percept, info = self._convert(observation)
        terminated = observation.sensors["classify"] >= 1.0
        reward = 1.0 if terminated else 0.0
        truncated = not terminated and self._steps >= self.max_steps
        return percept, reward, terminated, truncated, info

    def close(self) -> None:
        """Closes the underlying world."""
        if self._world is not None:
            self._world.close()
            self._world = None

    @staticmethod
    def _convert(observation: ObservationLike) -> tuple[np.ndarray, dict[str, Any]]:
        info = dict(observation.info)
        info["sensors"] = dict(observation.sensors)
        return observation.percept.astype(np.float32), info


def register_env() -> None:
    """Registers :data:`ENV_ID` with Gymnasium (idempotent)."""
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="twin.env.gym_env:FruitShopEnv")


# Registering is this module's one job (Gymnasium's convention: ``gymnasium.make("twin.env.gym_env:emdb/FruitShop-v0")``
# imports it); ``import twin`` does not import this module.
register_env()
