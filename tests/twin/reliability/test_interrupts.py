"""Ctrl-C, SIGTERM and SIGHUP on ``emdb run``: at start-up, mid-run and at the end the process stops within
seconds, says only what is true, exits 128 + the signal (130, 143, 129) without a traceback, and leaves a run
folder that resumes (to the same files as an uninterrupted run)."""

from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

import pytest

from tests.twin.reliability.emdb_cli import EMDB, ROOT, emdb, rows

SIGNALS = [signal.SIGINT, signal.SIGTERM, signal.SIGHUP]
TRIALS = 40


def _start(run_dir: Path, trials: int = TRIALS) -> subprocess.Popen[str]:
    return subprocess.Popen([EMDB, "run", "--condition", "full", "--seed", "3", "--trials", str(trials), "--out",
                             str(run_dir), "--no-progress"], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def _wait_for(condition: object, process: subprocess.Popen[str], timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():  # type: ignore[operator]
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, "the run did not get there in time"
        time.sleep(0.02)


def handles(pid: int, signum: int) -> bool:
    """True once process ``pid`` catches ``signum`` (``SigCgt`` of ``/proc/PID/status``): its handlers are set."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("SigCgt:"):
            return bool(int(line.split()[1], 16) >> (signum - 1) & 1)
    return False


def _stopped(process: subprocess.Popen[str], signum: int) -> tuple[str, str]:
    process.send_signal(signum)
    out, err = process.communicate(timeout=20)  # stops within seconds
    assert "Traceback" not in err, err
    return out, err


@pytest.mark.parametrize("signum", SIGNALS, ids=lambda s: signal.Signals(s).name)
def test_a_signal_at_start_up_is_one_line(tmp_path: Path, signum: int) -> None:
    # the first moment emdb can act: its handlers are set (the imports follow). Python itself catches SIGINT
    # from its own start (and dies of one inside its site import), emdb alone catches SIGHUP: wait for that
    process = _start(tmp_path / "r")
    _wait_for(lambda: handles(process.pid, signal.SIGHUP), process, timeout_s=10)
    out, err = _stopped(process, signum)
    assert process.returncode == 128 + signum, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"emdb run: interrupted by {signal.Signals(signum).name}"), err
    assert not (tmp_path / "r" / "DONE").exists()


@pytest.mark.parametrize("signum", SIGNALS, ids=lambda s: signal.Signals(s).name)
def test_a_signal_mid_run_checkpoints_and_the_run_resumes(tmp_path: Path, signum: int) -> None:
    run_dir = tmp_path / "r"
    process = _start(run_dir)
    _wait_for(lambda: rows(run_dir / "trials.csv") >= 5, process)
    out, err = _stopped(process, signum)
    assert process.returncode == 128 + signum, err
    name = signal.Signals(signum).name
    assert f"interrupted by {name} (resume with --resume {run_dir})" in out, out
    assert not (run_dir / "DONE").exists() and 5 <= rows(run_dir / "trials.csv") < TRIALS
    if signum == signal.SIGTERM:  # the resume of a stopped run is exact (one signal suffices: the path is shared)
        assert emdb("run", "--resume", str(run_dir), "--no-progress").returncode == 0
        whole = tmp_path / "whole"
        assert emdb("run", "--condition", "full", "--seed", "3", "--trials", str(TRIALS), "--out", str(whole),
                    "--no-progress").returncode == 0
        for file in ("trials.csv", "iterations.csv", "events.jsonl"):
            assert (run_dir / file).read_bytes() == (whole / file).read_bytes(), file


@pytest.mark.parametrize("signum", SIGNALS, ids=lambda s: signal.Signals(s).name)
def test_a_signal_at_the_end_reports_what_is_on_disk(tmp_path: Path, signum: int) -> None:
    run_dir = tmp_path / "r"
    process = _start(run_dir, trials=6)
    _wait_for(lambda: rows(run_dir / "trials.csv") >= 6 or (run_dir / "DONE").exists(), process)
    out, err = _stopped(process, signum)
    if (run_dir / "DONE").exists():  # the last trial was done: the run is complete and says so
        assert "6 trials" in out and "done" in out, (out, err)
        assert process.returncode in (0, 128 + signum), err  # 0: it had exited before the signal
    else:  # stopped inside its last trial's checkpoint: resumable, and says so
        assert process.returncode == 128 + signum, err
        assert "--resume" in out + err
        assert emdb("run", "--resume", str(run_dir), "--no-progress").returncode == 0


def test_two_ctrl_c_stop_at_once_and_leave_a_resumable_folder(tmp_path: Path) -> None:
    run_dir = tmp_path / "r"
    process = _start(run_dir)
    _wait_for(lambda: rows(run_dir / "trials.csv") >= 3, process)
    process.send_signal(signal.SIGINT)
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=20)
    assert "Traceback" not in err, err
    assert process.returncode == 130, err
    assert emdb("run", "--resume", str(run_dir), "--no-progress").returncode == 0
    assert rows(run_dir / "trials.csv") == TRIALS
