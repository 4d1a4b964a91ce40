"""Drives: activation = max(activation of inbound needs) x evaluation (``reference-architecture.md`` 2.1)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

from architecture.exactmath import exp
from architecture.nodes import Node


@dataclass
class Drive(Node):
    """A drive whose evaluation e in [0, 1] is set by its motivation (novelty: always 1).

    Attributes:
        evaluation: the current evaluation e.
        reward: the drive's own (sticky) reward, read only while no goal lists the drive.
    """

    kind: ClassVar[str] = "drive"
    evaluation: float = 1.0
    reward: float = 0.0

    def to_state(self) -> dict[str, Any]:
        return {**super().to_state(), "evaluation": self.evaluation, "reward": self.reward}

    def _restore(self, state: dict[str, Any]) -> None:
        self.evaluation, self.reward = float(state["evaluation"]), float(state["reward"])


def exponential_evaluation(x: float, min_eval: float, rate: float) -> float:
    """``DriveExponential``: e = (1 - min_eval) exp(-rate x) + min_eval for x >= 0, 0 at x ~ 1, 1 for x < 0."""
    if x < 0.0:
        return 1.0
    if math.isclose(x, 1.0):
        return 0.0
    return (1.0 - min_eval) * exp(-rate * x) + min_eval


@dataclass
class ExponentialDrive(Drive):
    """A mission drive fed by one reward sensor.

    The reward is sticky: 1 when the evaluation drops, 0 when it rises, unchanged otherwise; reading it does not
    reset it.
    """

    kind: ClassVar[str] = "exponential_drive"
    sensor: str = ""
    min_eval: float = 0.8
    rate: float = 5.0

    def observe(self, x: float, *, initial: bool = False) -> int:
        """Updates e from sensor value ``x``; returns -1 (e dropped), +1 (rose) or 0.

        With ``initial`` the evaluation is set without a change (the first reading of the run).
        """
        new = exponential_evaluation(x, self.min_eval, self.rate)
        old, self.evaluation = self.evaluation, new
        if initial or new == old:
            return 0
        self.reward = 1.0 if new < old else 0.0
        return -1 if new < old else 1

    @property
    def satisfied(self) -> bool:
        """True when the evaluation is (close to) 0."""
        return math.isclose(self.evaluation, 0.0, abs_tol=1e-12)

    def to_state(self) -> dict[str, Any]:
        return {**super().to_state(), "sensor": self.sensor, "min_eval": self.min_eval, "rate": self.rate}

    def _restore(self, state: dict[str, Any]) -> None:
        super()._restore(state)
        self.sensor, self.min_eval, self.rate = state["sensor"], float(state["min_eval"]), float(state["rate"])
