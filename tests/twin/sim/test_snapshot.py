"""``emdb snapshot`` renders the scene headless into PNG files."""

from __future__ import annotations

from pathlib import Path

import matplotlib.image
import numpy as np
import pytest

from twin.cli.main import main
from twin.errors import ConfigError
from twin.sim.snapshot import SnapshotConfig, take_snapshots


def test_snapshot_writes_one_png_per_view(tmp_path: Path) -> None:
    written = take_snapshots(SnapshotConfig(out=tmp_path, seed=2, width=96, height=72, views=("top", "front"))).files
    assert [p.name for p in written] == ["top.png", "front.png"]
    image = matplotlib.image.imread(written[0])
    assert image.shape[:2] == (72, 96)
    assert np.std(image[:, :, :3]) > 0.05  # a scene, not a blank frame


def test_snapshot_command_and_config_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["snapshot", "--out", str(tmp_path), "--width", "64", "--height", "48"]) == 0
    assert (tmp_path / "side.png").is_file()
    assert str(tmp_path / "top.png") in capsys.readouterr().out
    with pytest.raises(ConfigError, match="views"):
        SnapshotConfig(out=tmp_path, views=("ceiling",))
    with pytest.raises(ConfigError, match="width"):
        SnapshotConfig(out=tmp_path, width=3)


def test_default_snapshot_has_fruit_and_a_failed_policy_says_why(tmp_path: Path) -> None:
    snapshot = take_snapshots(SnapshotConfig(out=tmp_path, width=64, height=48, views=("top",),
                                             policies=("ask_nicely",)))
    assert snapshot.outcomes == [("ask_nicely", False, "there are fruits on the table")]  # the layout has fruit
    assert [p.name for p in snapshot.files] == ["top.png"]
