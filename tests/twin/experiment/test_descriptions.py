"""Goal descriptions derived from perceptual-class points, and the label rules."""

from __future__ import annotations

import numpy as np
import pytest

from tests.twin.experiment.test_fixtures import IDX, FakeClass, FakeClassSource, class_points
from twin.experiment.goal_description import PerceptLandmarks, describe_class, describe_points, fixed_fields
from twin.world.config import WorldConfig

LANDMARKS = PerceptLandmarks.from_world(WorldConfig())


def test_landmarks_come_from_the_world_config() -> None:
    assert LANDMARKS.centre_distance == pytest.approx((0.8 - 0.2) / 1.7)
    assert LANDMARKS.side_split == pytest.approx(0.5)
    assert LANDMARKS.scale_state_invalid == pytest.approx(0.98)


@pytest.mark.parametrize(("fixed", "label"), [
    ({"fruit_in_left_hand": 1.0, "fruit_in_right_hand": 0.0}, "fruit grasped with left gripper"),
    ({"fruit_in_right_hand": 1.0, "fruit_in_left_hand": 0.0}, "fruit grasped with right gripper"),
    ({"scale_active": 1.0}, "weighing scale activated"),
    ({"scale_active": 1.0, "scale_state": 0.5}, "good fruit tested"),
    ({"scale_active": 1.0, "scale_state": 0.98}, "bad fruit tested"),
    ({"button_light": 1.0}, "button light turned on"),
    ({"fruit_in_left_hand": 0.0, "fruit_in_right_hand": 0.0, "fruit_distance": 0.353, "fruit_angle": 0.5},
     "fruit placed on table"),
])
def test_labels_follow_the_fixed_fields(fixed: dict[str, float], label: str) -> None:
    points = class_points(np.random.default_rng(0), fixed, count=200)
    description = describe_points(points, LANDMARKS)
    assert description.label == label
    values = description.fixed_values()
    for name, value in fixed.items():
        assert values[name] == pytest.approx(value, abs=1e-6)


def test_free_fields_are_not_reported_as_fixed() -> None:
    points = class_points(np.random.default_rng(1), {"button_light": 1.0}, count=300)
    names = {f.name for f in fixed_fields(points, LANDMARKS)}
    assert names == {"button_light"}


def test_any_gripper_and_scale_side_are_derived_facts() -> None:
    rng = np.random.default_rng(2)
    points = class_points(rng, {}, count=200)
    left = rng.integers(0, 2, size=200).astype(float)
    points[:, IDX["fruit_in_left_hand"]] = left
    points[:, IDX["fruit_in_right_hand"]] = 1.0 - left
    assert describe_points(points, LANDMARKS).label == "fruit grasped on any gripper"
    # now put the scale on the holding hand's side: left hand -> scale angle < 0.5
    points[:, IDX["scale_angle"]] = np.where(left == 1.0, 0.3, 0.7)
    description = describe_points(points, LANDMARKS)
    assert description.label == "fruit grasped on the same side as the scale"
    assert "held_on_scale_side = 1" in description.fields_text()


def test_a_fruit_in_a_basket_is_not_on_the_table_centre() -> None:
    # the baskets lie at the centre spots' distance (0.8 m) but at +-65 deg
    fixed = {"fruit_in_left_hand": 0.0, "fruit_in_right_hand": 0.0, "fruit_distance": 0.353, "fruit_angle": 0.9}
    points = class_points(np.random.default_rng(6), fixed)
    assert describe_points(points, LANDMARKS).label != "fruit placed on table"


def test_a_drive_names_a_goal_that_no_field_rule_matches() -> None:
    points = class_points(np.random.default_rng(3), {"fruit_in_left_hand": 0.0, "fruit_in_right_hand": 0.0,
                                                     "scale_active": 0.0})
    assert describe_points(points, LANDMARKS, drive="classify_fruit_drive").label == "fruit classified properly"
    assert describe_points(points, LANDMARKS).label == ""


def test_a_class_without_stored_points_is_described_by_sampling() -> None:
    source = FakeClassSource({0: FakeClass({"fruit_in_right_hand": 1.0, "fruit_in_left_hand": 0.0},
                                           np.empty((0, 10)))})
    description = describe_class(source, 0, LANDMARKS, np.random.default_rng(4))
    assert description.sampled and description.point_count > 100
    assert description.label == "fruit grasped with right gripper"


def test_too_few_points_fix_nothing() -> None:
    points = class_points(np.random.default_rng(5), {"button_light": 1.0}, count=3)
    assert describe_points(points, LANDMARKS).fixed == ()
