"""``emdb serve``: the PyBullet twin as a ROS 2 robot on Zenoh (keys as zenoh-bridge-ros2dds lays them out).

The server subscribes each controller's ``<controller>/joint_trajectory`` and publishes ``joint_states``,
``clock``, each controller's ``controller_state``, ``tf`` (every link in ``base_footprint``), the objects'
``perception/detections`` (``vision_msgs/Detection3DArray``), ``scale/reading`` and ``button/light``; it answers
``tf_static`` and ``robot_description`` queries (what the bridge's cache of a transient-local topic answers) and
the services of :mod:`skills.wire.keys` (``emdb/...``). Lockstep clock (the default): simulated time advances only
when a client calls ``emdb/lockstep/step``, so a run is reproducible; realtime: a thread steps the physics at wall
clock pace. Malformed or unexpected messages are logged and counted (:attr:`RobotServer.stats`), never raised.
"""

from __future__ import annotations

import logging
import threading
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Final, Literal

import numpy as np

from skills.driver import BASE_FRAME, Detection, JointState
from skills.errors import SkillsConfigError
from skills.kinematics import SIDES, Side
from skills.pick_place import MIN_WEIGHED_KG
from skills.wire import convert, keys
from skills.wire import messages as m
from skills.wire.messages import MalformedMessage, decode, encode, message_class
from skills.wire.session import DEFAULT_ENDPOINT, Credentials, require_auth_off_loopback, zenoh_config
from twin.errors import ConfigError
from twin.sim.bullet import pb
from twin.sim.embodied import EmbodiedWorld
from twin.sim.scene import FruitSpec, capture_frame, remove_fruits, spawn_fruit
from twin.wire.controllers import SimulatedController

LOG = logging.getLogger("emdb.wire")

ClockMode = Literal["lockstep", "realtime"]
CLOCK_MODES: Final[tuple[str, ...]] = ("lockstep", "realtime")


@dataclass(frozen=True)
class ServeConfig:
    """Settings of ``emdb serve``.

    Attributes:
        listen: the endpoint to listen on (loopback by default; others need ``credentials.dictionary_file``).
        clock: ``lockstep`` (time advances with the clients' step calls) or ``realtime``.
        state_rate_hz: rate of ``joint_states``, ``clock`` and controller states in simulated time.
        perception_rate_hz: rate of ``tf``, detections, scale and light in simulated time.
        credentials: authentication of connecting peers.
        scale_active_kg: mass at or above which ``scale/reading`` says the scale is active.
    """

    listen: str = DEFAULT_ENDPOINT
    clock: ClockMode = "lockstep"
    state_rate_hz: float = 60.0
    perception_rate_hz: float = 10.0
    credentials: Credentials = field(default_factory=Credentials)
    scale_active_kg: float = MIN_WEIGHED_KG

    def __post_init__(self) -> None:
        if self.clock not in CLOCK_MODES:
            raise ConfigError(f"serve.clock={self.clock!r}: expected one of {', '.join(CLOCK_MODES)}")
        for name in ("state_rate_hz", "perception_rate_hz", "scale_active_kg"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not value > 0:
                raise ConfigError(f"serve.{name}={value!r}: expected a number > 0")
        try:
            require_auth_off_loopback(self.listen, self.credentials)
        except SkillsConfigError as error:
            raise ConfigError(str(error)) from error


class RobotServer:
    """Serves one :class:`EmbodiedWorld`'s body on Zenoh.

    Args:
        world: the twin (its scene, PyBullet driver, skill context for the operator's ``home``).
        config: server settings.
    """

    def __init__(self, world: EmbodiedWorld, config: ServeConfig) -> None:
        self.world = world
        self.driver = world.driver
        self.config = config
        self.stats: Counter[str] = Counter()
        self._lock = threading.RLock()
        self._session: Any = None
        self._handles: list[Any] = []
        self._publishers: dict[str, Any] = {}
        self._dt = world.twin_config.time_step_s
        self._steps_per_control = max(1, round(self.driver.control_period_s / self._dt))
        names = self.driver.joint_names
        measured = dict(zip(names, self.driver.read_joints(names), strict=True))
        self.controllers = {
            name: SimulatedController(name, joints, np.array([measured.get(j, 0.0) for j in joints]))
            for name, joints in keys.CONTROLLERS.items()}
        self._physical = {name: all(j in measured for j in c.joints) for name, c in self.controllers.items()}
        self._next_state_s = 0.0
        self._next_perception_s = 0.0
        self._previous_q = self.driver.read_joints(names)
        self._previous_t = self.driver.time_s()

    # ------------------------------------------------------------------ lifecycle
    def start(self) -> None:
        """Opens the Zenoh session on :attr:`ServeConfig.listen` and declares every key."""
        import zenoh

        try:
            self._session = zenoh.open(zenoh_config("peer", listen=(self.config.listen,),
                                                    credentials=self.config.credentials))
        except zenoh.ZError as error:
            raise ConfigError(f"cannot listen on {self.config.listen}: {error}") from error
        session = self._session
        for key in (keys.JOINT_STATES, keys.CLOCK, keys.TF, keys.DETECTIONS, keys.SCALE, keys.BUTTON_LIGHT,
                    *(keys.controller_state_key(c) for c in self.controllers)):
            self._publishers[key] = session.declare_publisher(key)
        for controller in self.controllers:
            self._handles.append(session.declare_subscriber(
                keys.trajectory_key(controller), self._trajectory_handler(controller)))
        services: dict[str, Callable[[bytes], bytes]] = {
            keys.STEP: self._on_step, keys.GRASP: self._on_grasp, keys.COLLISION_CHECK: self._on_collision,
            keys.SAY: self._on_say, keys.SCENE: self._on_scene, keys.ROBOT_DESCRIPTION: self._on_description,
            keys.TF_STATIC: self._on_tf_static}
        for key, service in services.items():
            self._handles.append(session.declare_queryable(key, self._query_handler(key, service)))
        with self._lock:
            self._publish_all()
        LOG.info("serving the twin on %s (%s clock)", self.config.listen, self.config.clock)

    def serve(self, stop: threading.Event) -> None:
        """Serves until ``stop`` is set: lockstep answers queries only; realtime also steps at wall-clock pace."""
        period = self._steps_per_control * self._dt
        next_wall = time.monotonic()
        while not stop.is_set():
            if self.config.clock == "lockstep":
                stop.wait(0.2)
                continue
            with self._lock:
                self.step(period)
            next_wall += period
            delay = next_wall - time.monotonic()
            if delay > 0:
                stop.wait(delay)
            else:
                next_wall = time.monotonic()

    def close(self) -> None:
        """Undeclares everything and closes the session (the world stays open)."""
        for handle in self._handles:
            handle.undeclare()
        self._handles.clear()
        if self._session is not None:
            self._session.close()
            self._session = None

    # ------------------------------------------------------------------ time
    def step(self, duration_s: float) -> None:
        """Advances the physics ``duration_s`` (whole physics steps) with the controllers, publishing as due."""
        remaining = max(0, round(duration_s / self._dt))
        while remaining > 0:
            count = min(self._steps_per_control, remaining)
            target_s = self.driver.time_s() + count * self._dt
            self._command(target_s)
            self.driver.advance(count * self._dt)
            remaining -= count
            now = self.driver.time_s()
            if now + 1e-9 >= self._next_state_s:
                self._publish_state()
            if now + 1e-9 >= self._next_perception_s:
                self._publish_perception()
        self._publish_all()

    def _command(self, target_s: float) -> None:
        for name, controller in self.controllers.items():
            if controller.active is None or not self._physical[name]:
                if controller.active is not None:
                    controller.update(target_s)
                continue
            self.driver.command_joints(controller.joints, controller.update(target_s))

    # ------------------------------------------------------------------ publishing
    def _put(self, key: str, message: object, type_name: str) -> None:
        self._publishers[key].put(encode(message, type_name))

    def joint_state(self) -> JointState:
        """The measured state of every movable joint (velocities from the last two published samples)."""
        names = self.driver.joint_names
        now = self.driver.time_s()
        positions = self.driver.read_joints(names)
        dt = now - self._previous_t
        velocity = (positions - self._previous_q) / dt if dt > 0 else np.zeros(len(names))
        return JointState(now, BASE_FRAME, names, positions, velocity, np.zeros(len(names)))

    def _publish_state(self) -> None:
        state = self.joint_state()
        self._previous_q, self._previous_t = state.positions, state.stamp_s
        self._put(keys.JOINT_STATES, convert.joint_state_msg(state), m.JOINT_STATE)
        self._put(keys.CLOCK, message_class(m.CLOCK)(clock=convert.ros_time(state.stamp_s)), m.CLOCK)
        measured = dict(zip(state.names, state.positions, strict=True))
        speed = dict(zip(state.names, state.velocities, strict=True))
        for name, controller in self.controllers.items():
            feedback = np.array([measured.get(j, r) for j, r in zip(controller.joints, controller.reference,
                                                                   strict=True)])
            velocity = np.array([speed.get(j, 0.0) for j in controller.joints])
            self._put(keys.controller_state_key(name), convert.controller_state_msg(
                state.stamp_s, controller.joints, controller.reference, feedback, velocity), m.CONTROLLER_STATE)
        self._next_state_s = state.stamp_s + 1.0 / self.config.state_rate_hz

    def detections(self) -> tuple[Detection, ...]:
        """What perception sees now, stamped with the robot time."""
        now = self.driver.time_s()
        return tuple(Detection(d.name, d.kind, d.position_m, d.orientation_xyzw, d.size_m, d.height_m, now,
                               d.frame_id) for d in self.driver.detect())

    def _publish_perception(self) -> None:
        now = self.driver.time_s()
        self._put(keys.DETECTIONS, convert.detections_msg(self.detections(), now), m.DETECTIONS)
        mass = self.driver.scale_mass_kg()
        active = mass >= self.config.scale_active_kg
        self._put(keys.SCALE, message_class(m.SCALE_READING)(header=convert.header(now), mass_kg=mass,
                                                            active=active), m.SCALE_READING)
        self._put(keys.BUTTON_LIGHT, message_class(m.BOOL)(data=self.driver.button_light()), m.BOOL)
        self._put(keys.TF, self._tf(), m.TF_MESSAGE)
        self._next_perception_s = now + 1.0 / self.config.perception_rate_hz

    def _publish_all(self) -> None:
        self._publish_state()
        self._publish_perception()

    def _tf(self) -> Any:
        frame = capture_frame(self.world.scene, self.driver.time_s())
        robot_links = [n.replace("_joint", "_link") for n in frame.joint_names]
        return _tf_message({link: frame.poses[link] for link in robot_links}, frame.time_s)

    # ------------------------------------------------------------------ subscribers and services
    def _trajectory_handler(self, controller: str) -> Callable[[Any], None]:
        def handle(sample: Any) -> None:
            try:
                msg = decode(sample.payload.to_bytes(), m.JOINT_TRAJECTORY)
                points = convert.points_from_msg(msg)
            except (MalformedMessage, ValueError) as error:
                self._count("malformed", f"{keys.trajectory_key(controller)}: {error}")
                return
            with self._lock:
                start_s = convert.seconds(msg.header.stamp)
                problem = self.controllers[controller].accept(tuple(msg.joint_names), points, start_s,
                                                              self.driver.time_s())
            if problem:
                self._count("rejected", problem)
        return handle

    def _query_handler(self, key: str, service: Callable[[bytes], bytes]) -> Callable[[Any], None]:
        def handle(query: Any) -> None:
            payload = query.payload.to_bytes() if query.payload is not None else b""
            try:
                with self._lock:
                    reply = service(payload)
            except (MalformedMessage, ValueError, KeyError) as error:
                self._count("malformed", f"{key}: {error}")
                query.reply_err(str(error).encode())
                return
            query.reply(key, reply)
        return handle

    def _count(self, what: str, detail: str) -> None:
        self.stats[what] += 1
        LOG.warning("%s message #%d: %s", what, self.stats[what], detail)

    def _on_step(self, payload: bytes) -> bytes:
        request = decode(payload, m.STEP_REQUEST)
        duration = float(request.duration_s)
        if not np.isfinite(duration) or duration < 0:
            raise ValueError(f"step duration_s={duration!r}: expected a finite number >= 0")
        if self.config.clock == "lockstep":
            self.step(duration)
        else:
            self._publish_all()
        reply = message_class(m.STEP_REPLY)(clock=convert.ros_time(self.driver.time_s()), collision="")
        return encode(reply, m.STEP_REPLY)

    def _held(self) -> dict[Side, str]:
        return {side: self.driver.held_object(side) or "" for side in SIDES}

    def _on_grasp(self, payload: bytes) -> bytes:
        request = decode(payload, m.GRASP_REQUEST)
        side = request.side
        if side not in SIDES:
            raise ValueError(f"grasp side={side!r}: expected left or right")
        status, name = "", request.object_name
        if request.action == "attach":
            held = self.driver.held_object(side)
            if name not in self.world.scene.fruits:
                status = "not_graspable"
            elif held is not None and held != name:
                status = "hand_busy"
            else:
                status = "attached" if self.driver.attach(side, name) else "hand_busy"
        elif request.action == "release":
            name = self.driver.release(side) or ""
        elif request.action != "held":
            raise ValueError(f"grasp action={request.action!r}: expected attach, release or held")
        self._publish_all()
        held_now = self._held()
        reply = message_class(m.GRASP_REPLY)(status=status, object_name=name, distance_m=float("nan"), message="",
                                             left_held=held_now["left"], right_held=held_now["right"])
        return encode(reply, m.GRASP_REPLY)

    def _on_collision(self, payload: bytes) -> bytes:
        request = decode(payload, m.COLLISION_QUERY)
        names = tuple(request.names)
        unknown = [n for n in names if n not in self.driver.joint_names]
        if unknown or len(names) != len(request.positions):
            raise ValueError(f"check_collision: unknown joints {unknown} or {len(request.positions)} positions "
                             f"for {len(names)} joints")
        hit = self.driver.collision(names, np.array(request.positions, dtype=np.float64), tuple(request.allowed))
        return encode(message_class(m.STRING)(data=hit), m.STRING)

    def _on_say(self, payload: bytes) -> bytes:
        self.driver.say(decode(payload, m.STRING).data)
        return encode(message_class(m.STRING)(data=""), m.STRING)

    def _on_description(self, payload: bytes) -> bytes:
        from twin.sim.scene import robot_description

        return encode(message_class(m.STRING)(data=robot_description(self.world.twin_config.cache_dir)), m.STRING)

    def _on_tf_static(self, payload: bytes) -> bytes:
        identity = (np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]))
        return encode(_tf_message({BASE_FRAME: identity}, 0.0, parent="world"), m.TF_MESSAGE)

    # ------------------------------------------------------------------ the scene operator
    def _on_scene(self, payload: bytes) -> bytes:
        request = decode(payload, m.SCENE_REQUEST)
        op, values = request.op, [float(v) for v in request.values]
        text = ""
        if op == "home":
            self.world.experimenter.home()
        elif op == "remove_objects":
            self._remove(tuple(request.names) or None)
        elif op == "place_fruit":
            if len(values) != 5 or request.shape not in ("sphere", "cylinder"):
                raise ValueError("place_fruit: expected values [size_m, mass_kg, x, y, z] and shape sphere or "
                                 f"cylinder, got {values} and {request.shape!r}")
            spec = FruitSpec(request.shape, values[0], values[1])
            text = spawn_fruit(self.world.scene, spec, values[2:])
        elif op == "set_button_light":
            self.driver.set_button_light(bool(request.on))
        else:
            raise ValueError(f"scene op {op!r}: expected home, remove_objects, place_fruit or set_button_light")
        names = self.driver.joint_names
        measured = dict(zip(names, self.driver.read_joints(names), strict=True))
        for name, controller in self.controllers.items():
            if self._physical[name]:
                controller.hold(np.array([measured[j] for j in controller.joints]))
        self._publish_all()
        return encode(message_class(m.SCENE_REPLY)(ok=True, message="", text=text), m.SCENE_REPLY)

    def _remove(self, names: tuple[str, ...] | None) -> None:
        scene = self.world.scene
        doomed = set(scene.fruits if names is None else names)
        for side in SIDES:
            if self.driver.held_object(side) in doomed:
                self.driver.release_all()
        if names is None:
            remove_fruits(scene)
            return
        for name in doomed & set(scene.fruits):
            pb.removeBody(scene.fruits.pop(name)[0], physicsClientId=scene.client)


def _tf_message(poses: dict[str, tuple[Any, Any]], time_s: float, parent: str = BASE_FRAME) -> Any:
    classes = message_class
    transforms = []
    for child, (position, orientation) in poses.items():
        transform = classes("geometry_msgs/msg/Transform")(
            translation=classes("geometry_msgs/msg/Vector3")(x=float(position[0]), y=float(position[1]),
                                                             z=float(position[2])),
            rotation=classes("geometry_msgs/msg/Quaternion")(x=float(orientation[0]), y=float(orientation[1]),
                                                             z=float(orientation[2]), w=float(orientation[3])))
        transforms.append(classes("geometry_msgs/msg/TransformStamped")(
            header=convert.header(time_s, parent), child_frame_id=child, transform=transform))
    return classes(m.TF_MESSAGE)(transforms=transforms)
