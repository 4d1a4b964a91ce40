"""Figs. 5-6: the goal graph of one run, layered by depth (missions on top, activation flowing down).

Layout (a small Sugiyama-style pass): each depth band given by the caller is split into sub-rows so that links
between goals of the same depth point downwards too (longest path inside the band, cycles broken by a depth-first
search); nodes within a row are ordered by alternating barycentre sweeps, keeping the order with the fewest edge
crossings; x positions follow the parents' mean with a minimum gap. Nodes are drawn as coloured label boxes that
sit above the arrows, so a line never runs through a label.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib.pyplot as plt
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

MISSION = "mission"
EFFECT = "effect"
TOP_DOWN = "top-down"
DRIVE_GOAL = "drive"
OTHER = "other"

#: Face colour and box style of each node kind (paper: effect goals light blue, top-down sub-goals red).
NODE_STYLE: dict[str, tuple[str, str]] = {
    MISSION: ("gold", "square,pad=0.45"),
    DRIVE_GOAL: ("lightgreen", "round,pad=0.35"),
    EFFECT: ("lightskyblue", "round,pad=0.35"),
    TOP_DOWN: ("tomato", "round,pad=0.35"),
    OTHER: ("lightgrey", "round,pad=0.35"),
}
NODE_KIND_LEGEND: dict[str, str] = {
    MISSION: "mission (task drive)", DRIVE_GOAL: "goal learned from a drive", EFFECT: "effect goal",
    TOP_DOWN: "top-down sub-goal", OTHER: "other goal",
}
BOTTOM_UP_COLOUR = "royalblue"
OTHER_LINK_COLOUR = "dimgrey"
#: Characters per label line; longer goal descriptions wrap.
LABEL_WIDTH_CHARS = 22
#: Minimum horizontal distance between two nodes of a row (in column units).
MIN_GAP = 1.0
#: Barycentre sweeps (alternately down and up) tried when ordering the rows.
ORDER_SWEEPS = 8
COLUMN_WIDTH_IN = 1.95
ROW_HEIGHT_IN = 0.95


@dataclass(frozen=True)
class GraphNode:
    """One node to draw.

    Attributes:
        key: unique node name.
        text: label drawn in the node's box (e.g. "G7\\nfruit grasped with left gripper").
        kind: one of :data:`NODE_STYLE`'s keys.
        layer: depth band (0 = top).
    """

    key: str
    text: str
    kind: str
    layer: int


@dataclass(frozen=True)
class GraphEdge:
    """An activation link: ``upstream`` feeds ``downstream``; ``bottom_up`` marks links found by prospection."""

    upstream: str
    downstream: str
    bottom_up: bool


def _known_edges(nodes: Sequence[GraphNode], edges: Sequence[GraphEdge]) -> list[GraphEdge]:
    keys = {node.key for node in nodes}
    return [e for e in edges if e.upstream in keys and e.downstream in keys and e.upstream != e.downstream]


def drawing_rows(nodes: Sequence[GraphNode], edges: Sequence[GraphEdge]) -> dict[str, int]:
    """The row of every node: bands in ``layer`` order, each split into as many rows as its longest internal path.

    Inside a band a node sits one row below every same-band node that feeds it, so same-depth links point down;
    links that close a cycle (found by a depth-first search in the given node order) are ignored for this.
    """
    known = _known_edges(nodes, edges)
    layer = {node.key: node.layer for node in nodes}
    inner: dict[str, list[str]] = {node.key: [] for node in nodes}
    for edge in known:
        if layer[edge.upstream] == layer[edge.downstream]:
            inner[edge.upstream].append(edge.downstream)
    state: dict[str, int] = {}
    forward: dict[str, list[str]] = {key: [] for key in inner}

    def visit(key: str) -> None:
        state[key] = 1
        for child in inner[key]:
            if state.get(child) == 1:
                continue
            forward[key].append(child)
            if child not in state:
                visit(child)
        state[key] = 2

    for node in nodes:
        if node.key not in state:
            visit(node.key)
    parents: dict[str, list[str]] = {key: [] for key in inner}
    for key, children in forward.items():
        for child in children:
            parents[child].append(key)
    depth: dict[str, int] = {}

    def sub_row(key: str) -> int:
        if key not in depth:
            depth[key] = 1 + max((sub_row(p) for p in parents[key]), default=-1)
        return depth[key]

    rows: dict[str, int] = {}
    offset = 0
    for band in sorted(set(layer.values())):
        members = [node.key for node in nodes if node.layer == band]
        for key in members:
            rows[key] = offset + sub_row(key)
        offset = max(rows[key] for key in members) + 1
    return rows


def _segments_cross(a: tuple[tuple[float, float], tuple[float, float]],
                    b: tuple[tuple[float, float], tuple[float, float]]) -> bool:
    def orient(p: tuple[float, float], q: tuple[float, float], r: tuple[float, float]) -> float:
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    (p1, p2), (q1, q2) = a, b
    if {p1, p2} & {q1, q2}:
        return False
    return orient(p1, p2, q1) * orient(p1, p2, q2) < 0 and orient(q1, q2, p1) * orient(q1, q2, p2) < 0


def crossings(positions: dict[str, tuple[float, float]], edges: Sequence[GraphEdge]) -> int:
    """Number of pairs of edges whose straight segments between node positions properly cross."""
    segments = [(positions[e.upstream], positions[e.downstream]) for e in edges
                if e.upstream in positions and e.downstream in positions]
    return sum(_segments_cross(segments[i], segments[j])
               for i in range(len(segments)) for j in range(i + 1, len(segments)))


def _slot_positions(order: list[list[str]], rows: dict[str, int]) -> dict[str, tuple[float, float]]:
    return {key: (slot - (len(members) - 1) / 2.0, -float(rows[key]))
            for members in order for slot, key in enumerate(members)}


def order_rows(nodes: Sequence[GraphNode], edges: Sequence[GraphEdge], rows: dict[str, int],
               sweeps: int = ORDER_SWEEPS) -> list[list[str]]:
    """Node keys per row (top row first), ordered to keep edge crossings few.

    Starts from the given node order, then alternates downward sweeps (sort a row by the mean slot of its
    neighbours in rows above) and upward sweeps (neighbours below); returns the order with fewest
    :func:`crossings` among all tried (the first one on ties), then swaps neighbours within a row while that
    removes crossings.
    """
    known = _known_edges(nodes, edges)
    neighbours: dict[str, list[str]] = {node.key: [] for node in nodes}
    for edge in known:
        neighbours[edge.upstream].append(edge.downstream)
        neighbours[edge.downstream].append(edge.upstream)
    count = max(rows.values(), default=-1) + 1
    order = [[node.key for node in nodes if rows[node.key] == row] for row in range(count)]
    best = [list(members) for members in order]
    best_crossings = crossings(_slot_positions(best, rows), known)
    for sweep in range(sweeps):
        downward = sweep % 2 == 0
        sequence = range(1, count) if downward else range(count - 2, -1, -1)
        for row in sequence:
            slot = {key: index for members in order for index, key in enumerate(members)}
            order[row] = _sorted_by_barycentre(order[row], row, downward, slot, neighbours, rows)
        tried = crossings(_slot_positions(order, rows), known)
        if tried < best_crossings:
            best, best_crossings = [list(members) for members in order], tried
    return _transpose(best, best_crossings, rows, known)


def _sorted_by_barycentre(members: list[str], row: int, downward: bool, slot: dict[str, int],
                          neighbours: dict[str, list[str]], rows: dict[str, int]) -> list[str]:
    def key_of(index: int, key: str) -> tuple[float, int]:
        linked = [slot[n] for n in neighbours[key] if (rows[n] < row if downward else rows[n] > row)]
        return (sum(linked) / len(linked) if linked else float(index), index)

    return [key for _, key in sorted(((key_of(i, k), k) for i, k in enumerate(members)), key=lambda item: item[0])]


def _transpose(order: list[list[str]], current: int, rows: dict[str, int],
               edges: Sequence[GraphEdge]) -> list[list[str]]:
    improved = True
    while improved:
        improved = False
        for members in order:
            for index in range(len(members) - 1):
                members[index], members[index + 1] = members[index + 1], members[index]
                tried = crossings(_slot_positions(order, rows), edges)
                if tried < current:
                    current, improved = tried, True
                else:
                    members[index], members[index + 1] = members[index + 1], members[index]
    return order


def layered_positions(nodes: Sequence[GraphNode], edges: Sequence[GraphEdge]) -> dict[str, tuple[float, float]]:
    """Positions (x, y) with y = −row (:func:`drawing_rows`) and rows ordered by :func:`order_rows`.

    Top-down, a node's x is the mean x of its upstream neighbours in higher rows (its row's centre when it has
    none); the row is then pushed apart to at least :data:`MIN_GAP` keeping its order, and shifted so its mean x
    equals the mean of those wishes.
    """
    known = _known_edges(nodes, edges)
    rows = drawing_rows(nodes, known)
    order = order_rows(nodes, known, rows)
    upstream: dict[str, list[str]] = {node.key: [] for node in nodes}
    for edge in known:
        upstream[edge.downstream].append(edge.upstream)
    positions: dict[str, tuple[float, float]] = {}
    for row, members in enumerate(order):
        if not members:
            continue
        wishes = []
        for index, key in enumerate(members):
            placed = [positions[p][0] for p in upstream[key] if p in positions]
            wishes.append(sum(placed) / len(placed) if placed else (index - (len(members) - 1) / 2.0) * MIN_GAP)
        xs = list(wishes)
        for index in range(1, len(xs)):
            xs[index] = max(xs[index], xs[index - 1] + MIN_GAP)
        shift = sum(wishes) / len(wishes) - sum(xs) / len(xs)
        for key, x in zip(members, xs, strict=True):
            positions[key] = (x + shift, -float(row))
    return positions


def _reached(nodes: Sequence[GraphNode], edges: Sequence[GraphEdge]) -> set[str]:
    reached = {node.key for node in nodes if node.kind == MISSION}
    frontier = list(reached)
    while frontier:
        key = frontier.pop()
        for edge in edges:
            if edge.upstream == key and edge.downstream not in reached:
                reached.add(edge.downstream)
                frontier.append(edge.downstream)
    return reached


def _wrapped(text: str) -> str:
    return "\n".join(part for line in text.split("\n") for part in textwrap.wrap(line, LABEL_WIDTH_CHARS) or [""])


def plot_goal_graph(nodes: Sequence[GraphNode], edges: Sequence[GraphEdge], title: str, path: Path) -> Path:
    """Draws the goal graph into ``path`` (PNG) and returns ``path``.

    Nodes are boxes coloured by kind holding their label; bottom-up links are thick blue arrows, every other
    link a thin grey arrow, from upstream to downstream (dashed when it points upwards, closing a cycle).
    Depth bands are shaded alternately and named on the left ("not reached" for goals no mission reaches).
    """
    known = _known_edges(nodes, edges)
    positions = layered_positions(nodes, known)
    rows = drawing_rows(nodes, known)
    xs = [x for x, _ in positions.values()] or [0.0]
    row_count = max(rows.values(), default=0) + 1
    x_low, x_high = min(xs) - 0.9, max(xs) + 0.9
    figure, axes = plt.subplots(figsize=(max(7.0, COLUMN_WIDTH_IN * (x_high - x_low) + 2.6),
                                         max(3.5, ROW_HEIGHT_IN * row_count + 1.0)), dpi=110)
    reached = _reached(nodes, known)
    for index, band in enumerate(sorted({node.layer for node in nodes})):
        band_rows = [rows[node.key] for node in nodes if node.layer == band]
        top, bottom = -min(band_rows) + 0.5, -max(band_rows) - 0.5
        if index % 2:
            axes.axhspan(bottom, top, color="whitesmoke", zorder=0)
        members = [node.key for node in nodes if node.layer == band]
        name = f"depth {band}" if any(key in reached for key in members) else "not reached"
        axes.text(x_low, (top + bottom) / 2.0, name, ha="left", va="center", fontsize=7, color="grey",
                  rotation=90)
    boxes = {}
    for node in nodes:
        face, box = NODE_STYLE.get(node.kind, NODE_STYLE[OTHER])
        boxes[node.key] = axes.text(*positions[node.key], _wrapped(node.text), ha="center", va="center",
                                    fontsize=7, zorder=4, bbox={"boxstyle": box, "fc": face, "ec": "black",
                                                                "lw": 0.8})
    upward = False
    for edge in known:
        up_row, down_row = rows[edge.upstream], rows[edge.downstream]
        colour = BOTTOM_UP_COLOUR if edge.bottom_up else OTHER_LINK_COLOUR
        style = "-" if down_row > up_row else "--"
        upward |= down_row <= up_row
        bend = 0.0 if down_row == up_row + 1 else 0.25 if down_row > up_row else -0.4
        axes.annotate("", xy=positions[edge.downstream], xytext=positions[edge.upstream],
                      arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 1.8 if edge.bottom_up else 0.9,
                                  "linestyle": style, "patchA": boxes[edge.upstream].get_bbox_patch(),
                                  "patchB": boxes[edge.downstream].get_bbox_patch(), "shrinkA": 2,
                                  "shrinkB": 2, "connectionstyle": f"arc3,rad={bend}"}, zorder=2)
    handles: list[Patch | Line2D] = [Patch(facecolor=NODE_STYLE[k][0], edgecolor="black", label=label)
                                     for k, label in NODE_KIND_LEGEND.items() if any(n.kind == k for n in nodes)]
    handles.append(Line2D([], [], color=BOTTOM_UP_COLOUR, lw=1.8, label="bottom-up link (prospection)"))
    handles.append(Line2D([], [], color=OTHER_LINK_COLOUR, lw=0.9, label="other link"))
    if upward:
        handles.append(Line2D([], [], color=OTHER_LINK_COLOUR, lw=0.9, linestyle="--", label="link pointing up"))
    axes.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=7, framealpha=0.9)
    axes.set_title(title, fontsize=10)
    axes.set_xlim(x_low, x_high)
    axes.set_ylim(-row_count + 0.5, 0.5)
    axes.axis("off")
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path)
    plt.close(figure)
    return path
