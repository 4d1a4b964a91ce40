"""Scene markers follow the scene's URDFs and state; the TF tree's fast path equals its matrix rule."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest

from logs.attach import twin_scene_model
from logs.markers import ADD, CUBE, CYLINDER, DELETE, DELETEALL, FRUIT_NAMESPACE, SPHERE, SceneMarkers, urdf_primitives
from twin.sim.config import TwinConfig
from twin.sim.scene import fixture_urdf_texts, fruit_spec
from twin.sim.tftree import TfTree, as_transform
from twin.world.task import SCALE_INVALID, SCALE_UNTESTED, SCALE_VALID


@dataclass
class _World:
    twin_config: TwinConfig = field(default_factory=TwinConfig)


@dataclass
class _Frame:
    fruits: dict[str, tuple[int, Any]]
    button_light: bool = False
    scale_state: int = SCALE_UNTESTED


def test_table_markers_are_the_table_urdf_boxes() -> None:
    layout = TwinConfig().layout
    boxes = urdf_primitives(fixture_urdf_texts(layout)["table"])
    assert [b.kind for b in boxes] == [CUBE] * 5
    top = boxes[0]
    assert top.scale_m == pytest.approx((layout.table_depth_m, layout.table_width_m, 0.04))
    assert top.pose[2, 3] == pytest.approx(layout.table_height_m - 0.02)


def test_markers_track_fruits_verdict_and_light() -> None:
    model = twin_scene_model(_World())
    markers = SceneMarkers(model, period_s=10.0)
    apple = fruit_spec("sphere", 0.07, 900.0)
    banana = fruit_spec("cylinder", 0.05, 900.0)
    first = markers.update(_Frame({"fruit_0": (6, apple), "fruit_1": (7, banana)}), 0)
    assert first is not None
    assert first.markers[0].action == DELETEALL
    fruits = {m.header.frame_id: m for m in first.markers if m.ns == FRUIT_NAMESPACE}
    assert (fruits["fruit_0"].type, fruits["fruit_0"].scale.x) == (SPHERE, pytest.approx(0.07))
    assert (fruits["fruit_1"].type, fruits["fruit_1"].scale.z) == (CYLINDER, pytest.approx(banana.height_m))
    assert markers.update(_Frame({"fruit_0": (6, apple), "fruit_1": (7, banana)}), 10**8) is None  # nothing new
    # fruit_1 leaves, the verdict turns valid and the light goes on
    second = markers.update(_Frame({"fruit_0": (6, apple)}, button_light=True, scale_state=SCALE_VALID), 2 * 10**8)
    assert second is not None
    deleted = [m for m in second.markers if m.action == DELETE]
    assert [(m.ns, m.id) for m in deleted] == [(FRUIT_NAMESPACE, fruits["fruit_1"].id)]
    plate = next(m for m in second.markers if m.ns == "scale" and m.id == 0)
    assert (plate.color.r, plate.color.g) == (pytest.approx(0.2), pytest.approx(0.6))
    light = [m for m in second.markers if m.ns == "button" and m.type == SPHERE]
    assert [(m.color.r, m.color.g) for m in light] == [(pytest.approx(1.0), pytest.approx(0.85))]
    third = markers.update(_Frame({"fruit_0": (6, banana)}, scale_state=SCALE_INVALID), 3 * 10**8)
    assert third is not None
    # a new fruit under a reused name and body gets a new id
    [new] = [m for m in third.markers if m.ns == FRUIT_NAMESPACE and m.action == ADD]
    assert new.id not in {m.id for m in fruits.values()} and new.type == CYLINDER
    # the full array is repeated after the period even when nothing changed
    assert markers.update(_Frame({"fruit_0": (6, banana)}, scale_state=SCALE_INVALID), 3 * 10**8 + 10**10)


def test_fast_moving_transforms_equal_the_matrix_rule() -> None:
    from twin.sim.robot_model import prepared_robot_urdf

    tree = TfTree.from_urdf(prepared_robot_urdf().read_text(encoding="utf-8"))
    rng = np.random.default_rng(4)
    positions = {joint.name: float(rng.uniform(-2.0, 2.0)) for joint in tree.moving}
    fast = tree.moving_transforms(positions)
    slow = [as_transform(j.parent, j.child, j.transform(positions[j.name])) for j in tree.moving]
    assert len(fast) == 17
    for a, b in zip(fast, slow, strict=True):
        assert (a.parent, a.child) == (b.parent, b.child)
        np.testing.assert_allclose(a.translation, b.translation, atol=1e-12)
        np.testing.assert_allclose(a.rotation_xyzw, b.rotation_xyzw, atol=1e-12)
    assert len(tree.static_transforms()) == 112
