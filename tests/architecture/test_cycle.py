"""The cycle's learning steps on hand-made memories: points, anti-points, node creation."""

from __future__ import annotations

from typing import Any

import numpy as np

from architecture.config import builtin_condition
from architecture.drives import Drive
from architecture.goals import LearnedSpaceGoal
from architecture.learning import add_policy_points, create_nodes
from architecture.memory import LongTermMemory
from architecture.nodes import CNode, Need, PNode, Policy, WorldModel
from architecture.perceptual_class import PerceptualClassStore
from architecture.selection import select_policy
from tests.helpers import make_store

CONDITION = builtin_condition("full")


def _memory(store: PerceptualClassStore) -> Any:
    memory = LongTermMemory()
    memory.add(WorldModel("FRUIT_SHOP"))
    memory.add(Need("n", drive="d"))
    memory.add(Drive("d", inbound={"n": "created"}))
    memory.add(Drive("free", inbound={"n": "created"}))
    memory.add(Policy("pi"))
    for goal in ("A", "B", "C"):
        memory.add(LearnedSpaceGoal(goal, inbound={"d": "created"}, space_id=store.create(), drive="d"))
        pnode = memory.add(PNode(f"p{goal}", class_id=store.create(), goal=goal, policy="pi"))
        store.add_point(pnode.class_id, np.zeros(10), True)
        memory.add(CNode(f"c{goal}", inbound={"FRUIT_SHOP": "created", pnode.name: "created", goal: "created"},
                         goal=goal, pnode=pnode.name, policy="pi"))
        memory.link("pi", f"c{goal}", "created")
    return memory


def _act(memory: LongTermMemory, **overrides: float) -> dict[str, float]:
    act = {name: 1.0 for name in memory.nodes}
    act.update(overrides)
    return act


def test_one_point_per_iteration_and_anti_points_for_unrewarded_goals() -> None:
    store = make_store()
    memory = _memory(store)
    rewards = {"A": 1.0, "B": 1.0, "C": 0.0, "free": 1.0}
    act = _act(memory, cA=0.5, cB=0.9, cC=0.7)
    x = np.full(10, 0.2)
    samples = add_policy_points(memory, store, "pi", act, rewards, x, 0.01)
    # sorted by old C-node activation: B (point), C (anti-point), A (rewarded, but only one point per iteration)
    assert [(s.pnode, s.positive) for s in samples] == [("pB", True), ("pC", False)]
    assert rewards == {"C": 0.0, "free": 1.0}  # rewarded goals served by the policy are removed
    assert memory.get("pB", PNode).points == 1 and memory.get("pC", PNode).anti_points == 1
    assert memory.get("pA", PNode).points == 0


def test_inactive_goal_or_pnode_gets_nothing() -> None:
    store = make_store()
    memory = _memory(store)
    rewards = {"A": 0.0, "B": 0.0, "C": 0.0}
    act = _act(memory, A=0.005, pB=0.0)
    samples = add_policy_points(memory, store, "pi", act, rewards, np.zeros(10), 0.01)
    assert [(s.pnode, s.positive) for s in samples] == [("pC", False)]


def test_creation_for_a_rewarded_goal_without_context() -> None:
    store = make_store()
    memory = _memory(store)
    memory.add(Policy("test_fruit"))
    old_x, new_x = np.zeros(10), np.ones(10)
    created = create_nodes(memory, store, "test_fruit", {"B": 0.0, "A": 1.0, "free": 1.0}, old_x, new_x,
                           CONDITION, goal_index=0)
    assert [n.name for n in created] == ["pnode_FRUIT_SHOP__A__test_fruit", "cnode_FRUIT_SHOP__A__test_fruit"]
    assert "cnode_FRUIT_SHOP__A__test_fruit" in memory.nodes["test_fruit"].inbound
    pnode = memory.get("pnode_FRUIT_SHOP__A__test_fruit", PNode)
    assert np.allclose(store.positive_points(pnode.class_id), old_x[None, :])
    assert store.probs(np.full(10, 0.7))[pnode.class_id] == 1.0  # active everywhere until its first anti-point


def test_creation_of_a_goal_from_an_unlinked_drive() -> None:
    store = make_store()
    memory = _memory(store)
    old_x, new_x = np.zeros(10), np.ones(10)
    created = create_nodes(memory, store, "pi", {"free": 1.0}, old_x, new_x, CONDITION, goal_index=3)
    assert [n.name for n in created] == ["goal_3", "pnode_FRUIT_SHOP__goal_3__pi", "cnode_FRUIT_SHOP__goal_3__pi"]
    goal = memory.get("goal_3", LearnedSpaceGoal)
    assert goal.inbound == {"free": "created"} and goal.min_confidence == 0.94 and goal.history_size == 300
    assert np.allclose(store.positive_points(goal.space_id), new_x[None, :])  # first point = post-action


def test_no_creation_without_reward() -> None:
    store = make_store()
    memory = _memory(store)
    count = len(memory.nodes)
    assert create_nodes(memory, store, "pi", {"A": 0.0, "free": 0.005}, np.zeros(10), np.ones(10), CONDITION, 0) == []
    assert len(memory.nodes) == count


def test_selection_respects_threshold_and_policies_to_test() -> None:
    rng = np.random.default_rng(0)
    act = {"a": 0.005, "b": 0.5, "c": 1.0}
    picks = {select_policy(["a", "b", "c"], act, ["a", "b"], 0.01, 0.3, rng) for _ in range(50)}
    assert picks == {"b"}
    draws = [select_policy(["a", "b", "c"], act, ["a", "b", "c"], 0.01, 0.3, rng) for _ in range(2000)]
    share_c = draws.count("c") / len(draws)
    expected = np.exp(1 / 0.3) / (np.exp(1 / 0.3) + np.exp(0.5 / 0.3))
    assert abs(share_c - expected) < 0.04
