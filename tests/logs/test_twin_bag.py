"""A recorded 2-trial twin run, checked with readers independent of this package (rosbags' own, and mcap)."""

from __future__ import annotations

import io
import re
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from ruamel.yaml import YAML

from logs import topics

#: The table's URDF colour (``wood``, twin.sim.scene): its chromaticity survives the renderer's shading.
TABLE_RGB = np.array([0.72, 0.56, 0.38])
#: Least pixel standard deviation of an image that shows a scene (a sky-only image has 0).
MIN_PIXEL_STD = 20.0
#: Least fraction of table-coloured pixels in the median image.
MIN_TABLE_FRACTION = 0.10


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from twin.cli.run import RunCommandConfig, run_command

    folder = tmp_path_factory.mktemp("twin_bag")
    result = run_command(RunCommandConfig(world="twin", trials=2, seed=0, out=str(folder / "run"), progress=False,
                                          bag=str(folder / "bag"), bag_segment_trials=1, camera_rate_hz=1.0))
    assert result.trials == 2
    return folder / "bag"


def _table_fraction(rgb: np.ndarray) -> float:
    total = rgb.sum(axis=2, keepdims=True)
    chroma = rgb / np.maximum(total, 1.0)
    close = np.abs(chroma - TABLE_RGB / TABLE_RGB.sum()).max(axis=2) < 0.03
    return float((close & (total[..., 0] > 60)).mean())


@pytest.mark.slow
def test_one_metadata_file_at_the_root_lists_every_file_and_every_message_decodes(recorded: Path) -> None:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader

    assert [p.relative_to(recorded) for p in recorded.rglob("metadata.yaml")] == [Path("metadata.yaml")]
    info = YAML(typ="safe").load((recorded / "metadata.yaml").read_text(encoding="utf-8"))
    info = info["rosbag2_bagfile_information"]
    files = sorted(p.name for p in recorded.iterdir() if p.suffix == ".mcap")
    assert files == info["relative_file_paths"] == [f["path"] for f in info["files"]] == ["bag_0.mcap", "bag_1.mcap"]
    assert [p for p in recorded.iterdir() if p.is_dir()] == []  # no staging folder left
    decoded = 0
    with AnyReader([recorded]) as reader:  # rosbags: the whole bag, straight through
        for connection, _, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            decoded += 1
    assert decoded == info["message_count"] == sum(f["message_count"] for f in info["files"])
    for entry in info["files"]:  # mcap: every file on its own
        with (recorded / entry["path"]).open("rb") as stream:
            count = sum(1 for _ in make_reader(stream, decoder_factories=[DecoderFactory()]).iter_decoded_messages())
        assert count == entry["message_count"]


def _messages(bag: Path, wanted: set[str]) -> dict[str, list[Any]]:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out: dict[str, list[Any]] = defaultdict(list)
    for path in sorted(bag.glob("*.mcap")):
        with path.open("rb") as stream:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()])
            for _schema, channel, _message, decoded in reader.iter_decoded_messages(topics=sorted(wanted)):
                out[channel.topic].append(decoded)
    return out


@pytest.mark.slow
def test_camera_images_show_the_table_and_scene_entities_name_tf_frames(recorded: Path) -> None:
    from PIL import Image

    got = _messages(recorded, {topics.CAMERA_IMAGE, topics.TF, topics.TF_STATIC, topics.ROBOT_MODEL,
                               topics.SCENE_ENTITIES})
    images = [np.asarray(Image.open(io.BytesIO(bytes(m.data))).convert("RGB"), dtype=np.float64)
              for m in got[topics.CAMERA_IMAGE]]
    assert len(images) > 50  # 1 Hz over the run's simulated time
    stds = [float(image.std()) for image in images]
    assert min(stds) > MIN_PIXEL_STD, min(stds)
    fractions = [_table_fraction(image) for image in images]
    assert float(np.median(fractions)) > MIN_TABLE_FRACTION, np.median(fractions)
    frames = {t.child_frame_id for m in got[topics.TF] + got[topics.TF_STATIC] for t in m.transforms}
    frames |= {t.header.frame_id for m in got[topics.TF] + got[topics.TF_STATIC] for t in m.transforms}
    [robot] = got[topics.ROBOT_MODEL]  # once per bag
    assert len(robot.entities) > 50 and sum(len(e.models) for e in robot.entities) > 20
    entity_frames = {e.frame_id for m in [robot, *got[topics.SCENE_ENTITIES]] for e in m.entities}
    assert entity_frames <= frames, entity_frames - frames
    assert {"table", "scale", "button", "head_2_link", "arm_left_4_link", "hand_right_palm_link"} <= entity_frames
    assert all(model.media_type == "model/stl" and len(model.data) > 84 for e in robot.entities for model in e.models)


@pytest.mark.slow
def test_the_documented_ros1_conversion_gives_a_bag_of_noetic_types(recorded: Path, tmp_path: Path) -> None:
    import subprocess
    import sys

    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    convert = Path(sys.executable).with_name("rosbags-convert")
    done = subprocess.run([str(convert), "--src", str(recorded), "--dst", str(tmp_path / "run.bag"),
                           "--dst-typestore", "ros1_noetic", "--exclude-topic", "/rosout"],
                          capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    noetic = get_typestore(Stores.ROS1_NOETIC)
    decoded = 0
    with AnyReader([tmp_path / "run.bag"]) as reader:
        digests = {c.topic: (c.msgtype, c.digest) for c in reader.connections}
        for connection, _, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            decoded += 1
        assert decoded == reader.message_count
    assert topics.ROSOUT not in digests  # its type clashes with ROS 1's /rosout
    for topic in (topics.SCENE_MARKERS, topics.CAMERA_INFO_TOPIC, topics.JOINT_STATES, topics.CAMERA_IMAGE):
        msgtype, digest = digests[topic]
        assert digest == noetic.generate_msgdef(msgtype)[1], topic  # the checksum rosbag play and rviz expect
    assert digests[topics.TF][1] == "94810edda583a504dfda3829e70d7eec"  # ROS 1 tf2_msgs/TFMessage


@pytest.mark.slow
def test_the_bag_picture_example_draws_the_robot_from_the_bag(recorded: Path, tmp_path: Path) -> None:
    import subprocess
    import sys

    from PIL import Image

    script = Path(__file__).resolve().parents[2] / "examples" / "bag_picture.py"
    done = subprocess.run([sys.executable, str(script), str(recorded), str(tmp_path / "view.png"), "--time", "30"],
                          capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    entities, polygons = (int(v) for v in re.findall(r"(\d+) entities, (\d+) polygons", done.stdout)[0])
    assert entities > 70 and polygons > 10_000
    with Image.open(tmp_path / "view.png") as image:
        assert image.size[0] > 800
