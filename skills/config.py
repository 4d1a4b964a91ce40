"""Settings of the skills: how arms move and when a grasp or a placement counts (``sim-stack.md`` section 3)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from skills.errors import SkillsConfigError
from skills.joint_names import TORSO_JOINT


def _check_positive(name: str, value: object) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise SkillsConfigError(f"{name}={value!r}: expected a finite number > 0")


#: Fields of :class:`MotionConfig` that are fractions of a limit, in (0, 1].
_FRACTIONS = ("velocity_scale", "acceleration_scale")


@dataclass(frozen=True)
class MotionConfig:
    """How skills move the arms and hands.

    Attributes:
        velocity_scale: fraction of each joint's URDF velocity limit a move plans to (margin for tracking).
        acceleration_scale: fraction of each joint's acceleration limit a move plans to.
        jerk_per_acceleration_hz: jerk bound of a move as a multiple of its acceleration bound (ruckig's jerk).
        trajectory_sample_s: time between the points of a planned trajectory.
        goal_tolerance_rad: goal tolerance of revolute joints.
        goal_tolerance_m: goal tolerance of the torso lift.
        goal_time_tolerance_s: time allowed after a trajectory's end to get within the goal tolerance.
        hover_height_m: height of the hand frame above an object's top before the descent (pre-grasp).
        grasp_gap_m: gap between the palm and the object's top at the end of the descent (the closing hand
            draws the object against the palm).
        carry_height_m: absolute height of the palm while carrying.
        release_wait_s: time after a release before the hand moves away.
        release_height_m: gap between the held fruit's bottom and the surface it is released onto.
        basket_drop_m: gap between the held fruit's bottom and a basket's rim when it is dropped in.
        press_depth_m: how far the fingertip goes below the button cap's top.
        collision_tolerance_m: allowed penetration between robot links in collision checks of planned configurations.
        clearance_m: distance planned configurations keep between the arms and fixtures that are not allowed
            (the driver's contact monitor stops any real touch).
    """

    velocity_scale: float = 0.9
    acceleration_scale: float = 1.0
    jerk_per_acceleration_hz: float = 10.0
    trajectory_sample_s: float = 0.05
    goal_tolerance_rad: float = 0.05
    goal_tolerance_m: float = 0.005
    goal_time_tolerance_s: float = 0.5
    hover_height_m: float = 0.08
    grasp_gap_m: float = 0.002
    carry_height_m: float = 0.95
    release_wait_s: float = 0.3
    release_height_m: float = 0.01
    basket_drop_m: float = 0.02
    press_depth_m: float = 0.012
    collision_tolerance_m: float = 0.005
    clearance_m: float = 0.005

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            _check_positive(f"motion.{f.name}", getattr(self, f.name))
        for name in _FRACTIONS:
            if getattr(self, name) > 1.0:
                raise SkillsConfigError(f"motion.{name}={getattr(self, name)!r}: expected a fraction in (0, 1]")

    def goal_tolerance_for(self, joint: str) -> float:
        """Goal tolerance of ``joint``: metres for the torso lift, radians for the others."""
        return self.goal_tolerance_m if joint == TORSO_JOINT else self.goal_tolerance_rad
