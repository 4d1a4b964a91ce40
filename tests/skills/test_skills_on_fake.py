"""The eight skills on the kinematic fake driver (no PyBullet): outcomes, reported trajectories, failure reasons."""

from __future__ import annotations

import collections
import dataclasses
from collections.abc import Iterator

import numpy as np
import pytest

from skills.base import SkillContext, SkillFailure, SkillResult
from skills.config import MotionConfig
from skills.fake_driver import FakeOperator, KinematicDriver
from skills.handover import ChangeHands
from skills.ik import IkSettings, IkSolution, IkSolver, IkTarget, solve_dls, solve_pink
from skills.interaction import AskNicely, PressButton
from skills.kinematics import ChainModel, Side, Vector
from skills.manipulation import grasp_path
from skills.operator import FruitRequest
from skills.pick_place import PickFruit, PlaceFruit, SortFruit, TestFruit
from skills.plan_memo import solve_key

TABLE_Z = 0.75
SPOTS: dict[Side, tuple[float, float]] = {"left": (0.42, 0.07), "right": (0.42, -0.07)}
IK_SETTINGS = IkSettings()


@pytest.fixture(scope="module")
def fake() -> Iterator[tuple[KinematicDriver, FakeOperator, SkillContext]]:
    driver = KinematicDriver()
    operator = FakeOperator(driver)
    driver.connect()
    yield driver, operator, SkillContext(driver, driver.kinematics, MotionConfig(), SPOTS)
    driver.close()


@pytest.fixture
def scene(fake: tuple[KinematicDriver, FakeOperator, SkillContext]) -> tuple[KinematicDriver, FakeOperator,
                                                                              SkillContext]:
    driver, operator, context = fake
    operator.remove_objects()
    operator.home()
    return fake


def _fruit(operator: FakeOperator, xy: tuple[float, float], size_m: float = 0.06) -> str:
    return operator.place_fruit(FruitRequest(size_m), (xy[0], xy[1], TABLE_Z + size_m / 2))


def _ok(result: SkillResult) -> None:
    assert result.success, result.reason
    assert result.sim_time_s > 0
    assert all(t.status == "reached" for t in result.trajectories)


def test_pick_then_place_on_the_centre_spot(scene: tuple[KinematicDriver, FakeOperator, SkillContext]) -> None:
    driver, operator, context = scene
    name = _fruit(operator, (0.55, 0.35))
    pick = PickFruit(name, "left").run(context)
    _ok(pick)
    assert driver.held_object("left") == name and len(pick.trajectories) >= 3
    fruit = next(d for d in driver.detect() if d.name == name)
    assert fruit.position_m[2] > TABLE_Z + 0.1  # lifted to carry height
    _ok(PlaceFruit("left", TABLE_Z).run(context))
    placed = next(d for d in driver.detect() if d.name == name)
    assert np.hypot(placed.position_m[0] - SPOTS["right"][0], placed.position_m[1] - SPOTS["right"][1]) < 0.04
    assert driver.held_object("left") is None


def test_test_fruit_activates_the_scale_and_discard_empties_it(
        scene: tuple[KinematicDriver, FakeOperator, SkillContext]) -> None:
    driver, operator, context = scene
    name = _fruit(operator, (0.58, -0.33))
    _ok(PickFruit(name, "right").run(context))
    _ok(TestFruit("right").run(context))
    assert driver.scale_reading().active
    _ok(SortFruit(False, "right", name, TABLE_Z).run(context))
    assert not driver.scale_reading().active
    basket = next(d for d in driver.detect() if d.name == "basket_reject")
    fruit = next(d for d in driver.detect() if d.name == name)
    assert np.hypot(*(fruit.position_m[:2] - basket.position_m[:2])) < 0.12


def test_change_hands_moves_the_fruit_to_the_other_hand(
        scene: tuple[KinematicDriver, FakeOperator, SkillContext]) -> None:
    driver, operator, context = scene
    name = _fruit(operator, (0.55, 0.35), size_m=0.05)
    _ok(PickFruit(name, "left").run(context))
    result = ChangeHands("left", 0.085).run(context)
    _ok(result)
    assert driver.held_object("right") == name and driver.held_object("left") is None


def test_change_hands_refuses_a_fruit_over_the_gripper_limit(
        scene: tuple[KinematicDriver, FakeOperator, SkillContext]) -> None:
    driver, operator, context = scene
    name = _fruit(operator, (0.55, 0.35), size_m=0.095)
    _ok(PickFruit(name, "left").run(context))
    result = ChangeHands("left", 0.085).run(context)
    assert not result.success and "gripper limit" in result.reason


def test_press_button_toggles_the_light_and_ask_nicely_speaks(
        scene: tuple[KinematicDriver, FakeOperator, SkillContext]) -> None:
    driver, _, context = scene
    before = driver.button_light()
    _ok(PressButton("left").run(context))
    assert driver.button_light() != before
    result = AskNicely(wait_s=0.5).run(context)
    assert result.success and result.sim_time_s == pytest.approx(0.5)


def test_an_unreachable_fruit_is_an_ordinary_failure(
        scene: tuple[KinematicDriver, FakeOperator, SkillContext]) -> None:
    driver, operator, context = scene
    name = _fruit(operator, (1.05, 0.6))  # beyond the arm's reach
    result = PickFruit(name, "left").run(context)
    assert not result.success and result.reason
    assert driver.held_object("left") is None


def test_a_failed_grasp_plan_computes_each_solve_once(
        scene: tuple[KinematicDriver, FakeOperator, SkillContext]) -> None:
    driver, operator, context = scene
    name = _fruit(operator, (1.05, 0.6))  # beyond reach: both passes of the plan try every grasp frame
    computed: collections.Counter[tuple[object, ...]] = collections.Counter()

    def counting(solver: IkSolver) -> IkSolver:
        def solve(chain: ChainModel, seed: Vector, target: IkTarget, settings: IkSettings = IK_SETTINGS) -> IkSolution:
            computed[solve_key(solver, chain.side, seed, target)] += 1
            return solver(chain, seed, target, settings)
        return solve

    planning = dataclasses.replace(context, solver=counting(solve_dls), fallback_solver=counting(solve_pink))
    target = next(d for d in driver.detect() if d.name == name)
    with pytest.raises(SkillFailure):
        grasp_path(planning, "left", target, (name,))
    by_solver = collections.Counter(key[0] for key in computed)
    assert by_solver[solve_dls] > 20 and by_solver[solve_pink] > 0  # the fallback pass ran
    assert max(computed.values()) == 1  # its first-solver solves came from the first pass's memo
