"""Synthetic run folders in the contract's layout (docs/contracts.md "Run folder"), plus round-trip tests.

The helpers are imported by the other files of this folder; the tests here check that the reader
(:mod:`twin.experiment.run_folder`) gets back exactly what the helpers wrote.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from twin.experiment.run_folder import load_run, run_folder_name
from twin.world.config import WorldConfig
from twin.world.percept import PERCEPT_FIELDS

FloatArray = npt.NDArray[np.float64]
IDX = {name: i for i, name in enumerate(PERCEPT_FIELDS)}


def synthetic_iterations(rng: np.random.Generator, trials: int, level: float, cap: int = 20,
                         until_trial: int = 150) -> FloatArray:
    """Trials 1..until_trial at the cap, then an exponential approach to ``level`` with integer noise."""
    values = np.full(trials, float(cap))
    later = np.arange(trials - until_trial)
    target = level + (cap - level) * np.exp(-later / 60.0)
    values[until_trial:] = np.clip(np.round(target + rng.normal(0.0, 1.0, size=len(later))), 1, cap)
    return values


def write_trials(path: Path, iterations: FloatArray, cap: int = 20) -> None:
    """Writes ``trials.csv`` (iteration, trial, iterations, finished) with 0-based trial indices."""
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["iteration", "trial", "iterations", "finished"])
        total = 0
        for index, value in enumerate(iterations):
            total += int(value)
            writer.writerow([total, index, int(value), int(value) < cap])


@dataclass
class FakeClass:
    """A perceptual class given by fixed fields: member iff every fixed field is within 0.02 of its value."""

    fixed: dict[str, float]
    positives: FloatArray


class FakeClassSource:
    """A stand-in for the class store: ``prob_batch`` is the fixed-field indicator, positives are stored."""

    def __init__(self, classes: dict[int, FakeClass]) -> None:
        self.classes = classes

    def prob_batch(self, cid: int, points: FloatArray) -> FloatArray:
        array = np.asarray(points, dtype=np.float64).reshape(-1, len(PERCEPT_FIELDS))
        member = np.ones(len(array), dtype=bool)
        for name, value in self.classes[cid].fixed.items():
            member &= np.abs(array[:, IDX[name]] - value) <= 0.02
        return member.astype(np.float64)

    def positive_points(self, cid: int) -> FloatArray:
        return self.classes[cid].positives.copy()


def class_points(rng: np.random.Generator, fixed: dict[str, float], count: int = 60) -> FloatArray:
    """Random percepts (binary channels 0/1) with ``fixed`` fields set."""
    points = rng.uniform(0.0, 1.0, size=(count, len(PERCEPT_FIELDS)))
    for name in ("scale_active", "fruit_in_left_hand", "fruit_in_right_hand", "button_light"):
        points[:, IDX[name]] = rng.integers(0, 2, size=count)
    points[:, IDX["scale_state"]] = rng.choice([0.0, 0.5, 0.98], size=count)
    for name, value in fixed.items():
        points[:, IDX[name]] = value
    return points


#: Goals of the synthetic full-condition memory: name -> (kind, origin, drive, fixed fields of its class).
GOALS: dict[str, tuple[str, str, str, dict[str, float]]] = {
    "novelty_goal": ("motive_goal", "intrinsic", "", {}),
    "effectance_goal": ("dummy_goal", "intrinsic", "", {}),
    "goal_place": ("learned_goal", "drive", "place_fruit_drive",
                   {"fruit_in_left_hand": 0.0, "fruit_in_right_hand": 0.0, "fruit_distance": 0.3529,
                    "fruit_angle": 0.5}),
    "effect_fruit_in_left_hand": ("effect_goal", "effect", "", {"fruit_in_left_hand": 1.0,
                                                                "fruit_in_right_hand": 0.0}),
    "effect_fruit_in_right_hand": ("effect_goal", "effect", "", {"fruit_in_right_hand": 1.0,
                                                                 "fruit_in_left_hand": 0.0}),
    "effect_scale_active": ("effect_goal", "effect", "", {"scale_active": 1.0}),
    "goal_classify": ("learned_goal", "drive", "classify_fruit_drive",
                      {"fruit_in_left_hand": 0.0, "fruit_in_right_hand": 0.0, "scale_active": 0.0}),
    "reach_pnode_1": ("pnode_goal", "top-down", "", {"scale_active": 1.0, "scale_state": 0.5}),
}


def synthetic_memory(rng: np.random.Generator, bottom_up: bool) -> tuple[dict[str, Any], FakeClassSource]:
    """A memory snapshot of the full condition with classes; ``bottom_up`` adds the paper's two links."""
    nodes: list[dict[str, Any]] = [
        {"kind": "need", "name": "classify_fruit", "origin": "mission", "inbound": {},
         "drive": "classify_fruit_drive"},
        {"kind": "need", "name": "place_fruit", "origin": "mission", "inbound": {}, "drive": "place_fruit_drive"},
        {"kind": "drive", "name": "classify_fruit_drive", "origin": "mission",
         "inbound": {"classify_fruit": "created"}},
        {"kind": "drive", "name": "place_fruit_drive", "origin": "mission", "inbound": {"place_fruit": "created"}},
    ]
    classes: dict[int, FakeClass] = {}
    for name, (kind, origin, drive, fixed) in GOALS.items():
        entry: dict[str, Any] = {"kind": kind, "name": name, "origin": origin, "inbound": {}, "confidence": 0.97}
        if drive:
            entry["inbound"][drive] = "created"
            entry["drive"] = drive
        if fixed:
            cid = len(classes)
            classes[cid] = FakeClass(fixed, class_points(rng, fixed))
            entry["space_id"] = cid
        nodes.append(entry)
    by_name = {n["name"]: n for n in nodes}
    by_name["reach_pnode_1"]["inbound"]["goal_classify"] = "top-down"
    if bottom_up:
        by_name["effect_scale_active"]["inbound"]["goal_classify"] = "bottom-up"
        by_name["effect_fruit_in_left_hand"]["inbound"]["goal_place"] = "bottom-up"
    for policy, state in (("accept_fruit", 0.5), ("discard_fruit", 0.98)):
        fixed = {"scale_active": 1.0, "scale_state": state}
        cid = len(classes)
        classes[cid] = FakeClass(fixed, class_points(rng, fixed))
        nodes.append({"kind": "pnode", "name": f"pnode_{policy}", "origin": "created", "class_id": cid,
                      "goal": "goal_classify", "policy": policy, "points": 60, "anti_points": 20,
                      "inbound": {}})
        nodes.append({"kind": "cnode", "name": f"cnode_{policy}", "origin": "created", "goal": "goal_classify",
                      "pnode": f"pnode_{policy}", "policy": policy, "inbound": {}})
    return {"nodes": nodes}, FakeClassSource(classes)


def save_real_store(source: FakeClassSource, memory_dir: Path) -> None:
    """Saves the fake classes' positive points as a real ``PerceptualClassStore`` (same class ids)."""
    from architecture.classifier import ClassifierConfig
    from architecture.perceptual_class import PerceptualClassConfig, PerceptualClassStore

    store = PerceptualClassStore(ClassifierConfig(), PerceptualClassConfig(), np.random.default_rng(0))
    for cid in sorted(source.classes):
        assert store.create() == cid
        for point in source.classes[cid].positives:
            store.add_point(cid, point, True)
    store.save(memory_dir)


def write_run(runs_dir: Path, condition: str, seed: int, level: float, trials: int = 750,
              bottom_up: bool = True, done: bool = True, real_store: bool = False) -> tuple[Path, FakeClassSource]:
    """Writes one synthetic run folder; returns it and the fake classes of its memory.

    With ``real_store`` the classes are also saved as a real class store in ``memory/``.
    """
    rng = np.random.default_rng(1000 + seed)
    run_dir = runs_dir / run_folder_name(condition, seed)
    (run_dir / "memory").mkdir(parents=True, exist_ok=True)
    config = {"condition": condition, "architecture": {"name": condition, "learning": {"iterations_per_trial": 20}},
              "seed": seed, "trials": trials, "world_config": WorldConfig().to_dict()}
    (run_dir / "config.json").write_text(json.dumps(config))
    write_trials(run_dir / "trials.csv", synthetic_iterations(rng, trials, level))
    memory, source = synthetic_memory(rng, bottom_up)
    (run_dir / "memory.json").write_text(json.dumps(memory))
    if real_store:
        save_real_store(source, run_dir / "memory")
    events = [{"iteration": 100, "kind": "link_created", "node": "effect_scale_active",
               "node_type": "effect_goal", "target": "goal_classify", "origin": "bottom-up"}]
    (run_dir / "events.jsonl").write_text("\n".join(json.dumps(e) for e in events) + "\n")
    if done:
        (run_dir / "DONE").write_text("")
    return run_dir, source


def test_written_run_reads_back(tmp_path: Path) -> None:
    run_dir, _ = write_run(tmp_path, "full", 3, level=5.0, trials=400)
    run = load_run(run_dir)
    assert run.condition == "full" and run.seed == 3 and run.done
    assert run.trial_iterations.shape == (400,)
    assert np.all(run.trial_iterations[:150] == 20)
    assert run.trial_finished[:150].sum() == 0
    assert run.nodes["effect_scale_active"].inbound == {"goal_classify": "bottom-up"}
    assert run.nodes["goal_place"].class_id >= 0 and run.nodes["novelty_goal"].class_id == -1
    assert run.nodes["pnode_accept_fruit"].policy == "accept_fruit"
    assert [link.origin for link in run.links] == ["bottom-up"]


def test_trials_are_sorted_by_trial_index(tmp_path: Path) -> None:
    path = tmp_path / "trials.csv"
    path.write_text("iteration,trial,iterations,finished\n40,1,7,True\n20,0,20,False\n")
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    (run_dir / "config.json").write_text(json.dumps({"condition": "baseline", "seed": 0}))
    (run_dir / "trials.csv").write_text(path.read_text())
    run = load_run(run_dir)
    assert run.trial_iterations.tolist() == [20.0, 7.0]
    assert run.trial_finished.tolist() == [False, True]
    assert not run.done and run.nodes == {}
