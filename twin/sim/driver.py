"""The PyBullet body of TIAGo++: implements the driver contract v2 (:class:`skills.driver.RobotDriver`) on a scene.

Motion: a :class:`~skills.driver.JointTrajectory` is checked against the URDF limits (:func:`check_limits`; a
violation moves nothing), then tracked with position control at ``control_rate_hz`` (every physics step by
default: at 60 Hz the target steps made the joints jump each update, 1.42 x the torso's velocity limit over one
step): the desired positions and velocities of :func:`skills.trajectory.interpolate`, motor force capped at the
URDF effort, position gain 0.3. At ``monitor_rate_hz`` a contact of the robot with a body that is neither held
nor allowed, pushing harder than ``contact_force_n``, stops the robot (status ``collision``), as do ``stop()``
(``cancelled``) and the end of the goal time tolerance (``timed_out``). Grasps: ``attach`` refuses unless the fruit
lies within ``attach_tolerance_m`` of the hand's power-grasp position (:mod:`skills.hand`, palm frame from Pinocchio
forward kinematics of the measured joints), then pulls it onto the palm and fixes it with a constraint expressed in the
hand link's COM frame; the hand-object collision pair is off while held and comes back ``release_wait_s`` after a
release. The button toggles its light on each press of its spring cap; the scale reads the mass resting on it
from contact normal forces and is active at ``scale_active_kg`` or more.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable, Sequence
from typing import Any, Final

import numpy as np

from skills.collision_model import moving_arms
from skills.driver import (
    BASE_FRAME,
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
from skills.kinematics import SIDES, RobotKinematics, Side, chain_joint_names
from skills.trajectory import interpolate
from twin.sim.bullet import pb
from twin.sim.collision import first_collision
from twin.sim.config import TwinConfig
from twin.sim.scene import BASKET_WALL_M, SCALE_PLATE_HEIGHT_M, Scene

SPEECH_LOG = logging.getLogger("emdb.speech")

GRAVITY_M_S2: Final[float] = 9.81
POSITION_GAIN: Final[float] = 0.3
GRASP_MAX_FORCE_N: Final[float] = 200.0
BUTTON_SPRING_FORCE_N: Final[float] = 3.0
BUTTON_PRESSED_BELOW_M: Final[float] = -0.005
LIGHT_ON_RGBA: Final[tuple[float, ...]] = (1.0, 0.85, 0.1, 1.0)
LIGHT_OFF_RGBA: Final[tuple[float, ...]] = (0.25, 0.25, 0.25, 1.0)


def _hand_link(side: Side) -> str:
    return f"arm_{side}_7_joint"


class PyBulletDriver(DriverContextMixin):
    """A :class:`skills.driver.RobotDriver` over a PyBullet scene; starts connected.

    ``close`` disconnects the driver from the simulated robot (which stays as it is); ``connect`` resumes;
    :meth:`shutdown` ends the physics client itself.

    Args:
        scene: the built scene (robot, fixtures, fruits).
        config: twin settings (time step, control rate, tolerances, acceleration limits).
        kinematics: Pinocchio models of the robot (palm frames for the attach check).
    """

    def __init__(self, scene: Scene, config: TwinConfig, kinematics: RobotKinematics) -> None:
        self.scene = scene
        self.config = config
        self.kinematics = kinematics
        self._client = scene.client
        self._robot = scene.robot
        self._steps = 0
        self._connected = True
        self._stop = threading.Event()
        self._owner = threading.get_ident()
        self._held: dict[Side, tuple[str, int]] = {}
        self._pins: dict[str, int] = {}  # fruits an operator holds still in the air (scene control)
        self._collision_restore: list[tuple[float, int]] = []  # (time, body) pairs to re-enable with the hands
        self._light = False
        self._button_was_pressed = False
        self._listeners: list[list[Any]] = []  # [callback, period_s, next_due_s]
        self._limits = self._read_limits()
        self._motor_cache: dict[tuple[str, ...], tuple[list[int], list[float], list[float]]] = {}
        self._steps_per_control = max(1, round(1.0 / (config.control_rate_hz * config.time_step_s)))
        self._steps_per_monitor = max(1, round(1.0 / (config.monitor_rate_hz * config.time_step_s)))
        names = self.joint_names
        self._command(names, self._positions(names), np.zeros(len(names)))
        pb.setJointMotorControl2(scene.fixtures["button"], 0, pb.POSITION_CONTROL, targetPosition=0.0,
                                 force=BUTTON_SPRING_FORCE_N, physicsClientId=self._client)
        self._show_light()

    def _read_limits(self) -> JointLimits:
        names = tuple(self.scene.joint_index)
        infos = [pb.getJointInfo(self._robot, self.scene.joint_index[n], physicsClientId=self._client) for n in names]
        acceleration = self.config.acceleration
        return JointLimits(
            names, np.array([float(i[8]) for i in infos]), np.array([float(i[9]) for i in infos]),
            np.array([float(i[11]) for i in infos]), np.array([float(i[10]) for i in infos]),
            np.array([acceleration.prismatic_m_s2 if i[2] == pb.JOINT_PRISMATIC else acceleration.revolute_rad_s2
                      for i in infos]))

    # ------------------------------------------------------------------ lifecycle
    def connect(self, timeout_s: float = 5.0) -> None:
        """Connects to the simulated robot (immediate; idempotent).

        Raises:
            DriverDisconnected: the physics client was shut down.
        """
        if not pb.isConnected(self._client):
            raise DriverDisconnected("the twin's physics client was shut down; build a new world")
        self._connected = True

    def close(self) -> None:
        """Holds the current positions and disconnects the driver (the simulation keeps its state)."""
        if self._connected and pb.isConnected(self._client):
            self._hold()
        self._connected = False

    @property
    def is_connected(self) -> bool:
        """True while connected (and the physics client is alive)."""
        return self._connected and bool(pb.isConnected(self._client))

    def shutdown(self) -> None:
        """Closes the driver and disconnects the physics client."""
        self.close()
        if pb.isConnected(self._client):
            pb.disconnect(self._client)

    def _require(self) -> None:
        if not self.is_connected:
            raise DriverDisconnected("the twin driver is closed; call connect()")

    # ------------------------------------------------------------------ joints and time
    @property
    def joint_names(self) -> tuple[str, ...]:
        """All movable robot joints in PyBullet order."""
        return tuple(self.scene.joint_index)

    def _indices(self, names: Sequence[str]) -> list[int]:
        return [self.scene.joint_index[n] for n in known_joints(names, self.scene.joint_index, "the twin")]

    def _positions(self, names: Sequence[str]) -> Array:
        states = pb.getJointStates(self._robot, self._indices(names), physicsClientId=self._client)
        return np.array([s[0] for s in states], dtype=np.float64)

    def joint_state(self, names: Sequence[str] | None = None) -> JointState:
        """Measured positions, velocities and applied motor efforts, stamped with simulated time."""
        self._require()
        chosen = self.joint_names if names is None else tuple(names)
        states = pb.getJointStates(self._robot, self._indices(chosen), physicsClientId=self._client)
        return JointState(self.time_s(), BASE_FRAME, chosen, np.array([s[0] for s in states]),
                          np.array([s[1] for s in states]), np.array([s[3] for s in states]))

    def joint_limits(self, names: Sequence[str] | None = None) -> JointLimits:
        """URDF position, velocity and effort limits; acceleration limits from ``config.acceleration``."""
        chosen = self.joint_names if names is None else tuple(names)
        self._indices(chosen)
        return self._limits.subset(chosen)

    def time_s(self) -> float:
        """Simulated seconds since the driver was made (or since the time it continues, :meth:`continue_time`)."""
        return self._steps * self.config.time_step_s

    @property
    def step_count(self) -> int:
        """Physics steps taken so far (the simulated clock in steps)."""
        return self._steps

    def continue_time(self, steps: int) -> None:
        """Sets the simulated clock to ``steps`` physics steps, as a resumed run continues the clock of the run it
        resumes (its bag's stamps go on from there); the time listeners count from the new time."""
        if steps < self._steps:
            raise ValueError(f"continue_time(steps={steps}): the clock is at {self._steps} steps; it only moves on")
        self._steps = int(steps)
        for entry in self._listeners:
            entry[2] = self.time_s()

    @property
    def control_period_s(self) -> float:
        """Period of motor-target updates during execution."""
        return self._steps_per_control * self.config.time_step_s

    @property
    def monitor_period_s(self) -> float:
        """Period of contact, stop, goal and feedback checks during execution (and of device polling)."""
        return self._steps_per_monitor * self.config.time_step_s

    def _motor_setup(self, names: Sequence[str]) -> tuple[list[int], list[float], list[float]]:
        key = tuple(names)
        if key not in self._motor_cache:
            self._motor_cache[key] = (self._indices(key), [float(f) for f in self._limits.subset(key).effort],
                                      [POSITION_GAIN] * len(key))
        return self._motor_cache[key]

    def _command(self, names: Sequence[str], positions: Array, velocities: Array) -> None:
        indices, forces, gains = self._motor_setup(names)
        pb.setJointMotorControlArray(
            self._robot, indices, pb.POSITION_CONTROL, targetPositions=positions.tolist(),
            targetVelocities=velocities.tolist(), forces=forces, positionGains=gains, physicsClientId=self._client)

    def _hold(self) -> None:
        names = self.joint_names
        self._command(names, self._positions(names), np.zeros(len(names)))

    def advance(self, duration_s: float) -> None:
        """Steps the simulation for ``duration_s`` (rounded to whole steps, at least one), holding the targets."""
        self._require()
        self._step(max(1, round(duration_s / self.config.time_step_s)))

    def _step(self, steps: int) -> None:
        for _ in range(steps):
            pb.stepSimulation(physicsClientId=self._client)
            self._steps += 1
            if self._listeners:
                self._notify()
            if self._steps % self._steps_per_monitor == 0:
                self._poll_devices()

    def add_step_listener(self, listener: Callable[[float], None], rate_hz: float) -> None:
        """Calls ``listener(time_s)`` at ``rate_hz`` of simulated time while the simulation steps."""
        if not rate_hz > 0:
            raise ValueError(f"rate_hz={rate_hz!r}: expected a number > 0")
        self._listeners.append([listener, 1.0 / rate_hz, self.time_s()])

    def _notify(self) -> None:
        now = self.time_s()
        for entry in self._listeners:
            if now + 1e-9 >= entry[2]:
                entry[0](now)
                entry[2] += entry[1] * max(1, int((now - entry[2]) / entry[1]) + 1)

    # ------------------------------------------------------------------ trajectories
    def execute(self, trajectory: JointTrajectory, allowed_contacts: Sequence[str] = (),
                feedback: FeedbackCallback | None = None) -> TrajectoryResult:
        """Tracks ``trajectory`` (see the module docstring); returns how it ended."""
        self._require()
        names = trajectory.joint_names
        start_time = self.time_s()
        start = self._positions(names)
        self._stop.clear()

        def result(status: TrajectoryStatus, message: str) -> TrajectoryResult:
            return TrajectoryResult(status, names, self._positions(names) - trajectory.goal, message,
                                    self.time_s() - start_time)

        try:
            check_limits(trajectory, self._limits, start)
        except LimitViolation as violation:
            return result("refused_limit", str(violation))
        allowed = self._allowed_bodies(allowed_contacts)
        period = self.control_period_s
        end_s = trajectory.duration_s + trajectory.goal_time_tolerance_s
        tick = 0
        while True:
            for _ in range(max(1, self._steps_per_monitor // self._steps_per_control)):
                tick += 1
                desired, velocity = interpolate(trajectory, start, tick * period)
                self._command(names, desired, velocity)
                self._step(self._steps_per_control)
            elapsed = tick * period
            hit = self._contact(allowed)
            if hit:
                self._hold()
                return result("collision", hit)
            if self._stop.is_set():
                self._hold()
                return result("cancelled", "stopped by stop()")
            if feedback is not None:
                feedback(self.joint_state(names))
            if elapsed + 1e-9 >= trajectory.duration_s:
                error = self._positions(names) - trajectory.goal
                if np.all(np.abs(error) <= trajectory.goal_tolerance):
                    return result("reached", "")
                if elapsed + 1e-9 >= end_s:
                    worst = int(np.argmax(np.abs(error) / trajectory.goal_tolerance))
                    return result("timed_out", f"{names[worst]} is {error[worst]:+.4f} off its goal "
                                               f"{trajectory.goal_time_tolerance_s:.2f} s after the end")

    def stop(self) -> None:
        """Stops motion: a running ``execute`` returns ``cancelled``; when idle (owner thread) holds positions."""
        self._stop.set()
        if threading.get_ident() == self._owner and self.is_connected:
            self._hold()

    def _allowed_bodies(self, names: Sequence[str]) -> set[int]:
        return {self._body(n) for n in names if n in self.scene.fruits or n in self.scene.fixtures}

    def _contact(self, allowed: set[int]) -> str:
        held = {self._body(name) for name, _ in self._held.values()}
        for contact in pb.getContactPoints(bodyA=self._robot, physicsClientId=self._client):
            other = contact[2]
            if other == self._robot or other in allowed or other in held or contact[9] <= self.config.contact_force_n:
                continue
            link = pb.getJointInfo(self._robot, contact[3], physicsClientId=self._client)[12].decode() \
                if contact[3] >= 0 else "base"
            return f"{link} touched {self._name_of(other)} ({contact[9]:.1f} N)"
        return ""

    def _name_of(self, body: int) -> str:
        for name, (fruit, _) in self.scene.fruits.items():
            if fruit == body:
                return name
        return next((name for name, fixture in self.scene.fixtures.items() if fixture == body), f"body {body}")

    # ------------------------------------------------------------------ grasping
    def _body(self, name: str) -> int:
        if name in self.scene.fruits:
            return self.scene.fruits[name][0]
        return self.scene.fixtures[name]

    def palm(self, side: Side) -> tuple[Array, Array]:
        """Palm grasp point and normal of ``side`` from the measured joints (Pinocchio forward kinematics)."""
        chain = self.kinematics.chains[side]
        pose = chain.palm_pose(self._positions(chain_joint_names(side)))
        return np.array(pose.translation), np.array(pose.rotation[:, 0])

    def attach(self, side: Side, object_name: str) -> GraspResult:
        """Closes ``side``'s hand on the fruit if it lies in the power-grasp position (within the tolerance)."""
        if not self.is_connected:
            return GraspResult("disconnected", side, object_name, float("nan"), "the twin driver is closed")
        if object_name not in self.scene.fruits:
            return GraspResult("not_graspable", side, object_name, float("nan"), f"{object_name} is not a fruit")
        if side in self._held:
            if self._held[side][0] == object_name:
                return GraspResult("attached", side, object_name, 0.0)
            return GraspResult("hand_busy", side, object_name, float("nan"),
                               f"the {side} hand holds {self._held[side][0]}")
        found = next(d for d in self.detect() if d.name == object_name)
        point, normal = self.palm(side)
        distance = grasp_distance_m(point, normal, found)
        if distance > self.config.attach_tolerance_m:
            return GraspResult("too_far", side, object_name, distance,
                               f"{object_name} is {distance * 1000:.0f} mm from the {side} palm's grasp position "
                               f"(at most {self.config.attach_tolerance_m * 1000:.0f} mm)")
        for other in SIDES:
            if self.held_object(other) == object_name:
                self._drop_constraint(other)
        if object_name in self._pins:
            pb.removeConstraint(self._pins.pop(object_name), physicsClientId=self._client)
        body = self._body(object_name)
        pb.resetBasePositionAndOrientation(body, list(held_centre_m(point, normal, found)),
                                           list(found.orientation_xyzw), physicsClientId=self._client)
        self._hold_object(side, object_name)
        return GraspResult("attached", side, object_name, distance)

    def restore_grasp(self, side: Side, object_name: str) -> None:
        """Makes ``side``'s hand hold fruit ``name`` where it is now, without the grasp check (scene control:
        restoring a saved state whose fruit pose already is the held one)."""
        self._require()
        if object_name in self._pins:
            pb.removeConstraint(self._pins.pop(object_name), physicsClientId=self._client)
        self._hold_object(side, object_name)

    def _hold_object(self, side: Side, object_name: str) -> None:
        body = self._body(object_name)
        link = self.scene.joint_index[_hand_link(side)]
        hand = pb.getLinkState(self._robot, link, computeForwardKinematics=True, physicsClientId=self._client)
        obj_p, obj_q = pb.getBasePositionAndOrientation(body, physicsClientId=self._client)
        inv_p, inv_q = pb.invertTransform(hand[0], hand[1])
        rel_p, rel_q = pb.multiplyTransforms(inv_p, inv_q, obj_p, obj_q)
        constraint = pb.createConstraint(self._robot, link, body, -1, pb.JOINT_FIXED, [0, 0, 0], rel_p, [0, 0, 0],
                                         rel_q, [0, 0, 0, 1], physicsClientId=self._client)
        pb.changeConstraint(constraint, maxForce=GRASP_MAX_FORCE_N, physicsClientId=self._client)
        for hand_side in SIDES:
            self._set_hand_collision(hand_side, body, enabled=False)
        self._collision_restore = [(t, b) for t, b in self._collision_restore if b != body]
        self._held[side] = (object_name, constraint)

    def _drop_constraint(self, side: Side) -> str | None:
        if side not in self._held:
            return None
        name, constraint = self._held.pop(side)
        pb.removeConstraint(constraint, physicsClientId=self._client)
        return name

    def release(self, side: Side) -> str | None:
        """Removes ``side``'s grasp; the hand collides with the object again after the release wait."""
        self._require()
        name = self._drop_constraint(side)
        if name is not None:
            self._collision_restore.append((self.time_s() + self.config.motion.release_wait_s, self._body(name)))
        return name

    def held_object(self, side: Side) -> str | None:
        """Name of the object ``side`` holds, or None."""
        held = self._held.get(side)
        return None if held is None else held[0]

    def _set_hand_collision(self, side: Side, body: int, enabled: bool) -> None:
        for joint in (f"arm_{side}_6_joint", _hand_link(side)):
            pb.setCollisionFilterPair(self._robot, body, self.scene.joint_index[joint], -1, int(enabled),
                                      physicsClientId=self._client)

    # ------------------------------------------------------------------ devices
    def _poll_devices(self) -> None:
        now = self.time_s()
        if self._collision_restore:
            due = [b for t, b in self._collision_restore if t <= now]
            self._collision_restore = [(t, b) for t, b in self._collision_restore if t > now]
            held = {self._body(name) for name, _ in self._held.values()}
            for body in due:
                if body not in held:
                    for side in SIDES:
                        self._set_hand_collision(side, body, enabled=True)
        cap = pb.getJointState(self.scene.fixtures["button"], 0, physicsClientId=self._client)[0]
        pressed = cap < BUTTON_PRESSED_BELOW_M
        if pressed and not self._button_was_pressed:
            self._light = not self._light
            self._show_light()
        self._button_was_pressed = pressed

    def _show_light(self) -> None:
        pb.changeVisualShape(self.scene.fixtures["button"], 1, rgbaColor=LIGHT_ON_RGBA if self._light
                             else LIGHT_OFF_RGBA, physicsClientId=self._client)

    def button_light(self) -> bool:
        """Whether the light is on."""
        self._require()
        return self._light

    def set_button_light(self, on: bool) -> None:
        """Sets the light (scene control for resets; a real button has no such input)."""
        self._light = on
        self._show_light()

    def scale_mass_kg(self) -> float:
        """Sum of contact normal forces on the scale from bodies other than the table, divided by g."""
        table = self.scene.fixtures["table"]
        contacts = pb.getContactPoints(bodyA=self.scene.fixtures["scale"], physicsClientId=self._client)
        return float(sum(c[9] for c in contacts if c[2] != table)) / GRAVITY_M_S2

    def scale_reading(self) -> ScaleReading:
        """The load cell's mass and whether it is at least ``scale_active_kg``."""
        self._require()
        mass = self.scale_mass_kg()
        return ScaleReading(self.time_s(), mass, mass >= self.config.scale_active_kg)

    # ------------------------------------------------------------------ perception
    def detect(self) -> tuple[Detection, ...]:
        """Ground-truth detections of fruits and fixtures (the twin's perfect camera), stamped now."""
        self._require()
        scene = self.scene
        stamp = self.time_s()
        found: list[Detection] = []
        for name, (body, spec) in scene.fruits.items():
            position, orientation = pb.getBasePositionAndOrientation(body, physicsClientId=self._client)
            found.append(Detection(name, "fruit", np.array(position), np.array(orientation), spec.size_m,
                                   spec.height_m, stamp))
        identity = np.array([0.0, 0.0, 0.0, 1.0])
        z_table = scene.table_top_z_m
        fixtures: tuple[tuple[str, ObjectKind, float, float, float], ...] = (
            ("scale", "scale", z_table + SCALE_PLATE_HEIGHT_M / 2, scene.layout.scale_size_m, SCALE_PLATE_HEIGHT_M),
            ("basket_accept", "basket_accept", scene.basket_floor_z_m + BASKET_WALL_M / 2, 0.24, BASKET_WALL_M),
            ("basket_reject", "basket_reject", scene.basket_floor_z_m + BASKET_WALL_M / 2, 0.24, BASKET_WALL_M),
            ("button", "button", (z_table + scene.button_top_z_m) / 2, 0.05, scene.button_top_z_m - z_table),
        )
        for name, kind, z, size, height in fixtures:
            x, y = scene.fixture_xy_m[name]
            found.append(Detection(name, kind, np.array([x, y, z]), identity, size, height, stamp))
        return tuple(found)

    # ------------------------------------------------------------------ collision checks
    def check_collision(self, names: Sequence[str], positions: Array, allowed: Sequence[str] = ()) -> str:
        """Sets the candidate joints, checks the arms they move (both when the torso moves) against fixtures, the
        body and each other, and restores the joints."""
        self._require()
        indices = self._indices(names)
        saved = pb.getJointStates(self._robot, indices, physicsClientId=self._client) if indices else []
        moving = moving_arms(names, positions, [state[0] for state in saved])
        for index, value in zip(indices, positions, strict=True):
            pb.resetJointState(self._robot, index, float(value), physicsClientId=self._client)
        try:
            held = tuple(name for name, _ in self._held.values())
            return first_collision(self.scene, moving, (*allowed, *held), self.config.motion.collision_tolerance_m,
                                   self.config.motion.clearance_m)
        finally:
            for index, state in zip(indices, saved, strict=True):
                pb.resetJointState(self._robot, index, state[0], state[1], physicsClientId=self._client)

    # ------------------------------------------------------------------ speech and scene control
    def say(self, text: str) -> None:
        """Logs ``text`` to the ``emdb.speech`` logger when speech echo is on (the twin has no speaker)."""
        self._require()
        if self.config.echo_speech:
            SPEECH_LOG.info("[TIAGo] %s", text)

    def reset_joints(self, names: Sequence[str], positions: Array) -> None:
        """Teleports the named joints (zero velocity) and holds them there (scene control, not a robot skill)."""
        for index, value in zip(self._indices(names), positions, strict=True):
            pb.resetJointState(self._robot, index, float(value), physicsClientId=self._client)
        self._command(names, np.asarray(positions, dtype=np.float64), np.zeros(len(names)))

    def read_joints(self, names: Sequence[str]) -> Array:
        """Measured positions of ``names`` (scene control and tests; skills use :meth:`joint_state`)."""
        return self._positions(names)

    def pin(self, name: str) -> None:
        """Holds fruit ``name`` still where it is until a hand grasps it (scene control: an operator's hand)."""
        body = self._body(name)
        position, orientation = pb.getBasePositionAndOrientation(body, physicsClientId=self._client)
        self._pins[name] = pb.createConstraint(body, -1, -1, -1, pb.JOINT_FIXED, [0, 0, 0], [0, 0, 0], position,
                                               [0, 0, 0, 1], orientation, physicsClientId=self._client)

    def unpin(self, name: str) -> None:
        """Lets go of fruit ``name`` if an operator's hand holds it still (no-op otherwise)."""
        if name in self._pins:
            pb.removeConstraint(self._pins.pop(name), physicsClientId=self._client)

    def release_all(self) -> None:
        """Drops every grasp and pin immediately and restores hand collisions (scene control for resets)."""
        for constraint in self._pins.values():
            pb.removeConstraint(constraint, physicsClientId=self._client)
        self._pins.clear()
        for side in SIDES:
            name = self._drop_constraint(side)
            if name is not None and name in self.scene.fruits:
                for hand in SIDES:
                    self._set_hand_collision(hand, self._body(name), enabled=True)
        self._collision_restore.clear()
