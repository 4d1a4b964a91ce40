"""The ``emdb`` entry point: subcommands listed, bad input reported in one line with exit code 1."""

from __future__ import annotations

import subprocess
import sys

import pytest

from twin.cli.main import build_parser, main


def test_help_lists_every_subcommand(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        build_parser().parse_args(["--help"])
    out = capsys.readouterr().out
    for command in ("reproduce", "run", "demo", "bench", "snapshot", "inspect", "plot", "replay"):
        assert command in out


def test_bad_input_names_field_and_value(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["demo", "--trials", "0"]) == 1
    err = capsys.readouterr().err
    assert "demo.trials=0" in err and ">= 1" in err and "Traceback" not in err


def test_demo_runs_and_summarises(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["demo", "--trials", "50", "--no-progress"]) == 0
    assert "50 classified" in capsys.readouterr().out


def test_commands_that_build_no_mind_load_no_torch_nor_pinocchio() -> None:
    # the parser, the help and a bad-input error stay light; the first classifier bank brings torch (its settings:
    # one thread, denormals flushed) before anything trains
    code = ("import sys; from twin.cli.main import build_parser, main; build_parser(); "
            "assert main(['run', '--condition', 'bogus']) == 1; "
            "assert 'torch' not in sys.modules, 'torch loaded without a mind'; "
            "assert 'pinocchio' not in sys.modules, 'pinocchio loaded without kinematics'; "
            "from architecture.classifier import ClassifierBank; ClassifierBank(); "
            "import torch; assert torch.get_num_threads() == 1")
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
