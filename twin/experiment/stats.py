"""Statistics over "iterations per trial" curves (Fig. 4 and the summary): pure numpy functions.

Trials are numbered from 1 in everything this module returns; arrays are indexed from 0 (index i = trial i + 1).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class TrialCurve:
    """Mean over seeds of one condition's iterations per trial, with its standard error.

    Attributes:
        mean: mean over seeds per trial (NaN where no seed reached the trial).
        sem: standard error of the mean per trial (sample std with ddof=1 over sqrt(seeds); 0 with one seed).
        seeds: number of seeds that contribute to each trial.
    """

    mean: FloatArray
    sem: FloatArray
    seeds: npt.NDArray[np.int64]


@dataclass(frozen=True)
class Spread:
    """A per-seed quantity summarised over seeds.

    Attributes:
        mean: mean over seeds.
        std: sample standard deviation over seeds (ddof=1; 0 with one seed).
        minimum: smallest per-seed value.
        maximum: largest per-seed value.
        per_seed: the per-seed values, in the order given.
    """

    mean: float
    std: float
    minimum: float
    maximum: float
    per_seed: tuple[float, ...]


def trial_matrix(series: Sequence[FloatArray], trials: int) -> FloatArray:
    """Stacks per-seed trial series into a (seeds, trials) matrix, truncated to ``trials``; missing trials are NaN."""
    matrix = np.full((len(series), trials), np.nan, dtype=np.float64)
    for row, values in enumerate(series):
        count = min(trials, len(values))
        matrix[row, :count] = np.asarray(values, dtype=np.float64)[:count]
    return matrix


def moving_average(values: FloatArray, window: int) -> FloatArray:
    """Centred moving average along the last axis, ignoring NaN.

    Each output is the mean of the inputs within ``window // 2`` positions on either side (an even window
    reaches one position further back than forward). Near the ends the window shrinks to the available
    values, so the output has the input's shape. ``window`` 1 returns a copy.

    Raises:
        ValueError: ``window`` is below 1.
    """
    if window < 1:
        raise ValueError(f"window={window!r}: must be >= 1")
    array = np.asarray(values, dtype=np.float64)
    if window == 1:
        return array.copy()
    back = window // 2
    forward = window - 1 - back
    valid = ~np.isnan(array)
    filled = np.where(valid, array, 0.0)
    pad = [(0, 0)] * (array.ndim - 1) + [(1, 0)]
    sums = np.cumsum(np.pad(filled, pad), axis=-1)
    counts = np.cumsum(np.pad(valid.astype(np.float64), pad), axis=-1)
    length = array.shape[-1]
    index = np.arange(length)
    high = np.minimum(index + forward + 1, length)
    low = np.maximum(index - back, 0)
    window_sums = np.take(sums, high, axis=-1) - np.take(sums, low, axis=-1)
    window_counts = np.take(counts, high, axis=-1) - np.take(counts, low, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(window_counts > 0, window_sums / np.maximum(window_counts, 1.0), np.nan)


def curve_over_seeds(matrix: FloatArray) -> TrialCurve:
    """Returns the per-trial mean and standard error over the rows (seeds) of ``matrix``, ignoring NaN."""
    counts = np.sum(~np.isnan(matrix), axis=0).astype(np.int64)
    with np.errstate(invalid="ignore", divide="ignore"):
        total = np.nansum(matrix, axis=0)
        mean = np.where(counts > 0, total / np.maximum(counts, 1), np.nan)
        squares = np.nansum((matrix - mean) ** 2, axis=0)
        std = np.where(counts > 1, np.sqrt(squares / np.maximum(counts - 1, 1)), 0.0)
        sem = np.where(counts > 0, std / np.sqrt(np.maximum(counts, 1)), np.nan)
    return TrialCurve(mean=mean, sem=sem, seeds=counts)


def spread(values: Sequence[float]) -> Spread:
    """Summarises per-seed ``values``: mean, sample std (ddof=1), min and max.

    Raises:
        ValueError: ``values`` is empty.
    """
    if len(values) == 0:
        raise ValueError("spread of no values")
    array = np.asarray(values, dtype=np.float64)
    std = float(np.std(array, ddof=1)) if len(array) > 1 else 0.0
    return Spread(mean=float(np.mean(array)), std=std, minimum=float(np.min(array)),
                  maximum=float(np.max(array)), per_seed=tuple(float(v) for v in array))


def window_means(matrix: FloatArray, first_trial: int, last_trial: int) -> FloatArray:
    """Per-seed mean of trials ``first_trial``..``last_trial`` (1-based, inclusive), ignoring NaN."""
    if not 1 <= first_trial <= last_trial:
        raise ValueError(f"trial window {first_trial}..{last_trial}: need 1 <= first <= last")
    block = matrix[:, first_trial - 1:last_trial]
    counts = np.sum(~np.isnan(block), axis=1)
    with np.errstate(invalid="ignore"):
        return np.where(counts > 0, np.nansum(block, axis=1) / np.maximum(counts, 1), np.nan)


def stable_trial(smoothed_mean: FloatArray, level: float, tolerance: float) -> int | None:
    """The first trial from which ``smoothed_mean`` stays within ``tolerance`` × ``level`` of ``level``.

    That is the smallest 1-based trial t such that |smoothed_mean[t'] − level| ≤ tolerance·|level| for every
    trial t' ≥ t up to the end of the series (NaN entries count as outside). Returns None when even the last
    trial is outside.
    """
    inside = np.abs(np.asarray(smoothed_mean, dtype=np.float64) - level) <= tolerance * abs(level)
    inside &= ~np.isnan(smoothed_mean)
    if len(inside) == 0 or not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    return int(outside[-1]) + 2 if len(outside) else 1


def stage_boundary_trials(stage_iterations: Sequence[int], iterations_per_trial: int) -> tuple[float, ...]:
    """Trial numbers at which the curriculum stages end, assuming every trial before them runs to the cap.

    A stage ending at global iteration ``k`` ends after trial ``k / iterations_per_trial`` (before the classify
    stage no trial can finish early, so every trial takes the cap).
    """
    if iterations_per_trial < 1:
        raise ValueError(f"iterations_per_trial={iterations_per_trial!r}: must be >= 1")
    return tuple(iteration / iterations_per_trial for iteration in stage_iterations)


def median_seed_index(values: Sequence[float]) -> int:
    """Index of the median-performing seed: the lower middle of the values sorted ascending (NaN last)."""
    if len(values) == 0:
        raise ValueError("median of no values")
    array = np.asarray(values, dtype=np.float64)
    order = np.argsort(np.where(np.isnan(array), np.inf, array), kind="stable")
    return int(order[(len(order) - 1) // 2])
