"""Table geometry rules shared by skills and worlds (REP-103 base frame: +y is the robot's left)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from skills.driver import Detection
from skills.kinematics import Side


def side_of(y_m: float) -> Side:
    """Returns the arm whose side a point is on: right for y < 0, left otherwise (the SIM's angle > 0 = right)."""
    return "right" if y_m < 0.0 else "left"


def other_side(side: Side) -> Side:
    """Returns the other arm."""
    return "right" if side == "left" else "left"


def closest_fruit(detections: Sequence[Detection]) -> Detection | None:
    """The fruit with the smallest planar distance from the robot base; ties go to the first detected."""
    fruits = [d for d in detections if d.kind == "fruit"]
    if not fruits:
        return None
    return fruits[int(np.argmin([float(np.hypot(d.position_m[0], d.position_m[1])) for d in fruits]))]


def find(detections: Sequence[Detection], name: str) -> Detection | None:
    """The detection called ``name``, or None."""
    return next((d for d in detections if d.name == name), None)
