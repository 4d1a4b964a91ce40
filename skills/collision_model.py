"""Collision checks on the mind's side: the robot's collision shapes from ``robot_description`` and a scene model.

For a robot that offers no collision-check service (a stock TIAGo++): Pinocchio builds the robot's collision
geometry from the URDF text (meshes as their convex hulls, as a physics engine's collision shapes are), coal
measures signed distances, and the scene model is the lab's furniture (each fixture's URDF and pose, as the lab
describes its setup) plus the detected fruit (spheres or upright cylinders of their detected size). The rule is
the twin's (``twin/sim/collision.py``): the moving arms' links from ``arm_<side>_3`` on keep
``MotionConfig.clearance_m`` from every obstacle not allowed, their links from ``arm_<side>_5`` on must not
penetrate the body (base and torso) by more than ``MotionConfig.collision_tolerance_m``, nor the two arms each
other. Links are as a physics engine that merges fixed joints sees them: a link carries the shapes of the fixed
links below it (the wrist and the hand belong to ``arm_<side>_7``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Final

import coal
import numpy as np
import pinocchio as pin

from skills.driver import Detection
from skills.hand import is_sphere
from skills.kinematics import SIDES, TORSO_JOINT, Side, example_robot_data_root

#: Arm links (by joint number) checked against obstacles and the other arm; from ``BODY_CHECK_FROM`` on also vs
#: the body (the twin's rule).
CHECKED_ARM_LINKS: Final[tuple[int, ...]] = (3, 4, 5, 6, 7)
BODY_CHECK_FROM: Final[int] = 5
#: Joints whose (merged) links are the robot's body.
BODY_JOINTS: Final[tuple[str, ...]] = ("universe", "torso_lift_joint")
#: A joint that changes less than this (m or rad) in a collision check does not move its arm.
MOVED_BY: Final[float] = 1e-4
#: Extra distance (m) two bounding spheres must be apart, beyond the query's threshold, before a pair is skipped.
SPHERE_SAFETY_M: Final[float] = 1e-3


@dataclass(frozen=True)
class SceneObject:
    """An obstacle of the scene model: a name, its collision shapes in its own frame, and its pose.

    Attributes:
        name: what a collision report calls it (and what ``allowed`` names).
        shapes: (coal geometry, 4x4 placement in the object's frame) pairs.
        pose: 4x4 pose of the object's frame in ``base_footprint``.
    """

    name: str
    shapes: tuple[tuple[Any, np.ndarray], ...]
    pose: np.ndarray


def moving_arms(names: Sequence[str], positions: Sequence[float] | np.ndarray,
                measured: Sequence[float] | np.ndarray) -> tuple[Side, ...]:
    """The arms a candidate configuration moves (both when the torso moves: it carries them)."""
    changed = {n for n, value, now in zip(names, positions, measured, strict=True)
               if abs(float(value) - float(now)) > MOVED_BY}
    if TORSO_JOINT in changed:
        return SIDES
    return tuple(side for side in SIDES if any(n.startswith(f"arm_{side}_") for n in changed))


def _convex(geometry: Any) -> Any:
    """A mesh's convex hull (signed distances, as a physics engine's collision hull); primitives unchanged."""
    if isinstance(geometry, coal.BVHModelBase):
        geometry.buildConvexRepresentation(False)
        return geometry.convex
    return geometry


def _homogeneous(placement: pin.SE3) -> np.ndarray:
    return np.asarray(placement.homogeneous, dtype=np.float64)


def urdf_object(name: str, urdf_text: str, pose: np.ndarray, package_dirs: Sequence[str] = ()) -> SceneObject:
    """A scene object from a fixture's URDF text (its collision shapes at the root's zero pose) placed at ``pose``."""
    model = pin.buildModelFromXML(urdf_text)
    geometry = pin.buildGeomFromUrdfString(model, urdf_text, pin.COLLISION, package_dirs=list(package_dirs))
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    pin.updateFramePlacements(model, data)
    shapes = []
    for item in geometry.geometryObjects:
        frame = _homogeneous(data.oMf[item.parentFrame]) if item.parentFrame < len(data.oMf) else np.eye(4)
        shapes.append((_convex(item.geometry), frame @ _homogeneous(item.placement)))
    return SceneObject(name, tuple(shapes), np.asarray(pose, dtype=np.float64))


def detected_fruit(detection: Detection) -> SceneObject:
    """A fruit of the scene model: a sphere, or an upright cylinder, of its detected size at its detected pose."""
    radius = detection.size_m / 2
    shape = coal.Sphere(radius) if is_sphere(detection) else coal.Cylinder(radius, detection.height_m)
    pose = np.eye(4)
    pose[:3, :3] = pin.Quaternion(np.asarray(detection.orientation_xyzw, dtype=np.float64)).matrix()
    pose[:3, 3] = detection.position_m
    return SceneObject(detection.name, ((shape, np.eye(4)),), pose)


@dataclass(frozen=True)
class Group:
    """Shapes placed in ``base_footprint``: coal shapes, their transforms, bounding-sphere centres and radii."""

    shapes: list[Any]
    poses: list[Any]
    centres: np.ndarray
    radii: np.ndarray


_BOUNDS: dict[int, tuple[Any, tuple[np.ndarray, float]]] = {}


def _bounding(shape: Any) -> tuple[np.ndarray, float]:
    """A shape's bounding sphere in its own frame (computed once per shape)."""
    cached = _BOUNDS.get(id(shape))
    if cached is None or cached[0] is not shape:
        shape.computeLocalAABB()
        cached = (shape, (np.array(shape.aabb_center, dtype=np.float64), float(shape.aabb_radius)))
        _BOUNDS[id(shape)] = cached
    return cached[1]


def _group(shapes: Sequence[tuple[Any, tuple[np.ndarray, float], np.ndarray]]) -> Group:
    """Places (shape, its local bounding sphere, 4x4 placement) triples."""
    poses, centres, radii = [], [], []
    for _, (centre, radius), matrix in shapes:
        poses.append(coal.Transform3s(np.ascontiguousarray(matrix[:3, :3]), np.ascontiguousarray(matrix[:3, 3])))
        centres.append(matrix[:3, :3] @ centre + matrix[:3, 3])
        radii.append(radius)
    return Group([shape for shape, _, _ in shapes], poses, np.array(centres).reshape(-1, 3), np.array(radii))


class CollisionModel:
    """The robot's collision shapes (from its URDF text) and the rule of a planning check.

    Args:
        urdf_text: ``robot_description``.
        package_dirs: folders that hold the ``package://`` meshes.
        tolerance_m: allowed penetration between robot links.
        clearance_m: distance the moving arms keep from obstacles that are not allowed.
    """

    def __init__(self, urdf_text: str, package_dirs: Sequence[str], tolerance_m: float, clearance_m: float) -> None:
        self.model = pin.buildModelFromXML(urdf_text)
        self.data = self.model.createData()
        geometry = pin.buildGeomFromUrdfString(self.model, urdf_text, pin.COLLISION, package_dirs=list(package_dirs))
        self.tolerance_m = tolerance_m
        self.clearance_m = clearance_m
        self._parts: dict[str, list[tuple[Any, tuple[np.ndarray, float], int, np.ndarray]]] = {}
        for item in geometry.geometryObjects:
            joint = str(self.model.names[item.parentJoint])
            shape = _convex(item.geometry)
            self._parts.setdefault(joint, []).append((shape, _bounding(shape), item.parentJoint,
                                                      _homogeneous(item.placement)))
        self._request = coal.DistanceRequest()

    def _placed(self, joint: str) -> Group:
        return _group([(shape, bounds, _homogeneous(self.data.oMi[index]) @ placement)
                       for shape, bounds, index, placement in self._parts.get(joint, [])])

    def _closer_than(self, a: Group, b: Group, threshold_m: float) -> bool:
        """True when some shape of ``a`` is closer than ``threshold_m`` (signed) to one of ``b``; pairs whose
        bounding spheres are farther apart than that are not measured (the same answer, faster)."""
        if not a.shapes or not b.shapes:
            return False
        gap = np.linalg.norm(a.centres[:, None, :] - b.centres[None, :, :], axis=2) - a.radii[:, None] - b.radii[None]
        for i, j in zip(*np.nonzero(gap < threshold_m + SPHERE_SAFETY_M), strict=True):
            if coal.distance(a.shapes[i], a.poses[i], b.shapes[j], b.poses[j], self._request,
                             coal.DistanceResult()) < threshold_m:
                return True
        return False

    def first_collision(self, positions: Mapping[str, float], moving: Sequence[Side], scene: Sequence[SceneObject],
                        allowed: Sequence[str] = ()) -> str:
        """Describes the first collision of the robot at ``positions`` (others at 0), or returns "".

        Args:
            positions: joint positions by name (the measured ones with the candidate's on top).
            moving: arms whose links are checked against the obstacles and the body.
            scene: the obstacles.
            allowed: obstacle names that may be touched.
        """
        q = pin.neutral(self.model)
        for name, value in positions.items():
            if self.model.existJointName(name):
                q[self.model.joints[self.model.getJointId(name)].idx_q] = float(value)
        pin.forwardKinematics(self.model, self.data, q)
        links = {side: {i: self._placed(f"arm_{side}_{i}_joint") for i in CHECKED_ARM_LINKS} for side in SIDES}
        obstacles = [(item.name, _group([(shape, _bounding(shape), item.pose @ placement)
                                         for shape, placement in item.shapes]))
                     for item in scene if item.name not in allowed]
        body = [self._placed(joint) for joint in BODY_JOINTS]
        for side in moving:
            for number, parts in links[side].items():
                for name, shapes in obstacles:
                    if self._closer_than(parts, shapes, self.clearance_m):
                        return f"arm_{side} link {number} comes within {self.clearance_m * 1000:.0f} mm of the {name}"
                if number < BODY_CHECK_FROM:
                    continue
                if any(self._closer_than(parts, piece, -self.tolerance_m) for piece in body):
                    return f"arm_{side} link {number} hits the robot body"
        for left_number, left in links["left"].items():
            for right_number, right in links["right"].items():
                if self._closer_than(left, right, -self.tolerance_m):
                    return f"the arms hit each other (arm_left link {left_number}, arm_right link {right_number})"
        return ""


def default_mesh_dirs() -> tuple[str, ...]:
    """Where ``robot_description``'s ``package://`` meshes are found by default: example-robot-data's share."""
    return (str(example_robot_data_root().parent),)


def pose_matrix(position: Sequence[float], orientation_xyzw: Sequence[float]) -> np.ndarray:
    """The 4x4 pose of a position and a quaternion (x, y, z, w)."""
    pose = np.eye(4)
    pose[:3, :3] = pin.Quaternion(np.asarray(orientation_xyzw, dtype=np.float64)).matrix()
    pose[:3, 3] = np.asarray(position, dtype=np.float64)
    return pose
