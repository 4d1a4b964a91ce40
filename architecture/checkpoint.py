"""Lifelong memory on disk: the ``memory/`` folder of a run (``docs/contracts.md``, "Run folder").

``graph.json`` (every node's state), ``classifiers.pt`` + ``points.npz`` (the perceptual classes),
``rng.json`` (the run generator's state), ``world.json`` (the world's ``get_state()``), ``loop.json`` (loop
counters, selection and motivation state, and how many rows the run files held). A checkpoint is written to a
temporary folder and then swapped in, so an interrupted write never leaves a half checkpoint.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from architecture.agent import Agent
from architecture.memory import LongTermMemory
from architecture.run_files import LOOP_FILE
from architecture.world_api import WorldLike

GRAPH_FILE = "graph.json"
RNG_FILE = "rng.json"
WORLD_FILE = "world.json"


def save_checkpoint(folder: Path, agent: Agent, world: WorldLike, rng: np.random.Generator,
                    extra: dict[str, Any]) -> None:
    """Writes the whole lifelong memory plus the world and loop state to ``folder`` (replacing it)."""
    tmp = folder.with_name(folder.name + ".tmp")
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir(parents=True)
    (tmp / GRAPH_FILE).write_text(json.dumps(agent.memory.state_dict()))
    agent.store.save(tmp)
    (tmp / RNG_FILE).write_text(json.dumps(rng.bit_generator.state))
    (tmp / WORLD_FILE).write_text(json.dumps(world.get_state()))
    (tmp / LOOP_FILE).write_text(json.dumps({"agent": agent.state_dict(), **extra}))
    old = folder.with_name(folder.name + ".old")
    if folder.exists():
        if old.exists():
            shutil.rmtree(old)
        folder.rename(old)
    tmp.rename(folder)
    if old.exists():
        shutil.rmtree(old)


def read_loop(folder: Path) -> dict[str, Any]:
    """The ``loop.json`` of a checkpoint."""
    data: dict[str, Any] = json.loads((folder / LOOP_FILE).read_text())
    return data


def load_memory_into(agent: Agent, folder: Path, *, with_loop: bool) -> None:
    """Loads graph, classes and motivation state into ``agent``.

    With ``with_loop`` the loop counters, perception and selection state are restored too (a resume); without,
    the agent keeps fresh counters and will take its perception from a new world (lifelong transfer).
    """
    agent.memory = LongTermMemory.from_state_dict(json.loads((folder / GRAPH_FILE).read_text()))
    agent.store.load(folder)
    state = read_loop(folder)["agent"]
    if with_loop:
        agent.load_state_dict(state)
        return
    fresh = agent.state_dict()
    for key in ("goals_from_drives", "learned_goals", "novelty", "external", "internal", "prospection"):
        fresh[key] = state[key]
    fresh["policies_to_test"] = agent.policy_names()
    agent.load_state_dict(fresh)


def restore_world_and_rng(folder: Path, world: WorldLike, rng: np.random.Generator) -> None:
    """Puts the world state and the generator state of a checkpoint back."""
    world.set_state(json.loads((folder / WORLD_FILE).read_text()))
    rng.bit_generator.state = json.loads((folder / RNG_FILE).read_text())
