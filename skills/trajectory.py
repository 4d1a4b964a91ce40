"""Time parameterisation of joint moves within the robot's limits (ruckig), and trajectory interpolation.

A skill move is a straight line in joint space from the measured configuration to a goal (the line the collision
check samples). :func:`straight_trajectory` times it with ruckig as a one-dimensional, jerk-limited, time-optimal
profile of the path parameter s in [0, 1]: along a straight line each joint's velocity, acceleration and jerk are
``delta_i`` times those of s, so the tightest joint sets the bound on s and the line is kept exactly (ruckig's own
multi-DoF phase synchronisation left the line in 102 of 200 random moves; ``docs/benchmarks.md``). The profile is
sampled into a :class:`skills.driver.JointTrajectory` with positions, velocities and accelerations per point.

:func:`interpolate` is the one interpolation rule drivers use between points (cubic Hermite where velocities are
given, linear otherwise; the start state is the measured position at rest).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from typing import Final

import numpy as np
import ruckig

from skills.config import MotionConfig
from skills.driver import Array, JointLimits, JointTrajectory, TrajectoryPoint
from skills.errors import SkillsError

#: Nanoseconds per second (ROS 2 times and durations count whole nanoseconds).
NS_PER_S: Final[int] = 1_000_000_000

#: Joint moves shorter than this (per joint, m or rad) count as no move.
STILL_M: float = 1e-9


class TrajectoryPlanningError(SkillsError):
    """ruckig could not time a move (it reports an error code)."""


def _path_bounds(delta: Array, limits: JointLimits, motion: MotionConfig) -> tuple[float, float, float]:
    moving = np.abs(delta) > STILL_M
    length = np.abs(delta[moving])
    velocity = float(np.min(limits.velocity[moving] * motion.velocity_scale / length))
    acceleration = float(np.min(limits.acceleration[moving] * motion.acceleration_scale / length))
    jerk = acceleration * motion.jerk_per_acceleration_hz
    return velocity, acceleration, jerk


def path_profile(velocity: float, acceleration: float, jerk: float) -> ruckig.Trajectory:
    """The time-optimal rest-to-rest profile of s from 0 to 1 under the given bounds (ruckig)."""
    generator = ruckig.Ruckig(1)
    request = ruckig.InputParameter(1)
    request.current_position = [0.0]
    request.target_position = [1.0]
    request.max_velocity = [velocity]
    request.max_acceleration = [acceleration]
    request.max_jerk = [jerk]
    profile = ruckig.Trajectory(1)
    status = generator.calculate(request, profile)
    if status not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise TrajectoryPlanningError(f"ruckig could not time the move: {status}")
    return profile


def whole_ns(time_s: float) -> float:
    """``time_s`` rounded to whole nanoseconds: what a ROS ``Duration`` carries, so the time crosses the wire exact."""
    return round(time_s * NS_PER_S) / NS_PER_S


def straight_trajectory(names: Sequence[str], start: Array, goal: Array, limits: JointLimits,
                        motion: MotionConfig) -> JointTrajectory:
    """A jerk-limited, time-optimal trajectory along the straight joint line from ``start`` to ``goal``.

    Point times are whole nanoseconds (:func:`whole_ns`), so a robot behind ROS 2 runs exactly these times.
    Velocities and accelerations stay within ``motion.velocity_scale`` / ``motion.acceleration_scale`` of
    ``limits``; points are ``motion.trajectory_sample_s`` apart and the last one lies on ``goal`` at rest. A move
    with no length is a single point at ``goal`` after one sample period.

    Raises:
        TrajectoryPlanningError: ruckig failed (should not happen for finite bounds).
    """
    start = np.asarray(start, dtype=np.float64)
    goal = np.asarray(goal, dtype=np.float64)
    delta = goal - start
    tolerance = np.array([motion.goal_tolerance_for(n) for n in names])
    if not np.any(np.abs(delta) > STILL_M):
        return JointTrajectory(tuple(names), (TrajectoryPoint(whole_ns(motion.trajectory_sample_s), goal),), tolerance,
                               motion.goal_time_tolerance_s)
    profile = path_profile(*_path_bounds(delta, limits.subset(names), motion))
    duration = float(profile.duration)
    count = max(1, math.ceil(duration / motion.trajectory_sample_s - 1e-9))
    points = []
    for index in range(1, count + 1):
        time_s = whole_ns(duration * index / count)
        s, s_dot, s_ddot = (value[0] for value in profile.at_time(time_s))
        if index == count:
            s, s_dot, s_ddot = 1.0, 0.0, 0.0
        points.append(TrajectoryPoint(time_s, start + delta * s, delta * s_dot, delta * s_ddot))
    return JointTrajectory(tuple(names), tuple(points), tolerance, motion.goal_time_tolerance_s)


def interpolate(trajectory: JointTrajectory, start: Array, time_s: float) -> tuple[Array, Array]:
    """Desired (positions, velocities) of ``trajectory`` at ``time_s`` after its start from ``start`` at rest.

    Cubic Hermite between points that both give velocities, linear otherwise; before the first point from
    ``start`` (velocity 0); after the last point its positions at rest.
    """
    points = trajectory.points
    if time_s >= points[-1].time_from_start_s:
        return points[-1].positions.copy(), np.zeros(len(trajectory.joint_names))
    index = bisect.bisect_right([p.time_from_start_s for p in points], time_s)
    point = points[index]
    if index == 0:
        previous_t, previous_q = 0.0, np.asarray(start, dtype=np.float64)
        previous_v: Array | None = np.zeros(len(trajectory.joint_names))
    else:
        before = points[index - 1]
        previous_t, previous_q, previous_v = before.time_from_start_s, before.positions, before.velocities
    span = point.time_from_start_s - previous_t
    u = (time_s - previous_t) / span
    if previous_v is None or point.velocities is None:
        return previous_q + (point.positions - previous_q) * u, (point.positions - previous_q) / span
    h00, h10, h01, h11 = 2 * u**3 - 3 * u**2 + 1, u**3 - 2 * u**2 + u, -2 * u**3 + 3 * u**2, u**3 - u**2
    d00, d10, d01, d11 = 6 * u**2 - 6 * u, 3 * u**2 - 4 * u + 1, -6 * u**2 + 6 * u, 3 * u**2 - 2 * u
    q = h00 * previous_q + h10 * span * previous_v + h01 * point.positions + h11 * span * point.velocities
    v = (d00 * previous_q + d10 * span * previous_v + d01 * point.positions + d11 * span * point.velocities) / span
    return q, v
