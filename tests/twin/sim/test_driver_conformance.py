"""Conformance suite every :class:`skills.driver.RobotDriver` must pass, parametrised over driver factories.

A factory returns a :class:`DriverHarness`: the driver plus the few hooks a test needs that a real robot provides
through its operator (laying out the scene from a seed, putting an object under a fingertip).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
import pytest

from skills.driver import OBJECT_KINDS, RobotDriver
from skills.kinematics import RobotKinematics, Side, arm_joint_names, chain_joint_names
from skills.motion import tip_position
from tests.helpers import twin_world
from twin.sim.robot_model import prepared_robot_urdf
from twin.sim.scene import fruit_spec, place_fruit, spawn_fruit


@dataclass
class DriverHarness:
    """A driver under test with its operator hooks.

    Attributes:
        driver: the driver.
        reset: lays out a scene from a seed and homes the robot.
        object_under_tip: puts a graspable object right under ``side``'s fingertip; returns its name.
        close: releases the driver.
    """

    driver: RobotDriver
    reset: Callable[[int], object]
    object_under_tip: Callable[[Side], str]
    close: Callable[[], None]


def pybullet_harness() -> DriverHarness:
    world = twin_world()

    def object_under_tip(side: Side) -> str:
        tip = tip_position(world.context, side)
        spec = fruit_spec("sphere", 0.05, 600.0)
        name = spawn_fruit(world.scene, spec, (0.0, 0.0, 2.0))
        place_fruit(world.scene, name, (tip[0], tip[1], tip[2] - 0.005 - spec.size_m / 2))
        return name

    return DriverHarness(world.driver, lambda seed: world.reset(seed), object_under_tip, world.close)


FACTORIES = {"pybullet": pybullet_harness}


@pytest.fixture(params=sorted(FACTORIES), scope="module")
def harness(request: pytest.FixtureRequest) -> Iterator[DriverHarness]:
    made = FACTORIES[request.param]()
    yield made
    made.close()


ALL_JOINTS = ("torso_lift_joint", *arm_joint_names("left"), *arm_joint_names("right"))


def _state(driver: RobotDriver) -> tuple[np.ndarray, dict[str, np.ndarray], bool]:
    poses = {d.name: np.round(d.position_m, 9) for d in driver.detect()}
    return driver.read_joints(ALL_JOINTS), poses, driver.button_light()


def test_reset_twice_with_one_seed_gives_the_same_state(harness: DriverHarness) -> None:
    harness.reset(11)
    first = _state(harness.driver)
    harness.reset(12)
    other = _state(harness.driver)
    harness.reset(11)
    again = _state(harness.driver)
    np.testing.assert_allclose(first[0], again[0], atol=1e-9)
    assert first[1].keys() == again[1].keys()
    for name in first[1]:
        np.testing.assert_allclose(first[1][name], again[1][name], atol=1e-6)
    assert first[2] == again[2]
    assert first[1].keys() != other[1].keys() or any(
        not np.allclose(first[1][n], other[1][n]) for n in first[1])  # a different seed lays out differently


def test_commands_move_joints_and_stay_within_limits(harness: DriverHarness) -> None:
    driver = harness.driver
    harness.reset(1)
    names = chain_joint_names("right")
    lower, upper = driver.joint_limits(names)
    start = driver.read_joints(names)
    driver.command_joints(names, upper + 0.5)  # beyond every limit
    driver.advance(3.0)
    reached = driver.read_joints(names)
    assert np.all(reached <= upper + 0.02) and np.all(reached >= lower - 0.02)
    moved = np.abs(reached - start) > 0.05
    assert moved.sum() >= 6, (start, reached)
    assert np.all(np.abs(reached - upper)[moved] < np.abs(start - upper)[moved])
    driver.command_joints(names, start)  # back to the collision-free parking pose
    driver.advance(3.0)
    np.testing.assert_allclose(driver.read_joints(names), start, atol=0.05)


def test_time_advances_by_the_requested_duration(harness: DriverHarness) -> None:
    driver = harness.driver
    before = driver.time_s()
    driver.advance(0.5)
    assert driver.time_s() - before == pytest.approx(0.5, abs=driver.control_period_s)
    assert driver.control_period_s > 0


def test_detections_cover_every_fixture_kind(harness: DriverHarness) -> None:
    harness.reset(2)
    kinds = {d.kind for d in harness.driver.detect()}
    assert set(OBJECT_KINDS) - {"fruit"} <= kinds
    for detection in harness.driver.detect():
        assert detection.position_m.shape == (3,) and detection.size_m > 0 and detection.height_m > 0


@pytest.mark.parametrize("side", ["left", "right"])
def test_attach_release_round_trip(harness: DriverHarness, side: Side) -> None:
    driver = harness.driver
    harness.reset(3)
    name = harness.object_under_tip(side)
    assert driver.attach(side, name)
    assert driver.held_object(side) == name
    start = next(d for d in driver.detect() if d.name == name).position_m
    names = chain_joint_names(side)
    target = driver.read_joints(names)
    lower, upper = driver.joint_limits(names)
    step = 0.1 if target[0] < (lower[0] + upper[0]) / 2 else -0.1  # move the torso towards mid-range
    target[0] += step
    driver.command_joints(names, target)
    driver.advance(1.5)
    carried = next(d for d in driver.detect() if d.name == name).position_m
    assert abs(carried[2] - start[2] - step) < 0.02  # the object moved with the hand
    assert driver.release(side) == name
    assert driver.held_object(side) is None
    assert driver.release(side) is None
    driver.advance(1.0)
    dropped = next(d for d in driver.detect() if d.name == name).position_m
    assert dropped[2] < carried[2] - 0.02  # no longer held: it fell


def test_collision_check_flags_an_arm_in_the_table(harness: DriverHarness) -> None:
    driver = harness.driver
    harness.reset(4)
    names = chain_joint_names("left")
    assert driver.collision(names, driver.read_joints(names)) == ""
    down = _configuration_with_tip_inside_the_table("left")
    before = driver.read_joints(names)
    hit = driver.collision(names, down)
    assert "table" in hit or "body" in hit
    np.testing.assert_allclose(driver.read_joints(names), before)  # the check leaves the robot where it was


def _configuration_with_tip_inside_the_table(side: Side) -> np.ndarray:
    chain = RobotKinematics.from_urdf(prepared_robot_urdf()).chains[side]
    generator = np.random.default_rng(0)
    while True:
        q = generator.uniform(chain.lower, chain.upper)
        tip = chain.tip_pose(q).translation
        if 0.5 < tip[0] < 0.9 and abs(tip[1]) < 0.5 and 0.55 < tip[2] < 0.70:  # below the 0.75 m table top
            return q


def test_button_state_is_readable(harness: DriverHarness) -> None:
    assert isinstance(harness.driver.button_light(), bool)
