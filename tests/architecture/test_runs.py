"""Short end-to-end runs: every condition, determinism, resume equality, memory transfer, the CLI function."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import pytest

from architecture.checkpoint import read_loop
from architecture.classifier import ENGINE
from architecture.config import CONDITION_NAMES, builtin_condition, load_condition
from architecture.errors import ArchitectureConfigError
from architecture.numeric_provenance import PROVENANCE_FILE, current_provenance, read_provenance, started_counts
from architecture.run import RunConfig, resume, run, run_rng
from twin.env.factory import make_world
from twin.world.config import StageConfig, WorldConfig

#: Curriculum squeezed into a few hundred iterations so short runs reach the classify stage.
SHORT = WorldConfig(stages=StageConfig(explore_scale_off_until=60, place_until=160, explore_scale_on_until=200))
ROOT = Path(__file__).resolve().parents[2]


def _run(tmp: Path, condition: str, seed: int = 0, trials: int = 20, **kwargs: object):  # type: ignore[no-untyped-def]
    rng = run_rng(seed)
    config = RunConfig(condition=builtin_condition(condition), seed=seed, trials=trials, out_dir=str(tmp),
                       world_config=SHORT.to_dict(), **kwargs)  # type: ignore[arg-type]
    return run(config, make_world("discrete", SHORT, rng), rng=rng)


@pytest.mark.parametrize("condition", CONDITION_NAMES)
def test_short_run_of_each_condition(tmp_path: Path, condition: str) -> None:
    result = _run(tmp_path, condition, trials=15)
    assert result.done and result.trials == 15 and result.iterations <= 300
    rows = (tmp_path / "trials.csv").read_text().splitlines()
    assert rows[0] == "iteration,trial,iterations,finished" and len(rows) == 16
    per_trial = [int(r.split(",")[2]) for r in rows[1:]]
    assert sum(per_trial) == result.iterations and all(n == 20 for n in per_trial[:10])  # no success before it. 200
    assert len((tmp_path / "iterations.csv").read_text().splitlines()) == result.iterations + 1
    snapshot = json.loads((tmp_path / "memory.json").read_text())
    goals = [n for n in snapshot["nodes"] if n["type"] == "goal"]
    classes = {n["class"] for n in goals}
    if condition == "baseline":
        assert {n["name"] for n in goals} >= {"novelty_goal", "goal_0"}  # progress rewarded after it. 200
    else:
        assert "effect_goal" in classes
    assert (tmp_path / "DONE").is_file() and (tmp_path / "memory" / "checkpoint.json").is_file()
    for name in ("config.json", "events.jsonl"):
        assert (tmp_path / name).is_file()


def test_same_seed_same_trials(tmp_path: Path) -> None:
    _run(tmp_path / "a", "full", seed=3)
    _run(tmp_path / "b", "full", seed=3)
    _run(tmp_path / "c", "full", seed=4)
    a, b, c = ((tmp_path / d / "iterations.csv").read_text() for d in "abc")
    assert a == b and a != c
    assert (tmp_path / "a" / "trials.csv").read_text() == (tmp_path / "b" / "trials.csv").read_text()


@pytest.mark.parametrize("stop", [37, 211])
def test_resume_gives_the_same_trials(tmp_path: Path, stop: int) -> None:
    _run(tmp_path / "whole", "full", seed=1, trials=16)
    first = _run(tmp_path / "split", "full", seed=1, trials=16, stop_after_iterations=stop)
    assert first.interrupted and not first.done and first.iterations == stop
    rng = run_rng(1)
    second = resume(tmp_path / "split", make_world("discrete", SHORT, rng), rng=rng)
    assert second.done
    for name in ("trials.csv", "iterations.csv", "events.jsonl"):
        assert (tmp_path / "split" / name).read_text() == (tmp_path / "whole" / name).read_text(), name


def test_memory_transfers_to_a_new_run(tmp_path: Path) -> None:
    _run(tmp_path / "old", "full", seed=2, trials=15)
    old = json.loads((tmp_path / "old" / "memory.json").read_text())
    result = _run(tmp_path / "new", "full", seed=5, trials=2, memory_from=str(tmp_path / "old" / "memory"))
    assert result.done and result.iterations <= 40
    new = json.loads((tmp_path / "new" / "memory.json").read_text())
    assert {n["name"] for n in old["nodes"]} <= {n["name"] for n in new["nodes"]}


def _rows(path: Path) -> list[list[str]]:
    return [line.split(",") for line in path.read_text().splitlines()[1:]]


def test_transferred_memory_continues_at_its_stage_and_iteration(tmp_path: Path) -> None:
    _run(tmp_path / "old", "full", seed=2, trials=15)
    old_loop = read_loop(tmp_path / "old" / "memory")
    old_iteration = int(old_loop["agent"]["iteration"])
    assert old_iteration > 200 and old_loop["stage"] == 4  # SHORT: classify stage after iteration 200
    result = _run(tmp_path / "new", "full", seed=5, trials=3, memory_from=str(tmp_path / "old" / "memory"))
    config = json.loads((tmp_path / "new" / "config.json").read_text())
    assert config["start_iteration"] == old_iteration and not config["restart_curriculum"]
    iterations = _rows(tmp_path / "new" / "iterations.csv")
    assert int(iterations[0][0]) == old_iteration + 1 and {row[2] for row in iterations} == {"4"}
    trials = _rows(tmp_path / "new" / "trials.csv")
    assert [int(row[1]) for row in trials] == [0, 1, 2]  # trials are counted afresh on the new world
    assert result.iterations == len(iterations) == sum(int(row[2]) for row in trials)


def test_restart_curriculum_starts_the_stages_over(tmp_path: Path) -> None:
    _run(tmp_path / "old", "full", seed=2, trials=15)
    _run(tmp_path / "new", "full", seed=5, trials=2, memory_from=str(tmp_path / "old" / "memory"),
         restart_curriculum=True)
    iterations = _rows(tmp_path / "new" / "iterations.csv")
    assert iterations[0][0] == "1" and iterations[0][2] == "1"
    assert json.loads((tmp_path / "new" / "config.json").read_text())["start_iteration"] == 0


def test_transfer_refuses_a_world_with_other_stage_thresholds(tmp_path: Path) -> None:
    _run(tmp_path / "old", "full", seed=2, trials=15)
    rng = run_rng(5)
    config = RunConfig(condition=builtin_condition("full"), seed=5, trials=2, out_dir=str(tmp_path / "new"),
                       memory_from=str(tmp_path / "old" / "memory"))
    with pytest.raises(ArchitectureConfigError, match="stage 4.*stage 1"):
        run(config, make_world("discrete", WorldConfig(), rng), rng=rng)  # default thresholds: still stage 1


def test_transferred_run_resumes_to_the_same_trials(tmp_path: Path) -> None:
    _run(tmp_path / "old", "full", seed=2, trials=15)
    memory = str(tmp_path / "old" / "memory")
    _run(tmp_path / "whole", "full", seed=5, trials=4, memory_from=memory)
    first = _run(tmp_path / "split", "full", seed=5, trials=4, memory_from=memory, stop_after_iterations=9)
    assert first.interrupted and first.iterations == 9
    rng = run_rng(5)
    second = resume(tmp_path / "split", make_world("discrete", SHORT, rng), rng=rng)
    assert second.done
    for name in ("trials.csv", "iterations.csv"):
        assert (tmp_path / "split" / name).read_text() == (tmp_path / "whole" / name).read_text(), name


def test_condition_files_match_the_builtin_conditions() -> None:
    for name in CONDITION_NAMES:
        assert load_condition(ROOT / "configs" / f"{name}.toml") == builtin_condition(name)


def test_run_command(tmp_path: Path) -> None:
    from twin.cli.run import RunCommandConfig, run_command

    out = tmp_path / "cli"
    result = run_command(RunCommandConfig(condition="baseline", seed=0, trials=2, out=str(out), progress=False))
    assert result.done and json.loads((out / "config.json").read_text())["condition"] == "baseline"


def test_a_run_records_its_numeric_setting_and_a_resume_elsewhere_warns(
        tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    folder = tmp_path / "run"
    _run(folder, "baseline", seed=3, trials=6, stop_after_iterations=5)
    recorded = read_provenance(folder)
    assert recorded["started"] == current_provenance() and recorded["resumed"] == []
    assert recorded["started"]["numpy"] == np.__version__
    rng = run_rng(3)
    with caplog.at_level(logging.WARNING, logger="emdb.provenance"):
        resume(folder, make_world("discrete", SHORT, rng), rng=rng, stop_after_iterations=10)
    assert not caplog.records  # the same machine: nothing to say
    # Another CPU (another BLAS kernel) changes no bit: nothing to say. Another numpy may: a warning.
    data = read_provenance(folder)
    data["started"]["blas_core"] = "Zen-from-elsewhere"
    data["started"]["cpu"] = "a CPU from elsewhere"
    (folder / PROVENANCE_FILE).write_text(json.dumps(data))
    rng = run_rng(3)
    with caplog.at_level(logging.WARNING, logger="emdb.provenance"):
        resume(folder, make_world("discrete", SHORT, rng), rng=rng, stop_after_iterations=15)
    assert not caplog.records
    data = read_provenance(folder)
    data["started"]["numpy"] = "0.0-from-elsewhere"
    (folder / PROVENANCE_FILE).write_text(json.dumps(data))
    rng = run_rng(3)
    with caplog.at_level(logging.WARNING, logger="emdb.provenance"):
        assert resume(folder, make_world("discrete", SHORT, rng), rng=rng).done
    assert "numpy: 0.0-from-elsewhere ->" in caplog.text and "may round differently" in caplog.text
    assert len(read_provenance(folder)["resumed"]) == 3
    assert started_counts([folder, tmp_path / "no-record"], "cpu") == {"a CPU from elsewhere": 1, "unknown": 1}
    assert started_counts([folder], "engine") == {ENGINE: 1}
