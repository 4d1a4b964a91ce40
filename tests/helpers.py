"""Shared fakes and builders of the test suite, in one module (``from tests.helpers import ...``)."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from architecture.classifier import ClassifierConfig
from architecture.events import IterationRecord, MemoryEvent, RunStart, TrialRecord
from architecture.perceptual_class import PerceptualClassConfig, PerceptualClassStore
from twin.sim.config import TwinConfig
from twin.sim.embodied import EmbodiedWorld
from twin.sim.reset import Arrangement, FruitPlacement
from twin.sim.scene import fruit_spec
from twin.world.config import WorldConfig
from twin.world.discrete import DiscreteEventWorld, Fruit
from twin.world.task import Stage, iteration_for_stage

# ---------------------------------------------------------------- Discrete-world scenes

def make_world(stage: Stage = Stage.CLASSIFY, seed: int = 0) -> DiscreteEventWorld:
    """A discrete world held in ``stage`` with an empty, deterministic scene (scale on the right)."""
    config = WorldConfig()
    world = DiscreteEventWorld(config, rng=np.random.default_rng(seed))
    world.set_iteration(iteration_for_stage(stage, config))
    world.fruits = []
    world.held = None
    world.left_hand = world.right_hand = False
    world.button_light = False
    world.scale_distance_m, world.scale_angle_rad = 0.6, 0.3
    return world


def fruit(angle_rad: float = 0.3, distance_m: float = 1.0, size_m: float = 0.05) -> Fruit:
    """A fruit in the collection area."""
    return Fruit(distance_m=distance_m, angle_rad=angle_rad, size_m=size_m)


# ---------------------------------------------------------------- Perceptual classes

def make_store(seed: int = 0) -> PerceptualClassStore:
    """A store with the reference classifier and rules."""
    return PerceptualClassStore(ClassifierConfig(), PerceptualClassConfig(), np.random.default_rng(seed))


def train_region(store: PerceptualClassStore, cid: int, inside: Callable[[np.ndarray], bool],
                 rng: np.random.Generator, samples: int = 400) -> None:
    """Feeds ``samples`` random percepts labelled by ``inside`` (the first sample is a positive one)."""
    first = None
    while first is None:
        x = rng.uniform(size=10)
        if inside(x):
            first = x
    store.add_point(cid, first, True)
    for _ in range(samples):
        x = rng.uniform(size=10)
        store.add_point(cid, x, inside(x))


# ---------------------------------------------------------------- Both worlds in one situation

SimSide = Literal["left", "right"]


def twin_world(seed: int = 0, stage: Stage = Stage.CLASSIFY) -> EmbodiedWorld:
    """A headless twin held in ``stage`` that does not print speech."""
    world = EmbodiedWorld(WorldConfig(), np.random.default_rng(seed), TwinConfig(echo_speech=False))
    world.set_iteration(iteration_for_stage(stage, world.config))
    return world


@dataclass(frozen=True)
class Situation:
    """A semantic scene: one fruit on the table on ``fruit_side`` and the scale on ``scale_side``.

    Sides are the robot's (SIM convention: right = positive angle; REP-103: right = -y).
    """

    fruit_side: SimSide
    scale_side: SimSide
    size_m: float = 0.06
    button_light: bool = False


def _sign(side: SimSide) -> float:
    return 1.0 if side == "right" else -1.0


def arrange_discrete(world: DiscreteEventWorld, situation: Situation) -> None:
    """Lays ``situation`` out in the discrete world (collection fruit at 1.0 m, scale at 0.6 m)."""
    world.task.reset()
    world.fruits = [Fruit(1.0, _sign(situation.fruit_side) * 0.3, situation.size_m)]
    world.held = None
    world.left_hand = world.right_hand = False
    world.button_light = situation.button_light
    world.scale_distance_m, world.scale_angle_rad = 0.6, _sign(situation.scale_side) * 0.4


def arrange_twin(world: EmbodiedWorld, situation: Situation) -> None:
    """Lays ``situation`` out in the twin (collection fruit at 0.66 m, scale inside its reachable band).

    At 0.72 rad the fruit (up to 0.1 m) clears the plate of a scale on its side (|y| of the plate's edge 0.35 m);
    an overlapping fruit would be pushed off and roll while the skill plans its grasp.
    """
    world.task.reset()
    layout = world.twin_config.layout
    fruit_y = -_sign(situation.fruit_side)  # REP-103: the robot's right is -y
    angle = 0.72
    fruit_xy = (0.66 * math.cos(angle), fruit_y * 0.66 * math.sin(angle))
    scale_xy = (float(np.mean(layout.scale_x_m)), -_sign(situation.scale_side) * float(np.mean(layout.scale_lateral_m)))
    spec = fruit_spec("sphere", situation.size_m, layout.fruit_density_kg_m3)
    world.arrange(Arrangement(scale_xy, (FruitPlacement(spec, "table", fruit_xy),), False, situation.button_light))


def discrete_world(stage: Stage = Stage.CLASSIFY) -> DiscreteEventWorld:
    """A discrete world held in ``stage``."""
    config = WorldConfig()
    world = DiscreteEventWorld(config, rng=np.random.default_rng(0))
    world.set_iteration(iteration_for_stage(stage, config))
    return world


# ---------------------------------------------------------------- Synthetic runs for the bag recorder

PERCEPT_FIELDS = tuple(f"field_{i}" for i in range(10))
POLICY_NAMES = ("pick_fruit", "test_fruit", "accept_fruit", "discard_fruit")
JOINTS = tuple(f"joint_{i}" for i in range(17))
BODIES = ("base_link", "arm_left_7_link", "fruit_0", "scale", "basket_accept", "basket_reject", "button")


@dataclass(frozen=True)
class Frame:
    """A stand-in for ``twin.sim.scene.SceneFrame`` with the contract's fields."""

    time_s: float
    joint_names: tuple[str, ...]
    joint_positions: npt.NDArray[np.float64]
    poses: dict[str, tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]] = field(default_factory=dict)
    joint_velocities: npt.NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    joint_efforts: npt.NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    fruits: dict[str, tuple[int, Any]] = field(default_factory=dict)
    button_light: bool = False
    scale_state: int = 0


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


#: The smallest robot description the recorder accepts (one link, the root of its TF tree).
STAND_IN_URDF = "<robot name='stand_in'><link name='base_link'/></robot>"
