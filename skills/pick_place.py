"""The grasp-and-put skills: pick, test (put on the scale), place (table centre), accept / discard (baskets)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from skills.base import SkillContext, SkillFailure, SkillResult, timed
from skills.geometry import other_side, side_of
from skills.kinematics import Side
from skills.manipulation import at_place, detection, grasp, put_down
from skills.motion import park


@dataclass(frozen=True)
class PickFruit:
    """Grasps ``fruit`` palm-down with ``side``'s hand and holds it at carry height above where it lay."""

    fruit: str
    side: Side
    name: str = "pick_fruit"

    def run(self, context: SkillContext) -> SkillResult:
        """Picks the fruit; fails with a reason when it is unreachable or the grasp does not hold."""
        def steps() -> None:
            park(context, other_side(self.side))
            grasp(context, self.side, self.fruit)
        return timed(context, steps)


@dataclass(frozen=True)
class TestFruit:
    """Puts the fruit held by ``side`` on the scale and checks that the scale is active (its load cell weighs it)."""

    side: Side
    settle_s: float = 0.4
    name: str = "test_fruit"
    __test__: ClassVar[bool] = False  # not a pytest test class despite its name

    def run(self, context: SkillContext) -> SkillResult:
        """Fails when the scale is on the other side, out of reach, or reads nothing afterwards."""
        def steps() -> None:
            scale = detection(context, "scale")
            if side_of(float(scale.position_m[1])) != self.side:
                raise SkillFailure(f"the scale is not on the {self.side} arm's side")
            put_down(context, self.side, (float(scale.position_m[0]), float(scale.position_m[1])),
                     scale.top_z_m + context.motion.release_height_m, allowed=("scale",))
            park(context, self.side)
            context.driver.advance(self.settle_s)
            reading = context.driver.scale_reading()
            if not reading.active:
                raise SkillFailure(f"the scale reads {reading.mass_kg * 1000:.0f} g after the test (inactive)")
        return timed(context, steps)


@dataclass(frozen=True)
class PlaceFruit:
    """Puts the fruit held by ``side`` on the table-centre spot across the midline, for the other arm."""

    side: Side
    table_z_m: float
    tolerance_m: float = 0.04
    name: str = "place_fruit"

    def run(self, context: SkillContext) -> SkillResult:
        """Fails when the spot is out of reach or the fruit does not come to rest on it."""
        def steps() -> None:
            spot = context.centre_spots_m[other_side(self.side)]
            released = put_down(context, self.side, spot, self.table_z_m + context.motion.release_height_m)
            park(context, self.side)
            if not at_place(context, released, spot, self.tolerance_m):
                raise SkillFailure(f"{released} did not stay on the centre spot")
        return timed(context, steps)


@dataclass(frozen=True)
class SortFruit:
    """Accept or discard: moves a fruit into the accept (or reject) basket.

    With ``fruit`` set, the fruit is first picked (off the scale) by ``side``; otherwise ``side`` already holds
    it. When ``side`` cannot reach the basket, the fruit is relayed through the centre spot to the other arm
    (as the real robot's bridge retries through the centre).
    """

    accept: bool
    side: Side
    fruit: str | None
    table_z_m: float

    @property
    def name(self) -> str:
        """``accept_fruit`` or ``discard_fruit``."""
        return "accept_fruit" if self.accept else "discard_fruit"

    def run(self, context: SkillContext) -> SkillResult:
        """Fails when a pick, relay or basket put-down is unreachable."""
        def steps() -> None:
            basket = detection(context, "basket_accept" if self.accept else "basket_reject")
            basket_side = side_of(float(basket.position_m[1]))
            hand = self.side
            if self.fruit is not None:
                park(context, other_side(hand))
                grasp(context, hand, self.fruit)
            if hand != basket_side:
                relay = context.centre_spots_m[basket_side]
                released = put_down(context, hand, relay, self.table_z_m + context.motion.release_height_m)
                park(context, hand)
                grasp(context, basket_side, released)
                hand = basket_side
            put_down(context, hand, (float(basket.position_m[0]), float(basket.position_m[1])),
                     basket.top_z_m + context.motion.basket_drop_m)  # dropped in over the rim
            park(context, hand)
        return timed(context, steps)
