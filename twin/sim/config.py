"""Typed configuration of the PyBullet twin: its reachable layout, physics and motion settings.

World frame: REP-103 (x forward, y left, z up), robot base at the origin facing +x. The percept's SIM angle
convention (positive = robot's right) is applied only in :mod:`twin.world.frames`. Defaults follow the measured reach
envelope of ``sim-stack.md`` section 2 (objects at r 0.40-0.75 m on an arm's own side, centre objects near the
robot, baskets at |angle| 0.8-1.2 rad).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from skills.config import MotionConfig
from skills.driver import ATTACH_TOLERANCE_M, AccelerationDefaults
from twin.errors import ConfigError, check_flag, check_number, check_pair


@dataclass(frozen=True)
class TwinLayout:
    """Where things are on the twin's table (metres and radians, REP-103 world frame).

    Attributes:
        table_front_x_m: x of the table's front edge (gap to the robot base).
        table_depth_m: table size along x.
        table_width_m: table size along y.
        table_height_m: height of the table top.
        centre_distance_m: planar distance of the two table-centre spots.
        centre_angle_rad: absolute bearing of the centre spots (wider than the SIM's 2.5 deg so two fruits fit).
        centre_tolerance_m: a fruit within this planar distance of a spot lies "on the centre spot".
        scale_x_m: forward range of the scale centre.
        scale_lateral_m: range of the scale's |y|; its side (left/right) is drawn with p = 0.5.
        scale_size_m: side of the square scale plate.
        collection_distance_m: planar distance range of the collection area (farther than scale, centre, baskets).
        collection_angle_rad: |bearing| range of the collection area; the side is drawn with p = 0.5.
        fruit_clearance_m: minimum free gap between a new fruit and other fruits or the scale.
        basket_x_m: x of both baskets (beside the table's front corners, on pedestals).
        basket_lateral_m: |y| of the baskets: accept on the robot's left (+y), reject on its right (-y).
        button_xy_m: planar position of the button (straight ahead, reachable by both arms).
        fruit_size_m: range of a fruit's largest dimension.
        fruit_density_kg_m3: fruit density (mass = density x volume).
        sphere_probability: chance that a new fruit is a sphere (else an upright cylinder).
    """

    table_front_x_m: float = 0.35
    table_depth_m: float = 0.8
    table_width_m: float = 1.6
    table_height_m: float = 0.75
    centre_distance_m: float = 0.42
    centre_angle_rad: float = 0.16
    centre_tolerance_m: float = 0.04
    scale_x_m: tuple[float, float] = (0.46, 0.52)
    scale_lateral_m: tuple[float, float] = (0.22, 0.30)
    scale_size_m: float = 0.18
    collection_distance_m: tuple[float, float] = (0.62, 0.70)
    collection_angle_rad: tuple[float, float] = (0.45, 0.85)
    fruit_clearance_m: float = 0.015
    basket_x_m: float = 0.22
    basket_lateral_m: float = 0.56
    button_xy_m: tuple[float, float] = (0.53, 0.0)
    fruit_size_m: tuple[float, float] = (0.03, 0.10)
    fruit_density_kg_m3: float = 600.0
    sphere_probability: float = 0.5

    def __post_init__(self) -> None:
        for name in ("table_front_x_m", "table_depth_m", "table_width_m", "table_height_m", "centre_distance_m",
                     "centre_angle_rad", "centre_tolerance_m", "scale_size_m", "fruit_clearance_m", "basket_x_m",
                     "basket_lateral_m", "fruit_density_kg_m3"):
            check_number(f"twin.layout.{name}", getattr(self, name), 0, low_open=True)
        check_pair("twin.layout.scale_x_m", self.scale_x_m, 0.0, 2.0)
        check_pair("twin.layout.scale_lateral_m", self.scale_lateral_m, 0.0, 1.0)
        check_pair("twin.layout.collection_distance_m", self.collection_distance_m, 0.2, 1.9)
        check_pair("twin.layout.collection_angle_rad", self.collection_angle_rad, 0.0, 1.4)
        check_pair("twin.layout.fruit_size_m", self.fruit_size_m, 0.01, 0.2)
        if not (isinstance(self.button_xy_m, tuple) and len(self.button_xy_m) == 2):
            raise ConfigError(f"twin.layout.button_xy_m={self.button_xy_m!r}: expected an (x, y) pair")
        check_number("twin.layout.sphere_probability", self.sphere_probability, 0.0, 1.0)


@dataclass(frozen=True)
class TwinConfig:
    """Everything the twin needs beyond the shared :class:`twin.world.config.WorldConfig`.

    Attributes:
        layout: reachable layout of the scene.
        motion: arm motion settings.
        time_step_s: physics step (240 Hz as measured).
        gui: open a PyBullet window (needs a display) instead of headless DIRECT.
        cache_dir: where the prepared robot URDF and generated fruit URDFs go; None means the env var
            ``EMDB_TWIN_CACHE`` or ``~/.cache/emdb-twin``.
        ik_solver: the IK solver tried first, ``"dls"`` (damped least squares) or ``"pink"`` (pin-pink QP); the
            other one is the fallback. DLS first measured best inside skills (docs/benchmarks.md).
        echo_speech: print what the robot says (ask_nicely's request).
        scale_settle_s: time the scale needs to read a steady mass.
        scale_active_kg: the scale is active while its load cell reads at least this mass.
        control_rate_hz: rate at which the driver updates motor targets while it executes a trajectory.
        monitor_rate_hz: rate of the driver's contact, stop and goal checks and of its device polling.
        attach_tolerance_m: largest distance of a fruit from a hand's power-grasp position for an attach.
        contact_force_n: a robot contact with a non-allowed body pushing harder than this stops a trajectory.
        acceleration: acceleration limits the driver reports (the TIAGo++ URDF has none).
    """

    layout: TwinLayout = field(default_factory=TwinLayout)
    motion: MotionConfig = field(default_factory=MotionConfig)
    time_step_s: float = 1.0 / 240.0
    gui: bool = False
    cache_dir: Path | None = None
    ik_solver: str = "dls"
    echo_speech: bool = True
    scale_settle_s: float = 0.4
    scale_active_kg: float = 0.003
    control_rate_hz: float = 240.0
    monitor_rate_hz: float = 60.0
    attach_tolerance_m: float = ATTACH_TOLERANCE_M
    contact_force_n: float = 1.0
    acceleration: AccelerationDefaults = field(default_factory=AccelerationDefaults)

    def __post_init__(self) -> None:
        if not isinstance(self.layout, TwinLayout):
            raise ConfigError(f"twin.layout={self.layout!r}: expected TwinLayout")
        if not isinstance(self.motion, MotionConfig):
            raise ConfigError(f"twin.motion={self.motion!r}: expected MotionConfig")
        check_number("twin.time_step_s", self.time_step_s, 0, low_open=True)
        check_number("twin.scale_settle_s", self.scale_settle_s, 0, low_open=True)
        for name in ("scale_active_kg", "control_rate_hz", "monitor_rate_hz", "attach_tolerance_m",
                     "contact_force_n"):
            check_number(f"twin.{name}", getattr(self, name), 0, low_open=True)
        if not isinstance(self.acceleration, AccelerationDefaults):
            raise ConfigError(f"twin.acceleration={self.acceleration!r}: expected AccelerationDefaults")
        if self.ik_solver not in ("dls", "pink"):
            raise ConfigError(f"twin.ik_solver={self.ik_solver!r}: allowed 'dls', 'pink'")
        for name in ("gui", "echo_speech"):
            check_flag(f"twin.{name}", getattr(self, name))
