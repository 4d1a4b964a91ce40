"""The Zenoh driver against ``emdb serve`` in another process: motion, hands, perception, stop, faults."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from skills.driver import JointTrajectory, TrajectoryPoint
from skills.errors import DriverDisconnected, SkillsConfigError
from skills.operator import FruitRequest
from skills.wire import keys
from skills.zenoh_driver import WireSceneOperator, ZenohDriver, ZenohDriverConfig
from tests.twin.wire.served import Served, start_server

pytest.importorskip("zenoh")
pytestmark = pytest.mark.slow

ARM = ("arm_left_1_joint", "arm_left_2_joint", "arm_left_4_joint")


@pytest.fixture
def driver(served: Served) -> Iterator[ZenohDriver]:
    made = ZenohDriver(ZenohDriverConfig(endpoint=served.endpoint, reply_timeout_s=5.0))
    made.connect(timeout_s=20.0)
    WireSceneOperator(made).home()
    yield made
    made.close()


def _move(driver: ZenohDriver, delta: float, duration_s: float = 0.8) -> JointTrajectory:
    start = driver.joint_state(ARM).positions
    points = tuple(TrajectoryPoint(duration_s * k / 8, start + delta * k / 8) for k in range(1, 9))
    return JointTrajectory(ARM, points, np.full(len(ARM), 0.02))


def test_connect_reads_joints_limits_and_lockstep_clock(driver: ZenohDriver) -> None:
    assert driver.lockstep
    assert driver.collision_on_robot  # the served twin answers the probe, so a run asks it (the in-process check)
    assert "torso_lift_joint" in driver.joint_names and "arm_right_7_joint" in driver.joint_names
    limits = driver.joint_limits(["torso_lift_joint"])
    assert limits.lower[0] == pytest.approx(0.0) and limits.upper[0] > 0.3
    before = driver.time_s()
    driver.advance(0.25)
    assert driver.time_s() == pytest.approx(before + 0.25, abs=1e-6)


def test_a_trajectory_reaches_its_goal_over_the_wire(driver: ZenohDriver) -> None:
    trajectory = _move(driver, -0.15)
    seen: list[float] = []
    start = driver.time_s()
    result = driver.execute(trajectory, feedback=lambda state: seen.append(state.stamp_s))
    assert result.status == "reached", result.message
    assert result.max_error <= 0.02
    assert driver.time_s() >= start + trajectory.duration_s - 1e-6
    assert seen and all(b >= a for a, b in zip(seen, seen[1:], strict=False))
    assert np.allclose(driver.joint_state(ARM).positions, trajectory.goal, atol=0.02)


def test_a_limit_violation_is_refused_before_anything_moves(driver: ZenohDriver) -> None:
    before = driver.joint_state(ARM).positions
    result = driver.execute(_move(driver, 5.0, duration_s=0.2))
    assert result.status == "refused_limit" and "arm_left" in result.message
    assert np.allclose(driver.joint_state(ARM).positions, before, atol=1e-6)


def test_stop_from_feedback_cancels_the_running_trajectory(driver: ZenohDriver) -> None:
    trajectory = _move(driver, -0.15, duration_s=3.0)
    start = driver.time_s()

    def stop_late(state: object) -> None:
        if driver.time_s() > start + 0.5:
            driver.stop()

    result = driver.execute(trajectory, feedback=stop_late)
    assert result.status == "cancelled"
    assert result.duration_s < 2.0


def test_hands_perception_sensors_and_speech(driver: ZenohDriver) -> None:
    operator = WireSceneOperator(driver)
    operator.remove_objects()
    name = operator.place_fruit(FruitRequest(size_m=0.06), (0.55, 0.3, 0.9))
    assert name in [d.name for d in driver.detect()]
    far = driver.attach("left", name)
    assert far.status == "too_far" and driver.held_object("left") is None
    assert driver.attach("left", "scale").status == "not_graspable"
    assert driver.release("left") is None
    operator.set_button_light(True)
    assert driver.button_light()
    operator.set_button_light(False)
    assert not driver.button_light()
    reading = driver.scale_reading()
    assert reading.mass_kg == pytest.approx(0.0, abs=1e-3) and not reading.active
    driver.say("over the wire")
    operator.remove_objects()
    assert "fruit" not in [d.kind for d in driver.detect()]


def test_the_experimenter_moves_a_fruit_over_the_wire(driver: ZenohDriver) -> None:
    """``move_fruit`` (the experimenter's help after failed picks) sets a fruit down upright where it is told."""
    operator = WireSceneOperator(driver)
    operator.remove_objects()
    name = operator.place_fruit(FruitRequest(size_m=0.06), (0.55, 0.3, 0.9))
    driver.scene_request("move_fruit", name=name, xy_m=[0.62, -0.18])
    seen = {d.name: d for d in driver.detect()}
    assert np.allclose(seen[name].position_m[:2], (0.62, -0.18), atol=0.01)
    with pytest.raises(SkillsConfigError, match="move_fruit.*no_such_fruit"):
        driver.scene_request("move_fruit", name="no_such_fruit", xy_m=[0.6, 0.0])
    operator.remove_objects()


def test_malformed_messages_are_counted_and_nothing_crashes(driver: ZenohDriver, served: Served) -> None:
    import zenoh

    from skills.wire.session import zenoh_config

    intruder = zenoh.open(zenoh_config("client", connect=(served.endpoint,), connect_timeout_s=5.0))
    try:
        time.sleep(0.3)
        intruder.put(keys.trajectory_key("arm_left_controller"), b"\x00\x01\x00\x00not a trajectory")
        intruder.put(keys.JOINT_STATES, b"\x00\x01\x00\x00not joint states")
        replies = list(intruder.get(keys.GRASP, payload=b"garbage", timeout=5.0))
        assert replies and replies[0].err is not None
        time.sleep(0.3)
    finally:
        intruder.close()  # type: ignore[no-untyped-call]
    assert driver.stats["malformed"] >= 1
    driver.advance(0.05)
    assert driver.execute(_move(driver, -0.05)).status == "reached"
    log = served.log.read_text()
    assert "malformed message #1" in log and "malformed message #2" in log


def test_a_killed_server_gives_disconnected_within_the_timeout(tmp_path: Path) -> None:
    server = start_server(tmp_path / "serve.log")
    driver = ZenohDriver(ZenohDriverConfig(endpoint=server.endpoint, reply_timeout_s=1.0))
    try:
        driver.connect(timeout_s=20.0)
        trajectory = _move(driver, -0.15, duration_s=60.0)  # about a minute of physics: still running when killed
        killed_at: list[float] = []

        def kill() -> None:
            server.kill()
            killed_at.append(time.monotonic())

        killer = threading.Timer(1.0, kill)
        killer.start()
        result = driver.execute(trajectory)
        returned_at = time.monotonic()
        killer.join()
        assert result.status == "disconnected", result
        assert server.endpoint in result.message
        assert returned_at - killed_at[0] < driver.config.reply_timeout_s  # the closed link ends the wait
        assert not driver.is_connected
        with pytest.raises(DriverDisconnected):
            driver.joint_state()
    finally:
        server.kill()
        driver.close()


def test_realtime_server_paces_the_physics_and_the_driver_follows_joint_states(tmp_path: Path) -> None:
    server = start_server(tmp_path / "serve.log", None, "--clock", "realtime")
    driver = ZenohDriver(ZenohDriverConfig(endpoint=server.endpoint))
    try:
        driver.connect(timeout_s=20.0)
        assert not driver.lockstep
        trajectory = _move(driver, -0.1, duration_s=1.0)
        wall = time.monotonic()
        result = driver.execute(trajectory)
        wall = time.monotonic() - wall
        assert result.status == "reached", result.message
        assert 0.9 <= wall <= 3.0  # real time: about the trajectory's duration
        threading.Timer(0.4, driver.stop).start()
        assert driver.execute(_move(driver, 0.1, duration_s=3.0)).status == "cancelled"
    finally:
        driver.close()
        server.stop()


def test_a_collision_check_on_the_minds_side_agrees_with_the_robots(driver: ZenohDriver, served: Served) -> None:
    """Without the robot's service (a stock TIAGo++): robot_description, the lab's furniture and the detections."""
    mind = ZenohDriver(ZenohDriverConfig(endpoint=served.endpoint, reply_timeout_s=5.0, collision_check="mind"))
    mind.connect(timeout_s=20.0)
    assert not mind.collision_on_robot
    try:
        operator = WireSceneOperator(driver)
        operator.remove_objects()
        operator.place_fruit(FruitRequest(size_m=0.07), (0.6, 0.25, 0.785))
        names = ("arm_left_1_joint", "arm_left_2_joint", "arm_left_3_joint", "arm_left_4_joint")
        limits = driver.joint_limits(names)
        generator = np.random.default_rng(5)
        verdicts = []
        for _ in range(40):
            q = generator.uniform(limits.lower, limits.upper)
            verdicts.append((driver.check_collision(names, q) != "", mind.check_collision(names, q) != ""))
        assert any(a for a, _ in verdicts) and not all(a for a, _ in verdicts)
        assert sum(a == b for a, b in verdicts) >= 38, verdicts
        operator.remove_objects()
    finally:
        mind.close()
