"""A study's figures: the iterations-per-trial curves per base, and the final level of every variant per seed."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib.pyplot as plt
import numpy as np

from twin.experiment.stats import curve_over_seeds, moving_average, trial_matrix

if TYPE_CHECKING:
    from twin.experiment.study import VariantResult

#: Centred moving average (trials) applied to each seed's curve before averaging.
SMOOTHING_TRIALS = 10


def plot_study_curves(results: Sequence[VariantResult], final_trials: tuple[int, int], path: Path) -> Path:
    """One panel per base condition: the base and its variants, mean over seeds of the smoothed curves."""
    bases = list(dict.fromkeys(r.variant.base for r in results))
    figure, axes_row = plt.subplots(1, len(bases), figsize=(5.2 * len(bases), 4.4), dpi=110, squeeze=False,
                                    sharey=True)
    for axes, base in zip(axes_row[0], bases, strict=True):
        for result in results:
            if result.variant.base != base or not result.curves:
                continue
            length = max(len(c) for c in result.curves)
            matrix = trial_matrix([np.asarray(c) for c in result.curves], length)
            curve = curve_over_seeds(moving_average(matrix, SMOOTHING_TRIALS))
            trials = np.arange(1, length + 1)
            style = {"linewidth": 2.2, "color": "black"} if result.variant.is_base else {"linewidth": 1.2}
            label = f"{result.variant.name} (n={len(result.curves)})"
            axes.plot(trials, curve.mean, label=label, **style)  # type: ignore[arg-type]
        axes.axvspan(final_trials[0], final_trials[1], color="grey", alpha=0.12, linewidth=0)
        axes.set_title(base)
        axes.set_xlabel("trial")
        axes.set_ylim(bottom=0)
        axes.legend(fontsize=6, loc="upper right")
    axes_row[0][0].set_ylabel("iterations per trial")
    figure.suptitle(f"mean over seeds, each seed smoothed over {SMOOTHING_TRIALS} trials; shaded: final window "
                    f"{final_trials[0]}–{final_trials[1]}", fontsize=8)
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)
    return path


def plot_final_levels(results: Sequence[VariantResult], final_trials: tuple[int, int], path: Path) -> Path:
    """Every variant's final level per seed (dots) with its mean and 95 % interval (bar); bases drawn black."""
    figure, axes = plt.subplots(figsize=(8.0, 0.42 * len(results) + 1.4), dpi=110)
    for row, result in enumerate(results):
        y = len(results) - 1 - row
        colour = "black" if result.variant.is_base else "tab:blue"
        if result.finals:
            jitter = np.linspace(-0.12, 0.12, len(result.finals)) if len(result.finals) > 1 else np.zeros(1)
            axes.scatter(result.finals, y + jitter, s=9, color=colour, alpha=0.5, linewidths=0)
        interval = result.interval
        if interval is not None:
            if interval.n > 1:
                axes.plot([interval.low, interval.high], [y, y], color=colour, linewidth=2.0)
            axes.plot([interval.mean], [y], marker="|", markersize=14, color=colour)
    axes.set_yticks(range(len(results)), [r.variant.name for r in reversed(results)], fontsize=7)
    axes.set_xlabel(f"mean iterations per trial, trials {final_trials[0]}–{final_trials[1]} "
                    "(dots: seeds; bar: mean and 95 % t interval)")
    axes.grid(axis="x", alpha=0.3)
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)
    return path
