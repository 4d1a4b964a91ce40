"""Fig. 7 grid helpers and the goal-graph layout: behaviour on small hand-made inputs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from twin.experiment.figures.activation_areas import (
    AreaSeries,
    StateLevel,
    activation_grid,
    level_shares,
    plot_activation_areas,
    span_of,
)
from twin.experiment.figures.goal_graph import (
    EFFECT,
    MISSION,
    TOP_DOWN,
    GraphEdge,
    GraphNode,
    crossings,
    drawing_rows,
    layered_positions,
    plot_goal_graph,
)
from twin.world.percept import PERCEPT_FIELDS

IDX = {name: i for i, name in enumerate(PERCEPT_FIELDS)}


def test_span_covers_every_array_and_rejects_empty() -> None:
    rng = np.random.default_rng(0)
    first, second = rng.uniform(0.2, 0.3, (5, 10)), rng.uniform(0.25, 0.6, (7, 10))
    low, high = span_of([first, second], "scale_angle")
    column = np.concatenate([first[:, IDX["scale_angle"]], second[:, IDX["scale_angle"]]])
    assert (low, high) == (column.min(), column.max())
    with pytest.raises(ValueError, match="scale_distance"):
        span_of([np.empty((0, 10))], "scale_distance")


def test_grid_puts_fruit_on_the_scale_and_shares_count_per_level() -> None:
    base = np.full(10, 0.3)
    states = np.union1d(np.linspace(0.0, 1.0, 5), [0.5, 0.98])
    percepts, coords = activation_grid(base, np.array([0.2, 0.4]), np.array([0.3, 0.7]), states)
    assert percepts.shape == (2 * 2 * len(states), 10)
    assert np.array_equal(percepts[:, IDX["fruit_distance"]], coords[:, 0])
    assert np.array_equal(percepts[:, IDX["fruit_angle"]], coords[:, 1])
    assert np.all(percepts[:, IDX["fruit_size"]] == 0.3)
    levels = (StateLevel("good", 0.5), StateLevel("bad", 0.98))
    bad_only = (np.abs(coords[:, 2] - 0.98) < 1e-12) | (coords[:, 2] == 1.0)
    shares = level_shares(coords, bad_only.astype(float), levels, 0.5)
    assert shares["good"] == 0.0 and shares["bad"] == 1.0
    assert shares["between"] == pytest.approx(1 / (len(states) - 2))


def test_activation_figure_is_written(tmp_path: Path) -> None:
    _, coords = activation_grid(np.zeros(10), np.linspace(0.1, 0.3, 3), np.linspace(0.2, 0.8, 3),
                                np.array([0.0, 0.5, 0.98, 1.0]))
    series = [AreaSeries("goal", np.ones(len(coords))), AreaSeries("p", (coords[:, 2] > 0.7).astype(float))]
    path = plot_activation_areas(coords, series, 0.5, (StateLevel("good", 0.5), StateLevel("bad", 0.98)), "t",
                                 tmp_path / "f.png")
    assert path.stat().st_size > 0


def _graph() -> tuple[list[GraphNode], list[GraphEdge]]:
    nodes = [GraphNode("m1", "m1", MISSION, 0), GraphNode("m2", "m2", MISSION, 0),
             GraphNode("a", "a", EFFECT, 1), GraphNode("b", "b", EFFECT, 1),
             GraphNode("c", "c", TOP_DOWN, 2), GraphNode("d", "d", TOP_DOWN, 2), GraphNode("e", "e", TOP_DOWN, 2),
             GraphNode("x", "x", EFFECT, 3), GraphNode("y", "y", TOP_DOWN, 3)]
    edges = [GraphEdge("m1", "b", False), GraphEdge("m2", "a", False), GraphEdge("a", "e", True),
             GraphEdge("b", "c", False), GraphEdge("c", "d", True), GraphEdge("d", "c", True),
             GraphEdge("e", "d", True), GraphEdge("x", "y", False)]
    return nodes, edges


def test_rows_keep_bands_and_point_same_band_links_down() -> None:
    nodes, edges = _graph()
    rows = drawing_rows(nodes, edges)
    assert rows["m1"] == rows["m2"] == 0 and rows["a"] == rows["b"] == 1
    assert rows["c"] == rows["e"] == 2 and rows["d"] == 3  # c -> d kept, d -> c closes the cycle
    assert rows["x"] == 4 and rows["y"] == 5  # the next band starts below the split band


def test_ordering_removes_the_avoidable_crossing() -> None:
    nodes, edges = _graph()
    positions = layered_positions(nodes, edges)
    assert crossings(positions, edges) == 0
    assert positions["m1"][0] < positions["m2"][0] or positions["b"][0] < positions["a"][0]
    for row in {y for _, y in positions.values()}:
        xs = sorted(x for x, y in positions.values() if y == row)
        assert all(right - left >= 1.0 - 1e-9 for left, right in zip(xs, xs[1:], strict=False))
    naive = {"m1": (0.0, 0.0), "m2": (1.0, 0.0), "a": (0.0, -1.0), "b": (1.0, -1.0)}
    assert crossings(naive, edges) == 1


def test_goal_graph_is_written(tmp_path: Path) -> None:
    nodes, edges = _graph()
    assert plot_goal_graph(nodes, edges, "t", tmp_path / "g.png").stat().st_size > 0
