"""The recorder on real runs: it changes nothing, its bag matches the run folder; re-execution on a world."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from architecture.events import IterationRecord, TrialRecord
from architecture.run import RunConfig, run, run_rng
from logs import topics
from logs.attach import recorder_for
from logs.reader import iter_messages, verify_bag
from logs.recorder import BagRecorder
from logs.rerun import RerunConfig, rerun_on_world
from tests.helpers import run_start
from twin.env.factory import make_world
from twin.world.config import WorldConfig
from twin.world.policies import POLICY_NAMES


def _run(folder: Path, record: bool, trials: int = 4) -> Path:
    config = RunConfig(seed=3, trials=trials, out_dir=str(folder / "run"),
                       world_config=WorldConfig().to_dict())
    rng = run_rng(3)
    world = make_world("discrete", WorldConfig(), rng)
    observers = [recorder_for(folder / "bag", world)] if record else []
    run(config, world, observers, rng=rng)
    return folder / "run"


def test_recording_changes_nothing_and_matches_the_run_folder(tmp_path: Path) -> None:
    plain = _run(tmp_path / "plain", record=False)
    recorded = _run(tmp_path / "recorded", record=True)
    for name in ("trials.csv", "iterations.csv", "events.jsonl"):
        assert (plain / name).read_text() == (recorded / name).read_text(), name
    info = verify_bag(tmp_path / "recorded" / "bag")
    assert info.metadata.seed == 3 and info.metadata.world == "discrete"
    assert info.metadata.config["world_config"] == json.loads(json.dumps(WorldConfig().to_dict()))
    with (recorded / "iterations.csv").open() as stream:
        rows = list(csv.DictReader(stream))
    policies = [(m.msg.iteration, m.msg.policy, m.msg.success) for m in iter_messages(info, [topics.POLICY_TOPIC])]
    assert policies == [(int(r["iteration"]), r["policy"], r["success"] == "1") for r in rows]
    events = (recorded / "events.jsonl").read_text().splitlines()
    assert info.topics[topics.MEMORY_EVENTS].count == len(events)


def _scripted_bag(path: Path, seed: int, flip_success_at: int | None = None) -> int:
    """Drives a discrete world directly (no agent) and records what it did; returns the iterations."""
    world = make_world("discrete", WorldConfig(), np.random.default_rng(seed))
    choices = np.random.default_rng(99)
    recorder = BagRecorder(path)
    start = run_start()
    recorder.on_run_start(type(start)(start.condition, seed, {"world_config": WorldConfig().to_dict()},
                                      "discrete", POLICY_NAMES, start.percept_fields))
    world.set_iteration(0)
    observation = world.reset()
    iteration = 0
    for trial in range(3):
        for k in range(1, 7):
            iteration += 1
            world.set_iteration(iteration)
            policy = POLICY_NAMES[int(choices.integers(len(POLICY_NAMES)))]
            after = world.execute(policy)
            success = bool(after.info["success"]) ^ (iteration == flip_success_at)
            recorder.on_iteration(IterationRecord(
                iteration=iteration, trial=trial, iteration_in_trial=k, stage=int(world.stage), policy=policy,
                success=success, percept_before=observation.percept, percept_after=after.percept,
                sensors=dict(after.sensors), rewards={}, goal_activations={}, drive_activations={},
                policy_activations={}))
            observation = after
        recorder.on_trial_end(TrialRecord(iteration, trial, 6, False))
        observation = world.reset()
    recorder.on_run_end()
    return iteration


def test_rerun_on_the_recorded_world_reproduces_an_agent_free_recording(tmp_path: Path) -> None:
    iterations = _scripted_bag(tmp_path / "bag", seed=5)
    report = rerun_on_world(RerunConfig(tmp_path / "bag", world="discrete"), make_world)
    assert (report.iterations, report.executed) == (iterations, iterations)
    assert report.differences == () and report.diverged_trials == ()
    assert "0 iterations differ" in report.describe()


def test_rerun_reports_the_iteration_whose_outcome_differs(tmp_path: Path) -> None:
    _scripted_bag(tmp_path / "bag", seed=5, flip_success_at=8)
    report = rerun_on_world(RerunConfig(tmp_path / "bag", world="discrete"), make_world)
    assert [(d.iteration, d.recorded_success != d.replayed_success, d.percept_error) for d in report.differences] \
        == [(8, True, 0.0)]
    other_seed = rerun_on_world(RerunConfig(tmp_path / "bag", world="discrete", max_iterations=6), make_world)
    assert other_seed.iterations == 6


def test_run_command_records_a_bag_with_its_options(tmp_path: Path) -> None:
    from twin.cli.run import RunCommandConfig, run_command

    result = run_command(RunCommandConfig(condition="full", seed=2, trials=5, out=str(tmp_path / "run"),
                                          progress=False, bag=str(tmp_path / "bag"), bag_storage="sqlite3",
                                          bag_segment_trials=2))
    info = verify_bag(tmp_path / "bag")
    assert [len(s.storage) for s in info.segments] == [1, 1, 1]
    assert all(p.suffix == ".db3" for s in info.segments for p in s.storage)
    assert [s.metadata.segment for s in info.segments] == [0, 1, 2]  # from each file's /emdb/run_metadata
    assert info.topics[topics.TRIAL_END_TOPIC].count == result.trials == 5
    assert info.topics[topics.POLICY_TOPIC].count == result.iterations
    assert info.metadata.condition == "full" and info.metadata.seed == 2


def test_sigterm_during_a_recorded_run_closes_the_open_segment(tmp_path: Path) -> None:
    import signal
    import subprocess
    import sys
    import time

    code = ("import sys; from twin.cli.run import RunCommandConfig, run_command; "
            f"run_command(RunCommandConfig(trials=100000, seed=1, out={str(tmp_path / 'run')!r}, progress=False, "
            f"bag={str(tmp_path / 'bag')!r}, bag_segment_trials=3)); print('ended', flush=True)")
    process = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True,
                               cwd=Path(__file__).resolve().parents[2])
    try:
        deadline = time.monotonic() + 60
        while not (tmp_path / "bag" / "bag_2").exists():  # the staging folder of the third file
            assert time.monotonic() < deadline and process.poll() is None
            time.sleep(0.02)
        process.send_signal(signal.SIGTERM)
        out, _ = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 0 and "ended" in out
    info = verify_bag(tmp_path / "bag")
    assert info.incomplete == () and len(info.segments) == 3
    with (tmp_path / "run" / "trials.csv").open() as stream:
        trials = len(list(csv.DictReader(stream)))
    assert info.topics[topics.TRIAL_END_TOPIC].count == trials
