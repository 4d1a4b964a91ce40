"""Percept normalisation, the no-fruit sentinel, stage gating of the scale and of the reward sensors."""

from __future__ import annotations

import numpy as np
import pytest

from tests.helpers import fruit, make_world
from twin.errors import ConfigError, PerceptError
from twin.world.config import PerceptBounds, StageConfig, WorldConfig
from twin.world.percept import PERCEPT_FIELDS, FruitView, SceneView, check_percept, encode_percept
from twin.world.task import (
    PROGRESS_CENTRE_SCALE_SIDE,
    PROGRESS_CLASSIFIED,
    PROGRESS_FRUIT_EXISTS,
    PROGRESS_HOLDING_OTHER_SIDE,
    PROGRESS_HOLDING_SCALE_SIDE,
    PROGRESS_NOTHING,
    PROGRESS_SCALE_ACTIVE,
    SCALE_INVALID,
    SCALE_VALID,
    Stage,
    stage_for_iteration,
)

BOUNDS = PerceptBounds()


def view(**overrides: object) -> SceneView:
    base: dict[str, object] = dict(fruit=FruitView(1.0, 0.0, 0.05), scale_distance_m=0.6, scale_angle_rad=0.2,
                                   scale_active=False, scale_state=0, left_holding=False, right_holding=False,
                                   button_light=False)
    base.update(overrides)
    return SceneView(**base)  # type: ignore[arg-type]


def test_bounds_map_to_zero_and_one() -> None:
    low = encode_percept(view(fruit=FruitView(0.2, -1.4, 0.03), scale_distance_m=0.2, scale_angle_rad=-1.4), BOUNDS)
    high = encode_percept(view(fruit=FruitView(1.9, 1.4, 0.10), scale_distance_m=1.9, scale_angle_rad=1.4,
                               scale_active=True, scale_state=SCALE_INVALID, left_holding=True,
                               right_holding=True, button_light=True), BOUNDS)
    assert low[:5] == pytest.approx([0, 0, 0, 0, 0])
    assert high == pytest.approx([1, 1, 1, 1, 1, 1, 0.98, 1, 1, 1])
    assert encode_percept(view(scale_state=SCALE_VALID), BOUNDS)[6] == 0.5
    assert len(PERCEPT_FIELDS) == 10 and PERCEPT_FIELDS[6] == "scale_state"


def test_no_fruit_sentinel_reads_ones() -> None:
    x = encode_percept(view(fruit=None), BOUNDS)
    assert x[:3] == pytest.approx([1.0, 1.0, 1.0])


def test_out_of_bounds_detection_names_the_field() -> None:
    with pytest.raises(PerceptError, match="fruit_distance"):
        encode_percept(view(fruit=FruitView(2.5, 0.0, 0.05)), BOUNDS)
    with pytest.raises(PerceptError, match="scale_state"):
        encode_percept(view(scale_state=3), BOUNDS)
    with pytest.raises(PerceptError, match="button_light"):
        check_percept(np.array([0.5] * 9 + [1.5]))
    with pytest.raises(PerceptError, match="shape"):
        check_percept(np.zeros(9))


def test_stage_thresholds_are_strict() -> None:
    stages = StageConfig()
    assert [stage_for_iteration(i, stages) for i in (0, 500, 501, 2500, 2501, 3000, 3001)] == [
        Stage.EXPLORE_SCALE_OFF, Stage.EXPLORE_SCALE_OFF, Stage.PLACE, Stage.PLACE, Stage.EXPLORE_SCALE_ON,
        Stage.EXPLORE_SCALE_ON, Stage.CLASSIFY]


@pytest.mark.parametrize("stage, scale_on", [(Stage.EXPLORE_SCALE_OFF, False), (Stage.PLACE, False),
                                             (Stage.EXPLORE_SCALE_ON, True), (Stage.CLASSIFY, True)])
def test_scale_gating(stage: Stage, scale_on: bool) -> None:
    world = make_world(stage)
    world.fruits = [fruit(angle_rad=0.3)]
    world.execute("pick_fruit")
    obs = world.execute("test_fruit")
    assert bool(obs.percept[5]) == scale_on
    assert (obs.percept[6] > 0) == scale_on


@pytest.mark.parametrize("stage", list(Stage))
def test_place_sensor_by_stage(stage: Stage) -> None:
    world = make_world(stage)
    world.fruits = [fruit(angle_rad=0.3)]
    picked = world.execute("pick_fruit")
    placed = world.execute("place_fruit")
    if stage == Stage.PLACE:
        assert picked.sensors["place"] == 0.0
        assert placed.sensors["place"] == 1.0
    else:
        assert picked.sensors["place"] == placed.sensors["place"] == 1.0


@pytest.mark.parametrize("stage", list(Stage))
def test_classify_and_progress_only_in_final_stage(stage: Stage) -> None:
    world = make_world(stage)
    world.fruits = [fruit(angle_rad=0.3)]
    world.execute("pick_fruit")
    world.execute("test_fruit")
    world.task.scale_state = SCALE_VALID
    world.task.scale_active = True
    obs = world.execute("accept_fruit")
    final = stage == Stage.CLASSIFY
    assert obs.sensors["classify"] == (1.0 if final else 0.0)
    assert obs.sensors["progress"] == (PROGRESS_CLASSIFIED if final else 0.0)


def test_progress_levels() -> None:
    world = make_world(Stage.CLASSIFY)  # scale on the right (+0.3 rad)
    assert world.execute("press_button").sensors["progress"] == PROGRESS_NOTHING
    world.fruits = [fruit(angle_rad=-0.3, size_m=0.095)]
    assert world.execute("press_button").sensors["progress"] == PROGRESS_FRUIT_EXISTS
    assert world.execute("pick_fruit").sensors["progress"] == PROGRESS_HOLDING_OTHER_SIDE
    assert world.execute("place_fruit").sensors["progress"] == PROGRESS_CENTRE_SCALE_SIDE
    assert world.execute("pick_fruit").sensors["progress"] == PROGRESS_HOLDING_SCALE_SIDE
    assert world.execute("test_fruit").sensors["progress"] == PROGRESS_SCALE_ACTIVE


def test_config_errors_name_field_and_value() -> None:
    with pytest.raises(ConfigError, match=r"reset.button_on_probability=1.5.*<= 1.0"):
        WorldConfig.from_dict({"reset": {"button_on_probability": 1.5}})
    with pytest.raises(ConfigError, match=r"stages.place_until='x'.*integer"):
        WorldConfig.from_dict({"stages": {"place_until": "x"}})
    with pytest.raises(ConfigError, match="unknown field"):
        WorldConfig.from_dict({"layout": {"table_colour": 1}})
    with pytest.raises(ConfigError, match="non-decreasing"):
        StageConfig(explore_scale_off_until=3000, place_until=2500)
    assert WorldConfig.from_dict(WorldConfig().to_dict()) == WorldConfig()
