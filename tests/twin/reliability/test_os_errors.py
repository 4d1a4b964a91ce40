"""OS errors at the edge are one line naming the path and what to do (exit code 1, no traceback): ``--out`` that
is a file, under ``/proc``, on a read-only file system, without permission, a disk that fills mid-run (and the
run resumes exactly once space is freed), binary condition and study files, a garbled ``config.json``, a robot
that is not there."""

from __future__ import annotations

import os
import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.twin.reliability.emdb_cli import EMDB, ROOT, emdb, one_line_error, rows


@pytest.fixture
def tmpfs(tmp_path: Path) -> Iterator[Path]:
    """A 1 MiB tmpfs (needs root: mount); unmounted afterwards."""
    mount = tmp_path / "small"
    mount.mkdir()
    if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(mount)],
                                           capture_output=True).returncode != 0:
        pytest.skip("mounting a tmpfs needs root (the disk-full path is also tested in-process below)")
    try:
        yield mount
    finally:
        subprocess.run(["umount", "-l", str(mount)], check=False)


def test_out_that_is_a_file(tmp_path: Path) -> None:
    (tmp_path / "f").write_text("mine\n")
    one_line_error(emdb("run", "--trials", "1", "--out", str(tmp_path / "f")), "run", str(tmp_path / "f"),
                   "not a folder")
    assert (tmp_path / "f").read_text() == "mine\n"


def test_out_under_proc() -> None:
    one_line_error(emdb("run", "--trials", "1", "--out", "/proc/emdb-run"), "run", "/proc/emdb-run",
                   "choose another path")


def test_out_on_a_read_only_file_system(tmpfs: Path) -> None:
    subprocess.run(["mount", "-o", "remount,ro", str(tmpfs)], check=True)
    one_line_error(emdb("run", "--trials", "1", "--out", str(tmpfs / "r")), "run", str(tmpfs / "r"),
                   "read-only file system")


def _without_root_file_rights() -> list[str]:
    """``setpriv`` dropping root's right to ignore file permissions (so a folder's mode applies), or skip."""
    if os.geteuid() != 0 or shutil.which("setpriv") is None:
        pytest.skip("needs root and setpriv to drop CAP_DAC_OVERRIDE (as a plain user, chmod alone suffices)")
    return ["setpriv", "--bounding-set=-dac_override,-dac_read_search"]


def test_out_without_permission(tmp_path: Path) -> None:
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o555)
    prefix = _without_root_file_rights() if os.geteuid() == 0 else []
    done = subprocess.run([*prefix, EMDB, "run", "--trials", "1", "--out", str(locked / "r")], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    one_line_error(done, "run", str(locked / "r"), "permission denied")


def test_a_full_disk_mid_run_is_one_line_and_resumes_exactly_once_space_is_freed(tmpfs: Path,
                                                                                  tmp_path: Path) -> None:
    run_dir = tmpfs / "r"
    done = emdb("run", "--condition", "full", "--seed", "3", "--trials", "40", "--out", str(run_dir),
                "--no-progress")
    line = one_line_error(done, "run", "no space left on the device", f"--resume {run_dir}")
    assert "keeps its last checkpoint" in line, line
    assert 0 < rows(run_dir / "trials.csv") < 40
    subprocess.run(["mount", "-o", "remount,size=16m", str(tmpfs)], check=True)  # space freed
    assert emdb("run", "--resume", str(run_dir), "--no-progress").returncode == 0
    whole = tmp_path / "whole"
    assert emdb("run", "--condition", "full", "--seed", "3", "--trials", "40", "--out", str(whole),
                "--no-progress").returncode == 0
    for name in ("trials.csv", "iterations.csv", "events.jsonl"):
        assert (run_dir / name).read_bytes() == (whole / name).read_bytes(), name


def test_a_full_disk_inside_a_checkpoint_write_is_one_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    # the same path without root: ENOSPC raised by the checkpoint writer's file rewrite, the CLI in-process
    import errno

    import architecture.checkpoint as checkpoint
    from twin.cli.main import main

    rewrite, calls = checkpoint._rewrite, [0]

    def full(path: str, chunks: list[bytes | memoryview], *, fsync: bool) -> None:
        calls[0] += 1
        if calls[0] > 40:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), path)
        rewrite(path, chunks, fsync=fsync)

    monkeypatch.setattr(checkpoint, "_rewrite", full)
    run_dir = tmp_path / "r"
    assert main(["run", "--condition", "full", "--seed", "3", "--trials", "30", "--out", str(run_dir),
                 "--no-progress"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no space left on the device" in err[0] and f"--resume {run_dir}" in err[0], err
    monkeypatch.setattr(checkpoint, "_rewrite", rewrite)
    assert main(["run", "--resume", str(run_dir), "--no-progress"]) == 0
    assert rows(run_dir / "trials.csv") == 30


def test_a_binary_condition_file(tmp_path: Path) -> None:
    binary = tmp_path / "c.toml"
    binary.write_bytes(bytes(range(256)) * 8)
    one_line_error(emdb("run", "--condition", str(binary), "--trials", "1", "--out", str(tmp_path / "r")), "run",
                   str(binary), "not a text file")


def test_a_binary_study_file(tmp_path: Path) -> None:
    binary = tmp_path / "s.toml"
    binary.write_bytes(bytes(range(256)) * 8)
    one_line_error(emdb("study", str(binary), "--out", str(tmp_path / "s")), "study", str(binary),
                   "not a text file")


def test_a_garbled_run_config(tmp_path: Path) -> None:
    run_dir = tmp_path / "r"
    assert emdb("run", "--condition", "baseline", "--trials", "2", "--max-iterations", "10", "--out", str(run_dir),
                "--no-progress").returncode == 0
    config = run_dir / "config.json"
    config.write_text(config.read_text()[:200])
    one_line_error(emdb("run", "--resume", str(run_dir)), "run", str(config), "not valid JSON")


@pytest.mark.slow  # waits for the connect timeout (10 s)
def test_a_robot_that_is_not_there_is_bad_input(tmp_path: Path) -> None:
    pytest.importorskip("zenoh")
    done = emdb("run", "--robot", "zenoh:tcp/127.0.0.1:9", "--trials", "1", "--out", str(tmp_path / "r"),
                "--no-progress")
    one_line_error(done, "run", "tcp/127.0.0.1:9")


def test_inspect_reads_every_chunk_of_a_bag(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    assert emdb("run", "--condition", "baseline", "--trials", "6", "--out", str(tmp_path / "r"), "--bag", str(bag),
                "--no-progress").returncode == 0
    assert emdb("inspect", str(bag)).returncode == 0
    [mcap] = bag.glob("*.mcap")  # one bag, its files at the root (logs/bagfolder.py)
    from mcap.reader import make_reader

    with mcap.open("rb") as handle:
        chunks = make_reader(handle).get_summary().chunk_indexes  # type: ignore[union-attr]
    assert chunks and all(chunk.compression == "zstd" for chunk in chunks)
    data = bytearray(mcap.read_bytes())
    middle = chunks[-1].chunk_start_offset + chunks[-1].chunk_length // 2  # the summary still reads
    data[middle:middle + 64] = bytes(64)
    mcap.write_bytes(bytes(data))
    one_line_error(emdb("inspect", str(bag)), "inspect", mcap.name)
