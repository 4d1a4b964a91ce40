"""The twin's table layout: where the collection area, scale, centre spots and baskets sit for TIAGo++.

World frame: REP-103 (x forward, y left, z up), robot base at the origin facing +x. The percept's SIM angle
convention (positive = robot's right) is applied only in :mod:`twin.world.frames`. Defaults follow the measured reach
envelope of ``sim-stack.md`` section 2 (objects at r 0.40-0.75 m on an arm's own side, centre objects near the
robot, baskets at |angle| 0.8-1.2 rad). Both the PyBullet twin and the discrete world with ``layout_name = "twin"``
use this description, and both draw from it with :mod:`twin.world.arrangement`.
"""

from __future__ import annotations

from dataclasses import dataclass

from twin.errors import ConfigError, check_number, check_pair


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
