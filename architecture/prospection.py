"""Prospection: bottom-up links between learned goals and learned P-nodes (``reference-architecture.md`` 6.4).

A P-node joins the learned list when its success rate exceeds ``min_pnode_rate``, a goal when its confidence
exceeds ``min_goal_rate``; the lists only grow. Each newly joined node triggers one pass. A pass looks for one
pair (learned goal G, learned P-node P) whose classes contain one another (P in G or G in P: paper cases 1-2;
overlap and disjoint give nothing); G then becomes a sub-goal of P's upstream goals U (``U -> G`` link), unless
that is a self-link or closes a loop. The pass stops at the first link found (the reference's one link per pass).
"""

from __future__ import annotations

from typing import Any

from architecture.config import ProspectionConfig
from architecture.goals import Goal
from architecture.memory import LongTermMemory
from architecture.nodes import PNode
from architecture.store_api import ClassStore

BOTTOM_UP = "bottom-up"


class Prospection:
    """Learned lists, found and discarded knowledge, and the ``new_knowledge`` flag of the prospection drive."""

    def __init__(self, config: ProspectionConfig) -> None:
        self.config = config
        self.learned_pnodes: list[str] = []
        self.learned_goals: list[str] = []
        self.found: dict[str, list[str]] = {}
        self.discarded: dict[str, list[str]] = {}
        self.linked: list[tuple[str, str]] = []
        self.new_knowledge = False
        self.passes = 0

    @property
    def evaluation(self) -> float:
        """1 while unfetched knowledge is pending, else 0."""
        return 1.0 if self.new_knowledge else 0.0

    def update(self, memory: LongTermMemory, store: ClassStore) -> int:
        """Adds newly learned goals and P-nodes to the lists, one pass per newcomer; returns the passes run."""
        newcomers = [g.name for g in memory.of_type(Goal)
                     if g.name not in self.learned_goals and g.confidence > self.config.min_goal_rate]
        self.learned_goals.extend(newcomers)
        pnodes = [p.name for p in memory.of_type(PNode)
                  if p.name not in self.learned_pnodes and p.success_rate > self.config.min_pnode_rate]
        self.learned_pnodes.extend(pnodes)
        for _ in range(len(newcomers) + len(pnodes)):
            self.do_pass(memory, store)
        return len(newcomers) + len(pnodes)

    def _discard(self, goal: str, upstream: str) -> None:
        entries = self.discarded.setdefault(goal, [])
        if self.config.record_every_discard or not entries:
            entries.append(upstream)

    def do_pass(self, memory: LongTermMemory, store: ClassStore) -> bool:
        """One pass over (learned goal, learned P-node) pairs; returns True when it found a link."""
        self.passes += 1
        for goal_name in self.learned_goals:
            goal = memory.get(goal_name, Goal)
            found, discarded = self.found.setdefault(goal_name, []), self.discarded.get(goal_name, [])
            for pnode_name in self.learned_pnodes:
                pnode = memory.get(pnode_name, PNode)
                upstream = [pnode.goal]
                if any(u in found or u in discarded for u in upstream):
                    continue
                contained = (store.contains(goal.class_id, pnode.class_id)
                             or store.contains(pnode.class_id, goal.class_id))
                if not contained:
                    for u in upstream:
                        self._discard(goal_name, u)
                    continue
                new = []
                for u in upstream:
                    if memory.would_close_loop(goal_name, u) or u in goal.inbound:
                        self._discard(goal_name, u)
                    else:
                        new.append(u)
                if new:
                    found.extend(new)
                    self.new_knowledge = True
                    return True
                discarded = self.discarded.get(goal_name, [])
        return False

    def run_policy(self, memory: LongTermMemory, store: ClassStore) -> list[tuple[str, str]]:
        """Fetches the knowledge (clears the flag) and links every found pair not linked before.

        A pair that would now close a loop (several pairs found before one fetch) is refused.
        Returns the (downstream, upstream) links made.
        """
        if self.config.pass_on_fetch:
            self.do_pass(memory, store)
        self.new_knowledge = False
        made = []
        for goal_name, ups in self.found.items():
            for u in ups:
                if (goal_name, u) in self.linked:
                    continue
                self.linked.append((goal_name, u))
                if memory.would_close_loop(goal_name, u):
                    continue
                memory.link(goal_name, u, BOTTOM_UP)
                made.append((goal_name, u))
        return made

    def state_dict(self) -> dict[str, Any]:
        """Everything as plain values."""
        return {"learned_pnodes": list(self.learned_pnodes), "learned_goals": list(self.learned_goals),
                "found": {k: list(v) for k, v in self.found.items()},
                "discarded": {k: list(v) for k, v in self.discarded.items()},
                "linked": [list(p) for p in self.linked], "new_knowledge": self.new_knowledge,
                "passes": self.passes}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restores :meth:`state_dict`."""
        self.learned_pnodes, self.learned_goals = list(state["learned_pnodes"]), list(state["learned_goals"])
        self.found = {k: list(v) for k, v in state["found"].items()}
        self.discarded = {k: list(v) for k, v in state["discarded"].items()}
        self.linked = [(a, b) for a, b in state["linked"]]
        self.new_knowledge, self.passes = bool(state["new_knowledge"]), int(state["passes"])
