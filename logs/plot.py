"""Plots from a bag alone: iterations per trial and the activation traces of goals, drives and policies."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from logs import topics  # noqa: E402
from logs.bagmeta import BagError  # noqa: E402
from logs.messages import named_values_dict
from logs.reader import BagInfo, iter_messages, open_bag  # noqa: E402

#: Traces beyond this many per panel are drawn but left out of the legend.
LEGEND_LIMIT = 12


@dataclass(frozen=True)
class PlotConfig:
    """What ``emdb plot`` draws.

    Attributes:
        bag: the bag folder, or one storage file of it.
        out: the PNG to write; None means ``<bag folder (or file stem)>_plot.png`` beside it.
        dpi: resolution of the image.
    """

    bag: Path
    out: Path | None = None
    dpi: int = 110

    @property
    def out_path(self) -> Path:
        """Where the image goes."""
        name = self.bag.stem if self.bag.suffix in {".mcap", ".db3"} else self.bag.name
        return self.out if self.out is not None else self.bag.parent / f"{name}_plot.png"


@dataclass
class BagSeries:
    """The series a plot needs, read from a bag.

    Attributes:
        trial_iterations: (trial, iterations it took) per trial end.
        activations: panel (``goals``, ``drives``, ``policies``) -> trace name -> (iterations, values).
    """

    trial_iterations: list[tuple[int, int]]
    activations: dict[str, dict[str, tuple[list[int], list[float]]]]


def read_series(info: BagInfo) -> BagSeries:
    """Reads trial ends and activation traces from every closed segment of a bag."""
    panel_of = {topic: panel for panel, topic in topics.ACTIVATION_TOPICS.items()}
    series = BagSeries([], {panel: {} for panel in topics.ACTIVATION_TOPICS})
    for message in iter_messages(info, [topics.TRIAL_END_TOPIC, *panel_of]):
        if message.topic == topics.TRIAL_END_TOPIC:
            series.trial_iterations.append((message.msg.trial, message.msg.iterations))
            continue
        traces = series.activations[panel_of[message.topic]]
        for name, value in named_values_dict(message.msg).items():
            its, values = traces.setdefault(name, ([], []))
            its.append(message.msg.iteration)
            values.append(value)
    return series


def plot_bag(config: PlotConfig) -> Path:
    """Draws iterations per trial and the activation traces of the bag; returns the image path.

    Raises:
        BagError: the bag cannot be read, or it holds neither trial ends nor activations.
    """
    info = open_bag(config.bag)
    series = read_series(info)
    if not series.trial_iterations and not any(series.activations.values()):
        raise BagError(f"{config.bag}: nothing to plot (no {topics.TRIAL_END_TOPIC} and no activation topics)")
    fig, axes = plt.subplots(4, 1, figsize=(10, 12), constrained_layout=True)
    meta = info.metadata
    fig.suptitle(f"{meta.condition}, seed {meta.seed}, world {meta.world}")
    if series.trial_iterations:
        trials, iterations = zip(*sorted(series.trial_iterations), strict=True)
        axes[0].plot(trials, iterations, marker=".", linewidth=0.8)
    axes[0].set(title="iterations per trial", xlabel="trial", ylabel="iterations")
    for axis, (panel, traces) in zip(axes[1:], series.activations.items(), strict=True):
        for index, (name, (its, values)) in enumerate(sorted(traces.items())):
            axis.plot(its, values, linewidth=0.7, label=name if index < LEGEND_LIMIT else None)
        axis.set(title=f"{panel} activations", xlabel="iteration", ylabel="activation")
        if traces:
            axis.legend(fontsize="x-small", ncol=2, loc="upper right")
    out = config.out_path
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=config.dpi)
    plt.close(fig)
    return out
