"""Aiming the head camera at the table before a recorded run starts (until the head follows the hands, issue 28).

From the start-up pose (head straight, ``head_2_joint`` = 0) the head camera sees only the sky above the table. A run
that records the camera therefore first tilts the head down with a head trajectory within the joint's limits, so the
recorded images show the table, the scale, the button and the fruits. Only the head moves; the arms and the torso
hold their positions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

import numpy as np

from skills.driver import JointTrajectory, TrajectoryPoint, TrajectoryResult
from twin.errors import ConfigError, check_number
from twin.sim.driver import PyBulletDriver
from twin.sim.robot_model import HEAD_JOINTS

#: ``head_2_joint`` (tilt) range of the TIAGo++ URDF, rad (negative looks down).
TILT_LIMITS_RAD: Final[tuple[float, float]] = (-1.0471975511965976, 0.7853981633974483)


@dataclass(frozen=True)
class HeadAimConfig:
    """Where the head looks while the camera records.

    Attributes:
        pan_rad: ``head_1_joint`` target (0: straight ahead, over the table).
        tilt_rad: ``head_2_joint`` target; -0.75 rad shows the table from its near edge to past the scale.
        duration_s: simulated time the move takes.
        tolerance_rad: goal tolerance of each head joint.
    """

    pan_rad: float = 0.0
    tilt_rad: float = -0.75
    duration_s: float = 1.0
    tolerance_rad: float = 0.02

    def __post_init__(self) -> None:
        check_number("head.pan_rad", self.pan_rad, -1.3089969389957472, 1.3089969389957472)
        check_number("head.tilt_rad", self.tilt_rad, *TILT_LIMITS_RAD)
        check_number("head.duration_s", self.duration_s, 0.0, low_open=True, finite=True)
        check_number("head.tolerance_rad", self.tolerance_rad, 0.0, low_open=True, finite=True)


def aim_head(driver: PyBulletDriver, config: HeadAimConfig | None = None) -> TrajectoryResult:
    """Moves the head to ``config``'s pan and tilt over ``config.duration_s`` (the simulation advances meanwhile).

    Raises:
        ConfigError: the head did not reach the target (names the status and the message).
    """
    config = config or HeadAimConfig()
    target = np.array([config.pan_rad, config.tilt_rad])
    trajectory = JointTrajectory(HEAD_JOINTS, (TrajectoryPoint(config.duration_s, target),),
                                 np.full(len(HEAD_JOINTS), config.tolerance_rad))
    result = driver.execute(trajectory)
    if result.status != "reached":
        raise ConfigError(f"head: aiming at pan {config.pan_rad} tilt {config.tilt_rad} rad ended "
                          f"{result.status}: {result.message}")
    return result
