"""Every script in ``examples/`` runs to completion and does what its docstring says."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from PIL import Image

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"


def _run(script: str, *args: str, timeout_s: float = 300.0) -> str:
    done = subprocess.run([sys.executable, str(EXAMPLES / script), *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout_s)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout


def test_scripted_classifier_on_the_discrete_world() -> None:
    out = _run("scripted_classifier.py", "--episodes", "4", "--worlds", "discrete")
    classified = int(out.split("discrete: ")[1].split("/")[0])
    assert classified == 4  # the expert classifies every fruit of the final stage


@pytest.mark.slow
def test_scripted_classifier_on_the_twin() -> None:
    out = _run("scripted_classifier.py", "--episodes", "2", "--worlds", "twin")
    assert int(out.split("twin: ")[1].split("/")[0]) >= 1


def test_learning_run_writes_its_run_folder_and_curve(tmp_path: Path) -> None:
    out = _run("learning_run.py", "--condition", "baseline", "--trials", "12", "--out", str(tmp_path / "run"))
    assert "12 trials" in out
    rows = (tmp_path / "run" / "trials.csv").read_text().splitlines()
    assert len(rows) == 13
    with Image.open(tmp_path / "run" / "fig4.png") as image:
        assert image.size[0] > 200


@pytest.mark.slow
def test_record_and_replay_writes_a_bag_and_a_gif(tmp_path: Path) -> None:
    out = _run("record_and_replay.py", "--trials", "1", "--out", str(tmp_path), timeout_s=600.0)
    assert "/joint_states" in out
    with Image.open(tmp_path / "replay.gif") as gif:
        assert getattr(gif, "n_frames", 1) > 1


@pytest.mark.slow
def test_a_custom_driver_drives_the_skills() -> None:
    out = _run("custom_driver.py", "--trials", "1", timeout_s=600.0)
    words = out.strip().splitlines()[-1].split()
    reached, executed = int(words[0]), int(words[2])
    assert executed > 0 and 0 < reached <= executed  # the skills moved the robot through the custom driver
