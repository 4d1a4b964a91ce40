"""Settings of the skills: how arms move and when a grasp or a placement counts (``sim-stack.md`` section 3)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from skills.errors import SkillsConfigError


def _check_positive(name: str, value: object) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise SkillsConfigError(f"{name}={value!r}: expected a finite number > 0")


@dataclass(frozen=True)
class MotionConfig:
    """How skills move the arms (``sim-stack.md`` section 3 recipe).

    Attributes:
        joint_speed_rad_s: peak-ish joint speed used to time a minimum-jerk move.
        torso_speed_m_s: torso lift speed used to time a move.
        min_move_s: shortest move duration.
        settle_s: extra time after a move, holding the final target.
        control_rate_hz: rate at which skills send joint targets.
        hover_height_m: fingertip height above an object's top before the descent (pre-grasp).
        grasp_gap_m: fingertip gap above the object top at the grasp.
        attach_distance_m: the fingertip must be within this distance of the object top to attach.
        carry_height_m: absolute fingertip height while carrying.
        release_wait_s: time after a release before the hand moves away.
        release_height_m: gap between the held fruit's bottom and the surface it is released onto.
        press_depth_m: how far the fingertip goes below the button cap's top.
        collision_tolerance_m: allowed penetration in collision checks of IK solutions.
    """

    joint_speed_rad_s: float = 1.6
    torso_speed_m_s: float = 0.15
    min_move_s: float = 0.35
    settle_s: float = 0.08
    control_rate_hz: float = 60.0
    hover_height_m: float = 0.08
    grasp_gap_m: float = 0.005
    attach_distance_m: float = 0.03
    carry_height_m: float = 0.95
    release_wait_s: float = 0.3
    release_height_m: float = 0.01
    press_depth_m: float = 0.012
    collision_tolerance_m: float = 0.005

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            _check_positive(f"motion.{f.name}", getattr(self, f.name))
