"""Task rules of the fruit shop, shared by the discrete-event world and the embodied twin.

The rules own what is bookkeeping rather than geometry (``reference-world.md`` sections 3-5, 6 "task layer"):
the curriculum stage, the scale's active flag, verdict and tested fruit, the correct-classification flags, and
the reward sensors ``place``, ``classify`` and ``progress``. Worlds move objects and then call these hooks.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from typing import Any, Literal

import numpy as np

from twin.world.config import StageConfig, WorldConfig
from twin.world.percept import SceneView

SCALE_UNTESTED = 0
SCALE_VALID = 1
SCALE_INVALID = 2

#: Graded levels of the baseline's progress sensor (first matching row wins).
PROGRESS_CLASSIFIED = 1.0
PROGRESS_SCALE_ACTIVE = 0.75
PROGRESS_HOLDING_SCALE_SIDE = 0.5
PROGRESS_CENTRE_SCALE_SIDE = 0.375
PROGRESS_HOLDING_OTHER_SIDE = 0.25
PROGRESS_FRUIT_EXISTS = 0.125
PROGRESS_NOTHING = 0.0


class Stage(IntEnum):
    """The four curriculum stages of the paper (section IV-B)."""

    EXPLORE_SCALE_OFF = 1
    PLACE = 2
    EXPLORE_SCALE_ON = 3
    CLASSIFY = 4


def iteration_for_stage(stage: Stage, config: WorldConfig) -> int:
    """Returns the first global iteration of ``stage`` under ``config``'s curriculum thresholds."""
    stages = config.stages
    first = {
        Stage.EXPLORE_SCALE_OFF: 0,
        Stage.PLACE: stages.explore_scale_off_until + 1,
        Stage.EXPLORE_SCALE_ON: stages.place_until + 1,
        Stage.CLASSIFY: stages.explore_scale_on_until + 1,
    }
    return first[stage]


def stage_for_iteration(iteration: int, stages: StageConfig) -> Stage:
    """Returns the stage of global iteration ``iteration``; stage k covers (previous threshold, threshold]."""
    if iteration <= stages.explore_scale_off_until:
        return Stage.EXPLORE_SCALE_OFF
    if iteration <= stages.place_until:
        return Stage.PLACE
    if iteration <= stages.explore_scale_on_until:
        return Stage.EXPLORE_SCALE_ON
    return Stage.CLASSIFY


@dataclass(frozen=True)
class RewardSensors:
    """The reward sensors, each in [0, 1] (they are not part of the percept).

    Attributes:
        place: D_place input: 1 means satisfied (always outside the place stage).
        classify: 1 when a fruit was correctly accepted or rejected in the classify stage.
        progress: the baseline's graded progress towards a classification (0 before the classify stage).
    """

    place: float
    classify: float
    progress: float

    def as_dict(self) -> dict[str, float]:
        """Returns the sensors keyed by name."""
        return {"place": self.place, "classify": self.classify, "progress": self.progress}


@dataclass(frozen=True)
class Situation:
    """What the policies' preconditions look at, as each world sees it.

    Attributes:
        held_side: the hand holding a fruit, or None.
        held_size_m: size of the held fruit (None when nothing is held).
        closest_fruit: index of the perceived (closest) fruit, or None when there is none.
        fruit_count: fruits anywhere in the world (baskets and hands included).
        scale_on_left: the scale lies on the robot's left side.
    """

    held_side: Literal["left", "right"] | None
    held_size_m: float | None
    closest_fruit: int | None
    fruit_count: int
    scale_on_left: bool


class FruitShopTask:
    """Bookkeeping and reward rules of the fruit-classification task.

    Args:
        config: the world config (stages, reset probabilities, scale-state policy).
    """

    def __init__(self, config: WorldConfig) -> None:
        self.config = config
        self.iteration = 0
        self.scale_active = False
        self.scale_state = SCALE_UNTESTED
        self.tested_fruit: int | None = None
        self.correctly_accepted = False
        self.correctly_rejected = False

    # ----------------------------------------------------------------- curriculum
    @property
    def stage(self) -> Stage:
        """The curriculum stage of the current global iteration."""
        return stage_for_iteration(self.iteration, self.config.stages)

    @property
    def scale_on(self) -> bool:
        """Whether a test activates the scale (stages 3 and 4)."""
        return self.stage >= Stage.EXPLORE_SCALE_ON

    def set_iteration(self, iteration: int) -> None:
        """Sets the global iteration count that selects the curriculum stage."""
        if isinstance(iteration, bool) or not isinstance(iteration, int) or iteration < 0:
            raise ValueError(f"iteration={iteration!r}: expected an integer >= 0")
        self.iteration = iteration

    # ----------------------------------------------------------------- hooks worlds call
    def reset(self) -> None:
        """Clears the scale and the classification flags (the tested fruit reference survives, as in the SIM)."""
        self.scale_active = False
        self.scale_state = SCALE_UNTESTED
        self.correctly_accepted = False
        self.correctly_rejected = False

    def on_pick(self, fruit: int) -> None:
        """A fruit was picked: clears the flags and, if it came off an active scale, deactivates the scale."""
        self.correctly_accepted = False
        self.correctly_rejected = False
        if self.scale_active:
            self.scale_active = False
            self.scale_state = SCALE_UNTESTED  # paper-era; HEAD keeps the verdict
            self.tested_fruit = None

    def on_test(self, fruit: int, rng: np.random.Generator) -> None:
        """A fruit was put on the scale: with the scale on, it activates and a verdict is drawn."""
        self.tested_fruit = fruit
        if not self.scale_on:
            return
        self.scale_active = True
        if self.scale_state == SCALE_UNTESTED or self.config.redraw_scale_state_each_test:
            threshold = 1.0 - self.config.reset.valid_fruit_probability
            self.scale_state = SCALE_VALID if rng.uniform() > threshold else SCALE_INVALID

    def on_sort_from_scale(self, accept: bool) -> None:
        """The tested fruit was moved from the active scale into the accept (or reject) basket."""
        if accept and self.scale_state == SCALE_VALID:
            self.correctly_accepted = True
        if not accept and self.scale_state == SCALE_INVALID:
            self.correctly_rejected = True
        self.scale_state = SCALE_UNTESTED  # paper-era resets the verdict after any accept/discard
        self.scale_active = False

    # ----------------------------------------------------------------- preconditions
    def precondition_failure(self, policy: str, situation: Situation) -> str:
        """Returns why ``policy`` cannot run in ``situation`` (reference preconditions), or "" when it can.

        pick: hands empty, a fruit exists, and with an active scale the closest fruit is the tested one; test: a
        held fruit on the scale's side; accept / discard: an active scale, or a fruit held in the left / right
        hand; change hands: a held fruit within the gripper limit (inclusive); place: a held fruit; ask nicely:
        no fruit anywhere; press button: always.
        """
        held = situation.held_side
        if policy == "pick_fruit":
            if held is not None:
                return "a hand already holds a fruit"
            if situation.closest_fruit is None:
                return "no fruit on the table"
            if self.scale_active and situation.closest_fruit != self.tested_fruit:
                return "the closest fruit is not the one on the active scale"
            return ""
        if policy in ("accept_fruit", "discard_fruit"):
            hand = "left" if policy == "accept_fruit" else "right"
            if self.scale_active or held == hand:
                return ""
            return f"the scale is not active and no fruit is held in the {hand} hand"
        if policy == "ask_nicely":
            return "there are fruits on the table" if situation.fruit_count else ""
        if policy == "press_button":
            return ""
        if held is None:
            return "no fruit in hand"
        if policy == "test_fruit" and (held == "left") != situation.scale_on_left:
            return "the holding hand is not on the scale's side"
        limit = self.config.layout.gripper_limit_m
        if policy == "change_hands" and situation.held_size_m is not None and situation.held_size_m > limit:
            return f"fruit of {situation.held_size_m:.3f} m exceeds the gripper limit {limit} m"
        return ""

    # ----------------------------------------------------------------- sensors
    @property
    def classified(self) -> bool:
        """True when the last sort was correct (flags survive until the next pick or reset)."""
        return self.correctly_accepted or self.correctly_rejected

    def sensors(self, view: SceneView) -> RewardSensors:
        """Returns the reward sensors for the scene ``view`` under the current stage."""
        stage = self.stage
        if stage == Stage.PLACE:
            place = 1.0 if (view.fruit is not None and view.fruit_on_centre_spot and not view.holding) else 0.0
        else:
            place = 1.0
        classify = 1.0 if stage == Stage.CLASSIFY and self.classified else 0.0
        progress = self._progress(view) if stage == Stage.CLASSIFY else 0.0
        return RewardSensors(place=place, classify=classify, progress=progress)

    def _progress(self, view: SceneView) -> float:
        if self.classified:
            return PROGRESS_CLASSIFIED
        if self.scale_active:
            return PROGRESS_SCALE_ACTIVE
        if view.holding:
            return PROGRESS_HOLDING_SCALE_SIDE if view.fruit_on_scale_side else PROGRESS_HOLDING_OTHER_SIDE
        if view.fruit is not None and view.fruit_on_centre_spot and view.fruit_on_scale_side:
            return PROGRESS_CENTRE_SCALE_SIDE
        if view.fruit is not None:
            return PROGRESS_FRUIT_EXISTS
        return PROGRESS_NOTHING

    # ----------------------------------------------------------------- state
    def get_state(self) -> dict[str, Any]:
        """Returns the bookkeeping state as plain values (for snapshots and resume)."""
        return {
            "iteration": self.iteration,
            "scale_active": self.scale_active,
            "scale_state": self.scale_state,
            "tested_fruit": self.tested_fruit,
            "correctly_accepted": self.correctly_accepted,
            "correctly_rejected": self.correctly_rejected,
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Restores a state produced by :meth:`get_state`."""
        self.iteration = int(state["iteration"])
        self.scale_active = bool(state["scale_active"])
        self.scale_state = int(state["scale_state"])
        self.tested_fruit = None if state["tested_fruit"] is None else int(state["tested_fruit"])
        self.correctly_accepted = bool(state["correctly_accepted"])
        self.correctly_rejected = bool(state["correctly_rejected"])
