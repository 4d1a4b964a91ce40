"""Joint limits from a robot's URDF text (what ``robot_description`` carries), for drivers that only see the wire."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence

import numpy as np

from skills.driver import AccelerationDefaults, JointLimits
from skills.errors import DriverError


class UrdfError(DriverError):
    """The URDF does not parse or lacks a limit of a joint asked for."""


def urdf_joint_limits(urdf_text: str, names: Sequence[str],
                      acceleration: AccelerationDefaults | None = None) -> JointLimits:
    """Returns the ``<limit>`` of each of ``names`` (accelerations: ``acceleration`` by joint type).

    Raises:
        UrdfError: the text is not XML, or a joint is missing, not revolute/prismatic, or has no full limit.
    """
    defaults = acceleration or AccelerationDefaults()
    try:
        root = ET.fromstring(urdf_text)
    except ET.ParseError as error:
        raise UrdfError(f"robot_description is not a URDF: {error}") from error
    joints = {joint.get("name"): joint for joint in root.iter("joint")}
    rows: list[tuple[float, float, float, float, float]] = []
    for name in names:
        joint = joints.get(name)
        limit = None if joint is None else joint.find("limit")
        kind = None if joint is None else joint.get("type")
        if joint is None or limit is None or kind not in ("revolute", "prismatic"):
            raise UrdfError(f"robot_description: joint {name!r} is missing or has no revolute/prismatic <limit>")
        try:
            lower, upper, velocity, effort = (float(limit.get(key, "nan"))
                                              for key in ("lower", "upper", "velocity", "effort"))
        except ValueError as error:
            raise UrdfError(f"robot_description: joint {name!r} has a non-numeric limit: {error}") from error
        if not np.all(np.isfinite((lower, upper, velocity, effort))):
            raise UrdfError(f"robot_description: joint {name!r} lacks lower, upper, velocity or effort")
        accel = defaults.prismatic_m_s2 if kind == "prismatic" else defaults.revolute_rad_s2
        rows.append((lower, upper, velocity, effort, accel))
    table = np.array(rows, dtype=np.float64).reshape(len(rows), 5)
    return JointLimits(tuple(names), table[:, 0], table[:, 1], table[:, 2], table[:, 3], table[:, 4])
