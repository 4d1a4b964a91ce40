"""Fig. 7: where a goal and two P-nodes are active over (scale distance, scale angle, scale state).

The distance/angle grid spans where the scale can be; the state axis runs over the continuum 0…1 and the
perceivable verdict levels (the "planes" of the paper's Fig. 7) are drawn as translucent planes, with the active
grid points on them drawn solid and the network's activation between the levels drawn faint.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import numpy.typing as npt
from matplotlib.ticker import FormatStrFormatter

from twin.world.percept import PERCEPT_FIELDS, PERCEPT_SIZE

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]
GRID_FIELDS: tuple[str, str, str] = ("scale_distance", "scale_angle", "scale_state")
SERIES_STYLE: tuple[tuple[str, str], ...] = (("tab:blue", "o"), ("tab:red", "^"), ("tab:green", "s"))
#: Elevation and azimuth (degrees) of every panel: low enough that the horizontal state planes read as
#: separate sheets, turned so that both distance and angle axes stay legible.
VIEW_ELEVATION_DEG = 14.0
VIEW_AZIMUTH_DEG = -58.0
#: Relative tolerance (of the state axis span) within which a grid state counts as lying on a level plane.
LEVEL_TOLERANCE = 1e-9
#: State-axis ends closer than this share of the axis to a level get no tick of their own (labels would overlap).
MIN_TICK_GAP = 0.08


@dataclass(frozen=True)
class AreaSeries:
    """One class evaluated on the grid: its legend label and its activation at every grid point."""

    label: str
    activations: FloatArray


@dataclass(frozen=True)
class StateLevel:
    """A perceivable value of the scale state drawn as a plane: its name (e.g. "good") and its value."""

    name: str
    value: float


def span_of(points: Sequence[FloatArray], field: str) -> tuple[float, float]:
    """The (min, max) of percept field ``field`` over all rows of all ``points`` arrays (each shape (n, 10)).

    Raises:
        ValueError: no array holds a row.
    """
    rows = [np.asarray(p, dtype=np.float64).reshape(-1, PERCEPT_SIZE) for p in points]
    column = np.concatenate([r[:, PERCEPT_FIELDS.index(field)] for r in rows]) if rows else np.empty(0)
    if column.size == 0:
        raise ValueError(f"span_of: no points to take the range of {field!r} from")
    return float(np.min(column)), float(np.max(column))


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


def on_level(coords: FloatArray, level: float) -> BoolArray:
    """Which grid points (rows of ``coords``, shape (n, 3)) have their scale state at ``level``."""
    span = float(np.ptp(coords[:, 2])) or 1.0
    return np.asarray(np.abs(coords[:, 2] - level) <= LEVEL_TOLERANCE * span, dtype=np.bool_)


def level_shares(coords: FloatArray, activations: FloatArray, levels: Sequence[StateLevel],
                 threshold: float) -> dict[str, float]:
    """Share of the grid points on each level plane whose activation exceeds ``threshold`` (NaN: no point on it).

    Keyed by level name, plus ``"between"`` for the share over the points on no level plane.
    """
    active = np.asarray(activations, dtype=np.float64).reshape(-1) > threshold
    shares: dict[str, float] = {}
    off_levels = np.ones(len(coords), dtype=bool)
    for level in levels:
        mask = on_level(coords, level.value)
        off_levels &= ~mask
        shares[level.name] = float(np.mean(active[mask])) if mask.any() else float("nan")
    shares["between"] = float(np.mean(active[off_levels])) if off_levels.any() else float("nan")
    return shares


def _state_ticks(limits: tuple[float, float], levels: Sequence[StateLevel]) -> list[float]:
    values = [level.value for level in levels]
    span = limits[1] - limits[0]
    ends = [end for end in limits if all(abs(end - value) > MIN_TICK_GAP * span for value in values)]
    return sorted({*ends, *values})


def _percent(share: float) -> str:
    return "–" if np.isnan(share) else f"{100.0 * share:.0f} %"


def plot_activation_areas(coords: FloatArray, series: Sequence[AreaSeries], threshold: float,
                          levels: Sequence[StateLevel], title: str, path: Path) -> Path:
    """3-D scatter of the grid points where each series' activation exceeds ``threshold``; returns ``path``.

    All panels share limits, ticks and view. Each level is a translucent horizontal plane; active points on a
    level plane are drawn solid, active points between the levels (states the robot never perceives) faint.
    Each panel's title gives the share of active points per level and between the levels.
    """
    figure = plt.figure(figsize=(15.0, 5.6), dpi=110)
    limits = [(float(np.min(coords[:, k])), float(np.max(coords[:, k]))) for k in range(3)]
    plane_masks = [on_level(coords, level.value) for level in levels]
    on_any = np.any(plane_masks, axis=0) if plane_masks else np.zeros(len(coords), dtype=bool)
    plane_x, plane_y = np.meshgrid(np.array(limits[0]), np.array(limits[1]))
    for index, item in enumerate(series):
        axes = figure.add_subplot(1, len(series), index + 1, projection="3d")
        colour, marker = SERIES_STYLE[index % len(SERIES_STYLE)]
        active = np.asarray(item.activations, dtype=np.float64).reshape(-1) > threshold
        for level in levels:
            axes.plot_surface(plane_x, plane_y, np.full_like(plane_x, level.value), color="grey", alpha=0.12,
                              shade=False)
            axes.text(limits[0][0], limits[1][1], level.value, f"{level.name} ({level.value:g})  ", ha="right",
                      fontsize=7, color="black")
        faint = active & ~on_any
        axes.scatter(coords[faint, 0], coords[faint, 1], coords[faint, 2], c=colour, marker=marker, s=4,
                     alpha=0.15, depthshade=False, linewidths=0)
        solid = active & on_any
        axes.scatter(coords[solid, 0], coords[solid, 1], coords[solid, 2], c=colour, marker=marker, s=9,
                     alpha=0.9, depthshade=False, edgecolors="black", linewidths=0.2)
        axes.set_xlim(*limits[0])
        axes.set_ylim(*limits[1])
        axes.set_zlim(*limits[2])
        axes.set_xticks(np.linspace(*limits[0], 3))
        axes.set_yticks(np.linspace(*limits[1], 3))
        axes.set_zticks(_state_ticks(limits[2], levels))
        axes.xaxis.set_major_formatter(FormatStrFormatter("%.2f"))
        axes.yaxis.set_major_formatter(FormatStrFormatter("%.2f"))
        axes.zaxis.set_major_formatter(FormatStrFormatter("%.2f"))
        axes.set_xlabel("scale distance", fontsize=8)
        axes.set_ylabel("scale angle", fontsize=8)
        axes.set_zlabel("scale state", fontsize=8)
        axes.view_init(elev=VIEW_ELEVATION_DEG, azim=VIEW_AZIMUTH_DEG)
        shares = level_shares(coords, item.activations, levels, threshold)
        parts = [f"{level.name}: {_percent(shares[level.name])}" for level in levels]
        axes.set_title(f"{item.label}\nactive on plane {', '.join(parts)}; between: {_percent(shares['between'])}",
                       fontsize=8)
        axes.tick_params(labelsize=6)
        axes.set_box_aspect(None, zoom=0.88)
    figure.suptitle(title, fontsize=10)
    figure.tight_layout(rect=(0.0, 0.0, 1.0, 0.94))
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path)
    plt.close(figure)
    return path
