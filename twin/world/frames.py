"""The one place where the twin's REP-103 frame (x forward, y left) meets the percept's SIM convention.

SIM polar coordinates use x lateral, y forward and ``angle = atan(x / y)`` with positive = the robot's RIGHT;
REP-103 has +y = left. So the SIM lateral coordinate is ``-y`` and the forward coordinate is ``x``.
"""

from __future__ import annotations

import math


def polar_from_xy(x_m: float, y_m: float) -> tuple[float, float]:
    """Returns (distance, angle) of a SIM table point with x lateral and y forward (angle = atan(x / y))."""
    return math.hypot(x_m, y_m), math.atan(x_m / y_m)


def sim_polar(x_m: float, y_m: float) -> tuple[float, float]:
    """Returns (distance, SIM angle) of the REP-103 table point (x forward, y left)."""
    return polar_from_xy(-y_m, x_m)


def rep_xy(distance_m: float, angle_rad: float) -> tuple[float, float]:
    """Inverse of :func:`sim_polar`: the REP-103 planar point at SIM ``distance_m`` and ``angle_rad``."""
    return distance_m * math.cos(angle_rad), -distance_m * math.sin(angle_rad)
