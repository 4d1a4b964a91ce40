"""``emdb serve``: the PyBullet twin as a ROS 2 robot on Zenoh (keys as zenoh-bridge-ros2dds lays them out).

The server subscribes each controller's ``<controller>/joint_trajectory`` and publishes ``joint_states``,
``clock``, each controller's ``controller_state``, ``tf`` (every link in ``base_footprint``), the objects'
``perception/detections`` (``vision_msgs/Detection3DArray``), ``scale/reading`` and ``button/light``; it answers
``tf_static`` and ``robot_description`` queries (what the bridge's cache of a transient-local topic answers) and
the services of :mod:`skills.wire.keys` (``emdb/...``). Every sample and reply carries the state revision as its
Zenoh attachment, so a client can wait for the state published before a reply (Zenoh does not order a reply
after samples of other keys).

All physics runs in the thread that calls :meth:`RobotServer.serve`; Zenoh callbacks only queue work, except an
empty trajectory (ros2_control's "stop"), which calls the driver's thread-safe ``stop`` at once. Trajectory parts
published with the same header stamp on several controllers run as one trajectory through the twin's own
``PyBulletDriver.execute``, so a served run makes exactly the physics calls of an in-process one.

Clock ``lockstep`` (default): simulated time advances only inside the clients' ``emdb/lockstep/step`` and
``emdb/lockstep/execute`` calls (reproducible runs). ``realtime``: trajectories start when their parts arrive and
the physics is paced to the wall clock; between them the robot holds. Malformed or unexpected messages are logged
and counted (:attr:`RobotServer.stats`), never raised.
"""

from __future__ import annotations

import json
import logging
import queue
import threading
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Final, Literal

import numpy as np

from skills.driver import BASE_FRAME, JointState, JointTrajectory, TrajectoryPoint, TrajectoryResult
from skills.errors import DriverError, SkillsConfigError
from skills.kinematics import SIDES
from skills.trajectory import interpolate
from skills.wire import convert, keys
from skills.wire import messages as m
from skills.wire.messages import MalformedMessage, decode, encode, message_class
from skills.wire.session import DEFAULT_ENDPOINT, Credentials, require_auth_off_loopback, zenoh_config
from twin.errors import ConfigError, TwinError
from twin.sim.embodied import EmbodiedWorld
from twin.sim.scene import capture_frame
from twin.wire.scene_service import SceneService

LOG = logging.getLogger("emdb.wire")

ClockMode = Literal["lockstep", "realtime"]
CLOCK_MODES: Final[tuple[str, ...]] = ("lockstep", "realtime")
#: Realtime trajectories: the server only follows them (the client judges the goal), so tolerances are open.
OPEN_TOLERANCE: Final[float] = 1e9
#: Longest wait of a lockstep execute request for its trajectory parts (they travel as separate samples).
PARTS_TIMEOUT_S: Final[float] = 2.0


@dataclass(frozen=True)
class ServeConfig:
    """Settings of ``emdb serve``.

    Attributes:
        listen: the endpoint to listen on (loopback by default; others need ``credentials.dictionary_file``).
        clock: ``lockstep`` (time advances with the clients' step calls) or ``realtime``.
        perception_rate_hz: rate of ``tf``, detections, the setup's sensors and the controller states while the
            robot moves (simulated time); ``joint_states`` and ``clock`` go out at the driver's monitor rate
            during motion, and every state topic after each service call.
        credentials: authentication of connecting peers.
    """

    listen: str = DEFAULT_ENDPOINT
    clock: ClockMode = "lockstep"
    perception_rate_hz: float = 10.0
    credentials: Credentials = field(default_factory=Credentials)

    def __post_init__(self) -> None:
        if self.clock not in CLOCK_MODES:
            raise ConfigError(f"serve.clock={self.clock!r}: expected one of {', '.join(CLOCK_MODES)}")
        if isinstance(self.perception_rate_hz, bool) or not isinstance(self.perception_rate_hz, (int, float)) \
                or not self.perception_rate_hz > 0:
            raise ConfigError(f"serve.perception_rate_hz={self.perception_rate_hz!r}: expected a number > 0")
        try:
            require_auth_off_loopback(self.listen, self.credentials)
        except SkillsConfigError as error:
            raise ConfigError(str(error)) from error


@dataclass
class _Part:
    controller: str
    stamp_s: float
    names: tuple[str, ...]
    points: list[TrajectoryPoint]


class RobotServer:
    """Serves one :class:`EmbodiedWorld`'s body on Zenoh.

    Args:
        world: the twin (scene, driver, and the experimenter behind the scene service).
        config: server settings.
    """

    def __init__(self, world: EmbodiedWorld, config: ServeConfig) -> None:
        self.world = world
        self.driver = world.driver
        self.config = config
        self.scene_service = SceneService(world)
        self.stats: Counter[str] = Counter()
        self._work: queue.Queue[tuple[str, Any]] = queue.Queue()
        self._parts: dict[str, _Part] = {}
        self._parts_changed = threading.Condition()
        self._session: Any = None
        self._handles: list[Any] = []
        self._publishers: dict[str, Any] = {}
        self._moving: tuple[JointTrajectory, np.ndarray, float] | None = None
        self._next_perception_s = 0.0
        self._wall_origin: tuple[float, float] | None = None
        self._revision = 0  # counts the full state publications; replies carry the revision they follow

    # ------------------------------------------------------------------ lifecycle
    def start(self) -> None:
        """Opens the Zenoh session on :attr:`ServeConfig.listen` and declares every key.

        Raises:
            ConfigError: the endpoint cannot be listened on (in use, not an address of this machine).
        """
        import zenoh

        try:
            self._session = zenoh.open(zenoh_config("peer", listen=(self.config.listen,),
                                                    credentials=self.config.credentials))
        except zenoh.ZError as error:
            raise ConfigError(f"cannot listen on {self.config.listen}: {error}") from error
        session = self._session
        for key in (keys.JOINT_STATES, keys.CLOCK, keys.TF, keys.DETECTIONS, keys.SCALE, keys.BUTTON_LIGHT,
                    *(keys.controller_state_key(c) for c in keys.CONTROLLERS)):
            # Block rather than drop when the link is busy: a lockstep client reads the state right after a reply.
            self._publishers[key] = session.declare_publisher(key, congestion_control=zenoh.CongestionControl.BLOCK,
                                                              reliability=zenoh.Reliability.RELIABLE)
        for controller in keys.CONTROLLERS:
            self._handles.append(session.declare_subscriber(
                keys.trajectory_key(controller), self._trajectory_handler(controller)))
        lockstep = (keys.STEP, keys.EXECUTE) if self.config.clock == "lockstep" else ()
        for key in (*lockstep, keys.GRASP, keys.COLLISION_CHECK, keys.SAY, keys.SCENE, keys.ROBOT_DESCRIPTION,
                    keys.TF_STATIC):
            self._handles.append(session.declare_queryable(key, self._query_handler(key)))
        self._publish_all()
        LOG.info("serving the twin on %s (%s clock)", self.config.listen, self.config.clock)

    def serve(self, stop: threading.Event) -> None:
        """Runs the physics thread until ``stop`` is set: queued service calls and trajectories, in order.

        Lockstep: waits for work. Realtime: between trajectories holds and steps at wall-clock pace.
        """
        period = self.driver.monitor_period_s
        while not stop.is_set():
            try:
                kind, item = self._work.get(timeout=0.05 if self.config.clock == "lockstep" else 0.0)
            except queue.Empty:
                if self.config.clock == "realtime":
                    self.driver.advance(period)
                    self._pace()
                    self._publish_state()
                continue
            if kind == "query":
                self._answer(*item)
            elif kind == "trajectory":
                self._take_part(item)

    def close(self) -> None:
        """Undeclares everything and closes the session (the world stays open)."""
        for handle in self._handles:
            handle.undeclare()
        self._handles.clear()
        if self._session is not None:
            self._session.close()
            self._session = None

    def _pace(self) -> None:
        now_wall, now_sim = time.monotonic(), self.driver.time_s()
        if self._wall_origin is None:
            self._wall_origin = (now_wall, now_sim)
        ahead = (now_sim - self._wall_origin[1]) - (now_wall - self._wall_origin[0])
        if ahead > 0:
            time.sleep(ahead)
        elif ahead < -0.5:  # fell behind (a slow step): do not race to catch up
            self._wall_origin = (now_wall, now_sim)

    # ------------------------------------------------------------------ trajectories
    def _trajectory_handler(self, controller: str) -> Callable[[Any], None]:
        def handle(sample: Any) -> None:
            try:
                msg = decode(sample.payload.to_bytes(), m.JOINT_TRAJECTORY)
                part = _Part(controller, convert.seconds(msg.header.stamp), tuple(msg.joint_names),
                             convert.points_from_msg(msg))
            except (MalformedMessage, ValueError) as error:
                self._count("malformed", f"{keys.trajectory_key(controller)}: {error}")
                return
            unknown = [n for n in part.names if n not in keys.CONTROLLERS[controller]]
            if unknown:
                self._count("rejected", f"{keys.trajectory_key(controller)}: joints {unknown} are not its joints")
                return
            if not part.points:
                self.driver.stop()  # thread-safe: a running execute returns cancelled
            if self.config.clock == "lockstep":
                with self._parts_changed:
                    if part.points:
                        self._parts[controller] = part
                    else:
                        self._parts.pop(controller, None)
                    self._parts_changed.notify_all()
            else:
                self._work.put(("trajectory", part))
        return handle

    def _take_part(self, part: _Part) -> None:
        with self._parts_changed:
            if not part.points:
                self._parts.pop(part.controller, None)
                return
            self._parts[part.controller] = part
        if self.config.clock == "realtime":
            time.sleep(0.002)  # the other parts of a whole-body trajectory are right behind
            while True:
                try:
                    kind, item = self._work.get_nowait()
                except queue.Empty:
                    break
                if kind == "trajectory" and item.points and item.stamp_s == part.stamp_s:
                    with self._parts_changed:
                        self._parts[item.controller] = item
                else:
                    self._work.put((kind, item))
                    break
            names = tuple(n for p in self._parts.values() if p.stamp_s == part.stamp_s for n in p.names)
            self._run(part.stamp_s, names, np.full(len(names), OPEN_TOLERANCE), 0.0, ())

    def _merged(self, stamp_s: float, names: tuple[str, ...], tolerance: np.ndarray, time_tolerance_s: float,
                exact_times_s: tuple[float, ...] = ()) -> JointTrajectory:
        def parts() -> list[_Part]:
            return [p for p in self._parts.values() if abs(p.stamp_s - stamp_s) < 1e-6]

        with self._parts_changed:  # the parts may still be on their way when the execute request arrives
            self._parts_changed.wait_for(lambda: sorted(n for p in parts() for n in p.names) == sorted(names),
                                         timeout=PARTS_TIMEOUT_S)
            found = parts()
            for part in found:
                self._parts.pop(part.controller, None)
        have = [n for p in found for n in p.names]
        if sorted(have) != sorted(names):
            raise ValueError(f"execute: joints {list(names)} but the trajectory parts stamped {stamp_s:.6f} s "
                             f"cover {have}")
        times = [[pt.time_from_start_s for pt in p.points] for p in found]
        if any(t != times[0] for t in times):
            raise ValueError("execute: the controllers' parts have different point times")
        if exact_times_s:  # the same times unrounded (a Duration carries nanoseconds)
            if len(exact_times_s) != len(times[0]) or any(abs(a - b) > 1e-9 for a, b in zip(
                    exact_times_s, times[0], strict=True)):
                raise ValueError("execute: time_from_start_s does not match the published points' times")
            times = [list(exact_times_s)]
        index = {n: (p, p.names.index(n)) for p in found for n in p.names}

        def column(values: list[np.ndarray | None]) -> np.ndarray | None:
            if any(v is None for v in values):
                return None
            return np.array([v[index[n][1]] for v, n in zip(values, names, strict=True)])  # type: ignore[index]

        points = []
        for k, time_s in enumerate(times[0]):
            at = [index[n][0].points[k] for n in names]
            positions = column([p.positions for p in at])
            assert positions is not None
            points.append(TrajectoryPoint(time_s, positions, column([p.velocities for p in at]),
                                          column([p.accelerations for p in at])))
        return JointTrajectory(names, tuple(points), tolerance, time_tolerance_s)

    def _run(self, stamp_s: float, names: tuple[str, ...], tolerance: np.ndarray, time_tolerance_s: float,
             allowed: tuple[str, ...], exact_times_s: tuple[float, ...] = ()) -> TrajectoryResult:
        trajectory = self._merged(stamp_s, names, tolerance, time_tolerance_s, exact_times_s)
        self._moving = (trajectory, self.driver.joint_state(names).positions, self.driver.time_s())
        try:
            return self.driver.execute(trajectory, allowed, feedback=self._feedback)
        finally:
            self._moving = None
            self._publish_all()

    def _feedback(self, state: JointState) -> None:
        if self.config.clock == "realtime":
            self._pace()
        self._publish_state()
        if self.driver.time_s() + 1e-9 >= self._next_perception_s:
            self._publish_perception()

    # ------------------------------------------------------------------ publishing
    def _put(self, key: str, message: object, type_name: str) -> None:
        self._publishers[key].put(encode(message, type_name), attachment=self._stamp())

    def _stamp(self) -> bytes:
        """The Zenoh attachment of every sample and reply: the state revision (8 bytes, little-endian)."""
        return self._revision.to_bytes(8, "little")

    def _publish_state(self) -> None:
        state = self.driver.joint_state()
        self._put(keys.JOINT_STATES, convert.joint_state_msg(state), m.JOINT_STATE)
        self._put(keys.CLOCK, message_class(m.CLOCK)(clock=convert.ros_time(state.stamp_s)), m.CLOCK)

    def _publish_controllers(self, state: JointState) -> None:
        measured = dict(zip(state.names, state.positions, strict=True))
        speed = dict(zip(state.names, state.velocities, strict=True))
        reference = dict(measured)
        if self._moving is not None:
            trajectory, start, start_s = self._moving
            desired, _ = interpolate(trajectory, start, state.stamp_s - start_s)
            reference.update(zip(trajectory.joint_names, desired, strict=True))
        for name, joints in keys.CONTROLLERS.items():
            if not all(j in measured for j in joints):
                continue  # the twin's hands have no joints: attach and release are services
            self._put(keys.controller_state_key(name), convert.controller_state_msg(
                state.stamp_s, joints, np.array([reference[j] for j in joints]),
                np.array([measured[j] for j in joints]), np.array([speed[j] for j in joints])), m.CONTROLLER_STATE)

    def _publish_perception(self) -> None:
        now = self.driver.time_s()
        self._publish_controllers(self.driver.joint_state())
        self._put(keys.DETECTIONS, convert.detections_msg(self.driver.detect(), now), m.DETECTIONS)
        reading = self.driver.scale_reading()
        self._put(keys.SCALE, message_class(m.SCALE_READING)(header=convert.header(reading.stamp_s),
                                                            mass_kg=reading.mass_kg, active=reading.active),
                  m.SCALE_READING)
        self._put(keys.BUTTON_LIGHT, message_class(m.BOOL)(data=self.driver.button_light()), m.BOOL)
        frame = capture_frame(self.world.scene, now)
        links = [n.replace("_joint", "_link") for n in frame.joint_names]
        self._put(keys.TF, tf_message({link: frame.poses[link] for link in links}, now), m.TF_MESSAGE)
        self._next_perception_s = now + 1.0 / self.config.perception_rate_hz

    def _publish_all(self) -> None:
        self._revision += 1
        self._publish_state()
        self._publish_perception()

    # ------------------------------------------------------------------ services
    def _query_handler(self, key: str) -> Callable[[Any], None]:
        def handle(query: Any) -> None:
            self._work.put(("query", (key, query)))
        return handle

    def _answer(self, key: str, query: Any) -> None:
        payload = query.payload.to_bytes() if query.payload is not None else b""
        services: dict[str, Callable[[bytes], bytes]] = {
            keys.STEP: self._on_step, keys.EXECUTE: self._on_execute, keys.GRASP: self._on_grasp,
            keys.COLLISION_CHECK: self._on_collision, keys.SAY: self._on_say, keys.SCENE: self._on_scene,
            keys.ROBOT_DESCRIPTION: self._on_description, keys.TF_STATIC: self._on_tf_static}
        try:
            reply = services[key](payload)
        except (MalformedMessage, ValueError, KeyError, DriverError, TwinError) as error:
            self._count("malformed" if isinstance(error, MalformedMessage) else "refused", f"{key}: {error}")
            query.reply_err(str(error).encode())
        else:
            query.reply(key, reply, attachment=self._stamp())
        finally:
            query.drop()

    def _count(self, what: str, detail: str) -> None:
        self.stats[what] += 1
        LOG.warning("%s message #%d: %s", what, self.stats[what], detail)

    def _clock_reply(self) -> bytes:
        return encode(message_class(m.STEP_REPLY)(clock=convert.ros_time(self.driver.time_s())), m.STEP_REPLY)

    def _on_step(self, payload: bytes) -> bytes:
        duration = float(decode(payload, m.STEP_REQUEST).duration_s)
        if not np.isfinite(duration) or duration < 0:
            raise ValueError(f"step duration_s={duration!r}: expected a finite number >= 0")
        if self.config.clock == "lockstep" and duration > 0:
            self.driver.advance(duration)
        self._publish_all()
        return self._clock_reply()

    def _on_execute(self, payload: bytes) -> bytes:
        if self.config.clock != "lockstep":
            raise ValueError("execute: only a lockstep server executes on request (realtime: publish and wait)")
        request = decode(payload, m.EXECUTE_REQUEST)
        names = tuple(request.joint_names)
        result = self._run(convert.seconds(request.stamp), names, np.array(request.goal_tolerance, dtype=float),
                           float(request.goal_time_tolerance_s), tuple(request.allowed_contacts),
                           tuple(float(t) for t in request.time_from_start_s))
        reply = message_class(m.EXECUTE_REPLY)(
            status=result.status, message=result.message, final_error=np.asarray(result.final_error, dtype=float),
            duration_s=result.duration_s, clock=convert.ros_time(self.driver.time_s()))
        return encode(reply, m.EXECUTE_REPLY)

    def _on_grasp(self, payload: bytes) -> bytes:
        request = decode(payload, m.GRASP_REQUEST)
        side = request.side
        if side not in SIDES:
            raise ValueError(f"grasp side={side!r}: expected left or right")
        status, name, distance, message = "", str(request.object_name), float("nan"), ""
        if request.action == "attach":
            result = self.driver.attach(side, name)
            status, distance, message = result.status, result.distance_m, result.message
        elif request.action == "release":
            name = self.driver.release(side) or ""
        elif request.action != "held":
            raise ValueError(f"grasp action={request.action!r}: expected attach, release or held")
        if request.action != "held":
            self._publish_all()
        held = {s: self.driver.held_object(s) or "" for s in SIDES}
        reply = message_class(m.GRASP_REPLY)(status=status, object_name=name, distance_m=distance, message=message,
                                             left_held=held["left"], right_held=held["right"])
        return encode(reply, m.GRASP_REPLY)

    def _on_collision(self, payload: bytes) -> bytes:
        request = decode(payload, m.COLLISION_QUERY)
        hit = self.driver.check_collision(tuple(request.names), np.array(request.positions, dtype=np.float64),
                                          tuple(request.allowed))
        return encode(message_class(m.STRING)(data=hit), m.STRING)

    def _on_say(self, payload: bytes) -> bytes:
        self.driver.say(decode(payload, m.STRING).data)
        return encode(message_class(m.STRING)(data=""), m.STRING)

    def _on_description(self, payload: bytes) -> bytes:
        from twin.sim.scene import robot_description

        return encode(message_class(m.STRING)(data=robot_description(self.world.twin_config.cache_dir)), m.STRING)

    def _on_tf_static(self, payload: bytes) -> bytes:
        identity = (np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]))
        return encode(tf_message({BASE_FRAME: identity}, 0.0, parent="world"), m.TF_MESSAGE)

    def _on_scene(self, payload: bytes) -> bytes:
        request = decode(payload, m.SCENE_REQUEST)
        text = self.scene_service.handle(str(request.op), json.loads(request.text) if request.text else {})
        self._publish_all()
        return encode(message_class(m.SCENE_REPLY)(ok=True, message="", text=text), m.SCENE_REPLY)


def tf_message(poses: dict[str, tuple[Any, Any]], time_s: float, parent: str = BASE_FRAME) -> Any:
    """A ``tf2_msgs/TFMessage`` of ``child -> (position, quaternion xyzw)`` in ``parent``."""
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
