"""The World contract seen by the architecture, and the base every fruit-shop world builds on.

``World`` is :class:`architecture.world_api.WorldLike`, the one definition of the contract (re-exported here).

``reset`` and ``execute`` return an :class:`Observation`. :class:`TaskWorld` is what every world built on
:class:`twin.world.task.FruitShopTask` shares: the curriculum stage and the policy dispatch. A world provides its
policies' effects (a table from policy name to a callable), its :class:`Situation` and its observation;
:meth:`TaskWorld.execute` checks the name, asks the task layer for the precondition, and runs the effect only when
nothing is in the way.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from architecture.world_api import WorldLike as World
from twin.world.percept import Percept
from twin.world.policies import check_policy
from twin.world.task import FruitShopTask, Situation, Stage


@dataclass(frozen=True)
class Observation:
    """What a world reports after a reset or a policy.

    Attributes:
        percept: the 10-D normalised percept (``twin.world.percept.PERCEPT_FIELDS`` order).
        sensors: reward sensors keyed ``place``, ``classify``, ``progress``.
        info: raw world state and the outcome of the last policy (``policy``, ``success``, ``reason``).
    """

    percept: Percept
    sensors: dict[str, float]
    info: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class PolicyOutcome:
    """Result of one policy: whether its precondition (and, on the twin, its skill) held, and why not."""

    success: bool
    reason: str = ""


class TaskWorld:
    """Base of the fruit-shop worlds (subclasses set ``task``, ``rng`` and ``_policies`` in ``__init__``)."""

    task: FruitShopTask
    rng: np.random.Generator
    _policies: Mapping[str, Callable[[], PolicyOutcome]]

    @property
    def stage(self) -> Stage:
        """The curriculum stage of the current iteration."""
        return self.task.stage

    def set_iteration(self, iteration: int) -> None:
        """Sets the global iteration count (curriculum stage)."""
        self.task.set_iteration(iteration)

    def _reseed(self, seed: int | None) -> None:
        """Re-makes the world's generator from ``seed`` (a reset with a seed); None keeps the run's generator."""
        if seed is not None:
            self.rng = np.random.default_rng(seed)

    def execute(self, policy: str) -> Observation:
        """Runs ``policy``; an unmet precondition changes nothing and reports ``success=False`` with the reason.

        Raises:
            PolicyError: ``policy`` is not one of the eight task policies.
        """
        effect = self._policies[check_policy(policy)]
        reason = self.task.precondition_failure(policy, self.situation())
        outcome = PolicyOutcome(False, reason) if reason else effect()
        return self._observe(policy, outcome)

    def situation(self) -> Situation:
        """What the preconditions look at now (each world computes it from its own state)."""
        raise NotImplementedError

    def _observe(self, policy: str, outcome: PolicyOutcome) -> Observation:
        raise NotImplementedError


__all__ = ["Observation", "PolicyOutcome", "TaskWorld", "World"]
