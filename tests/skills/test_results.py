"""Skills return typed results: failures carry a reason and never raise; successes change the scene."""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Iterator

import numpy as np
import pytest

from skills.base import SkillResult
from skills.handover import ChangeHands
from skills.interaction import REQUEST, AskNicely, PressButton
from skills.pick_place import PickFruit, PlaceFruit, TestFruit
from tests.helpers import Situation, arrange_twin, twin_world
from twin.sim.embodied import EmbodiedWorld
from twin.sim.scene import fruit_spec


@pytest.fixture(scope="module")
def world() -> Iterator[EmbodiedWorld]:
    made = twin_world()
    yield made
    made.close()


def _fruit(world: EmbodiedWorld) -> str:
    return world.fruit_names()[0]


def test_unreachable_fruit_fails_with_a_reason(world: EmbodiedWorld) -> None:
    arrange_twin(world, Situation("right", "right"))
    far = world.add_fruit(fruit_spec("sphere", 0.05, 600.0), (1.08, -0.1))  # beyond the arm's reach
    result = PickFruit(far, "right").run(world.context)
    assert isinstance(result, SkillResult)
    assert not result.success
    assert "IK failed" in result.reason
    assert result.sim_time_s >= 0.0
    assert world.driver.held_object("right") is None


def test_skills_without_a_held_fruit_fail(world: EmbodiedWorld) -> None:
    arrange_twin(world, Situation("left", "left"))
    for skill in (TestFruit("left"), PlaceFruit("left", world.scene.table_top_z_m), ChangeHands("left", 0.085)):
        result = skill.run(world.context)
        assert not result.success and "holds nothing" in result.reason


def test_pick_then_test_on_the_wrong_side_fails(world: EmbodiedWorld) -> None:
    arrange_twin(world, Situation("left", "right"))
    picked = PickFruit(_fruit(world), "left").run(world.context)
    assert picked.success and picked.sim_time_s > 0.5
    assert world.driver.held_object("left") == _fruit(world)
    tested = TestFruit("left").run(world.context)
    assert not tested.success and "not on the left arm's side" in tested.reason
    assert world.driver.held_object("left") == _fruit(world)


def test_place_puts_the_fruit_on_the_spot_across_the_midline(world: EmbodiedWorld) -> None:
    arrange_twin(world, Situation("left", "left"))
    assert PickFruit(_fruit(world), "left").run(world.context).success
    placed = PlaceFruit("left", world.scene.table_top_z_m).run(world.context)
    assert placed.success, placed.reason
    fruit = next(d for d in world.driver.detect() if d.name == _fruit(world))
    spot = world.context.centre_spots_m["right"]
    assert math.hypot(fruit.position_m[0] - spot[0], fruit.position_m[1] - spot[1]) < 0.04
    assert fruit.position_m[1] < 0.0  # the robot's right side
    assert world.driver.held_object("left") is None


def test_test_fruit_puts_it_on_the_scale_which_weighs_it(world: EmbodiedWorld) -> None:
    arrange_twin(world, Situation("right", "right", size_m=0.07))
    assert world.driver.scale_mass_kg() == pytest.approx(0.0, abs=1e-6)
    assert PickFruit(_fruit(world), "right").run(world.context).success
    result = TestFruit("right").run(world.context)
    assert result.success, result.reason
    mass = world.scene.fruits[_fruit(world)][1].mass_kg
    assert world.driver.scale_mass_kg() == pytest.approx(mass, rel=0.05)


def test_big_fruit_cannot_change_hands(world: EmbodiedWorld) -> None:
    arrange_twin(world, Situation("right", "left", size_m=0.095))
    assert PickFruit(_fruit(world), "right").run(world.context).success
    result = ChangeHands("right", 0.085).run(world.context)
    assert not result.success and "gripper limit" in result.reason
    assert world.driver.held_object("right") == _fruit(world)


def test_press_button_toggles_the_light(world: EmbodiedWorld) -> None:
    arrange_twin(world, Situation("right", "left"))
    before = world.driver.button_light()
    result = PressButton("left").run(world.context)
    assert result.success, result.reason
    assert world.driver.button_light() != before


def test_ask_nicely_speaks_the_request(world: EmbodiedWorld, caplog: pytest.LogCaptureFixture) -> None:
    quiet = world.driver.config
    world.driver.config = dataclasses.replace(quiet, echo_speech=True)
    try:
        with caplog.at_level(logging.INFO, logger="emdb.speech"):
            result = AskNicely().run(world.context)
    finally:
        world.driver.config = quiet
    assert result.success and result.sim_time_s == pytest.approx(1.0, abs=0.02)
    assert any(REQUEST in record.getMessage() for record in caplog.records)
    assert np.isfinite(world.driver.time_s())
