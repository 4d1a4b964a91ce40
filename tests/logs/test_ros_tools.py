"""A recorded twin run, read with tools that are not this project's: mcap + mcap-ros2, yourdfpy, PyBullet.

One short run on the PyBullet twin (one trial of the architecture, the head camera on) is recorded; then

- every message decodes with the independent ``mcap`` / ``mcap-ros2-support`` readers;
- yourdfpy loads the recorded ``/robot_description`` (``package://`` meshes), and every link with visual geometry
  resolves to ``world`` through ``/tf`` + ``/tf_static`` (walked by this test, not by the recorder's tree) at several
  times of the run, within 1 mm of the link poses PyBullet had (the simulation's own link states for the moving
  links, and a second PyBullet client holding the recorded URDF without merged links for every link);
- ``/scene/markers`` has one ADD per fruit with its true size, unique ids, and a DELETE when a fruit leaves;
- the camera topics carry JPEG images with a pinhole ``CameraInfo`` on the optical frame.
"""

from __future__ import annotations

import io
from collections import defaultdict
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from logs import topics

pytestmark = pytest.mark.slow


def _matrix(translation: Any, rotation: Any) -> np.ndarray:
    x, y, z, w = rotation.x, rotation.y, rotation.z, rotation.w
    out = np.eye(4)
    out[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                   [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                   [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    out[:3, 3] = [translation.x, translation.y, translation.z]
    return out


def _pose(position: Any, quat: Any) -> np.ndarray:
    class _V:
        def __init__(self, values: Any) -> None:
            self.x, self.y, self.z = float(values[0]), float(values[1]), float(values[2])
            self.w = float(values[3]) if len(values) > 3 else 0.0

    return _matrix(_V(position), _V(quat))


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """Records one trial on the twin; returns the decoded messages by topic and the frames PyBullet had."""
    from architecture.run import RunConfig, run, run_rng
    from logs.attach import recorder_for
    from logs.recorder import RecorderConfig
    from twin.env.factory import make_world
    from twin.world.config import WorldConfig

    folder = tmp_path_factory.mktemp("twin_ros")
    rng = run_rng(0)
    world = make_world("twin", WorldConfig(), rng)
    frames: list[Any] = []
    world.add_frame_listener(frames.append, 30.0)  # type: ignore[attr-defined]
    recorder = recorder_for(folder / "bag", world, RecorderConfig(segment_trials=0, camera_rate_hz=1.0))
    try:
        run(RunConfig(seed=0, trials=1, out_dir=str(folder / "run"), world="twin",
                      world_config=WorldConfig().to_dict()), world, [recorder], rng=rng)
    finally:
        world.close()
    [mcap_file] = (folder / "bag").glob("*.mcap")
    by_topic: dict[str, list[tuple[int, Any]]] = defaultdict(list)
    with mcap_file.open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _schema, channel, message, decoded in reader.iter_decoded_messages():
            by_topic[channel.topic].append((message.log_time, decoded))
    return {"bag": folder / "bag", "messages": by_topic, "frames": frames, "folder": folder}


def test_every_topic_decodes_with_the_independent_reader(recorded: dict[str, Any]) -> None:
    from logs.reader import open_bag

    counts = {topic: len(items) for topic, items in recorded["messages"].items()}
    assert counts == {name: info.count for name, info in open_bag(recorded["bag"]).topics.items()}
    assert set(counts) == set(topics.ALL_TOPICS)
    # joint states carry velocities and efforts; /clock is simulated time
    _, joints = recorded["messages"][topics.JOINT_STATES][-1]
    assert len(joints.velocity) == len(joints.effort) == len(joints.name) == 17
    stamps = [t for t, _ in recorded["messages"][topics.CLOCK_TOPIC]]
    assert stamps == [m.clock.sec * 10**9 + m.clock.nanosec for _, m in recorded["messages"][topics.CLOCK_TOPIC]]
    lines = [m.msg for _, m in recorded["messages"][topics.ROSOUT]]
    assert sum(line.startswith("iteration ") for line in lines) == len(recorded["messages"][topics.POLICY_TOPIC])


def _tf_lookup(messages: dict[str, list[tuple[int, Any]]], stamp_ns: int) -> dict[str, tuple[str, np.ndarray]]:
    """child -> (parent, transform) of /tf_static and of the /tf message stamped ``stamp_ns``."""
    edges: dict[str, tuple[str, np.ndarray]] = {}
    for _, msg in messages[topics.TF_STATIC]:
        for t in msg.transforms:
            edges[t.child_frame_id] = (t.header.frame_id, _matrix(t.transform.translation, t.transform.rotation))
    [msg] = [m for s, m in messages[topics.TF] if s == stamp_ns]
    for t in msg.transforms:
        edges[t.child_frame_id] = (t.header.frame_id, _matrix(t.transform.translation, t.transform.rotation))
    return edges


def _in_world(edges: dict[str, tuple[str, np.ndarray]], frame: str) -> np.ndarray:
    pose = np.eye(4)
    seen = set()
    while frame != "world":
        assert frame not in seen, f"TF loop at {frame}"
        seen.add(frame)
        assert frame in edges, f"{frame} has no parent in /tf + /tf_static"
        parent, transform = edges[frame]
        pose = transform @ pose
        frame = parent
    return pose


def test_every_visual_link_resolves_to_world_at_pybullet_poses(recorded: dict[str, Any]) -> None:
    import yourdfpy

    from twin.sim.robot_model import example_robot_data_dir

    messages, frames = recorded["messages"], recorded["frames"]
    [(_, description)] = messages[topics.ROBOT_DESCRIPTION]
    assert "package://example-robot-data/" in description.data
    assert str(example_robot_data_dir()) not in description.data
    urdf_path = recorded["folder"] / "robot_description.urdf"
    urdf_path.write_text(description.data, encoding="utf-8")
    model = yourdfpy.URDF.load(str(urdf_path), load_meshes=False, build_scene_graph=True,
                               build_collision_scene_graph=False, load_collision_meshes=False)
    visual_links = [link.name for link in model.robot.links if link.visuals]
    assert len(visual_links) == 111
    parent_of = {joint.child: joint.parent for joint in model.robot.joints}
    worst = 0.0
    checked = 0
    for frame in frames[:: max(1, len(frames) // 6)]:
        stamp = round(frame.time_s * 1e9)
        edges = _tf_lookup(messages, stamp)
        model.update_cfg(dict(zip(frame.joint_names, frame.joint_positions.tolist(), strict=True)))
        for link in visual_links:
            via_tf = _in_world(edges, link)
            # PyBullet merges fixed links (and holds at most 128 links), so it has the poses of the base and the
            # moving links; a fixed link sits at its nearest such ancestor's PyBullet pose times the URDF offset
            # (yourdfpy's forward kinematics)
            ancestor = link
            while ancestor not in frame.poses:
                ancestor = parent_of[ancestor]
            expected = _pose(*frame.poses[ancestor]) @ model.get_transform(frame_to=link, frame_from=ancestor)
            worst = max(worst, float(np.abs(via_tf[:3, 3] - expected[:3, 3]).max()))
            np.testing.assert_allclose(via_tf[:3, :3], expected[:3, :3], atol=1e-3)
            # and yourdfpy's own chain from the root agrees
            from_root = _pose(*frame.poses[model.base_link]) @ model.get_transform(frame_to=link,
                                                                                  frame_from=model.base_link)
            worst = max(worst, float(np.abs(via_tf[:3, 3] - from_root[:3, 3]).max()))
            checked += 1
    assert worst < 1e-3, f"worst link position error {worst * 1000:.3f} mm"
    assert checked >= 5 * len(visual_links)
    moving = [name for name in frames[0].poses if name in parent_of and name != model.base_link]
    assert len(moving) == 17  # the moving links whose poses came straight from PyBullet


def test_scene_markers_show_fruits_with_true_sizes_and_delete_them(recorded: dict[str, Any]) -> None:
    from logs.markers import ADD, DELETE, DELETEALL, FRUIT_NAMESPACE, SPHERE

    arrays = [m for _, m in recorded["messages"][topics.SCENE_MARKERS]]
    assert arrays[0].markers[0].action == DELETEALL
    fixtures = {m.ns for m in arrays[0].markers if m.action == ADD}
    assert fixtures >= {"table", "scale", "basket_accept", "basket_reject", "button"}
    adds: dict[int, tuple[str, int, float]] = {}
    deleted = set()
    for array in arrays:
        for marker in array.markers:
            if marker.ns != FRUIT_NAMESPACE:
                continue
            if marker.action == ADD:
                key = (marker.header.frame_id, marker.type, round(marker.scale.x, 9))
                assert adds.setdefault(marker.id, key) == key, "a fruit marker id was reused for another fruit"
                assert marker.frame_locked
                if marker.type == SPHERE:
                    assert marker.scale.x == marker.scale.y == marker.scale.z
            elif marker.action == DELETE:
                deleted.add(marker.id)
    assert adds, "no fruit markers"
    sizes = {round(s, 6) for _, _, s in adds.values()}
    assert all(0.03 < s < 0.2 for s in sizes)
    fruits_in_frames = {(name, body, spec.shape, spec.size_m) for f in recorded["frames"]
                        for name, (body, spec) in f.fruits.items()}
    assert len(adds) == len(fruits_in_frames)
    # the trial ends with fruits sorted away or reset: some fruit left the scene with a DELETE
    assert deleted and deleted <= set(adds)


def test_camera_images_are_jpeg_with_a_pinhole_camera_info(recorded: dict[str, Any]) -> None:
    from PIL import Image

    images = recorded["messages"][topics.CAMERA_IMAGE]
    infos = recorded["messages"][topics.CAMERA_INFO_TOPIC]
    assert len(images) == len(infos) >= 5
    for (stamp, image), (info_stamp, info) in zip(images, infos, strict=True):
        assert stamp == info_stamp
        assert image.format == "jpeg" and image.header.frame_id == info.header.frame_id == "xtion_rgb_optical_frame"
        with Image.open(io.BytesIO(bytes(image.data))) as decoded:
            assert decoded.format == "JPEG" and decoded.size == (info.width, info.height)
        fx, cx, fy, cy = info.k[0], info.k[2], info.k[4], info.k[5]
        assert fx == fy > 0 and (cx, cy) == (info.width / 2, info.height / 2)
    # images are spaced by the camera period of simulated time (1 Hz here)
    gaps = np.diff([s for s, _ in images]) / 1e9
    assert np.allclose(gaps, 1.0, atol=0.01)
