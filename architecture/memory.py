"""The long-term memory: a typed graph of nodes with inbound activation links, and goal-graph queries."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any, TypeVar

from architecture.drives import Drive, ExponentialDrive
from architecture.errors import ArchitectureError
from architecture.goals import EffectGoal, Goal, LearnedSpaceGoal, MotiveGoal, PNodeGoal
from architecture.nodes import CNode, DummyPNode, Need, Node, PNode, Policy, UtilityModel, WorldModel

#: Explicit registry: node ``kind`` -> class (used to restore a saved memory).
NODE_CLASSES: dict[str, type[Node]] = {cls.kind: cls for cls in (
    Need, WorldModel, Drive, ExponentialDrive, Goal, MotiveGoal, LearnedSpaceGoal, EffectGoal, PNodeGoal,
    PNode, DummyPNode, CNode, Policy, UtilityModel)}

N = TypeVar("N", bound=Node)


class MemoryError_(ArchitectureError, KeyError):
    """A node name is unknown or already taken."""


class LongTermMemory:
    """Nodes by name in creation order, with typed views and goal-graph queries.

    A link ``source -> target`` means ``source`` is in ``target.inbound``: the target reads its activation from
    the source.
    """

    def __init__(self) -> None:
        self.nodes: dict[str, Node] = {}
        self._goal_order: list[Goal] | None = None
        self._depths: dict[str, int] | None = None
        self._by_kind: dict[type[Node], list[Node]] = {}
        self._structure_version = 0
        self._linked_drives: tuple[int, frozenset[str]] | None = None

    # ------------------------------------------------------------------ nodes
    def add(self, node: N) -> N:
        """Adds ``node``; its inbound sources must exist already."""
        if node.name in self.nodes:
            raise MemoryError_(f"node {node.name!r} already exists")
        for source in node.inbound:
            if source not in self.nodes:
                raise MemoryError_(f"node {node.name!r}: inbound source {source!r} does not exist")
        self.nodes[node.name] = node
        self._goal_order = None
        self._depths = None
        self._by_kind.clear()
        self._structure_version += 1
        return node

    @property
    def structure_version(self) -> int:
        """A counter that grows with every node added and every link made (the graph's shape, not node values)."""
        return self._structure_version

    def get(self, name: str, kind: type[N]) -> N:
        """Returns node ``name``, checking it is a ``kind``."""
        node = self.nodes.get(name)
        if not isinstance(node, kind):
            raise MemoryError_(f"node {name!r} is not a {kind.__name__} (found {type(node).__name__})")
        return node

    def of_type(self, kind: type[N]) -> list[N]:
        """All nodes that are instances of ``kind``, in creation order (a new list; cached until a node is added)."""
        return list(self._instances(kind))  # type: ignore[arg-type]

    def _instances(self, kind: type[Node]) -> list[Node]:
        cached = self._by_kind.get(kind)
        if cached is None:
            cached = [node for node in self.nodes.values() if isinstance(node, kind)]
            self._by_kind[kind] = cached
        return cached

    def __contains__(self, name: object) -> bool:
        return name in self.nodes

    def __iter__(self) -> Iterator[Node]:
        return iter(self.nodes.values())

    def count(self, kind: type[Node]) -> int:
        """Number of nodes of ``kind`` (from the same cache as :meth:`of_type`)."""
        return len(self._instances(kind))

    # ------------------------------------------------------------------ links
    def link(self, target: str, source: str, origin: str) -> None:
        """Makes ``target`` read activation from ``source`` (idempotent)."""
        if source not in self.nodes or target not in self.nodes:
            raise MemoryError_(f"link {source!r} -> {target!r}: unknown node")
        self.nodes[target].inbound.setdefault(source, origin)
        self._goal_order = None
        self._depths = None
        self._structure_version += 1

    def upstream_goals(self, goal: str) -> list[str]:
        """The goals ``goal`` reads activation from."""
        return [s for s in self.nodes[goal].inbound if isinstance(self.nodes[s], Goal)]

    def drives_of(self, node: str) -> list[str]:
        """The drives among ``node``'s inbound sources."""
        return [s for s in self.nodes[node].inbound if isinstance(self.nodes[s], Drive)]

    def is_upstream(self, candidate: str, goal: str) -> bool:
        """True when ``candidate`` feeds ``goal`` through a chain of goal links (depth-first search)."""
        stack, seen = list(self.upstream_goals(goal)), set()
        while stack:
            current = stack.pop()
            if current == candidate:
                return True
            if current not in seen:
                seen.add(current)
                stack.extend(self.upstream_goals(current))
        return False

    def would_close_loop(self, downstream: str, upstream: str) -> bool:
        """True when linking ``upstream -> downstream`` is a self-link or closes a cycle of goal links."""
        return downstream == upstream or self.is_upstream(downstream, upstream)

    def goal_depth(self, goal: str) -> int:
        """Depth in the goal graph: 0 for a goal without upstream goals, else 1 + the shallowest upstream depth."""
        if self._depths is None:
            depths: dict[str, int] = {}
            for node in self.goals_in_order():
                ups = self.upstream_goals(node.name)
                depths[node.name] = 0 if not ups else 1 + min(depths[u] for u in ups)
            self._depths = depths
        return self._depths[goal]

    def linked_drives(self) -> frozenset[str]:
        """Drives that some goal lists as an inbound source (cached until a node is added or a link made)."""
        if self._linked_drives is None or self._linked_drives[0] != self._structure_version:
            drives = frozenset(s for goal in self.of_type(Goal) for s in self.drives_of(goal.name))
            self._linked_drives = (self._structure_version, drives)
        return self._linked_drives[1]

    def goals_in_order(self) -> list[Goal]:
        """Goals in topological order (every goal after its upstream goals; creation order among equals)."""
        if self._goal_order is None:
            goals = self.of_type(Goal)
            placed: set[str] = set()
            order: list[Goal] = []
            while len(order) < len(goals):
                progressed = False
                for goal in goals:
                    if goal.name not in placed and all(u in placed for u in self.upstream_goals(goal.name)):
                        order.append(goal)
                        placed.add(goal.name)
                        progressed = True
                if not progressed:
                    raise MemoryError_("the goal graph has a cycle")
            self._goal_order = order
        return self._goal_order

    # ------------------------------------------------------------------ persistence
    def state_dict(self) -> dict[str, Any]:
        """Every node as plain values, in creation order."""
        return {"nodes": [node.to_state() for node in self.nodes.values()]}

    @staticmethod
    def from_state_dict(state: dict[str, Any]) -> LongTermMemory:
        """Rebuilds a memory written by :meth:`state_dict`."""
        memory = LongTermMemory()
        for entry in state["nodes"]:
            kind = NODE_CLASSES.get(entry["kind"])
            if kind is None:
                raise MemoryError_(f"unknown node kind {entry['kind']!r}; known: {sorted(NODE_CLASSES)}")
            node = kind.from_state(entry)
            memory.nodes[node.name] = node
            memory._structure_version += 1
        memory._by_kind.clear()
        return memory
