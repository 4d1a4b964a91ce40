"""A :class:`skills.driver.RobotDriver` over Zenoh: ``emdb serve``'s twin, or a TIAGo++ behind zenoh-bridge-ros2dds.

Keys and messages are those of :mod:`skills.wire.keys` (ROS 2 names without the leading slash, CDR payloads).
Motion goes out as one ``FollowJointTrajectory`` goal per controller (the action's ``send_goal``, ``get_result``
and ``cancel_goal`` queryables, as zenoh-bridge-ros2dds serves a robot's action); the controllers' result codes
give the result: all SUCCESSFUL ``reached``, GOAL_TOLERANCE_VIOLATED ``timed_out``, PATH_TOLERANCE_VIOLATED (an
abort on the path, a safety stop, the simulator's contact monitor) ``collision``, CANCELED ``cancelled``,
INVALID_GOAL or a rejected goal ``refused_limit``; the final error per joint comes from ``joint_states``.

Clock: against a simulator that offers ``sim/step`` (``emdb serve --clock lockstep``, found at connect) the driver
advances simulated time itself, in chunks, so runs are reproducible; against a real robot (or a realtime server)
time is the robot's and the driver waits for the results while it watches ``joint_states``. Where the simulator
offers ``sim/allowed_contacts`` the driver tells its contact monitor what each move may touch; a real robot has no
such setting. Every wait has a timeout: a missing reply or
``link_timeout_s`` without ``joint_states`` is a lost link (``disconnected`` results, then
:class:`~skills.errors.DriverDisconnected` until ``connect`` succeeds again). Malformed messages are logged and
counted in :attr:`ZenohDriver.stats`, never raised.
"""

from __future__ import annotations

import json
import logging
import math
import os
import threading
import time
import uuid
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Final, Literal

import numpy as np

from skills.config import MotionConfig
from skills.driver import (
    AccelerationDefaults,
    Detection,
    DriverContextMixin,
    FeedbackCallback,
    GraspResult,
    JointLimits,
    JointState,
    JointTrajectory,
    ScaleReading,
    TrajectoryResult,
    TrajectoryStatus,
    check_limits,
    known_joints,
)
from skills.errors import DriverDisconnected, DriverTimeout, LimitViolation, SkillsConfigError, UnknownName
from skills.kinematics import SIDES, TORSO_JOINT, Side
from skills.operator import DriverUnderTest, FruitRequest
from skills.wire import convert, keys
from skills.wire import messages as m
from skills.wire.actions import ZERO_UUID, get_result_request, uuid_msg
from skills.wire.goal_client import GoalSet
from skills.wire.messages import MalformedMessage, decode, encode, message_class
from skills.wire.session import DEFAULT_ENDPOINT, Credentials, TlsFiles, endpoint_host, zenoh_config
from skills.wire.urdf_limits import urdf_joint_limits

LOG = logging.getLogger("emdb.wire")

ClockChoice = Literal["auto", "lockstep", "realtime"]
CollisionChoice = Literal["auto", "robot", "mind"]
#: Controllers whose joints the driver moves (the twin's hands are attach/release until their fingers move).
MOTION_CONTROLLERS: Final[tuple[str, ...]] = ("torso_controller", "head_controller", "arm_left_controller",
                                              "arm_right_controller")
#: Environment variables read by :func:`factory` (the conformance suite's zero-argument factory).
ENDPOINT_ENV: Final[str] = "EMDB_ZENOH_ENDPOINT"
CREDENTIALS_ENV: Final[str] = "EMDB_ZENOH_CREDENTIALS"
#: ``person``: the scene operator is a person at the console (a real robot); else the served twin's service.
OPERATOR_ENV: Final[str] = "EMDB_OPERATOR"


@dataclass(frozen=True)
class ZenohDriverConfig:
    """Settings of the Zenoh driver.

    Attributes:
        endpoint: the robot's Zenoh endpoint (``tcp/127.0.0.1:7447`` by default).
        credentials: user/password to present (empty: none).
        tls: the certificate authority to trust on a ``tls/`` endpoint (``TlsFiles.root_ca``).
        clock: ``auto`` (lockstep when the server offers it), ``lockstep`` or ``realtime``.
        reply_timeout_s: longest wait for any service reply (a lockstep step waits this plus its duration).
        link_timeout_s: realtime: longest silence of ``joint_states`` before the link counts as lost.
        lockstep_chunk_s: simulated time per lockstep step while a trajectory runs (``stop`` acts between them).
        check_period_s: period of the goal check after a trajectory's last point.
        acceleration: acceleration limits (the URDF has none).
        collision_check: ``auto`` (the robot's service where it has one, else on this side), ``robot`` or ``mind``.
        motion: the clearance and tolerance of a check on this side (``MotionConfig``).
        mesh_dirs: folders holding ``robot_description``'s ``package://`` meshes (empty: example-robot-data's).
    """

    endpoint: str = DEFAULT_ENDPOINT
    credentials: Credentials = field(default_factory=Credentials)
    tls: TlsFiles = field(default_factory=TlsFiles)
    clock: ClockChoice = "auto"
    reply_timeout_s: float = 2.0
    link_timeout_s: float = 2.0
    lockstep_chunk_s: float = 0.1
    check_period_s: float = 1.0 / 60.0
    acceleration: AccelerationDefaults = field(default_factory=AccelerationDefaults)
    collision_check: CollisionChoice = "auto"
    motion: MotionConfig = field(default_factory=MotionConfig)
    mesh_dirs: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        endpoint_host(self.endpoint)
        if self.collision_check not in ("auto", "robot", "mind"):
            raise SkillsConfigError(f"zenoh.collision_check={self.collision_check!r}: expected auto, robot or mind")
        if self.clock not in ("auto", "lockstep", "realtime"):
            raise SkillsConfigError(f"zenoh.clock={self.clock!r}: expected auto, lockstep or realtime")
        for name in ("reply_timeout_s", "link_timeout_s", "lockstep_chunk_s", "check_period_s"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or value <= 0:
                raise SkillsConfigError(f"zenoh.{name}={value!r}: expected a finite number > 0")


class ZenohDriver(DriverContextMixin):
    """The v2 driver contract on Zenoh keys (see the module docstring).

    Args:
        config: endpoint, clock and timeouts.
    """

    def __init__(self, config: ZenohDriverConfig | None = None) -> None:
        self.config = config or ZenohDriverConfig()
        self.stats: Counter[str] = Counter()
        self._session: Any = None
        self._handles: list[Any] = []
        self._publishers: dict[str, Any] = {}
        self._changed = threading.Condition()
        self._latest: dict[str, Any] = {}
        self._state_wall_s = 0.0
        self._time_s = 0.0
        self._lockstep = False
        self._limits: JointLimits | None = None
        self._names: tuple[str, ...] = ()
        self._stop = threading.Event()
        self._active: tuple[str, ...] = ()
        self._contact_monitor = False
        self._collision_service = True
        self._collision_model: Any = None  # skills.collision_model.CollisionModel, built on first use
        self._fixtures: list[Any] | None = None  # the lab's furniture (scene model), asked again after a lab request
        self._urdf = ""
        self._feedback: tuple[tuple[str, ...], FeedbackCallback] | None = None
        self._lost_reason = ""
        self._revisions: dict[str, int] = {}
        self._min_revision = 0  # the state revision of the last reply: what the latest samples must have reached
        self._held: dict[str, str] | None = None  # the hands' objects as of the last grasp reply (None: ask)
        self._state_listeners: list[Callable[[JointState], None]] = []
        self._received: list[JointState] = []

    # ------------------------------------------------------------------ lifecycle
    @property
    def endpoint(self) -> str:
        """The robot's endpoint."""
        return self.config.endpoint

    @property
    def lockstep(self) -> bool:
        """True when the driver advances the server's simulated time."""
        return self._lockstep

    @property
    def collision_on_robot(self) -> bool:
        """True when collision checks go to the robot's service; False: on this side (``skills.collision_model``)."""
        return self._collision_service

    @property
    def is_connected(self) -> bool:
        """True between a successful ``connect`` and ``close`` or a lost link."""
        return self._session is not None

    def connect(self, timeout_s: float = 5.0) -> None:
        """Opens the session, waits for ``joint_states`` and reads the limits from ``robot_description``.

        Raises:
            DriverTimeout: nothing answered at the endpoint within ``timeout_s`` (one line naming it).
        """
        if self._session is not None:
            return
        import zenoh

        deadline = time.monotonic() + timeout_s
        try:
            session = zenoh.open(zenoh_config("client", connect=(self.endpoint,), credentials=self.config.credentials,
                                              connect_timeout_s=timeout_s, tls=self.config.tls))
        except zenoh.ZError as error:
            raise DriverTimeout(f"no robot answered at {self.endpoint} within {timeout_s:g} s") from error
        self._session = session
        self._lost_reason = ""
        try:
            self._declare(session)
            self._lockstep = self._probe_lockstep(deadline)
            if self._lockstep:
                self._step(0.0)
            self._contact_monitor = self._answers(keys.SIM_ALLOWED_CONTACTS, encode(
                message_class(m.ALLOWED_CONTACTS)(names=[]), m.ALLOWED_CONTACTS), deadline)
            if not self._wait(lambda: keys.JOINT_STATES in self._latest, deadline - time.monotonic()):
                raise DriverTimeout(f"the robot at {self.endpoint} sent no joint_states within {timeout_s:g} s")
            if not self._wait(lambda: keys.ROBOT_DESCRIPTION in self._latest, deadline - time.monotonic()):
                raise DriverTimeout(f"the robot at {self.endpoint} sent no robot_description within {timeout_s:g} s")
            self._collision_service = self._probe_collision_service(deadline)
            urdf = self._latest[keys.ROBOT_DESCRIPTION]
            if urdf.data != self._urdf:
                self._urdf, self._collision_model = urdf.data, None
            received = tuple(self._latest[keys.JOINT_STATES].names)
            self._names = tuple(j for c in MOTION_CONTROLLERS for j in keys.CONTROLLERS[c] if j in received)
            self._limits = urdf_joint_limits(urdf.data, self._names, self.config.acceleration)
        except BaseException:
            self._drop_session()
            raise
        LOG.info("connected to %s (%s clock)", self.endpoint, "lockstep" if self._lockstep else "robot")

    def _probe_lockstep(self, deadline: float) -> bool:
        """True when the simulator's ``sim/step`` answers (a query nobody serves returns at once)."""
        if self.config.clock != "auto":
            return self.config.clock == "lockstep"
        return self._answers(keys.SIM_STEP, encode(message_class(m.STEP_REQUEST)(duration_s=0.0), m.STEP_REQUEST),
                             deadline)

    def _probe_collision_service(self, deadline: float) -> bool:
        """True when the robot checks collisions itself (``emdb/check_collision`` answers a check of the torso
        where it is); asked once ``joint_states`` flow."""
        if self.config.collision_check != "auto":
            return self.config.collision_check == "robot"
        state: JointState = self._latest[keys.JOINT_STATES]
        torso = [i for i, n in enumerate(state.names) if n == TORSO_JOINT]
        request = message_class(m.COLLISION_QUERY)(
            names=[TORSO_JOINT] if torso else [], positions=state.positions[torso].astype(np.float64), allowed=[])
        return self._answers(keys.COLLISION_CHECK, encode(request, m.COLLISION_QUERY), deadline)

    def _answers(self, key: str, request: bytes, deadline: float) -> bool:
        """True when something answers ``key`` (asked until ``joint_states`` flow, so the peer has declared all)."""
        while time.monotonic() < deadline:
            streaming = keys.JOINT_STATES in self._latest  # then the peer's declarations have arrived too
            replies = list(self._session.get(key, payload=request, timeout=max(0.05, deadline - time.monotonic())))
            if any(r.ok is not None for r in replies):
                return True
            if streaming:
                return False  # a robot streaming joint states without this key
            time.sleep(0.02)
        return False

    def _declare(self, session: Any) -> None:
        import zenoh

        topics: dict[str, str] = {keys.JOINT_STATES: m.JOINT_STATE, keys.CLOCK: m.CLOCK, keys.DETECTIONS: m.DETECTIONS,
                                  keys.SCALE: m.SCALE_READING, keys.BUTTON_LIGHT: m.BOOL}
        for key, type_name in topics.items():
            self._handles.append(session.declare_subscriber(key, self._subscriber(key, type_name)))
        import zenoh.ext

        # A transient-local topic: the bridge's publication cache answers a subscriber that asks for history.
        self._handles.append(zenoh.ext.declare_advanced_subscriber(
            session, keys.ROBOT_DESCRIPTION, self._subscriber(keys.ROBOT_DESCRIPTION, m.STRING),
            history=zenoh.ext.HistoryConfig(detect_late_publishers=True, max_samples=1)))
        for controller in keys.CONTROLLERS:
            self._publishers[controller] = session.declare_publisher(
                keys.trajectory_key(controller), congestion_control=zenoh.CongestionControl.BLOCK,
                reliability=zenoh.Reliability.RELIABLE)

    def _subscriber(self, key: str, type_name: str) -> Callable[[Any], None]:
        def handle(sample: Any) -> None:
            try:
                msg = decode(sample.payload.to_bytes(), type_name)
                value: Any = msg
                if key == keys.JOINT_STATES:
                    value = convert.joint_state_from_msg(msg)
                elif key == keys.DETECTIONS:
                    value = convert.detections_from_msg(msg)
                elif key == keys.SCALE:
                    value = ScaleReading(convert.seconds(msg.header.stamp), float(msg.mass_kg), bool(msg.active))
            except (MalformedMessage, ValueError, AttributeError, IndexError) as error:
                self.stats["malformed"] += 1
                LOG.warning("malformed message #%d on %s: %s", self.stats["malformed"], key, error)
                return
            with self._changed:
                self._latest[key] = value
                self._revisions[key] = _revision(sample.attachment)
                if key == keys.JOINT_STATES:
                    self._time_s = max(self._time_s, value.stamp_s)
                    self._state_wall_s = time.monotonic()
                    if self._state_listeners:
                        self._received.append(value)
                elif key == keys.CLOCK:
                    self._time_s = max(self._time_s, convert.seconds(msg.clock))
                self._changed.notify_all()
            watcher = self._feedback
            if key == keys.JOINT_STATES and watcher is not None:
                self._notify(watcher, value)
        return handle

    def _notify(self, watcher: tuple[tuple[str, ...], FeedbackCallback], state: JointState) -> None:
        names, callback = watcher
        try:
            index = [state.names.index(n) for n in names]
        except ValueError:
            return
        try:
            callback(JointState(state.stamp_s, state.frame_id, names, state.positions[index],
                                state.velocities[index], state.efforts[index]))
        except Exception:  # noqa: BLE001 - a callback's bug must not kill the transport thread
            LOG.exception("execute feedback callback failed")

    def close(self) -> None:
        """Stops any motion and closes the session; idempotent. Holding hands keep holding."""
        self._lost_reason = ""
        if self._session is None:
            return
        self._halt(tuple(MOTION_CONTROLLERS))
        self._drop_session()

    def _drop_session(self) -> None:
        self._held = None
        session, self._session = self._session, None
        if session is None:
            return
        for handle in self._handles:
            try:
                handle.undeclare()
            except Exception:  # noqa: BLE001 - the session may already be gone with its peer
                LOG.debug("undeclare failed while closing", exc_info=True)
        self._handles.clear()
        self._publishers.clear()
        try:
            session.close()
        except Exception:  # noqa: BLE001
            LOG.debug("session close failed", exc_info=True)
        with self._changed:
            self._latest.clear()
            self._revisions.clear()
            self._min_revision = 0

    def _lost(self, what: str) -> str:
        message = f"lost the link to {self.endpoint}: {what}"
        LOG.warning(message)
        self._drop_session()
        self._lost_reason = message
        return message

    # the goal client's link (skills.wire.goal_client.Link)
    def session_or_raise(self) -> Any:
        """The open session (:class:`DriverDisconnected` without one)."""
        return self._require()

    def query(self, key: str, payload: bytes, reply_type: str) -> Any:
        """The decoded reply to a query on ``key``, or None when nothing answered."""
        return self._query(key, payload, reply_type)

    def lost(self, what: str) -> str:
        """Drops the link; returns the message saying why."""
        return self._lost(what)

    def saw_reply(self, attachment: Any) -> None:
        """Notes the state revision a reply follows (the next reads wait for it)."""
        with self._changed:
            self._min_revision = max(self._min_revision, _revision(attachment))

    def _require(self) -> Any:
        if self._session is None:
            raise DriverDisconnected(self._lost_reason or f"not connected to {self.endpoint} (call connect)")
        return self._session

    # ------------------------------------------------------------------ wire helpers
    def _wait(self, ready: Callable[[], bool], timeout_s: float) -> bool:
        with self._changed:
            return self._changed.wait_for(ready, timeout=max(0.0, timeout_s))

    def _query(self, key: str, payload: bytes, reply_type: str, timeout_s: float | None = None) -> Any:
        """The decoded reply, or None when nothing answered (a lost link); an error reply raises."""
        session = self._require()
        wait = self.config.reply_timeout_s if timeout_s is None else timeout_s
        for reply in session.get(key, payload=payload, timeout=wait):
            if reply.ok is not None:
                with self._changed:
                    self._min_revision = max(self._min_revision, _revision(reply.ok.attachment))
                try:
                    return decode(reply.ok.payload.to_bytes(), reply_type)
                except MalformedMessage as error:
                    self.stats["malformed"] += 1
                    LOG.warning("malformed reply #%d on %s: %s", self.stats["malformed"], key, error)
                    return None
            raise SkillsConfigError(f"{key}: the robot refused the request: {reply.err.payload.to_bytes().decode()}")
        return None

    def _step(self, duration_s: float) -> bool:
        """One lockstep step; False on a lost link."""
        reply = self._step_reply(duration_s)
        self._hand_over_states()
        return reply is not None

    def _step_reply(self, duration_s: float) -> Any:
        """One ``sim/step``: its reply once the state it follows has arrived, or None (the link is lost)."""
        reply = self._query(keys.SIM_STEP, encode(message_class(m.STEP_REQUEST)(duration_s=duration_s),
                                                  m.STEP_REQUEST), m.STEP_REPLY,
                            self.config.reply_timeout_s + duration_s * 10.0)
        if reply is None:
            self._lost("no reply to a sim/step")
            return None
        clock = convert.seconds(reply.clock)
        if not self._wait(lambda: self._latest_stamp() >= clock - 1e-6, self.config.reply_timeout_s):
            self._lost("no joint_states after a sim/step")
            return None
        with self._changed:
            self._time_s = max(self._time_s, clock)
        return reply

    def add_state_listener(self, listener: Callable[[JointState], None]) -> None:
        """Calls ``listener`` with every ``joint_states`` received (all joints), in the caller's thread.

        The states are handed over at the end of each call that lets robot time pass (``advance``,
        ``execute``), so a listener (a bag recorder, say) never runs concurrently with the caller.
        """
        self._state_listeners.append(listener)

    def _hand_over_states(self) -> None:
        if not self._state_listeners:
            return
        with self._changed:
            received, self._received = self._received, []
        for state in received:
            for listener in self._state_listeners:
                listener(state)

    def last_detections(self) -> tuple[Detection, ...]:
        """The latest detections received (empty before any), without waiting."""
        with self._changed:
            found: tuple[Detection, ...] = self._latest.get(keys.DETECTIONS, ())
        return found

    def _latest_stamp(self) -> float:
        state = self._latest.get(keys.JOINT_STATES)
        return -1.0 if state is None else float(state.stamp_s)

    def ping(self) -> float:
        """Wall seconds of one minimal query round trip (the torso action's ``get_result`` of an unknown goal,
        answered at once by robot and server alike).

        Raises:
            DriverDisconnected: no reply.
        """
        start = time.perf_counter()
        if self._query(keys.action_key("torso_controller", "get_result"), get_result_request(ZERO_UUID),
                       m.GET_RESULT_RESPONSE) is None:
            raise DriverDisconnected(self._lost("no reply to a ping (get_result)"))
        return time.perf_counter() - start

    # ------------------------------------------------------------------ joints and time
    @property
    def joint_names(self) -> tuple[str, ...]:
        """Torso, head and arm joints the robot reports (empty before the first connect)."""
        return self._names

    def _known(self, names: Sequence[str] | None) -> tuple[str, ...]:
        return known_joints(names, self._names, "the robot")

    def joint_state(self, names: Sequence[str] | None = None) -> JointState:
        """The latest ``joint_states`` restricted to ``names`` (None: :attr:`joint_names`)."""
        self._require()
        wanted = self._known(names)
        state: JointState = self._latest_value(keys.JOINT_STATES)
        index = [state.names.index(n) for n in wanted]
        return JointState(state.stamp_s, state.frame_id, wanted, state.positions[index], state.velocities[index],
                          state.efforts[index])

    def joint_limits(self, names: Sequence[str] | None = None) -> JointLimits:
        """Limits of ``names`` from ``robot_description`` (accelerations from the config)."""
        self._require()
        assert self._limits is not None
        return self._limits.subset(self._known(names))

    def time_s(self) -> float:
        """The robot's clock (latest of ``clock``, ``joint_states`` and lockstep replies); never goes back."""
        return self._time_s

    def advance(self, duration_s: float) -> None:
        """Lets ``duration_s`` of robot time pass: a lockstep step, or a wait on the robot's clock.

        Raises:
            DriverDisconnected: the link is lost.
        """
        self._require()
        if self._lockstep:
            if not self._step(duration_s):
                raise DriverDisconnected(f"lost the link to {self.endpoint} during advance")
            return
        until = self._time_s + duration_s
        if not self._wait(lambda: self._time_s >= until, duration_s + self.config.link_timeout_s):
            raise DriverDisconnected(self._lost(f"the robot clock did not reach {until:.3f} s"))

    # ------------------------------------------------------------------ motion
    def execute(self, trajectory: JointTrajectory, allowed_contacts: Sequence[str] = (),
                feedback: FeedbackCallback | None = None) -> TrajectoryResult:
        """Sends ``trajectory`` as one FollowJointTrajectory goal per controller and waits for the results."""
        self._require()
        names = self._known(trajectory.joint_names)
        start_time = self._time_s
        start = self.joint_state(names).positions
        try:
            assert self._limits is not None
            check_limits(trajectory, self._limits, start)
        except LimitViolation as error:
            return self._result("refused_limit", names, np.zeros(len(names)), str(error), start_time)
        self._stop.clear()
        if self._contact_monitor and self._query(keys.SIM_ALLOWED_CONTACTS, encode(message_class(m.ALLOWED_CONTACTS)(
                names=list(allowed_contacts)), m.ALLOWED_CONTACTS), m.STRING) is None:
            message = self._lost("no reply from the simulator's contact monitor")
            return self._result("disconnected", names, np.zeros(len(names)), message, start_time)
        controllers = sorted({c for c in (keys.controller_of(n) for n in names) if c is not None})
        self._active = tuple(controllers)
        self._feedback = (names, feedback) if feedback is not None else None
        try:
            goals = GoalSet(self, trajectory, start_time if self._lockstep else 0.0)
            refused = goals.send(controllers)
            if refused:
                return self._result(*refused, start_time)
            if self._lockstep:
                status, message = self._run_lockstep(goals)
            else:
                status, message = self._run_realtime(goals, trajectory)
            if status == "disconnected":
                return self._result(status, names, np.zeros(len(names)), message, start_time)
            final_error = self.joint_state(names).positions - trajectory.goal
            return self._result(status, names, final_error, message, start_time)
        except DriverDisconnected as lost:
            return self._result("disconnected", names, np.zeros(len(names)), str(lost), start_time)
        finally:
            self._active = ()
            self._feedback = None
            self._hand_over_states()

    def _run_lockstep(self, goals: GoalSet) -> tuple[TrajectoryStatus, str]:
        """Steps the simulator until the goals end (``stop()`` cancels them between steps)."""
        cancelled = False
        while True:
            if self._stop.is_set() and not cancelled:
                goals.cancel()
                cancelled = True
            reply = self._step_reply(0.0 if cancelled else self.config.lockstep_chunk_s)
            if reply is None:
                return "disconnected", self._lost_reason
            if not reply.executing:
                break
        return goals.outcome(self.config.reply_timeout_s, self._stop.is_set())

    def _run_realtime(self, goals: GoalSet, trajectory: JointTrajectory) -> tuple[TrajectoryStatus, str]:
        """Waits for the results on the robot's clock, watching ``joint_states`` (a silent robot is a lost link)."""
        end = self._time_s + trajectory.duration_s + trajectory.goal_time_tolerance_s + self.config.reply_timeout_s
        cancelled = False
        while not goals.done():
            seen, asked = self._state_wall_s, cancelled
            if not self._wait(lambda seen=seen, asked=asked: self._state_wall_s > seen or goals.done() or  # type: ignore[misc]
                              (self._stop.is_set() and not asked), self.config.link_timeout_s):
                return "disconnected", self._lost(f"no joint_states for {self.config.link_timeout_s:g} s")
            if self._stop.is_set() and not cancelled:
                goals.cancel()
                cancelled = True
            if self._time_s > end and not cancelled:
                goals.cancel()
                cancelled = True
                end = math.inf
                LOG.warning("no result %.1f s after the trajectory's end: cancelled its goals",
                            self.config.reply_timeout_s)
        return goals.outcome(self.config.reply_timeout_s, self._stop.is_set())

    def _result(self, status: TrajectoryStatus, names: tuple[str, ...], error: np.ndarray, message: str,
                start_time: float) -> TrajectoryResult:
        return TrajectoryResult(status, names, np.asarray(error, dtype=np.float64), message,
                                self._time_s - start_time)

    def _halt(self, controllers: Sequence[str]) -> None:
        """Publishes an empty trajectory to ``controllers`` (ros2_control: stop and hold)."""
        for controller in controllers:
            publisher = self._publishers.get(controller)
            if publisher is not None:
                publisher.put(encode(convert.trajectory_msg([], [], 0.0), m.JOINT_TRAJECTORY))

    def stop(self) -> None:
        """Stops motion: a running ``execute`` cancels its goals and returns ``cancelled``; safe from any thread.

        Realtime (a real robot): also an empty trajectory to each moving controller at once (ros2_control's stop).
        Lockstep: the goals are cancelled before the next step, so a run stays reproducible.
        """
        self._stop.set()
        if self._session is not None and not self._lockstep:
            self._halt(self._active or MOTION_CONTROLLERS)

    def check_collision(self, names: Sequence[str], positions: np.ndarray, allowed: Sequence[str] = ()) -> str:
        """A planning check, nothing moves; "" when collision-free.

        The robot's ``emdb/check_collision`` where it offers one (the served twin); else, or with
        ``collision_check="mind"``, on this side (:mod:`skills.collision_model`): the robot's collision shapes from
        ``robot_description``, the lab's furniture from ``lab/experimenter``'s ``describe`` and the detected fruit,
        with the held fruit allowed.

        Raises:
            DriverDisconnected: no reply.
        """
        self._require()
        wanted = self._known(names)
        if not self._collision_service:
            return self._check_here(wanted, np.asarray(positions, dtype=np.float64), allowed)
        request = message_class(m.COLLISION_QUERY)(names=list(wanted), positions=np.asarray(positions, dtype=float),
                                                   allowed=list(allowed))
        reply = self._query(keys.COLLISION_CHECK, encode(request, m.COLLISION_QUERY), m.STRING)
        if reply is None:
            raise DriverDisconnected(self._lost("no reply to check_collision"))
        return str(reply.data)

    def _check_here(self, names: tuple[str, ...], positions: np.ndarray, allowed: Sequence[str]) -> str:
        from skills.collision_model import (
            CollisionModel,
            default_mesh_dirs,
            detected_fruit,
            moving_arms,
            pose_matrix,
            urdf_object,
        )

        if self._collision_model is None:
            motion = self.config.motion
            self._collision_model = CollisionModel(self._urdf, self.config.mesh_dirs or default_mesh_dirs(),
                                                   motion.collision_tolerance_m, motion.clearance_m)
        if self._fixtures is None:
            described = json.loads(self.scene_request("describe"))
            self._fixtures = [urdf_object(f["name"], f["urdf"], pose_matrix(f["position_m"], f["orientation_xyzw"]))
                              for f in described.get("fixture_models", [])]
        state = self.joint_state()
        measured = dict(zip(state.names, state.positions, strict=True))
        moving = moving_arms(names, positions, [measured[n] for n in names])
        candidate = {**measured, **dict(zip(names, (float(v) for v in positions), strict=True))}
        fruit = [detected_fruit(d) for d in self.detect() if d.kind == "fruit"]
        held = [h for h in (self.held_object(side) for side in SIDES) if h]
        hit: str = self._collision_model.first_collision(candidate, moving, [*self._fixtures, *fruit],
                                                         (*allowed, *held))
        return hit

    # ------------------------------------------------------------------ hands
    def _grasp(self, side: Side, object_name: str, action: str) -> Any:
        if side not in SIDES:
            raise UnknownName(f"hand {side!r}: expected one of {SIDES}")
        self._require()
        request = message_class(m.GRASP_REQUEST)(side=side, object_name=object_name, action=action)
        reply = self._query(keys.GRASP, encode(request, m.GRASP_REQUEST), m.GRASP_REPLY)
        self._held = None if reply is None else {"left": str(reply.left_held), "right": str(reply.right_held)}
        return reply

    def attach(self, side: Side, object_name: str) -> GraspResult:
        """Asks ``side``'s hand to close on ``object_name`` (``emdb/grasp``); no link is ``disconnected``."""
        if self._session is None:
            return GraspResult("disconnected", side, object_name, math.nan,
                               self._lost_reason or f"not connected to {self.endpoint}")
        reply = self._grasp(side, object_name, "attach")
        if reply is None:
            return GraspResult("disconnected", side, object_name, math.nan, self._lost("no reply to attach"))
        return GraspResult(reply.status, side, object_name, float(reply.distance_m), str(reply.message))

    def release(self, side: Side) -> str | None:
        """Opens ``side``'s hand; returns what it let go.

        Raises:
            DriverDisconnected: no reply.
        """
        reply = self._grasp(side, "", "release")
        if reply is None:
            raise DriverDisconnected(self._lost("no reply to release"))
        return str(reply.object_name) or None

    def held_object(self, side: Side) -> str | None:
        """What ``side``'s hand holds: the driver's record of the last grasp reply, else asked (``held``).

        Only this driver's ``attach``/``release`` and the scene service change what a hand holds; after a scene
        request the record is dropped and the robot asked again.

        Raises:
            DriverDisconnected: no reply.
        """
        if side not in SIDES:
            raise UnknownName(f"hand {side!r}: expected one of {SIDES}")
        self._require()
        if self._held is None and self._grasp(side, "", "held") is None:
            raise DriverDisconnected(self._lost("no reply to held_object"))
        assert self._held is not None
        return self._held[side] or None

    # ------------------------------------------------------------------ perception, sensors, speech
    def _latest_value(self, key: str) -> Any:
        """The latest sample on ``key``, once it is at least as new as the last reply (a lockstep server)."""
        self._require()
        if not self._wait(lambda: key in self._latest and self._revisions.get(key, 0) >= self._min_revision,
                          self.config.link_timeout_s):
            raise DriverDisconnected(self._lost(f"nothing up to date received on {key}"))
        with self._changed:
            return self._latest[key]

    def detect(self) -> tuple[Detection, ...]:
        """The latest ``perception/detections``."""
        found: tuple[Detection, ...] = self._latest_value(keys.DETECTIONS)
        return found

    def scale_reading(self) -> ScaleReading:
        """The latest ``lab/scale/reading``."""
        reading: ScaleReading = self._latest_value(keys.SCALE)
        return reading

    def button_light(self) -> bool:
        """The latest ``lab/button/light``."""
        return bool(self._latest_value(keys.BUTTON_LIGHT).data)

    def say(self, text: str) -> None:
        """Speaks through the robot's speech action (``tts``): a goal, then its result.

        Raises:
            DriverDisconnected: no reply.
        """
        self._require()
        goal_id = uuid.uuid4().bytes
        goal = message_class("emdb_msgs/action/Say_Goal")(text=text, lang_id="en_GB")
        request = encode(message_class(m.SAY_SEND_GOAL_REQUEST)(goal_id=uuid_msg(goal_id), goal=goal),
                         m.SAY_SEND_GOAL_REQUEST)
        accepted = self._query(keys.named_action_key(keys.TTS, "send_goal"), request, m.SEND_GOAL_RESPONSE)
        if accepted is None:
            raise DriverDisconnected(self._lost("no reply from the speech action"))
        if not accepted.accepted:
            LOG.warning("the robot's speech action refused to say %r", text)
            return
        result = self._query(keys.named_action_key(keys.TTS, "get_result"), get_result_request(goal_id),
                             m.SAY_GET_RESULT_RESPONSE)
        if result is None:
            raise DriverDisconnected(self._lost("no result from the speech action"))
        if result.result.msg:
            LOG.warning("the robot's speech action: %s", result.result.msg)

    # ------------------------------------------------------------------ the lab and the simulator's reset
    def scene_request(self, op: str, **args: Any) -> str:
        """Asks the lab's experimenter (``lab/experimenter``) or the simulator (``sim/reset``: ``home``,
        ``set_state``) to do ``op`` with ``args`` (JSON); returns the reply's text.

        Raises:
            DriverDisconnected: no reply.
        """
        self._require()
        self._held = None
        if op != "describe":
            self._fixtures = None  # the lab may have moved its furniture (the scale moves between trials)
        key = keys.SIM_RESET if op in keys.SIM_RESET_OPS else keys.LAB_EXPERIMENTER
        request = message_class(m.SCENE_REQUEST)(op=op, text=json.dumps(args))
        reply = self._query(key, encode(request, m.SCENE_REQUEST), m.SCENE_REPLY)
        if reply is None:
            raise DriverDisconnected(self._lost(f"no reply to {key} {op}"))
        return str(reply.text)


def _revision(attachment: Any) -> int:
    """The server's state revision in a sample's or reply's attachment (0 without one: a real robot's bridge)."""
    if attachment is None:
        return 0
    data = attachment.to_bytes()
    return int.from_bytes(data, "little") if len(data) == 8 else 0


class WireSceneOperator:
    """The :class:`skills.operator.SceneOperator` of a served twin, through ``lab/experimenter`` and ``sim/reset``.

    Args:
        driver: the connected (or to be connected) driver whose session carries the requests.
    """

    def __init__(self, driver: ZenohDriver) -> None:
        self.driver = driver

    @property
    def needs_person(self) -> bool:
        """False: the server teleports bodies."""
        return False

    def home(self) -> None:
        """Empties both hands and teleports the arms to their parking configurations."""
        self.driver.scene_request("home")

    def remove_objects(self, names: Sequence[str] | None = None) -> None:
        """Removes the named fruits (None: all)."""
        self.driver.scene_request("remove_objects", names=None if names is None else list(names))

    def place_fruit(self, fruit: FruitRequest, position_m: Sequence[float]) -> str:
        """Creates a fruit with its centre at ``position_m``; returns its name."""
        return self.driver.scene_request("place_fruit", shape=fruit.shape, size_m=fruit.size_m,
                                         mass_kg=fruit.mass_kg, position_m=[float(v) for v in position_m])

    def set_button_light(self, on: bool) -> None:
        """Switches the fake light."""
        self.driver.scene_request("set_button_light", on=on)


def config_from_env() -> ZenohDriverConfig:
    """The driver config of :data:`ENDPOINT_ENV` (default loopback) and :data:`CREDENTIALS_ENV` (a file)."""
    credentials_file = os.environ.get(CREDENTIALS_ENV, "")
    return ZenohDriverConfig(endpoint=os.environ.get(ENDPOINT_ENV, DEFAULT_ENDPOINT),
                             credentials=Credentials.from_file(credentials_file) if credentials_file
                             else Credentials())


def factory() -> DriverUnderTest:
    """The conformance suite's factory: a driver for :data:`ENDPOINT_ENV` and its scene operator.

    The operator is the served twin's scene service, or with ``EMDB_OPERATOR=person`` a person answering
    console prompts (a real TIAGo++).
    """
    driver = ZenohDriver(config_from_env())
    if os.environ.get(OPERATOR_ENV, "") == "person":
        from skills.wire.person_operator import PersonOperator

        return DriverUnderTest(driver, PersonOperator(driver, input), driver.close)
    return DriverUnderTest(driver, WireSceneOperator(driver), driver.close)
