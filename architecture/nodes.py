"""Structural node types of the long-term memory: needs, world model, P-nodes, C-nodes, policies.

Every node reads its activation from the nodes in its own ``inbound`` map (source name -> link origin), as in the
reference's inbound-only neighbour lists. Drives live in :mod:`architecture.drives`, goals in
:mod:`architecture.goals`.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any, ClassVar


class History:
    """A bounded success history: appends only, evicting the oldest entry once ``maxlen`` entries are held.

    It counts its True entries (so a success rate is O(1)) and its appends (:attr:`appended`, which
    :meth:`Node.state_token` reads instead of the entries). Nothing else can change it in place, so neither
    count can miss a change.

    Args:
        entries: the initial entries, oldest first (each read as ``bool``; they count as appended).
        maxlen: the bound (None: unbounded).
    """

    __slots__ = ("_entries", "appended", "true_count")

    def __init__(self, entries: Iterable[bool] = (), maxlen: int | None = None) -> None:
        self._entries: deque[bool] = deque(maxlen=maxlen)
        self.appended = 0
        """Entries appended since creation (the initial ones included)."""
        self.true_count = 0
        """True entries held now."""
        self.extend(entries)

    @property
    def maxlen(self) -> int | None:
        """The bound (None: unbounded)."""
        return self._entries.maxlen

    def append(self, entry: bool) -> None:
        """Adds ``entry`` as the newest entry; the oldest one leaves when the history is full."""
        entries = self._entries
        if len(entries) == entries.maxlen and entries[0]:
            self.true_count -= 1
        value = bool(entry)
        entries.append(value)
        self.true_count += value
        self.appended += 1

    def extend(self, entries: Iterable[bool]) -> None:
        """Appends each of ``entries`` in order."""
        for entry in entries:
            self.append(entry)

    def __iter__(self) -> Iterator[bool]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, History):
            return NotImplemented
        return self._entries == other._entries and self.maxlen == other.maxlen

    __hash__ = None  # type: ignore[assignment]  # mutable

    def __repr__(self) -> str:
        return f"History({list(self._entries)!r}, maxlen={self.maxlen})"


@dataclass
class Node:
    """A named memory node.

    Attributes:
        name: unique name.
        origin: how it came to be (``mission``, ``effect``, ``top-down``, ``drive``, ``intrinsic``).
        inbound: activation sources, name -> origin of the link (``created``, ``top-down``, ``bottom-up``).
    """

    kind: ClassVar[str] = "node"
    state_is_static: ClassVar[bool] = False
    """True for kinds whose :meth:`to_state` holds only fields set at creation and the inbound links (which
    change only through :meth:`architecture.memory.LongTermMemory.link`); checkpoints re-read only the others."""
    name: str
    origin: str = ""
    inbound: dict[str, str] = field(default_factory=dict)

    def to_state(self) -> dict[str, Any]:
        """Returns the node as plain values (``kind`` names its class in the registry)."""
        return {"kind": self.kind, "name": self.name, "origin": self.origin, "inbound": dict(self.inbound)}

    def state_token(self) -> tuple[Any, ...]:
        """A cheap stand-in for :meth:`to_state` in change tests: the values of all the node's attributes.

        Two tokens of the same node compare equal only if its state did not change between them, provided no
        link was added (``inbound`` is held as the same dict object, so the token does not see a new link;
        links bump :attr:`architecture.memory.LongTermMemory.structure_version` instead). Kinds holding a
        :class:`History` add its append count, since the history itself is one mutable object.
        """
        return tuple(self.__dict__.values())

    def _restore(self, state: dict[str, Any]) -> None:
        """Restores the class-specific fields (the base fields are set by the constructor)."""

    @classmethod
    def from_state(cls, state: dict[str, Any]) -> Node:
        """Rebuilds a node written by :meth:`to_state`."""
        node = cls(name=state["name"], origin=state["origin"], inbound=dict(state["inbound"]))
        node._restore(state)
        return node


@dataclass
class Need(Node):
    """A need or mission: constant activation = weight; satisfied when its drive's evaluation is ~0."""

    kind: ClassVar[str] = "need"
    state_is_static: ClassVar[bool] = True
    weight: float = 1.0
    terminal: bool = False
    drive: str = ""

    def to_state(self) -> dict[str, Any]:
        return {**super().to_state(), "weight": self.weight, "terminal": self.terminal, "drive": self.drive}

    def _restore(self, state: dict[str, Any]) -> None:
        self.weight, self.terminal, self.drive = float(state["weight"]), bool(state["terminal"]), state["drive"]


@dataclass
class WorldModel(Node):
    """The (static) world model: constant activation 1."""

    kind: ClassVar[str] = "world_model"
    state_is_static: ClassVar[bool] = True


@dataclass
class PNode(Node):
    """A perceptual class of the states from which ``policy`` reached ``goal``.

    Attributes:
        class_id: its perceptual class in the class store.
        goal: the goal of its C-node.
        policy: the policy of its C-node.
        history_size: success history length (100).
        history: True for a positive sample added once an anti-point exists ("learnable"), False for anti-points.
        has_antipoint: an anti-point was ever added (set even if the store did not keep it).
        subgoal: the top-down sub-goal created for it ("" = none; ``goal_linked`` in the reference).
        points: positive samples added.
        anti_points: anti-points added.
    """

    kind: ClassVar[str] = "pnode"
    class_id: int = -1
    goal: str = ""
    policy: str = ""
    history_size: int = 100
    history: History = field(default_factory=History)
    has_antipoint: bool = False
    subgoal: str = ""
    points: int = 0
    anti_points: int = 0

    def __post_init__(self) -> None:
        self.history = History(self.history, self.history_size)

    @property
    def goal_linked(self) -> bool:
        """True once a top-down sub-goal reads this P-node."""
        return bool(self.subgoal)

    @property
    def success_rate(self) -> float:
        """Paper Eq. (1) as the reference computes it: successes over the history's maxlen (not its length)."""
        return self.history.true_count / self.history_size

    def state_token(self) -> tuple[Any, ...]:
        return (*self.__dict__.values(), self.history.appended)

    def record_sample(self, positive: bool) -> None:
        """Books one added sample into the history under the ``learnable`` rule and counts it."""
        if positive:
            self.history.append(self.has_antipoint)
            self.points += 1
        else:
            self.history.append(False)
            self.has_antipoint = True
            self.anti_points += 1

    def to_state(self) -> dict[str, Any]:
        return {**super().to_state(), "class_id": self.class_id, "goal": self.goal, "policy": self.policy,
                "history_size": self.history_size, "history": list(self.history),
                "has_antipoint": self.has_antipoint, "subgoal": self.subgoal, "points": self.points,
                "anti_points": self.anti_points}

    def _restore(self, state: dict[str, Any]) -> None:
        self.class_id, self.goal, self.policy = int(state["class_id"]), state["goal"], state["policy"]
        self.history_size = int(state["history_size"])
        self.history = History(state["history"], self.history_size)
        self.has_antipoint, self.subgoal = bool(state["has_antipoint"]), state["subgoal"]
        self.points, self.anti_points = int(state["points"]), int(state["anti_points"])


@dataclass
class DummyPNode(Node):
    """An always-active P-node (activation 1) for the intrinsic C-nodes."""

    kind: ClassVar[str] = "dummy_pnode"
    state_is_static: ClassVar[bool] = True


@dataclass
class CNode(Node):
    """A context node: activation = product of its inbound world model, goal and P-node.

    Attributes:
        goal: its goal. pnode: its P-node. policy: the policy it feeds.
    """

    kind: ClassVar[str] = "cnode"
    state_is_static: ClassVar[bool] = True
    goal: str = ""
    pnode: str = ""
    policy: str = ""

    def to_state(self) -> dict[str, Any]:
        return {**super().to_state(), "goal": self.goal, "pnode": self.pnode, "policy": self.policy}

    def _restore(self, state: dict[str, Any]) -> None:
        self.goal, self.pnode, self.policy = state["goal"], state["pnode"], state["policy"]


#: Policy roles: a world policy, or one of the intrinsic policies that only change the memory.
TASK = "task"
NOVELTY = "novelty"
EFFECTANCE = "effectance"
EXTERNAL_EFFECT = "external_effect"
PROSPECTION = "prospection"
POLICY_ROLES = (TASK, NOVELTY, EFFECTANCE, EXTERNAL_EFFECT, PROSPECTION)


@dataclass
class Policy(Node):
    """A policy: activation = max over its inbound C-nodes (0 with none).

    Attributes:
        role: ``task`` (runs in the world) or an intrinsic role (changes only the memory).
    """

    kind: ClassVar[str] = "policy"
    state_is_static: ClassVar[bool] = True
    role: str = TASK

    def to_state(self) -> dict[str, Any]:
        return {**super().to_state(), "role": self.role}

    def _restore(self, state: dict[str, Any]) -> None:
        self.role = state["role"]


@dataclass
class UtilityModel(Node):
    """Optional utility model node (unused by the fruit-shop experiments; activation = max of its C-nodes)."""

    kind: ClassVar[str] = "utility_model"
    state_is_static: ClassVar[bool] = True
