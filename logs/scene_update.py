"""The scene and the robot as ``foxglove_msgs/msg/SceneUpdate``: what Foxglove draws with nothing installed.

- The scene (``/scene/entities``) is the ``/scene/markers`` array restated: one entity per TF frame (``table``,
  ``scale``, ``fruit_3``, ...) holding that frame's cubes, spheres and cylinders with the markers' poses, sizes and
  colours; a marker DELETE becomes the deletion of its frame's entity and DELETEALL the deletion of all. No geometry
  is derived twice: the markers come from the bodies' URDFs (:mod:`logs.markers`).
- The robot (``/scene/robot``) is one entity per URDF link with visuals, in the link's TF frame (``frame_locked``):
  every mesh visual a ``ModelPrimitive`` with the mesh file's bytes embedded (``model/stl`` ...), its origin, its
  scale and its URDF colour; every box, cylinder and sphere visual the matching primitive. Each mesh file is read
  once and each visual embedded once, in one message.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path
from typing import Any, Final

import numpy as np

from logs.errors import LogsError
from logs.markers import ADD, CUBE, CYLINDER, DELETE, DELETEALL, SPHERE, material_colours, visual_material, visual_shape
from logs.types import SCENE_UPDATE, bag_typestore
from twin.sim.tftree import Matrix, origin_matrix, quat_xyzw

_TYPES = bag_typestore().types
_SceneUpdate = _TYPES[SCENE_UPDATE]
_SceneEntity = _TYPES["foxglove_msgs/msg/SceneEntity"]
_Deletion = _TYPES["foxglove_msgs/msg/SceneEntityDeletion"]
_Model = _TYPES["foxglove_msgs/msg/ModelPrimitive"]
_Cube = _TYPES["foxglove_msgs/msg/CubePrimitive"]
_Sphere = _TYPES["foxglove_msgs/msg/SpherePrimitive"]
_Cylinder = _TYPES["foxglove_msgs/msg/CylinderPrimitive"]
_Color = _TYPES["foxglove_msgs/msg/Color"]
_Pose = _TYPES["geometry_msgs/msg/Pose"]
_Point = _TYPES["geometry_msgs/msg/Point"]
_Quaternion = _TYPES["geometry_msgs/msg/Quaternion"]
_Vector3 = _TYPES["geometry_msgs/msg/Vector3"]
_Time = _TYPES["builtin_interfaces/msg/Time"]
_Duration = _TYPES["builtin_interfaces/msg/Duration"]

#: SceneEntityDeletion types.
MATCHING_ID: Final[int] = 0
DELETE_ALL: Final[int] = 1
#: Prefix of the robot's entity ids (``robot/<link>``); scene entities are named by their frame.
ROBOT_PREFIX: Final[str] = "robot/"
#: Media types of the mesh files a ModelPrimitive embeds, by file suffix (what Foxglove loads).
MEDIA_TYPES: Final[dict[str, str]] = {".stl": "model/stl", ".dae": "model/vnd.collada+xml",
                                      ".glb": "model/gltf-binary"}
_GREY = (0.7, 0.7, 0.7, 1.0)


def _time(stamp_ns: int) -> Any:
    sec, nanosec = divmod(stamp_ns, 1_000_000_000)
    return _Time(sec=sec, nanosec=nanosec)


def _pose(matrix: Matrix) -> Any:
    q = quat_xyzw(matrix[:3, :3])
    return _Pose(position=_Point(x=float(matrix[0, 3]), y=float(matrix[1, 3]), z=float(matrix[2, 3])),
                 orientation=_Quaternion(x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3])))


def _color(rgba: tuple[float, float, float, float]) -> Any:
    return _Color(r=float(rgba[0]), g=float(rgba[1]), b=float(rgba[2]), a=float(rgba[3]))


def _vector(values: tuple[float, float, float]) -> Any:
    return _Vector3(x=float(values[0]), y=float(values[1]), z=float(values[2]))


def _primitive(kind: int, pose: Any, size: Any, color: Any) -> tuple[str, Any]:
    """Returns the SceneEntity field and the primitive of a marker type (cube, sphere, cylinder)."""
    if kind == CUBE:
        return "cubes", _Cube(pose=pose, size=size, color=color)
    if kind == SPHERE:
        return "spheres", _Sphere(pose=pose, size=size, color=color)
    if kind == CYLINDER:
        return "cylinders", _Cylinder(pose=pose, size=size, bottom_scale=1.0, top_scale=1.0, color=color)
    raise LogsError(f"marker type {kind}: no SceneUpdate primitive (allowed {CUBE}, {SPHERE}, {CYLINDER})")


def _entity(stamp_ns: int, frame_id: str, entity_id: str, parts: dict[str, list[Any]]) -> Any:
    return _SceneEntity(timestamp=_time(stamp_ns), frame_id=frame_id, id=entity_id,
                        lifetime=_Duration(sec=0, nanosec=0), frame_locked=True, metadata=[], arrows=[],
                        cubes=parts.get("cubes", []), spheres=parts.get("spheres", []),
                        cylinders=parts.get("cylinders", []), lines=[], triangles=[], texts=[],
                        models=parts.get("models", []))


def scene_update_from_markers(markers: Any, stamp_ns: int) -> Any:
    """Returns the SceneUpdate equal to a ``/scene/markers`` MarkerArray: an entity per frame of the ADD markers,
    deletions for the DELETE (by frame) and DELETEALL markers."""
    deletions = []
    parts: dict[str, dict[str, list[Any]]] = {}
    for marker in markers.markers:
        frame = str(marker.header.frame_id)
        if marker.action == DELETEALL:
            deletions.append(_Deletion(timestamp=_time(stamp_ns), type=DELETE_ALL, id=""))
        elif marker.action == DELETE:
            deletions.append(_Deletion(timestamp=_time(stamp_ns), type=MATCHING_ID, id=frame))
        elif marker.action == ADD:
            field, primitive = _primitive(int(marker.type), marker.pose, marker.scale,
                                          _Color(r=marker.color.r, g=marker.color.g, b=marker.color.b,
                                                 a=marker.color.a))
            parts.setdefault(frame, {}).setdefault(field, []).append(primitive)
    entities = [_entity(stamp_ns, frame, frame, fields) for frame, fields in parts.items()]
    return _SceneUpdate(deletions=deletions, entities=entities)


def _scale(mesh: ET.Element) -> tuple[float, float, float]:
    x, y, z = (float(v) for v in (mesh.get("scale") or "1 1 1").split())
    return x, y, z


def robot_scene_update(urdf_text: str, resolve: Callable[[str], Path], stamp_ns: int = 0) -> Any:
    """Returns the robot of URDF ``urdf_text`` as a SceneUpdate: an entity ``robot/<link>`` per link with visuals,
    in the link's frame, its meshes embedded.

    Args:
        urdf_text: the URDF (``/robot_description``).
        resolve: maps a mesh ``filename`` of the URDF (``package://...``) to the file on this machine.
        stamp_ns: the entities' timestamp.

    Raises:
        LogsError: a mesh file is missing or of a type Foxglove does not load (names the file and the allowed ones).
    """
    robot = ET.fromstring(urdf_text)
    colours = material_colours(robot)
    cache: dict[Path, np.ndarray] = {}
    entities = []
    for link in robot.findall("link"):
        fields: dict[str, list[Any]] = {}
        for visual in link.findall("visual"):
            origin = origin_matrix(visual.find("origin"))
            rgba, _ = visual_material(visual, colours)
            mesh = visual.find("geometry/mesh")
            if mesh is not None:
                path = resolve(mesh.get("filename", ""))
                media_type = MEDIA_TYPES.get(path.suffix.lower())
                if media_type is None:
                    raise LogsError(f"{path}: mesh type {path.suffix!r} cannot be embedded (allowed "
                                    f"{', '.join(MEDIA_TYPES)})")
                data = cache.get(path)
                if data is None:
                    try:
                        data = cache[path] = np.frombuffer(path.read_bytes(), dtype=np.uint8)
                    except OSError as err:
                        raise LogsError(f"{path}: cannot read the mesh of link {link.get('name')}: {err}") from err
                fields.setdefault("models", []).append(_Model(
                    pose=_pose(origin), scale=_vector(_scale(mesh)), color=_color(rgba if visual.find("material")
                                                                                  is not None else _GREY),
                    override_color=True, url="", media_type=media_type, data=data))
                continue
            shape = visual_shape(visual)
            if shape is not None:
                field, primitive = _primitive(shape[0], _pose(origin), _vector(shape[1]), _color(rgba))
                fields.setdefault(field, []).append(primitive)
        if fields:
            name = link.get("name", "")
            entities.append(_entity(stamp_ns, name, ROBOT_PREFIX + name, fields))
    return _SceneUpdate(deletions=[], entities=entities)


def entity_frames(update: Any) -> set[str]:
    """Returns the TF frames the entities of a SceneUpdate are attached to."""
    return {str(entity.frame_id) for entity in update.entities}
