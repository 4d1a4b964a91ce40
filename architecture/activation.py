"""The activation snapshot: every node's activation for one perception, computed in dependency order.

Order (the reference's asynchronous snapshot, made exact): needs and world model -> P-nodes (all classes in one
``store.probs`` call) -> drives -> goals (topological; attenuation per goal hop) -> C-nodes -> policies.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from architecture.config import LearningConfig
from architecture.drives import Drive
from architecture.goals import EffectGoal, Goal
from architecture.memory import LongTermMemory
from architecture.nodes import CNode, DummyPNode, Need, PNode, Policy, UtilityModel, WorldModel


def goal_activation(goal: Goal, activations: dict[str, float], memory: LongTermMemory,
                    learning: LearningConfig) -> float:
    """Max of inbound drive activations and attenuation x inbound goal activations (0 with none).

    An unlearned effect goal is at least ``base + (1 - base)(1 - C)`` (0.5 + 0.5 (1 - C)).
    """
    value = 0.0
    for source in goal.inbound:
        node = memory.nodes[source]
        if isinstance(node, Drive):
            value = max(value, activations[source])
        elif isinstance(node, Goal):
            value = max(value, learning.attenuation * activations[source])
    if isinstance(goal, EffectGoal) and not goal.learned:
        base = learning.effect_base_activation
        value = max(value, base + (1.0 - base) * (1.0 - goal.confidence))
    return value


def compute_activations(memory: LongTermMemory, probs: npt.NDArray[np.float64],
                        learning: LearningConfig) -> dict[str, float]:
    """Returns the activation of every node given ``probs`` = all perceptual classes at the current percept.

    Drive evaluations must be up to date before the call.
    """
    act: dict[str, float] = {}
    for node in memory:
        if isinstance(node, Need):
            act[node.name] = node.weight
        elif isinstance(node, (WorldModel, DummyPNode)):
            act[node.name] = 1.0
        elif isinstance(node, PNode):
            act[node.name] = max(0.0, float(probs[node.class_id]))
    for drive in memory.of_type(Drive):
        needs = [act[s] for s in drive.inbound if isinstance(memory.nodes[s], Need)]
        act[drive.name] = (max(needs) if needs else 0.0) * drive.evaluation
    for goal in memory.goals_in_order():
        act[goal.name] = goal_activation(goal, act, memory, learning)
    for cnode in memory.of_type(CNode):
        product = 1.0
        for source in cnode.inbound:
            product *= act[source]
        act[cnode.name] = product if cnode.inbound else 0.0
    for policy in memory.of_type(Policy) + memory.of_type(UtilityModel):
        values = [act[s] for s in policy.inbound if s in act and isinstance(memory.nodes[s], CNode)]
        act[policy.name] = max(values) if values else 0.0
    return act
