"""The client side of the controllers' FollowJointTrajectory actions: one goal per controller, their results.

:class:`GoalSet` sends a whole-body trajectory's share to each controller's ``_action/send_goal`` (the same header
stamp and point times, so a simulator can run them as one move), asks every ``_action/get_result`` at once (the
replies arrive when the goals end), cancels through ``_action/cancel_goal`` and turns the result codes into one
:data:`skills.driver.TrajectoryStatus`.
"""

from __future__ import annotations

import threading
import uuid as uuidlib
from typing import Any, Protocol

import numpy as np

from skills.driver import JointTrajectory, TrajectoryStatus
from skills.errors import DriverDisconnected
from skills.wire import actions as a
from skills.wire import convert, keys
from skills.wire import messages as m
from skills.wire.messages import MalformedMessage, decode

#: Result codes in the order they decide the whole move's status (the first one found wins).
OUTCOMES: tuple[tuple[int, int, TrajectoryStatus], ...] = (
    (a.STATUS_ABORTED, a.PATH_TOLERANCE_VIOLATED, "collision"),
    (a.STATUS_ABORTED, a.INVALID_GOAL, "refused_limit"),
    (a.STATUS_ABORTED, a.INVALID_JOINTS, "refused_limit"),
    (a.STATUS_ABORTED, a.GOAL_TOLERANCE_VIOLATED, "timed_out"),
    (a.STATUS_CANCELED, a.INVALID_GOAL, "cancelled"),
    (a.STATUS_CANCELED, a.SUCCESSFUL, "cancelled"),
)


class Link(Protocol):
    """What a :class:`GoalSet` needs of its driver."""

    @property
    def endpoint(self) -> str:
        """The robot's endpoint (for messages)."""

    def session_or_raise(self) -> Any:
        """The open Zenoh session (raises :class:`DriverDisconnected` without one)."""

    def query(self, key: str, payload: bytes, reply_type: str) -> Any:
        """A decoded reply, or None when nothing answered."""

    def lost(self, what: str) -> str:
        """Drops the link and returns the message saying why."""

    def saw_reply(self, attachment: Any) -> None:
        """Notes the state revision a reply follows."""


def result_status(results: list[tuple[int, int, str]]) -> tuple[TrajectoryStatus, str]:
    """One status for the controllers' (status, error_code, error_string) results."""
    for status, code, outcome in OUTCOMES:
        for got_status, got_code, why in results:
            if got_status == status and got_code == code:
                return outcome, why
    for got_status, got_code, why in results:
        if got_status != a.STATUS_SUCCEEDED:
            return "timed_out", f"goal ended with status {got_status}, error code {got_code}: {why}"
    return "reached", ""


class GoalSet:
    """The goals of one trajectory, one per controller.

    Args:
        link: the driver.
        trajectory: the whole-body trajectory.
        stamp_s: the header stamp of every goal (lockstep: now; a real robot: 0, start on receipt).
    """

    def __init__(self, link: Link, trajectory: JointTrajectory, stamp_s: float) -> None:
        self.link = link
        self.trajectory = trajectory
        self.stamp_s = stamp_s
        self.goals: dict[str, bytes] = {}
        self._results: dict[str, tuple[int, int, str]] = {}
        self._finished: set[str] = set()
        self._changed = threading.Condition()

    def send(self, controllers: list[str]) -> tuple[TrajectoryStatus, tuple[str, ...], np.ndarray, str] | None:
        """Sends a goal to each controller and asks for their results; a refusal (nothing moves) comes back.

        Raises:
            DriverDisconnected: a controller did not answer.
        """
        trajectory = self.trajectory
        names = trajectory.joint_names
        for controller in controllers:
            part = [n for n in keys.CONTROLLERS[controller] if n in names]
            index = [names.index(n) for n in part]
            goal_id = uuidlib.uuid4().bytes
            request = a.send_goal_request(goal_id, part, convert.split_trajectory(trajectory, part), self.stamp_s,
                                          trajectory.goal_tolerance[index], trajectory.goal_time_tolerance_s)
            reply = self.link.query(keys.action_key(controller, "send_goal"), request, m.SEND_GOAL_RESPONSE)
            if reply is None:
                self.cancel()
                raise DriverDisconnected(self.link.lost(f"no reply from {controller}'s send_goal"))
            if not reply.accepted:
                self.cancel()
                return ("refused_limit", names, np.zeros(len(names)),
                        f"{controller} rejected the goal (see the robot's log)")
            self.goals[controller] = goal_id
            self._ask_result(controller, goal_id)
        return None

    def _ask_result(self, controller: str, goal_id: bytes) -> None:
        import zenoh

        def on_reply(reply: Any) -> None:
            if reply.ok is None:
                return
            try:
                response = decode(reply.ok.payload.to_bytes(), m.GET_RESULT_RESPONSE)
            except MalformedMessage:
                return
            self.link.saw_reply(reply.ok.attachment)
            with self._changed:
                self._results[controller] = (int(response.status), int(response.result.error_code),
                                             str(response.result.error_string))
                self._changed.notify_all()

        def on_done() -> None:
            with self._changed:
                self._finished.add(controller)
                self._changed.notify_all()

        # A result may take as long as the move: the query lives until the reply (or the session) ends.
        self.link.session_or_raise().get(keys.action_key(controller, "get_result"),
                                         zenoh.handlers.Callback(on_reply, on_done),
                                         payload=a.get_result_request(goal_id), timeout=24 * 3600.0)

    def done(self) -> bool:
        """True when every goal has its result (or its request ended without one)."""
        with self._changed:
            return all(c in self._results or c in self._finished for c in self.goals)

    def cancel(self) -> None:
        """Cancels every goal sent (replies are not waited for beyond the link's reply timeout)."""
        for controller, goal_id in self.goals.items():
            self.link.query(keys.action_key(controller, "cancel_goal"), a.cancel_request(goal_id),
                            m.CANCEL_RESPONSE)

    def outcome(self, timeout_s: float, stopped: bool) -> tuple[TrajectoryStatus, str]:
        """The move's status and message once the results are in (``stopped``: cancelled by ``stop()``).

        Raises:
            DriverDisconnected: a result did not come within ``timeout_s``.
        """
        with self._changed:
            self._changed.wait_for(lambda: all(c in self._results or c in self._finished for c in self.goals),
                                   timeout=timeout_s)
            missing = [c for c in self.goals if c not in self._results]
            results = list(self._results.values())
        if missing:
            raise DriverDisconnected(self.link.lost(f"no result from {', '.join(missing)}"))
        status, message = result_status(results)
        if status == "cancelled" and stopped:
            message = "stopped by stop()"
        return status, message

