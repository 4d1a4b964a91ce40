"""The PyBullet body of TIAGo++: implements :class:`skills.driver.RobotDriver` on a built :class:`Scene`.

Position control follows ``sim-stack.md``: force ``max(effort, 20) x 2`` and position gain 0.3 (the 3 Nm wrist
otherwise sags). Grasps are fixed constraints expressed in the hand link's COM frame; the hand-object collision
pair is off while held and comes back ``release_wait_s`` after a release. The button toggles its light on each
press of its spring cap; the scale reads the mass resting on it from contact normal forces.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from typing import Any, Final

import numpy as np
import numpy.typing as npt

from skills.driver import Detection, ObjectKind
from skills.kinematics import SIDES, Side
from twin.sim.bullet import pb
from twin.sim.collision import first_collision
from twin.sim.config import TwinConfig
from twin.sim.scene import BASKET_WALL_M, SCALE_PLATE_HEIGHT_M, Scene

SPEECH_LOG = logging.getLogger("emdb.speech")

GRAVITY_M_S2: Final[float] = 9.81
MIN_FORCE_N: Final[float] = 20.0
POSITION_GAIN: Final[float] = 0.3
GRASP_MAX_FORCE_N: Final[float] = 200.0
BUTTON_SPRING_FORCE_N: Final[float] = 3.0
BUTTON_PRESSED_BELOW_M: Final[float] = -0.005
LIGHT_ON_RGBA: Final[tuple[float, ...]] = (1.0, 0.85, 0.1, 1.0)
LIGHT_OFF_RGBA: Final[tuple[float, ...]] = (0.25, 0.25, 0.25, 1.0)


def _hand_link(side: Side) -> str:
    return f"arm_{side}_7_joint"


class PyBulletDriver:
    """A :class:`RobotDriver` over a PyBullet scene.

    Args:
        scene: the built scene (robot, fixtures, fruits).
        config: twin settings (time step, motion tolerances).
    """

    def __init__(self, scene: Scene, config: TwinConfig) -> None:
        self.scene = scene
        self.config = config
        self._client = scene.client
        self._robot = scene.robot
        self._steps = 0
        self._held: dict[Side, tuple[str, int]] = {}
        self._collision_restore: list[tuple[float, int]] = []  # (time, body) pairs to re-enable with the hands
        self._light = False
        self._button_was_pressed = False
        self._listeners: list[list[Any]] = []  # [callback, period_s, next_due_s]
        infos = {name: pb.getJointInfo(self._robot, index, physicsClientId=self._client)
                 for name, index in scene.joint_index.items()}
        self._lower = {name: float(info[8]) for name, info in infos.items()}
        self._upper = {name: float(info[9]) for name, info in infos.items()}
        self._force = {name: max(float(info[10]), MIN_FORCE_N) * 2.0 for name, info in infos.items()}
        self._steps_per_control = max(1, round(1.0 / (config.motion.control_rate_hz * config.time_step_s)))
        names = tuple(scene.joint_index)
        self.command_joints(names, self.read_joints(names))
        pb.setJointMotorControl2(scene.fixtures["button"], 0, pb.POSITION_CONTROL, targetPosition=0.0,
                                 force=BUTTON_SPRING_FORCE_N, physicsClientId=self._client)
        self._show_light()

    # ------------------------------------------------------------------ joints and time
    @property
    def joint_names(self) -> tuple[str, ...]:
        """All movable robot joints in PyBullet order."""
        return tuple(self.scene.joint_index)

    def joint_limits(self, names: Sequence[str]) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Returns (lower, upper) limits of the named joints."""
        return (np.array([self._lower[n] for n in names]), np.array([self._upper[n] for n in names]))

    def read_joints(self, names: Sequence[str]) -> npt.NDArray[np.float64]:
        """Returns measured joint positions."""
        indices = [self.scene.joint_index[n] for n in names]
        states = pb.getJointStates(self._robot, indices, physicsClientId=self._client)
        return np.array([s[0] for s in states], dtype=np.float64)

    def command_joints(self, names: Sequence[str], positions: npt.NDArray[np.float64]) -> None:
        """Sets position targets (clipped to the joint limits)."""
        lower, upper = self.joint_limits(names)
        targets = np.clip(np.asarray(positions, dtype=np.float64), lower, upper)
        pb.setJointMotorControlArray(self._robot, [self.scene.joint_index[n] for n in names], pb.POSITION_CONTROL,
                                     targetPositions=list(targets), forces=[self._force[n] for n in names],
                                     positionGains=[POSITION_GAIN] * len(names), physicsClientId=self._client)

    def advance(self, duration_s: float) -> None:
        """Steps the simulation for ``duration_s`` (rounded to whole steps, at least one)."""
        steps = max(1, round(duration_s / self.config.time_step_s))
        for step in range(steps):
            pb.stepSimulation(physicsClientId=self._client)
            self._steps += 1
            if self._listeners:
                self._notify()
            if step % self._steps_per_control == 0 or step == steps - 1:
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

    def time_s(self) -> float:
        """Simulated seconds since the driver was made."""
        return self._steps * self.config.time_step_s

    @property
    def control_period_s(self) -> float:
        """Period of joint-target updates."""
        return self._steps_per_control * self.config.time_step_s

    # ------------------------------------------------------------------ grasping
    def _body(self, name: str) -> int:
        if name in self.scene.fruits:
            return self.scene.fruits[name][0]
        return self.scene.fixtures[name]

    def attach(self, side: Side, object_name: str) -> bool:
        """Fixes ``object_name`` to ``side``'s hand where it is now (taking it from the other hand if needed)."""
        if object_name not in self.scene.fruits:
            return False
        for other in SIDES:
            if self.held_object(other) == object_name:
                self._drop_constraint(other)
        if side in self._held:
            return False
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
        return True

    def _drop_constraint(self, side: Side) -> str | None:
        if side not in self._held:
            return None
        name, constraint = self._held.pop(side)
        pb.removeConstraint(constraint, physicsClientId=self._client)
        return name

    def release(self, side: Side) -> str | None:
        """Removes ``side``'s grasp; the hand collides with the object again after the release wait."""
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

    # ------------------------------------------------------------------ perception
    def detect(self) -> tuple[Detection, ...]:
        """Ground-truth detections of fruits and fixtures (the twin's perfect ceiling camera)."""
        scene = self.scene
        found: list[Detection] = []
        for name, (body, spec) in scene.fruits.items():
            position, orientation = pb.getBasePositionAndOrientation(body, physicsClientId=self._client)
            found.append(Detection(name, "fruit", np.array(position), np.array(orientation), spec.size_m,
                                   spec.height_m))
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
            found.append(Detection(name, kind, np.array([x, y, z]), identity, size, height))
        return tuple(found)

    # ------------------------------------------------------------------ collision checks
    def collision(self, names: Sequence[str], positions: npt.NDArray[np.float64],
                  allowed: Sequence[str] = ()) -> str:
        """Sets the candidate joints, checks the moving arms against fixtures, the body and each other, restores."""
        indices = [self.scene.joint_index[n] for n in names]
        saved = pb.getJointStates(self._robot, indices, physicsClientId=self._client)
        for index, value in zip(indices, positions, strict=True):
            pb.resetJointState(self._robot, index, float(value), physicsClientId=self._client)
        moving = tuple(side for side in SIDES if any(n.startswith(f"arm_{side}_") for n in names))
        try:
            return first_collision(self.scene, moving, allowed, self.config.motion.collision_tolerance_m)
        finally:
            for index, state in zip(indices, saved, strict=True):
                pb.resetJointState(self._robot, index, state[0], state[1], physicsClientId=self._client)

    # ------------------------------------------------------------------ speech and scene control
    def say(self, text: str) -> None:
        """Logs ``text`` to the ``emdb.speech`` logger when speech echo is on (the twin has no speaker)."""
        if self.config.echo_speech:
            SPEECH_LOG.info("[TIAGo] %s", text)

    def reset_joints(self, names: Sequence[str], positions: npt.NDArray[np.float64]) -> None:
        """Teleports the named joints (zero velocity) and holds them there (scene control, not a robot skill)."""
        for name, value in zip(names, positions, strict=True):
            pb.resetJointState(self._robot, self.scene.joint_index[name], float(value), physicsClientId=self._client)
        self.command_joints(names, np.asarray(positions, dtype=np.float64))

    def release_all(self) -> None:
        """Drops every grasp immediately and restores hand collisions (scene control for resets)."""
        for side in SIDES:
            name = self._drop_constraint(side)
            if name is not None and name in self.scene.fruits:
                for hand in SIDES:
                    self._set_hand_collision(hand, self._body(name), enabled=True)
        self._collision_restore.clear()

    def close(self) -> None:
        """Disconnects the physics client."""
        if pb.isConnected(self._client):
            pb.disconnect(self._client)
