"""The served controllers' goal bookkeeping (no physics, no Zenoh): merging, restarts, results, path checks."""

from __future__ import annotations

import numpy as np
import pytest

from skills.driver import JointTrajectory, TrajectoryPoint, TrajectoryResult
from skills.trajectory import interpolate
from skills.wire import actions as a
from skills.wire.actions import ControllerGoal, GoalRejected
from skills.wire.messages import decode, encode
from twin.wire.goals import (
    KEPT_GOALS,
    OPEN_TOLERANCE,
    Goal,
    GoalBook,
    Running,
    judge,
    merged_trajectory,
    path_violation,
)

TORSO = ("torso_lift_joint",)
ARM = ("arm_left_1_joint", "arm_left_2_joint")


def goal(controller: str, names: tuple[str, ...], times: tuple[float, ...], tolerance: float = 0.01,
         path: float = np.inf) -> Goal:
    points = tuple(TrajectoryPoint(t, np.full(len(names), 0.1 * (k + 1)), np.zeros(len(names)))
                   for k, t in enumerate(times))
    request = ControllerGoal(names, points, 0.0, np.full(len(names), tolerance), np.full(len(names), path), 0.5)
    return Goal(bytes(16), controller, request, 0.0)


def test_goals_with_the_same_times_merge_exactly() -> None:
    torso, arm = goal("torso_controller", TORSO, (0.5, 1.0)), goal("arm_left_controller", ARM, (0.5, 1.0))
    merged = merged_trajectory([torso, arm], 0.0, dict.fromkeys(TORSO + ARM, 0.0), 1 / 240, 1.0)
    assert merged.joint_names == TORSO + ARM
    assert [p.time_from_start_s for p in merged.points] == [0.5, 1.0]
    np.testing.assert_array_equal(merged.points[1].positions, [0.2, 0.2, 0.2])
    assert merged.goal_time_tolerance_s == 0.5


def test_goals_with_different_times_are_resampled_on_the_union_of_their_times() -> None:
    torso, arm = goal("torso_controller", TORSO, (1.0,)), goal("arm_left_controller", ARM, (0.5, 2.0))
    start = dict.fromkeys(TORSO + ARM, 0.0)
    merged = merged_trajectory([torso, arm], 0.0, start, 1 / 240, 1.0)
    assert [p.time_from_start_s for p in merged.points] == [0.5, 1.0, 2.0]
    alone = JointTrajectory(TORSO, torso.goal.points, np.ones(1))
    np.testing.assert_allclose(merged.points[0].positions[0], interpolate(alone, np.zeros(1), 0.5)[0][0])
    np.testing.assert_allclose(merged.points[-1].positions, [0.1, 0.2, 0.2])  # the torso holds its end


def test_a_restarted_goal_continues_with_its_remaining_points() -> None:
    arm = goal("arm_left_controller", ARM, (0.5, 1.0, 1.5))
    arm.start_s = 10.0
    merged = merged_trajectory([arm], 10.6, dict.fromkeys(ARM, 0.0), 1 / 240, 1.0)
    np.testing.assert_allclose([p.time_from_start_s for p in merged.points], [0.4, 0.9])
    arm.start_s = 0.0  # long past its points: it holds its end
    [only] = merged_trajectory([arm], 5.0, dict.fromkeys(ARM, 0.0), 1 / 240, 1.0).points
    np.testing.assert_array_equal(only.positions, arm.goal.points[-1].positions)


def test_an_unchecked_tolerance_is_open_in_the_merged_trajectory() -> None:
    loose = goal("torso_controller", TORSO, (1.0,), tolerance=np.inf)
    merged = merged_trajectory([loose], 0.0, dict.fromkeys(TORSO, 0.0), 1 / 240, 1.0)
    assert merged.goal_tolerance[0] == OPEN_TOLERANCE


@pytest.mark.parametrize(("status", "expected"), [
    ("reached", (a.STATUS_SUCCEEDED, a.SUCCESSFUL)),
    ("collision", (a.STATUS_ABORTED, a.PATH_TOLERANCE_VIOLATED)),
    ("refused_limit", (a.STATUS_ABORTED, a.INVALID_GOAL)),
    ("cancelled", (a.STATUS_CANCELED, a.SUCCESSFUL)),
])
def test_results_map_to_the_action_codes(status: str, expected: tuple[int, int]) -> None:
    torso = goal("torso_controller", TORSO, (1.0,))
    trajectory = merged_trajectory([torso], 0.0, dict.fromkeys(TORSO, 0.0), 1 / 240, 1.0)
    judge([torso], trajectory, TrajectoryResult(status, TORSO, np.zeros(1), "why", 1.0))  # type: ignore[arg-type]
    assert (torso.status, torso.error_code) == expected


def test_a_timeout_aborts_only_the_goals_that_missed() -> None:
    torso, arm = goal("torso_controller", TORSO, (1.0,)), goal("arm_left_controller", ARM, (1.0,))
    trajectory = merged_trajectory([torso, arm], 0.0, dict.fromkeys(TORSO + ARM, 0.0), 1 / 240, 1.0)
    judge([torso, arm], trajectory, TrajectoryResult("timed_out", TORSO + ARM, np.array([0.0, 0.5, 0.0]),
                                                     "arm_left_1_joint is off", 1.5))
    assert torso.status == a.STATUS_SUCCEEDED
    assert (arm.status, arm.error_code, arm.error_string) == (a.STATUS_ABORTED, a.GOAL_TOLERANCE_VIOLATED,
                                                              "arm_left_1_joint is off")


def test_a_path_violation_names_the_joint() -> None:
    arm = goal("arm_left_controller", ARM, (1.0,), path=0.01)
    trajectory = merged_trajectory([arm], 0.0, dict.fromkeys(ARM, 0.0), 1 / 240, 1.0)
    running = Running([arm], trajectory, np.zeros(2), 0.0, ())
    assert path_violation(running, ARM, interpolate(trajectory, np.zeros(2), 0.5)[0], 0.5) == []
    [(found, why)] = path_violation(running, ARM, np.array([0.0, 0.0]), 0.5)
    assert found is arm and "arm_left_1_joint" in why


def test_the_book_keeps_active_goals_and_forgets_old_finished_ones() -> None:
    book = GoalBook()
    first = goal("torso_controller", TORSO, (1.0,))
    first.uuid = bytes([1] * 16)
    book.add(first)
    for k in range(300):
        done = goal("arm_left_controller", ARM, (1.0,))
        done.uuid = k.to_bytes(16, "little")
        done.end(a.STATUS_SUCCEEDED, a.SUCCESSFUL, "")
        book.add(done)
    assert book.get(bytes([1] * 16)) is first and book.active() == [first]
    assert len(book.goals) == KEPT_GOALS and first.uuid in book.goals  # the active goal stays, old results go


def test_goal_requests_round_trip_and_bad_ones_are_rejected() -> None:
    points = [TrajectoryPoint(0.5, np.array([0.1, 0.2])), TrajectoryPoint(1.0, np.array([0.3, 0.4]))]
    payload = a.send_goal_request(bytes(range(16)), ARM, points, 0.0, [0.01, 0.02], 0.5, path_tolerance=[0.1, 0.0])
    uuid, parsed = a.parse_goal(payload, ARM + ("arm_left_3_joint",))
    assert uuid == bytes(range(16)) and parsed.names == ARM
    assert [p.time_from_start_s for p in parsed.points] == [0.5, 1.0]
    np.testing.assert_array_equal(parsed.goal_tolerance, [0.01, 0.02])
    assert parsed.path_tolerance[0] == 0.1 and np.isinf(parsed.path_tolerance[1])  # 0: not checked
    with pytest.raises(GoalRejected, match="joint_names"):
        a.parse_goal(payload, TORSO)
    message = decode(payload, "control_msgs/action/FollowJointTrajectory_SendGoal_Request")
    message.goal.trajectory.points[1].time_from_start.sec = 0
    message.goal.trajectory.points[1].time_from_start.nanosec = 0
    with pytest.raises(GoalRejected, match="increasing"):
        a.parse_goal(encode(message, "control_msgs/action/FollowJointTrajectory_SendGoal_Request"), ARM)
