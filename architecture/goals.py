"""Goal classes (``reference-architecture.md`` 2.2) and their reward rules.

Activation (computed in :mod:`architecture.activation`): the max of the inbound drives' activations and
attenuation x each inbound goal's activation; an unlearned effect goal is at least 0.5 + 0.5 (1 - C).
Rewards are asked for only when the goal was active before the action.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt

from architecture.config import LearningConfig
from architecture.nodes import History, Node, PNode
from architecture.store_api import ClassStore


@dataclass(frozen=True)
class RewardContext:
    """What a goal's reward rule may look at for one step.

    Attributes:
        old_x: perception before the action.
        new_x: perception after it.
        changed: some component differs by more than the change tolerance.
        new_probs: every perceptual class evaluated at ``new_x`` (one batched call, before any update).
        old_activations: the activation snapshot taken before the action.
        pnodes: the memory's P-nodes by name.
        store: the perceptual classes (goals add their points here).
        learning: cycle constants.
    """

    old_x: npt.NDArray[np.float64]
    new_x: npt.NDArray[np.float64]
    changed: bool
    new_probs: npt.NDArray[np.float64]
    old_activations: Mapping[str, float]
    pnodes: Mapping[str, PNode]
    store: ClassStore
    learning: LearningConfig


@dataclass
class Goal(Node):
    """Base goal: never rewarded (``GoalDummy``), no confidence."""

    kind: ClassVar[str] = "dummy_goal"

    @property
    def confidence(self) -> float:
        """Confidence C of the goal's space (0 when it has none)."""
        return 0.0

    @property
    def learned(self) -> bool:
        """Whether the goal counts as learned."""
        return False

    @property
    def class_id(self) -> int:
        """The perceptual class of the goal (-1: none)."""
        return -1

    def reward(self, ctx: RewardContext) -> float:
        """Returns the reward for the step in ``ctx`` (and updates the goal's own space if it has one)."""
        return 0.0

    def on_drive_change(self, decreased: bool) -> None:
        """Called when an inbound drive's evaluation changes (True = it dropped)."""


@dataclass
class MotiveGoal(Goal):
    """``GoalMotiven`` (the novelty goal): a flag set when the drive's evaluation drops, consumed on read."""

    kind: ClassVar[str] = "motive_goal"
    drive_flag: float = 0.0

    def on_drive_change(self, decreased: bool) -> None:
        self.drive_flag = 1.0 if decreased else 0.0

    def reward(self, ctx: RewardContext) -> float:
        value, self.drive_flag = self.drive_flag, 0.0
        return value

    def to_state(self) -> dict[str, Any]:
        return {**super().to_state(), "drive_flag": self.drive_flag}

    def _restore(self, state: dict[str, Any]) -> None:
        self.drive_flag = float(state["drive_flag"])


@dataclass
class LearnedSpaceGoal(Goal):
    """``GoalLearnedSpace``: a goal with its own perceptual class of rewarded post-action states.

    Attributes:
        space_id: its perceptual class.
        drive: the drive it was created from ("" = none).
        history_size: history length (300 for created goals).
        min_confidence: learned above this (0.94; effect goals 0.95).
        history: success entries (see :meth:`update_space`).
        is_learned: learned flag (unlearned below ``unlearn_factor`` x min_confidence).
        drive_flag: 1 after the drive's evaluation dropped, 0 after it rose; consumed when read.
        points: positive points added. anti_points: anti-points added.
    """

    kind: ClassVar[str] = "learned_goal"
    space_id: int = -1
    drive: str = ""
    history_size: int = 300
    min_confidence: float = 0.94
    history: History = field(default_factory=History)
    is_learned: bool = False
    drive_flag: float = 0.0
    points: int = 0
    anti_points: int = 0

    def __post_init__(self) -> None:
        self.history = History(self.history, self.history_size)

    @property
    def confidence(self) -> float:
        """True entries over the history's maxlen (so it ramps up slowly, as the reference)."""
        return self.history.true_count / self.history_size

    def state_token(self) -> tuple[Any, ...]:
        return (*self.__dict__.values(), self.history.appended)

    @property
    def learned(self) -> bool:
        return self.is_learned

    @property
    def class_id(self) -> int:
        return self.space_id

    def on_drive_change(self, decreased: bool) -> None:
        self.drive_flag = 1.0 if decreased else 0.0

    def reward(self, ctx: RewardContext) -> float:
        """0 when the perception did not change (the flag stays); else the consumed flag, then update_space."""
        if not ctx.changed:
            return 0.0
        expected = float(ctx.new_probs[self.space_id])
        if self.drive:
            value, self.drive_flag = self.drive_flag, 0.0
        else:
            value = 1.0 if expected > ctx.learning.no_drive_reward else 0.0
        self.update_space(value, expected, ctx)
        return value

    def update_space(self, reward: float, expected: float, ctx: RewardContext) -> None:
        """Adds a point (rewarded) or an anti-point (expected but not rewarded) at the post-action state.

        History: a rewarded step counts True if the expected value was > 0.5; an unrewarded step with an expected
        value > 0.01 adds an anti-point and counts False only if the expected value was > 0.1; true negatives
        are not counted.
        """
        threshold = ctx.learning.activity_threshold
        if reward > threshold:
            ctx.store.add_point(self.space_id, ctx.new_x, True)
            self.points += 1
            self.history.append(expected > ctx.learning.expected_success)
        elif expected > threshold:
            ctx.store.add_point(self.space_id, ctx.new_x, False)
            self.anti_points += 1
            if expected > ctx.learning.expected_failure:
                self.history.append(False)
        self._update_learned(ctx.learning.unlearn_factor)

    def _update_learned(self, unlearn_factor: float) -> None:
        confidence = self.confidence
        if confidence > self.min_confidence:
            self.is_learned = True
        elif confidence < unlearn_factor * self.min_confidence:
            self.is_learned = False

    def to_state(self) -> dict[str, Any]:
        return {**super().to_state(), "space_id": self.space_id, "drive": self.drive,
                "history_size": self.history_size, "min_confidence": self.min_confidence,
                "history": list(self.history), "is_learned": self.is_learned, "drive_flag": self.drive_flag,
                "points": self.points, "anti_points": self.anti_points}

    def _restore(self, state: dict[str, Any]) -> None:
        self.space_id, self.drive = int(state["space_id"]), state["drive"]
        self.history_size, self.min_confidence = int(state["history_size"]), float(state["min_confidence"])
        self.history = History(state["history"], self.history_size)
        self.is_learned, self.drive_flag = bool(state["is_learned"]), float(state["drive_flag"])
        self.points, self.anti_points = int(state["points"]), int(state["anti_points"])


@dataclass
class EffectGoal(LearnedSpaceGoal):
    """``GoalRecreateEffect``: rewarded when its binary channel rises by exactly 1.

    Attributes:
        channel: index of the watched percept field. channel_name: its name.
    """

    kind: ClassVar[str] = "effect_goal"
    channel: int = 0
    channel_name: str = ""

    def reward(self, ctx: RewardContext) -> float:
        """Evaluated only when the perception changed and the channel was below 1 before the action."""
        old = float(ctx.old_x[self.channel])
        if not ctx.changed or old >= 1.0:
            return 0.0
        value = 1.0 if math.isclose(float(ctx.new_x[self.channel]) - old, 1.0) else 0.0
        self.update_space(value, float(ctx.new_probs[self.space_id]), ctx)
        return value

    def to_state(self) -> dict[str, Any]:
        return {**super().to_state(), "channel": self.channel, "channel_name": self.channel_name}

    def _restore(self, state: dict[str, Any]) -> None:
        super()._restore(state)
        self.channel, self.channel_name = int(state["channel"]), state["channel_name"]


@dataclass
class PNodeGoal(Goal):
    """``GoalActivatePNode`` (a top-down sub-goal): rewarded when its P-node's activation jumps by > delta.

    It has no space of its own: its class is its P-node's, and its confidence is a copy of the P-node's success
    rate refreshed at each reward call.

    Attributes:
        pnode: the P-node it tries to activate.
        threshold_delta: the required activation jump (0.5).
        copied_confidence: the P-node's success rate at the last reward call.
        pnode_class: the P-node's perceptual class.
    """

    kind: ClassVar[str] = "pnode_goal"
    pnode: str = ""
    threshold_delta: float = 0.5
    copied_confidence: float = 0.0
    pnode_class: int = -1

    @property
    def confidence(self) -> float:
        return self.copied_confidence

    @property
    def class_id(self) -> int:
        return self.pnode_class

    def reward(self, ctx: RewardContext) -> float:
        pnode = ctx.pnodes[self.pnode]
        old = ctx.old_activations.get(self.pnode, 0.0)
        new = max(0.0, float(ctx.new_probs[pnode.class_id]))
        self.copied_confidence = pnode.success_rate
        return 1.0 if new - old > self.threshold_delta else 0.0

    def to_state(self) -> dict[str, Any]:
        return {**super().to_state(), "pnode": self.pnode, "threshold_delta": self.threshold_delta,
                "copied_confidence": self.copied_confidence, "pnode_class": self.pnode_class}

    def _restore(self, state: dict[str, Any]) -> None:
        self.pnode, self.threshold_delta = state["pnode"], float(state["threshold_delta"])
        self.copied_confidence, self.pnode_class = float(state["copied_confidence"]), int(state["pnode_class"])
