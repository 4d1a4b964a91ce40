"""Reset randomisation, determinism, the scripted classifier over many seeds, and the Gymnasium env."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.utils.env_checker import check_env

import twin.env.gym_env  # noqa: F401  (registers the env)
from twin.env.gym_env import ENV_ID
from twin.world.config import WorldConfig
from twin.world.discrete import DiscreteEventWorld
from twin.world.policies import POLICY_NAMES
from twin.world.scripted import ScriptedClassifier, run_scripted_trial
from twin.world.task import Stage, iteration_for_stage


def classify_world(seed: int) -> DiscreteEventWorld:
    config = WorldConfig()
    world = DiscreteEventWorld(config, rng=np.random.default_rng(seed))
    world.set_iteration(iteration_for_stage(Stage.CLASSIFY, config))
    return world


def test_random_policy_trajectories_are_identical_for_one_seed() -> None:
    def trajectory(seed: int) -> list[tuple[float, ...]]:
        world = classify_world(seed)
        chooser = np.random.default_rng(99)
        out = [tuple(world.reset().percept)]
        for step in range(400):
            if step % 20 == 19:
                out.append(tuple(world.reset().percept))
            obs = world.execute(POLICY_NAMES[int(chooser.integers(8))])
            out.append((*obs.percept, *obs.sensors.values()))
        return out

    assert trajectory(5) == trajectory(5)
    assert trajectory(5) != trajectory(6)


def test_reset_statistics_match_the_reference() -> None:
    world = classify_world(1)
    n = 4000
    empty = holding = button = extra_sites = 0
    counts = []
    for _ in range(n):
        obs = world.reset()
        state = obs.info["state"]
        counts.append(len(state["fruits"]))
        empty += not state["fruits"]
        holding += state["held"] is not None
        button += state["button_light"]
    assert abs(empty / n - 1 / 8) < 0.02
    assert abs(holding / n - 0.4375) < 0.03
    assert abs(button / n - 0.5) < 0.03
    assert max(counts) == 4 and min(counts) == 0
    del extra_sites


def test_place_stage_never_puts_extra_fruit_on_centre() -> None:
    config = WorldConfig()
    world = DiscreteEventWorld(config, rng=np.random.default_rng(3))
    world.set_iteration(iteration_for_stage(Stage.PLACE, config))
    for _ in range(500):
        world.reset()
        assert not any(world.on_centre_spot(f) for f in world.fruits)


def test_scripted_policy_classifies_from_any_reset() -> None:
    world = classify_world(0)
    policy = ScriptedClassifier()
    for seed in range(1000):
        outcome = run_scripted_trial(world, policy, 20, seed=seed)
        assert outcome.classified, f"seed {seed}: not classified in 20 steps; state {outcome.last.info['state']}"


def test_gym_env_passes_checker_and_is_deterministic() -> None:
    env = gym.make(ENV_ID)
    check_env(env.unwrapped)
    assert isinstance(env.action_space, gym.spaces.Discrete) and env.action_space.n == 8
    first, _ = env.reset(seed=11)
    again, _ = env.reset(seed=11)
    assert np.array_equal(first, again)


def test_gym_env_rewards_and_ends_on_classification() -> None:
    env = gym.make(ENV_ID)
    policy = ScriptedClassifier()
    percept, info = env.reset(seed=4)
    from twin.world.base import Observation
    total, steps, terminated = 0.0, 0, False
    obs = Observation(percept.astype(np.float64), info["sensors"], info)
    while not terminated:
        action = POLICY_NAMES.index(policy.act(obs))
        percept, reward, terminated, truncated, info = env.step(action)
        obs = Observation(percept.astype(np.float64), info["sensors"], info)
        total += float(reward)
        steps += 1
        assert not truncated
    assert total == 1.0 and steps <= 20


def test_gym_env_truncates_after_20_steps() -> None:
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    truncated = False
    for step in range(20):
        _, reward, terminated, truncated, _ = env.step(POLICY_NAMES.index("press_button"))
        assert reward == 0.0 and not terminated
        assert truncated == (step == 19)
