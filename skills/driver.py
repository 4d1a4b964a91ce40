"""Driver contract v2: the body seen by the skills, as a :class:`RobotDriver` protocol and the data it reports.

Skills depend only on this module (never on pybullet or a middleware). The PyBullet twin implements it in
``twin/sim/driver.py``, the kinematic fake in ``skills/fake_driver.py``; a real TIAGo++ behind ROS 2 implements the
same methods (``docs/real-robot.md``). Every driver passes the conformance suite (``tests/conformance``), which sets
up its scenes through the :class:`skills.operator.SceneOperator` the driver's factory returns with it.

Conventions:

* Frames: positions and orientations are in :data:`BASE_FRAME`, REP-103 (x forward, y left, z up), metres.
* Time: ``stamp_s`` and :meth:`RobotDriver.time_s` share one monotonic robot clock in seconds (simulated seconds in
  the twin, the robot's clock on hardware). It never goes backwards, also across ``close()`` / ``connect()``.
* Units: prismatic joints in m, m/s, m/s^2, N; revolute joints in rad, rad/s, rad/s^2, N m.
* Motion is only ever commanded as a :class:`JointTrajectory` (``trajectory_msgs/JointTrajectory`` semantics).
  Nothing is clipped silently: a trajectory beyond a limit is refused whole (status ``refused_limit``), and
  :func:`check_limits` is the one rule every driver applies.
* Failures of the body are results, not exceptions: :meth:`RobotDriver.execute` returns a
  :class:`TrajectoryResult` and :meth:`RobotDriver.attach` a :class:`GraspResult`. Exceptions
  (:mod:`skills.errors`) are for programming errors (:class:`~skills.errors.TrajectoryError`,
  :class:`~skills.errors.UnknownName`) and for a missing link to the robot
  (:class:`~skills.errors.DriverDisconnected`, :class:`~skills.errors.DriverTimeout`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass
from types import TracebackType
from typing import Final, Literal, Protocol, Self, runtime_checkable

import numpy as np
import numpy.typing as npt

from skills.errors import LimitViolation, SkillsConfigError, TrajectoryError, UnknownName
from skills.joint_names import Side

Array = npt.NDArray[np.float64]

#: The frame of every pose a driver reports: TIAGo++'s base footprint (REP-103).
BASE_FRAME: Final[str] = "base_footprint"

ObjectKind = Literal["fruit", "scale", "basket_accept", "basket_reject", "button"]
OBJECT_KINDS: Final[tuple[str, ...]] = ("fruit", "scale", "basket_accept", "basket_reject", "button")

TrajectoryStatus = Literal["reached", "timed_out", "refused_limit", "collision", "cancelled", "disconnected"]
TRAJECTORY_STATUSES: Final[tuple[str, ...]] = ("reached", "timed_out", "refused_limit", "collision", "cancelled",
                                               "disconnected")

GraspStatus = Literal["attached", "too_far", "hand_busy", "not_graspable", "disconnected"]
GRASP_STATUSES: Final[tuple[str, ...]] = ("attached", "too_far", "hand_busy", "not_graspable", "disconnected")

#: Default largest distance between an object's surface and a hand's grasp region for an attach (see ``attach``).
ATTACH_TOLERANCE_M: Final[float] = 0.008
#: Relative slack of :func:`check_limits` on velocity and acceleration limits (numerical noise of sampled profiles).
LIMIT_SLACK: Final[float] = 1e-3
#: Absolute slack of :func:`check_limits` on position limits (m or rad): a joint resting on its limit is measured
#: up to about this far beyond it, and a trajectory starting there must not be refused.
POSITION_SLACK: Final[float] = 1e-3


def _vector(value: object, length: int, what: str) -> Array:
    array = np.array(value, dtype=np.float64).reshape(-1)
    if array.shape != (length,):
        raise TrajectoryError(f"{what}: expected {length} values, got {array.shape[0]}")
    if not np.all(np.isfinite(array)):
        raise TrajectoryError(f"{what}: expected finite numbers, got {array.tolist()}")
    array.setflags(write=False)
    return array


# ---------------------------------------------------------------------------------------------- joints


@dataclass(frozen=True)
class JointState:
    """Measured state of some joints at one instant (``sensor_msgs/JointState``).

    Attributes:
        stamp_s: robot time of the measurement (the driver's monotonic clock).
        frame_id: frame of the measurement's header (:data:`BASE_FRAME`).
        names: joint names, in the order of the arrays.
        positions: positions (m or rad).
        velocities: velocities (m/s or rad/s).
        efforts: efforts (N or N m); zeros when the robot does not report them.
    """

    stamp_s: float
    frame_id: str
    names: tuple[str, ...]
    positions: Array
    velocities: Array
    efforts: Array

    def __post_init__(self) -> None:
        count = len(self.names)
        for name in ("positions", "velocities", "efforts"):
            object.__setattr__(self, name, _vector(getattr(self, name), count, f"JointState.{name}"))

    def positions_of(self, names: Sequence[str]) -> Array:
        """Returns the positions of ``names`` in that order.

        Raises:
            KeyError: a name is not in this state.
        """
        return self.positions[_indices(self.names, names)]


def _indices(have: tuple[str, ...], wanted: Sequence[str]) -> list[int]:
    missing = [n for n in wanted if n not in have]
    if missing:
        raise KeyError(f"joints {missing} are not among {have}")
    return [have.index(n) for n in wanted]


@dataclass(frozen=True)
class AccelerationDefaults:
    """Acceleration limits a driver reports for joints whose URDF has none (the TIAGo++ URDF has none at all).

    Attributes:
        revolute_rad_s2: limit of every revolute joint.
        prismatic_m_s2: limit of every prismatic joint (the torso lift).
    """

    revolute_rad_s2: float = 3.0
    prismatic_m_s2: float = 0.3

    def __post_init__(self) -> None:
        for name in ("revolute_rad_s2", "prismatic_m_s2"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or value <= 0:
                raise SkillsConfigError(f"acceleration.{name}={value!r}: expected a finite number > 0")


@dataclass(frozen=True)
class JointLimits:
    """Limits of some joints, from the URDF (accelerations from :class:`AccelerationDefaults` where it has none).

    Attributes:
        names: joint names, in the order of the arrays.
        lower: lower position limits.
        upper: upper position limits.
        velocity: largest |velocity| (URDF ``<limit velocity>``).
        effort: largest |effort| (URDF ``<limit effort>``); drivers cap motor effort here.
        acceleration: largest |acceleration| (URDF-less: a documented driver configuration value).
    """

    names: tuple[str, ...]
    lower: Array
    upper: Array
    velocity: Array
    effort: Array
    acceleration: Array

    def __post_init__(self) -> None:
        count = len(self.names)
        for name in ("lower", "upper", "velocity", "effort", "acceleration"):
            object.__setattr__(self, name, _vector(getattr(self, name), count, f"JointLimits.{name}"))
        if np.any(self.lower > self.upper):
            raise TrajectoryError(f"JointLimits: lower above upper for {self.names}")
        for name in ("velocity", "effort", "acceleration"):
            if np.any(getattr(self, name) <= 0):
                raise TrajectoryError(f"JointLimits.{name}: expected values > 0, got {getattr(self, name).tolist()}")

    def subset(self, names: Sequence[str]) -> JointLimits:
        """Returns the limits of ``names`` in that order.

        Raises:
            KeyError: a name is not in these limits.
        """
        index = _indices(self.names, names)
        return JointLimits(tuple(names), self.lower[index], self.upper[index], self.velocity[index],
                           self.effort[index], self.acceleration[index])


# ---------------------------------------------------------------------------------------------- trajectories


@dataclass(frozen=True)
class TrajectoryPoint:
    """One waypoint (``trajectory_msgs/JointTrajectoryPoint``).

    Attributes:
        time_from_start_s: when the joints should be here, counted from the start of execution.
        positions: target positions, one per trajectory joint.
        velocities: target velocities (None: the driver interpolates positions only).
        accelerations: target accelerations (None: not given).
    """

    time_from_start_s: float
    positions: Array
    velocities: Array | None = None
    accelerations: Array | None = None


@dataclass(frozen=True)
class JointTrajectory:
    """A timed path for named joints (``trajectory_msgs/JointTrajectory`` plus the action's goal tolerances).

    The robot starts from where it is; between points the driver interpolates (cubic when velocities are given,
    else linear), and after the last point it holds the last positions. The goal is reached when every joint is
    within its ``goal_tolerance`` of the last point's positions, at the latest ``goal_time_tolerance_s`` after
    the last point's time; else execution ends ``timed_out`` (``FollowJointTrajectory`` semantics).

    Attributes:
        joint_names: the joints moved (others hold their positions).
        points: waypoints with strictly increasing ``time_from_start_s`` (the first > 0 or == 0).
        goal_tolerance: largest |error| per joint at the goal (m or rad), > 0.
        goal_time_tolerance_s: time allowed after the last point to get within the goal tolerance, >= 0.

    Raises:
        TrajectoryError: lengths disagree, times do not increase, names repeat, or a tolerance is not positive.
    """

    joint_names: tuple[str, ...]
    points: tuple[TrajectoryPoint, ...]
    goal_tolerance: Array
    goal_time_tolerance_s: float = 0.5

    def __post_init__(self) -> None:
        count = len(self.joint_names)
        if count == 0 or len(set(self.joint_names)) != count:
            raise TrajectoryError(f"JointTrajectory.joint_names={self.joint_names!r}: expected distinct names")
        if not self.points:
            raise TrajectoryError("JointTrajectory.points: expected at least one point")
        object.__setattr__(self, "joint_names", tuple(self.joint_names))
        object.__setattr__(self, "points", tuple(self._checked_point(i, p, count) for i, p in enumerate(self.points)))
        tolerance = _vector(self.goal_tolerance, count, "JointTrajectory.goal_tolerance")
        if np.any(tolerance <= 0):
            raise TrajectoryError(f"JointTrajectory.goal_tolerance={tolerance.tolist()}: expected values > 0")
        object.__setattr__(self, "goal_tolerance", tolerance)
        if not math.isfinite(self.goal_time_tolerance_s) or self.goal_time_tolerance_s < 0:
            raise TrajectoryError(f"JointTrajectory.goal_time_tolerance_s={self.goal_time_tolerance_s!r}: "
                                  "expected a finite number >= 0")
        times = [p.time_from_start_s for p in self.points]
        if times[0] < 0 or any(b <= a for a, b in zip(times, times[1:], strict=False)):
            raise TrajectoryError(f"JointTrajectory.points: time_from_start_s must increase from >= 0, got {times}")

    @staticmethod
    def _checked_point(index: int, point: TrajectoryPoint, count: int) -> TrajectoryPoint:
        what = f"JointTrajectory.points[{index}]"
        if not math.isfinite(point.time_from_start_s):
            raise TrajectoryError(f"{what}.time_from_start_s={point.time_from_start_s!r}: expected a finite number")
        return TrajectoryPoint(
            float(point.time_from_start_s), _vector(point.positions, count, f"{what}.positions"),
            None if point.velocities is None else _vector(point.velocities, count, f"{what}.velocities"),
            None if point.accelerations is None else _vector(point.accelerations, count, f"{what}.accelerations"))

    @property
    def duration_s(self) -> float:
        """Time of the last point."""
        return self.points[-1].time_from_start_s

    @property
    def goal(self) -> Array:
        """Positions of the last point."""
        return self.points[-1].positions


@dataclass(frozen=True)
class TrajectoryResult:
    """How the execution of a :class:`JointTrajectory` ended.

    Attributes:
        status: ``reached`` (every joint within its goal tolerance in time), ``timed_out`` (not within tolerance
            ``goal_time_tolerance_s`` after the last point), ``refused_limit`` (beyond a limit: nothing moved),
            ``collision`` (the robot touched something not allowed and stopped), ``cancelled`` (``stop()`` was
            called), ``disconnected`` (the link to the robot was lost during execution).
        joint_names: the trajectory's joints.
        final_error: measured minus goal position per joint when execution ended (zeros if nothing was measured).
        message: what happened, for people (empty when reached); names the joint and limit on a refusal.
        duration_s: robot time from the call to the return.
    """

    status: TrajectoryStatus
    joint_names: tuple[str, ...]
    final_error: Array
    message: str
    duration_s: float

    @property
    def ok(self) -> bool:
        """True when the goal was reached."""
        return self.status == "reached"

    @property
    def max_error(self) -> float:
        """Largest |final error| over the joints."""
        return float(np.max(np.abs(self.final_error))) if self.final_error.size else 0.0


def trajectory_velocities(trajectory: JointTrajectory, start: Array | None) -> list[tuple[int, Array]]:
    """Per-segment average velocities ``(point index, (q_i - q_{i-1}) / dt)``, from ``start`` to point 0 too."""
    segments: list[tuple[int, Array]] = []
    previous_q, previous_t = (start, 0.0) if start is not None else (None, 0.0)
    for index, point in enumerate(trajectory.points):
        if previous_q is not None and point.time_from_start_s > previous_t:
            segments.append((index, (point.positions - previous_q) / (point.time_from_start_s - previous_t)))
        elif previous_q is not None and np.any(np.abs(point.positions - previous_q) > POSITION_SLACK):
            segments.append((index, np.full(point.positions.shape, np.inf)))  # a jump at t = 0
        previous_q, previous_t = point.positions, point.time_from_start_s
    return segments


def known_joints(names: Sequence[str] | None, available: Collection[str], robot: str) -> tuple[str, ...]:
    """The one joint-name rule of every driver: ``names`` (None: all of ``available``), each one of ``available``.

    Args:
        names: the joints asked for, in the caller's order.
        available: the driver's joints (any collection; a dict is checked by key).
        robot: how the message names the driver's robot (``"the twin"``, ``"the fake"``, ``"the robot"``).

    Raises:
        UnknownName: naming the unknown joints and the available ones.
    """
    wanted = tuple(available) if names is None else tuple(names)
    unknown = [n for n in wanted if n not in available]
    if unknown:
        raise UnknownName(f"unknown joints {unknown}; {robot} has {tuple(available)}")
    return wanted


def check_limits(trajectory: JointTrajectory, limits: JointLimits, start: Array | None = None) -> None:
    """The one limit rule of every driver: positions, velocities and accelerations within ``limits``.

    Checks every point's positions against [lower, upper] (slack :data:`POSITION_SLACK`), every given velocity
    and acceleration, and the average velocity of every segment (from ``start``, the measured positions, to the
    first point too) against the limits with relative slack :data:`LIMIT_SLACK`.

    Args:
        trajectory: the trajectory to check.
        limits: limits of at least the trajectory's joints.
        start: measured positions of the trajectory's joints at its start (None: the first segment is skipped).

    Raises:
        LimitViolation: the first violation, naming point, joint, value and limit.
        KeyError: a trajectory joint has no limits.
    """
    own = limits.subset(trajectory.joint_names)
    names = trajectory.joint_names

    def fail(index: int, what: str, values: Array, bound: Array, above: bool) -> None:
        bad = np.flatnonzero(values > bound) if above else np.flatnonzero(values < bound)
        if bad.size:
            j = int(bad[0])
            raise LimitViolation(f"point {index}: {names[j]} {what} {values[j]:.4g} beyond its limit {bound[j]:.4g}")

    for index, point in enumerate(trajectory.points):
        fail(index, "position", point.positions, own.upper + POSITION_SLACK, above=True)
        fail(index, "position", point.positions, own.lower - POSITION_SLACK, above=False)
        if point.velocities is not None:
            fail(index, "|velocity|", np.abs(point.velocities), own.velocity * (1 + LIMIT_SLACK), above=True)
        if point.accelerations is not None:
            fail(index, "|acceleration|", np.abs(point.accelerations), own.acceleration * (1 + LIMIT_SLACK),
                 above=True)
    for index, velocity in trajectory_velocities(trajectory, start):
        fail(index, "average |velocity|", np.abs(velocity), own.velocity * (1 + LIMIT_SLACK), above=True)


# ---------------------------------------------------------------------------------------------- perception, hands


@dataclass(frozen=True)
class Detection:
    """One perceived object (a ``vision_msgs/Detection3D``: class, pose and box size).

    Attributes:
        name: stable identifier (``fruit_<i>``, ``scale``, ``basket_accept``, ``basket_reject``, ``button``).
        kind: object class.
        position_m: centre position in ``frame_id``.
        orientation_xyzw: orientation quaternion (x, y, z, w) in ``frame_id``.
        size_m: largest horizontal dimension (a sphere's or cylinder's diameter, a fixture's width).
        height_m: vertical extent (the top is ``position_m[2] + height_m / 2``).
        stamp_s: robot time at which the object was seen there (the driver's monotonic clock).
        frame_id: frame of the pose (:data:`BASE_FRAME`).
    """

    name: str
    kind: ObjectKind
    position_m: Array
    orientation_xyzw: Array
    size_m: float
    height_m: float
    stamp_s: float
    frame_id: str = BASE_FRAME

    @property
    def top_z_m(self) -> float:
        """Height of the object's top."""
        return float(self.position_m[2] + self.height_m / 2.0)


@dataclass(frozen=True)
class GraspResult:
    """How an :meth:`RobotDriver.attach` ended.

    Attributes:
        status: ``attached`` (the hand holds it), ``too_far`` (the object is not within the attach tolerance of the
            hand's grasp region: nothing changed), ``hand_busy`` (the hand holds something else),
            ``not_graspable`` (no such object, or not a fruit), ``disconnected`` (no link to the robot).
        side: the hand.
        object_name: the object asked for.
        distance_m: distance between the object's surface and the hand's grasp region when checked (nan if not).
        message: what happened, for people (empty when attached).
    """

    status: GraspStatus
    side: Side
    object_name: str
    distance_m: float
    message: str = ""

    @property
    def ok(self) -> bool:
        """True when the hand holds the object."""
        return self.status == "attached"


@dataclass(frozen=True)
class ScaleReading:
    """The fake scale of the setup (a load cell under the plate).

    Attributes:
        stamp_s: robot time of the reading.
        mass_kg: mass on the plate (load-cell force / g).
        active: the scale is weighing something: ``mass_kg`` is at or above the driver's activation threshold.
    """

    stamp_s: float
    mass_kg: float
    active: bool


# ---------------------------------------------------------------------------------------------- the protocol

#: Called by :meth:`RobotDriver.execute` with the measured state of the trajectory's joints during execution.
FeedbackCallback = Callable[[JointState], None]


@runtime_checkable
class RobotDriver(Protocol):
    """What the eight skills need from a body: lifecycle, joints, trajectories, hands, perception, sensors, speech.

    Lifecycle: a driver starts disconnected or connected (its factory says); ``connect`` is idempotent; after
    ``close`` every method except ``connect``, ``close`` and ``is_connected`` raises
    :class:`~skills.errors.DriverDisconnected`, and ``connect`` again resumes (the robot and scene stay as they
    were). ``with driver:`` connects (default timeout) and closes. A driver is used by one thread, except
    :meth:`stop`, which any thread (or a feedback callback) may call at any time.
    """

    # ------------------------------------------------------------------ lifecycle
    def connect(self, timeout_s: float = 5.0) -> None:
        """Connects to the robot; returns once joint states arrive.

        Raises:
            DriverTimeout: no answer within ``timeout_s`` (the message names the endpoint).
        """
        ...

    def close(self) -> None:
        """Stops any motion and disconnects; idempotent. Holding hands keep holding."""
        ...

    @property
    def is_connected(self) -> bool:
        """True between a successful ``connect`` and ``close`` (or a lost link)."""
        ...

    def __enter__(self) -> RobotDriver:
        """Connects with the default timeout and returns the driver."""
        ...

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 trace: TracebackType | None) -> None:
        """Closes the driver."""
        ...

    # ------------------------------------------------------------------ joints and time
    @property
    def joint_names(self) -> tuple[str, ...]:
        """Every joint the driver can move (torso, head, both arms)."""
        ...

    def joint_state(self, names: Sequence[str] | None = None) -> JointState:
        """Returns the latest measured state of ``names`` (None: :attr:`joint_names`), in that order.

        Raises:
            UnknownName: a name is not one of :attr:`joint_names`.
        """
        ...

    def joint_limits(self, names: Sequence[str] | None = None) -> JointLimits:
        """Returns the limits of ``names`` (None: :attr:`joint_names`), in that order.

        Raises:
            UnknownName: a name is not one of :attr:`joint_names`.
        """
        ...

    def time_s(self) -> float:
        """Robot time now (monotonic, seconds; the clock of every ``stamp_s``)."""
        ...

    def advance(self, duration_s: float) -> None:
        """Lets ``duration_s`` of robot time pass while holding the current targets (twin: steps; robot: waits)."""
        ...

    # ------------------------------------------------------------------ motion
    def execute(self, trajectory: JointTrajectory, allowed_contacts: Sequence[str] = (),
                feedback: FeedbackCallback | None = None) -> TrajectoryResult:
        """Runs ``trajectory`` to its end and returns how it ended (blocking; robot time advances).

        First the whole trajectory is checked with :func:`check_limits` from the measured positions: on a
        violation nothing moves and the status is ``refused_limit``. During execution motor efforts are capped at
        the URDF effort limits; contact of the robot with anything but the held objects and ``allowed_contacts``
        stops the robot with status ``collision``. ``feedback`` is called at the driver's state rate.

        Raises:
            UnknownName: a joint is not one of :attr:`joint_names`.
            DriverDisconnected: not connected when called (a link lost during execution is a result instead).
        """
        ...

    def stop(self) -> None:
        """Stops all motion now and holds the current positions; a running ``execute`` returns ``cancelled``.

        Safe from any thread, from a feedback callback, and when nothing moves.
        """
        ...

    def check_collision(self, names: Sequence[str], positions: Array, allowed: Sequence[str] = ()) -> str:
        """Checks the robot at the given joint positions (others as measured) against the scene and itself.

        Nothing moves. ``allowed`` names objects that may be touched (e.g. the button being pressed).

        Returns:
            "" when collision-free, else a short description of the first collision found.
        """
        ...

    # ------------------------------------------------------------------ hands
    def attach(self, side: Side, object_name: str) -> GraspResult:
        """Closes ``side``'s hand on ``object_name`` (a power grasp) if it lies in the hand's grasp region.

        The driver itself refuses (``too_far``, nothing changes) unless the object's surface is within its attach
        tolerance (default :data:`ATTACH_TOLERANCE_M`) of the grasp region of ``side``'s palm
        (``skills.hand``), for a hand-over from the other hand too (which then lets go).
        """
        ...

    def release(self, side: Side) -> str | None:
        """Opens ``side``'s hand; returns the name of the object it let go, if any."""
        ...

    def held_object(self, side: Side) -> str | None:
        """Returns the name of the object ``side``'s hand holds, or None."""
        ...

    # ------------------------------------------------------------------ perception and the setup's sensors
    def detect(self) -> tuple[Detection, ...]:
        """Returns every object perception sees now (held fruit included, at its current pose)."""
        ...

    def scale_reading(self) -> ScaleReading:
        """Returns the scale's load-cell reading and whether it is active."""
        ...

    def button_light(self) -> bool:
        """Returns whether the button's light is on (the setup's fake light)."""
        ...

    def say(self, text: str) -> None:
        """Speaks ``text`` to the people around the robot (the twin logs it)."""
        ...


class DriverContextMixin:
    """``with driver:`` for driver classes: ``__enter__`` connects (default timeout), ``__exit__`` closes."""

    def connect(self, timeout_s: float = 5.0) -> None:  # pragma: no cover - overridden
        """Connects (overridden by the driver)."""
        raise NotImplementedError

    def close(self) -> None:  # pragma: no cover - overridden
        """Closes (overridden by the driver)."""
        raise NotImplementedError

    def __enter__(self) -> Self:
        """Connects with the default timeout and returns the driver."""
        self.connect()
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 trace: TracebackType | None) -> None:
        """Closes the driver."""
        self.close()
