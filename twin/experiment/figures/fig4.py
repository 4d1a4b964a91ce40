"""Fig. 4: iterations per trial, mean over seeds with a standard-error band, one line per condition."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D

from twin.experiment.stats import TrialCurve

#: Line colours per condition (others fall back to matplotlib's cycle).
CONDITION_COLOURS: Mapping[str, str] = {"baseline": "tab:green", "top-down": "tab:orange", "full": "tab:blue"}


def fig4_caption(smoothing_window: int, seeds: Mapping[str, int]) -> str:
    """The caption text: what the line, the band and the smoothing are."""
    counts = ", ".join(f"{name} {count}" for name, count in seeds.items())
    smoothing = (f"centred moving average over {smoothing_window} trials (per seed, before averaging)"
                 if smoothing_window > 1 else "no smoothing")
    return (f"Iterations per trial: mean over seeds ({counts}); band = ±1 standard error of the mean over seeds; "
            f"{smoothing}. Dotted lines: ends of the curriculum stages.")


def plot_iterations_per_trial(curves: Mapping[str, TrialCurve], stage_boundaries: Sequence[float],
                              smoothing_window: int, path: Path, seeds: Mapping[str, int] | None = None,
                              paper_levels: Mapping[str, float] | None = None) -> Path:
    """Draws Fig. 4 into ``path`` (PNG) and returns ``path``.

    Args:
        curves: per condition, the (already smoothed) mean and standard error per trial (index 0 = trial 1).
        stage_boundaries: trial numbers where the curriculum stages end (vertical dotted lines).
        smoothing_window: the smoothing applied to ``curves`` (stated in the caption; 1 = none).
        path: output file.
        seeds: seeds per condition, for the caption (defaults to the largest per-trial count of each curve).
        paper_levels: the paper's final levels per condition, drawn as short dashed marks at the right edge.
    """
    counts = dict(seeds) if seeds is not None else {name: int(np.max(c.seeds, initial=0))
                                                    for name, c in curves.items()}
    figure, axes = plt.subplots(figsize=(9.0, 5.0), dpi=120)
    longest = 0
    for name, curve in curves.items():
        trials = np.arange(1, len(curve.mean) + 1)
        longest = max(longest, len(curve.mean))
        colour = CONDITION_COLOURS.get(name)
        (line,) = axes.plot(trials, curve.mean, color=colour, linewidth=1.6, label=f"{name} (n={counts[name]})")
        axes.fill_between(trials, curve.mean - curve.sem, curve.mean + curve.sem, color=line.get_color(),
                          alpha=0.25, linewidth=0)
        if paper_levels is not None and name in paper_levels:
            axes.plot([0.93 * len(curve.mean), len(curve.mean)], [paper_levels[name]] * 2, linestyle="--",
                      color=line.get_color(), linewidth=1.2)
    for index, boundary in enumerate(stage_boundaries):
        axes.axvline(boundary, color="grey", linestyle=":", linewidth=1.0)
        axes.text(boundary, 0.99 - 0.07 * index, f" stage {index + 1} ends (trial {boundary:g})",
                  transform=axes.get_xaxis_transform(), fontsize=7, va="top", ha="left", color="grey")
    axes.set_xlim(1, max(longest, 2))
    axes.set_ylim(bottom=0)
    axes.set_xlabel("trial")
    axes.set_ylabel("iterations per trial")
    smoothing = f"moving average {smoothing_window} trials" if smoothing_window > 1 else "unsmoothed"
    axes.set_title(f"Iterations per trial (mean ± s.e. over seeds, {smoothing})")
    handles, labels = axes.get_legend_handles_labels()
    if paper_levels:
        handles.append(Line2D([], [], color="black", linestyle="--"))
        labels.append("paper's final level")
    axes.legend(handles, labels, loc="upper right", fontsize=8)
    figure.subplots_adjust(left=0.08, right=0.98, top=0.92, bottom=0.2)
    figure.text(0.01, 0.02, fig4_caption(smoothing_window, counts), fontsize=7, wrap=True)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path)
    plt.close(figure)
    return path
