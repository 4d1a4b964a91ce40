"""A kinematic fake of TIAGo++: the driver contract v2 with no physics (Pinocchio forward kinematics + bookkeeping).

Joints track trajectories perfectly (positions from :func:`skills.trajectory.interpolate`, stepped at
``step_s``); the scene is boxes (table, scale plate, baskets, button) and fruits as spheres or upright cylinders.
Contacts are tested on sample points of each arm (link origins and the hand frames): a point inside a fixture
box that is not allowed stops the robot (``collision``). A held fruit follows its palm; a released one drops onto
the surface below it. The scale weighs free fruits resting on its plate; the button light toggles when a fingertip
presses the cap more than 5 mm. Use :func:`factory` (``skills.fake_driver:factory``) for the conformance suite.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Final

import numpy as np
import pinocchio as pin

from skills.base import SkillContext
from skills.config import MotionConfig
from skills.driver import (
    ATTACH_TOLERANCE_M,
    BASE_FRAME,
    AccelerationDefaults,
    Array,
    Detection,
    DriverContextMixin,
    FeedbackCallback,
    GraspResult,
    JointLimits,
    JointState,
    JointTrajectory,
    ObjectKind,
    ScaleReading,
    TrajectoryResult,
    TrajectoryStatus,
    check_limits,
    known_joints,
)
from skills.errors import DriverDisconnected, LimitViolation
from skills.hand import grasp_distance_m, held_centre_m
from skills.kinematics import SIDES, TORSO_JOINT, RobotKinematics, Side, chain_joint_names, raw_robot_urdf
from skills.motion import ready_configuration
from skills.operator import DriverUnderTest, FruitRequest

LOG = logging.getLogger("emdb.speech")
HEAD_JOINTS: Final[tuple[str, ...]] = ("head_1_joint", "head_2_joint")
BUTTON_PRESS_M: Final[float] = 0.005
#: A fruit whose bottom is within this of a surface rests on it.
RESTING_M: Final[float] = 0.005


@dataclass(frozen=True)
class Box:
    """An axis-aligned box: centre and full size (m)."""

    centre_m: tuple[float, float, float]
    size_m: tuple[float, float, float]

    def contains(self, point: Array, margin_m: float = 0.0) -> bool:
        """True when ``point`` lies inside the box grown by ``margin_m``."""
        return bool(np.all(np.abs(point - np.array(self.centre_m)) <= np.array(self.size_m) / 2 + margin_m))

    @property
    def top_z_m(self) -> float:
        """Height of the top face."""
        return self.centre_m[2] + self.size_m[2] / 2


@dataclass(frozen=True)
class FakeScene:
    """The fixtures of the fake (the twin's default layout, REP-103 base frame).

    Attributes:
        table: the table top slab.
        fixtures: name -> box of the scale plate, the baskets (as solid boxes up to their rim) and the button.
        scale_active_kg: the scale is active from this mass on.
    """

    table: Box = Box((0.75, 0.0, 0.375), (0.8, 1.6, 0.75))  # solid down to the floor: nothing reaches under it
    fixtures: dict[str, Box] = field(default_factory=lambda: {
        "scale": Box((0.49, -0.26, 0.765), (0.18, 0.18, 0.03)),
        "basket_accept": Box((0.22, 0.56, 0.79), (0.24, 0.24, 0.08)),
        "basket_reject": Box((0.22, -0.56, 0.79), (0.24, 0.24, 0.08)),
        "button": Box((0.53, 0.0, 0.775), (0.05, 0.05, 0.05)),
    })
    scale_active_kg: float = 0.003


@dataclass
class FakeObject:
    """A fruit in the fake scene."""

    name: str
    request: FruitRequest
    position_m: Array
    held_by: Side | None = None
    offset_in_palm: Array | None = None
    floating: bool = False

    @property
    def height_m(self) -> float:
        """Vertical extent."""
        return self.request.size_m if self.request.shape == "sphere" else self.request.size_m * 0.8


class KinematicDriver(DriverContextMixin):
    """The kinematic fake (see the module docstring); starts disconnected.

    Args:
        kinematics: the robot's Pinocchio models (default: from the installed TIAGo++ URDF).
        scene: fixture layout.
        step_s: time step of trajectory execution and of ``advance``.
    """

    def __init__(self, kinematics: RobotKinematics | None = None, scene: FakeScene | None = None,
                 step_s: float = 0.01, acceleration: AccelerationDefaults | None = None) -> None:
        self.kinematics = kinematics or RobotKinematics.from_urdf(raw_robot_urdf())
        self.scene = scene or FakeScene()
        self.step_s = step_s
        self._connected = False
        self._stop = threading.Event()
        self._time_s = 0.0
        full = pin.buildModelFromUrdf(str(raw_robot_urdf()))
        names = (TORSO_JOINT, *HEAD_JOINTS, *chain_joint_names("left")[1:], *chain_joint_names("right")[1:])
        accel = acceleration or AccelerationDefaults()
        rows = []
        for name in names:
            joint = full.joints[full.getJointId(name)]
            rows.append((full.lowerPositionLimit[joint.idx_q], full.upperPositionLimit[joint.idx_q],
                         full.velocityLimit[joint.idx_v], full.effortLimit[joint.idx_v],
                         accel.prismatic_m_s2 if name == TORSO_JOINT else accel.revolute_rad_s2))
        table = np.array(rows, dtype=np.float64)
        self._limits = JointLimits(names, table[:, 0], table[:, 1], table[:, 2], table[:, 3], table[:, 4])
        self._q = {n: float(np.clip(0.0, lo, hi)) for n, lo, hi in zip(names, table[:, 0], table[:, 1], strict=True)}
        self._dq: dict[str, float] = {}  # velocities while a trajectory runs
        self._q[TORSO_JOINT] = float(self._limits.upper[0])
        self._objects: dict[str, FakeObject] = {}
        self._count = 0
        self._light = False
        self._pressed = False

    # ------------------------------------------------------------------ lifecycle
    def connect(self, timeout_s: float = 5.0) -> None:
        """Connects (immediate; idempotent)."""
        self._connected = True

    def close(self) -> None:
        """Disconnects; the fake robot and scene keep their state."""
        self._connected = False

    @property
    def is_connected(self) -> bool:
        """True while connected."""
        return self._connected

    def _require(self) -> None:
        if not self._connected:
            raise DriverDisconnected("the kinematic fake is not connected; call connect()")

    # ------------------------------------------------------------------ joints and time
    @property
    def joint_names(self) -> tuple[str, ...]:
        """Torso, head and both arms."""
        return self._limits.names

    def _chosen(self, names: Sequence[str] | None) -> tuple[str, ...]:
        return known_joints(self.joint_names if names is None else names, self._q, "the fake")

    def joint_state(self, names: Sequence[str] | None = None) -> JointState:
        """Exact positions; velocities those of the trajectory being followed (zero at rest); efforts zero."""
        self._require()
        chosen = self._chosen(names)
        velocities = np.array([self._dq.get(n, 0.0) for n in chosen])
        return JointState(self._time_s, BASE_FRAME, chosen, np.array([self._q[n] for n in chosen]), velocities,
                          np.zeros(len(chosen)))

    def joint_limits(self, names: Sequence[str] | None = None) -> JointLimits:
        """URDF limits, accelerations from :class:`AccelerationDefaults`."""
        return self._limits.subset(self._chosen(names))

    def time_s(self) -> float:
        """Fake robot time."""
        return self._time_s

    def advance(self, duration_s: float) -> None:
        """Lets time pass (nothing moves)."""
        self._require()
        self._time_s += max(0.0, duration_s)

    def set_joints(self, names: Sequence[str], positions: Array) -> None:
        """Puts joints somewhere directly (operator and tests; not a robot command)."""
        for name, value in zip(self._chosen(names), positions, strict=True):
            self._q[name] = float(value)
        self._update_held()

    # ------------------------------------------------------------------ motion
    def execute(self, trajectory: JointTrajectory, allowed_contacts: Sequence[str] = (),
                feedback: FeedbackCallback | None = None) -> TrajectoryResult:
        """Follows ``trajectory`` exactly in steps of ``step_s``; see the module docstring for contacts."""
        self._require()
        names = self._chosen(trajectory.joint_names)
        start_time = self._time_s
        start = np.array([self._q[n] for n in names])
        self._stop.clear()

        def result(status: TrajectoryStatus, message: str) -> TrajectoryResult:
            return TrajectoryResult(status, names, np.array([self._q[n] for n in names]) - trajectory.goal, message,
                                    self._time_s - start_time)

        try:
            check_limits(trajectory, self._limits, start)
        except LimitViolation as violation:
            return result("refused_limit", str(violation))
        from skills.trajectory import interpolate  # local: skills.trajectory imports ruckig

        try:
            return self._follow(trajectory, names, start, feedback, allowed_contacts, result, interpolate)
        finally:
            self._dq.clear()  # at rest again

    def _follow(self, trajectory: JointTrajectory, names: tuple[str, ...], start: Array,
                feedback: FeedbackCallback | None, allowed_contacts: Sequence[str],
                result: Callable[[TrajectoryStatus, str], TrajectoryResult],
                interpolate: Callable[[JointTrajectory, Array, float], tuple[Array, Array]]) -> TrajectoryResult:
        elapsed = 0.0
        while True:
            elapsed = min(elapsed + self.step_s, trajectory.duration_s)
            previous = {n: self._q[n] for n in names}
            desired, velocity = interpolate(trajectory, start, elapsed)
            for name, value, speed in zip(names, desired, velocity, strict=True):
                self._q[name] = float(value)
                self._dq[name] = float(speed)
            self._time_s += self.step_s
            hit = self._contact(allowed_contacts)
            if hit:
                self._q.update(previous)
                self._update_held()
                return result("collision", hit)
            self._update_held()
            self._watch_button()
            if feedback is not None:
                feedback(self.joint_state(names))
            if self._stop.is_set():
                return result("cancelled", "stopped by stop()")
            if elapsed >= trajectory.duration_s:
                return result("reached", "")

    def stop(self) -> None:
        """A running ``execute`` returns ``cancelled`` at its next step; idle: nothing moves anyway."""
        self._stop.set()

    def _arm_points(self, side: Side, q: dict[str, float]) -> list[tuple[str, Array]]:
        chain = self.kinematics.chains[side]
        config = np.array([q[n] for n in chain.joint_names])
        pin.framesForwardKinematics(chain.model, chain.data, config)
        points = [(f"{side} joint {i}", np.array(chain.data.oMi[i].translation)) for i in range(3, chain.model.njoints)]
        points.append((f"{side} palm", np.array(chain.data.oMf[chain.palm_frame_id].translation)))
        points.append((f"{side} fingertip", np.array(chain.data.oMf[chain.tip_frame_id].translation)))
        return points

    def _collision_at(self, q: dict[str, float], sides: Sequence[Side], allowed: Sequence[str]) -> str:
        boxes = [("table", self.scene.table), *self.scene.fixtures.items()]
        for side in sides:
            for label, point in self._arm_points(side, q):
                for name, box in boxes:
                    if name not in allowed and box.contains(point):
                        return f"{label} inside the {name}"
        return ""

    def _contact(self, allowed: Sequence[str]) -> str:
        return self._collision_at(self._q, SIDES, allowed)

    def check_collision(self, names: Sequence[str], positions: Array, allowed: Sequence[str] = ()) -> str:
        """Checks arm sample points at the given joints against the fixture boxes."""
        self._require()
        candidate = dict(self._q)
        for name, value in zip(self._chosen(names), positions, strict=True):
            candidate[name] = float(value)
        return self._collision_at(candidate, SIDES, allowed)

    # ------------------------------------------------------------------ hands
    def palm(self, side: Side) -> tuple[Array, Array]:
        """Palm grasp point and normal of ``side``."""
        chain = self.kinematics.chains[side]
        pose = chain.palm_pose(np.array([self._q[n] for n in chain.joint_names]))
        return np.array(pose.translation), np.array(pose.rotation[:, 0])

    def _palm_pose(self, side: Side) -> pin.SE3:
        chain = self.kinematics.chains[side]
        return chain.palm_pose(np.array([self._q[n] for n in chain.joint_names]))

    def _update_held(self) -> None:
        for item in self._objects.values():
            if item.held_by is not None and item.offset_in_palm is not None:
                pose = self._palm_pose(item.held_by)
                item.position_m = pose.translation + pose.rotation @ item.offset_in_palm

    def attach(self, side: Side, object_name: str) -> GraspResult:
        """Grasps the fruit when it lies within the attach tolerance of the palm's power-grasp position."""
        if not self._connected:
            return GraspResult("disconnected", side, object_name, float("nan"), "the fake is not connected")
        item = self._objects.get(object_name)
        if item is None:
            return GraspResult("not_graspable", side, object_name, float("nan"), f"{object_name} is not a fruit")
        held = self.held_object(side)
        if held == object_name:
            return GraspResult("attached", side, object_name, 0.0)
        if held is not None:
            return GraspResult("hand_busy", side, object_name, float("nan"), f"the {side} hand holds {held}")
        found = self._detection(item)
        point, normal = self.palm(side)
        distance = grasp_distance_m(point, normal, found)
        if distance > ATTACH_TOLERANCE_M:
            return GraspResult("too_far", side, object_name, distance,
                               f"{object_name} is {distance * 1000:.0f} mm from the {side} palm's grasp position")
        pose = self._palm_pose(side)
        centre = held_centre_m(point, normal, found)
        item.held_by, item.floating = side, False
        item.offset_in_palm = pose.rotation.T @ (centre - pose.translation)
        item.position_m = centre
        return GraspResult("attached", side, object_name, distance)

    def release(self, side: Side) -> str | None:
        """Opens the hand; the fruit drops onto the surface below it."""
        self._require()
        name = self.held_object(side)
        if name is None:
            return None
        item = self._objects[name]
        item.held_by, item.offset_in_palm = None, None
        item.position_m = np.array([item.position_m[0], item.position_m[1],
                                    self._surface_below(item.position_m) + item.height_m / 2])
        return name

    def _surface_below(self, point: Array) -> float:
        best = 0.0
        for name, box in [("table", self.scene.table), *self.scene.fixtures.items()]:
            inside = np.all(np.abs(point[:2] - np.array(box.centre_m[:2])) <= np.array(box.size_m[:2]) / 2)
            if inside and box.top_z_m <= point[2] + 1e-6:
                floor = box.top_z_m if not name.startswith("basket") else box.centre_m[2] - box.size_m[2] / 2
                best = max(best, floor)
        return best

    def held_object(self, side: Side) -> str | None:
        """Name of the fruit ``side`` holds, or None."""
        return next((o.name for o in self._objects.values() if o.held_by == side), None)

    # ------------------------------------------------------------------ perception and sensors
    def _detection(self, item: FakeObject) -> Detection:
        return Detection(item.name, "fruit", item.position_m.copy(), np.array([0.0, 0.0, 0.0, 1.0]),
                         item.request.size_m, item.height_m, self._time_s)

    def detect(self) -> tuple[Detection, ...]:
        """Fruits and fixtures as they are now."""
        self._require()
        found = [self._detection(o) for o in self._objects.values()]
        identity = np.array([0.0, 0.0, 0.0, 1.0])
        for name, box in self.scene.fixtures.items():
            kind: ObjectKind = "scale" if name == "scale" else "button" if name == "button" else \
                "basket_accept" if name == "basket_accept" else "basket_reject"
            found.append(Detection(name, kind, np.array(box.centre_m), identity, box.size_m[0], box.size_m[2],
                                   self._time_s))
        return tuple(found)

    def scale_reading(self) -> ScaleReading:
        """Mass of the free fruits resting on the plate."""
        self._require()
        plate = self.scene.fixtures["scale"]
        mass = sum(o.request.mass_kg for o in self._objects.values()
                   if o.held_by is None and not o.floating
                   and abs(o.position_m[2] - o.height_m / 2 - plate.top_z_m) < RESTING_M
                   and bool(np.all(np.abs(o.position_m[:2] - np.array(plate.centre_m[:2]))
                                   <= np.array(plate.size_m[:2]) / 2)))
        return ScaleReading(self._time_s, mass, mass >= self.scene.scale_active_kg)

    def _watch_button(self) -> None:
        cap = self.scene.fixtures["button"]
        pressed = False
        for side in SIDES:
            tip = self.kinematics.chains[side].tip_pose(
                np.array([self._q[n] for n in self.kinematics.chains[side].joint_names])).translation
            if np.all(np.abs(tip[:2] - np.array(cap.centre_m[:2])) <= np.array(cap.size_m[:2]) / 2) \
                    and tip[2] < cap.top_z_m - BUTTON_PRESS_M:
                pressed = True
        if pressed and not self._pressed:
            self._light = not self._light
        self._pressed = pressed

    def button_light(self) -> bool:
        """Whether the light is on."""
        self._require()
        return self._light

    def say(self, text: str) -> None:
        """Logs ``text``."""
        self._require()
        LOG.info("[fake TIAGo] %s", text)

    # ------------------------------------------------------------------ operator side
    def put_fruit(self, fruit: FruitRequest, position_m: Sequence[float]) -> str:
        """Creates a fruit with its centre at ``position_m``; a fruit in the air floats until grasped."""
        name = f"fruit_{self._count}"
        self._count += 1
        position = np.asarray(position_m, dtype=np.float64)
        item = FakeObject(name, fruit, position)
        item.floating = abs(self._surface_below(position) + item.height_m / 2 - position[2]) > 0.002
        self._objects[name] = item
        return name

    def remove(self, names: Sequence[str] | None) -> None:
        """Takes fruits away (all when ``names`` is None)."""
        for name in list(self._objects) if names is None else names:
            self._objects.pop(name, None)

    def set_light(self, on: bool) -> None:
        """Sets the fake light."""
        self._light = on


class FakeOperator:
    """The operator of the kinematic fake: edits its bookkeeping directly."""

    def __init__(self, driver: KinematicDriver, motion: MotionConfig | None = None) -> None:
        self.driver = driver
        self.context = SkillContext(driver, driver.kinematics, motion or MotionConfig(), {})

    @property
    def needs_person(self) -> bool:
        """No person needed."""
        return False

    def home(self) -> None:
        """Empties the hands (fruits stay where they are) and puts both arms in their parking posture."""
        was = self.driver.is_connected
        self.driver.connect()
        for side in SIDES:
            name = self.driver.held_object(side)
            if name is not None:
                self.driver.release(side)
        for side in SIDES:
            self.driver.set_joints(chain_joint_names(side), ready_configuration(self.context, side))
        if not was:
            self.driver.close()

    def remove_objects(self, names: Sequence[str] | None = None) -> None:
        """Takes the named fruits (all when None) away."""
        self.driver.remove(names)

    def place_fruit(self, fruit: FruitRequest, position_m: Sequence[float]) -> str:
        """Puts a fruit with its centre at ``position_m``."""
        return self.driver.put_fruit(fruit, position_m)

    def set_button_light(self, on: bool) -> None:
        """Sets the fake light."""
        self.driver.set_light(on)


def factory() -> DriverUnderTest:
    """The kinematic fake and its operator for the conformance suite (``skills.fake_driver:factory``)."""
    driver = KinematicDriver()
    operator = FakeOperator(driver)
    operator.home()
    return DriverUnderTest(driver, operator, driver.close)
