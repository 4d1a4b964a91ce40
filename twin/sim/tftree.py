"""The kinematic tree of a URDF as ``robot_state_publisher`` publishes it: one transform per joint, parent -> child.

Fixed joints give constant transforms (``/tf_static``); revolute, continuous and prismatic joints give
``origin * motion(q)`` (``/tf``). Pure numpy on the URDF text, so the recorder, the head camera and the replay all
use the same tree (and the same rule) the robot's URDF defines.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Final

import numpy as np
import numpy.typing as npt

from twin.errors import TwinError

MOVING_TYPES: Final[frozenset[str]] = frozenset({"revolute", "continuous", "prismatic"})
Matrix = npt.NDArray[np.float64]
#: A 3- or 4-vector as an array or a tuple of floats.
Vector = Matrix | tuple[float, ...]


class UrdfTreeError(TwinError):
    """A URDF has no single root, or a joint names a link or type the tree cannot use."""


def rpy_matrix(roll: float, pitch: float, yaw: float) -> Matrix:
    """Returns the 3x3 rotation of URDF ``rpy`` (fixed axes x, y, z: ``Rz(yaw) Ry(pitch) Rx(roll)``)."""
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def axis_angle_matrix(axis: Matrix, angle_rad: float) -> Matrix:
    """Returns the 3x3 rotation by ``angle_rad`` about the unit vector ``axis`` (Rodrigues)."""
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    rotation: Matrix = np.eye(3) + np.sin(angle_rad) * k + (1.0 - np.cos(angle_rad)) * (k @ k)
    return rotation


def homogeneous(rotation: Matrix, translation: npt.ArrayLike) -> Matrix:
    """Returns the 4x4 transform of a 3x3 rotation and a translation."""
    out = np.eye(4)
    out[:3, :3] = rotation
    out[:3, 3] = np.asarray(translation, dtype=np.float64)
    return out


def quat_xyzw(rotation: Matrix) -> Matrix:
    """Returns the unit quaternion (x, y, z, w, with w >= 0) of a 3x3 rotation."""
    m = rotation
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0.0:
        s = 2.0 * np.sqrt(trace + 1.0)
        q = np.array([(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s])
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = np.array([0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s])
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = np.array([(m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s])
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = np.array([(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s])
    unit: Matrix = q / np.linalg.norm(q)
    return unit if unit[3] >= 0.0 else -unit


def quat_matrix(quat: npt.ArrayLike) -> Matrix:
    """Returns the 3x3 rotation of a quaternion (x, y, z, w)."""
    x, y, z, w = np.asarray(quat, dtype=np.float64) / np.linalg.norm(np.asarray(quat, dtype=np.float64))
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def pose_matrix(position: npt.ArrayLike, quat: npt.ArrayLike) -> Matrix:
    """Returns the 4x4 transform of a position and a quaternion (x, y, z, w)."""
    return homogeneous(quat_matrix(quat), position)


def _quat_multiply(a: tuple[float, float, float, float],
                   b: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
    """Returns the Hamilton product ``a * b`` of quaternions (x, y, z, w), with w >= 0."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    x, y = aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx
    z, w = aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz
    return (x, y, z, w) if w >= 0.0 else (-x, -y, -z, -w)


def _floats(text: str | None, default: tuple[float, float, float]) -> tuple[float, float, float]:
    if not text:
        return default
    values = [float(v) for v in text.split()]
    if len(values) != 3:
        raise UrdfTreeError(f"expected three numbers, got {text!r}")
    return values[0], values[1], values[2]


def origin_matrix(element: ET.Element | None) -> Matrix:
    """Returns the 4x4 transform of a URDF ``<origin xyz rpy>`` element (identity when absent)."""
    if element is None:
        return np.eye(4)
    return homogeneous(rpy_matrix(*_floats(element.get("rpy"), (0.0, 0.0, 0.0))),
                       _floats(element.get("xyz"), (0.0, 0.0, 0.0)))


@dataclass(frozen=True)
class TreeJoint:
    """One URDF joint: its type, the links it connects, its origin and its axis."""

    name: str
    kind: str
    parent: str
    child: str
    origin: Matrix
    axis: Matrix

    def transform(self, position: float = 0.0) -> Matrix:
        """Returns parent -> child at joint ``position`` (rad or m; ignored for fixed joints)."""
        if self.kind in {"revolute", "continuous"}:
            return self.origin @ homogeneous(axis_angle_matrix(self.axis, position), (0.0, 0.0, 0.0))
        if self.kind == "prismatic":
            return self.origin @ homogeneous(np.eye(3), self.axis * position)
        return self.origin


@dataclass(frozen=True)
class Transform:
    """A parent -> child transform as ``/tf`` carries it (translation m, rotation quaternion x, y, z, w)."""

    parent: str
    child: str
    translation: Vector
    rotation_xyzw: Vector


def as_transform(parent: str, child: str, matrix: Matrix) -> Transform:
    """Returns the :class:`Transform` of a 4x4 matrix."""
    return Transform(parent, child, np.array(matrix[:3, 3]), quat_xyzw(matrix[:3, :3]))


@dataclass(frozen=True)
class TfTree:
    """A URDF's joints split into moving and fixed, with its root link.

    Attributes:
        root: the link no joint has as child (``base_footprint`` on TIAGo++).
        joints: every joint in file order.
    """

    root: str
    joints: tuple[TreeJoint, ...]

    @classmethod
    def from_urdf(cls, text: str) -> TfTree:
        """Parses the joints of URDF ``text``.

        Raises:
            UrdfTreeError: the XML does not parse, a joint lacks parent or child, a type is unknown, or the links
                do not form one tree.
        """
        try:
            robot = ET.fromstring(text)
        except ET.ParseError as err:
            raise UrdfTreeError(f"URDF does not parse: {err}") from err
        joints = []
        for element in robot.findall("joint"):
            name, kind = element.get("name", ""), element.get("type", "")
            parent, child = element.find("parent"), element.find("child")
            if parent is None or child is None:
                raise UrdfTreeError(f"joint {name!r}: needs <parent> and <child>")
            if kind not in MOVING_TYPES | {"fixed"}:
                raise UrdfTreeError(f"joint {name!r}: type {kind!r} not supported; allowed fixed, "
                                    f"{', '.join(sorted(MOVING_TYPES))}")
            axis_element = element.find("axis")
            axis = np.array(_floats(None if axis_element is None else axis_element.get("xyz"), (1.0, 0.0, 0.0)))
            norm = float(np.linalg.norm(axis))
            if norm == 0.0 and kind != "fixed":
                raise UrdfTreeError(f"joint {name!r}: axis {axis.tolist()} has zero length")
            joints.append(TreeJoint(name, kind, parent.get("link", ""), child.get("link", ""),
                                    origin_matrix(element.find("origin")), axis / norm if norm else axis))
        links = [link.get("name", "") for link in robot.findall("link")]
        children = {j.child for j in joints}
        roots = [link for link in links if link not in children]
        if len(roots) != 1:
            raise UrdfTreeError(f"URDF must have exactly one root link, found {roots}")
        return cls(roots[0], tuple(joints))

    @property
    def moving(self) -> tuple[TreeJoint, ...]:
        """Revolute, continuous and prismatic joints (published on ``/tf``)."""
        return tuple(j for j in self.joints if j.kind in MOVING_TYPES)

    @property
    def fixed(self) -> tuple[TreeJoint, ...]:
        """Fixed joints (published once on ``/tf_static``)."""
        return tuple(j for j in self.joints if j.kind == "fixed")

    def static_transforms(self) -> list[Transform]:
        """Returns parent -> child of every fixed joint."""
        return [as_transform(j.parent, j.child, j.origin) for j in self.fixed]

    def moving_transforms(self, positions: Mapping[str, float]) -> list[Transform]:
        """Returns parent -> child of every moving joint named in ``positions`` (others are skipped, as
        ``robot_state_publisher`` skips joints it has no state for).

        Same result as ``as_transform(j.parent, j.child, j.transform(q))``, computed with quaternions (about 20x
        faster, since it runs on every recorded frame).
        """
        out = []
        for joint, origin_t, origin_r, origin_q, axis in self._moving_parts:
            if joint.name not in positions:
                continue
            q = positions[joint.name]
            if joint.kind == "prismatic":
                translation: Vector = origin_t + origin_r @ (joint.axis * q)
                rotation: Vector = origin_q
            else:
                sin_half = math.sin(0.5 * q)
                rotation = _quat_multiply(origin_q, (axis[0] * sin_half, axis[1] * sin_half, axis[2] * sin_half,
                                                     math.cos(0.5 * q)))
                translation = origin_t
            out.append(Transform(joint.parent, joint.child, translation, rotation))
        return out

    @cached_property
    def _moving_parts(self) -> list[tuple[TreeJoint, tuple[float, float, float], Matrix,
                                          tuple[float, float, float, float], tuple[float, float, float]]]:
        """Each moving joint with its origin's translation, rotation and quaternion and its axis (computed once)."""
        parts = []
        for j in self.moving:
            tx, ty, tz = (float(v) for v in j.origin[:3, 3])
            qx, qy, qz, qw = (float(v) for v in quat_xyzw(j.origin[:3, :3]))
            ax, ay, az = (float(v) for v in j.axis)
            parts.append((j, (tx, ty, tz), j.origin[:3, :3].copy(), (qx, qy, qz, qw), (ax, ay, az)))
        return parts

    def link_poses(self, positions: Mapping[str, float], root_pose: Matrix | None = None) -> dict[str, Matrix]:
        """Returns every link's 4x4 pose in the root's parent frame (moving joints absent from ``positions`` at 0).

        Args:
            positions: joint positions by name.
            root_pose: pose of the root link (identity when None).
        """
        poses = {self.root: np.eye(4) if root_pose is None else root_pose}
        pending = list(self.joints)
        while pending:
            ready = [j for j in pending if j.parent in poses]
            if not ready:
                raise UrdfTreeError(f"links unreachable from {self.root!r}: {sorted(j.child for j in pending)}")
            for joint in ready:
                poses[joint.child] = poses[joint.parent] @ joint.transform(positions.get(joint.name, 0.0))
                pending.remove(joint)
        return poses


def named_positions(names: Sequence[str], positions: npt.ArrayLike) -> dict[str, float]:
    """Returns ``{name: position}`` of parallel joint names and positions."""
    return {name: float(value) for name, value in zip(names, np.asarray(positions, dtype=np.float64), strict=True)}
