"""What every world built on :class:`twin.task.FruitShopTask` shares: the curriculum stage and policy dispatch.

A world provides its policies' effects (a table from policy name to a callable), its :class:`Situation` and its
observation; :meth:`TaskWorld.execute` checks the name, asks the task layer for the precondition, and runs the
effect only when nothing is in the way.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from twin.policies import check_policy
from twin.task import FruitShopTask, Situation, Stage
from twin.world import Observation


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
