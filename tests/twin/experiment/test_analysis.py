"""The experiment's outputs from synthetic run folders: figures, goal tables, summary.json, report.md."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tests.twin.experiment.test_fixtures import FakeClassSource, write_run
from twin.experiment.analysis import analyse
from twin.experiment.report import AnalysisConfig
from twin.experiment.run_folder import load_run

LEVELS = {"baseline": 4.0, "top-down": 11.0, "full": 5.0}


def make_runs(tmp_path: Path, levels: dict[str, float], seeds: int = 3, bottom_up: bool = True,
              trials: int = 750) -> tuple[list[Any], dict[Path, FakeClassSource]]:
    runs, sources = [], {}
    for condition, level in levels.items():
        for seed in range(seeds):
            run_dir, source = write_run(tmp_path / "runs", condition, seed, level + 0.3 * seed, trials,
                                        bottom_up=bottom_up)
            sources[run_dir / "memory"] = source
            runs.append(load_run(run_dir))
    return runs, sources


def test_outputs_and_numbers_follow_the_data(tmp_path: Path) -> None:
    runs, sources = make_runs(tmp_path, LEVELS)
    out = tmp_path / "out"
    outputs = analyse(runs, out, 750, AnalysisConfig(), loader=lambda d: sources[d])
    for name in ("fig4_iterations_per_trial.png", "goal_graph_full.png", "goal_graph_top-down.png",
                 "goals_full.md", "goals_top-down.md", "fig7_activation_areas.png", "summary.json", "report.md"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    summary = json.loads((out / "summary.json").read_text())
    for condition in LEVELS:
        per_seed = [float(np.mean(r.trial_iterations[650:750])) for r in runs if r.condition == condition]
        final = summary["conditions"][condition]["final_iterations_per_trial"]
        assert final["mean"] == pytest.approx(np.mean(per_seed))
        assert final["std"] == pytest.approx(np.std(per_seed, ddof=1))
        assert (final["minimum"], final["maximum"]) == (pytest.approx(min(per_seed)), pytest.approx(max(per_seed)))
        stable = summary["conditions"][condition]["stable_trial"]
        assert stable is not None and 150 < stable < 750
        assert summary["conditions"][condition]["node_counts"]["goals"]["mean"] == 8
        assert summary["conditions"][condition]["node_counts"]["pnodes"]["mean"] == 2
    assert summary["stage_boundary_trials"] == [25.0, 125.0, 150.0]
    checks = {c["name"]: c["passed"] for c in summary["checks"]}
    assert checks["full <= 6 iterations per trial"] is True
    assert checks["baseline <= 5 iterations per trial"] is True
    assert checks["top-down >= 1.6 x full"] is True
    assert checks["bottom-up link: classification goal -> scale-activation goal"] is True
    assert checks["bottom-up link: placing goal -> grasp goal"] is True
    table = (out / "goals_full.md").read_text()
    assert "fruit_in_left_hand = 1" in table and "fruit grasped with left gripper" in table
    assert "weighing scale activated" in table and "fruit classified properly" in table
    report = (out / "report.md").read_text()
    assert f"{summary['conditions']['full']['final_iterations_per_trial']['mean']:.2f}" in report
    assert "PASS" in report and "standard error" in report
    assert outputs.fig4 == out / "fig4_iterations_per_trial.png"


def test_checks_fail_when_the_data_says_so(tmp_path: Path) -> None:
    runs, sources = make_runs(tmp_path, {"baseline": 7.0, "top-down": 8.0, "full": 7.0}, seeds=2,
                              bottom_up=False)
    outputs = analyse(runs, tmp_path / "out", 750, AnalysisConfig(), loader=lambda d: sources[d])
    results = {check.name: check.passed for check in outputs.checks}
    assert results["full <= 6 iterations per trial"] is False
    assert results["baseline <= 5 iterations per trial"] is False
    assert results["top-down >= 1.6 x full"] is False
    assert results["bottom-up link: classification goal -> scale-activation goal"] is False
    assert results["bottom-up link: placing goal -> grasp goal"] is False
    assert "FAIL" in (tmp_path / "out" / "report.md").read_text()


def test_missing_conditions_give_no_verdict(tmp_path: Path) -> None:
    runs, sources = make_runs(tmp_path, {"baseline": 4.0}, seeds=2, trials=300)
    outputs = analyse(runs, tmp_path / "out", 300, AnalysisConfig(final_first_trial=201, final_last_trial=300),
                      loader=lambda d: sources[d])
    results = {check.name: check.passed for check in outputs.checks}
    level = np.mean([np.mean(r.trial_iterations[200:300]) for r in runs])
    assert results["baseline <= 5 iterations per trial"] is bool(level <= 5.0)
    assert results["top-down >= 1.6 x full"] is None
    assert not (tmp_path / "out" / "goal_graph_full.png").exists()


def test_representative_seed_is_the_median_one(tmp_path: Path) -> None:
    runs, sources = make_runs(tmp_path, {"full": 5.0}, seeds=3)
    outputs = analyse(runs, tmp_path / "out", 750, AnalysisConfig(), loader=lambda d: sources[d])
    finals = {r.seed: float(np.mean(r.trial_iterations[650:750])) for r in runs}
    ordered = sorted(finals, key=finals.__getitem__)
    assert outputs.summaries["full"].representative_seed == ordered[1]
    assert f"seed {ordered[1]}" in (tmp_path / "out" / "goals_full.md").read_text()
