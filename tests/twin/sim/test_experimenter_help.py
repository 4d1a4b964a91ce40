"""The experimenter's help on the twin: a fruit the robot failed to pick twice in a row is set down within reach."""

from __future__ import annotations

import numpy as np
import pytest

from tests.helpers import twin_world
from twin.errors import ConfigError
from twin.sim.config import TwinConfig
from twin.sim.embodied import EmbodiedWorld, FailedPicks
from twin.world.config import WorldConfig
from twin.world.task import Stage, iteration_for_stage


def test_failed_picks_count_one_fruit_in_a_row() -> None:
    picks = FailedPicks()
    assert picks.record("fruit_1") == 1
    assert picks.record("fruit_1") == 2
    assert picks.record("fruit_2") == 1  # another fruit starts a new count
    picks.clear()
    assert (picks.fruit, picks.count) == ("", 0)
    assert picks.record("fruit_2") == 1


@pytest.mark.parametrize(("field", "value", "allowed"), [
    ("help_after_failed_picks", -1, ">= 0"),
    ("help_after_failed_picks", 2.0, "integer"),
    ("help_spot_tries", 0, ">= 1"),
    ("help_clearance_m", -0.01, ">= 0"),
])
def test_help_settings_are_validated(field: str, value: object, allowed: str) -> None:
    with pytest.raises(ConfigError, match=rf"twin\.{field}={value}.*{allowed}"):
        TwinConfig(**{field: value})  # type: ignore[arg-type]


# Seed 157's reset puts a 3.9 cm fruit beside the scale: no top grasp of it plans clear of the table there
# (benchmarks/pick_success.py counts it among the 4 failures of 94 picks after a reset).
UNREACHABLE_SEED = 157


@pytest.mark.slow
def test_a_fruit_failed_twice_is_moved_and_then_picked() -> None:
    world = twin_world()
    try:
        world.reset(UNREACHABLE_SEED)
        before = {d.name: d.position_m.copy() for d in world.driver.detect() if d.kind == "fruit"}
        first = world.execute("pick_fruit")
        assert not first.info["success"]
        target = world.failed_picks.fruit
        assert target in before and world.failed_picks.count == 1
        assert world.driver.held_object("left") is None and world.driver.held_object("right") is None
        second = world.execute("pick_fruit")
        assert not second.info["success"]
        assert world.failed_picks.count == 0  # the help was given and the count starts again
        after = {d.name: d.position_m for d in world.driver.detect() if d.kind == "fruit"}
        moved = float(np.linalg.norm(after[target][:2] - before[target][:2]))
        assert moved > 0.02, f"{target} moved only {moved:.3f} m"
        assert all(np.allclose(after[name], before[name], atol=0.01) for name in before if name != target)
        third = world.execute("pick_fruit")
        assert third.info["success"], world.last_skill
        assert target in (world.driver.held_object("left"), world.driver.held_object("right"))
    finally:
        world.close()


@pytest.mark.slow
def test_no_help_when_switched_off() -> None:
    world = EmbodiedWorld(WorldConfig(), np.random.default_rng(0),
                          TwinConfig(echo_speech=False, help_after_failed_picks=0))
    world.set_iteration(iteration_for_stage(Stage.CLASSIFY, world.config))
    try:
        world.reset(UNREACHABLE_SEED)
        before = {d.name: d.position_m.copy() for d in world.driver.detect() if d.kind == "fruit"}
        for count in (1, 2):
            assert not world.execute("pick_fruit").info["success"]
            assert world.failed_picks.count == count
        after = {d.name: d.position_m for d in world.driver.detect() if d.kind == "fruit"}
        assert all(np.allclose(after[name], before[name], atol=0.01) for name in before)
    finally:
        world.close()
