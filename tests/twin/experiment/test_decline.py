"""The top-down decline measures (:mod:`twin.experiment.decline`) on a run folder whose answers are known."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tests.twin.experiment.test_fixtures import write_trials
from twin.experiment.decline import decline_findings, decline_markdown
from twin.experiment.run_folder import load_run


def write_folder(run_dir: Path, trials: int = 200, learned_at: int = 120) -> None:
    """One iteration per trial; the scale goal is rewarded (so active) up to its learning, never after."""
    run_dir.mkdir(parents=True)
    levels = np.full(trials, 5.0)
    levels[150:180] = 1.0  # the best (lowest) level, at trials 151-180
    write_trials(run_dir / "trials.csv", levels)
    rows = ["iteration,trial,stage,policy,success,rewards,n_goals,n_pnodes,n_cnodes"]
    for index in range(trials):
        rewards = {"effect_scale_active": 0.0} if index + 1 <= learned_at else {"novelty_goal": 0.0}
        text = json.dumps(rewards).replace('"', '""')
        rows.append(f'{index + 1},{index},4,pick_fruit,1,"{text}",5,2,2')
    (run_dir / "iterations.csv").write_text("\n".join(rows) + "\n")
    events = [{"iteration": 10, "kind": "node_created", "node": "reach_pnode_0", "node_type": "goal", "target": "",
               "origin": "top-down", "confidence": 0.0},
              {"iteration": learned_at, "kind": "goal_learned", "node": "effect_scale_active", "node_type": "goal",
               "target": "", "origin": "effect", "confidence": 0.96}]
    (run_dir / "events.jsonl").write_text("".join(json.dumps(e) + "\n" for e in events))
    nodes = [{"name": "reach_pnode_0", "type": "goal", "class": "pnode_goal", "origin": "top-down",
              "inbound": ["goal_1"], "link_origins": {"goal_1": "top-down"}, "confidence": 0.9},
             {"name": "p_accept", "type": "pnode", "origin": "mission", "goal": "goal_1", "policy": "accept_fruit",
              "confidence": 0.9, "subgoal": "reach_pnode_0"},
             {"name": "p_test", "type": "pnode", "origin": "top-down", "goal": "reach_pnode_0", "policy": "test_fruit",
              "confidence": 0.55, "subgoal": ""}]
    (run_dir / "memory.json").write_text(json.dumps({"iteration": trials, "nodes": {str(i): n
                                                                                  for i, n in enumerate(nodes)}}))
    config = {"condition": "top-down", "seed": 3, "architecture": {"internal_effectance": {"min_confidence": 0.84}}}
    (run_dir / "config.json").write_text(json.dumps(config))


def test_findings_follow_the_folder(tmp_path: Path) -> None:
    write_folder(tmp_path / "run")
    found = decline_findings(load_run(tmp_path / "run"))
    assert found.seed == 3 and found.scale_learned_trial == 120
    assert found.subgoals_created == {"reach_pnode_0": 10}
    assert found.scale_goal_share == (1.0, 1.0, 0.4, 0.0)
    assert found.share_after_learning() == 0.0
    assert found.share_before_learning(first_trial=1) == 1.0
    assert 151 <= found.best_trial <= 180 and found.final_level == pytest.approx((70 * 5.0 + 30 * 1.0) / 100)
    assert [(p.name, p.success_rate, p.has_subgoal) for p in found.subgoal_pnodes] == [("p_test", 0.55, False)]
    assert found.tested_subgoals == frozenset({"reach_pnode_0"})
    text = decline_markdown([found])
    assert "In 1 of 1 seeds the scale-activation goal is learned, at trials 120–120" in text
    assert "in 1 of 1 it is never active again" in text
    assert "end at success rates 0.55–0.55, 0 of them got a sub-goal" in text
