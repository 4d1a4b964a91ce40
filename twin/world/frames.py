"""The one place where the twin's REP-103 frame (x forward, y left) meets the percept's SIM convention.

SIM polar coordinates use x lateral, y forward and ``angle = atan(x / y)`` with positive = the robot's RIGHT;
REP-103 has +y = left. So the SIM lateral coordinate is ``-y`` and the forward coordinate is ``x``.
"""

from __future__ import annotations

from twin.world.discrete import polar_from_xy


def sim_polar(x_m: float, y_m: float) -> tuple[float, float]:
    """Returns (distance, SIM angle) of the REP-103 table point (x forward, y left)."""
    return polar_from_xy(-y_m, x_m)

