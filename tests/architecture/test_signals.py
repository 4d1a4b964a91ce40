"""Ctrl-C and SIGTERM leave a complete, resumable run folder; the resumed run equals an uninterrupted one."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from twin.cli.run import RunCommandConfig, run_command

TRIALS = 60


def _rows(path: Path) -> int:
    return len(path.read_text().splitlines()) - 1 if path.exists() else 0


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_signal_leaves_a_resumable_run(tmp_path: Path, signum: int) -> None:
    stopped = tmp_path / "stopped"
    process = subprocess.Popen(
        [sys.executable, "-m", "twin.cli", "run", "--condition", "full", "--seed", "2", "--trials", str(TRIALS),
         "--out", str(stopped), "--no-progress"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while _rows(stopped / "trials.csv") < 10:
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, "the run did not reach 10 trials in 60 s"
        time.sleep(0.05)
    process.send_signal(signum)
    out, err = process.communicate(timeout=60)
    assert process.returncode == 128 + signum, err  # as a shell reports a process stopped by the signal
    assert "interrupted" in out
    assert not (stopped / "DONE").exists()
    assert (stopped / "memory" / "checkpoint.json").exists() and (stopped / "memory.json").exists()
    assert 10 <= _rows(stopped / "trials.csv") < TRIALS

    resumed = run_command(RunCommandConfig(resume=str(stopped), progress=False))
    assert resumed.done
    whole = run_command(RunCommandConfig(condition="full", seed=2, trials=TRIALS, out=str(tmp_path / "whole"),
                                         progress=False))
    assert whole.done
    assert (stopped / "trials.csv").read_text() == (tmp_path / "whole" / "trials.csv").read_text()
    assert (stopped / "iterations.csv").read_text() == (tmp_path / "whole" / "iterations.csv").read_text()
