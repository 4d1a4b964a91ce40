"""``emdb reproduce``: planning, worker processes, resuming, failures, the CLI, and a short real reproduction."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from tests.twin.experiment.conftest import SHORT_TRIALS, ShortReproduction
from tests.twin.experiment.test_fixtures import write_run
from twin.cli.main import build_parser
from twin.cli.reproduce import config_from_args
from twin.experiment.executor import trials_written
from twin.experiment.report import AnalysisConfig
from twin.experiment.reproduce import (
    ReproduceConfig,
    RunSpec,
    pending_runs,
    plan_runs,
    reproduce,
)
from twin.experiment.run_folder import load_run

#: Levels of the stand-in runs (only the process mechanics are tested with them; the numbers come from the real
#: reproduction below).
LEVELS = {"baseline": 7.0, "top-down": 8.0, "full": 9.0}


def fake_run(spec: RunSpec) -> None:
    """Stands in for a run in a worker process: logs the call and its process, then writes a run folder."""
    if spec.seed == 99:
        raise RuntimeError("seed 99 always fails")
    spec.run_dir.mkdir(parents=True, exist_ok=True)
    with (spec.run_dir / "calls.txt").open("a") as handle:
        handle.write(f"{os.getpid()} {os.environ.get('OMP_NUM_THREADS')}\n")
    write_run(spec.run_dir.parent, spec.condition, spec.seed, LEVELS[spec.condition] + spec.seed * 0.2,
              spec.trials, real_store=True)


def calls(run_dir: Path) -> list[str]:
    path = run_dir / "calls.txt"
    return path.read_text().splitlines() if path.exists() else []


def test_plan_names_every_condition_and_seed(tmp_path: Path) -> None:
    config = ReproduceConfig(out_dir=tmp_path, seeds=2, conditions=("full", "baseline"), trials=10)
    names = [spec.run_dir.name for spec in plan_runs(config)]
    assert names == ["full_seed0", "full_seed1", "baseline_seed0", "baseline_seed1"]
    assert all(spec.run_dir.parent == tmp_path / "runs" for spec in plan_runs(config))


def test_bad_settings_are_named() -> None:
    with pytest.raises(ValueError, match="reproduce.seeds"):
        ReproduceConfig(seeds=0)
    with pytest.raises(ValueError, match="'random'"):
        ReproduceConfig(conditions=("random",))


def test_reproduce_runs_in_worker_processes_and_resumes(tmp_path: Path) -> None:
    config = ReproduceConfig(out_dir=tmp_path, seeds=2, jobs=2, trials=300)
    specs = plan_runs(config)
    done_dir = specs[0].run_dir
    write_run(done_dir.parent, specs[0].condition, specs[0].seed, 4.0, 300, real_store=True)  # already DONE
    partial = specs[1].run_dir
    write_run(partial.parent, specs[1].condition, specs[1].seed, 4.0, 300, done=False)  # interrupted
    assert [s.run_dir for s in pending_runs(specs)] == [s.run_dir for s in specs[1:]]
    outputs = reproduce(config, run_function=fake_run).outputs
    assert calls(done_dir) == []
    workers = {line.split()[0] for spec in specs[1:] for line in calls(spec.run_dir)}
    assert str(os.getpid()) not in workers
    assert {line.split()[1] for spec in specs[1:] for line in calls(spec.run_dir)} == {"1"}
    assert all(len(calls(spec.run_dir)) == 1 for spec in specs[1:])
    assert (tmp_path / "fig4_iterations_per_trial.png").is_file()
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert set(summary["conditions"]) == set(LEVELS)
    assert outputs.summaries["full"].seeds == (0, 1)
    assert trials_written(done_dir) == 300
    # a second call finds everything DONE and runs nothing
    reproduce(config, run_function=fake_run)
    assert all(len(calls(spec.run_dir)) == 1 for spec in specs[1:])


def test_failed_runs_are_reported_after_the_outputs(tmp_path: Path) -> None:
    config = ReproduceConfig(out_dir=tmp_path, seeds=1, jobs=1, trials=200, conditions=("baseline",))
    reproduce(config, run_function=fake_run)
    bad = RunSpec("baseline", 99, 200, tmp_path / "runs" / "baseline_seed99")
    from twin.experiment.reproduce import run_all

    failures = run_all([bad], jobs=1, run_function=fake_run)
    assert [spec.seed for spec, _ in failures] == [99]
    assert "seed 99 always fails" in failures[0][1]


def test_cli_builds_the_config() -> None:
    args = build_parser().parse_args(["reproduce", "--out", "x", "--seeds", "3", "--jobs", "2", "--trials", "50",
                                      "--conditions", "full", "baseline", "--no-show", "--smoothing", "5"])
    config = config_from_args(args)
    assert config == ReproduceConfig(out_dir=Path("x"), seeds=3, jobs=2, trials=50,
                                     conditions=("full", "baseline"),
                                     analysis=config.analysis)
    assert config.analysis.smoothing_window_trials == 5
    default = config_from_args(build_parser().parse_args(["reproduce"]))
    assert default.seeds == 10 and default.trials == 750 and default.jobs is None
    assert not args.show and build_parser().parse_args(["reproduce"]).show


def test_a_short_real_reproduction(short_reproduction: ShortReproduction) -> None:
    """Real runs of the three conditions in two worker processes: the outputs follow their run folders."""
    outcome = short_reproduction.outcome
    assert (outcome.completed_runs, outcome.planned_runs) == (3, 3)
    summary = json.loads((short_reproduction.out_dir / "summary.json").read_text())
    for condition in ("baseline", "top-down", "full"):
        run = load_run(short_reproduction.run_dir(condition))
        assert run.done and len(run.trial_iterations) == SHORT_TRIALS
        assert run.trial_iterations[:25].tolist() == [20.0] * 25  # stage 1 trials always run to the cap
        final = summary["conditions"][condition]["final_iterations_per_trial"]["mean"]
        assert final == pytest.approx(float(np.mean(run.trial_iterations[40:SHORT_TRIALS])))
        assert summary["conditions"][condition]["node_counts"]["goals"]["mean"] == sum(
            1 for node in run.nodes.values() if node.node_type == "goal")
    assert outcome.outputs.summaries["baseline"].trials_per_seed == (SHORT_TRIALS,)
    for name in ("report.md", "fig4_iterations_per_trial.png", "goal_graph_full.png", "goals_top-down.md"):
        assert (short_reproduction.out_dir / name).is_file(), name


def test_a_finished_reproduction_runs_nothing_again(short_reproduction: ShortReproduction) -> None:
    trials_files = [short_reproduction.run_dir(c) / "trials.csv" for c in ("baseline", "top-down", "full")]
    before = [path.stat().st_mtime_ns for path in trials_files]
    config = ReproduceConfig(out_dir=short_reproduction.out_dir, seeds=1, jobs=2, trials=SHORT_TRIALS,
                             analysis=AnalysisConfig(final_first_trial=41, final_last_trial=SHORT_TRIALS))
    assert pending_runs(plan_runs(config)) == []
    reproduce(config, run_function=fake_run)  # would write calls.txt if anything ran
    assert [path.stat().st_mtime_ns for path in trials_files] == before
    assert all(calls(path.parent) == [] for path in trials_files)
