"""``emdb run`` bag options: their defaults are the recorder's, and they reach the recorder."""

from __future__ import annotations

from pathlib import Path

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
