"""Every file a resume depends on is checksummed: a damaged one is a one-line error naming it, or, after a kill
(both checkpoint halves on disk), the resume falls back to the intact half and ends as an uninterrupted run.

The run folders are made by the kill script of ``tests/architecture`` (SIGKILL right after a checkpoint's
commit, so both halves are whole); every resume goes through the ``emdb`` console script.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.twin.reliability.emdb_cli import emdb, one_line_error

SCRIPT = Path(__file__).resolve().parents[2] / "architecture" / "checkpoint_kill_script.py"
RUN_FILES = ("trials.csv", "iterations.csv", "events.jsonl")


def _script(run_dir: Path, phase: str, nth: int) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(SCRIPT), str(run_dir), "start", phase, str(nth)],
                          capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def whole(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("whole") / "run"
    assert _script(folder, "none", 0).returncode == 0
    return folder


@pytest.fixture(scope="module")
def killed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A run SIGKILLed right after its 8th checkpoint was committed (before the sweep): both halves are whole."""
    folder = tmp_path_factory.mktemp("killed") / "run"
    assert _script(folder, "committed", 8).returncode == -signal.SIGKILL
    return folder


def _copy(killed: Path, tmp_path: Path) -> Path:
    run_dir = tmp_path / "run"
    shutil.copytree(killed, run_dir, symlinks=True)
    return run_dir


def _manifest(run_dir: Path) -> dict[str, object]:
    data: dict[str, object] = json.loads((run_dir / "memory" / "checkpoint.json").read_text())
    return data


def _resumes_to_the_whole_run(run_dir: Path, whole: Path, *needles: str) -> None:
    done = emdb("run", "--resume", str(run_dir), "--no-progress")
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    for needle in needles:
        assert needle in done.stderr, done.stderr
    for name in RUN_FILES:
        assert (run_dir / name).read_bytes() == (whole / name).read_bytes(), name


def test_a_changed_digit_of_the_generator_state_falls_back_to_the_other_half(tmp_path: Path, whole: Path,
                                                                            killed: Path) -> None:
    run_dir = _copy(killed, tmp_path)
    manifest = (run_dir / "memory" / "checkpoint.json").resolve()
    text = manifest.read_text()
    at = text.index('"state":{"state":') + len('"state":{"state":') + 3
    changed = text[:at] + str((int(text[at]) + 1) % 10) + text[at + 1:]
    manifest.write_text(changed)
    _resumes_to_the_whole_run(run_dir, whole, f"{manifest.name}: checksum mismatch", "other checkpoint half")


def test_a_garbled_classifier_file_falls_back_to_the_other_half(tmp_path: Path, whole: Path, killed: Path) -> None:
    run_dir = _copy(killed, tmp_path)
    memory = run_dir / "memory"
    committed = os.readlink(memory / "checkpoint.json")
    other = "checkpoint-b.json" if committed == "checkpoint-a.json" else "checkpoint-a.json"
    ours = {s["file"] for s in json.loads((memory / committed).read_text())["classes"]["slots"]}
    theirs = {s["file"] for s in json.loads((memory / other).read_text())["classes"]["slots"]}
    slot = memory / sorted(ours - theirs)[0]  # rewritten by the last checkpoint
    data = bytearray(slot.read_bytes())
    data[-7] ^= 0x55
    slot.write_bytes(bytes(data))
    _resumes_to_the_whole_run(run_dir, whole, f"{slot.name}: checksum mismatch")


def test_a_missing_manifest_falls_back_to_the_other_half(tmp_path: Path, whole: Path, killed: Path) -> None:
    run_dir = _copy(killed, tmp_path)
    (run_dir / "memory" / "checkpoint.json").resolve().unlink()
    _resumes_to_the_whole_run(run_dir, whole, "missing")


def test_noise_on_every_classifier_file_is_named(tmp_path: Path, killed: Path) -> None:
    run_dir = _copy(killed, tmp_path)
    for path in sorted((run_dir / "memory" / "bank").glob("*.npy")):
        array = np.load(path)
        np.save(path, array + np.float32(1e-3))
    slot = _manifest(run_dir)["classes"]["slots"][0]["file"]  # type: ignore[index]
    one_line_error(emdb("run", "--resume", str(run_dir)), "run", f"{slot}: checksum mismatch")


def test_a_garbled_samples_log_is_named(tmp_path: Path, killed: Path) -> None:
    run_dir = _copy(killed, tmp_path)
    points = run_dir / "memory" / _manifest(run_dir)["classes"]["points_file"]  # type: ignore[index]
    data = bytearray(points.read_bytes())
    data[40] ^= 0x01
    points.write_bytes(bytes(data))
    one_line_error(emdb("run", "--resume", str(run_dir)), "run", f"{points.name}: checksum mismatch")


def test_a_trials_file_cut_short_is_named(tmp_path: Path, killed: Path) -> None:
    run_dir = _copy(killed, tmp_path)
    lines = (run_dir / "trials.csv").read_text().splitlines(keepends=True)
    (run_dir / "trials.csv").write_text("".join(lines[:4]))
    one_line_error(emdb("run", "--resume", str(run_dir)), "run", "trials.csv", "cut short")
    assert len((run_dir / "trials.csv").read_text().splitlines()) == 4  # nothing written


def test_a_changed_trials_row_is_named(tmp_path: Path, killed: Path) -> None:
    run_dir = _copy(killed, tmp_path)
    text = (run_dir / "trials.csv").read_text()
    (run_dir / "trials.csv").write_text(text.replace("\n1,", "\n2,", 1) if "\n1," in text else "x" + text[1:])
    one_line_error(emdb("run", "--resume", str(run_dir)), "run", "trials.csv", "checksum mismatch")


def test_a_deleted_iterations_file_is_named(tmp_path: Path, killed: Path) -> None:
    run_dir = _copy(killed, tmp_path)
    (run_dir / "iterations.csv").unlink()
    one_line_error(emdb("run", "--resume", str(run_dir)), "run", "iterations.csv: missing")
    assert not (run_dir / "iterations.csv").exists()
