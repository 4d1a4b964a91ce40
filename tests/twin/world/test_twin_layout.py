"""The discrete world on the twin's layout: the twin's draws and spots, chosen by name, config file or CLI."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from twin.cli.main import build_parser
from twin.cli.run import config_from_args
from twin.env.factory import make_world
from twin.errors import ConfigError
from twin.experiment.runs import RunSpec, execute_run
from twin.experiment.world_match import compare_fields, reset_percepts
from twin.world.arrangement import basket_xy, centre_spot_xy, draw_layout
from twin.world.config import WorldConfig
from twin.world.discrete import DiscreteEventWorld
from twin.world.frames import rep_xy, sim_polar
from twin.world.task import Stage, iteration_for_stage

TWIN = WorldConfig(layout_name="twin")


def twin_layout_world(seed: int, stage: Stage = Stage.CLASSIFY) -> DiscreteEventWorld:
    world = DiscreteEventWorld(TWIN, rng=np.random.default_rng(seed))
    world.set_iteration(iteration_for_stage(stage, TWIN))
    return world


@pytest.mark.parametrize("stage", [Stage.PLACE, Stage.CLASSIFY])
def test_reset_lays_out_the_twins_draw(stage: Stage) -> None:
    for seed in range(60):
        world = twin_layout_world(0, stage)
        world.reset(seed=seed)
        drawn = draw_layout(np.random.default_rng(seed), TWIN.reset, TWIN.twin_layout, stage)
        assert (world.scale_distance_m, world.scale_angle_rad) == sim_polar(*drawn.scale_xy_m)
        assert [(f.distance_m, f.angle_rad, f.size_m) for f in world.fruits] == [
            (*sim_polar(*f.xy_m), f.size_m) for f in drawn.fruits]
        assert (world.held is not None) == drawn.hold_closest and world.button_light == drawn.button_light


def test_reset_stays_inside_the_twin_layout() -> None:
    layout = TWIN.twin_layout
    world = twin_layout_world(3)
    for _ in range(200):
        world.reset()
        x, y = rep_xy(world.scale_distance_m, world.scale_angle_rad)
        assert layout.scale_x_m[0] <= x <= layout.scale_x_m[1]
        assert layout.scale_lateral_m[0] <= abs(y) <= layout.scale_lateral_m[1]
        for fruit in world.fruits:
            on_table = layout.collection_distance_m[0] <= fruit.distance_m <= layout.collection_distance_m[1]
            assert on_table or any(math.isclose(fruit.distance_m, d) for d in (
                layout.centre_distance_m, world.scale_distance_m, math.hypot(*basket_xy(layout, True))))


def test_policies_put_fruit_on_the_twins_spots() -> None:
    world = twin_layout_world(0)
    layout = TWIN.twin_layout
    while not (world.fruits and world.held is None):
        world.reset()
    world.execute("pick_fruit")
    held = world.held
    assert held is not None
    world.execute("place_fruit")  # across the midline, at the twin's centre spot
    side = "right" if world.fruits[held].angle_rad > 0 else "left"
    assert (world.fruits[held].distance_m, world.fruits[held].angle_rad) == sim_polar(*centre_spot_xy(layout, side))
    assert world.scene_view().fruit_on_centre_spot == (world.closest_fruit_index() == held)
    world.execute("pick_fruit")
    hand = "accept_fruit" if world.left_hand else "discard_fruit"
    world.execute(hand)
    expected = sim_polar(*basket_xy(layout, hand == "accept_fruit"))
    assert (world.fruits[held].distance_m, world.fruits[held].angle_rad) == pytest.approx(expected)


def test_ask_nicely_fills_the_twins_collection_area() -> None:
    world = twin_layout_world(1)
    world.reset()
    while world.fruits:
        world.reset()
    assert world.execute("ask_nicely").info["success"]
    low, high = TWIN.twin_layout.collection_distance_m
    assert world.fruits and all(low <= f.distance_m <= high for f in world.fruits)


def test_the_layouts_give_different_percepts_and_reference_stays_the_default() -> None:
    assert DiscreteEventWorld().config.layout_name == ""
    reference = reset_percepts(DiscreteEventWorld(WorldConfig()), WorldConfig(), range(200))
    twin = reset_percepts(DiscreteEventWorld(TWIN), TWIN, range(200))
    by_field = {m.field: m for m in compare_fields(reference, twin)}
    assert by_field["fruit_distance"].wasserstein > 0.1 and by_field["scale_distance"].wasserstein > 0.05
    assert by_field["button_light"].wasserstein < 0.05  # same reset probabilities


def test_layout_from_the_cli_and_from_a_condition_file(tmp_path: Path) -> None:
    args = build_parser().parse_args(["run", "--world", "discrete", "--layout", "twin", "--trials", "1"])
    assert config_from_args(args).spec.layout == "twin"
    args = build_parser().parse_args(["run", "--memory", "old/memory", "--restart-curriculum"])
    assert config_from_args(args).spec.restart_curriculum and config_from_args(args).spec.layout == ""
    condition = tmp_path / "twin-full.toml"
    condition.write_text((Path(__file__).resolve().parents[3] / "configs" / "full.toml").read_text()
                         + '\n[world]\nlayout_name = "twin"\n')
    for name, spec in (("cli", RunSpec(condition="full", trials=2, out=str(tmp_path / "cli"), layout="twin")),
                       ("file", RunSpec(condition=str(condition), trials=2, out=str(tmp_path / "file"))),
                       ("default", RunSpec(condition="full", trials=2, out=str(tmp_path / "default")))):
        execute_run(spec)
        recorded = json.loads((tmp_path / name / "config.json").read_text())["world_config"]["layout_name"]
        assert recorded == ("reference" if name == "default" else "twin"), name
    assert (tmp_path / "cli" / "iterations.csv").read_text() == (tmp_path / "file" / "iterations.csv").read_text()


def test_bad_layout_choices_are_one_line_errors(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="layout='reference' with world='twin'"):
        RunSpec(world="twin", layout="reference")
    with pytest.raises(ConfigError, match="restart_curriculum: only with memory"):
        RunSpec(restart_curriculum=True)
    with pytest.raises(ConfigError, match="world.layout_name='round'"):
        WorldConfig(layout_name="round")
    with pytest.raises(ConfigError, match="only the 'twin' layout"):
        make_world("twin", WorldConfig(layout_name="reference"), np.random.default_rng(0))
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "full"\n[world]\nlayout = "twin"\n')
    with pytest.raises(ConfigError, match="world.layout"):
        execute_run(RunSpec(condition=str(bad), trials=1, out=str(tmp_path / "bad")))


def test_world_config_with_the_twin_layout_survives_config_json() -> None:
    config = WorldConfig(layout_name="twin")
    assert WorldConfig.from_dict(json.loads(json.dumps(config.to_dict()))) == config
