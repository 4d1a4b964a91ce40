"""Figs. 5-6: the goal graph of one run, layered by depth (missions on top, activation flowing down)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib.pyplot as plt
from matplotlib.lines import Line2D

MISSION = "mission"
EFFECT = "effect"
TOP_DOWN = "top-down"
DRIVE_GOAL = "drive"
OTHER = "other"

#: Face colour and marker of each node kind (paper: effect goals light blue, top-down sub-goals red).
NODE_STYLE: dict[str, tuple[str, str]] = {
    MISSION: ("gold", "s"),
    DRIVE_GOAL: ("lightgreen", "o"),
    EFFECT: ("lightskyblue", "o"),
    TOP_DOWN: ("tomato", "o"),
    OTHER: ("lightgrey", "o"),
}
NODE_KIND_LEGEND: dict[str, str] = {
    MISSION: "mission (task drive)", DRIVE_GOAL: "goal learned from a drive", EFFECT: "effect goal",
    TOP_DOWN: "top-down sub-goal", OTHER: "other goal",
}


@dataclass(frozen=True)
class GraphNode:
    """One node to draw.

    Attributes:
        key: unique node name.
        text: label drawn beside the node (e.g. "G7\\nfruit grasped with left gripper").
        kind: one of :data:`NODE_STYLE`'s keys.
        layer: depth row (0 = top).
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


def layered_positions(nodes: Sequence[GraphNode], edges: Sequence[GraphEdge]) -> dict[str, tuple[float, float]]:
    """Positions (x, y) with y = −layer and x ordered within a layer by the mean x of each node's parents.

    Layers are placed top-down; within a layer nodes with parents are sorted by their parents' mean x (the
    barycentre heuristic, which keeps crossings few), parentless nodes keep their given order; every layer is
    spread evenly over the same width and centred.
    """
    parents: dict[str, list[str]] = {node.key: [] for node in nodes}
    for edge in edges:
        if edge.downstream in parents and edge.upstream in parents:
            parents[edge.downstream].append(edge.upstream)
    layers = sorted({node.layer for node in nodes})
    width = max((sum(1 for n in nodes if n.layer == layer) for layer in layers), default=1)
    positions: dict[str, tuple[float, float]] = {}
    for layer in layers:
        members = [node for node in nodes if node.layer == layer]

        def barycentre(node: GraphNode, index: int) -> float:
            placed = [positions[p][0] for p in parents[node.key] if p in positions]
            return sum(placed) / len(placed) if placed else float(index)

        keyed = sorted(((barycentre(node, i), i, node) for i, node in enumerate(members)),
                       key=lambda item: (item[0], item[1]))
        step = width / len(members)
        for slot, (_, _, node) in enumerate(keyed):
            positions[node.key] = ((slot + 0.5) * step, -float(layer))
    return positions


def plot_goal_graph(nodes: Sequence[GraphNode], edges: Sequence[GraphEdge], title: str, path: Path) -> Path:
    """Draws the goal graph into ``path`` (PNG) and returns ``path``.

    Bottom-up links are blue arrows, every other link a grey arrow, from upstream to downstream.
    """
    positions = layered_positions(nodes, edges)
    layers = max((node.layer for node in nodes), default=0) + 1
    width = max((sum(1 for n in nodes if n.layer == layer) for layer in range(layers)), default=1)
    figure, axes = plt.subplots(figsize=(max(8.0, 2.3 * width), max(4.0, 1.9 * layers)), dpi=110)
    for edge in edges:
        if edge.upstream not in positions or edge.downstream not in positions:
            continue
        colour = "royalblue" if edge.bottom_up else "dimgrey"
        axes.annotate("", xy=positions[edge.downstream], xytext=positions[edge.upstream],
                      arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 2.0 if edge.bottom_up else 1.0,
                                  "shrinkA": 14, "shrinkB": 14, "connectionstyle": "arc3,rad=0.08"})
    for node in nodes:
        x, y = positions[node.key]
        face, marker = NODE_STYLE.get(node.kind, NODE_STYLE[OTHER])
        axes.scatter([x], [y], s=650, c=face, marker=marker, edgecolors="black", zorder=3)
        axes.text(x, y - 0.22, node.text, ha="center", va="top", fontsize=7, zorder=4,
                  bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.8})
    handles = [Line2D([], [], marker=NODE_STYLE[k][1], color="w", markerfacecolor=NODE_STYLE[k][0],
                      markeredgecolor="black", markersize=10, label=label)
               for k, label in NODE_KIND_LEGEND.items() if any(n.kind == k for n in nodes)]
    handles.append(Line2D([], [], color="royalblue", lw=2.0, label="bottom-up link (prospection)"))
    handles.append(Line2D([], [], color="dimgrey", lw=1.0, label="other link"))
    axes.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=7, framealpha=0.9)
    axes.set_title(title, fontsize=10)
    axes.set_xlim(-0.2, width + 0.2)
    axes.set_ylim(-layers + 0.2, 0.6)
    axes.axis("off")
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path)
    plt.close(figure)
    return path
