"""Each policy of the discrete world: precondition met gives its effect, not met changes nothing."""

from __future__ import annotations

import copy

import pytest

from tests.helpers import fruit, make_world
from twin.errors import PolicyError
from twin.world.discrete import DiscreteEventWorld
from twin.world.policies import POLICY_NAMES
from twin.world.task import SCALE_INVALID, SCALE_UNTESTED, SCALE_VALID, Stage


def assert_no_change(world: DiscreteEventWorld, policy: str) -> None:
    before = copy.deepcopy(world.get_state())
    obs = world.execute(policy)
    assert obs.info["success"] is False
    assert obs.info["reason"]
    assert world.get_state() == before


def test_pick_takes_closest_fruit_with_hand_of_its_side(world: DiscreteEventWorld) -> None:
    world.fruits = [fruit(angle_rad=-0.2, distance_m=1.1), fruit(angle_rad=0.4, distance_m=0.95)]
    obs = world.execute("pick_fruit")
    assert obs.info["success"]
    assert world.held == 1 and world.right_hand and not world.left_hand
    assert world.fruits[1].distance_m == 0.95  # a held fruit keeps its coordinates
    world2 = make_world()
    world2.fruits = [fruit(angle_rad=-0.2)]
    world2.execute("pick_fruit")
    assert world2.left_hand and not world2.right_hand


def test_pick_fails_with_full_hand_or_no_fruit(world: DiscreteEventWorld) -> None:
    assert_no_change(world, "pick_fruit")
    world.fruits = [fruit(), fruit(angle_rad=-0.3)]
    world.execute("pick_fruit")
    assert_no_change(world, "pick_fruit")


@pytest.mark.parametrize("scale_angle, hand_angle, ok", [(0.3, 0.3, True), (-0.3, -0.3, True),
                                                         (0.3, -0.3, False), (-0.3, 0.3, False)])
def test_test_fruit_needs_hand_on_scale_side(scale_angle: float, hand_angle: float, ok: bool) -> None:
    world = make_world()
    world.scale_angle_rad = scale_angle
    world.fruits = [fruit(angle_rad=hand_angle)]
    world.execute("pick_fruit")
    if not ok:
        assert_no_change(world, "test_fruit")
        return
    obs = world.execute("test_fruit")
    assert obs.info["success"]
    assert world.held is None and not world.left_hand and not world.right_hand
    assert world.fruits[0].distance_m == world.scale_distance_m
    assert world.fruits[0].angle_rad == world.scale_angle_rad
    assert world.task.scale_active and world.task.scale_state in (SCALE_VALID, SCALE_INVALID)
    assert world.task.tested_fruit == 0


def test_test_fruit_without_fruit_is_noop(world: DiscreteEventWorld) -> None:
    assert_no_change(world, "test_fruit")


def test_scale_off_before_stage_three() -> None:
    world = make_world(Stage.PLACE)
    world.fruits = [fruit(angle_rad=0.3)]
    world.execute("pick_fruit")
    obs = world.execute("test_fruit")
    assert obs.info["success"]  # the fruit still lands on the scale
    assert world.fruits[0].angle_rad == world.scale_angle_rad
    assert not world.task.scale_active and world.task.scale_state == SCALE_UNTESTED


def _tested_world(verdict: int) -> DiscreteEventWorld:
    world = make_world()
    world.fruits = [fruit(angle_rad=0.3)]
    world.execute("pick_fruit")
    world.execute("test_fruit")
    world.task.scale_state = verdict
    return world


@pytest.mark.parametrize("policy, verdict, correct", [("accept_fruit", SCALE_VALID, True),
                                                      ("accept_fruit", SCALE_INVALID, False),
                                                      ("discard_fruit", SCALE_INVALID, True),
                                                      ("discard_fruit", SCALE_VALID, False)])
def test_sort_from_active_scale(policy: str, verdict: int, correct: bool) -> None:
    world = _tested_world(verdict)
    obs = world.execute(policy)
    assert obs.info["success"]
    layout = world.config.layout
    angle = layout.accept_basket_angle_rad if policy == "accept_fruit" else layout.reject_basket_angle_rad
    assert world.fruits[0].angle_rad == angle and world.fruits[0].distance_m == layout.basket_distance_m
    assert not world.task.scale_active and world.task.scale_state == SCALE_UNTESTED
    assert obs.sensors["classify"] == (1.0 if correct else 0.0)


@pytest.mark.parametrize("policy, hand_angle, ok", [("accept_fruit", -0.3, True), ("accept_fruit", 0.3, False),
                                                    ("discard_fruit", 0.3, True), ("discard_fruit", -0.3, False)])
def test_sort_untested_fruit_from_hand(policy: str, hand_angle: float, ok: bool) -> None:
    world = make_world()
    world.fruits = [fruit(angle_rad=hand_angle)]
    world.execute("pick_fruit")
    if not ok:
        assert_no_change(world, policy)
        return
    obs = world.execute(policy)
    assert obs.info["success"] and world.held is None
    assert obs.sensors["classify"] == 0.0  # no test, no reward
    assert world.fruits[0].distance_m == world.config.layout.basket_distance_m


def test_sort_without_anything_is_noop(world: DiscreteEventWorld) -> None:
    assert_no_change(world, "accept_fruit")
    assert_no_change(world, "discard_fruit")


def test_change_hands_swaps_and_mirrors_small_fruit(world: DiscreteEventWorld) -> None:
    world.fruits = [fruit(angle_rad=0.3, size_m=0.085)]  # inclusive limit
    world.execute("pick_fruit")
    obs = world.execute("change_hands")
    assert obs.info["success"]
    assert world.left_hand and not world.right_hand
    assert world.fruits[0].angle_rad == -0.3


def test_change_hands_refuses_big_fruit_and_empty_hand(world: DiscreteEventWorld) -> None:
    assert_no_change(world, "change_hands")
    world.fruits = [fruit(angle_rad=0.3, size_m=0.0851)]
    world.execute("pick_fruit")
    assert_no_change(world, "change_hands")


@pytest.mark.parametrize("hand_angle", [-0.3, 0.3])
def test_place_puts_fruit_on_opposite_centre_spot(hand_angle: float) -> None:
    world = make_world()
    world.fruits = [fruit(angle_rad=hand_angle, size_m=0.095)]
    world.execute("pick_fruit")
    obs = world.execute("place_fruit")
    assert obs.info["success"] and world.held is None
    layout = world.config.layout
    assert world.fruits[0].distance_m == layout.centre_distance_m
    assert world.fruits[0].angle_rad == pytest.approx(-layout.centre_angle_rad if hand_angle > 0
                                                      else layout.centre_angle_rad)
    world.execute("pick_fruit")  # re-picked with the other hand
    assert world.right_hand == (hand_angle < 0)


def test_place_without_fruit_is_noop(world: DiscreteEventWorld) -> None:
    assert_no_change(world, "place_fruit")


def test_ask_nicely_only_on_empty_table(world: DiscreteEventWorld) -> None:
    obs = world.execute("ask_nicely")
    assert obs.info["success"] and 1 <= len(world.fruits) <= 3
    layout = world.config.layout
    for f in world.fruits:
        assert 0.9 <= f.distance_m <= 1.26 and abs(f.angle_rad) <= 0.59
        assert layout.fruit_size_m[0] <= f.size_m <= layout.fruit_size_m[1]
    assert_no_change(world, "ask_nicely")


def test_ask_nicely_refused_when_fruit_only_in_basket(world: DiscreteEventWorld) -> None:
    world.fruits = [fruit(distance_m=0.8, angle_rad=world.config.layout.accept_basket_angle_rad)]
    assert_no_change(world, "ask_nicely")


def test_press_button_toggles(world: DiscreteEventWorld) -> None:
    assert world.execute("press_button").percept[9] == 1.0
    assert world.execute("press_button").percept[9] == 0.0


def test_unknown_policy_names_it(world: DiscreteEventWorld) -> None:
    with pytest.raises(PolicyError, match="dance"):
        world.execute("dance")
    assert len(POLICY_NAMES) == 8
