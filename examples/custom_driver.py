"""Plug a custom ``RobotDriver`` into the skills: a driver that passes every trajectory on and tallies the results.

The skills reach a body only through :class:`skills.driver.RobotDriver` (contract v2). This script wraps the twin's
PyBullet driver in ``TallyingDriver``, which passes every call on and counts the trajectories by the status of their
:class:`skills.driver.TrajectoryResult` (``reached``, ``refused_limit``, ``collision`` ...), hands it to the skills
in place of the twin's own driver, and runs scripted trials of the fruit-classification task on it. A driver for a
real TIAGo++ implements the same methods (``docs/real-robot.md``) and can be checked with ``emdb check-driver``.

    python examples/custom_driver.py --trials 2
"""

from __future__ import annotations

import argparse
import collections
from collections.abc import Sequence
from types import TracebackType

from architecture.runtime import configure_process

configure_process()  # one thread per process, before numpy and torch load

import numpy as np  # noqa: E402
import numpy.typing as npt  # noqa: E402

from skills.driver import (  # noqa: E402
    Detection,
    FeedbackCallback,
    GraspResult,
    JointLimits,
    JointState,
    JointTrajectory,
    RobotDriver,
    ScaleReading,
    TrajectoryResult,
)
from skills.kinematics import Side  # noqa: E402
from twin.sim.embodied import EmbodiedWorld  # noqa: E402
from twin.world.config import WorldConfig  # noqa: E402
from twin.world.scripted import ScriptedClassifier, run_scripted_trial  # noqa: E402
from twin.world.task import Stage, iteration_for_stage  # noqa: E402

Array = npt.NDArray[np.float64]


class TallyingDriver:
    """A ``RobotDriver`` that delegates to ``body`` and counts the trajectory results by status.

    Attributes:
        body: the driver that moves the robot.
        statuses: trajectories executed so far, by the status of their result.
    """

    def __init__(self, body: RobotDriver) -> None:
        self.body = body
        self.statuses: collections.Counter[str] = collections.Counter()

    def execute(self, trajectory: JointTrajectory, allowed_contacts: Sequence[str] = (),
                feedback: FeedbackCallback | None = None) -> TrajectoryResult:
        """Passes the trajectory on and counts its result's status."""
        result = self.body.execute(trajectory, allowed_contacts, feedback)
        self.statuses[result.status] += 1
        return result

    def connect(self, timeout_s: float = 5.0) -> None:
        self.body.connect(timeout_s)

    def close(self) -> None:
        self.body.close()

    @property
    def is_connected(self) -> bool:
        return self.body.is_connected

    def __enter__(self) -> TallyingDriver:
        self.connect()
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 trace: TracebackType | None) -> None:
        self.close()

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self.body.joint_names

    def joint_state(self, names: Sequence[str] | None = None) -> JointState:
        return self.body.joint_state(names)

    def joint_limits(self, names: Sequence[str] | None = None) -> JointLimits:
        return self.body.joint_limits(names)

    def time_s(self) -> float:
        return self.body.time_s()

    def advance(self, duration_s: float) -> None:
        self.body.advance(duration_s)

    def stop(self) -> None:
        self.body.stop()

    def check_collision(self, names: Sequence[str], positions: Array, allowed: Sequence[str] = ()) -> str:
        return self.body.check_collision(names, positions, allowed)

    def attach(self, side: Side, object_name: str) -> GraspResult:
        return self.body.attach(side, object_name)

    def release(self, side: Side) -> str | None:
        return self.body.release(side)

    def held_object(self, side: Side) -> str | None:
        return self.body.held_object(side)

    def detect(self) -> tuple[Detection, ...]:
        return self.body.detect()

    def scale_reading(self) -> ScaleReading:
        return self.body.scale_reading()

    def button_light(self) -> bool:
        return self.body.button_light()

    def say(self, text: str) -> None:
        self.body.say(text)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    config = WorldConfig()
    world = EmbodiedWorld(config, np.random.default_rng(args.seed))
    tallying = TallyingDriver(world.driver)
    assert isinstance(tallying, RobotDriver)  # the protocol is runtime-checkable: every method is there
    world.context.driver = tallying  # the skills now reach the body only through the custom driver
    world.set_iteration(iteration_for_stage(Stage.CLASSIFY, config))
    expert = ScriptedClassifier(config.percept)
    try:
        for trial in range(args.trials):
            outcome = run_scripted_trial(world, expert, 20)
            print(f"trial {trial + 1}: {outcome.steps} steps, classified: {bool(outcome.classified)}")
    finally:
        world.close()
    counts = ", ".join(f"{status} {count}" for status, count in sorted(tallying.statuses.items()))
    print(f"trajectories by result: {counts}")
    print(f"{tallying.statuses['reached']} of {sum(tallying.statuses.values())} trajectories reached their goal")


if __name__ == "__main__":
    main()
