"""Kinematic replay of a twin bag in PyBullet: ``/joint_states`` drive the robot, ``/tf`` places fruits and fixtures.

The scene is built by ``twin.sim.scene`` (never re-described here). Robot links in ``/tf`` are not applied: the joint
positions pose the robot. Fixtures (scale, baskets, button) and fruits are teleported to their recorded poses
(PyBullet base poses, as the twin reports them). Fruit shapes and sizes are not in the bag, so fruits are shown as
spheres of the layout's mean fruit size. Playback follows the recorded stamps divided by ``speed``; when frames
are rendered headless (``--frames`` / ``--video`` without ``--gui``), it runs as fast as it can instead.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from PIL import Image

from logs import topics
from logs.bagmeta import BagError
from logs.errors import LogsConfigError, check_int, check_number
from logs.reader import iter_messages, open_bag
from twin.sim import scene as twin_scene
from twin.sim.bullet import pb
from twin.sim.config import TwinConfig

#: Where hidden fruits (absent from a frame's /tf) are parked.
_PARKED_M = (0.0, 0.0, -10.0)


@dataclass(frozen=True)
class CameraConfig:
    """The fixed camera of rendered frames (looks across the table at the robot, from above its right front).

    Attributes:
        width_px: image width.
        height_px: image height.
        target_m: point the camera looks at (world frame).
        distance_m: camera distance from the target.
        yaw_deg: camera yaw about z.
        pitch_deg: camera pitch (negative looks down).
        fov_deg: vertical field of view.
    """

    width_px: int = 480
    height_px: int = 360
    target_m: tuple[float, float, float] = (0.45, 0.0, 0.7)
    distance_m: float = 1.8
    yaw_deg: float = 120.0
    pitch_deg: float = -40.0
    fov_deg: float = 55.0

    def __post_init__(self) -> None:
        for name in ("width_px", "height_px"):
            check_int(f"replay.{name}", getattr(self, name), 16, 4096)
        check_number("replay.camera.distance_m", self.distance_m, 0, low_open=True, finite=False)
        check_number("replay.camera.fov_deg", self.fov_deg, 1, 170)


@dataclass(frozen=True)
class ReplayConfig:
    """How ``emdb replay`` plays a bag back.

    Attributes:
        bag: the bag folder.
        speed: playback speed relative to the recorded timing (2 = twice as fast).
        gui: open a PyBullet window.
        frames_dir: write rendered frames as ``frame_00000.png`` ... here.
        video: write an animated GIF of the rendered frames here.
        fps: rendered frames per second of bag time.
        camera: the camera of rendered frames.
    """

    bag: Path
    speed: float = 1.0
    gui: bool = False
    frames_dir: Path | None = None
    video: Path | None = None
    fps: float = 10.0
    camera: CameraConfig = field(default_factory=CameraConfig)

    def __post_init__(self) -> None:
        check_number("replay.speed", self.speed, 0, low_open=True, finite=False)
        check_number("replay.fps", self.fps, 0, 240, low_open=True)
        if self.video is not None and self.video.suffix.lower() != ".gif":
            raise LogsConfigError(f"replay.video={str(self.video)!r}: only animated GIF (.gif) is written")

    @property
    def renders(self) -> bool:
        """True when frames are rendered into images."""
        return self.frames_dir is not None or self.video is not None


@dataclass(frozen=True)
class ReplaySummary:
    """What a replay did: frames applied and rendered, bag time covered, files written."""

    frames_applied: int
    frames_rendered: int
    bag_duration_s: float
    files: tuple[Path, ...]


@dataclass
class _Frame:
    stamp_ns: int
    joints: Any = None
    transforms: Any = None


def _frames(bag: Path) -> Iterator[_Frame]:
    """Yields each recorded physics frame (the /joint_states and /tf messages sharing a stamp)."""
    pending: _Frame | None = None
    for message in iter_messages(bag, [topics.JOINT_STATES, topics.TF]):
        if pending is not None and message.stamp_ns != pending.stamp_ns:
            yield pending
            pending = None
        if pending is None:
            pending = _Frame(message.stamp_ns)
        if message.topic == topics.JOINT_STATES:
            pending.joints = message.msg
        else:
            pending.transforms = message.msg
    if pending is not None:
        yield pending


class _KinematicScene:
    """A twin scene built by ``twin.sim.scene`` that recorded frames are applied to."""

    def __init__(self, gui: bool) -> None:
        config = TwinConfig(gui=gui)
        self.scene = twin_scene.build_scene(config)
        layout = config.layout
        self._fruit_spec = twin_scene.fruit_spec("sphere", float(np.mean(layout.fruit_size_m)),
                                                 layout.fruit_density_kg_m3)
        self._fruit_bodies: dict[str, int] = {}

    def apply(self, frame: _Frame) -> None:
        scene = self.scene
        if frame.joints is not None:
            for name, position in zip(frame.joints.name, frame.joints.position.tolist(), strict=True):
                index = scene.joint_index.get(name)
                if index is not None:
                    pb.resetJointState(scene.robot, index, position, physicsClientId=scene.client)
        if frame.transforms is None:
            return
        seen: set[str] = set()
        for transform in frame.transforms.transforms:
            name = transform.child_frame_id
            body = scene.fixtures.get(name)
            if body is None and name.startswith("fruit_"):
                body = self._fruit_body(name)
            if body is None:
                continue
            seen.add(name)
            t, q = transform.transform.translation, transform.transform.rotation
            pb.resetBasePositionAndOrientation(body, [t.x, t.y, t.z], [q.x, q.y, q.z, q.w],
                                               physicsClientId=scene.client)
        for name, body in self._fruit_bodies.items():
            if name not in seen:
                pb.resetBasePositionAndOrientation(body, _PARKED_M, [0, 0, 0, 1], physicsClientId=scene.client)

    def _fruit_body(self, name: str) -> int:
        body = self._fruit_bodies.get(name)
        if body is None:
            created = twin_scene.spawn_fruit(self.scene, self._fruit_spec, _PARKED_M)
            body = self.scene.fruits[created][0]
            self._fruit_bodies[name] = body
        return body

    def render(self, camera: CameraConfig) -> npt.NDArray[np.uint8]:
        client = self.scene.client
        view = pb.computeViewMatrixFromYawPitchRoll(list(camera.target_m), camera.distance_m, camera.yaw_deg,
                                                    camera.pitch_deg, 0.0, 2, physicsClientId=client)
        projection = pb.computeProjectionMatrixFOV(camera.fov_deg, camera.width_px / camera.height_px, 0.05, 10.0,
                                                   physicsClientId=client)
        _, _, rgba, _, _ = pb.getCameraImage(camera.width_px, camera.height_px, view, projection,
                                             renderer=pb.ER_TINY_RENDERER, physicsClientId=client)
        image = np.asarray(rgba, dtype=np.uint8).reshape(camera.height_px, camera.width_px, 4)
        return image[:, :, :3].copy()

    def close(self) -> None:
        pb.disconnect(physicsClientId=self.scene.client)


def replay_bag(config: ReplayConfig, sleep: Callable[[float], None] = time.sleep) -> ReplaySummary:
    """Plays the bag's physics frames back kinematically; renders frames and a GIF when asked.

    Args:
        config: what to play and how.
        sleep: the pacing sleep (injected so tests need not wait).

    Raises:
        BagError: the bag cannot be read or holds no ``/joint_states`` (not a twin run).
    """
    info = open_bag(config.bag)
    if topics.JOINT_STATES not in info.topics:
        raise BagError(f"{config.bag}: no {topics.JOINT_STATES} to replay (world {info.metadata.world!r}: "
                       "discrete-world bags hold the cognitive topics only)")
    if config.frames_dir is not None:
        config.frames_dir.mkdir(parents=True, exist_ok=True)
    pace = config.gui or not config.renders
    period_ns = int(1e9 / config.fps)
    images: list[Image.Image] = []
    files: list[Path] = []
    applied = rendered = 0
    first_ns: int | None = None
    next_render_ns = 0
    wall_start = time.perf_counter()
    scene = _KinematicScene(config.gui)
    try:
        for frame in _frames(config.bag):
            if first_ns is None:
                first_ns = next_render_ns = frame.stamp_ns
            if pace:
                due_s = (frame.stamp_ns - first_ns) / 1e9 / config.speed
                ahead_s = due_s - (time.perf_counter() - wall_start)
                if ahead_s > 0:
                    sleep(ahead_s)
            scene.apply(frame)
            applied += 1
            if config.renders and frame.stamp_ns >= next_render_ns:
                image = Image.fromarray(scene.render(config.camera))
                if config.frames_dir is not None:
                    path = config.frames_dir / f"frame_{rendered:05d}.png"
                    image.save(path)
                    files.append(path)
                if config.video is not None:
                    images.append(image)
                rendered += 1
                next_render_ns += period_ns * max(1, (frame.stamp_ns - next_render_ns) // period_ns + 1)
    finally:
        scene.close()
    if config.video is not None and images:
        config.video.parent.mkdir(parents=True, exist_ok=True)
        images[0].save(config.video, save_all=True, append_images=images[1:], loop=0,
                       duration=max(20, int(1000 / config.fps / config.speed)))
        files.append(config.video)
    return ReplaySummary(applied, rendered, info.duration_s, tuple(files))
