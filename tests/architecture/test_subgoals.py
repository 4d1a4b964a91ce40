"""Sub-goal mechanisms on hand-made memories: loop check, containment cases, top-down creation, depth limit."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from architecture.config import InternalEffectanceConfig, ProspectionConfig
from architecture.drives import Drive
from architecture.effectance import InternalEffectance
from architecture.goals import LearnedSpaceGoal
from architecture.memory import LongTermMemory
from architecture.nodes import Need, PNode
from architecture.perceptual_class import PerceptualClassStore
from architecture.prospection import BOTTOM_UP, Prospection
from tests.helpers import make_store, train_region

Region = Callable[[np.ndarray], bool]


def _base_memory() -> LongTermMemory:
    memory = LongTermMemory()
    memory.add(Need("n", drive="d"))
    memory.add(Drive("d", inbound={"n": "created"}))
    return memory


def test_loop_check_refuses_cycles_and_self_links() -> None:
    memory = _base_memory()
    memory.add(LearnedSpaceGoal("A", inbound={"d": "created"}))
    memory.add(LearnedSpaceGoal("B", inbound={"A": BOTTOM_UP}))
    memory.add(LearnedSpaceGoal("C", inbound={"B": BOTTOM_UP}))
    assert memory.would_close_loop("A", "C")      # C -> A would close A -> B -> C -> A
    assert memory.would_close_loop("B", "C")
    assert memory.would_close_loop("B", "B")      # self-link
    assert not memory.would_close_loop("C", "A")  # A already feeds C: a shortcut, not a loop
    assert memory.is_upstream("A", "C") and not memory.is_upstream("C", "A")


def _pair_memory(store: PerceptualClassStore, goal_region: Region, pnode_region: Region,
                 rng: np.random.Generator) -> tuple[LongTermMemory, Prospection]:
    """Mission goal U with P-node P (class ``pnode_region``) and an unlinked learned goal G (``goal_region``)."""
    memory = _base_memory()
    memory.add(LearnedSpaceGoal("U", inbound={"d": "created"}, space_id=store.create(), drive="d"))
    goal = memory.add(LearnedSpaceGoal("G", space_id=store.create()))
    pnode = memory.add(PNode("P", class_id=store.create(), goal="U", policy="pick_fruit"))
    train_region(store, goal.space_id, goal_region, rng)
    train_region(store, pnode.class_id, pnode_region, rng)
    prospection = Prospection(ProspectionConfig())
    prospection.learned_goals, prospection.learned_pnodes = ["G"], ["P"]
    return memory, prospection


CASES = {
    "case 1: P inside G": (lambda x: x[0] < 0.6, lambda x: x[0] < 0.25, True),
    "case 2: G inside P": (lambda x: x[0] < 0.25, lambda x: x[0] < 0.6, True),
    "case 3: overlap": (lambda x: x[0] < 0.5, lambda x: 0.3 < x[0] < 0.8, False),
    "case 4: disjoint": (lambda x: x[0] < 0.3, lambda x: x[0] > 0.7, False),
}


@pytest.mark.parametrize("case", list(CASES))
def test_containment_cases(case: str) -> None:
    goal_region, pnode_region, links = CASES[case]
    store = make_store(1)
    memory, prospection = _pair_memory(store, goal_region, pnode_region, np.random.default_rng(2))
    assert prospection.do_pass(memory, store) is links
    made = prospection.run_policy(memory, store)
    assert (made == [("G", "U")]) is links
    assert (memory.nodes["G"].inbound.get("U") == BOTTOM_UP) is links
    if not links:
        assert prospection.discarded["G"] == ["U"]


def test_prospection_refuses_a_link_that_closes_a_loop_and_a_self_link() -> None:
    store = make_store(3)
    rng = np.random.default_rng(4)
    memory, prospection = _pair_memory(store, lambda x: x[0] < 0.6, lambda x: x[0] < 0.25, rng)
    memory.link("U", "G", BOTTOM_UP)              # G already feeds U: U -> G would close a loop
    assert not prospection.do_pass(memory, store)
    assert prospection.discarded["G"] == ["U"] and not prospection.new_knowledge
    # a P-node of G itself: its upstream goal is G (self-link), refused even though its class is contained
    store2 = make_store(5)
    memory2, prospection2 = _pair_memory(store2, lambda x: x[0] < 0.6, lambda x: x[0] < 0.25, rng)
    memory2.get("P", PNode).goal = "G"
    assert not prospection2.do_pass(memory2, store2)
    assert prospection2.discarded["G"] == ["G"] and "G" not in memory2.nodes["G"].inbound


def test_learned_lists_trigger_one_pass_per_newcomer() -> None:
    store = make_store(6)
    memory, prospection = _pair_memory(store, lambda x: x[0] < 0.6, lambda x: x[0] < 0.25, np.random.default_rng(7))
    prospection.learned_goals, prospection.learned_pnodes = [], []
    goal, pnode = memory.get("G", LearnedSpaceGoal), memory.get("P", PNode)
    goal.history.extend([True] * 290)             # confidence 290/300 > 0.95
    assert prospection.update(memory, store) == 1 and prospection.passes == 1
    assert not prospection.new_knowledge          # no learned P-node yet
    pnode.history.extend([True] * 90)             # success 0.9 > 0.85
    assert prospection.update(memory, store) == 1 and prospection.new_knowledge
    assert prospection.update(memory, store) == 0 and prospection.passes == 2


def _top_down_memory(rate: float) -> tuple[LongTermMemory, PNode]:
    memory = _base_memory()
    memory.add(LearnedSpaceGoal("U", inbound={"d": "created"}, space_id=0, drive="d"))
    pnode = memory.add(PNode("P", class_id=1, goal="U", policy="pick_fruit"))
    pnode.history.extend([True] * round(rate * 100))
    return memory, pnode


def test_a_learned_pnode_creates_exactly_one_subgoal() -> None:
    memory, pnode = _top_down_memory(0.9)
    internal = InternalEffectance(InternalEffectanceConfig())
    assert internal.evaluation(memory) == 1.0
    goal = internal.run_policy(memory)
    assert goal is not None and goal.name == "reach_pnode_0"
    assert goal.inbound == {"U": "top-down"} and goal.pnode == "P" and pnode.subgoal == "reach_pnode_0"
    assert internal.evaluation(memory) == 0.0
    assert internal.run_policy(memory) is None
    assert memory.goal_depth("reach_pnode_0") == 1


def test_drive_threshold() -> None:
    memory, _ = _top_down_memory(0.83)
    assert InternalEffectance(InternalEffectanceConfig()).evaluation(memory) == 0.0
    memory, _ = _top_down_memory(0.84)
    assert InternalEffectance(InternalEffectanceConfig()).evaluation(memory) == 1.0


def test_depth_limit_is_a_graph_property() -> None:
    memory, _ = _top_down_memory(0.9)
    limited = InternalEffectance(InternalEffectanceConfig(max_depth=1))
    subgoal = limited.run_policy(memory)
    assert subgoal is not None
    # a learned P-node of the depth-1 sub-goal (name unrelated to "reach_pnode_")
    deep = memory.add(PNode("some_node", class_id=2, goal=subgoal.name, policy="test_fruit"))
    deep.history.extend([True] * 95)
    assert limited.evaluation(memory) == 0.0
    unlimited = InternalEffectance(InternalEffectanceConfig(max_depth=None))
    unlimited.created = limited.created
    assert unlimited.evaluation(memory) == 1.0
    second = unlimited.run_policy(memory)
    assert second is not None and second.inbound == {subgoal.name: "top-down"}
    assert memory.goal_depth(second.name) == 2
