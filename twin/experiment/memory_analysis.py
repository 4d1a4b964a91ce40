"""Reading a run's final memory: goal ids and descriptions (Tables II/III), the goal graph (Figs. 5-6), node counts.

Goal ids G1, G2, ... follow the memory snapshot's order (creation order). Descriptions come from each goal's
perceptual class (:mod:`twin.experiment.goal_description`); goals without a class (the intrinsic ones) are described by
their role.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from twin.experiment.figures.goal_graph import DRIVE_GOAL, EFFECT, MISSION, OTHER, TOP_DOWN, GraphEdge, GraphNode
from twin.experiment.goal_description import (
    ClassDescription,
    ClassSource,
    DescriptionConfig,
    PerceptLandmarks,
    describe_class,
)
from twin.experiment.run_folder import MemoryNode, RunResult

BOTTOM_UP = "bottom-up"
#: Labels of the intrinsic goals (no perceptual class), as in the paper's Tables II/III, G1-G4.
INTRINSIC_LABELS: Mapping[str, str] = {
    "novelty": "novel state achieved",
    "external_effect": "goal linked to environment effect created",
    "effectance": "sub-goal created for learned P-node",
    "prospection": "sub-goal link created",
}


def is_goal(node: MemoryNode) -> bool:
    """True for every goal kind (``dummy_goal``, ``motive_goal``, ``learned_goal``, ``effect_goal``, ...)."""
    return node.node_type == "goal" or node.node_class.endswith("_goal")


def graph_kind(node: MemoryNode) -> str:
    """The goal-graph colour class of a goal: effect, top-down, drive (learned from a drive) or other."""
    if node.node_class == "effect_goal" or node.origin == "effect":
        return EFFECT
    if node.node_class == "pnode_goal" or node.origin == "top-down":
        return TOP_DOWN
    if node.origin in ("drive", "mission") or node.drive:
        return DRIVE_GOAL
    return OTHER


def is_intrinsic(node: MemoryNode) -> bool:
    """True for the pre-made goals of the intrinsic motivations (no perceptual class)."""
    return node.origin == "intrinsic" or node.node_class in ("dummy_goal", "motive_goal")


@dataclass(frozen=True)
class GoalInfo:
    """One goal of a run as the tables and checks see it.

    Attributes:
        gid: "G1", "G2", ... in snapshot order.
        node: the memory node.
        kind: graph colour class (see :func:`graph_kind`).
        label: short human label (rules on the description, or the intrinsic role).
        description: fixed fields read from the class, or None for a goal without a class.
    """

    gid: str
    node: MemoryNode
    kind: str
    label: str
    description: ClassDescription | None

    @property
    def origin(self) -> str:
        """How the goal came to be (the node's origin, or its kind when the origin is empty)."""
        return self.node.origin or self.node.node_type


def missions(run: RunResult) -> list[MemoryNode]:
    """The run's mission needs (origin ``mission``), in snapshot order."""
    return [node for node in run.nodes.values() if node.node_type == "need" and node.origin == "mission"]


def _goal_drive(node: MemoryNode, drives: Sequence[str]) -> str:
    if node.drive:
        return node.drive
    return next((name for name in node.inbound if name in drives), "")


def _intrinsic_label(node: MemoryNode) -> str:
    for key, label in sorted(INTRINSIC_LABELS.items(), key=lambda item: -len(item[0])):
        if key in node.name:
            return label
    return node.name


def describe_goals(run: RunResult, source: ClassSource | None, landmarks: PerceptLandmarks,
                   config: DescriptionConfig | None = None) -> list[GoalInfo]:
    """Every goal of ``run`` with its id, kind, description and label (snapshot order).

    Random sampling (for classes without stored positives) uses a generator seeded with the run seed, so the
    table is reproducible.
    """
    config = config if config is not None else DescriptionConfig()
    rng = np.random.default_rng(run.seed)
    drives = [node.name for node in run.nodes.values() if node.node_type == "drive"]
    infos: list[GoalInfo] = []
    for index, node in enumerate(node for node in run.nodes.values() if is_goal(node)):
        description: ClassDescription | None = None
        if is_intrinsic(node) or source is None or node.class_id < 0:
            label = _intrinsic_label(node) if is_intrinsic(node) else ""
        else:
            description = describe_class(source, node.class_id, landmarks, rng, _goal_drive(node, drives), config)
            label = description.label
        infos.append(GoalInfo(gid=f"G{index + 1}", node=node, kind=graph_kind(node), label=label,
                              description=description))
    return infos


def goal_graph(run: RunResult, goals: Sequence[GoalInfo]) -> tuple[list[GraphNode], list[GraphEdge]]:
    """The goal graph of Figs. 5-6: missions on row 0, goals reachable from them one row per link below,
    goals no mission reaches on the bottom row; intrinsic goals are left out.

    Edges run from the upstream node (a goal, or the mission whose drive feeds the goal) to the downstream goal;
    links whose origin is ``bottom-up`` are marked.
    """
    mission_nodes = missions(run)
    drive_to_mission = {node.drive: node.name for node in mission_nodes if node.drive}
    shown = {info.node.name: info for info in goals if not is_intrinsic(info.node)}
    edges: list[GraphEdge] = []
    for name, info in shown.items():
        for source, origin in info.node.inbound.items():
            upstream = drive_to_mission.get(source, source if source in shown else "")
            if upstream:
                edges.append(GraphEdge(upstream=upstream, downstream=name, bottom_up=origin == BOTTOM_UP))
    layer: dict[str, int] = {node.name: 0 for node in mission_nodes}
    frontier = list(layer)
    while frontier:
        next_frontier: list[str] = []
        for edge in edges:
            if edge.upstream in frontier and edge.downstream not in layer:
                layer[edge.downstream] = layer[edge.upstream] + 1
                next_frontier.append(edge.downstream)
        frontier = next_frontier
    bottom = max(layer.values(), default=0) + 1
    nodes = [GraphNode(key=node.name, text=node.name.replace("_", " "), kind=MISSION, layer=0)
             for node in mission_nodes]
    for name, info in shown.items():
        text = f"{info.gid}\n{info.label or name}"
        nodes.append(GraphNode(key=name, text=text, kind=info.kind, layer=layer.get(name, bottom)))
    return nodes, edges


def goal_links(run: RunResult) -> list[tuple[str, str, str]]:
    """Every goal-to-goal link of the final memory as (upstream, downstream, link origin)."""
    return [(source, node.name, origin) for node in run.nodes.values() if is_goal(node)
            for source, origin in node.inbound.items() if source in run.nodes and is_goal(run.nodes[source])]


def node_counts(run: RunResult) -> dict[str, int]:
    """Counts of goals, P-nodes, C-nodes, goal-to-goal links and bottom-up links in the final memory."""
    links = goal_links(run)
    return {
        "goals": sum(is_goal(node) for node in run.nodes.values()),
        "pnodes": len(run.nodes_of_type("pnode")),
        "cnodes": len(run.nodes_of_type("cnode")),
        "goal_links": len(links),
        "bottom_up_links": sum(origin == BOTTOM_UP for _, _, origin in links),
    }


def open_class_store(memory_dir: Path) -> ClassSource:
    """Loads the perceptual classes a run saved in ``memory_dir`` (either format; configs read from the files)."""
    from architecture.checkpoint import open_store

    return open_store(memory_dir)
