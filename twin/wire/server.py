"""``emdb serve``: the PyBullet twin as a ROS 2 robot on Zenoh (keys as zenoh-bridge-ros2dds lays them out).

The robot side is a stock TIAGo++'s: each controller's ``FollowJointTrajectory`` action
(``<controller>/follow_joint_trajectory/_action/{send_goal,get_result,cancel_goal}`` queryables, ``feedback`` and
``status`` publications; :mod:`twin.wire.goals` runs the goals) and its ``joint_trajectory`` topic, the speech
action ``tts``, the publications ``joint_states``, ``clock``, each controller's ``controller_state``, ``tf`` (the
parent -> child tree) and the objects' ``perception/detections`` (``vision_msgs/Detection3DArray``), the
transient-local ``robot_description`` and ``tf_static`` (a publication cache, as the bridge serves them) and
liveliness tokens. The lab beside it: ``lab/scale/reading``, ``lab/button/light``, ``lab/experimenter``. The
simulator's own controls: ``sim/step`` (lockstep), ``sim/pause`` (realtime), ``sim/allowed_contacts`` (its
contact monitor) and ``sim/reset``; the twin's remaining services are under ``emdb/``. Every sample and reply
carries the state revision as its Zenoh attachment, so a client can wait for the state published before a reply
(Zenoh does not order a reply after samples of other keys).

All physics runs in the thread that calls :meth:`RobotServer.serve`; Zenoh callbacks only queue work, except an
empty trajectory on a controller's topic (ros2_control's "stop"), which calls the driver's thread-safe ``stop`` at
once. While a trajectory executes, the action requests (and lockstep steps) are answered from the execute's
feedback; other requests wait until it ends.

Clock ``lockstep`` (default): simulated time advances only inside the clients' ``sim/step`` calls; accepted goals
start at the next step, and a step ends early when the executing goals end (reproducible runs). ``realtime``:
goals start when they arrive and the physics is paced to the wall clock; between them the robot holds. No request
of any shape stops the server: malformed or unexpected messages are logged and counted
(:attr:`RobotServer.stats`) and answered with an error reply.
"""

from __future__ import annotations

import logging
import math
import queue
import threading
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Final, Literal

import numpy as np

from skills.driver import JointState
from skills.errors import SkillsConfigError, SkillsError, TrajectoryError
from skills.trajectory import interpolate
from skills.wire import actions as a
from skills.wire import convert, keys
from skills.wire import messages as m
from skills.wire.actions import ControllerGoal, GoalRejected
from skills.wire.liveliness import Kind, qos_chunk, token_key
from skills.wire.messages import MalformedMessage, decode, encode, message_class
from skills.wire.session import DEFAULT_ENDPOINT, Credentials, TlsFiles, require_auth_off_loopback, zenoh_config
from twin.errors import ConfigError, TwinError
from twin.sim.embodied import EmbodiedWorld
from twin.sim.scene import robot_description
from twin.sim.tftree import TfTree
from twin.wire.goals import PREEMPTED, Goal, GoalBook, Running, judge, merged_trajectory, path_violation
from twin.wire.services import Services, tf_message

LOG = logging.getLogger("emdb.wire")

ClockMode = Literal["lockstep", "realtime"]
CLOCK_MODES: Final[tuple[str, ...]] = ("lockstep", "realtime")
#: Realtime: how long after a goal arrives the server waits for the other parts of a whole-body move.
GATHER_S: Final[float] = 0.002
#: Goals kept on a controller's status topic.
STATUS_GOALS: Final[int] = 16


@dataclass(frozen=True)
class ServeConfig:
    """Settings of ``emdb serve``.

    Attributes:
        listen: the endpoint to listen on (loopback by default; others need ``credentials.dictionary_file``).
        clock: ``lockstep`` (time advances with the clients' step calls) or ``realtime``.
        perception_rate_hz: rate of ``tf``, detections, the setup's sensors and the controller states while the
            robot moves (simulated time); ``joint_states`` and ``clock`` go out at the driver's monitor rate
            during motion, and every state topic after each service call.
        action_feedback_rate_hz: rate of each executing goal's action feedback (simulated time).
        default_goal_time_tolerance_s: the goal time tolerance of a goal that gives none (0).
        credentials: authentication of connecting peers.
        tls: certificate and private key of a ``tls/`` listen endpoint.
    """

    listen: str = DEFAULT_ENDPOINT
    clock: ClockMode = "lockstep"
    perception_rate_hz: float = 10.0
    action_feedback_rate_hz: float = 20.0
    default_goal_time_tolerance_s: float = 1.0
    credentials: Credentials = field(default_factory=Credentials)
    tls: TlsFiles = field(default_factory=TlsFiles)

    def __post_init__(self) -> None:
        if self.listen.startswith("tls/") and not self.tls.certificate:
            raise ConfigError(f"serve.listen={self.listen!r}: a tls/ endpoint needs --tls-certificate and --tls-key")
        if self.clock not in CLOCK_MODES:
            raise ConfigError(f"serve.clock={self.clock!r}: expected one of {', '.join(CLOCK_MODES)}")
        for name in ("perception_rate_hz", "action_feedback_rate_hz", "default_goal_time_tolerance_s"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or not value > 0:
                raise ConfigError(f"serve.{name}={value!r}: expected a finite number > 0")
        try:
            require_auth_off_loopback(self.listen, self.credentials)
        except SkillsConfigError as error:
            raise ConfigError(str(error)) from error


Work = tuple[str, Any]
#: Work the physics thread does between the feedback calls of an executing trajectory (the rest waits).
DURING_MOTION: Final[frozenset[str]] = frozenset(("action", "step", "allowed", "trajectory", "pause"))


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
        self.services = Services(world, self._publish_all)
        self.stats: Counter[str] = Counter()
        self.book = GoalBook()
        self._work: queue.Queue[Work] = queue.Queue()
        self._deferred: list[Work] = []
        self._session: Any = None
        self._handles: list[Any] = []
        self._publishers: dict[str, Any] = {}
        self._running: Running | None = None
        self._restart = False
        self._allowed: tuple[str, ...] = ()
        self._permit_s = math.inf  # lockstep: an execute may run until this robot time
        self._step_query: Any = None  # lockstep: the step request answered when the permit is used up
        self._stopping = threading.Event()
        self._paused = False  # realtime: sim/pause stopped the clock
        self._next_perception_s = 0.0
        self._next_feedback_s = 0.0
        self._wall_origin: tuple[float, float] | None = None
        self._revision = 0  # counts the full state publications; replies carry the revision they follow
        self._urdf = robot_description(world.twin_config.cache_dir)
        self._tree = TfTree.from_urdf(self._urdf)

    @property
    def lockstep(self) -> bool:
        """True when time advances only with the clients' steps."""
        return self.config.clock == "lockstep"

    # ------------------------------------------------------------------ lifecycle
    def start(self) -> None:
        """Opens the Zenoh session on :attr:`ServeConfig.listen` and declares every key.

        Raises:
            ConfigError: the endpoint cannot be listened on (in use, not an address of this machine).
        """
        import zenoh

        try:
            self._session = zenoh.open(zenoh_config("peer", listen=(self.config.listen,),
                                                    credentials=self.config.credentials, timestamping=True,
                                                    tls=self.config.tls))
        except zenoh.ZError as error:
            raise ConfigError(f"cannot listen on {self.config.listen}: {error}") from error
        session = self._session
        published = [keys.JOINT_STATES, keys.CLOCK, keys.TF, keys.DETECTIONS, keys.SCALE, keys.BUTTON_LIGHT]
        for controller in keys.CONTROLLERS:
            published += [keys.controller_state_key(controller), keys.action_key(controller, "feedback"),
                          keys.action_key(controller, "status")]
        for key in published:
            # Block rather than drop when the link is busy: a lockstep client reads the state right after a reply.
            self._publishers[key] = session.declare_publisher(key, congestion_control=zenoh.CongestionControl.BLOCK,
                                                              reliability=zenoh.Reliability.RELIABLE)
        for controller in keys.CONTROLLERS:
            self._handles.append(session.declare_subscriber(
                keys.trajectory_key(controller), self._trajectory_handler(controller)))
            for part in keys.ACTION_QUERIES:
                self._handles.append(session.declare_queryable(
                    keys.action_key(controller, part), self._queue_handler("action", (controller, part))))
        if self.lockstep:
            self._handles.append(session.declare_queryable(keys.SIM_STEP, self._queue_handler("step", None)))
        self._handles.append(session.declare_queryable(keys.SIM_ALLOWED_CONTACTS,
                                                       self._queue_handler("allowed", None)))
        if not self.lockstep:  # lockstep time stands still between steps anyway
            self._handles.append(session.declare_queryable(keys.SIM_PAUSE, self._queue_handler("pause", None)))
        for key in self.services.handlers:
            self._handles.append(session.declare_queryable(key, self._queue_handler("query", key)))
        self._publish_latched()
        self._declare_liveliness()
        self._publish_all()
        LOG.info("serving the twin on %s (%s clock)", self.config.listen, self.config.clock)

    def serve(self, stop: threading.Event) -> None:
        """Runs the physics thread until ``stop`` is set: queued requests and goals, in order.

        Lockstep: waits for work. Realtime: between trajectories holds and steps at wall-clock pace.
        """
        self._stopping = stop
        period = self.driver.monitor_period_s
        while not stop.is_set():
            work = self._next(0.05 if self.lockstep or self._paused else 0.0)
            if work is None:
                if not self.lockstep and not self._paused:
                    self.driver.advance(period)
                    self._pace()
                    self._publish_state()
                    if self.driver.time_s() + 1e-9 >= self._next_perception_s:
                        self._publish_perception()
                continue
            self._guarded(work)
            if not self.lockstep and not self._paused and \
                    any(g.status == a.STATUS_ACCEPTED for g in self.book.active()):
                time.sleep(GATHER_S)  # the other parts of a whole-body move are right behind
                while (more := self._next(0.0, DURING_MOTION)) is not None:
                    self._guarded(more)
                self._execute()

    def close(self) -> None:
        """Undeclares everything and closes the session (the world stays open)."""
        for handle in self._handles:
            handle.undeclare()
        self._handles.clear()
        if self._session is not None:
            self._session.close()
            self._session = None

    def _next(self, timeout_s: float, kinds: frozenset[str] | None = None) -> Work | None:
        """The next work item (deferred ones first); with ``kinds``, others are deferred until the motion ends."""
        if kinds is None and self._deferred:
            return self._deferred.pop(0)
        deadline = time.monotonic() + timeout_s
        while True:
            try:
                work = self._work.get(timeout=max(0.0, deadline - time.monotonic())) if timeout_s > 0 \
                    else self._work.get_nowait()
            except queue.Empty:
                return None
            if kinds is None or work[0] in kinds:
                return work
            self._deferred.append(work)

    def _pace(self) -> None:
        now_wall, now_sim = time.monotonic(), self.driver.time_s()
        if self._wall_origin is None:
            self._wall_origin = (now_wall, now_sim)
        ahead = (now_sim - self._wall_origin[1]) - (now_wall - self._wall_origin[0])
        if ahead > 0:
            time.sleep(ahead)
        elif ahead < -0.5:  # fell behind (a slow step): do not race to catch up
            self._wall_origin = (now_wall, now_sim)

    # ------------------------------------------------------------------ requests
    def _queue_handler(self, kind: str, what: Any) -> Callable[[Any], None]:
        def handle(query: Any) -> None:
            self._work.put((kind, (what, query)))
        return handle

    def _guarded(self, work: Work) -> None:
        """Does one work item; whatever it raises is logged, counted and answered, never fatal."""
        kind, (what, query) = work
        try:
            if kind == "query":
                self._answer(what, query)
            elif kind == "action":
                self._on_action(what[0], what[1], query)
            elif kind == "step":
                self._on_step(query)
            elif kind == "allowed":
                self._on_allowed(query)
            elif kind == "pause":
                self._on_pause(query)
            elif kind == "trajectory":
                self._accept(None, what, query)
        except (MalformedMessage, ValueError, KeyError, TypeError, AttributeError, IndexError, SkillsError,
                TwinError) as error:
            self._count("malformed" if isinstance(error, MalformedMessage) else "refused", f"{kind} {what}: {error}")
            if kind != "trajectory" and query is not None:
                self._reply_error(query, str(error))
        except Exception as error:  # noqa: BLE001 - the boundary: no request may stop the server
            self._count("failed", f"{kind} {what}: {type(error).__name__}: {error}")
            LOG.debug("request failed", exc_info=True)
            if kind != "trajectory" and query is not None:
                self._reply_error(query, f"{type(error).__name__}: {error}")

    def _reply_error(self, query: Any, message: str) -> None:
        try:
            query.reply_err(message.encode())
        except Exception:  # noqa: BLE001 - the peer may be gone
            LOG.debug("error reply failed", exc_info=True)
        finally:
            query.drop()

    def _reply(self, query: Any, key: str, payload: bytes) -> None:
        try:
            query.reply(key, payload, attachment=self._stamp())
        except Exception:  # noqa: BLE001 - the peer may have given up waiting
            LOG.debug("reply on %s failed", key, exc_info=True)
        finally:
            query.drop()

    @staticmethod
    def _payload(query: Any) -> bytes:
        return query.payload.to_bytes() if query.payload is not None else b""

    # ------------------------------------------------------------------ the controllers' actions
    def _trajectory_handler(self, controller: str) -> Callable[[Any], None]:
        def handle(sample: Any) -> None:
            try:
                msg = decode(sample.payload.to_bytes(), m.JOINT_TRAJECTORY)
                if not msg.points:
                    self.driver.stop()  # ros2_control: an empty trajectory stops the controller (thread-safe)
                    self._work.put(("action", ((controller, "halt"), None)))
                    return
                names, points = a.trajectory_goal(msg, keys.CONTROLLERS[controller])
            except (MalformedMessage, GoalRejected, ValueError) as error:
                self._count("malformed" if isinstance(error, MalformedMessage) else "rejected",
                            f"{keys.trajectory_key(controller)}: {error}")
                return
            try:
                self._check_movable(names)
            except GoalRejected as error:
                self._count("rejected", f"{keys.trajectory_key(controller)}: {error}")
                return
            goal = ControllerGoal(names, points, convert.seconds(msg.header.stamp), np.full(len(names), np.inf),
                                  np.full(len(names), np.inf), 0.0)
            self._work.put(("trajectory", ((controller, goal), None)))
        return handle

    def _on_action(self, controller: str, part: str, query: Any) -> None:
        if part == "halt":
            for active in self.book.active(controller):
                self._cancel(active, "stopped by an empty trajectory")
            return
        payload = self._payload(query)
        if part == "send_goal":
            try:
                uuid, request = a.parse_goal(payload, keys.CONTROLLERS[controller])
                if self.book.get(uuid) is not None:
                    raise GoalRejected(f"goal_id {uuid.hex()} was used before")
                self._check_movable(request.names)
            except MalformedMessage as error:
                self._count("malformed", f"{keys.action_key(controller, part)}: {error}")
                self._reply_error(query, str(error))
                return
            except GoalRejected as error:
                self._count("rejected", f"{keys.action_key(controller, part)}: {error}")
                self._reply(query, keys.action_key(controller, part),
                            a.send_goal_response(False, self.driver.time_s()))
                return
            self._accept(uuid, (controller, request), query)
        elif part == "get_result":
            uuid = a.uuid_bytes(decode(payload, m.GET_RESULT_REQUEST).goal_id)
            found = self.book.get(uuid)
            if found is None:
                self._reply(query, keys.action_key(controller, part),
                            a.get_result_response(0, a.INVALID_GOAL, f"unknown goal {uuid.hex()}"))
            elif found.active:
                found.waiters.append(query)
            else:
                self._reply(query, keys.action_key(controller, part),
                            a.get_result_response(found.status, found.error_code, found.error_string))
        elif part == "cancel_goal":
            self._on_cancel(controller, decode(payload, m.CANCEL_REQUEST), query)

    def _check_movable(self, names: tuple[str, ...]) -> None:
        """Rejects joints the twin cannot move (its Hey5 fingers are fixed until issue 28 makes them move)."""
        fixed = [n for n in names if n not in self.driver.joint_names]
        if fixed:
            raise GoalRejected(f"joints {fixed} do not move in the twin (the Hey5 fingers are fixed)")

    def _accept(self, uuid: bytes | None, what: tuple[str, ControllerGoal], query: Any) -> None:
        controller, request = what
        for old in self.book.active(controller):  # the new goal preempts the controller's current one
            self._end(old, a.STATUS_CANCELED, a.INVALID_GOAL, PREEMPTED)
        goal = Goal(uuid, controller, request, self.driver.time_s(), self._allowed)
        self.book.add(goal)
        if query is not None:
            self._reply(query, keys.action_key(controller, "send_goal"), a.send_goal_response(True, goal.accepted_s))
        self._publish_status(controller)
        if self._running is not None:
            self._request_restart()

    def _on_cancel(self, controller: str, request: Any, query: Any) -> None:
        uuid = a.uuid_bytes(request.goal_info.goal_id)
        before_s = convert.seconds(request.goal_info.stamp)
        chosen: list[Goal] = []
        code = a.CANCEL_ERROR_NONE
        if uuid != a.ZERO_UUID:
            found = self.book.get(uuid)
            if found is None or found.controller != controller:
                code = a.CANCEL_ERROR_UNKNOWN_GOAL_ID
            elif not found.active:
                code = a.CANCEL_ERROR_GOAL_TERMINATED
            else:
                chosen.append(found)
        if uuid == a.ZERO_UUID or before_s > 0:
            chosen += [g for g in self.book.active(controller) if g not in chosen and
                       (before_s == 0 and uuid == a.ZERO_UUID or g.accepted_s <= before_s)]
        for goal in chosen:
            self._cancel(goal, "cancelled")
        self._reply(query, keys.action_key(controller, "cancel_goal"),
                    a.cancel_response(code if not chosen else a.CANCEL_ERROR_NONE,
                                      [(g.uuid or a.ZERO_UUID, g.accepted_s) for g in chosen]))

    def _cancel(self, goal: Goal, why: str) -> None:
        if self._running is not None and goal in self._running.goals:
            goal.status = a.STATUS_CANCELING
            goal.error_string = why
            self._publish_status(goal.controller)
            self._request_restart()
        else:
            self._end(goal, a.STATUS_CANCELED, a.SUCCESSFUL, why)

    def _end(self, goal: Goal, status: int, code: int, why: str, publish: bool = True) -> None:
        """Makes ``goal`` terminal and answers its ``get_result`` requests."""
        running = self._running is not None and goal in self._running.goals
        goal.end(status, code, why)
        if running:
            self._request_restart()
        if publish:
            self._notify(goal)

    def _notify(self, goal: Goal) -> None:
        waiters, goal.waiters = goal.waiters, []
        for query in waiters:
            self._reply(query, keys.action_key(goal.controller, "get_result"),
                        a.get_result_response(goal.status, goal.error_code, goal.error_string))
        self._publish_status(goal.controller)

    def _request_restart(self) -> None:
        """Stops the running execute so that its goals regroup (thread-safe stop; the physics thread's own)."""
        self._restart = True
        self.driver.stop()

    def _execute(self) -> None:
        """Runs the active goals until none is left (regrouping whenever the set changes)."""
        while not self._stopping.is_set():
            for goal in self.book.active():
                if goal.status == a.STATUS_CANCELING:
                    self._end(goal, a.STATUS_CANCELED, a.SUCCESSFUL, goal.error_string or "cancelled")
            group = self.book.active()
            if not group:
                break
            now = self.driver.time_s()
            state = self.driver.joint_state()
            measured = dict(zip(state.names, state.positions, strict=True))
            try:
                trajectory = merged_trajectory(group, now, measured, self.driver.control_period_s,
                                               self.config.default_goal_time_tolerance_s)
            except (TrajectoryError, ValueError) as error:
                for goal in group:
                    self._end(goal, a.STATUS_ABORTED, a.INVALID_GOAL, f"cannot run the goals together: {error}")
                break
            allowed = tuple(sorted({n for g in group for n in g.allowed}))
            for goal in group:
                if math.isnan(goal.start_s):
                    goal.start_s = now
                goal.status = a.STATUS_EXECUTING
            for controller in {g.controller for g in group}:
                self._publish_status(controller)
            self._running = Running(group, trajectory, np.array([measured[n] for n in trajectory.joint_names]),
                                    now, allowed)
            self._restart = False
            try:
                result = self.driver.execute(trajectory, allowed, feedback=self._feedback)
            except (SkillsError, TwinError, ValueError) as error:  # no goal may stay executing forever
                for goal in group:
                    self._end(goal, a.STATUS_ABORTED, a.INVALID_GOAL, f"the twin cannot run the goal: {error}")
                self._count("refused", f"execute: {error}")
                break
            finally:
                self._running = None
            if self._restart:
                continue
            judge(group, trajectory, result)
            self._publish_all()  # the final state before the results, so a client reads it after them
            for goal in group:
                self._notify(goal)
            break
        self._publish_all()
        if self._step_query is not None:
            self._reply_step(executing=False)

    def _feedback(self, state: JointState) -> None:
        """Between the monitor periods of an execute: publish, check path tolerances, take requests, wait for steps."""
        if not self.lockstep:
            self._pace()
        self._publish_state()
        now = self.driver.time_s()
        if now + 1e-9 >= self._next_perception_s:
            self._publish_perception()
        running = self._running
        if running is not None:
            if now + 1e-9 >= self._next_feedback_s:
                self._publish_action_feedback(running, state, now)
            for goal, why in path_violation(running, state.names, state.positions, now):
                self._end(goal, a.STATUS_ABORTED, a.PATH_TOLERANCE_VIOLATED, why)
        while (work := self._next(0.0, DURING_MOTION)) is not None:
            self._guarded(work)
        if self.lockstep:
            self._wait_for_permit()
        while self._paused and not self._restart and not self._stopping.is_set():
            work = self._next(0.05, DURING_MOTION)  # paused mid-motion: time stands still, requests are answered
            if work is not None:
                self._guarded(work)

    def _wait_for_permit(self) -> None:
        """Lockstep: once the step's time is used up, answer it and wait for the next (or a change of plan)."""
        while not self._restart and not self._stopping.is_set() and \
                self.driver.time_s() + 1e-9 >= self._permit_s:
            if self._step_query is not None:
                self._reply_step(executing=True)
            work = self._next(0.05, DURING_MOTION)
            if work is not None:
                self._guarded(work)

    def _publish_action_feedback(self, running: Running, state: JointState, now: float) -> None:
        desired, _ = interpolate(running.trajectory, running.start_positions, now - running.start_s)
        wanted = dict(zip(running.trajectory.joint_names, desired, strict=True))
        index = {n: i for i, n in enumerate(state.names)}
        for goal in running.goals:
            if goal.uuid is None or not goal.active:
                continue
            names = goal.goal.names
            rows = [index[n] for n in names]
            self._publishers[keys.action_key(goal.controller, "feedback")].put(a.feedback_message(
                goal.uuid, now, names, np.array([wanted[n] for n in names]), state.positions[rows],
                state.velocities[rows]), attachment=self._stamp())
        self._next_feedback_s = now + 1.0 / self.config.action_feedback_rate_hz

    def _publish_status(self, controller: str) -> None:
        goals = self.book.of(controller)[-STATUS_GOALS:]
        self._publishers[keys.action_key(controller, "status")].put(
            a.status_array([(g.uuid or a.ZERO_UUID, g.accepted_s, g.status) for g in goals]),
            attachment=self._stamp())

    # ------------------------------------------------------------------ the simulator's controls
    def _on_step(self, query: Any) -> None:
        duration = float(decode(self._payload(query), m.STEP_REQUEST).duration_s)
        if not math.isfinite(duration) or duration < 0:
            raise ValueError(f"sim/step duration_s={duration!r}: expected a finite number >= 0")
        if self._step_query is not None:  # a step sent while another waits: the first is done
            self._reply_step(executing=self._running is not None)
        self._step_query = query
        self._permit_s = self.driver.time_s() + duration
        if self._running is not None:
            if duration == 0:
                self._reply_step(executing=True)
            return  # the execute's feedback goes on until the permit
        if any(g.status == a.STATUS_ACCEPTED for g in self.book.active()):
            self._execute()
            return
        if duration > 0:
            self.driver.advance(duration)
        self._publish_all()
        self._reply_step(executing=False)

    def _reply_step(self, executing: bool) -> None:
        query, self._step_query = self._step_query, None
        if query is None:
            return
        if executing:
            self._publish_all()
        self._reply(query, keys.SIM_STEP, encode(message_class(m.STEP_REPLY)(
            clock=convert.ros_time(self.driver.time_s()), executing=executing), m.STEP_REPLY))

    def _on_pause(self, query: Any) -> None:
        """Realtime: pauses (``data`` true) or resumes the simulation, as Gazebo's pause; the clock stops with it."""
        self._paused = bool(decode(self._payload(query), m.BOOL).data)
        self._wall_origin = None  # the wall clock went on while paused: pace from now
        self._reply(query, keys.SIM_PAUSE, encode(message_class(m.STRING)(data=""), m.STRING))

    def _on_allowed(self, query: Any) -> None:
        names = tuple(str(n) for n in decode(self._payload(query), m.ALLOWED_CONTACTS).names)
        self._allowed = names
        self._reply(query, keys.SIM_ALLOWED_CONTACTS, encode(message_class(m.STRING)(data=""), m.STRING))

    # ------------------------------------------------------------------ publishing
    def _publish_latched(self) -> None:
        """``robot_description`` and ``tf_static``: transient-local topics, served as the bridge serves them.

        The bridge routes a transient-local ROS topic through a Zenoh publication cache (an advanced publisher
        with publisher detection), which a subscriber reaches with history (``detect_late_publishers``); a plain
        ``get`` on the key gets no reply there, nor here.
        """
        import zenoh.ext

        for key, payload in ((keys.ROBOT_DESCRIPTION, encode(message_class(m.STRING)(data=self._urdf), m.STRING)),
                             (keys.TF_STATIC, encode(tf_message(self._tree.static_transforms(), 0.0),
                                                     m.TF_MESSAGE))):
            publisher = zenoh.ext.declare_advanced_publisher(
                self._session, key, cache=zenoh.ext.CacheConfig(max_samples=1), publisher_detection=True)
            publisher.put(payload)
            self._handles.append(publisher)

    def _declare_liveliness(self) -> None:
        """One liveliness token per interface, keyed as the bridge keys them (``skills.wire.liveliness``)."""
        zid = str(self._session.info.zid())
        tokens: list[tuple[Kind, str, str, str]] = [
            ("MP", keys.JOINT_STATES, m.JOINT_STATE, qos_chunk()), ("MP", keys.CLOCK, m.CLOCK, qos_chunk()),
            ("MP", keys.TF, m.TF_MESSAGE, qos_chunk()), ("MP", keys.DETECTIONS, m.DETECTIONS, qos_chunk()),
            ("MP", keys.SCALE, m.SCALE_READING, qos_chunk()), ("MP", keys.BUTTON_LIGHT, m.BOOL, qos_chunk()),
            ("MP", keys.ROBOT_DESCRIPTION, m.STRING, qos_chunk(transient_local=True, depth=1)),
            ("MP", keys.TF_STATIC, m.TF_MESSAGE, qos_chunk(transient_local=True, depth=1))]
        for controller in keys.CONTROLLERS:
            tokens += [("MS", keys.trajectory_key(controller), m.JOINT_TRAJECTORY, qos_chunk()),
                       ("MP", keys.controller_state_key(controller), m.CONTROLLER_STATE, qos_chunk()),
                       ("AS", f"{controller}/{keys.FOLLOW_JOINT_TRAJECTORY}", m.FJT, "")]
        tokens.append(("AS", keys.TTS, "emdb_msgs/action/Say", ""))
        for kind, key, ros_type, qos in tokens:
            self._handles.append(self._session.liveliness().declare_token(token_key(zid, kind, key, ros_type, qos)))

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
        running = self._running
        if running is not None:
            desired, _ = interpolate(running.trajectory, running.start_positions, state.stamp_s - running.start_s)
            reference.update(zip(running.trajectory.joint_names, desired, strict=True))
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
        state = self.driver.joint_state()
        moving = self._tree.moving_transforms(dict(zip(state.names, (float(q) for q in state.positions), strict=True)))
        self._put(keys.TF, tf_message(moving, now), m.TF_MESSAGE)
        self._next_perception_s = now + 1.0 / self.config.perception_rate_hz

    def _publish_all(self) -> None:
        self._revision += 1
        self._publish_state()
        self._publish_perception()

    # ------------------------------------------------------------------ services
    def _answer(self, key: str, query: Any) -> None:
        payload = self._payload(query)
        try:
            reply = self.services.handlers[key](payload)
        except (MalformedMessage, ValueError, KeyError, TypeError, AttributeError, SkillsError, TwinError) as error:
            self._count("malformed" if isinstance(error, MalformedMessage) else "refused", f"{key}: {error}")
            self._reply_error(query, str(error))
        else:
            self._reply(query, key, reply)

    def _count(self, what: str, detail: str) -> None:
        self.stats[what] += 1
        LOG.warning("%s message #%d: %s", what, self.stats[what], detail)
