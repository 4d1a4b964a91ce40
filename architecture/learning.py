"""Learning from one step (``reference-architecture.md`` section 5, steps 9-10).

Step 9: points and anti-points on the executed policy's C-nodes (highest old activation first). Step 10: when no
point was added, at most one node creation for the first remaining reward: a P-node + C-node for a rewarded
goal, or first a ``goal_<n>`` for a rewarded unlinked drive.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from architecture.bootstrap import CREATED
from architecture.config import ConditionConfig
from architecture.drives import Drive
from architecture.goals import Goal, LearnedSpaceGoal
from architecture.memory import LongTermMemory
from architecture.nodes import CNode, Node, PNode
from architecture.store_api import ClassStore


@dataclass(frozen=True)
class Sample:
    """A sample added to a P-node in step 9."""

    pnode: str
    positive: bool


def add_policy_points(memory: LongTermMemory, store: ClassStore, policy: str, old_act: Mapping[str, float],
                      rewards: dict[str, float], old_x: npt.NDArray[np.float64],
                      threshold: float) -> list[Sample]:
    """Step 9. Removes from ``rewards`` every rewarded goal served by one of ``policy``'s active C-nodes.

    A rewarded goal gives its P-node a point (only the first one in the iteration); an unrewarded active goal
    gives an anti-point to its P-node when the P-node was active. Points are the pre-action perception.
    """
    cnodes = [memory.get(name, CNode) for name in memory.nodes[policy].inbound]
    cnodes.sort(key=lambda c: old_act.get(c.name, 0.0), reverse=True)
    samples: list[Sample] = []
    point_added = False
    for cnode in cnodes:
        wm = next(s for s in cnode.inbound if s not in (cnode.goal, cnode.pnode))
        if old_act.get(wm, 0.0) <= threshold or old_act.get(cnode.goal, 0.0) <= threshold:
            continue
        pnode = memory.nodes[cnode.pnode]
        if not isinstance(pnode, PNode):
            continue
        if rewards.get(cnode.goal, 0.0) > threshold:
            del rewards[cnode.goal]
            if not point_added:
                store.add_point(pnode.class_id, old_x, True)
                pnode.record_sample(True)
                samples.append(Sample(pnode.name, True))
                point_added = True
        elif old_act.get(pnode.name, 0.0) > threshold:
            store.add_point(pnode.class_id, old_x, False)
            pnode.record_sample(False)
            samples.append(Sample(pnode.name, False))
    return samples


def _create_context(memory: LongTermMemory, store: ClassStore, goal: Goal, policy: str,
                    old_x: npt.NDArray[np.float64], condition: ConditionConfig) -> list[Node]:
    wm = condition.learning.world_model
    suffix = f"{wm}__{goal.name}__{policy}"
    if f"pnode_{suffix}" in memory:
        return []
    pnode = PNode(f"pnode_{suffix}", origin=goal.origin, class_id=store.create(), goal=goal.name, policy=policy,
                  history_size=condition.learning.pnode_history)
    store.add_point(pnode.class_id, old_x, True)
    pnode.record_sample(True)
    memory.add(pnode)
    cnode = CNode(f"cnode_{suffix}", origin=goal.origin,
                  inbound={wm: CREATED, pnode.name: CREATED, goal.name: CREATED},
                  goal=goal.name, pnode=pnode.name, policy=policy)
    memory.add(cnode)
    memory.link(policy, cnode.name, CREATED)
    return [pnode, cnode]


def create_nodes(memory: LongTermMemory, store: ClassStore, policy: str, rewards: Mapping[str, float],
                 old_x: npt.NDArray[np.float64], new_x: npt.NDArray[np.float64], condition: ConditionConfig,
                 goal_index: int) -> list[Node]:
    """Step 10 (call only when step 9 added no point). Returns the created nodes (goal first, if any).

    ``goal_index`` is the ``n`` of the next ``goal_<n>``.
    """
    threshold = condition.learning.activity_threshold
    for name, value in rewards.items():
        if value <= threshold:
            continue
        node = memory.nodes[name]
        if isinstance(node, Goal):
            return _create_context(memory, store, node, policy, old_x, condition)
        if isinstance(node, Drive):
            origin = "mission" if node.origin == "mission" else "drive"
            goal = LearnedSpaceGoal(f"goal_{goal_index}", origin=origin, inbound={name: CREATED},
                                    space_id=store.create(), drive=name,
                                    history_size=condition.learning.goal_history,
                                    min_confidence=condition.learning.goal_min_confidence)
            store.add_point(goal.space_id, new_x, True)
            goal.points += 1
            memory.add(goal)
            return [goal, *_create_context(memory, store, goal, policy, old_x, condition)]
    return []
