"""Ctrl-C (once, twice), SIGTERM and SIGHUP on ``emdb reproduce`` and ``emdb study``: at start-up, mid-run and
at the end every process of the job is gone within seconds, the one line says what the run folders hold, the
exit code is 128 + the signal, no traceback, and the same command then completes the job."""

from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

import pytest

from tests.twin.reliability.emdb_cli import EMDB, ROOT, emdb, rows
from tests.twin.reliability.test_interrupts import handles

TRIALS = 40


def _reproduce_args(out: Path) -> list[str]:
    return ["reproduce", "--out", str(out), "--seeds", "2", "--trials", str(TRIALS), "--conditions", "baseline",
            "full", "--jobs", "2", "--no-show"]


def _study_args(out: Path) -> list[str]:
    return ["study", "mini", "--out", str(out), "--seeds", "2", "--trials", str(TRIALS), "--jobs", "2"]


def _children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (the job's workers and multiprocessing's helper)."""
    found = []
    for status in Path("/proc").glob("[0-9]*/status"):
        try:
            fields = dict(line.split(":\t", 1) for line in status.read_text().splitlines() if ":\t" in line)
        except OSError:
            continue
        if fields.get("PPid", "").strip() == str(pid):
            found.append(int(status.parent.name))
    return found


def _gone(pid: int) -> bool:
    try:
        state = next(line for line in Path(f"/proc/{pid}/status").read_text().splitlines()
                     if line.startswith("State:"))
    except (OSError, StopIteration):
        return True
    return "zombie" in state  # exited; only its exit status is left for its (new) parent to read


def _wait(check: object, process: subprocess.Popen[str], timeout_s: float = 90.0) -> bool:
    """Waits until ``check()``; False when the job ended first."""
    deadline = time.monotonic() + timeout_s
    while not check():  # type: ignore[operator]
        if process.poll() is not None:
            return False
        assert time.monotonic() < deadline, "the job did not get there in time"
        time.sleep(0.02)
    return True


def _run_dirs(out: Path) -> list[Path]:
    return sorted((out / "runs").glob("*_seed*"))


CASES = [("reproduce", "start", [signal.SIGHUP]), ("reproduce", "mid", [signal.SIGTERM]),
         ("reproduce", "mid", [signal.SIGINT, signal.SIGINT]), ("reproduce", "end", [signal.SIGINT]),
         ("study", "start", [signal.SIGINT]), ("study", "mid", [signal.SIGHUP]), ("study", "end", [signal.SIGTERM])]
FAST = {("reproduce", "mid", signal.SIGTERM)}  # the others (about 15 s each) run with the slow tests


@pytest.mark.parametrize(("command", "moment", "signals"), [
    pytest.param(c, m, sigs, id=f"{c}-{m}-{'+'.join(signal.Signals(s).name for s in sigs)}",
                 marks=() if (c, m, sigs[0]) in FAST and len(sigs) == 1 else pytest.mark.slow)
    for c, m, sigs in CASES])
def test_a_stopped_job_leaves_no_process_and_resumes(tmp_path: Path, command: str, moment: str,
                                                     signals: list[int]) -> None:
    out = tmp_path / "out"
    args = _reproduce_args(out) if command == "reproduce" else _study_args(out)
    process = subprocess.Popen([EMDB, *args], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if moment == "start":
        running = _wait(lambda: handles(process.pid, signal.SIGHUP), process)
    elif moment == "mid":
        running = _wait(lambda: sum(rows(path / "trials.csv") for path in _run_dirs(out)) >= 10, process)
    else:  # every run done: the job is writing its figures and report
        running = _wait(lambda: len(_run_dirs(out)) >= 2 and all((path / "DONE").exists() for path in
                                                                   _run_dirs(out)) and len(_run_dirs(out)) >= 4,
                        process)
    children = _children(process.pid)
    for signum in signals:
        process.send_signal(signum)
    sent = time.monotonic()
    out_text, err = process.communicate(timeout=60)
    assert time.monotonic() - sent < 30, "the job took more than 30 s to stop"
    assert "Traceback" not in err, err
    assert running or moment == "end", err
    if process.returncode == 0:  # only possible at the end: the job had finished before the signal
        assert moment == "end" and "Report:" in out_text
    else:
        assert process.returncode == 128 + signals[0], err
        last = err.strip().splitlines()[-1]
        assert last.startswith(f"emdb {command}: interrupted by {signal.Signals(signals[0]).name}"), err
        if moment != "start" or ":" in last.split("interrupted by")[1]:  # a state, when given, is the true one
            complete = sum((path / "DONE").exists() for path in _run_dirs(out))
            planned = 6 if command == "study" else 4
            assert f": {complete} of {planned} runs complete" in last, last
    deadline = time.monotonic() + 5
    while not all(_gone(pid) for pid in children):
        assert time.monotonic() < deadline, f"processes left behind: {[p for p in children if not _gone(p)]}"
        time.sleep(0.05)
    again = emdb(*args)
    assert again.returncode == 0, again.stderr
    assert all(rows(path / "trials.csv") == TRIALS and (path / "DONE").exists() for path in _run_dirs(out))
