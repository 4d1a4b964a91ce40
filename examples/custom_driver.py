"""Plug a custom ``RobotDriver`` into the skills: a driver that checks and counts every joint command.

The skills reach a body only through :class:`skills.driver.RobotDriver`. This script wraps the twin's PyBullet
driver in ``CheckedDriver``, which counts the commands and those whose targets lie outside the joint limits (a
real joint-trajectory controller would refuse them; the twin's motors stop at the limit), hands it to the skills
in place of the twin's own driver, and runs scripted trials of the fruit-classification task on it. A driver for
a real TIAGo++ implements the same methods (``docs/real-robot.md``).

    python examples/custom_driver.py --trials 2
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from architecture.runtime import configure_process

configure_process()  # one thread per process, before numpy and torch load

import numpy as np  # noqa: E402
import numpy.typing as npt  # noqa: E402

from skills.driver import Detection, RobotDriver  # noqa: E402
from skills.kinematics import Side  # noqa: E402
from twin.sim.embodied import EmbodiedWorld  # noqa: E402
from twin.world.config import WorldConfig  # noqa: E402
from twin.world.scripted import ScriptedClassifier, run_scripted_trial  # noqa: E402
from twin.world.task import Stage, iteration_for_stage  # noqa: E402

Array = npt.NDArray[np.float64]


class CheckedDriver:
    """A ``RobotDriver`` that delegates to ``body`` after checking joint targets against the limits.

    Attributes:
        body: the driver that moves the robot.
        commands: joint commands passed on so far.
        outside_limits: how many of them had a target outside a joint's position limits.
    """

    def __init__(self, body: RobotDriver) -> None:
        self.body = body
        self.commands = 0
        self.outside_limits = 0

    def command_joints(self, names: Sequence[str], positions: Array) -> None:
        """Counts the command (and whether a target lies outside the limits) and passes it on."""
        lower, upper = self.body.joint_limits(names)
        if bool(((positions < lower - 1e-9) | (positions > upper + 1e-9)).any()):
            self.outside_limits += 1
        self.commands += 1
        self.body.command_joints(names, positions)

    def joint_limits(self, names: Sequence[str]) -> tuple[Array, Array]:
        return self.body.joint_limits(names)

    def read_joints(self, names: Sequence[str]) -> Array:
        return self.body.read_joints(names)

    def advance(self, duration_s: float) -> None:
        self.body.advance(duration_s)

    def time_s(self) -> float:
        return self.body.time_s()

    @property
    def control_period_s(self) -> float:
        return self.body.control_period_s

    def attach(self, side: Side, object_name: str) -> bool:
        return self.body.attach(side, object_name)

    def release(self, side: Side) -> str | None:
        return self.body.release(side)

    def held_object(self, side: Side) -> str | None:
        return self.body.held_object(side)

    def detect(self) -> tuple[Detection, ...]:
        return self.body.detect()

    def button_light(self) -> bool:
        return self.body.button_light()

    def scale_mass_kg(self) -> float:
        return self.body.scale_mass_kg()

    def collision(self, names: Sequence[str], positions: Array, allowed: Sequence[str] = ()) -> str:
        return self.body.collision(names, positions, allowed)

    def say(self, text: str) -> None:
        self.body.say(text)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    config = WorldConfig()
    world = EmbodiedWorld(config, np.random.default_rng(args.seed))
    checked = CheckedDriver(world.driver)
    assert isinstance(checked, RobotDriver)  # the protocol is runtime-checkable: every method is there
    world.context.driver = checked  # the skills now reach the body only through the custom driver
    world.set_iteration(iteration_for_stage(Stage.CLASSIFY, config))
    expert = ScriptedClassifier(config.percept)
    try:
        for trial in range(args.trials):
            outcome = run_scripted_trial(world, expert, 20)
            print(f"trial {trial + 1}: {outcome.steps} steps, classified: {bool(outcome.classified)}")
    finally:
        world.close()
    print(f"{checked.outside_limits} of {checked.commands} joint commands had a target outside the joint limits")


if __name__ == "__main__":
    main()
