"""Simulated joint trajectory controllers (ros2_control ``JointTrajectoryController`` semantics) for ``emdb serve``.

A controller holds at most one trajectory. A new one replaces the old (from the robot's current reference); an
empty one stops the controller and holds the measured positions. Between the start and the first point and
between points the reference is interpolated (cubic Hermite when both ends give velocities, else linear); after
the last point it holds the last positions. The server samples the reference one control period ahead (the
position servo is told where to be at the next control tick), as the in-process skills commanded targets.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Final

import numpy as np
import numpy.typing as npt

from skills.driver import TrajectoryPoint

Array = npt.NDArray[np.float64]

#: Times closer than this to a waypoint's time sample the waypoint itself (stamps travel rounded to nanoseconds).
SNAP_S: Final[float] = 1e-6


@dataclass
class ActiveTrajectory:
    """A trajectory being followed.

    Attributes:
        start_s: robot time of ``time_from_start_s = 0``.
        start_q: reference positions at ``start_s``.
        points: the waypoints, in the controller's joint order.
    """

    start_s: float
    start_q: Array
    points: list[TrajectoryPoint]

    @property
    def end_s(self) -> float:
        """Robot time of the last point."""
        return self.start_s + self.points[-1].time_from_start_s

    def sample(self, time_s: float) -> Array:
        """Reference positions at robot time ``time_s`` (within :data:`SNAP_S` of a point: that point exactly)."""
        t = time_s - self.start_s
        previous_t, previous_q, previous_v = 0.0, self.start_q, np.zeros_like(self.start_q)
        if t <= SNAP_S:
            return self.start_q.copy()
        for point in self.points:
            if abs(t - point.time_from_start_s) <= SNAP_S:
                return point.positions.copy()
            if t < point.time_from_start_s:
                span = point.time_from_start_s - previous_t
                if span <= 0:
                    return point.positions.copy()
                s = (t - previous_t) / span
                if point.velocities is None:
                    return np.asarray(previous_q + (point.positions - previous_q) * s, dtype=np.float64)
                return _hermite(previous_q, previous_v * span, point.positions, point.velocities * span, s)
            previous_t, previous_q = point.time_from_start_s, point.positions
            previous_v = point.velocities if point.velocities is not None else np.zeros_like(previous_q)
        return self.points[-1].positions.copy()


def _hermite(q0: Array, m0: Array, q1: Array, m1: Array, s: float) -> Array:
    h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
    return np.asarray(h00 * q0 + h10 * m0 + h01 * q1 + h11 * m1, dtype=np.float64)


class SimulatedController:
    """One joint trajectory controller over some joints.

    Args:
        name: controller name (``arm_left_controller`` ...).
        joints: its joints.
        initial_q: reference positions to hold at start.
    """

    def __init__(self, name: str, joints: Sequence[str], initial_q: Array) -> None:
        self.name = name
        self.joints = tuple(joints)
        self.reference = np.array(initial_q, dtype=np.float64)
        self.active: ActiveTrajectory | None = None

    def accept(self, names: Sequence[str], points: list[TrajectoryPoint], start_s: float, now_s: float) -> str:
        """Takes a new trajectory (empty: stop and hold); returns "" or why it was rejected (nothing changes then).

        Joints of the controller not named hold their reference; ``start_s`` 0 means now.
        """
        if not points:
            self.active = None
            return ""
        unknown = [n for n in names if n not in self.joints]
        if unknown or len(set(names)) != len(names):
            return f"{self.name}: joints {list(names)} are not distinct joints of {list(self.joints)}"
        if any(p.positions.shape != (len(names),) for p in points):
            return f"{self.name}: a point has not {len(names)} positions"
        index = [self.joints.index(n) for n in names]

        def full(values: Array | None, base: Array | None) -> Array | None:
            if values is None:
                return None
            out = (base if base is not None else np.zeros(len(self.joints))).copy()
            out[index] = values
            return out

        start = start_s if start_s > 0 else now_s
        ordered = [TrajectoryPoint(p.time_from_start_s, full(p.positions, self.reference),  # type: ignore[arg-type]
                                   full(p.velocities, None), None) for p in points]
        self.active = ActiveTrajectory(start, self.reference.copy(), ordered)
        return ""

    def hold(self, positions: Array) -> None:
        """Stops and holds ``positions`` (after a teleport of the scene operator)."""
        self.active = None
        self.reference = np.array(positions, dtype=np.float64)

    def update(self, target_time_s: float) -> Array:
        """Advances the reference to ``target_time_s`` and returns it; a finished trajectory is dropped."""
        if self.active is not None:
            self.reference = self.active.sample(target_time_s)
            if target_time_s >= self.active.end_s - SNAP_S:
                self.active = None
        return self.reference
