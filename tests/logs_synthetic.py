"""Synthetic run records and physics frames for the ``logs`` tests (deterministic from a seed)."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from architecture.events import IterationRecord, MemoryEvent, RunStart, TrialRecord

PERCEPT_FIELDS = tuple(f"field_{i}" for i in range(10))
POLICY_NAMES = ("pick_fruit", "test_fruit", "accept_fruit", "discard_fruit")
JOINTS = tuple(f"joint_{i}" for i in range(17))
BODIES = ("base_link", "arm_left_7_link", "fruit_0", "scale", "basket_accept", "basket_reject", "button")


@dataclass(frozen=True)
class Frame:
    """A stand-in for ``twin.scene.SceneFrame`` with the contract's fields."""

    time_s: float
    joint_names: tuple[str, ...]
    joint_positions: npt.NDArray[np.float64]
    poses: dict[str, tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]] = field(default_factory=dict)


def run_start(world: str = "discrete", seed: int = 7) -> RunStart:
    return RunStart(condition="synthetic", seed=seed, config={"trials": 3, "nested": {"x": [1.5, 2.5]}},
                    world=world, policy_names=POLICY_NAMES, percept_fields=PERCEPT_FIELDS)


def iteration(rng: np.random.Generator, it: int, trial: int, in_trial: int) -> IterationRecord:
    return IterationRecord(
        iteration=it, trial=trial, iteration_in_trial=in_trial, stage=int(rng.integers(1, 5)),
        policy=POLICY_NAMES[int(rng.integers(len(POLICY_NAMES)))], success=bool(rng.random() < 0.5),
        percept_before=rng.random(10), percept_after=rng.random(10),
        sensors={"place": float(rng.random()), "classify": 0.0, "progress": float(rng.random())},
        rewards={"g_classify": float(rng.random())},
        goal_activations={"g_classify": float(rng.random()), "g_place": float(rng.random())},
        drive_activations={"d_classify": float(rng.random())},
        policy_activations={name: float(rng.random()) for name in POLICY_NAMES},
        node_counts={"goals": int(rng.integers(10)), "p_nodes": int(rng.integers(10))})


def memory_event(rng: np.random.Generator, it: int) -> MemoryEvent:
    return MemoryEvent(iteration=it, kind="link_created", node=f"p_{int(rng.integers(100))}", node_type="p_node",
                       target="g_classify", origin="bottom_up", confidence=float(rng.random()))


def frame(rng: np.random.Generator, time_s: float) -> Frame:
    poses = {}
    for name in BODIES:
        quat = rng.normal(size=4)
        poses[name] = (rng.normal(size=3), quat / np.linalg.norm(quat))
    return Frame(time_s=time_s, joint_names=JOINTS, joint_positions=rng.normal(size=len(JOINTS)), poses=poses)


Event = IterationRecord | MemoryEvent | TrialRecord | Frame


def run_events(seed: int, trials: int, iterations_per_trial: int, frames_per_iteration: int = 0,
               frame_period_s: float = 0.1) -> Iterator[Event]:
    """Yields a run's events in runner order: (frames, iteration, sometimes a memory event)*, trial end."""
    rng = np.random.default_rng(seed)
    it = 0
    time_s = 0.0
    for trial in range(1, trials + 1):
        for k in range(1, iterations_per_trial + 1):
            it += 1
            for _ in range(frames_per_iteration):
                time_s += frame_period_s
                yield frame(rng, time_s)
            yield iteration(rng, it, trial, k)
            if k % 3 == 0:
                yield memory_event(rng, it)
        yield TrialRecord(iteration=it, trial=trial, iterations=iterations_per_trial, finished=trial % 2 == 1)


def feed(recorder: object, event: Event) -> None:
    """Hands one event to ``recorder`` through the observer method of its kind."""
    if isinstance(event, IterationRecord):
        recorder.on_iteration(event)  # type: ignore[attr-defined]
    elif isinstance(event, MemoryEvent):
        recorder.on_memory_event(event)  # type: ignore[attr-defined]
    elif isinstance(event, TrialRecord):
        recorder.on_trial_end(event)  # type: ignore[attr-defined]
    else:
        recorder.on_frame(event)  # type: ignore[attr-defined]
