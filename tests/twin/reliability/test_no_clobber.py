"""A run folder refuses to be clobbered: ``--out`` on a run, flags that conflict with ``--resume``."""

from __future__ import annotations

from pathlib import Path

from tests.twin.reliability.emdb_cli import emdb, one_line_error, rows


def test_out_on_an_existing_run_is_refused_and_overwrite_replaces_it(tmp_path: Path) -> None:
    run_dir = tmp_path / "r"
    assert emdb("run", "--condition", "baseline", "--trials", "4", "--out", str(run_dir),
                "--no-progress").returncode == 0
    before = {name: (run_dir / name).read_bytes() for name in ("trials.csv", "iterations.csv", "config.json")}
    line = one_line_error(emdb("run", "--condition", "full", "--trials", "2", "--out", str(run_dir)), "run",
                          "already holds a run", "finished, 4 trials", "--resume", "--overwrite")
    assert str(run_dir) in line
    assert {name: (run_dir / name).read_bytes() for name in before} == before  # nothing was touched
    done = emdb("run", "--condition", "full", "--trials", "2", "--out", str(run_dir), "--overwrite",
                "--no-progress")
    assert done.returncode == 0, done.stderr
    assert rows(run_dir / "trials.csv") == 2
    assert '"condition": "full"' in (run_dir / "config.json").read_text()


def test_out_on_a_stopped_run_is_refused(tmp_path: Path) -> None:
    run_dir = tmp_path / "r"
    assert emdb("run", "--condition", "baseline", "--trials", "6", "--max-iterations", "30", "--out",
                str(run_dir), "--no-progress").returncode == 0
    assert not (run_dir / "DONE").exists()
    one_line_error(emdb("run", "--condition", "baseline", "--trials", "6", "--out", str(run_dir)), "run",
                   "stopped at trial", "--resume")


def test_flags_that_conflict_with_resume_are_refused(tmp_path: Path) -> None:
    run_dir = tmp_path / "r"
    assert emdb("run", "--condition", "baseline", "--seed", "2", "--trials", "3", "--max-iterations", "20",
                "--out", str(run_dir), "--no-progress").returncode == 0
    trials = (run_dir / "trials.csv").read_bytes()
    one_line_error(emdb("run", "--resume", str(run_dir), "--condition", "full"), "run", "--condition full",
                   "'baseline'")
    one_line_error(emdb("run", "--resume", str(run_dir), "--seed", "3"), "run", "--seed 3", "seed=2")
    one_line_error(emdb("run", "--resume", str(run_dir), "--world", "twin"), "run", "--world twin")
    one_line_error(emdb("run", "--resume", str(run_dir), "--out", str(tmp_path / "other")), "run", "--out")
    one_line_error(emdb("run", "--resume", str(run_dir), "--overwrite"), "run", "--overwrite")
    assert (run_dir / "trials.csv").read_bytes() == trials
    # the run's own values are not a conflict
    same = emdb("run", "--resume", str(run_dir), "--condition", "baseline", "--seed", "2", "--no-progress")
    assert same.returncode == 0, same.stderr


def test_reproduce_refuses_run_folders_of_another_plan(tmp_path: Path) -> None:
    out = tmp_path / "repro"
    first = emdb("reproduce", "--out", str(out), "--seeds", "1", "--trials", "2", "--conditions", "baseline",
                 "--jobs", "1", "--no-show")
    assert first.returncode == 0, first.stderr
    trials = (out / "runs" / "baseline_seed0" / "trials.csv").read_bytes()
    one_line_error(emdb("reproduce", "--out", str(out), "--seeds", "1", "--trials", "3", "--conditions",
                        "baseline", "--jobs", "1", "--no-show"), "reproduce", "baseline_seed0", "trials=2",
                   "trials=3", "another --out")
    assert (out / "runs" / "baseline_seed0" / "trials.csv").read_bytes() == trials
