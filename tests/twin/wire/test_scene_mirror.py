"""The client's mirror of the served scene answers what the embodied world asks of a scene."""

from __future__ import annotations

from twin.wire.remote_world import SceneMirror


def test_mirror_lists_fixtures_and_fruits_as_the_scene_does() -> None:
    mirror = SceneMirror()
    mirror.update({"fruits": [{"name": "fruit_0", "shape": "sphere", "size_m": 0.06, "mass_kg": 0.1}],
                   "fixture_xy_m": {"table": [0.6, 0.0], "scale": [0.5, -0.3]}, "table_top_z_m": 0.75})
    assert set(mirror.fixtures) == {"table", "scale"}  # the recovery move is allowed to scrape along these
    assert mirror.fruits["fruit_0"][1].size_m == 0.06
    assert mirror.table_top_z_m == 0.75
