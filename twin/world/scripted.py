"""A hand-written policy that classifies a fruit from any reset (used in tests, demos and twin benchmarks).

It reads only the percept and whether its last action succeeded, so it runs on any world.
"""

from __future__ import annotations

from dataclasses import dataclass

from architecture.world_api import ObservationLike
from twin.world.base import World
from twin.world.config import PerceptBounds
from twin.world.percept import PERCEPT_FIELDS

_F = {name: i for i, name in enumerate(PERCEPT_FIELDS)}


class ScriptedClassifier:
    """pick → (change hands | place + pick) → test → accept or discard, with ask-nicely on an empty table.

    Args:
        bounds: percept bounds, to read the scale side and the scale verdict.
    """

    def __init__(self, bounds: PerceptBounds | None = None) -> None:
        self.bounds = bounds or PerceptBounds()
        self._last_policy = ""

    def reset(self) -> None:
        """Forgets the previous trial."""
        self._last_policy = ""

    def act(self, observation: ObservationLike) -> str:
        """Returns the next policy name for ``observation``."""
        policy = self._choose(observation)
        self._last_policy = policy
        return policy

    def _choose(self, observation: ObservationLike) -> str:
        x = observation.percept
        failed = not observation.info.get("success", True)
        if x[_F["scale_active"]] > 0.5:
            valid = abs(x[_F["scale_state"]] - self.bounds.scale_state_valid) < 0.1
            return "accept_fruit" if valid else "discard_fruit"
        left, right = x[_F["fruit_in_left_hand"]] > 0.5, x[_F["fruit_in_right_hand"]] > 0.5
        if left or right:
            scale_left = x[_F["scale_angle"]] <= 0.5  # normalised angle 0.5 is 0 rad
            if left == scale_left:
                return "test_fruit"
            if self._last_policy == "change_hands" and failed:
                return "place_fruit"  # too big to hand over
            return "change_hands"
        no_fruit = all(x[_F[f]] >= 1.0 for f in ("fruit_distance", "fruit_angle", "fruit_size"))
        return "ask_nicely" if no_fruit else "pick_fruit"


@dataclass(frozen=True)
class TrialOutcome:
    """How one scripted trial ended.

    Attributes:
        steps: policies executed.
        classified: the trial ended on a correct classification.
        last: the last observation.
    """

    steps: int
    classified: bool
    last: ObservationLike


def run_scripted_trial(world: World, policy: ScriptedClassifier, max_steps: int = 20,
                       seed: int | None = None) -> TrialOutcome:
    """Resets ``world`` (re-seeded with ``seed`` if given) and runs ``policy`` until a correct classification or
    ``max_steps`` policies."""
    observation = world.reset(seed=seed)
    policy.reset()
    for step in range(1, max_steps + 1):
        observation = world.execute(policy.act(observation))
        if observation.sensors["classify"] >= 1.0:
            return TrialOutcome(step, True, observation)
    return TrialOutcome(max_steps, False, observation)
