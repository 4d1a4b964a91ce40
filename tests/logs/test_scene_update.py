"""The scene and the robot as foxglove_msgs/SceneUpdate: markers restated per frame, meshes embedded per link."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from logs import topics
from logs.attach import resolve_package_uri, twin_scene_model
from logs.errors import LogsError
from logs.markers import SceneMarkers
from logs.reader import iter_messages, open_bag
from logs.recorder import BagRecorder, RecorderConfig
from logs.scene_update import DELETE_ALL, MATCHING_ID, ROBOT_PREFIX, robot_scene_update, scene_update_from_markers
from tests.helpers import feed, run_events, run_start
from tests.logs.test_markers_tf import _Frame, _World
from twin.sim.scene import fruit_spec, robot_description
from twin.sim.tftree import TfTree


def test_scene_entities_restate_the_markers_frame_by_frame() -> None:
    markers = SceneMarkers(twin_scene_model(_World()), period_s=10.0)
    apple = fruit_spec("sphere", 0.07, 900.0)
    first = markers.update(_Frame({"fruit_0": (6, apple)}), 5)
    assert first is not None
    update = scene_update_from_markers(first, 5)
    assert [d.type for d in update.deletions] == [DELETE_ALL]
    by_frame = {e.frame_id: e for e in update.entities}
    assert set(by_frame) == {m.header.frame_id for m in first.markers if m.action == 0}
    assert all(e.id == e.frame_id and e.frame_locked for e in update.entities)
    table_boxes = [m for m in first.markers if m.header.frame_id == "table"]
    assert [(c.size.x, c.pose.position.z) for c in by_frame["table"].cubes] == [
        (m.scale.x, m.pose.position.z) for m in table_boxes]
    assert by_frame["fruit_0"].spheres[0].size.x == pytest.approx(0.07)
    second = scene_update_from_markers(markers.update(_Frame({}), 10), 10)
    assert [(d.type, d.id) for d in second.deletions] == [(MATCHING_ID, "fruit_0")]
    assert "fruit_0" not in {e.frame_id for e in second.entities}


def test_robot_entities_embed_every_mesh_visual_in_its_link_frame() -> None:
    urdf = robot_description()
    update = robot_scene_update(urdf, resolve_package_uri, 3)
    tree = TfTree.from_urdf(urdf)
    links = {tree.root} | {joint.child for joint in tree.joints}
    assert {e.frame_id for e in update.entities} <= links
    assert all(e.id == ROBOT_PREFIX + e.frame_id for e in update.entities)
    robot = ET.fromstring(urdf)
    meshes = [(link.get("name"), v.find("geometry/mesh").get("filename"))  # type: ignore[union-attr]
              for link in robot.findall("link") for v in link.findall("visual")
              if v.find("geometry/mesh") is not None]
    models = [(e.frame_id, m) for e in update.entities for m in e.models]
    assert len(models) == len(meshes) > 20
    for (link, uri), (frame, model) in zip(meshes, models, strict=True):
        assert frame == link and model.media_type == "model/stl" and model.url == ""
        assert model.data.tobytes() == resolve_package_uri(str(uri)).read_bytes()


def test_a_missing_or_unloadable_mesh_is_named(tmp_path: Path) -> None:
    urdf = ("<robot name='r'><link name='a'><visual><geometry><mesh filename='package://x/m.obj'/></geometry>"
            "</visual></link></robot>")
    with pytest.raises(LogsError, match=r"m.obj: mesh type '.obj' cannot be embedded \(allowed .stl"):
        robot_scene_update(urdf, lambda uri: tmp_path / "m.obj")
    with pytest.raises(LogsError, match="m.stl: cannot read the mesh of link a"):
        robot_scene_update(urdf, lambda uri: tmp_path / "m.stl")


def test_the_robot_model_is_written_once_per_bag_unless_asked_for_every_file(tmp_path: Path) -> None:
    mesh = tmp_path / "m.stl"
    mesh.write_bytes(bytes(84))  # an empty binary STL: header and a zero triangle count
    urdf = ("<robot name='r'><link name='base_link'><visual><geometry><mesh filename='package://x/m.stl'/>"
            "</geometry></visual></link></robot>")
    for every, expected in ((False, [1, 0, 0]), (True, [1, 1, 1])):
        bag = tmp_path / f"bag_{every}"
        recorder = BagRecorder(bag, RecorderConfig(segment_trials=1, segment_seconds=0.0,
                                                   robot_model_every_file=every))
        recorder.use_simulated_clock(urdf, None, robot_scene_update(urdf, lambda uri: mesh))
        recorder.on_run_start(run_start("twin"))
        for event in run_events(1, trials=3, iterations_per_trial=2, frames_per_iteration=1):
            feed(recorder, event)
        recorder.on_run_end()
        info = open_bag(bag)
        assert [s.topics.get(topics.ROBOT_MODEL).count if topics.ROBOT_MODEL in s.topics else 0  # type: ignore[union-attr]
                for s in info.segments] == expected
        [first] = [m.msg for m in iter_messages(info.segments[0].path, [topics.ROBOT_MODEL])]
        assert first.entities[0].frame_id == "base_link" and first.entities[0].models[0].data.size == 84
