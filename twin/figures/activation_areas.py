"""Fig. 7: where a goal and two P-nodes are active over (scale distance, scale angle, scale state)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import numpy.typing as npt

from twin.percept import PERCEPT_FIELDS, PERCEPT_SIZE

FloatArray = npt.NDArray[np.float64]
GRID_FIELDS: tuple[str, str, str] = ("scale_distance", "scale_angle", "scale_state")
SERIES_STYLE: tuple[tuple[str, str], ...] = (("tab:blue", "o"), ("tab:red", "^"), ("tab:green", "s"))


@dataclass(frozen=True)
class AreaSeries:
    """One class evaluated on the grid: its legend label and its activation at every grid point."""

    label: str
    activations: FloatArray


def activation_grid(base_percept: FloatArray, distances: FloatArray, angles: FloatArray, states: FloatArray,
                    fruit_follows_scale: bool = True) -> tuple[FloatArray, FloatArray]:
    """Percepts on the (scale distance, scale angle, scale state) grid around ``base_percept``.

    Every other field keeps its value in ``base_percept``; with ``fruit_follows_scale`` the fruit distance and
    angle equal the scale's (the perceived fruit is the one lying on the scale).

    Returns:
        The percepts, shape (n, 10), and the grid coordinates, shape (n, 3), in :data:`GRID_FIELDS` order.
    """
    base = np.asarray(base_percept, dtype=np.float64).reshape(PERCEPT_SIZE)
    mesh = np.meshgrid(distances, angles, states, indexing="ij")
    coords = np.stack([axis.reshape(-1) for axis in mesh], axis=1)
    percepts = np.tile(base, (len(coords), 1))
    for column, name in enumerate(GRID_FIELDS):
        percepts[:, PERCEPT_FIELDS.index(name)] = coords[:, column]
    if fruit_follows_scale:
        percepts[:, PERCEPT_FIELDS.index("fruit_distance")] = coords[:, 0]
        percepts[:, PERCEPT_FIELDS.index("fruit_angle")] = coords[:, 1]
    return percepts, coords


def plot_activation_areas(coords: FloatArray, series: Sequence[AreaSeries], threshold: float, title: str,
                          path: Path) -> Path:
    """3-D scatter of the grid points where each series' activation exceeds ``threshold``; returns ``path``."""
    figure = plt.figure(figsize=(12.0, 4.6), dpi=110)
    for index, item in enumerate(series):
        axes = figure.add_subplot(1, len(series), index + 1, projection="3d")
        colour, marker = SERIES_STYLE[index % len(SERIES_STYLE)]
        active = np.asarray(item.activations) > threshold
        axes.scatter(coords[active, 0], coords[active, 1], coords[active, 2], c=colour, marker=marker, s=6,
                     alpha=0.6, depthshade=False)
        axes.set_xlim(float(np.min(coords[:, 0])), float(np.max(coords[:, 0])))
        axes.set_ylim(float(np.min(coords[:, 1])), float(np.max(coords[:, 1])))
        axes.set_zlim(float(np.min(coords[:, 2])), float(np.max(coords[:, 2])))
        axes.set_xlabel("scale distance", fontsize=8)
        axes.set_ylabel("scale angle", fontsize=8)
        axes.set_zlabel("scale state", fontsize=8)
        axes.set_title(f"{item.label}\n{int(np.sum(active))} of {len(active)} grid points > {threshold:g}",
                       fontsize=8)
        axes.tick_params(labelsize=6)
        axes.set_box_aspect(None, zoom=0.85)
    figure.suptitle(title, fontsize=10)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path)
    plt.close(figure)
    return path
