"""Headless PNG snapshots of the twin's scene (PyBullet's software TinyRenderer) so a person can look at it."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Final

import numpy as np

from twin.errors import ConfigError, check_int
from twin.sim.bullet import pb
from twin.sim.camera import HeadCamera, HeadCameraConfig
from twin.sim.config import TwinConfig
from twin.sim.embodied import EmbodiedWorld
from twin.sim.robot_model import prepared_robot_urdf
from twin.world.config import WorldConfig
from twin.world.policies import check_policy
from twin.world.task import Stage, iteration_for_stage

#: The robot's head camera as a snapshot view (``--views head``).
HEAD_VIEW: Final[str] = "head"
#: Camera views: name -> (target xyz, distance m, yaw deg, pitch deg).
VIEWS: Final[dict[str, tuple[tuple[float, float, float], float, float, float]]] = {
    "front": ((0.4, 0.0, 0.8), 2.0, 90.0, -30.0),
    "top": ((0.45, 0.0, 0.75), 1.7, 90.0, -89.0),
    "side": ((0.35, 0.0, 0.85), 1.9, 20.0, -25.0),
}


@dataclass(frozen=True)
class SnapshotConfig:
    """Settings of ``emdb snapshot``.

    Attributes:
        out: folder for the PNG files (created).
        seed: seed of the reset layout; None: the first seed from 0 on whose layout has fruit on the table.
        policies: policies to execute after the reset, before rendering (e.g. ``pick_fruit``).
        width: image width in pixels.
        height: image height in pixels.
        views: which of :data:`VIEWS` to render.
        gui: also open the PyBullet window (needs a display).
    """

    out: Path
    seed: int | None = None
    policies: tuple[str, ...] = ()
    width: int = 800
    height: int = 600
    views: tuple[str, ...] = ("front", "top", "side")
    gui: bool = False
    twin: TwinConfig = field(default_factory=lambda: TwinConfig(echo_speech=False))

    def __post_init__(self) -> None:
        for name in self.views:
            if name not in VIEWS and name != HEAD_VIEW:
                raise ConfigError(f"views: unknown view {name!r}; allowed: {', '.join([*VIEWS, HEAD_VIEW])}")
        for policy in self.policies:
            check_policy(policy)
        for name in ("width", "height"):
            check_int(name, getattr(self, name), 16, 4096)


def render_view(world: EmbodiedWorld, view: str, width: int, height: int) -> np.ndarray:
    """Renders ``view`` of the world's scene with TinyRenderer; returns an (height, width, 3) uint8 image.

    ``head`` is the robot's head camera (:mod:`twin.sim.camera`, the image a twin bag records).
    """
    if view == HEAD_VIEW:
        urdf = prepared_robot_urdf(world.twin_config.cache_dir).read_text(encoding="utf-8")
        camera = HeadCameraConfig(width_px=width, height_px=height)
        return HeadCamera(world.scene, urdf, camera).render_rgb()
    target, distance, yaw, pitch = VIEWS[view]
    client = world.scene.client
    view_matrix = pb.computeViewMatrixFromYawPitchRoll(target, distance, yaw, pitch, 0.0, 2, physicsClientId=client)
    projection = pb.computeProjectionMatrixFOV(50.0, width / height, 0.05, 10.0, physicsClientId=client)
    _, _, rgba, _, _ = pb.getCameraImage(width, height, view_matrix, projection, renderer=pb.ER_TINY_RENDERER,
                                         physicsClientId=client)
    return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]


#: Seeds tried for a layout with fruit when no seed is given.
FRUIT_SEED_SEARCH: int = 50


@dataclass(frozen=True)
class Snapshot:
    """What ``emdb snapshot`` did.

    Attributes:
        seed: the layout's seed.
        files: the written PNG files, ``<out>/<view>.png``.
        outcomes: per executed policy, (policy, success, reason).
    """

    seed: int
    files: list[Path]
    outcomes: list[tuple[str, bool, str]]


def take_snapshots(config: SnapshotConfig) -> Snapshot:
    """Resets the twin (classify stage), runs ``config.policies``, writes one PNG per view.

    Without ``config.seed`` the first seed from 0 on whose reset layout has fruit on the table is used. A policy
    that fails is recorded with its reason (the rendering shows the scene as it ended).

    Raises:
        ConfigError: no seed of the search range lays out any fruit.
    """
    import matplotlib.image

    twin = TwinConfig(**{**config.twin.__dict__, "gui": config.gui})
    seeds = [config.seed] if config.seed is not None else list(range(FRUIT_SEED_SEARCH))
    world = EmbodiedWorld(WorldConfig(), np.random.default_rng(seeds[0]), twin)
    try:
        world.set_iteration(iteration_for_stage(Stage.CLASSIFY, world.config))
        for seed in seeds:
            world.reset(seed)
            if config.seed is not None or world.fruit_names():
                break
        else:
            raise ConfigError(f"no seed in 0..{FRUIT_SEED_SEARCH - 1} lays out fruit; pass --seed")
        outcomes = []
        for policy in config.policies:
            observation = world.execute(policy)
            outcomes.append((policy, bool(observation.info["success"]), str(observation.info["reason"])))
        config.out.mkdir(parents=True, exist_ok=True)
        written = []
        for view in config.views:
            path = config.out / f"{view}.png"
            matplotlib.image.imsave(path, render_view(world, view, config.width, config.height))
            written.append(path)
        return Snapshot(seed, written, outcomes)
    finally:
        world.close()
