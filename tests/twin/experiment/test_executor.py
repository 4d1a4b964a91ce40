"""The executor's backends: worker death retried, failures reported, Ctrl-C-free runs; Ray gives the same files."""

from __future__ import annotations

import filecmp
from pathlib import Path

import pytest

from tests.twin.experiment.executor_jobs import Job, attempts, job
from twin.errors import ConfigError
from twin.experiment.executor import ExecutorConfig, run_tasks
from twin.experiment.study import load_study, run_study


def test_a_dead_worker_loses_only_its_run_which_is_retried(tmp_path: Path) -> None:
    specs = [Job(tmp_path / "ok", "finish"), Job(tmp_path / "dies-once", "die-once"),
             Job(tmp_path / "dies", "die-always"), Job(tmp_path / "raises", "raise")]
    reports: list[tuple[int, int, int, int]] = []
    failures = run_tasks(specs, job, ExecutorConfig(jobs=2, retries=2, poll_s=0.05),
                         progress=lambda *values: reports.append(values))
    failed = {spec.run_dir.name: error for spec, error in failures}
    assert set(failed) == {"dies", "raises"}
    assert "this run always fails" in failed["raises"] and "died 3 times" in failed["dies"]
    assert (attempts(tmp_path / "ok"), attempts(tmp_path / "dies-once")) == (1, 2)
    assert (attempts(tmp_path / "dies"), attempts(tmp_path / "raises")) == (3, 1)  # a raised error is not retried
    assert (tmp_path / "dies-once" / "DONE").is_file()
    assert reports[-1] == (4, 4, 6, 12)
    # done runs are skipped on the next call
    assert {s.run_dir.name for s, _ in run_tasks(specs, job, ExecutorConfig(jobs=2, retries=0))} == {"dies", "raises"}
    assert attempts(tmp_path / "ok") == 1


def test_bad_executor_settings_are_named() -> None:
    with pytest.raises(ConfigError, match="executor.jobs"):
        ExecutorConfig(jobs=0)
    with pytest.raises(ConfigError, match="executor.ray_address"):
        ExecutorConfig(ray_address="")


@pytest.fixture(scope="module")
def local_ray():  # type: ignore[no-untyped-def]
    """A private Ray instance for this module: 2 CPUs, dashboard off, loopback only."""
    ray = pytest.importorskip("ray")
    from twin.experiment.executor import start_ray

    start_ray(ExecutorConfig(jobs=2, ray_address="local"))
    yield ray
    ray.shutdown()


def test_both_backends_write_byte_identical_trials(tmp_path: Path, local_ray: object) -> None:
    study_file = tmp_path / "tiny.toml"
    study_file.write_text('name = "tiny"\nseeds = 1\ntrials = 30\nfinal_trials = [21, 30]\nbases = ["full"]\n'
                          '[[grid]]\nbases = ["full"]\nvalues = { "learning.policy_choice" = ["argmax"] }\n')
    study = load_study(study_file)
    local = run_study(study, tmp_path / "local", ExecutorConfig(jobs=2))
    on_ray = run_study(study, tmp_path / "ray", ExecutorConfig(jobs=2, ray_address="local"))
    assert local.completed_runs == on_ray.completed_runs == 2
    names = sorted(p.name for p in (tmp_path / "local" / "runs").iterdir())
    assert names == ["full+policy_choice=argmax_seed0", "full_seed0"]
    for name in names:
        assert filecmp.cmp(tmp_path / "local" / "runs" / name / "trials.csv",
                           tmp_path / "ray" / "runs" / name / "trials.csv", shallow=False), name
    assert (tmp_path / "ray" / "study.json").read_text() == (tmp_path / "local" / "study.json").read_text()


def test_ray_retries_a_run_whose_worker_died(tmp_path: Path, local_ray: object) -> None:
    specs = [Job(tmp_path / "dies-once", "die-once"), Job(tmp_path / "raises", "raise")]
    failures = run_tasks(specs, job, ExecutorConfig(jobs=2, ray_address="local", retries=2, poll_s=0.1))
    assert [spec.run_dir.name for spec, _ in failures] == ["raises"]
    assert "this run always fails" in failures[0][1]
    assert attempts(tmp_path / "dies-once") == 2 and (tmp_path / "dies-once" / "DONE").is_file()
    assert attempts(tmp_path / "raises") == 1


def test_runs_sharing_a_worker_write_the_files_of_runs_in_their_own_worker(tmp_path: Path) -> None:
    """Three short runs one after another in one worker process, and each in a worker of its own."""
    from twin.experiment.reproduce import RunSpec, execute_run

    folders = {"shared": 1, "own": 3}
    for name, jobs in folders.items():
        specs = [RunSpec(condition, seed, 25, tmp_path / name / f"{condition}_seed{seed}")
                 for condition, seed in (("full", 0), ("baseline", 1), ("full", 2))]
        assert run_tasks(specs, execute_run, ExecutorConfig(jobs=jobs, poll_s=0.05)) == []
    for run in sorted(p.name for p in (tmp_path / "own").iterdir()):
        for file in ("trials.csv", "iterations.csv"):
            assert filecmp.cmp(tmp_path / "shared" / run / file, tmp_path / "own" / run / file, shallow=False)
