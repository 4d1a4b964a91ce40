"""Bad input a new user would try: one line on stderr naming the problem, exit code 1, no traceback.

Each case runs the real ``emdb`` console script in a subprocess, as a user would.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]


def _emdb(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "twin.cli", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=300)


def _one_line_error(done: subprocess.CompletedProcess[str], *needles: str) -> None:
    assert done.returncode == 1, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert "Traceback" not in done.stderr
    assert lines[0].startswith("emdb run: ")
    for needle in needles:
        assert needle in lines[0], lines[0]


def test_resume_of_a_missing_folder(tmp_path: Path) -> None:
    missing = tmp_path / "nope"
    _one_line_error(_emdb("run", "--resume", str(missing)), "no such run folder", str(missing))


def test_resume_of_a_folder_that_is_not_a_run(tmp_path: Path) -> None:
    _one_line_error(_emdb("run", "--resume", str(tmp_path)), "not a run folder", "config.json")


def test_condition_file_that_is_not_toml(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[internal_effectance\nmax_depth = 1\n")
    _one_line_error(_emdb("run", "--condition", str(bad), "--trials", "1", "--out", str(tmp_path / "r")),
                    "not valid TOML", str(bad))
    assert not (tmp_path / "r").exists()


def test_zero_trials(tmp_path: Path) -> None:
    _one_line_error(_emdb("run", "--trials", "0", "--out", str(tmp_path / "r")), "run.trials=0", ">= 1")
    assert not (tmp_path / "r").exists()


def test_resume_with_more_trials_extends_the_run(tmp_path: Path) -> None:
    run_dir = tmp_path / "r"
    first = _emdb("run", "--condition", "baseline", "--trials", "3", "--out", str(run_dir), "--no-progress")
    assert first.returncode == 0, first.stderr
    assert len((run_dir / "trials.csv").read_text().splitlines()) == 1 + 3
    more = _emdb("run", "--resume", str(run_dir), "--trials", "6", "--no-progress")
    assert more.returncode == 0, more.stderr
    assert "6 trials" in more.stdout and "done" in more.stdout
    assert len((run_dir / "trials.csv").read_text().splitlines()) == 1 + 6
    straight = tmp_path / "straight"
    assert _emdb("run", "--condition", "baseline", "--trials", "6", "--out", str(straight),
                 "--no-progress").returncode == 0
    assert (run_dir / "trials.csv").read_bytes() == (straight / "trials.csv").read_bytes()
    fewer = _emdb("run", "--resume", str(run_dir), "--trials", "2")
    _one_line_error(fewer, "run.trials=2", ">= 6")


def test_robot_credentials_that_cannot_be_read(tmp_path: Path) -> None:
    missing = tmp_path / "robot.txt"
    _one_line_error(_emdb("run", "--trials", "1", "--out", str(tmp_path / "run"), "--robot",
                          "zenoh:tcp/127.0.0.1:7999", "--robot-credentials", str(missing)),
                    "credentials file", str(missing))
