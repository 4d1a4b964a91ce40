"""change_hands: passes a small fruit from one hand to the other in front of the robot.

The giving hand turns palm up under the fruit it holds and presents it on the midline; the receiving hand comes
down palm-down onto the fruit's top and closes (the driver checks the grasp position and takes the fruit from
the giver); the giver retracts downwards, the receiver carries the fruit to the mirror image of where it was, and the
giver parks. Both hands hold the fruit in a palm grasp throughout, so every later put-down is the ordinary palm-down
one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

import numpy as np

from skills.base import SkillContext, SkillFailure, SkillResult, timed
from skills.geometry import other_side
from skills.ik import DOWN
from skills.kinematics import Side
from skills.manipulation import carry_to, close_hand, detection, held_offset
from skills.motion import chain_q, move_chain, palm_position, park, reach, solve

UP: Final[np.ndarray] = -DOWN
#: Where the giving hand presents the fruit (its centre), in front of the robot on the midline; tried in order.
HANDOVER_CENTRES_M: Final[tuple[tuple[float, float, float], ...]] = ((0.45, 0.0, 1.00), (0.42, 0.0, 1.03),
                                                                    (0.48, 0.0, 1.02), (0.40, 0.0, 1.08))
#: The receiving hand carries the fruit this much higher than the giver held it.
CARRY_RAISE_M: Final[float] = 0.03
#: The receiving palm first stops this far above the fruit's top, the giver retracts this far down.
APPROACH_BACKOFF_M: Final[float] = 0.08


@dataclass(frozen=True)
class ChangeHands:
    """The ``side`` hand presents its fruit palm up; the other hand takes it palm down and carries it to the
    mirror image of where it was (so the fruit changes side, as in the discrete world).

    Attributes:
        side: the giving hand.
        gripper_limit_m: largest fruit the hands can pass (inclusive).
    """

    side: Side
    gripper_limit_m: float
    name: str = "change_hands"

    def run(self, context: SkillContext) -> SkillResult:
        """Fails for fruit above the gripper limit, or when the hand-over poses are unreachable or refused."""
        def steps() -> None:
            held, _ = held_offset(context, self.side)
            if held.size_m > self.gripper_limit_m:
                raise SkillFailure(f"fruit of {held.size_m:.3f} m exceeds the gripper limit {self.gripper_limit_m} m")
            before = held.position_m.copy()
            receiver = other_side(self.side)
            park(context, receiver)
            failures = []
            for centre in HANDOVER_CENTRES_M:
                try:
                    self._present_and_take(context, receiver, held.name, centre)
                    break
                except SkillFailure as failure:
                    failures.append(str(failure))
                    if context.driver.held_object(receiver) is not None:
                        raise
                    park(context, receiver)
            else:
                raise SkillFailure(f"no hand-over pose worked: {failures[-1]}")
            self._retract_giver(context)
            mirrored = (float(before[0]), -float(before[1]), float(before[2]) + CARRY_RAISE_M)
            try:
                carry_to(context, receiver, mirrored)
            except SkillFailure:  # the mirror image is blocked: hold it over the receiver's own centre spot
                spot = context.centre_spots_m[receiver]
                carry_to(context, receiver, (spot[0], spot[1], float(before[2]) + CARRY_RAISE_M))
            park(context, self.side)  # the giver parks once the receiver has carried the fruit away
        return timed(context, steps)

    def _present_and_take(self, context: SkillContext, receiver: Side, name: str,
                          centre: tuple[float, float, float]) -> None:
        carry_to(context, self.side, centre)  # palm down to the presenting spot, then turn the palm up there
        carry_to(context, self.side, centre, axis=UP)
        fruit = detection(context, name)
        x, y, top = float(fruit.position_m[0]), float(fruit.position_m[1]), fruit.top_z_m
        above_q = solve(context, receiver, (x, y, top + APPROACH_BACKOFF_M), lock_torso=True)
        take_q = solve(context, receiver, (x, y, top + context.motion.grasp_gap_m), lock_torso=True, seed=above_q)
        try:
            move_chain(context, receiver, above_q, allowed=(name,))
            move_chain(context, receiver, take_q, allowed=(name,), check=False)
        except SkillFailure as failure:
            raise SkillFailure(f"hand-over approach: {failure}") from failure
        close_hand(context, receiver, name)
        context.driver.advance(context.motion.release_wait_s)

    def _retract_giver(self, context: SkillContext) -> None:
        palm = palm_position(context, self.side)
        try:
            reach(context, self.side, (palm[0], palm[1], palm[2] - APPROACH_BACKOFF_M), axis=UP, lock_torso=True)
        except SkillFailure:
            move_chain(context, self.side, chain_q(context, self.side), check=False)  # stay where it is
