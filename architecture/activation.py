"""The activation snapshot: every node's activation for one perception, computed in dependency order.

Order (the reference's asynchronous snapshot, made exact): needs and world model -> P-nodes (all classes in one
``store.probs`` call) -> drives -> goals (topological; attenuation per goal hop) -> C-nodes -> policies.

Which node reads which is the graph's shape; :class:`ActivationPlan` derives it once per
:attr:`~architecture.memory.LongTermMemory.structure_version` (nodes and links change a few dozen times per run,
the snapshot is taken twice per iteration), and :func:`compute_activations` only reads node values.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import cast

import numpy as np
import numpy.typing as npt

from architecture.config import LearningConfig
from architecture.drives import Drive
from architecture.goals import EffectGoal, Goal
from architecture.memory import LongTermMemory
from architecture.nodes import CNode, DummyPNode, Need, Node, PNode, Policy, UtilityModel, WorldModel

_NEED, _CONSTANT, _PNODE = 0, 1, 2


@dataclass(frozen=True)
class _GoalInputs:
    goal: Goal
    sources: tuple[tuple[str, bool], ...]  # inbound drives and goals in link order; True for a goal
    effect: bool

    @staticmethod
    def of(goal: Goal, nodes: Mapping[str, Node]) -> _GoalInputs:
        return _GoalInputs(goal, tuple((s, isinstance(nodes[s], Goal)) for s in goal.inbound
                                       if isinstance(nodes[s], (Drive, Goal))), isinstance(goal, EffectGoal))


@dataclass(frozen=True)
class ActivationPlan:
    """The reads of one activation snapshot for one graph shape, in the order the snapshot makes them.

    Attributes:
        memory: the memory the plan was derived from. version: its ``structure_version`` then.
    """

    memory: LongTermMemory
    version: int
    perceived: tuple[tuple[str, int, Need | PNode | None], ...]
    drives: tuple[tuple[Drive, tuple[str, ...]], ...]
    goals: tuple[_GoalInputs, ...]
    cnodes: tuple[tuple[str, tuple[str, ...]], ...]
    policies: tuple[tuple[str, tuple[str, ...]], ...]

    @staticmethod
    def of(memory: LongTermMemory) -> ActivationPlan:
        """Derives the plan of ``memory``'s current shape."""
        perceived: list[tuple[str, int, Need | PNode | None]] = []
        for node in memory:
            if isinstance(node, Need):
                perceived.append((node.name, _NEED, node))
            elif isinstance(node, (WorldModel, DummyPNode)):
                perceived.append((node.name, _CONSTANT, None))
            elif isinstance(node, PNode):
                perceived.append((node.name, _PNODE, node))
        nodes = memory.nodes
        drives = tuple((drive, tuple(s for s in drive.inbound if isinstance(nodes[s], Need)))
                       for drive in memory.of_type(Drive))
        goals = tuple(_GoalInputs.of(goal, nodes) for goal in memory.goals_in_order())
        cnodes = tuple((cnode.name, tuple(cnode.inbound)) for cnode in memory.of_type(CNode))
        policies = tuple((policy.name, tuple(s for s in policy.inbound if isinstance(nodes[s], CNode)))
                         for policy in memory.of_type(Policy) + memory.of_type(UtilityModel))
        return ActivationPlan(memory, memory.structure_version, tuple(perceived), drives, goals, cnodes, policies)

    def current(self, memory: LongTermMemory) -> bool:
        """Whether the plan still describes ``memory`` (the same object, no node or link added since)."""
        return memory is self.memory and memory.structure_version == self.version


def _goal_value(inputs: _GoalInputs, activations: dict[str, float], learning: LearningConfig) -> float:
    # ``max(value, v)`` written as ``v > value`` comparisons: the same result for every float (max keeps the
    # first argument unless the second is greater), without a call per input
    value = 0.0
    attenuation = learning.attenuation
    for source, is_goal in inputs.sources:
        candidate = attenuation * activations[source] if is_goal else activations[source]
        if candidate > value:
            value = candidate
    goal = inputs.goal
    if inputs.effect and not goal.learned:
        base = learning.effect_base_activation
        floor = base + (1.0 - base) * (1.0 - goal.confidence)
        if floor > value:
            value = floor
    return value


def goal_activation(goal: Goal, activations: dict[str, float], memory: LongTermMemory,
                    learning: LearningConfig) -> float:
    """Max of inbound drive activations and attenuation x inbound goal activations (0 with none).

    An unlearned effect goal is at least ``base + (1 - base)(1 - C)`` (0.5 + 0.5 (1 - C)).
    """
    return _goal_value(_GoalInputs.of(goal, memory.nodes), activations, learning)


def compute_activations(memory: LongTermMemory, probs: npt.NDArray[np.float64], learning: LearningConfig,
                        plan: ActivationPlan | None = None) -> dict[str, float]:
    """Returns the activation of every node given ``probs`` = all perceptual classes at the current percept.

    Drive evaluations must be up to date before the call. ``plan`` is used when it is current for ``memory``
    (else one is derived for this call); the result is the same either way.
    """
    if plan is None or not plan.current(memory):
        plan = ActivationPlan.of(memory)
    act: dict[str, float] = {}
    prob_values = probs.tolist()
    for name, kind, node in plan.perceived:
        if kind == _PNODE:
            value = prob_values[cast(PNode, node).class_id]
            act[name] = value if value > 0.0 else 0.0  # max(0.0, value)
        elif kind == _NEED:
            act[name] = cast(Need, node).weight
        else:
            act[name] = 1.0
    for drive, needs in plan.drives:
        act[drive.name] = (max([act[s] for s in needs]) if needs else 0.0) * drive.evaluation
    for inputs in plan.goals:
        act[inputs.goal.name] = _goal_value(inputs, act, learning)
    for name, sources in plan.cnodes:
        product = 1.0
        for source in sources:
            product *= act[source]
        act[name] = product if sources else 0.0
    for name, sources in plan.policies:
        values = [act[s] for s in sources if s in act]
        act[name] = max(values) if values else 0.0
    return act
