"""The skills that do not move fruit: ask_nicely (a spoken request) and press_button."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

from skills.base import SkillContext, SkillFailure, SkillResult, timed
from skills.kinematics import Side
from skills.manipulation import detection
from skills.motion import park, reach

REQUEST: Final[str] = "Could you please put some fruit on the table for me?"


@dataclass(frozen=True)
class AskNicely:
    """Asks the people around for fruit; the experimenter (or the simulated one) then puts some down."""

    text: str = REQUEST
    wait_s: float = 1.0
    name: str = "ask_nicely"

    def run(self, context: SkillContext) -> SkillResult:
        """Says the request and waits ``wait_s``; always succeeds."""
        def steps() -> None:
            context.driver.say(self.text)
            context.driver.advance(self.wait_s)
        return timed(context, steps)


@dataclass(frozen=True)
class PressButton:
    """Presses the button's cap top-down with ``side``'s fingertip and lets it spring back."""

    side: Side
    name: str = "press_button"

    def run(self, context: SkillContext) -> SkillResult:
        """Fails when the button is unreachable or its light did not change."""
        def steps() -> None:
            driver, motion = context.driver, context.motion
            button = detection(context, "button")
            x, y, top = float(button.position_m[0]), float(button.position_m[1]), button.top_z_m
            before = driver.button_light()
            reach(context, self.side, (x, y, top + motion.hover_height_m), frame="tip")
            reach(context, self.side, (x, y, top - motion.press_depth_m), allowed=("button",), frame="tip")
            driver.advance(0.1)
            reach(context, self.side, (x, y, top + motion.hover_height_m), allowed=("button",), frame="tip")
            park(context, self.side)
            if driver.button_light() == before:
                raise SkillFailure("the button light did not change")
        return timed(context, steps)
