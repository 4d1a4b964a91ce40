"""The human-readable memory snapshot (``memory.json``): every node with its type, origin, links and numbers."""

from __future__ import annotations

from typing import Any

from architecture.drives import Drive
from architecture.goals import Goal, LearnedSpaceGoal, PNodeGoal
from architecture.memory import LongTermMemory
from architecture.nodes import CNode, Need, Node, PNode, Policy
from architecture.store_api import ClassStore


def node_type(node: Node) -> str:
    """The snapshot type: ``goal``, ``pnode``, ``cnode``, ``drive``, ``need``, ``policy``, else the node's kind."""
    if isinstance(node, Goal):
        return "goal"
    for kind, name in ((PNode, "pnode"), (CNode, "cnode"), (Drive, "drive"), (Need, "need"), (Policy, "policy")):
        if isinstance(node, kind):
            return name
    return node.kind


def _counts(store: ClassStore, cid: int) -> tuple[int, int]:
    if cid < 0:
        return 0, 0
    points, anti = store.counts(cid)
    return int(points), int(anti)


def node_entry(node: Node, memory: LongTermMemory, store: ClassStore) -> dict[str, Any]:
    """One node of the snapshot (fields as ``twin.experiment.run_folder.MemoryNode`` reads them)."""
    entry: dict[str, Any] = {"name": node.name, "type": node_type(node), "class": node.kind, "origin": node.origin,
                             "inbound": list(node.inbound), "link_origins": dict(node.inbound),
                             "confidence": 0.0, "points": 0, "anti_points": 0, "depth": -1, "policy": "",
                             "goal": "", "drive": "", "class_id": ""}
    if isinstance(node, Goal):
        entry["confidence"] = node.confidence
        entry["learned"] = node.learned
        entry["depth"] = memory.goal_depth(node.name)
        drives = memory.drives_of(node.name)
        entry["drive"] = drives[0] if drives else ""
        if node.class_id >= 0:
            entry["class_id"] = str(node.class_id)
            entry["points"], entry["anti_points"] = _counts(store, node.class_id)
        if isinstance(node, PNodeGoal):
            entry["pnode"] = node.pnode
        if isinstance(node, LearnedSpaceGoal):
            entry["points_added"], entry["anti_points_added"] = node.points, node.anti_points
    elif isinstance(node, PNode):
        entry.update(confidence=node.success_rate, goal=node.goal, policy=node.policy, class_id=str(node.class_id),
                     subgoal=node.subgoal, depth=memory.goal_depth(node.goal))
        entry["points"], entry["anti_points"] = _counts(store, node.class_id)
        entry["points_added"], entry["anti_points_added"] = node.points, node.anti_points
    elif isinstance(node, CNode):
        entry.update(goal=node.goal, policy=node.policy, pnode=node.pnode)
    elif isinstance(node, Drive):
        entry.update(evaluation=node.evaluation, reward=node.reward)
    elif isinstance(node, Need):
        entry.update(weight=node.weight, terminal=node.terminal, drive=node.drive)
    elif isinstance(node, Policy):
        entry["role"] = node.role
    return entry


def memory_snapshot(memory: LongTermMemory, store: ClassStore, iteration: int) -> dict[str, Any]:
    """The whole snapshot: ``{"iteration": ..., "nodes": [...]}`` in creation order."""
    return {"iteration": iteration, "nodes": [node_entry(node, memory, store) for node in memory]}
