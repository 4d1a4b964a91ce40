"""Statistics of the iterations-per-trial curves."""

from __future__ import annotations

import numpy as np
import pytest

from twin.experiment.stats import (
    curve_over_seeds,
    median_seed_index,
    moving_average,
    spread,
    stable_trial,
    stage_boundary_trials,
    trial_matrix,
    window_means,
)
from twin.world.config import StageConfig


def naive_centred_average(values: np.ndarray, window: int) -> np.ndarray:
    back, forward = window // 2, window - 1 - window // 2
    out = np.empty(len(values))
    for i in range(len(values)):
        chunk = values[max(0, i - back): i + forward + 1]
        out[i] = np.nan if np.all(np.isnan(chunk)) else np.nanmean(chunk)
    return out


@pytest.mark.parametrize("window", [1, 2, 5, 10])
def test_moving_average_matches_a_naive_loop(window: int) -> None:
    values = np.random.default_rng(0).normal(size=57)
    values[[3, 30]] = np.nan
    np.testing.assert_allclose(moving_average(values, window), naive_centred_average(values, window))


def test_moving_average_works_per_row() -> None:
    matrix = np.random.default_rng(1).normal(size=(3, 20))
    smoothed = moving_average(matrix, 4)
    for row in range(3):
        np.testing.assert_allclose(smoothed[row], naive_centred_average(matrix[row], 4))


def test_curve_mean_and_standard_error() -> None:
    matrix = np.array([[1.0, 2.0, np.nan], [3.0, 6.0, 5.0]])
    curve = curve_over_seeds(matrix)
    np.testing.assert_allclose(curve.mean, [2.0, 4.0, 5.0])
    np.testing.assert_allclose(curve.sem, [np.std([1, 3], ddof=1) / np.sqrt(2), np.std([2, 6], ddof=1) / np.sqrt(2),
                                           0.0])
    assert curve.seeds.tolist() == [2, 2, 1]


def test_trial_matrix_pads_short_runs_and_truncates_long_ones() -> None:
    matrix = trial_matrix([np.arange(5.0), np.arange(2.0)], 3)
    assert matrix.shape == (2, 3)
    assert matrix[0].tolist() == [0.0, 1.0, 2.0]
    assert np.isnan(matrix[1, 2])


def test_window_means_is_inclusive_and_one_based() -> None:
    matrix = np.arange(10.0)[None, :]
    assert window_means(matrix, 3, 5).tolist() == [3.0]  # trials 3..5 = values 2, 3, 4


def test_stable_trial_is_the_first_trial_of_the_last_inside_run() -> None:
    series = np.array([20.0, 20.0, 5.4, 6.0, 5.0, 5.5, 4.6, 5.2])
    # level 5, tolerance 10 %: inside means 4.5..5.5; trial 4 (6.0) is the last outside
    assert stable_trial(series, 5.0, 0.1) == 5
    assert stable_trial(np.array([5.0, 5.0]), 5.0, 0.1) == 1
    assert stable_trial(np.array([5.0, 9.0]), 5.0, 0.1) is None


def test_stage_boundaries_follow_the_config() -> None:
    stages = StageConfig()
    ends = (stages.explore_scale_off_until, stages.place_until, stages.explore_scale_on_until)
    assert stage_boundary_trials(ends, 20) == (25.0, 125.0, 150.0)
    assert stage_boundary_trials((1000, 3000), 10) == (100.0, 300.0)


def test_median_seed_and_spread() -> None:
    assert median_seed_index([5.0, 1.0, 3.0, 9.0]) == 2  # sorted 1, 3, 5, 9: lower middle is 3 (index 2)
    assert median_seed_index([2.0, np.nan, 1.0]) == 0
    summary = spread([1.0, 2.0, 6.0])
    assert summary.mean == pytest.approx(3.0)
    assert summary.std == pytest.approx(np.std([1, 2, 6], ddof=1))
    assert (summary.minimum, summary.maximum) == (1.0, 6.0)
