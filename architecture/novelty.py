"""Novelty exploration: the novelty policy runs the next task policy of a shuffled round-robin queue."""

from __future__ import annotations

from typing import Any

import numpy as np


class NoveltyQueue:
    """A round-robin over ``policies``, reshuffled with the run's generator after each full pass.

    It is also reshuffled when the policy set changes (the reference's rule; the fruit shop's set is fixed).
    """

    def __init__(self, policies: tuple[str, ...]) -> None:
        self.policies = tuple(policies)
        self.queue: list[str] = []
        self._shuffled_for: tuple[str, ...] = ()

    def next_policy(self, rng: np.random.Generator) -> str:
        """Pops the next policy, reshuffling first when the queue is empty or the policy set changed."""
        if not self.queue or self._shuffled_for != self.policies:
            order = rng.permutation(len(self.policies))
            self.queue = [self.policies[int(i)] for i in order]
            self._shuffled_for = self.policies
        return self.queue.pop(0)

    def state_dict(self) -> dict[str, Any]:
        """The queue as plain values."""
        return {"policies": list(self.policies), "queue": list(self.queue), "shuffled_for": list(self._shuffled_for)}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restores :meth:`state_dict`."""
        self.policies = tuple(state["policies"])
        self.queue = list(state["queue"])
        self._shuffled_for = tuple(state["shuffled_for"])
