"""Slow end-to-end physics tests on the PyBullet twin (``pytest -m slow``; CI runs them)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from logs.reader import open_bag
from twin.cli.run import RunCommandConfig, run_command
from twin.env.factory import make_world
from twin.world.config import WorldConfig
from twin.world.scripted import ScriptedClassifier, run_scripted_trial
from twin.world.task import Stage, iteration_for_stage

pytestmark = pytest.mark.slow


def test_scripted_policy_classifies_on_the_twin_from_several_resets() -> None:
    config = WorldConfig()
    world = make_world("twin", config, np.random.default_rng(7))
    world.set_iteration(iteration_for_stage(Stage.CLASSIFY, config))
    policy = ScriptedClassifier(config.percept)
    unclassified = []
    try:
        for trial in range(6):
            outcome = run_scripted_trial(world, policy, 20)
            if not outcome.classified:
                unclassified.append((trial, outcome.last.info["policy"], outcome.last.info.get("reason")))
    finally:
        world.close()
    # A fruit the top power grasp cannot reach (a small fruit deep in a basket beside the shoulder) blocks a trial
    # on the twin (docs/fidelity.md, "Twin skill failures"); with seed 7 that is one trial of six (trial 5).
    assert len(unclassified) <= 1, unclassified
    assert all(policy == "pick_fruit" for _, policy, _ in unclassified), unclassified


def test_architecture_runs_on_the_twin_and_records_a_bag(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    result = run_command(RunCommandConfig(condition="full", world="twin", trials=2, out=str(tmp_path / "run"),
                                          progress=False, bag=str(bag)))
    assert result.trials == 2 and result.iterations == 40  # curriculum stage 1: every trial is 20 iterations
    rows = (tmp_path / "run" / "trials.csv").read_text().strip().splitlines()
    assert len(rows) == 3  # header + 2 trials
    topics = open_bag(bag).topics
    for topic in ("/robot_description", "/joint_states", "/tf"):
        assert topics[topic].count > 0, topic
    assert sum(info.count for info in topics.values()) > 40


def test_memory_learned_on_the_discrete_world_continues_on_the_twin(tmp_path: Path) -> None:
    discrete = run_command(RunCommandConfig(condition="full", world="discrete", trials=30,
                                            out=str(tmp_path / "discrete"), progress=False))
    assert discrete.done
    twin = run_command(RunCommandConfig(condition="full", world="twin", trials=1, out=str(tmp_path / "twin"),
                                        memory=str(tmp_path / "discrete" / "memory"), progress=False))
    assert twin.trials == 1

    def learned_nodes(run: str) -> dict[str, int]:
        nodes = json.loads((tmp_path / run / "memory.json").read_text())["nodes"]
        return {n["name"]: n["points"] for n in nodes if n["origin"] not in ("intrinsic", "mission")}

    before, after = learned_nodes("discrete"), learned_nodes("twin")
    assert before, "the discrete run learned no nodes to transfer"
    assert set(before) <= set(after)
    assert all(after[name] >= points for name, points in before.items())
