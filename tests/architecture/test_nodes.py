"""Node rules: drives, goal rewards, update_space, P-node history, activations on hand-made memories."""

from __future__ import annotations

import math

import numpy as np
import pytest

from architecture.activation import ActivationPlan, compute_activations
from architecture.bootstrap import build_memory
from architecture.config import LearningConfig, builtin_condition
from architecture.drives import Drive, ExponentialDrive, exponential_evaluation
from architecture.goals import EffectGoal, LearnedSpaceGoal, PNodeGoal, RewardContext
from architecture.memory import LongTermMemory
from architecture.nodes import CNode, Need, PNode, Policy, WorldModel
from tests.helpers import make_store

LEARNING = LearningConfig()


def test_exponential_drive_formula() -> None:
    assert exponential_evaluation(0.0, 0.8, 5.0) == pytest.approx(1.0)
    assert exponential_evaluation(0.5, 0.8, 5.0) == pytest.approx(0.2 * math.exp(-2.5) + 0.8)
    assert exponential_evaluation(1.0, 0.8, 5.0) == 0.0
    assert exponential_evaluation(-0.1, 0.8, 5.0) == 1.0


def test_exponential_drive_reward_is_sticky() -> None:
    drive = ExponentialDrive("d", sensor="progress")
    drive.observe(0.0, initial=True)
    assert drive.reward == 0.0
    assert drive.observe(0.25) == -1 and drive.reward == 1.0
    assert drive.observe(0.25) == 0 and drive.reward == 1.0  # unchanged input keeps the reward
    assert drive.observe(0.125) == 1 and drive.reward == 0.0
    assert drive.observe(1.0) == -1 and drive.satisfied


def _ctx(old: np.ndarray, new: np.ndarray, store, probs=None, old_act=None, pnodes=None) -> RewardContext:  # type: ignore[no-untyped-def]
    changed = bool(np.any(np.abs(old - new) > LEARNING.change_tolerance))
    return RewardContext(old, new, changed, store.probs(new) if probs is None else probs, old_act or {},
                         pnodes or {}, store, LEARNING)


def test_learned_space_goal_consumes_drive_flag_only_when_perception_changed() -> None:
    store = make_store()
    goal = LearnedSpaceGoal("goal_0", space_id=store.create(), drive="d")
    store.add_point(goal.space_id, np.full(10, 0.5), True)
    goal.on_drive_change(decreased=True)
    same = np.full(10, 0.3)
    assert goal.reward(_ctx(same, same.copy(), store)) == 0.0
    assert goal.drive_flag == 1.0  # kept across a step without change
    moved = same.copy()
    moved[0] = 0.9
    assert goal.reward(_ctx(same, moved, store)) == 1.0
    assert goal.drive_flag == 0.0
    assert goal.reward(_ctx(moved, same, store)) == 0.0


def test_update_space_table() -> None:
    store = make_store()
    goal = LearnedSpaceGoal("g", space_id=store.create(), history_size=10, min_confidence=0.5)
    x = np.full(10, 0.5)
    old = np.zeros(10)
    store.add_point(goal.space_id, x, True)
    ctx = _ctx(old, x, store)
    goal.update_space(1.0, 0.9, ctx)          # rewarded, expected > 0.5 -> True
    goal.update_space(1.0, 0.3, ctx)          # rewarded, expected <= 0.5 -> False
    goal.update_space(0.0, 0.05, ctx)         # anti-point, no history entry (expected <= 0.1)
    goal.update_space(0.0, 0.5, ctx)          # anti-point, False
    goal.update_space(0.0, 0.005, ctx)        # true negative: nothing
    assert list(goal.history) == [True, False, False]
    assert (goal.points, goal.anti_points) == (2, 2)
    assert goal.confidence == pytest.approx(1 / 10)  # divided by maxlen
    for _ in range(6):
        goal.update_space(1.0, 0.9, ctx)
    assert goal.confidence == pytest.approx(0.7) and goal.learned
    for _ in range(6):
        goal.update_space(0.0, 0.9, ctx)      # confidence 0.4: below 0.5 but above 0.75 x 0.5 -> stays learned
    assert goal.confidence == pytest.approx(0.4) and goal.learned
    goal.update_space(0.0, 0.9, ctx)
    assert goal.confidence == pytest.approx(0.3) and not goal.learned


def test_effect_goal_rewards_a_rise_of_exactly_one() -> None:
    store = make_store()
    goal = EffectGoal("effect_button_light", space_id=store.create(), channel=9, channel_name="button_light")
    old = np.zeros(10)
    new = old.copy()
    new[9] = 1.0
    assert goal.reward(_ctx(old, new, store)) == 1.0
    assert goal.points == 1
    half = old.copy()
    half[9] = 0.5
    half[0] = 0.3
    assert goal.reward(_ctx(old, half, store)) == 0.0
    assert goal.reward(_ctx(new, new.copy(), store)) == 0.0  # no change: not evaluated


def test_pnode_goal_rewarded_on_activation_jump() -> None:
    store = make_store()
    pnode = PNode("p", class_id=store.create(), goal="g", policy="pick_fruit")
    store.add_point(pnode.class_id, np.zeros(10), True)  # no anti-point yet: prob 1 everywhere
    goal = PNodeGoal("reach_pnode_0", pnode="p", pnode_class=pnode.class_id)
    x = np.zeros(10)
    assert goal.reward(_ctx(x, x, store, old_act={"p": 0.2}, pnodes={"p": pnode})) == 1.0
    assert goal.reward(_ctx(x, x, store, old_act={"p": 0.6}, pnodes={"p": pnode})) == 0.0


def test_pnode_history_learnable_rule_and_success_rate() -> None:
    pnode = PNode("p", history_size=100)
    pnode.record_sample(True)                  # no anti-point yet: counts False
    pnode.record_sample(False)
    for _ in range(3):
        pnode.record_sample(True)
    assert list(pnode.history) == [False, False, True, True, True]
    assert pnode.success_rate == pytest.approx(0.03)


def _chain_memory() -> tuple[LongTermMemory, dict[str, int]]:
    """need -> drive -> goal A -> goal B -> goal C, one C-node per goal on policy pi."""
    memory = LongTermMemory()
    memory.add(WorldModel("WM"))
    memory.add(Need("n", weight=1.0, drive="d"))
    memory.add(Drive("d", inbound={"n": "created"}, evaluation=0.9))
    memory.add(LearnedSpaceGoal("A", inbound={"d": "created"}, space_id=0))
    memory.add(LearnedSpaceGoal("B", inbound={"A": "bottom-up"}, space_id=1))
    memory.add(LearnedSpaceGoal("C", inbound={"B": "bottom-up"}, space_id=2))
    memory.add(Policy("pi"))
    classes = {}
    for i, goal in enumerate("ABC"):
        memory.add(PNode(f"p{goal}", class_id=3 + i, goal=goal, policy="pi"))
        memory.add(CNode(f"c{goal}", inbound={"WM": "created", f"p{goal}": "created", goal: "created"},
                         goal=goal, pnode=f"p{goal}", policy="pi"))
        memory.link("pi", f"c{goal}", "created")
        classes[goal] = 3 + i
    return memory, classes


def test_activations_product_max_and_attenuation() -> None:
    memory, _ = _chain_memory()
    probs = np.array([0.0, 0.0, 0.0, 0.5, 0.9, 1.0])
    act = compute_activations(memory, probs, LEARNING)
    assert act["d"] == pytest.approx(0.9)
    assert act["A"] == pytest.approx(0.9)
    assert act["B"] == pytest.approx(0.7 * 0.9)
    assert act["C"] == pytest.approx(0.7 * 0.7 * 0.9)
    assert act["A"] > act["B"] > act["C"]
    assert act["cA"] == pytest.approx(0.9 * 0.5)
    assert act["cB"] == pytest.approx(0.63 * 0.9)
    assert act["cC"] == pytest.approx(0.441 * 1.0)
    assert act["pi"] == pytest.approx(max(act["cA"], act["cB"], act["cC"]))
    assert memory.goal_depth("A") == 0 and memory.goal_depth("C") == 2


def test_effect_goal_activation_until_learned() -> None:
    memory = LongTermMemory()
    goal = memory.add(EffectGoal("e", space_id=0, history_size=10, min_confidence=0.95))
    act = compute_activations(memory, np.zeros(1), LEARNING)
    assert act["e"] == pytest.approx(1.0)
    goal.history.extend([True] * 6)
    act = compute_activations(memory, np.zeros(1), LEARNING)
    assert act["e"] == pytest.approx(0.5 + 0.5 * 0.4)
    goal.is_learned = True
    assert compute_activations(memory, np.zeros(1), LEARNING)["e"] == 0.0


def test_intrinsic_activations_of_the_full_condition() -> None:
    memory = build_memory(builtin_condition("full"))
    memory.get("effectance_drive", Drive).evaluation = 1.0
    act = compute_activations(memory, np.zeros(0), LEARNING)
    assert act["novelty_policy"] == pytest.approx(0.1)
    assert act["effectance_policy"] == pytest.approx(0.25)
    assert act["external_effect_policy"] == 0.0 and act["prospection_policy"] == 0.0
    assert act["pick_fruit"] == 0.0


def test_memory_state_round_trip() -> None:
    memory, _ = _chain_memory()
    memory.get("pA", PNode).record_sample(False)
    restored = LongTermMemory.from_state_dict(memory.state_dict())
    assert restored.state_dict() == memory.state_dict()
    assert type(restored.nodes["pA"]) is PNode and list(restored.get("pA", PNode).history) == [False]


def test_activation_plan_follows_links_and_nodes_and_reads_values_each_time() -> None:
    memory, _ = _chain_memory()
    probs = np.array([0.0, 0.0, 0.0, 0.5, 0.9, 1.0])
    plan = ActivationPlan.of(memory)
    assert compute_activations(memory, probs, LEARNING, plan) == compute_activations(memory, probs, LEARNING)
    memory.get("d", Drive).evaluation = 0.4  # a value, not the shape: the plan stays current and reads it
    assert plan.current(memory)
    assert compute_activations(memory, probs, LEARNING, plan)["A"] == pytest.approx(0.4)
    memory.link("C", "d", "created")  # a new link: the old plan is stale and is not used
    assert not plan.current(memory)
    act = compute_activations(memory, probs, LEARNING, plan)
    assert act["C"] == pytest.approx(0.4)
    assert list(act) == list(compute_activations(memory, probs, LEARNING, ActivationPlan.of(memory)))
    memory.add(Policy("late"))
    assert not ActivationPlan.of(memory).current(LongTermMemory())
    assert compute_activations(memory, probs, LEARNING, plan)["late"] == 0.0
