"""A scripted classifier on both worlds through the Gymnasium API.

Runs the hand-written expert (``twin.world.scripted.ScriptedClassifier``) for a few episodes of
``emdb/FruitShop-v0`` on the discrete-event world and on the PyBullet twin (headless), and prints the mean steps
per episode and how many fruits were classified correctly.

    python examples/scripted_classifier.py --episodes 5 --worlds discrete twin
"""

from __future__ import annotations

import argparse

from architecture.runtime import configure_process

configure_process()  # one thread per process, before numpy and torch load

import gymnasium  # noqa: E402
import numpy as np  # noqa: E402

import twin.env.gym_env  # noqa: E402,F401  (registers emdb/FruitShop-v0)
from twin.world.base import Observation  # noqa: E402
from twin.world.policies import POLICY_NAMES  # noqa: E402
from twin.world.scripted import ScriptedClassifier  # noqa: E402


def run_episodes(world: str, episodes: int, seed: int) -> tuple[float, int]:
    """Plays ``episodes`` episodes on ``world``; returns (mean steps per episode, correct classifications)."""
    env = gymnasium.make("emdb/FruitShop-v0", world=world)
    expert = ScriptedClassifier()
    steps_per_episode, classified = [], 0
    try:
        for episode in range(episodes):
            percept, info = env.reset(seed=seed + episode)
            expert.reset()
            steps, done = 0, False
            while not done:
                observation = Observation(percept.astype(np.float64), info["sensors"], info)
                action = POLICY_NAMES.index(expert.act(observation))
                percept, reward, terminated, truncated, info = env.step(action)
                steps += 1
                classified += int(float(reward) > 0)
                done = terminated or truncated
            steps_per_episode.append(steps)
    finally:
        env.close()
    return float(np.mean(steps_per_episode)), classified


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=5, help="episodes per world (default: %(default)s)")
    parser.add_argument("--worlds", nargs="+", default=["discrete", "twin"], choices=["discrete", "twin"])
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    for world in args.worlds:
        mean_steps, classified = run_episodes(world, args.episodes, args.seed)
        print(f"{world}: {classified}/{args.episodes} classified, {mean_steps:.1f} steps per episode")


if __name__ == "__main__":
    main()
