"""change_hands: passes a small fruit from one hand to the other in front of the robot."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

import numpy as np

from skills.base import SkillContext, SkillFailure, SkillResult, timed
from skills.geometry import other_side
from skills.kinematics import Side
from skills.manipulation import carry_to, detection, held_offset
from skills.motion import park, reach

#: Where the giving hand presents the fruit (its centre), in front of the robot on the midline; tried in order.
HANDOVER_CENTRES_M: Final[tuple[tuple[float, float, float], ...]] = ((0.45, 0.0, 0.90), (0.50, 0.0, 0.88),
                                                                    (0.42, 0.0, 0.93))
#: The receiving hand carries the fruit this much higher than the giver held it (the side grasp hangs lower).
CARRY_RAISE_M: Final[float] = 0.03
#: The receiving hand takes the fruit this fraction of its radius below the centre (clear of the giver's fingers).
GRAB_BELOW_CENTRE: Final[float] = 0.5
#: The receiving hand first stops this far out (and above), then slides in sideways.
APPROACH_BACKOFF_M: Final[float] = 0.08


@dataclass(frozen=True)
class ChangeHands:
    """The ``side`` hand presents its fruit; the other hand takes it from the side and carries it to the mirror
    image of where it was (so the fruit changes side, as in the discrete world).

    Attributes:
        side: the giving hand.
        gripper_limit_m: largest fruit the hands can pass (inclusive).
    """

    side: Side
    gripper_limit_m: float
    name: str = "change_hands"

    def run(self, context: SkillContext) -> SkillResult:
        """Fails for fruit above the gripper limit, or when the hand-over poses are unreachable."""
        def steps() -> None:
            driver = context.driver
            held, _ = held_offset(context, self.side)
            if held.size_m > self.gripper_limit_m:
                raise SkillFailure(f"fruit of {held.size_m:.3f} m exceeds the gripper limit {self.gripper_limit_m} m")
            before = held.position_m.copy()
            receiver = other_side(self.side)
            park(context, receiver)
            failures = []
            for centre in HANDOVER_CENTRES_M:
                try:
                    self._present_and_approach(context, receiver, held.name, centre)
                    break
                except SkillFailure as failure:
                    failures.append(str(failure))
                    park(context, receiver)
            else:
                raise SkillFailure(f"no hand-over pose worked: {failures[-1]}")
            if not driver.attach(receiver, held.name):
                raise SkillFailure(f"the {receiver} hand could not take {held.name}")
            driver.advance(context.motion.release_wait_s)
            park(context, self.side)
            mirrored = (float(before[0]), -float(before[1]), float(before[2]) + CARRY_RAISE_M)
            try:
                carry_to(context, receiver, mirrored)
            except SkillFailure:  # the mirror image is blocked: hold it over the receiver's own centre spot
                spot = context.centre_spots_m[receiver]
                carry_to(context, receiver, (spot[0], spot[1], float(before[2]) + CARRY_RAISE_M))
        return timed(context, steps)

    def _present_and_approach(self, context: SkillContext, receiver: Side, name: str,
                              centre: tuple[float, float, float]) -> None:
        carry_to(context, self.side, centre)
        fruit = detection(context, name)
        toward = 1.0 if receiver == "left" else -1.0  # the receiver comes from its own side
        reach_y = float(fruit.position_m[1]) + toward * (fruit.size_m / 2 + context.motion.grasp_gap_m)
        approach = np.array([0.0, -toward, 0.0])
        x = float(fruit.position_m[0])
        z = float(fruit.position_m[2]) - GRAB_BELOW_CENTRE * fruit.size_m / 2
        back_y = reach_y + toward * APPROACH_BACKOFF_M
        for step, waypoint in enumerate(((x, back_y, z + APPROACH_BACKOFF_M), (x, back_y, z), (x, reach_y, z))):
            try:
                reach(context, receiver, waypoint, allowed=(name,), axis=approach, lock_torso=True)
            except SkillFailure as failure:
                raise SkillFailure(f"hand-over approach {step + 1}/3: {failure}") from failure
