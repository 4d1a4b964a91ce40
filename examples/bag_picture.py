"""Draws one instant of a recorded twin run from the bag alone: the robot and the scene, and the head camera's image.

What a viewer does with nothing installed, done with numpy and matplotlib: the robot's meshes come from the STL bytes
embedded in ``/scene/robot`` (``foxglove_msgs/SceneUpdate``), the table, scale, baskets, button and fruits from
``/scene/entities``, every frame is placed by ``/tf_static`` and the last ``/tf`` before the instant, and the right
panel is the last ``/xtion/rgb/image_raw/compressed`` image before it. Reads the bag with the ``mcap`` reader only.

Usage: ``python examples/bag_picture.py BAG OUT.png [--time S]`` (S: seconds of bag time after its start;
default: the middle of the bag).
"""

from __future__ import annotations

import argparse
import io
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402
from PIL import Image  # noqa: E402

from twin.sim.tftree import pose_matrix  # noqa: E402

TOPICS = ["/tf", "/tf_static", "/scene/robot", "/scene/entities", "/xtion/rgb/image_raw/compressed"]
#: Triangles drawn per mesh at most (matplotlib draws a few ten thousand in reasonable time).
MAX_TRIANGLES = 4000
_STL = np.dtype([("normal", "<f4", 3), ("vertices", "<f4", (3, 3)), ("attribute", "<u2")])


def _matrix(translation: Any, rotation: Any) -> np.ndarray:
    return pose_matrix((translation.x, translation.y, translation.z), (rotation.x, rotation.y, rotation.z, rotation.w))


def _read(bag: Path, until_ns: int | None) -> tuple[dict[str, list[tuple[int, Any]]], int, int]:
    got: dict[str, list[tuple[int, Any]]] = {topic: [] for topic in TOPICS}
    start, end = None, 0
    for path in sorted(bag.glob("*.mcap")):
        with path.open("rb") as stream:
            for _schema, channel, message, decoded in make_reader(
                    stream, decoder_factories=[DecoderFactory()]).iter_decoded_messages(topics=TOPICS):
                got[channel.topic].append((message.log_time, decoded))
                start = message.log_time if start is None else min(start, message.log_time)
                end = max(end, message.log_time)
    return got, start or 0, end


def _poses(got: dict[str, list[tuple[int, Any]]], at_ns: int) -> dict[str, np.ndarray]:
    parent: dict[str, tuple[str, np.ndarray]] = {}
    for topic in ("/tf_static", "/tf"):
        for stamp, message in got[topic]:
            if stamp <= at_ns or topic == "/tf_static":
                for t in message.transforms:
                    parent[t.child_frame_id] = (t.header.frame_id, _matrix(t.transform.translation,
                                                                           t.transform.rotation))
    poses: dict[str, np.ndarray] = {"world": np.eye(4)}

    def pose(frame: str) -> np.ndarray | None:
        if frame not in poses:
            if frame not in parent:
                return None
            above = pose(parent[frame][0])
            if above is None:
                return None
            poses[frame] = above @ parent[frame][1]
        return poses[frame]

    for frame in list(parent):
        pose(frame)
    return poses


def _box(size: np.ndarray) -> np.ndarray:
    corners = np.array([[x, y, z] for x in (-.5, .5) for y in (-.5, .5) for z in (-.5, .5)]) * size
    faces = [(0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5)]
    return np.array([[corners[i] for i in face] for face in faces])


def _entity_polygons(entity: Any, frame_pose: np.ndarray) -> list[tuple[np.ndarray, tuple[float, ...]]]:
    out: list[tuple[np.ndarray, tuple[float, ...]]] = []
    for model in entity.models:
        triangles = np.frombuffer(bytes(model.data), dtype=_STL, offset=84)["vertices"].astype(np.float64)
        triangles = triangles[:: max(1, len(triangles) // MAX_TRIANGLES)] * [model.scale.x, model.scale.y,
                                                                            model.scale.z]
        local = frame_pose @ _matrix(model.pose.position, model.pose.orientation)
        world = triangles @ local[:3, :3].T + local[:3, 3]
        out += [(tri, (model.color.r, model.color.g, model.color.b, 1.0)) for tri in world]
    for shape in [*entity.cubes, *entity.cylinders, *entity.spheres]:
        local = frame_pose @ _matrix(shape.pose.position, shape.pose.orientation)
        faces = _box(np.array([shape.size.x, shape.size.y, shape.size.z])) @ local[:3, :3].T + local[:3, 3]
        out += [(face, (shape.color.r, shape.color.g, shape.color.b, 1.0)) for face in faces]
    return out


def draw(bag: Path, out: Path, time_s: float | None) -> Path:
    """Writes the picture of ``bag`` at ``time_s`` after its start (the middle when None) to ``out``."""
    got, start, end = _read(bag, None)
    at_ns = (start + end) // 2 if time_s is None else start + int(time_s * 1e9)
    poses = _poses(got, at_ns)
    entities: dict[str, Any] = {}
    for topic in ("/scene/robot", "/scene/entities"):
        for stamp, update in got[topic]:
            if stamp <= at_ns:
                if any(d.type == 1 for d in update.deletions):
                    entities = {k: v for k, v in entities.items() if k.startswith("robot/")}
                for deletion in update.deletions:
                    entities.pop(deletion.id, None)
                entities.update({e.id: e for e in update.entities})
    polygons = [p for e in entities.values() if e.frame_id in poses
                for p in _entity_polygons(e, poses[e.frame_id])]
    figure = plt.figure(figsize=(12, 5.2))
    axes = figure.add_subplot(1, 2, 1, projection="3d")
    axes.add_collection3d(Poly3DCollection([p for p, _ in polygons], facecolors=[c for _, c in polygons],
                                           edgecolors="none"))
    axes.set(xlim=(-0.5, 1.3), ylim=(-0.9, 0.9), zlim=(0.0, 1.5), xlabel="x (m)", ylabel="y (m)", zlabel="z (m)")
    axes.set_box_aspect((1.8, 1.8, 1.5))
    axes.view_init(elev=20, azim=-150)
    axes.set_title(f"/scene/robot + /scene/entities at t = {(at_ns - start) / 1e9:.1f} s")
    images = [m for stamp, m in got["/xtion/rgb/image_raw/compressed"] if stamp <= at_ns]
    camera = figure.add_subplot(1, 2, 2)
    if images:
        camera.imshow(Image.open(io.BytesIO(bytes(images[-1].data))))
    camera.set_title("/xtion/rgb/image_raw/compressed (head camera)")
    camera.axis("off")
    figure.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out, dpi=90)
    plt.close(figure)
    print(f"wrote {out}: {len(entities)} entities, {len(polygons)} polygons, {len(images)} images before t")
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("bag", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--time", type=float, default=None, help="seconds after the bag's start (default: middle)")
    args = parser.parse_args()
    draw(args.bag, args.out, args.time)


if __name__ == "__main__":
    main()
