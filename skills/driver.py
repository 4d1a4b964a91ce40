"""The body seen by the skills: the :class:`RobotDriver` protocol and the data it reports.

Skills depend only on this protocol (never on pybullet). The PyBullet twin implements it in
``twin/pybullet_driver.py``; a real TIAGo++ driver implements the same methods (``docs/real-robot.md``).
Frame: the robot base frame, REP-103 (x forward, y left, z up).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Final, Literal, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

from skills.kinematics import Side

ObjectKind = Literal["fruit", "scale", "basket_accept", "basket_reject", "button"]
OBJECT_KINDS: Final[tuple[str, ...]] = ("fruit", "scale", "basket_accept", "basket_reject", "button")


@dataclass(frozen=True)
class Detection:
    """One perceived object.

    Attributes:
        name: stable identifier (``fruit_<i>``, ``scale``, ``basket_accept``, ``basket_reject``, ``button``).
        kind: object class.
        position_m: centre position in the robot base frame.
        orientation_xyzw: orientation quaternion (x, y, z, w).
        size_m: largest dimension.
        height_m: vertical extent (the top is ``position_m[2] + height_m / 2``).
    """

    name: str
    kind: ObjectKind
    position_m: npt.NDArray[np.float64]
    orientation_xyzw: npt.NDArray[np.float64]
    size_m: float
    height_m: float

    @property
    def top_z_m(self) -> float:
        """Height of the object's top."""
        return float(self.position_m[2] + self.height_m / 2.0)


@runtime_checkable
class RobotDriver(Protocol):
    """What the eight skills need from a body: joints, time, grasping, perception, button and speech."""

    def joint_limits(self, names: Sequence[str]) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Returns (lower, upper) position limits of the named joints."""
        ...

    def read_joints(self, names: Sequence[str]) -> npt.NDArray[np.float64]:
        """Returns the measured positions of the named joints (torso lift in m, arm joints in rad)."""
        ...

    def command_joints(self, names: Sequence[str], positions: npt.NDArray[np.float64]) -> None:
        """Sets position targets for the named joints; the controller tracks them while time advances."""
        ...

    def advance(self, duration_s: float) -> None:
        """Lets ``duration_s`` of robot time pass (the simulator steps; a real robot waits)."""
        ...

    def time_s(self) -> float:
        """Robot time since the driver started (simulated seconds in the twin)."""
        ...

    @property
    def control_period_s(self) -> float:
        """Period at which skills should send joint targets."""
        ...

    def attach(self, side: Side, object_name: str) -> bool:
        """Closes ``side``'s hand on ``object_name``; returns whether the grasp holds."""
        ...

    def release(self, side: Side) -> str | None:
        """Opens ``side``'s hand; returns the name of the object it let go, if any."""
        ...

    def held_object(self, side: Side) -> str | None:
        """Returns the name of the object ``side``'s hand holds, or None."""
        ...

    def detect(self) -> tuple[Detection, ...]:
        """Returns every object perception sees now (held fruit included, at its current pose)."""
        ...

    def button_light(self) -> bool:
        """Returns whether the button's light is on."""
        ...

    def scale_mass_kg(self) -> float:
        """Returns the mass the scale reads now."""
        ...

    def collision(self, names: Sequence[str], positions: npt.NDArray[np.float64],
                  allowed: Sequence[str] = ()) -> str:
        """Checks the robot at the given joint positions against the table, fixtures and itself.

        Args:
            names: joints to set (others keep their current positions).
            positions: the candidate positions.
            allowed: object names that may be touched (e.g. the button being pressed).

        Returns:
            "" when collision-free, else a short description of the first collision found.
        """
        ...

    def say(self, text: str) -> None:
        """Speaks (or prints) ``text`` to the people around the robot."""
        ...
