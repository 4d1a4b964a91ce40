"""Kinematic replay of a bag in PyBullet: ``/joint_states`` drive the robot, ``/tf`` places fruits and fixtures.

The scene is built by ``twin.sim.scene`` (never re-described here). Robot links in ``/tf`` are not applied: the joint
positions pose the robot (joints the twin does not have are ignored, so any bag with TIAGo++ ``/joint_states``, for
instance one recorded on the real robot, replays). Fixtures and fruits with a ``world -> name`` transform on ``/tf``
or ``/tf_static`` are teleported there. Fruits take the shape and size of their ``/scene/markers`` marker (a fruit
without one is a sphere of the layout's mean fruit size) and are hidden on DELETE or when absent from a frame's
``/tf``. Playback follows the recorded stamps divided by ``speed``; when frames are rendered headless (``--frames``
/ ``--video`` without ``--gui``), it runs as fast as it can instead.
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
from logs.markers import ADD, CYLINDER, DELETE, FRUIT_NAMESPACE, SPHERE
from logs.messages import WORLD_FRAME
from logs.reader import BagInfo, iter_messages, open_bag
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
    static: list[Any] = field(default_factory=list)
    markers: list[Any] = field(default_factory=list)


def _frames(info: BagInfo) -> Iterator[_Frame]:
    """Yields each recorded physics frame (the /joint_states, /tf, /tf_static and /scene/markers messages sharing
    a stamp)."""
    pending: _Frame | None = None
    for message in iter_messages(info, [topics.JOINT_STATES, topics.TF, topics.TF_STATIC, topics.SCENE_MARKERS]):
        if pending is not None and message.stamp_ns != pending.stamp_ns:
            yield pending
            pending = None
        if pending is None:
            pending = _Frame(message.stamp_ns)
        if message.topic == topics.JOINT_STATES:
            pending.joints = message.msg
        elif message.topic == topics.TF:
            pending.transforms = message.msg
        elif message.topic == topics.TF_STATIC:
            pending.static.append(message.msg)
        else:
            pending.markers.append(message.msg)
    if pending is not None:
        yield pending


class _KinematicScene:
    """A twin scene built by ``twin.sim.scene`` that recorded frames are applied to."""

    def __init__(self, gui: bool) -> None:
        config = TwinConfig(gui=gui)
        self.scene = twin_scene.build_scene(config)
        layout = config.layout
        self._density = layout.fruit_density_kg_m3
        self._fruit_spec = twin_scene.fruit_spec("sphere", float(np.mean(layout.fruit_size_m)), self._density)
        self._specs: dict[str, twin_scene.FruitSpec] = {}
        self._fruit_bodies: dict[str, tuple[int, twin_scene.FruitSpec]] = {}

    def apply(self, frame: _Frame) -> None:
        scene = self.scene
        if frame.joints is not None:
            for name, position in zip(frame.joints.name, frame.joints.position.tolist(), strict=True):
                index = scene.joint_index.get(name)
                if index is not None:
                    pb.resetJointState(scene.robot, index, position, physicsClientId=scene.client)
        for markers in frame.markers:
            self._apply_markers(markers)
        for static in frame.static:
            self._place(static.transforms)
        if frame.transforms is None:
            return
        seen = self._place(frame.transforms.transforms)
        for name, (body, _) in self._fruit_bodies.items():
            if name not in seen:
                pb.resetBasePositionAndOrientation(body, _PARKED_M, [0, 0, 0, 1], physicsClientId=scene.client)

    def _place(self, transforms: Any) -> set[str]:
        seen: set[str] = set()
        for transform in transforms:
            name = transform.child_frame_id
            if transform.header.frame_id != WORLD_FRAME:
                continue
            body = self.scene.fixtures.get(name)
            if body is None and name.startswith("fruit_"):
                body = self._fruit_body(name)
            if body is None:
                continue
            seen.add(name)
            t, q = transform.transform.translation, transform.transform.rotation
            pb.resetBasePositionAndOrientation(body, [t.x, t.y, t.z], [q.x, q.y, q.z, q.w],
                                               physicsClientId=self.scene.client)
        return seen

    def _apply_markers(self, array: Any) -> None:
        for marker in array.markers:
            if marker.ns != FRUIT_NAMESPACE:
                continue
            name = marker.header.frame_id
            if marker.action == DELETE and name in self._fruit_bodies:
                pb.resetBasePositionAndOrientation(self._fruit_bodies[name][0], _PARKED_M, [0, 0, 0, 1],
                                                   physicsClientId=self.scene.client)
            elif marker.action == ADD and marker.type in (SPHERE, CYLINDER):
                shape: twin_scene.FruitShape = "sphere" if marker.type == SPHERE else "cylinder"
                self._specs[name] = twin_scene.fruit_spec(shape, float(marker.scale.x), self._density)

    def _fruit_body(self, name: str) -> int:
        spec = self._specs.get(name, self._fruit_spec)
        known = self._fruit_bodies.get(name)
        if known is not None and known[1] == spec:
            return known[0]
        if known is not None:
            pb.removeBody(known[0], physicsClientId=self.scene.client)
        created = twin_scene.spawn_fruit(self.scene, spec, _PARKED_M)
        body = self.scene.fruits.pop(created)[0]
        self._fruit_bodies[name] = (body, spec)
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


def replay_bag(config: ReplayConfig, sleep: Callable[[float], None] = time.sleep,
               clock: Callable[[], float] = time.perf_counter) -> ReplaySummary:
    """Plays the bag's physics frames back kinematically; renders frames and a GIF when asked.

    Args:
        config: what to play and how.
        sleep: the pacing sleep (injected so tests need not wait).
        clock: the wall clock of the pacing, in seconds (injected so tests do not depend on the machine's load).

    Raises:
        BagError: the bag cannot be read or holds no ``/joint_states`` (not a twin run).
    """
    info = open_bag(config.bag, foreign=True)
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
    wall_start = clock()
    scene = _KinematicScene(config.gui)
    try:
        for frame in _frames(info):
            if first_ns is None:  # pacing starts at the first frame, after the scene is built
                first_ns = next_render_ns = frame.stamp_ns
                wall_start = clock()
            if pace:
                due_s = (frame.stamp_ns - first_ns) / 1e9 / config.speed
                ahead_s = due_s - (clock() - wall_start)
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
