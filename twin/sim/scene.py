"""Builds the fruit-shop scene in a PyBullet client: the prepared TIAGo++, table, scale, baskets, button, fruits.

Only body creation and placement live here; what the robot does with the bodies is ``twin/pybullet_driver.py``.
"""

from __future__ import annotations

import hashlib
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Final, Literal

import numpy as np
import numpy.typing as npt

from twin.errors import ConfigError
from twin.sim.bullet import c_stdout_silenced, pb
from twin.sim.config import TwinConfig, TwinLayout
from twin.sim.robot_model import (
    cache_dir,
    example_robot_data_dir,
    portable_urdf_text,
    prepared_robot_urdf,
    write_atomically,
)
from urdf import render_urdf

FruitShape = Literal["sphere", "cylinder"]
CYLINDER_LENGTH_RATIO: Final[float] = 0.8
SCALE_PLATE_HEIGHT_M: Final[float] = 0.03
BASKET_FLOOR_ABOVE_TABLE_M: Final[float] = 0.0
BASKET_WALL_M: Final[float] = 0.03
BUTTON_CAP_TOP_M: Final[float] = 0.05
ACCEPT_RGBA: Final[str] = "0.2 0.6 0.25 1"
REJECT_RGBA: Final[str] = "0.75 0.2 0.2 1"


@dataclass(frozen=True)
class FruitSpec:
    """A fruit's physical description.

    Attributes:
        shape: sphere or upright cylinder.
        size_m: largest dimension (sphere diameter, cylinder diameter).
        mass_kg: mass.
    """

    shape: FruitShape
    size_m: float
    mass_kg: float

    @property
    def height_m(self) -> float:
        """Vertical extent when resting upright."""
        return self.size_m if self.shape == "sphere" else self.size_m * CYLINDER_LENGTH_RATIO


@dataclass
class Scene:
    """Body ids and fixture geometry of one built scene.

    Attributes:
        client: PyBullet physics client id.
        robot: TIAGo++ body id.
        joint_index: PyBullet joint index of every movable robot joint, by name.
        fixtures: body ids of ``table``, ``scale``, ``basket_accept``, ``basket_reject``, ``button``.
        fixture_xy_m: planar positions of the fixtures.
        fruits: fruit name -> (body id, spec), in creation order.
        layout: the layout the scene was built from.
        cache: folder for generated URDF files.
    """

    client: int
    robot: int
    joint_index: dict[str, int]
    fixtures: dict[str, int]
    fixture_xy_m: dict[str, tuple[float, float]]
    layout: TwinLayout
    cache: Path
    fruits: dict[str, tuple[int, FruitSpec]] = field(default_factory=dict)

    @property
    def table_top_z_m(self) -> float:
        """Height of the table top."""
        return self.layout.table_height_m

    @property
    def scale_top_z_m(self) -> float:
        """Height of the scale's weighing surface."""
        return self.layout.table_height_m + SCALE_PLATE_HEIGHT_M

    @property
    def basket_floor_z_m(self) -> float:
        """Height of the baskets' inner floor."""
        return self.layout.table_height_m + BASKET_FLOOR_ABOVE_TABLE_M

    @property
    def basket_rim_z_m(self) -> float:
        """Height of the baskets' rim."""
        return self.basket_floor_z_m + BASKET_WALL_M

    @property
    def button_top_z_m(self) -> float:
        """Height of the button cap's top at rest."""
        return self.layout.table_height_m + BUTTON_CAP_TOP_M


def _cached_urdf(cache: Path, stem: str, text: str) -> Path:
    digest = hashlib.sha1(text.encode()).hexdigest()[:12]
    path = cache / f"{stem}_{digest}.urdf"
    if not path.is_file():
        write_atomically(path, text)
    return path


def _table_text(layout: TwinLayout) -> str:
    leg_length = layout.table_height_m - 0.04
    return render_urdf("table", depth=layout.table_depth_m, width=layout.table_width_m,
                       top_centre_z=layout.table_height_m - 0.02, leg_x=layout.table_depth_m / 2 - 0.05,
                       leg_y=layout.table_width_m / 2 - 0.05, leg_centre_z=leg_length / 2, leg_length=leg_length)


def _basket_text(layout: TwinLayout, rgba: str) -> str:
    floor_top = layout.table_height_m + BASKET_FLOOR_ABOVE_TABLE_M
    pedestal = floor_top - 0.02
    return render_urdf("basket", pedestal_centre_z=pedestal / 2, pedestal_length=pedestal,
                       floor_centre_z=floor_top - 0.01, wall_centre_z=floor_top + BASKET_WALL_M / 2 - 0.01,
                       wall=BASKET_WALL_M, rgba=rgba)


def _scale_text(layout: TwinLayout) -> str:
    half = layout.scale_size_m / 2
    return render_urdf("scale", size=layout.scale_size_m, half=half - 0.005, lip_z=SCALE_PLATE_HEIGHT_M + 0.006)


def _fruit_text(spec: FruitSpec) -> str:
    radius = spec.size_m / 2
    if spec.shape == "sphere":
        return render_urdf("fruit_sphere", radius=radius, mass=spec.mass_kg, inertia=0.4 * spec.mass_kg * radius ** 2,
                           rgba="0.95 0.55 0.1 1")
    length = spec.height_m
    return render_urdf("fruit_cylinder", radius=radius, length=length, mass=spec.mass_kg,
                       ixx=spec.mass_kg * (3 * radius ** 2 + length ** 2) / 12, izz=0.5 * spec.mass_kg * radius ** 2,
                       rgba="0.55 0.8 0.15 1")


def fruit_spec(shape: FruitShape, size_m: float, density_kg_m3: float) -> FruitSpec:
    """Returns the spec of a fruit of ``shape`` and ``size_m`` whose mass follows from ``density_kg_m3``."""
    radius = size_m / 2
    volume = (4.0 / 3.0 * math.pi * radius ** 3 if shape == "sphere"
              else math.pi * radius ** 2 * size_m * CYLINDER_LENGTH_RATIO)
    return FruitSpec(shape, size_m, density_kg_m3 * volume)


def load_robot(client: int, urdf_path: Path) -> tuple[int, dict[str, int]]:
    """Loads the prepared robot with merged fixed links; returns its body id and joint indices by name."""
    with c_stdout_silenced():
        robot = pb.loadURDF(str(urdf_path), [0, 0, 0], [0, 0, 0, 1], useFixedBase=True,
                            flags=pb.URDF_MERGE_FIXED_LINKS, physicsClientId=client)
    joints = {pb.getJointInfo(robot, i, physicsClientId=client)[1].decode(): i
              for i in range(pb.getNumJoints(robot, physicsClientId=client))}
    return robot, joints


def build_scene(config: TwinConfig) -> Scene:
    """Connects a PyBullet client (DIRECT, or GUI when ``config.gui``) and builds the fixed scene without fruit."""
    layout = config.layout
    if config.gui and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise ConfigError("twin.gui=true needs a display, but neither DISPLAY nor WAYLAND_DISPLAY is set; "
                          "run headless or use `emdb snapshot` to look at the scene")
    with c_stdout_silenced():
        client = pb.connect(pb.GUI if config.gui else pb.DIRECT)
    pb.setGravity(0, 0, -9.81, physicsClientId=client)
    pb.setTimeStep(config.time_step_s, physicsClientId=client)
    pb.setAdditionalSearchPath(str(example_robot_data_dir().parent), physicsClientId=client)
    cache = cache_dir(config.cache_dir)
    robot, joints = load_robot(client, prepared_robot_urdf(config.cache_dir))
    table_x = layout.table_front_x_m + layout.table_depth_m / 2
    fixed = {"useFixedBase": True, "physicsClientId": client}
    xy = {"table": (table_x, 0.0), "basket_accept": (layout.basket_x_m, layout.basket_lateral_m),
          "basket_reject": (layout.basket_x_m, -layout.basket_lateral_m), "button": layout.button_xy_m,
          "scale": (float(np.mean(layout.scale_x_m)), float(np.mean(layout.scale_lateral_m)))}
    table = pb.loadURDF(str(_cached_urdf(cache, "table", _table_text(layout))), [table_x, 0, 0], **fixed)
    scale = pb.loadURDF(str(_cached_urdf(cache, "scale", _scale_text(layout))),
                        [*xy["scale"], layout.table_height_m], **fixed)
    accept = pb.loadURDF(str(_cached_urdf(cache, "basket", _basket_text(layout, ACCEPT_RGBA))),
                         [*xy["basket_accept"], 0], **fixed)
    reject = pb.loadURDF(str(_cached_urdf(cache, "basket", _basket_text(layout, REJECT_RGBA))),
                         [*xy["basket_reject"], 0], **fixed)
    button = pb.loadURDF(str(_cached_urdf(cache, "button", render_urdf("button"))),
                         [*xy["button"], layout.table_height_m], **fixed)
    fixtures = {"table": table, "scale": scale, "basket_accept": accept, "basket_reject": reject, "button": button}
    return Scene(client, robot, joints, fixtures, xy, layout, cache)


def move_scale(scene: Scene, x_m: float, y_m: float) -> None:
    """Moves the scale (a fixed body) to planar position (x, y)."""
    pb.resetBasePositionAndOrientation(scene.fixtures["scale"], [x_m, y_m, scene.layout.table_height_m],
                                       [0, 0, 0, 1], physicsClientId=scene.client)
    scene.fixture_xy_m["scale"] = (x_m, y_m)


def spawn_fruit(scene: Scene, spec: FruitSpec, position_m: npt.ArrayLike) -> str:
    """Creates a fruit body at ``position_m`` (its centre) and returns its name ``fruit_<i>``."""
    path = _cached_urdf(scene.cache, "fruit", _fruit_text(spec))
    body = pb.loadURDF(str(path), list(np.asarray(position_m, dtype=float)), [0, 0, 0, 1],
                       physicsClientId=scene.client)
    name = f"fruit_{len(scene.fruits)}"
    scene.fruits[name] = (body, spec)
    return name


def remove_fruits(scene: Scene) -> None:
    """Removes every fruit body."""
    for body, _ in scene.fruits.values():
        pb.removeBody(body, physicsClientId=scene.client)
    scene.fruits.clear()


def place_fruit(scene: Scene, name: str, position_m: npt.ArrayLike,
                orientation_xyzw: npt.ArrayLike = (0.0, 0.0, 0.0, 1.0)) -> None:
    """Teleports fruit ``name`` to ``position_m`` (upright unless ``orientation_xyzw`` says otherwise), at rest."""
    body = scene.fruits[name][0]
    pb.resetBasePositionAndOrientation(body, list(np.asarray(position_m, dtype=float)),
                                       list(np.asarray(orientation_xyzw, dtype=float)), physicsClientId=scene.client)
    pb.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0], physicsClientId=scene.client)


@dataclass(frozen=True)
class SceneFrame:
    """One physics frame for loggers (docs/contracts.md): joints and every pose in frame ``world``.

    Attributes:
        time_s: simulated time.
        joint_names: movable robot joints.
        joint_positions: their positions.
        poses: (position, quaternion xyzw) of robot links, fruits (``fruit_<i>``), ``table``, ``scale``,
            ``basket_accept``, ``basket_reject`` and ``button``.
        joint_velocities: joint velocities (rad/s, m/s), same order as ``joint_names`` (empty when not read).
        joint_efforts: motor torques / forces PyBullet applied in the last step (N m, N; empty when not read).
        fruits: fruit name -> (body id, spec) of the fruits present (a copy of ``Scene.fruits``).
        button_light: whether the button's light is on.
        scale_state: the scale's verdict (``twin.world.task`` SCALE_UNTESTED / SCALE_VALID / SCALE_INVALID).
    """

    time_s: float
    joint_names: tuple[str, ...]
    joint_positions: npt.NDArray[np.float64]
    poses: dict[str, tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]]
    joint_velocities: npt.NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    joint_efforts: npt.NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    fruits: dict[str, tuple[int, FruitSpec]] = field(default_factory=dict)
    button_light: bool = False
    scale_state: int = 0


def capture_frame(scene: Scene, time_s: float, button_light: bool = False, scale_state: int = 0) -> SceneFrame:
    """Reads joint states and the poses of robot links (URDF frames), fruits and fixtures.

    ``button_light`` and ``scale_state`` are copied into the frame (the driver and the task know them).
    """
    client, robot = scene.client, scene.robot
    names = tuple(scene.joint_index)
    indices = [scene.joint_index[n] for n in names]
    states = pb.getJointStates(robot, indices, physicsClientId=client)
    joints = np.array([s[0] for s in states])
    poses: dict[str, tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]] = {}
    base_p, base_q = pb.getBasePositionAndOrientation(robot, physicsClientId=client)
    poses["base_footprint"] = (np.array(base_p), np.array(base_q))
    for name, state in zip(names, pb.getLinkStates(robot, indices, computeForwardKinematics=True,
                                                    physicsClientId=client), strict=True):
        poses[name.replace("_joint", "_link")] = (np.array(state[4]), np.array(state[5]))
    for name, (body, _) in scene.fruits.items():
        p, q = pb.getBasePositionAndOrientation(body, physicsClientId=client)
        poses[name] = (np.array(p), np.array(q))
    for name in ("table", "scale", "basket_accept", "basket_reject", "button"):
        p, q = pb.getBasePositionAndOrientation(scene.fixtures[name], physicsClientId=client)
        poses[name] = (np.array(p), np.array(q))
    return SceneFrame(time_s, names, joints, poses, joint_velocities=np.array([s[1] for s in states]),
                      joint_efforts=np.array([s[3] for s in states]), fruits=dict(scene.fruits),
                      button_light=bool(button_light), scale_state=int(scale_state))


def robot_description(cache_override: Path | None = None) -> str:
    """Returns the URDF text of the prepared robot for the ``/robot_description`` topic (``package://`` meshes)."""
    return portable_urdf_text(prepared_robot_urdf(cache_override).read_text(encoding="utf-8"))


def fixture_urdf_texts(layout: TwinLayout) -> dict[str, str]:
    """Returns the URDF text each fixture body is built from, by fixture name (for scene markers)."""
    return {"table": _table_text(layout), "scale": _scale_text(layout),
            "basket_accept": _basket_text(layout, ACCEPT_RGBA), "basket_reject": _basket_text(layout, REJECT_RGBA),
            "button": render_urdf("button")}


def fruit_urdf_text(spec: FruitSpec) -> str:
    """Returns the URDF text a fruit body of ``spec`` is built from (for scene markers)."""
    return _fruit_text(spec)
