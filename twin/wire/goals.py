"""The served twin's trajectory controllers: FollowJointTrajectory goals, how they run together, how they end.

The twin has one physics loop, so the goals that run at the same time (torso and arm of one whole-body move, or a
goal arriving while another runs) execute as one merged :class:`skills.driver.JointTrajectory` through
``PyBulletDriver.execute``. Goals sent together with the same point times merge exactly (so a served lockstep run
makes the in-process run's physics calls); goals with different times are resampled onto the union of their times.
A change to the running set (a new goal, a preempted, cancelled or path-violating one) stops the running execute
and restarts the survivors from where they are with their remaining points. This module holds that bookkeeping;
:mod:`twin.wire.server` does the Zenoh side.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Final

import numpy as np

from skills.driver import JointTrajectory, TrajectoryPoint, TrajectoryResult
from skills.trajectory import interpolate
from skills.wire import actions as a
from skills.wire.actions import ControllerGoal

#: Stand-in for "not checked" in the merged trajectory (``JointTrajectory`` tolerances are finite).
OPEN_TOLERANCE: Final[float] = 1e9
#: Terminal goals kept for late ``get_result`` requests.
KEPT_GOALS: Final[int] = 256
#: What ros2_control's JointTrajectoryController tells a goal it preempts.
PREEMPTED: Final[str] = "Current goal cancelled due to new incoming action."


@dataclass
class Goal:
    """One accepted goal of one controller.

    Attributes:
        uuid: the goal id (None: a trajectory published on the controller's topic).
        controller: the controller it belongs to.
        goal: what was asked.
        accepted_s: robot time of acceptance.
        allowed: objects the simulator's contact monitor lets the robot touch meanwhile.
        status: an ``action_msgs/GoalStatus`` code.
        error_code: a ``FollowJointTrajectory_Result`` code once terminal.
        error_string: why, once terminal.
        start_s: robot time it started executing (nan before).
        waiters: ``get_result`` queries to answer when it ends.
    """

    uuid: bytes | None
    controller: str
    goal: ControllerGoal
    accepted_s: float
    allowed: tuple[str, ...] = ()
    status: int = a.STATUS_ACCEPTED
    error_code: int = a.SUCCESSFUL
    error_string: str = ""
    start_s: float = math.nan
    waiters: list[Any] = field(default_factory=list)

    @property
    def active(self) -> bool:
        """Accepted or executing (not yet terminal)."""
        return self.status in (a.STATUS_ACCEPTED, a.STATUS_EXECUTING, a.STATUS_CANCELING)

    def end(self, status: int, error_code: int, error_string: str) -> None:
        """Makes the goal terminal."""
        self.status, self.error_code, self.error_string = status, error_code, error_string


@dataclass
class Running:
    """The merged trajectory executing now: its goals, the trajectory, where it started and when."""

    goals: list[Goal]
    trajectory: JointTrajectory
    start_positions: np.ndarray
    start_s: float
    allowed: tuple[str, ...]


def remaining_points(goal: Goal, now_s: float, min_step_s: float) -> tuple[TrajectoryPoint, ...]:
    """The points of ``goal`` still ahead at ``now_s``, timed from now (a goal past its points: hold its end)."""
    points = goal.goal.points
    if math.isnan(goal.start_s):
        return points
    elapsed = now_s - goal.start_s
    ahead = tuple(TrajectoryPoint(p.time_from_start_s - elapsed, p.positions, p.velocities, p.accelerations)
                  for p in points if p.time_from_start_s - elapsed >= min_step_s)
    return ahead or (TrajectoryPoint(min_step_s, points[-1].positions),)


def merged_trajectory(goals: Sequence[Goal], now_s: float, start: dict[str, float], min_step_s: float,
                      default_goal_time_s: float) -> JointTrajectory:
    """One trajectory over every joint of ``goals`` (exact when they share point times, else resampled).

    Args:
        goals: the goals to run together (distinct joints).
        now_s: robot time now (restarted goals continue with their remaining points).
        start: measured position of each joint now (where resampling starts from).
        min_step_s: the shortest first point time of a restarted goal (the control period).
        default_goal_time_s: goal time tolerance used when a goal gives none.
    """
    parts = [(g, remaining_points(g, now_s, min_step_s)) for g in goals]
    names = tuple(n for g, _ in parts for n in g.goal.names)
    tolerance = np.concatenate([np.where(np.isfinite(g.goal.goal_tolerance), g.goal.goal_tolerance, OPEN_TOLERANCE)
                                for g, _ in parts])
    goal_time = max(g.goal.goal_time_tolerance_s or default_goal_time_s for g, _ in parts)
    grids = [tuple(p.time_from_start_s for p in points) for _, points in parts]
    if all(grid == grids[0] for grid in grids):
        def column(k: int, attribute: str) -> np.ndarray | None:
            values = [getattr(points[k], attribute) for _, points in parts]
            return None if any(v is None for v in values) else np.concatenate(values)

        merged = []
        for k, time_s in enumerate(grids[0]):
            positions = column(k, "positions")
            assert positions is not None
            merged.append(TrajectoryPoint(time_s, positions, column(k, "velocities"), column(k, "accelerations")))
        return JointTrajectory(names, tuple(merged), tolerance, goal_time)
    times = sorted({t for grid in grids for t in grid})
    singles = [JointTrajectory(g.goal.names, points, np.ones(len(g.goal.names))) for g, points in parts]
    origins = [np.array([start[n] for n in g.goal.names]) for g, _ in parts]
    points = []
    for time_s in times:
        samples = [interpolate(single, origin, time_s) for single, origin in zip(singles, origins, strict=True)]
        points.append(TrajectoryPoint(time_s, np.concatenate([q for q, _ in samples]),
                                      np.concatenate([v for _, v in samples])))
    return JointTrajectory(names, tuple(points), tolerance, goal_time)


def judge(goals: Sequence[Goal], trajectory: JointTrajectory, result: TrajectoryResult) -> None:
    """Ends every goal of a finished execute by its outcome (FollowJointTrajectory result codes).

    ``reached``: SUCCEEDED. ``timed_out``: the goals whose joints missed their tolerance ABORTED with
    GOAL_TOLERANCE_VIOLATED, the others SUCCEEDED. ``collision`` (the simulator's contact monitor stopped the
    robot, as a safety layer would): ABORTED with PATH_TOLERANCE_VIOLATED. ``cancelled``: CANCELED.
    ``refused_limit``: ABORTED with INVALID_GOAL. The error string is the execute's message.
    """
    error = dict(zip(trajectory.joint_names, np.abs(result.final_error), strict=True))
    for goal in goals:
        if not goal.active:
            continue
        missed = any(error[n] > t for n, t in zip(goal.goal.names, goal.goal.goal_tolerance, strict=True))
        if result.status == "reached" or (result.status == "timed_out" and not missed):
            goal.end(a.STATUS_SUCCEEDED, a.SUCCESSFUL, "")
        elif result.status == "timed_out":
            goal.end(a.STATUS_ABORTED, a.GOAL_TOLERANCE_VIOLATED, result.message)
        elif result.status == "collision":
            goal.end(a.STATUS_ABORTED, a.PATH_TOLERANCE_VIOLATED, result.message)
        elif result.status == "refused_limit":
            goal.end(a.STATUS_ABORTED, a.INVALID_GOAL, result.message)
        else:
            goal.end(a.STATUS_CANCELED, a.SUCCESSFUL, result.message)


def path_violation(running: Running, names: Sequence[str], actual: np.ndarray, now_s: float) -> list[tuple[Goal, str]]:
    """The running goals whose joints left their path tolerance, with why (desired from the merged trajectory)."""
    desired, _ = interpolate(running.trajectory, running.start_positions, now_s - running.start_s)
    measured = dict(zip(names, actual, strict=True))
    wanted = dict(zip(running.trajectory.joint_names, desired, strict=True))
    found = []
    for goal in running.goals:
        if not goal.active:
            continue
        for name, tolerance in zip(goal.goal.names, goal.goal.path_tolerance, strict=True):
            off = measured[name] - wanted[name]
            if abs(off) > tolerance:
                found.append((goal, f"{name} is {off:+.4f} off its path (path tolerance {tolerance:.4f})"))
                break
    return found


class GoalBook:
    """Every goal the controllers accepted, the active ones first in line, terminal ones kept a while."""

    def __init__(self) -> None:
        self.goals: OrderedDict[bytes, Goal] = OrderedDict()
        self._anonymous = 0

    def add(self, goal: Goal) -> None:
        """Records ``goal`` (a topic trajectory gets a private key)."""
        key = goal.uuid
        if key is None:
            self._anonymous += 1
            key = b"topic" + self._anonymous.to_bytes(11, "little")
        self.goals[key] = goal
        while len(self.goals) > KEPT_GOALS:  # forget the oldest finished goal (active ones stay)
            finished = next((k for k, g in self.goals.items() if not g.active), None)
            if finished is None:
                break
            del self.goals[finished]

    def get(self, uuid: bytes) -> Goal | None:
        """The goal of ``uuid``, or None."""
        return self.goals.get(uuid)

    def active(self, controller: str | None = None) -> list[Goal]:
        """The active goals (of ``controller``), oldest first."""
        return [g for g in self.goals.values() if g.active and (controller is None or g.controller == controller)]

    def of(self, controller: str) -> list[Goal]:
        """Every kept goal of ``controller`` (for its status topic)."""
        return [g for g in self.goals.values() if g.controller == controller and g.uuid is not None]
