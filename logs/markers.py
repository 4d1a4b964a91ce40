"""The scene as ``visualization_msgs/MarkerArray``: fixtures and fruits drawn from the URDF their bodies are built of.

Every marker is a primitive (box, cylinder, sphere) of a ``<visual>`` of the URDF text the twin builds the body from
(``twin.sim.scene.fixture_urdf_texts`` / ``fruit_urdf_text``), in the body's TF frame, so the markers have the true
size, placement and colour without restating any geometry. Fixtures use ids ``0..n-1`` in their own namespace;
fruits share the ``fruits`` namespace with an id per fruit body, unique within a run. The scale plate takes the
colour of the verdict and the button light its on/off colour. A fruit that leaves the scene gets a DELETE.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Final

import numpy as np

from logs.messages import header
from logs.types import MARKER_ARRAY, bag_typestore
from twin.sim.tftree import Matrix, TfTree, origin_matrix, quat_xyzw

_TYPES = bag_typestore().types
_Marker = _TYPES["visualization_msgs/msg/Marker"]
_MarkerArray = _TYPES[MARKER_ARRAY]
_Pose = _TYPES["geometry_msgs/msg/Pose"]
_Point = _TYPES["geometry_msgs/msg/Point"]
_Quaternion = _TYPES["geometry_msgs/msg/Quaternion"]
_Vector3 = _TYPES["geometry_msgs/msg/Vector3"]
_Color = _TYPES["std_msgs/msg/ColorRGBA"]
_Duration = _TYPES["builtin_interfaces/msg/Duration"]
_CompressedImage = _TYPES["sensor_msgs/msg/CompressedImage"]
_MeshFile = _TYPES["visualization_msgs/msg/MeshFile"]
_Time = _TYPES["builtin_interfaces/msg/Time"]
_Header = _TYPES["std_msgs/msg/Header"]

CUBE: Final[int] = 1
SPHERE: Final[int] = 2
CYLINDER: Final[int] = 3
ADD: Final[int] = 0
DELETE: Final[int] = 2
DELETEALL: Final[int] = 3
FRUIT_NAMESPACE: Final[str] = "fruits"
#: Material names whose colour follows the scene state: the scale's plate and the button's light.
SCALE_PLATE_MATERIAL: Final[str] = "steel"
LIGHT_MATERIAL: Final[str] = "light_off"
RGBA = tuple[float, float, float, float]


@dataclass(frozen=True)
class Primitive:
    """One visual of a URDF: its pose in the root link's frame, marker type, scale (m), colour and material."""

    pose: Matrix
    kind: int
    scale_m: tuple[float, float, float]
    rgba: RGBA
    material: str


def _rgba(text: str | None) -> RGBA:
    values = [float(v) for v in (text or "0.8 0.8 0.8 1").split()]
    return values[0], values[1], values[2], values[3]


def material_colours(robot: ET.Element) -> dict[str, RGBA]:
    """Returns the colour of every named ``<material>`` of a URDF that has a ``<color>``."""
    return {m.get("name", ""): _rgba(m.find("color").get("rgba")) for m in robot.iter("material")  # type: ignore[union-attr]
            if m.find("color") is not None}


def visual_shape(visual: ET.Element) -> tuple[int, tuple[float, float, float]] | None:
    """Returns the marker type and scale (m: a box's size, a cylinder's and a sphere's diameters and height) of a
    URDF ``<visual>``, or None when its geometry is not a box, cylinder or sphere."""
    geometry = visual.find("geometry")
    shape = None if geometry is None else next(iter(geometry), None)
    if shape is None or shape.tag not in {"box", "cylinder", "sphere"}:
        return None
    if shape.tag == "box":
        x, y, z = (float(v) for v in shape.get("size", "0 0 0").split())
        return CUBE, (x, y, z)
    if shape.tag == "cylinder":
        radius, length = float(shape.get("radius", "0")), float(shape.get("length", "0"))
        return CYLINDER, (2 * radius, 2 * radius, length)
    radius = float(shape.get("radius", "0"))
    return SPHERE, (2 * radius, 2 * radius, 2 * radius)


def visual_material(visual: ET.Element, colours: Mapping[str, RGBA]) -> tuple[RGBA, str]:
    """Returns the colour (its own ``<color>``, else the named material's, else light grey) and material name of a
    URDF ``<visual>``."""
    material = visual.find("material")
    name = "" if material is None else material.get("name", "")
    own = None if material is None else material.find("color")
    return (_rgba(own.get("rgba")) if own is not None else colours.get(name, _rgba(None))), name


def urdf_primitives(text: str) -> list[Primitive]:
    """Returns the box, cylinder and sphere visuals of URDF ``text`` posed in its root link's frame (meshes are
    skipped; moving joints at position 0)."""
    robot = ET.fromstring(text)
    colours = material_colours(robot)
    link_poses = TfTree.from_urdf(text).link_poses({})
    out = []
    for link in robot.findall("link"):
        for visual in link.findall("visual"):
            shape = visual_shape(visual)
            if shape is None:
                continue
            rgba, name = visual_material(visual, colours)
            pose = link_poses[link.get("name", "")] @ origin_matrix(visual.find("origin"))
            out.append(Primitive(pose, shape[0], shape[1], rgba, name))
    return out


@dataclass(frozen=True)
class SceneModel:
    """What the markers are drawn from (built by ``logs.attach.twin_scene_model`` on the twin).

    Attributes:
        fixture_urdfs: URDF text of each fixture, by fixture (and TF frame) name.
        fruit_urdf: URDF text of a fruit body of a given spec.
        scale_rgba: plate colour by scale verdict (``twin.world.task`` SCALE_*).
        light_on_rgba: the button light's colour when on (the URDF holds the off colour).
    """

    fixture_urdfs: Mapping[str, str]
    fruit_urdf: Callable[[Any], str]
    scale_rgba: Mapping[int, RGBA] = field(default_factory=dict)
    light_on_rgba: RGBA = (1.0, 0.85, 0.1, 1.0)


def _marker(stamp_ns: int, frame_id: str, namespace: str, marker_id: int, primitive: Primitive | None,
            action: int = ADD, rgba: RGBA | None = None) -> Any:
    pose = np.eye(4) if primitive is None else primitive.pose
    q = quat_xyzw(pose[:3, :3])
    scale = (0.0, 0.0, 0.0) if primitive is None else primitive.scale_m
    colour = rgba or (primitive.rgba if primitive is not None else (0.0, 0.0, 0.0, 0.0))
    return _Marker(
        header=header(stamp_ns, frame_id), ns=namespace, id=marker_id,
        type=CUBE if primitive is None else primitive.kind, action=action,
        pose=_Pose(position=_Point(x=float(pose[0, 3]), y=float(pose[1, 3]), z=float(pose[2, 3])),
                   orientation=_Quaternion(x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3]))),
        scale=_Vector3(x=scale[0], y=scale[1], z=scale[2]),
        color=_Color(r=colour[0], g=colour[1], b=colour[2], a=colour[3]),
        lifetime=_Duration(sec=0, nanosec=0), frame_locked=True, points=[], colors=[], texture_resource="",
        texture=_CompressedImage(header=_Header(stamp=_Time(sec=0, nanosec=0), frame_id=""), format="",
                                 data=np.zeros(0, dtype=np.uint8)),
        uv_coordinates=[], text="", mesh_resource="",
        mesh_file=_MeshFile(filename="", data=np.zeros(0, dtype=np.uint8)), mesh_use_embedded_materials=False)


class SceneMarkers:
    """Builds the ``/scene/markers`` arrays of a run: in full when the scene changes or ``period_s`` has passed.

    Args:
        model: fixture and fruit URDF texts and the state colours.
        period_s: the full array is repeated at least this often (bag time), so a viewer that seeks finds it.
    """

    def __init__(self, model: SceneModel, period_s: float = 1.0) -> None:
        self.model = model
        self.period_ns = int(round(period_s * 1e9))
        self._fixtures = {name: urdf_primitives(text) for name, text in model.fixture_urdfs.items()}
        self._fruit_ids: dict[tuple[str, int, str, float], int] = {}
        self._fruit_primitives: dict[tuple[str, float], Primitive] = {}
        self._shown: dict[tuple[str, int, str, float], int] = {}
        self._signature: object = None
        self._last_ns: int | None = None
        self._clear = True

    def restart(self) -> None:
        """Makes the next :meth:`update` emit a DELETEALL and the full scene (at the start of a bag segment)."""
        self._clear = True
        self._last_ns = None

    def update(self, frame: Any, stamp_ns: int) -> Any | None:
        """Returns the MarkerArray for ``frame`` when one is due, else None."""
        fruits = {(name, int(body), str(spec.shape), float(spec.size_m)): spec
                  for name, (body, spec) in frame.fruits.items()}
        signature = (tuple(sorted(fruits)), bool(frame.button_light), int(frame.scale_state))
        due = (self._clear or signature != self._signature or self._last_ns is None
               or stamp_ns - self._last_ns >= self.period_ns)
        if not due:
            return None
        markers = [_marker(stamp_ns, "", "", 0, None, DELETEALL)] if self._clear else []
        for key in [k for k in self._shown if k not in fruits]:
            markers.append(_marker(stamp_ns, key[0], FRUIT_NAMESPACE, self._shown.pop(key), None, DELETE))
        for name, primitives in self._fixtures.items():
            for index, primitive in enumerate(primitives):
                markers.append(_marker(stamp_ns, name, name, index, primitive,
                                       rgba=self._state_colour(primitive, frame)))
        for key, spec in fruits.items():
            marker_id = self._fruit_ids.setdefault(key, len(self._fruit_ids))
            self._shown[key] = marker_id
            markers.append(_marker(stamp_ns, key[0], FRUIT_NAMESPACE, marker_id, self._fruit_primitive(spec)))
        self._signature, self._last_ns, self._clear = signature, stamp_ns, False
        return _MarkerArray(markers=markers)

    def _state_colour(self, primitive: Primitive, frame: Any) -> RGBA | None:
        if primitive.material == SCALE_PLATE_MATERIAL:
            return self.model.scale_rgba.get(int(frame.scale_state))
        if primitive.material == LIGHT_MATERIAL and frame.button_light:
            return self.model.light_on_rgba
        return None

    def _fruit_primitive(self, spec: Any) -> Primitive:
        key = (str(spec.shape), float(spec.size_m))
        primitive = self._fruit_primitives.get(key)
        if primitive is None:
            primitive = urdf_primitives(self.model.fruit_urdf(spec))[0]
            self._fruit_primitives[key] = primitive
        return primitive
