"""Driver conformance suite (contract v2): runs against any driver factory.

``pytest tests/conformance --driver package.module:factory`` (repeatable; default: the twin and the kinematic fake)
or ``emdb check-driver package.module:factory``. The factory returns a :class:`skills.operator.DriverUnderTest`;
tests marked ``operator`` ask its operator to place or remove objects (a person on a real robot: deselect them
with ``-m "not operator"``).
"""

from __future__ import annotations

import threading
from collections.abc import Iterator

import numpy as np
import pytest

from skills.config import MotionConfig
from skills.driver import (
    ATTACH_TOLERANCE_M,
    BASE_FRAME,
    OBJECT_KINDS,
    Detection,
    JointState,
    JointTrajectory,
    RobotDriver,
    TrajectoryPoint,
)
from skills.errors import DriverDisconnected, TrajectoryError, UnknownName
from skills.hand import held_centre_m
from skills.kinematics import RobotKinematics, Side, chain_joint_names, raw_robot_urdf
from skills.operator import DriverUnderTest, FruitRequest, load_factory
from skills.trajectory import straight_trajectory

MOTION = MotionConfig()
SIDE_CASES: tuple[Side, Side] = ("left", "right")
#: Measured speed between two of the driver's joint states, as a share of the velocity limit (the skills plan at
#: ``MotionConfig.velocity_scale`` of it).
MAX_SPEED_RATIO = 1.0
#: Measured acceleration (from the reported velocities) as a share of the acceleration limit; tracking adds some.
MAX_ACCELERATION_RATIO = 1.5
#: How far a reported velocity may be from the velocity the positions show, as a share of the velocity limit.
VELOCITY_AGREEMENT = 0.15
#: Distances either side of the stated grasp distance at which an attach is tried (m).
THRESHOLD_MARGIN_M = 0.001


@pytest.fixture(scope="module")
def made(driver_spec: str) -> Iterator[DriverUnderTest]:
    under_test = load_factory(driver_spec)()
    under_test.driver.connect(timeout_s=10.0)
    yield under_test
    under_test.close()


@pytest.fixture(scope="module")
def kinematics(made: DriverUnderTest) -> RobotKinematics:
    return RobotKinematics.from_urdf(made.robot_urdf or raw_robot_urdf())


@pytest.fixture
def driver(made: DriverUnderTest) -> RobotDriver:
    made.driver.connect(timeout_s=10.0)
    made.operator.remove_objects()
    made.operator.home()
    return made.driver


def _move(driver: RobotDriver, side: Side, delta: np.ndarray) -> tuple[JointTrajectory, np.ndarray]:
    names = chain_joint_names(side)
    start = driver.joint_state(names).positions
    goal = start + delta
    return straight_trajectory(names, start, goal, driver.joint_limits(names), MOTION), goal


def _palm(driver: RobotDriver, kinematics: RobotKinematics, side: Side) -> tuple[np.ndarray, np.ndarray]:
    chain = kinematics.chains[side]
    pose = chain.palm_pose(driver.joint_state(chain.joint_names).positions)
    return np.array(pose.translation), np.array(pose.rotation[:, 0])


# ---------------------------------------------------------------------------------------- lifecycle and time


def test_close_disconnects_and_connect_resumes_where_it_was(made: DriverUnderTest, driver: RobotDriver) -> None:
    before = driver.joint_state()
    driver.close()
    assert not driver.is_connected
    with pytest.raises(DriverDisconnected):
        driver.joint_state()
    with pytest.raises(DriverDisconnected):
        driver.detect()
    assert driver.attach("left", "anything").status == "disconnected"
    driver.close()  # idempotent
    driver.connect(timeout_s=10.0)
    assert driver.is_connected
    after = driver.joint_state()
    np.testing.assert_allclose(after.positions, before.positions, atol=2e-3)
    assert after.stamp_s >= before.stamp_s


def test_execute_when_closed_raises(driver: RobotDriver) -> None:
    trajectory, _ = _move(driver, "left", np.zeros(8))
    driver.close()
    with pytest.raises(DriverDisconnected):
        driver.execute(trajectory)
    driver.connect(timeout_s=10.0)


def test_context_manager_connects_and_closes(driver: RobotDriver) -> None:
    driver.close()
    with driver as entered:
        assert entered is driver and driver.is_connected
    assert not driver.is_connected
    driver.connect(timeout_s=10.0)


def test_time_is_monotonic_and_advances_by_the_requested_duration(driver: RobotDriver) -> None:
    before = driver.time_s()
    driver.advance(0.5)
    after = driver.time_s()
    assert after - before == pytest.approx(0.5, abs=0.02)
    assert driver.joint_state().stamp_s >= after - 0.02


def test_joint_state_is_stamped_and_in_the_base_frame(driver: RobotDriver) -> None:
    names = chain_joint_names("right")
    state = driver.joint_state(names)
    assert state.names == names and state.frame_id == BASE_FRAME
    assert state.positions.shape == state.velocities.shape == state.efforts.shape == (8,)
    assert abs(state.stamp_s - driver.time_s()) <= 0.05
    assert set(names) <= set(driver.joint_names)


def test_limits_are_complete_and_positive(driver: RobotDriver) -> None:
    limits = driver.joint_limits()
    assert limits.names == driver.joint_names
    assert np.all(limits.lower < limits.upper)
    assert np.all(limits.velocity > 0) and np.all(limits.effort > 0) and np.all(limits.acceleration > 0)


# ---------------------------------------------------------------------------------------- trajectories


@pytest.mark.parametrize("side", SIDE_CASES)
def test_trajectory_reaches_its_goal_within_tolerance(driver: RobotDriver, side: Side) -> None:
    delta = np.array([0.0, 0.15, -0.1, 0.1, -0.15, 0.2, 0.1, -0.2])
    trajectory, goal = _move(driver, side, delta)
    result = driver.execute(trajectory)
    assert result.ok, result.message
    assert result.status == "reached" and result.joint_names == trajectory.joint_names
    assert np.all(np.abs(result.final_error) <= trajectory.goal_tolerance)
    measured = driver.joint_state(trajectory.joint_names).positions
    np.testing.assert_allclose(measured, goal, atol=float(np.max(trajectory.goal_tolerance)))
    assert result.duration_s >= trajectory.duration_s - 0.02


def _recorded_move(driver: RobotDriver, side: Side) -> tuple[JointTrajectory, list[JointState]]:
    names = chain_joint_names(side)
    limits = driver.joint_limits(names)
    towards_middle = np.sign((limits.lower + limits.upper) / 2 - driver.joint_state(names).positions)
    delta = 0.35 * towards_middle  # a brisk move of every arm joint, well inside the range
    delta[0] = 0.0
    trajectory, _ = _move(driver, side, delta)
    states: list[JointState] = []
    assert driver.execute(trajectory, feedback=states.append).ok
    states.append(driver.joint_state(trajectory.joint_names))
    return trajectory, states


def test_measured_motion_stays_within_the_velocity_and_acceleration_limits(driver: RobotDriver) -> None:
    """Judged from the driver's own joint states and clock: what a real robot's motion would be judged on."""
    trajectory, states = _recorded_move(driver, "left")
    limits = driver.joint_limits(trajectory.joint_names)
    stamps = np.array([s.stamp_s for s in states])
    assert len(states) >= 10 and np.all(np.diff(stamps) >= 0)
    moving = np.diff(stamps) > 0
    dt = np.diff(stamps)[moving][:, None]
    speed = np.abs(np.diff([s.positions for s in states], axis=0))[moving] / dt
    assert np.max(speed / limits.velocity) <= MAX_SPEED_RATIO, np.max(speed / limits.velocity, axis=0)
    acceleration = np.abs(np.diff([s.velocities for s in states], axis=0))[moving] / dt
    assert np.max(acceleration / limits.acceleration) <= MAX_ACCELERATION_RATIO


def test_reported_velocities_and_efforts_match_the_motion(driver: RobotDriver) -> None:
    trajectory, states = _recorded_move(driver, "right")
    limits = driver.joint_limits(trajectory.joint_names)
    stamps = np.array([s.stamp_s for s in states])
    positions = np.array([s.positions for s in states])
    velocities = np.array([s.velocities for s in states])
    inner = slice(1, len(states) - 1)  # central differences where both neighbours exist
    span = (stamps[2:] - stamps[:-2])[:, None]
    shown = (positions[2:] - positions[:-2]) / np.where(span > 0, span, np.inf)
    assert np.max(np.abs(velocities[inner] - shown) / limits.velocity) <= VELOCITY_AGREEMENT
    assert np.max(np.abs(velocities)) > 0.1 * float(np.min(limits.velocity))  # it did report motion
    efforts = np.array([s.efforts for s in states])
    assert np.all(np.isfinite(efforts)) and np.all(np.abs(efforts) <= limits.effort * 1.001)


def test_the_clock_is_monotonic_across_execute_and_connect(driver: RobotDriver) -> None:
    seen = [driver.time_s(), driver.joint_state().stamp_s]
    trajectory, states = _recorded_move(driver, "left")
    seen += [s.stamp_s for s in states] + [driver.time_s()]
    driver.close()
    driver.connect(timeout_s=10.0)
    seen += [driver.time_s(), driver.joint_state().stamp_s]
    driver.advance(0.1)
    seen += [driver.time_s(), driver.joint_state().stamp_s]
    assert np.all(np.diff(seen) >= 0), seen
    assert seen[-1] > seen[0] + trajectory.duration_s


def test_a_target_beyond_a_position_limit_is_refused_and_nothing_moves(driver: RobotDriver) -> None:
    names = chain_joint_names("left")
    start = driver.joint_state(names).positions
    upper = driver.joint_limits(names).upper
    beyond = start.copy()
    beyond[2] = upper[2] + 0.2
    trajectory = JointTrajectory(names, (TrajectoryPoint(5.0, beyond),), np.full(8, 0.02))
    result = driver.execute(trajectory)
    assert result.status == "refused_limit"
    assert names[2] in result.message
    np.testing.assert_allclose(driver.joint_state(names).positions, start, atol=2e-3)


def test_a_too_fast_trajectory_is_refused(driver: RobotDriver) -> None:
    names = chain_joint_names("right")
    start = driver.joint_state(names).positions
    goal = start.copy()
    goal[1] += 0.5
    velocity = driver.joint_limits(names).velocity[1]
    trajectory = JointTrajectory(names, (TrajectoryPoint(0.5 * 0.5 / velocity, goal),), np.full(8, 0.02))
    assert driver.execute(trajectory).status == "refused_limit"
    np.testing.assert_allclose(driver.joint_state(names).positions, start, atol=2e-3)


def test_stop_cancels_a_running_trajectory(driver: RobotDriver) -> None:
    delta = np.array([0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    trajectory, goal = _move(driver, "left", delta)
    start_s = driver.time_s()
    calls = []

    def feedback(state: object) -> None:
        calls.append(state)
        if driver.time_s() - start_s >= 0.2:
            driver.stop()

    result = driver.execute(trajectory, feedback=feedback)
    assert result.status == "cancelled"
    assert calls and result.duration_s < trajectory.duration_s
    stopped = driver.joint_state(trajectory.joint_names).positions
    driver.advance(0.3)
    np.testing.assert_allclose(driver.joint_state(trajectory.joint_names).positions, stopped, atol=0.02)
    assert abs(stopped[1] - goal[1]) > 0.05  # it did not get there


def test_stop_from_another_thread_while_idle_is_harmless(driver: RobotDriver) -> None:
    thread = threading.Thread(target=driver.stop)
    thread.start()
    thread.join()
    trajectory, _ = _move(driver, "right", np.array([0.0, 0.1, 0, 0, 0, 0, 0, 0]))
    assert driver.execute(trajectory).ok  # an earlier stop does not cancel the next trajectory


def test_moving_a_hand_into_the_table_stops_with_a_collision(driver: RobotDriver,
                                                            kinematics: RobotKinematics) -> None:
    side: Side = "left"
    chain = kinematics.chains[side]
    generator = np.random.default_rng(0)
    start = driver.joint_state(chain.joint_names).positions
    for _ in range(20000):
        q = generator.uniform(chain.lower, chain.upper)
        q[0] = start[0]
        palm = chain.palm_pose(q).translation
        if 0.45 < palm[0] < 0.7 and 0.1 < palm[1] < 0.4 and 0.60 < palm[2] < 0.70:  # below the 0.75 m table top
            break
    assert driver.check_collision(chain.joint_names, q) != ""
    trajectory = straight_trajectory(chain.joint_names, start, q, driver.joint_limits(chain.joint_names), MOTION)
    result = driver.execute(trajectory)
    assert result.status == "collision", result
    assert result.message


def test_failure_paths_raise_typed_errors(driver: RobotDriver) -> None:
    with pytest.raises(UnknownName):
        driver.joint_state(["no_such_joint"])
    with pytest.raises(UnknownName):
        driver.execute(JointTrajectory(("no_such_joint",), (TrajectoryPoint(1.0, np.zeros(1)),), np.full(1, 0.1)))
    with pytest.raises(TrajectoryError):
        JointTrajectory(("a", "b"), (TrajectoryPoint(1.0, np.zeros(1)),), np.full(2, 0.1))
    with pytest.raises(TrajectoryError):
        JointTrajectory(("a",), (TrajectoryPoint(1.0, np.zeros(1)), TrajectoryPoint(0.5, np.ones(1))), np.full(1, 0.1))
    assert driver.attach("left", "no_such_object").status == "not_graspable"
    assert driver.release("left") is None


# ---------------------------------------------------------------------------------------- perception


def test_detections_are_stamped_framed_and_cover_every_fixture(driver: RobotDriver) -> None:
    now = driver.time_s()
    detections = driver.detect()
    assert set(OBJECT_KINDS) - {"fruit"} <= {d.kind for d in detections}
    for detection in detections:
        assert detection.frame_id == BASE_FRAME
        assert abs(detection.stamp_s - now) <= 0.05
        assert detection.position_m.shape == (3,) and detection.size_m > 0 and detection.height_m > 0


def test_button_light_is_readable(driver: RobotDriver) -> None:
    assert isinstance(driver.button_light(), bool)


# ---------------------------------------------------------------------------------------- operator: objects


@pytest.mark.operator
def test_attach_far_from_the_palm_is_refused(made: DriverUnderTest, driver: RobotDriver,
                                             kinematics: RobotKinematics) -> None:
    palm, _ = _palm(driver, kinematics, "left")
    name = made.operator.place_fruit(FruitRequest(0.06), (0.60, 0.30, 0.78))
    result = driver.attach("left", name)
    assert result.status == "too_far" and not result.ok
    assert result.distance_m > 0.05
    assert driver.held_object("left") is None


@pytest.mark.operator
@pytest.mark.parametrize("side", SIDE_CASES)
def test_attach_in_the_grasp_region_holds_carries_and_releases(made: DriverUnderTest, driver: RobotDriver,
                                                               kinematics: RobotKinematics, side: Side) -> None:
    palm, normal = _palm(driver, kinematics, side)
    request = FruitRequest(0.06)
    probe = _fruit_probe(request)
    centre = held_centre_m(palm, normal, probe) + normal * 0.002  # 2 mm off the palm: inside the tolerance
    name = made.operator.place_fruit(request, tuple(float(v) for v in centre))
    result = driver.attach(side, name)
    assert result.ok, result.message
    assert driver.held_object(side) == name and result.distance_m <= 0.005
    other: Side = "right" if side == "left" else "left"
    assert driver.attach(other, name).status == "too_far"  # a hand-over needs the other palm there too
    start = next(d for d in driver.detect() if d.name == name).position_m
    trajectory, _ = _move(driver, side, np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3]))
    assert driver.execute(trajectory, allowed_contacts=(name,)).ok
    carried = next(d for d in driver.detect() if d.name == name).position_m
    assert np.linalg.norm(carried - start) > 0.005  # it moved with the hand
    palm_after, normal_after = _palm(driver, kinematics, side)
    assert np.linalg.norm(carried - held_centre_m(palm_after, normal_after, probe)) < 0.01  # touching the palm
    assert driver.release(side) == name
    assert driver.held_object(side) is None and driver.release(side) is None


@pytest.mark.operator
def test_grasps_are_refused_just_beyond_the_stated_distance_and_taken_just_inside(
        made: DriverUnderTest, driver: RobotDriver, kinematics: RobotKinematics) -> None:
    palm, normal = _palm(driver, kinematics, "left")
    request = FruitRequest(0.06)
    probe = _fruit_probe(request)
    for offset, expected in ((ATTACH_TOLERANCE_M + THRESHOLD_MARGIN_M, "too_far"),
                             (ATTACH_TOLERANCE_M - THRESHOLD_MARGIN_M, "attached")):
        made.operator.remove_objects()
        centre = held_centre_m(palm, normal, probe) + normal * offset
        name = made.operator.place_fruit(request, tuple(float(v) for v in centre))
        result = driver.attach("left", name)
        assert result.status == expected, (offset, result)
        assert result.distance_m == pytest.approx(offset, abs=THRESHOLD_MARGIN_M / 2)
    assert driver.release("left") is not None


@pytest.mark.operator
def test_the_scale_counts_only_what_rests_on_it(made: DriverUnderTest, driver: RobotDriver) -> None:
    scale = next(d for d in driver.detect() if d.kind == "scale")
    request = FruitRequest(0.06, "cylinder", 0.12)
    above = scale.top_z_m + request.size_m * 0.8 / 2 + 0.02  # held 2 cm above the plate
    made.operator.place_fruit(request, (scale.position_m[0], scale.position_m[1], above))
    driver.advance(0.5)
    assert not driver.scale_reading().active
    assert driver.scale_reading().mass_kg == pytest.approx(0.0, abs=0.003)


@pytest.mark.operator
def test_the_scale_is_active_with_a_fruit_on_it(made: DriverUnderTest, driver: RobotDriver) -> None:
    scale = next(d for d in driver.detect() if d.kind == "scale")
    request = FruitRequest(0.06, "cylinder", 0.12)
    assert not driver.scale_reading().active
    made.operator.place_fruit(request, (scale.position_m[0], scale.position_m[1],
                                        scale.top_z_m + request.size_m * 0.8 / 2))
    driver.advance(0.5)
    reading = driver.scale_reading()
    assert reading.active and reading.mass_kg == pytest.approx(0.12, rel=0.1)
    made.operator.remove_objects()
    driver.advance(0.2)
    assert not driver.scale_reading().active


@pytest.mark.operator
def test_the_operator_switches_the_fake_light(made: DriverUnderTest, driver: RobotDriver) -> None:
    made.operator.set_button_light(True)
    assert driver.button_light()
    made.operator.set_button_light(False)
    assert not driver.button_light()


def _fruit_probe(request: FruitRequest) -> Detection:
    height = request.size_m if request.shape == "sphere" else request.size_m * 0.8
    return Detection("probe", "fruit", np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]), request.size_m, height, 0.0)
