"""``emdb run`` bag options: their defaults are the recorder's, and they reach the recorder."""

from __future__ import annotations

from pathlib import Path

import pytest
from ruamel.yaml import YAML

from logs.recorder import RecorderConfig
from twin.cli.main import main
from twin.cli.run import RunCommandConfig


def test_cli_defaults_are_the_recorder_defaults() -> None:
    cli, recorder = RunCommandConfig(), RecorderConfig()
    assert (cli.bag_version, cli.camera_rate_hz, cli.bag_storage, cli.bag_segment_trials) == (
        recorder.bag_version, recorder.camera_rate_hz, recorder.storage, recorder.segment_trials)


def test_bag_version_option_reaches_the_metadata(tmp_path: Path) -> None:
    for version in (8, 9):
        bag = tmp_path / f"bag{version}"
        assert main(["run", "--world", "discrete", "--trials", "2", "--seed", "1", "--out",
                     str(tmp_path / f"run{version}"), "--bag", str(bag), "--bag-version", str(version),
                     "--no-progress"]) == 0
        meta = YAML(typ="safe").load((bag / "metadata.yaml").read_text(encoding="utf-8"))
        assert meta["rosbag2_bagfile_information"]["version"] == version


def test_view_option_defaults_to_loopback_and_a_discrete_run_serves_without_a_bag(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from logs.errors import LogsConfigError
    from logs.live import DEFAULT_HOST, DEFAULT_PORT
    from twin.cli.run import DEFAULT_VIEW

    assert DEFAULT_VIEW == f"{DEFAULT_HOST}:{DEFAULT_PORT}"
    with pytest.raises(LogsConfigError, match="--view 'here:x': the port 'x' is not an integer"):
        RunCommandConfig(view="here:x")
    assert main(["run", "--world", "discrete", "--trials", "2", "--seed", "1", "--out", str(tmp_path / "run"),
                 "--view", "127.0.0.1:0", "--no-progress"]) == 0
    assert "live view: ws://127.0.0.1:" in capsys.readouterr().err
    assert not any(tmp_path.glob("**/*.mcap"))  # no --bag: nothing recorded
