"""The :class:`skills.operator.SceneOperator` of a real setup: a person asked through a prompt callable.

The prompt (``input`` on a console) shows the request and returns once the person confirms; fruit names come from
the detections that appear (a person places fruit where the robot's perception sees it).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from skills.driver import RobotDriver
from skills.errors import DriverError
from skills.operator import FruitRequest

Prompt = Callable[[str], str]


class PersonOperator:
    """Asks a person to arrange the scene, one confirmed request at a time.

    Args:
        driver: the driver, to find the name of a fruit just placed among its detections.
        prompt: shows a request and returns when the person has done it (``input``).
    """

    def __init__(self, driver: RobotDriver, prompt: Prompt) -> None:
        self.driver = driver
        self.prompt = prompt

    @property
    def needs_person(self) -> bool:
        """True: a person carries out the requests."""
        return True

    def home(self) -> None:
        """Asks to empty both hands and to bring the robot to its home posture."""
        self.prompt("Open both hands and take out what they hold; bring the robot to its home posture "
                    "(arms parked beside the table). Press Enter when done: ")

    def remove_objects(self, names: Sequence[str] | None = None) -> None:
        """Asks to take fruits away."""
        which = "every fruit" if names is None else ", ".join(names)
        self.prompt(f"Take {which} off the table, the scale, the baskets and the hands. Press Enter when done: ")

    def place_fruit(self, fruit: FruitRequest, position_m: Sequence[float]) -> str:
        """Asks to place a fruit and returns the name of the fruit detection that appeared.

        Raises:
            DriverError: no new fruit detection appeared.
        """
        before = {d.name for d in self.driver.detect() if d.kind == "fruit"}
        x, y, z = (float(v) for v in position_m)
        self.prompt(f"Put a {fruit.shape} fruit of about {fruit.size_m * 100:.0f} cm and {fruit.mass_kg * 1000:.0f} g "
                    f"with its centre at x={x:.3f} m, y={y:.3f} m, z={z:.3f} m in base_footprint (hold it there if "
                    "that is in the air). Press Enter when done: ")
        new = [d.name for d in self.driver.detect() if d.kind == "fruit" and d.name not in before]
        if not new:
            raise DriverError("no new fruit detection appeared after the fruit was placed")
        return new[0]

    def set_button_light(self, on: bool) -> None:
        """Asks to switch the setup's light."""
        self.prompt(f"Switch the button light {'on' if on else 'off'}. Press Enter when done: ")
