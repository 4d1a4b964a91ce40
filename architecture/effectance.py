"""Effectance motivations: external (effect goals from sensor effects) and internal (top-down sub-goals).

External (``reference-architecture.md`` 6.2): a watched binary channel rising by exactly 1 across a step is an
effect, recorded once per channel per run; the external-effect policy turns pending effects into
``effect_<channel>`` goals. Internal (6.3, paper Eq. 2): the drive fires when an eligible P-node's success rate
reaches ``min_confidence``; the policy gives the best eligible P-node a ``reach_pnode_<i>`` sub-goal linked under
the P-node's goal. Eligible = no sub-goal yet and, with a depth limit, the P-node's goal lies above that depth.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from architecture.config import ConditionConfig, ExternalEffectanceConfig, InternalEffectanceConfig
from architecture.goals import EffectGoal, PNodeGoal
from architecture.memory import LongTermMemory
from architecture.nodes import PNode
from architecture.store_api import ClassStore

TOP_DOWN = "top-down"
#: Name prefix of the top-down sub-goals (``reach_pnode_<i>``); the reference's depth rule matches it.
SUBGOAL_PREFIX = "reach_pnode_"
EFFECT = "effect"


class ExternalEffectance:
    """Detects effects in episodes and creates one effect goal per new effect."""

    def __init__(self, config: ExternalEffectanceConfig, percept_fields: tuple[str, ...]) -> None:
        self.config = config
        self.channels = {name: percept_fields.index(name) for name in config.channels}
        self.found: list[str] = []
        self.pending: list[str] = []

    @property
    def evaluation(self) -> float:
        """1 while an effect is pending, else 0."""
        return 1.0 if self.pending else 0.0

    def observe_episode(self, old_x: npt.NDArray[np.float64], new_x: npt.NDArray[np.float64]) -> None:
        """Books every watched channel that rose by exactly 1 and was never found before."""
        for name, index in self.channels.items():
            if name not in self.found and math.isclose(float(new_x[index]) - float(old_x[index]), 1.0):
                self.found.append(name)
                self.pending.append(name)

    def run_policy(self, memory: LongTermMemory, store: ClassStore) -> list[EffectGoal]:
        """Creates an effect goal for every pending effect and clears them; returns the new goals."""
        created = []
        for name in self.pending:
            goal = EffectGoal(name=f"effect_{name}", origin=EFFECT, space_id=store.create(),
                              history_size=self.config.history_size, min_confidence=self.config.min_confidence,
                              channel=self.channels[name], channel_name=name)
            created.append(memory.add(goal))
        self.pending = []
        return created

    def state_dict(self) -> dict[str, Any]:
        """Found and pending effects."""
        return {"found": list(self.found), "pending": list(self.pending)}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restores :meth:`state_dict`."""
        self.found, self.pending = list(state["found"]), list(state["pending"])


class InternalEffectance:
    """Top-down sub-goal generation."""

    def __init__(self, config: InternalEffectanceConfig) -> None:
        self.config = config
        self.created = 0

    def eligible_rate(self, pnode: PNode, memory: LongTermMemory) -> float:
        """The P-node's success rate, or 0 if it has a sub-goal or its goal is at/below the depth limit."""
        if pnode.goal_linked:
            return 0.0
        if self.config.max_depth is not None:
            if self.config.depth_rule == "name":
                if pnode.goal.startswith(SUBGOAL_PREFIX):
                    return 0.0
            elif memory.goal_depth(pnode.goal) >= self.config.max_depth:
                return 0.0
        return pnode.success_rate

    def _best(self, memory: LongTermMemory) -> tuple[PNode | None, float]:
        best, best_rate = None, 0.0
        for pnode in memory.of_type(PNode):
            rate = self.eligible_rate(pnode, memory)
            if best is None or rate > best_rate:
                best, best_rate = pnode, rate
        return best, best_rate

    def evaluation(self, memory: LongTermMemory) -> float:
        """1 when some eligible P-node's success rate reaches ``min_confidence``, else 0."""
        _, rate = self._best(memory)
        return 1.0 if rate >= self.config.min_confidence else 0.0

    def run_policy(self, memory: LongTermMemory) -> PNodeGoal | None:
        """Creates ``reach_pnode_<i>`` for the best eligible P-node if its rate exceeds ``policy_confidence``."""
        pnode, rate = self._best(memory)
        if pnode is None or rate <= self.config.policy_confidence:
            return None
        goal = PNodeGoal(name=f"{SUBGOAL_PREFIX}{self.created}", origin=TOP_DOWN, inbound={pnode.goal: TOP_DOWN},
                         pnode=pnode.name, threshold_delta=self.config.threshold_delta,
                         copied_confidence=pnode.success_rate, pnode_class=pnode.class_id)
        self.created += 1
        memory.add(goal)
        pnode.subgoal = goal.name
        return goal

    def state_dict(self) -> dict[str, Any]:
        """The sub-goal counter."""
        return {"created": self.created}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restores :meth:`state_dict`."""
        self.created = int(state["created"])


def make_external(condition: ConditionConfig) -> ExternalEffectance | None:
    """The external effectance of ``condition`` (None when the condition has no such need)."""
    cfg = condition.external_effectance
    return ExternalEffectance(cfg, condition.percept_fields) if cfg.enabled else None


def make_internal(condition: ConditionConfig) -> InternalEffectance | None:
    """The internal effectance of ``condition`` (None when the condition has no such need)."""
    cfg = condition.internal_effectance
    return InternalEffectance(cfg) if cfg.enabled else None
