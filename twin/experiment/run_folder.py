"""Reading run folders (``docs/contracts.md``, "Run folder") into typed results for the experiment report.

A run folder is written by ``architecture/run.py``; this module only reads it: the trial table (``trials.csv``),
the memory snapshot (``memory.json``), the memory events (``events.jsonl``) and the run config (``config.json``).
"""

from __future__ import annotations

import csv
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from architecture.run_files import CONFIG_FILE, DONE_FILE, EVENTS_FILE, MEMORY_DIR, TRIALS_FILE
from architecture.run_files import MEMORY_SNAPSHOT_FILE as MEMORY_FILE
from twin.errors import TwinError
from twin.world.config import WorldConfig


class RunFolderError(TwinError, ValueError):
    """A run folder is missing a file or holds a file in the wrong format."""


@dataclass(frozen=True)
class MemoryNode:
    """One node of the memory snapshot.

    Attributes:
        name: unique node name.
        node_type: ``goal``, ``pnode``, ``cnode``, ``drive``, ``need``, ``policy``, ...
        node_class: the node's class kind (``learned_goal``, ``effect_goal``, ``pnode_goal``, ``motive_goal``, ...;
            equal to ``node_type`` for nodes without sub-kinds).
        origin: how the node came to be (e.g. ``intrinsic``, ``drive``, ``effect``, ``top-down``).
        inbound: the nodes this node reads its activation from, name -> origin of the link (``created``,
            ``top-down``, ``bottom-up``).
        confidence: the node's confidence (goals) or success rate (P-nodes).
        points: number of stored positive points of its perceptual class.
        anti_points: number of stored anti-points.
        depth: depth in the goal graph (missions 0), or -1 when not defined for the node type.
        policy: for P-nodes and C-nodes, the policy they serve ("" otherwise).
        goal: for P-nodes and C-nodes, the goal they serve ("" otherwise).
        drive: for goals created from a drive, that drive ("" otherwise).
        class_id: the perceptual-class id of the node in the class store (-1 if it has none).
    """

    name: str
    node_type: str
    node_class: str = ""
    origin: str = ""
    inbound: Mapping[str, str] = field(default_factory=dict)
    confidence: float = 0.0
    points: int = 0
    anti_points: int = 0
    depth: int = -1
    policy: str = ""
    goal: str = ""
    drive: str = ""
    class_id: int = -1


@dataclass(frozen=True)
class LinkEvent:
    """A goal-to-goal link created during the run: ``upstream`` now feeds ``downstream``.

    Attributes:
        iteration: iteration at which the link was made.
        downstream: the goal that gained an inbound link.
        upstream: the goal it reads activation from.
        origin: the mechanism that made it (e.g. ``bottom-up``, ``top-down``).
    """

    iteration: int
    downstream: str
    upstream: str
    origin: str


@dataclass(frozen=True)
class RunResult:
    """Everything the report needs from one run folder.

    Attributes:
        condition: experiment condition (``baseline``, ``top-down``, ``full``).
        seed: run seed.
        run_dir: the folder read.
        config: the full run config (``config.json``).
        trial_iterations: iterations of each trial, in trial order (length = trials completed).
        trial_finished: whether each trial reached the final goal.
        nodes: the memory snapshot's nodes keyed by name (empty if ``memory.json`` is absent).
        links: goal-to-goal link events in the order they happened.
        done: the run reached its trial target (``DONE`` exists).
    """

    condition: str
    seed: int
    run_dir: Path
    config: dict[str, Any]
    trial_iterations: npt.NDArray[np.float64]
    trial_finished: npt.NDArray[np.bool_]
    nodes: dict[str, MemoryNode] = field(default_factory=dict)
    links: tuple[LinkEvent, ...] = ()
    done: bool = False

    @property
    def memory_dir(self) -> Path:
        """The lifelong-memory checkpoint folder (perceptual classes load from here)."""
        return self.run_dir / MEMORY_DIR

    def nodes_of_type(self, node_type: str) -> list[MemoryNode]:
        """Returns the nodes of ``node_type`` in snapshot order."""
        return [node for node in self.nodes.values() if node.node_type == node_type]


def run_folder_name(condition: str, seed: int) -> str:
    """Returns the folder name of one run: ``<condition>_seed<N>``."""
    return f"{condition}_seed{seed}"


def is_done(run_dir: Path) -> bool:
    """True when ``run_dir`` holds the ``DONE`` marker written at the end of a completed run."""
    return (run_dir / DONE_FILE).is_file()


def read_trials(path: Path) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.bool_]]:
    """Reads ``trials.csv`` (columns iteration, trial, iterations, finished) sorted by trial.

    Returns:
        The iterations of each trial and the finished flags, both in trial order.

    Raises:
        RunFolderError: the file is missing or lacks a required column.
    """
    if not path.is_file():
        raise RunFolderError(f"{path}: trials file missing")
    rows: list[tuple[int, float, bool]] = []
    with path.open(newline="") as handle:
        reader = csv.DictReader(handle)
        missing = {"trial", "iterations", "finished"} - set(reader.fieldnames or ())
        if missing:
            raise RunFolderError(f"{path}: missing columns {sorted(missing)}; has {reader.fieldnames}")
        for row in reader:
            finished = row["finished"].strip().lower() in {"1", "true", "yes"}
            rows.append((int(row["trial"]), float(row["iterations"]), finished))
    rows.sort(key=lambda r: r[0])
    iterations = np.array([r[1] for r in rows], dtype=np.float64)
    finished_flags = np.array([r[2] for r in rows], dtype=np.bool_)
    return iterations, finished_flags


def _class_id(data: dict[str, Any]) -> int:
    """The node's perceptual class: ``class_id`` (P-nodes), ``space_id`` (learned goals), ``pnode_class``."""
    for key in ("class_id", "space_id", "pnode_class"):
        value = data.get(key)
        if value is not None and str(value).strip() not in ("", "-1"):
            return int(value)
    return -1


def _inbound(data: dict[str, Any]) -> dict[str, str]:
    origins = data.get("link_origins")
    if isinstance(origins, dict):
        return {str(k): str(v) for k, v in origins.items()}
    raw = data.get("inbound", {})
    return {str(k): str(v) for k, v in raw.items()} if isinstance(raw, dict) else {str(item): "" for item in raw}


def _node_from_dict(name: str, data: dict[str, Any]) -> MemoryNode:
    node_class = str(data.get("class", data.get("kind", "")))
    node_type = str(data.get("type", "goal" if node_class.endswith("_goal") else node_class))
    return MemoryNode(
        name=name,
        node_type=node_type,
        node_class=node_class or node_type,
        origin=str(data.get("origin", "")),
        inbound=_inbound(data),
        confidence=float(data.get("confidence", data.get("success_rate", 0.0))),
        points=int(data.get("points", 0)),
        anti_points=int(data.get("anti_points", 0)),
        depth=int(data.get("depth", -1)) if data.get("depth") is not None else -1,
        policy=str(data.get("policy", "") or ""),
        goal=str(data.get("goal", "") or ""),
        drive=str(data.get("drive", "") or ""),
        class_id=_class_id(data),
    )


def read_memory(path: Path) -> dict[str, MemoryNode]:
    """Reads ``memory.json`` (``architecture.snapshot``): ``{"nodes": [{name, type, class, origin, inbound,
    link_origins, confidence, points, anti_points, depth, policy, goal, drive, class_id}, ...]}``.

    Raises:
        RunFolderError: the file is not valid JSON or has no ``nodes`` entry.
    """
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as error:
        raise RunFolderError(f"{path}: cannot read the memory snapshot: {error}") from error
    raw_nodes = data.get("nodes") if isinstance(data, dict) else None
    if raw_nodes is None:
        raise RunFolderError(f"{path}: expected an object with a 'nodes' entry")
    items: list[tuple[str, dict[str, Any]]]
    if isinstance(raw_nodes, dict):
        items = [(str(name), entry) for name, entry in raw_nodes.items()]
    else:
        items = [(str(entry["name"]), entry) for entry in raw_nodes]
    return {name: _node_from_dict(name, entry) for name, entry in items}


def read_links(path: Path) -> tuple[LinkEvent, ...]:
    """Reads the ``link_created`` events of ``events.jsonl`` whose both ends are goals, in file order.

    A ``link_created`` event names the node that gained the inbound link (``node``) and its source
    (``target``). Returns an empty tuple when the file does not exist.
    """
    if not path.is_file():
        return ()
    links: list[LinkEvent] = []
    for line in path.read_text().splitlines():
        if not line.strip():
            continue
        event = json.loads(line)
        if event.get("kind") != "link_created":
            continue
        links.append(LinkEvent(iteration=int(event.get("iteration", 0)), downstream=str(event["node"]),
                               upstream=str(event.get("target", "")), origin=str(event.get("origin", ""))))
    return tuple(links)


def load_run(run_dir: Path) -> RunResult:
    """Loads one run folder; condition and seed come from ``config.json``.

    Raises:
        RunFolderError: ``config.json`` or ``trials.csv`` is missing or malformed.
    """
    config_path = run_dir / CONFIG_FILE
    try:
        config = json.loads(config_path.read_text())
    except (OSError, json.JSONDecodeError) as error:
        raise RunFolderError(f"{config_path}: cannot read the run config: {error}") from error
    for key in ("condition", "seed"):
        if key not in config:
            raise RunFolderError(f"{config_path}: missing key {key!r}")
    iterations, finished = read_trials(run_dir / TRIALS_FILE)
    memory_path = run_dir / MEMORY_FILE
    nodes = read_memory(memory_path) if memory_path.is_file() else {}
    return RunResult(condition=condition_name(config), seed=int(config["seed"]), run_dir=run_dir,
                     config=config, trial_iterations=iterations, trial_finished=finished, nodes=nodes,
                     links=read_links(run_dir / EVENTS_FILE), done=is_done(run_dir))


def condition_name(config: Mapping[str, Any]) -> str:
    """The condition name of a run config (``condition`` is a name or a condition table with ``name``)."""
    condition = config["condition"]
    return str(condition["name"]) if isinstance(condition, dict) else str(condition)


def world_config(config: Mapping[str, Any]) -> WorldConfig:
    """The world config of a run config (its ``world_config`` table; defaults when absent or empty)."""
    world = config.get("world_config")
    return WorldConfig.from_dict(dict(world)) if isinstance(world, dict) and world else WorldConfig()


def iterations_per_trial(config: Mapping[str, Any]) -> int:
    """The trial cap of a run config (``architecture.learning.iterations_per_trial``; the reference 20 if absent)."""
    architecture = config.get("architecture")
    if isinstance(architecture, dict) and isinstance(architecture.get("learning"), dict):
        return int(architecture["learning"].get("iterations_per_trial", 20))
    return 20


def stage_ends(config: Mapping[str, Any]) -> tuple[int, int, int]:
    """The iterations at which the first three curriculum stages end, from the run's world config."""
    stages = world_config(config).stages
    return stages.explore_scale_off_until, stages.place_until, stages.explore_scale_on_until
