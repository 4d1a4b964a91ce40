"""The Hey5 hand's grasp region and the attach rule every driver applies (one rule, used by all drivers).

A power grasp holds a fruit against the palm: the palm grasp point (``palm`` frame of :mod:`skills.kinematics`)
lies on the fruit's surface and the fruit's centre lies on the palm normal in front of it. A driver's
:meth:`~skills.driver.RobotDriver.attach` refuses unless :func:`grasp_distance_m` (the distance between the
object's centre and that held position) is within its tolerance, and on attach pulls the object onto the held
position (the closing hand draws it against the palm).

Object shapes are modelled from a detection: height == size is a sphere of that diameter, otherwise an upright
(in the object's own frame) cylinder of diameter ``size_m`` and length ``height_m``.
"""

from __future__ import annotations

import math
from typing import Final

import numpy as np

from skills.driver import Array, Detection

#: Relative difference below which a detection's height equals its size (a sphere).
SPHERE_RATIO_TOLERANCE: Final[float] = 1e-6


def _rotation(quaternion_xyzw: Array) -> Array:
    x, y, z, w = (float(v) for v in quaternion_xyzw)
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def is_sphere(detection: Detection) -> bool:
    """True when the detection's height equals its size (a sphere)."""
    return abs(detection.height_m - detection.size_m) <= SPHERE_RATIO_TOLERANCE * detection.size_m


def held_centre_m(palm_position_m: Array, palm_normal: Array, detection: Detection) -> Array:
    """Where the object's centre sits in a power grasp: its surface on the palm point, its centre on the normal.

    The extent along the normal is :func:`extent_along_m`.
    """
    normal = np.asarray(palm_normal, dtype=np.float64)
    return np.asarray(palm_position_m, dtype=np.float64) + normal * extent_along_m(detection, normal)


def extent_along_m(detection: Detection, normal: Array) -> float:
    """How far the object's surface lies from its centre along the palm normal in a power grasp.

    The radius, or for a cylinder whose axis is (within 45 degrees) along the normal, half its length.
    """
    if not is_sphere(detection):
        axis = _rotation(detection.orientation_xyzw)[:, 2]
        if abs(float(np.dot(axis, np.asarray(normal, dtype=np.float64)))) > math.sqrt(0.5):
            return detection.height_m / 2.0
    return detection.size_m / 2.0


def grasp_palm_position_m(detection: Detection, palm_normal: Array, gap_m: float = 0.0) -> Array:
    """Where the palm grasp point goes to hold ``detection`` with the palm normal ``palm_normal``: the inverse of
    :func:`held_centre_m`, backed off ``gap_m`` along the normal (the closing hand draws the object in)."""
    normal = np.asarray(palm_normal, dtype=np.float64)
    return np.asarray(detection.position_m, dtype=np.float64) - normal * (extent_along_m(detection, normal) + gap_m)


def grasp_distance_m(palm_position_m: Array, palm_normal: Array, detection: Detection) -> float:
    """How far the object is from where a power grasp holds it: the distance of its centre from
    :func:`held_centre_m` (0 when it touches the palm point, centred in front of the palm).

    Args:
        palm_position_m: the palm grasp point (same frame as the detection).
        palm_normal: unit normal out of the palm.
        detection: the object.
    """
    return float(np.linalg.norm(detection.position_m - held_centre_m(palm_position_m, palm_normal, detection)))
