"""A recorded 2-trial twin run, checked with readers independent of this package (rosbags' own, and mcap)."""

from __future__ import annotations

import io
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
