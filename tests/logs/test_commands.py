"""``emdb inspect`` and ``emdb plot`` on recorded bags, through the CLI and the functions behind it."""

from __future__ import annotations

from pathlib import Path

import matplotlib.image
import pytest

from logs.bagmeta import BagError
from logs.inspect import describe_bag
from logs.plot import PlotConfig, plot_bag, read_series
from logs.reader import open_bag
from logs.recorder import BagRecorder, RecorderConfig
from tests.helpers import STAND_IN_URDF, feed, run_events, run_start
from twin.cli.main import main


@pytest.fixture()
def bag(tmp_path: Path) -> Path:
    path = tmp_path / "run_bag"
    recorder = BagRecorder(path, RecorderConfig(segment_trials=2))
    recorder.on_run_start(run_start())
    for event in run_events(9, trials=5, iterations_per_trial=6):
        feed(recorder, event)
    recorder.on_run_end()
    return path


def test_inspect_prints_topics_counts_duration_and_metadata(bag: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["inspect", str(bag)]) == 0
    out = capsys.readouterr().out
    assert out.strip() == describe_bag(open_bag(bag))
    assert "files:     3 closed (run_bag_0.mcap .. run_bag_2.mcap)" in out
    assert "seed=7" in out and "world=discrete" in out
    assert "29.000 s of bag time" in out  # iterations 1..30 on the 1 s synthetic clock
    policy_line = next(line for line in out.splitlines() if "/executed_policy" in line)
    assert policy_line.split()[-1] == "30"
    assert '"trials": 3' in out


def test_inspect_of_a_bad_path_fails_with_the_reason(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["inspect", str(tmp_path / "missing")]) == 1
    assert "missing: no such bag folder" in capsys.readouterr().err


def test_plot_reads_trials_and_activations_from_the_bag(bag: Path, tmp_path: Path) -> None:
    series = read_series(open_bag(bag))
    assert series.trial_iterations == [(t, 6) for t in range(1, 6)]
    assert set(series.activations["policies"]) == {"pick_fruit", "test_fruit", "accept_fruit", "discard_fruit"}
    its, values = series.activations["goals"]["g_classify"]
    assert its == list(range(1, 31)) and len(values) == 30
    out = tmp_path / "figs" / "plot.png"
    assert main(["plot", str(bag), "--out", str(out)]) == 0
    image = matplotlib.image.imread(out)
    assert image.shape[0] > 500 and image.shape[1] > 500
    assert plot_bag(PlotConfig(bag)) == bag.parent / "run_bag_plot.png"
    assert plot_bag(PlotConfig(bag / "run_bag_1.mcap")) == bag / "run_bag_1_plot.png"  # one file of it


def test_plot_of_a_bag_without_trials_or_activations_is_an_error(tmp_path: Path) -> None:
    recorder = BagRecorder(tmp_path / "bag")
    recorder.use_simulated_clock(STAND_IN_URDF)
    recorder.on_run_start(run_start("twin"))
    for event in run_events(1, trials=1, iterations_per_trial=1, frames_per_iteration=2):
        if not hasattr(event, "trial"):
            feed(recorder, event)
    recorder.on_run_end()
    with pytest.raises(BagError, match="nothing to plot"):
        plot_bag(PlotConfig(tmp_path / "bag"))


def test_inspect_writes_the_robot_description_for_ros1_rviz(tmp_path: Path, bag: Path,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    twin_bag = tmp_path / "twin_bag"
    recorder = BagRecorder(twin_bag, RecorderConfig(segment_trials=0))
    recorder.use_simulated_clock(STAND_IN_URDF)
    recorder.on_run_start(run_start("twin"))
    for event in run_events(2, trials=1, iterations_per_trial=2, frames_per_iteration=1):
        feed(recorder, event)
    recorder.on_run_end()
    assert main(["inspect", str(twin_bag / "twin_bag_0.mcap"), "--urdf", str(tmp_path / "robot.urdf")]) == 0
    assert (tmp_path / "robot.urdf").read_text(encoding="utf-8") == STAND_IN_URDF
    assert main(["inspect", str(bag), "--urdf", str(tmp_path / "none.urdf")]) == 1
    assert "no /robot_description topic" in capsys.readouterr().err
