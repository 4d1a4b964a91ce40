"""``emdb verify`` on the console script: a study's published hashes re-made and matched, a tampered one found."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from twin.cli.verify import parse_seeds
from twin.errors import ConfigError

ROOT = Path(__file__).resolve().parents[3]


def _emdb(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "twin.cli", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=600)


def test_verify_matches_a_published_study_and_finds_a_changed_hash(tmp_path: Path) -> None:
    published = tmp_path / "published"
    made = _emdb("study", "mini", "--out", str(published), "--seeds", "2", "--trials", "30", "--jobs", "2")
    assert made.returncode == 0, made.stderr
    data = json.loads((published / "study.json").read_text())
    assert set(data["run_files_sha256"]) == {f"{v}_seed{s}" for v in ("baseline", "full", "full+policy_choice=argmax")
                                             for s in (0, 1)}
    checked = _emdb("verify", str(published), "--seeds", "1", "--out", str(tmp_path / "remade"), "--jobs", "2")
    assert checked.returncode == 0, checked.stdout + checked.stderr
    assert "6 of 6 files match" in checked.stdout and "DIFFERS" not in checked.stdout
    assert not (tmp_path / "remade" / "runs" / "full_seed0").exists()  # only the chosen seed was re-made
    record = data["run_files_sha256"]["full_seed1"]["sha256"]
    record["iterations.csv"] = "0" * 64
    (published / "study.json").write_text(json.dumps(data))
    changed = _emdb("verify", str(published), "--seeds", "1", "--out", str(tmp_path / "remade"))
    assert changed.returncode == 1
    assert "DIFFERS  full_seed1/iterations.csv" in changed.stdout and "5 of 6 files match" in changed.stdout


def test_verify_refuses_a_folder_without_hashes_and_unknown_seeds(tmp_path: Path) -> None:
    (tmp_path / "summary.json").write_text(json.dumps({"conditions": {}}))
    result = _emdb("verify", str(tmp_path))
    assert result.returncode == 1 and "has no run_files_sha256" in result.stderr
    (tmp_path / "summary.json").write_text(json.dumps({"run_files_sha256": {"full_seed0": {
        "condition": "full", "seed": 0, "trials": 5, "world": "discrete", "sha256": {}}}}))
    result = _emdb("verify", str(tmp_path), "--seeds", "4-5")
    assert result.returncode == 1 and "published seeds: [0]" in result.stderr


def test_seed_lists() -> None:
    assert parse_seeds("0-2") == [0, 1, 2] and parse_seeds("0-2,7,1") == [0, 1, 2, 7]
    for bad in ("x", "3-1", "-1"):
        with pytest.raises(ConfigError, match="--seeds"):
            parse_seeds(bad)
