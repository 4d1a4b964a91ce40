"""The embodied world honours the World contract and the discrete world's preconditions."""

from __future__ import annotations

from collections.abc import Iterator

import gymnasium
import numpy as np
import pytest

from tests.helpers import Situation, arrange_discrete, arrange_twin, discrete_world, twin_world
from twin.env.factory import make_world
from twin.sim.embodied import EmbodiedWorld
from twin.sim.scene import SceneFrame, remove_fruits, robot_description
from twin.world.base import World
from twin.world.config import WorldConfig
from twin.world.percept import PERCEPT_FIELDS
from twin.world.task import Stage

F = {name: i for i, name in enumerate(PERCEPT_FIELDS)}


@pytest.fixture(scope="module")
def world() -> Iterator[EmbodiedWorld]:
    made = twin_world()
    yield made
    made.close()


def test_reset_returns_a_valid_observation(world: EmbodiedWorld) -> None:
    assert isinstance(world, World)
    for seed in range(4):
        observation = world.reset(seed)
        assert observation.percept.shape == (10,)
        assert np.all((observation.percept >= 0) & (observation.percept <= 1))
        assert set(observation.sensors) == {"place", "classify", "progress"}
        assert {"policy", "success", "reason", "stage", "state"} <= set(observation.info)
        assert observation.info["stage"] == int(Stage.CLASSIFY)


def test_percept_uses_the_sim_angle_convention(world: EmbodiedWorld) -> None:
    arrange_twin(world, Situation(fruit_side="right", scale_side="left"))
    percept = world.execute("press_button").percept
    assert percept[F["fruit_angle"]] > 0.5  # right = positive SIM angle
    assert percept[F["scale_angle"]] < 0.5
    assert world.fruit_names() and world.scene.fruits[world.fruit_names()[0]][0] >= 0
    detection = world.driver.detect()[0]
    assert detection.position_m[1] < 0  # ... and the robot's right is -y in REP-103


@pytest.mark.parametrize("policy", ["pick_fruit", "test_fruit", "accept_fruit", "discard_fruit", "change_hands",
                                    "place_fruit"])
def test_failed_preconditions_match_the_discrete_world_on_an_empty_table(world: EmbodiedWorld, policy: str) -> None:
    reference = discrete_world()
    arrange_discrete(reference, Situation("left", "left"))
    reference.fruits = []
    arrange_twin(world, Situation("left", "left"))
    remove_fruits(world.scene)
    expected = reference.execute(policy)
    got = world.execute(policy)
    assert not got.info["success"]
    assert got.info["reason"] == expected.info["reason"]
    np.testing.assert_array_equal(got.percept[5:], expected.percept[5:])


def test_ask_nicely_adds_fruit_only_to_an_empty_table(world: EmbodiedWorld) -> None:
    arrange_twin(world, Situation("left", "left"))
    refused = world.execute("ask_nicely")
    assert not refused.info["success"] and refused.info["reason"] == "there are fruits on the table"
    remove_fruits(world.scene)
    assert world.execute("ask_nicely").percept[F["fruit_distance"]] < 1.0
    assert 1 <= len(world.fruit_names()) <= 3


def test_state_round_trip(world: EmbodiedWorld) -> None:
    world.reset(5)
    world.execute("pick_fruit")
    state = world.get_state()
    percept = world.execute("press_button").percept
    world.reset(6)
    world.set_state(state)
    restored = world.get_state()
    assert restored["held"] == state["held"]
    assert restored["task"] == state["task"]
    for a, b in zip(restored["fruits"], state["fruits"], strict=True):
        np.testing.assert_allclose(a["position_m"], b["position_m"], atol=1e-9)
    np.testing.assert_allclose(list(restored["joints"].values()), list(state["joints"].values()), atol=1e-9)
    again = world.execute("press_button").percept
    np.testing.assert_allclose(again, percept, atol=1e-3)


def test_frame_listener_reports_poses_at_its_rate() -> None:
    world = twin_world()
    frames: list[SceneFrame] = []
    try:
        world.add_frame_listener(frames.append, 30.0)
        world.reset(1)
        start = world.driver.time_s()
        world.execute("press_button")
        elapsed = world.driver.time_s() - start
    finally:
        world.close()
    assert len(frames) >= 30.0 * elapsed * 0.9
    times = np.array([f.time_s for f in frames])
    assert np.all(np.diff(times) > 0)
    frame = frames[-1]
    assert len(frame.joint_names) == 17 and frame.joint_positions.shape == (17,)
    assert {"scale", "basket_accept", "basket_reject", "button", "arm_left_7_link"} <= set(frame.poses)
    position, quaternion = frame.poses["scale"]
    assert position.shape == (3,) and quaternion.shape == (4,)


def test_robot_description_is_the_prepared_urdf() -> None:
    text = robot_description()
    assert "<robot" in text and "arm_left_1_joint" in text and "gazebo" not in text


def test_factory_and_gymnasium_environment_give_the_twin() -> None:
    made = make_world("twin", WorldConfig(), np.random.default_rng(0))
    try:
        assert isinstance(made, EmbodiedWorld)
    finally:
        made.close()
    env = gymnasium.make("twin.env.gym_env:emdb/FruitShop-v0", world="twin")
    try:
        observation, info = env.reset(seed=3)
        assert observation.shape == (10,)
        light = observation[F["button_light"]]
        observation, reward, terminated, truncated, info = env.step(7)  # press_button
        assert info["policy"] == "press_button" and info["success"], info["reason"]
        assert observation[F["button_light"]] == 1.0 - light
        assert reward == 0.0 and not terminated and not truncated
    finally:
        env.close()
