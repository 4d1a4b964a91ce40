"""The shipped Foxglove layout names only recorded topics and fields, and every panel it places exists."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import pytest

from logs import topics
from logs.types import bag_typestore

LAYOUT = Path(__file__).resolve().parents[2] / "ros" / "foxglove" / "emdb_twin_layout.json"


def _panels(node: Any) -> list[str]:
    if isinstance(node, str):
        return [node]
    return _panels(node["first"]) + _panels(node["second"])


def _strings(value: Any) -> list[str]:
    if isinstance(value, str):
        return [value]
    if isinstance(value, dict):
        return [s for k, v in value.items() for s in (*_strings(k), *_strings(v))]
    if isinstance(value, list):
        return [s for v in value for s in _strings(v)]
    return []


def _field_type(msgtype: str, field: str) -> str:
    fields: dict[str, Any] = dict(bag_typestore().fielddefs[msgtype][1])
    assert field in fields, f"{msgtype} has no field {field!r}"
    kind, detail = fields[field]
    node = detail[0] if kind.name in {"ARRAY", "SEQUENCE"} else (kind, detail)
    return str(node[1]) if node[0].name == "NAME" else ""


def test_layout_places_existing_panels_of_the_required_kinds() -> None:
    layout = json.loads(LAYOUT.read_text(encoding="utf-8"))
    placed = _panels(layout["layout"])
    assert sorted(placed) == sorted(layout["configById"])
    kinds = {panel.split("!")[0] for panel in placed}
    assert kinds >= {"3D", "Image", "Plot", "RosOut"}


def test_layout_names_only_recorded_topics_and_fields() -> None:
    layout = json.loads(LAYOUT.read_text(encoding="utf-8"))
    named = {s for s in _strings(layout["configById"]) if s.startswith("/")}
    plot_paths = [p["value"] for panel, config in layout["configById"].items() if panel.startswith("Plot!")
                  for p in config["paths"]]
    assert plot_paths
    for path in plot_paths:
        topic, _, rest = path.partition(".")
        assert topic in topics.ALL_TOPICS, path
        msgtype = topics.ALL_TOPICS[topic]
        for part in rest.split("."):
            field = re.sub(r"\[\d+\]$", "", part)
            msgtype = _field_type(msgtype, field) or msgtype
    assert {p.partition(".")[0] for p in plot_paths} == {topics.TRIAL_END_TOPIC, topics.DRIVE_ACTIVATIONS}
    topics_named = {s for s in named if "." not in s}
    assert topics_named <= set(topics.ALL_TOPICS), topics_named - set(topics.ALL_TOPICS)
    assert {topics.ROBOT_DESCRIPTION, topics.SCENE_MARKERS, topics.CAMERA_IMAGE, topics.ROSOUT} <= topics_named


def test_layout_draws_the_robot_and_the_scene_once_from_the_embedded_entities() -> None:
    layout = json.loads(LAYOUT.read_text(encoding="utf-8"))
    panel = layout["configById"]["3D!emdb3d"]
    visible = {name for name, setting in panel["topics"].items() if setting["visible"]}
    assert {topics.ROBOT_MODEL, topics.SCENE_ENTITIES} <= visible
    # the URDF and the markers draw the same bodies: off by default, and the URDF declared once (no URDF layer)
    assert not visible & {topics.ROBOT_DESCRIPTION, topics.SCENE_MARKERS}
    assert [k for k, layer in panel["layers"].items() if layer["layerId"] == "foxglove.Urdf"] == []
    assert _strings(panel).count(topics.ROBOT_DESCRIPTION) == 1


@pytest.mark.parametrize("name", ["emdb_twin.rviz", "emdb_twin_ros1.rviz"])
def test_rviz_configs_show_recorded_topics_in_the_world_frame(name: str) -> None:
    from ruamel.yaml import YAML

    config = YAML(typ="safe").load((LAYOUT.parents[1] / "rviz" / name).read_text(encoding="utf-8"))
    manager = config["Visualization Manager"]
    assert manager["Global Options"]["Fixed Frame"] == "world"
    kinds = {display["Class"].split("/")[1] for display in manager["Displays"]}
    assert kinds == {"Grid", "RobotModel", "TF", "MarkerArray", "Image"}
    named = {s for s in _strings(manager["Displays"]) if s.startswith("/")}
    # the Image display subscribes to the base topic through the compressed transport
    assert named == {topics.ROBOT_DESCRIPTION, topics.SCENE_MARKERS, topics.CAMERA_IMAGE.removesuffix("/compressed")} \
        - ({topics.ROBOT_DESCRIPTION} if name.endswith("ros1.rviz") else set())
