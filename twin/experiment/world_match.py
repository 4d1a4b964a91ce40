"""Do two worlds give the same percepts? Samples from resets and scripted trials, compared field by field.

Used by the layout test (the discrete world on the twin layout against the PyBullet twin) and by the transfer
benchmark, to state how closely one world stands in for another before a memory moves between them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from twin.world.base import World
from twin.world.config import WorldConfig
from twin.world.percept import PERCEPT_FIELDS
from twin.world.scripted import ScriptedClassifier
from twin.world.task import Stage, iteration_for_stage

Samples = npt.NDArray[np.float64]


@dataclass(frozen=True)
class FieldMatch:
    """How one percept field compares between two sample sets.

    Attributes:
        field: the percept field.
        mean_a, mean_b: its mean in each set (normalised units).
        wasserstein: the 1-Wasserstein distance of the two empirical distributions (normalised units: the mean
            shift needed to turn one into the other; 0.01 of fruit_distance is 1.7 cm with the default bounds).
    """

    field: str
    mean_a: float
    mean_b: float
    wasserstein: float

    @property
    def mean_difference(self) -> float:
        """|mean_a - mean_b|."""
        return abs(self.mean_a - self.mean_b)


def reset_percepts(world: World, config: WorldConfig, seeds: range, stage: Stage = Stage.CLASSIFY) -> Samples:
    """The percept after ``world.reset(seed=s)`` for every seed (one row each), in curriculum ``stage``.

    ``config`` is the world's config (its stage thresholds place ``stage``).
    """
    world.set_iteration(iteration_for_stage(stage, config))
    return np.array([world.reset(seed=s).percept for s in seeds])


def scripted_percepts(world: World, config: WorldConfig, seeds: range, max_steps: int = 20,
                      stage: Stage = Stage.CLASSIFY) -> Samples:
    """Every percept the scripted classifier sees over one trial per seed (reset included), in ``stage``."""
    world.set_iteration(iteration_for_stage(stage, config))
    policy = ScriptedClassifier(config.percept)
    rows = []
    for seed in seeds:
        observation = world.reset(seed=seed)
        policy.reset()
        rows.append(observation.percept)
        for _ in range(max_steps):
            observation = world.execute(policy.act(observation))
            rows.append(observation.percept)
            if observation.sensors["classify"] >= 1.0:
                break
    return np.array(rows)


def compare_fields(a: Samples, b: Samples) -> list[FieldMatch]:
    """Per percept field: both means and the 1-Wasserstein distance (the area between the two empirical CDFs)."""
    matches = []
    for index, name in enumerate(PERCEPT_FIELDS):
        x, y = np.sort(a[:, index]), np.sort(b[:, index])
        grid = np.sort(np.concatenate([x, y]))
        cdf_x = np.searchsorted(x, grid[:-1], side="right") / x.size
        cdf_y = np.searchsorted(y, grid[:-1], side="right") / y.size
        distance = float(np.sum(np.abs(cdf_x - cdf_y) * np.diff(grid)))
        matches.append(FieldMatch(name, float(x.mean()), float(y.mean()), distance))
    return matches
