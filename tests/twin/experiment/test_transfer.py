"""Moving a memory between worlds through ``execute_run``: what must stay equal, and what is only warned about."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import pytest

from twin.errors import ConfigError
from twin.experiment.runs import RunSpec, execute_run

ROOT = Path(__file__).resolve().parents[3]


def _condition_with(tmp_path: Path, world_table: str) -> str:
    path = tmp_path / "condition.toml"
    path.write_text((ROOT / "configs" / "full.toml").read_text() + "\n" + world_table)
    return str(path)


def test_other_percept_bounds_refuse_the_memory(tmp_path: Path) -> None:
    execute_run(RunSpec(trials=2, out=str(tmp_path / "old")))
    condition = _condition_with(tmp_path, "[world.percept]\ndistance_max_m = 1.5\n")
    with pytest.raises(ConfigError, match="percept bounds"):
        execute_run(RunSpec(condition=condition, trials=1, out=str(tmp_path / "new"),
                            memory=str(tmp_path / "old" / "memory")))
    assert not (tmp_path / "new").exists()


def test_another_layout_is_allowed_and_warned(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    execute_run(RunSpec(trials=2, out=str(tmp_path / "old")))
    with caplog.at_level(logging.WARNING, logger="emdb.experiment"):
        result = execute_run(RunSpec(trials=2, out=str(tmp_path / "new"), layout="twin",
                                     memory=str(tmp_path / "old")))  # a run folder names its memory/
    assert result.done and "reference layout, continued on the twin layout" in caplog.text
    config = json.loads((tmp_path / "new" / "config.json").read_text())
    assert config["start_iteration"] == 40 and config["world_config"]["layout_name"] == "twin"
    assert config["memory_from"] == str(tmp_path / "old" / "memory")
