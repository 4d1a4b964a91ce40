"""Wiring a :class:`~logs.recorder.BagRecorder` to a run: as observer, and to the twin's physics frames and camera."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

from logs.errors import LogsError
from logs.markers import SceneModel
from logs.recorder import BagRecorder, MessageSink, RecorderConfig
from logs.scene_update import robot_scene_update


@runtime_checkable
class FrameSource(Protocol):
    """A world that reports physics frames (``twin.sim.embodied.EmbodiedWorld``, docs/contracts.md)."""

    def add_frame_listener(self, listener: Callable[[Any], None], rate_hz: float) -> None: ...


@runtime_checkable
class CameraSource(Protocol):
    """A world with a head camera (``twin.sim.embodied.EmbodiedWorld``)."""

    def add_camera_listener(self, listener: Callable[[Any], None], rate_hz: float) -> None: ...


@runtime_checkable
class HeadSource(Protocol):
    """A world with a driver: the camera recording aims the head when it is the in-process PyBullet twin's."""

    driver: Any


@runtime_checkable
class TwinSource(Protocol):
    """A world with the twin's configuration (its layout gives the fixtures' models)."""

    twin_config: Any


def twin_scene_model(world: TwinSource) -> SceneModel:
    """Returns the marker model of the twin's scene: its fixtures' and fruits' URDF texts and state colours."""
    from twin.sim.driver import LIGHT_ON_RGBA  # imports pybullet; only twin runs need it
    from twin.sim.scene import ACCEPT_RGBA, REJECT_RGBA, fixture_urdf_texts, fruit_urdf_text
    from twin.world.task import SCALE_INVALID, SCALE_VALID

    def rgba(text: str) -> tuple[float, float, float, float]:
        r, g, b, a = (float(v) for v in text.split())
        return r, g, b, a

    on = LIGHT_ON_RGBA
    return SceneModel(fixture_urdfs=fixture_urdf_texts(world.twin_config.layout), fruit_urdf=fruit_urdf_text,
                      scale_rgba={SCALE_VALID: rgba(ACCEPT_RGBA), SCALE_INVALID: rgba(REJECT_RGBA)},
                      light_on_rgba=(on[0], on[1], on[2], on[3]))


def attach_to_twin(recorder: BagRecorder, world: FrameSource,
                   on_frame: Callable[[Any], None] | None = None, camera: bool = True) -> None:
    """Records ``world``'s frames at ``recorder.config.joint_rate_hz`` on the simulated clock, with the robot's URDF,
    the robot as a SceneUpdate with its meshes embedded, the scene markers and entities and (when
    ``recorder.config.camera_rate_hz`` > 0 and the world has one) the head camera. With the camera recorded, the head
    is first tilted down to the table (:func:`twin.sim.head.aim_head`; frames of that move are recorded too), so the
    images show the scene rather than the sky: the one change a recording makes to the run.

    Args:
        recorder: the recorder.
        world: the twin.
        on_frame: the frame listener to register (default ``recorder.on_frame``; benchmarks pass a timed wrapper).
        camera: register the head camera (benchmarks register their own, timed one).
    """
    from twin.sim.scene import robot_description  # imports pybullet; only twin runs need it

    scene = twin_scene_model(world) if isinstance(world, TwinSource) else None
    urdf = robot_description()
    recorder.use_simulated_clock(urdf, scene, robot_scene_update(urdf, resolve_package_uri))
    world.add_frame_listener(on_frame or recorder.on_frame, recorder.config.joint_rate_hz)
    if camera and recorder.config.camera_rate_hz > 0 and isinstance(world, CameraSource) \
            and isinstance(world, HeadSource):
        from twin.sim.driver import PyBulletDriver
        from twin.sim.head import aim_head

        if isinstance(world.driver, PyBulletDriver):  # the twin in this process; never a served or real body
            aim_head(world.driver)
    if camera and recorder.config.camera_rate_hz > 0 and isinstance(world, CameraSource):
        world.add_camera_listener(recorder.on_image, recorder.config.camera_rate_hz)


def resolve_package_uri(uri: str) -> Path:
    """Returns the file a ``package://example-robot-data/...`` mesh URI of the twin's URDF names on this machine."""
    from twin.sim.robot_model import PACKAGE_PREFIX, example_robot_data_dir

    if not uri.startswith(PACKAGE_PREFIX):
        raise LogsError(f"mesh {uri!r}: not under {PACKAGE_PREFIX} (the only package the twin's URDF uses)")
    return example_robot_data_dir() / uri[len(PACKAGE_PREFIX):]


def recorder_for(path: Path | str | None, world: object, config: RecorderConfig | None = None,
                 sink: MessageSink | None = None) -> BagRecorder:
    """Returns a recorder for a run on ``world`` (a bag at ``path`` unless None, and every message handed to
    ``sink``); a world with physics frames gets them recorded too."""
    recorder = BagRecorder(path, config, sink)
    if isinstance(world, FrameSource):
        attach_to_twin(recorder, world)
    return recorder
