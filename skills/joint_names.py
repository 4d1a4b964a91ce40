"""TIAGo++'s sides and the names of the joints that move its hands (no kinematics, so no Pinocchio import).

:mod:`skills.kinematics` builds its models from these names and re-exports them; modules that only need a name
(the motion config, the driver contract) import them from here.
"""

from __future__ import annotations

from typing import Final, Literal

Side = Literal["left", "right"]
SIDES: Final[tuple[Side, Side]] = ("left", "right")
TORSO_JOINT: Final[str] = "torso_lift_joint"


def arm_joint_names(side: Side) -> tuple[str, ...]:
    """Returns the seven arm joint names of ``side`` from shoulder to wrist."""
    return tuple(f"arm_{side}_{i}_joint" for i in range(1, 8))


def chain_joint_names(side: Side) -> tuple[str, ...]:
    """Returns the joints that move ``side``'s fingertip: the torso lift, then the seven arm joints."""
    return (TORSO_JOINT, *arm_joint_names(side))
