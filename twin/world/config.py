"""Typed configuration of the fruit-shop task and the discrete-event world.

Every constant of the paper-era reference simulator (``reference-world.md`` sections 1-5) is a named field here,
with the reference value as its default. Validation happens in ``__post_init__``: a value of the wrong type or
outside its allowed range raises :class:`ConfigError` naming the field, the value and what is allowed.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Final

from twin.errors import ConfigError, check_flag, check_int, check_number, check_pair
from twin.world.twin_layout import TwinLayout

#: The discrete world's geometries: the paper-era reference's (default) or the twin's reachable layout.
LAYOUT_NAMES: Final[tuple[str, ...]] = ("reference", "twin")
#: ``layout_name`` values: a layout, or "" for the world's native one (the discrete world's is ``reference``).
LAYOUT_CHOICES: Final[tuple[str, ...]] = ("", *LAYOUT_NAMES)


@dataclass(frozen=True)
class PerceptBounds:
    """Normalisation bounds of the 10-D percept (paper section IV-A; ``design.md`` contracts).

    Attributes:
        distance_min_m: distance mapped to 0.
        distance_max_m: distance mapped to 1 (also the no-fruit sentinel distance).
        angle_min_rad: angle mapped to 0 (SIM convention: negative = robot's left).
        angle_max_rad: angle mapped to 1 (also the no-fruit sentinel angle).
        size_min_m: fruit size mapped to 0.
        size_max_m: fruit size mapped to 1 (also the no-fruit sentinel size).
        scale_state_valid: normalised scale state of a valid fruit.
        scale_state_invalid: normalised scale state of an invalid fruit (0.98 in the code, 1.0 in the paper).
    """

    distance_min_m: float = 0.2
    distance_max_m: float = 1.9
    angle_min_rad: float = -1.4
    angle_max_rad: float = 1.4
    size_min_m: float = 0.03
    size_max_m: float = 0.10
    scale_state_valid: float = 0.5
    scale_state_invalid: float = 0.98

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            check_number(f"percept.{f.name}", getattr(self, f.name))
        for low, high in (("distance_min_m", "distance_max_m"), ("angle_min_rad", "angle_max_rad"),
                          ("size_min_m", "size_max_m")):
            if getattr(self, low) >= getattr(self, high):
                raise ConfigError(f"percept.{low}={getattr(self, low)!r} must be below percept.{high}="
                                  f"{getattr(self, high)!r}")
        for name in ("scale_state_valid", "scale_state_invalid"):
            check_number(f"percept.{name}", getattr(self, name), 0.0, 1.0)


@dataclass(frozen=True)
class StageConfig:
    """Curriculum thresholds on the global iteration count (paper-era: 500 / 2500 / 3000).

    Stage k covers iterations (previous threshold, threshold]; the comparison is strict ``>`` as in the SIM.

    Attributes:
        explore_scale_off_until: last iteration of stage 1 (explore, scale off, D_place satisfied).
        place_until: last iteration of stage 2 (D_place rewarded when a fruit lies on a centre spot).
        explore_scale_on_until: last iteration of stage 3 (explore, scale on); stage 4 (classify) follows.
    """

    explore_scale_off_until: int = 500
    place_until: int = 2500
    explore_scale_on_until: int = 3000

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            check_int(f"stages.{f.name}", getattr(self, f.name), 0)
        if not self.explore_scale_off_until <= self.place_until <= self.explore_scale_on_until:
            raise ConfigError(
                f"stages: thresholds must be non-decreasing, got {self.explore_scale_off_until}, "
                f"{self.place_until}, {self.explore_scale_on_until}")


@dataclass(frozen=True)
class LayoutConfig:
    """Geometry of the discrete-event fruit shop (SIM frame: x lateral, y forward; angle = atan(x / y)).

    Attributes:
        collection_x_m: lateral range of the collection area (fruits are drawn uniformly on the rectangle).
        collection_y_m: forward range of the collection area.
        weighing_x_m: lateral range of the weighing area (scale position).
        weighing_y_m: forward range of the weighing area.
        basket_distance_m: distance of both baskets.
        accept_basket_angle_rad: angle of the "accepted" basket (-65 deg, the SIM's left side).
        reject_basket_angle_rad: angle of the "rejected" basket (+65 deg, the SIM's right side).
        centre_distance_m: distance of the two table-centre spots.
        centre_angle_rad: absolute angle of the centre spots (2.5 deg, the code's value; its docstring says 5).
        fruit_size_m: range of a fruit's maximum dimension.
        gripper_limit_m: largest fruit that change_hands can pass between hands (inclusive test).
    """

    collection_x_m: tuple[float, float] = (-0.6, 0.6)
    collection_y_m: tuple[float, float] = (0.9, 1.1)
    weighing_x_m: tuple[float, float] = (-0.5, 0.5)
    weighing_y_m: tuple[float, float] = (0.5, 0.7)
    basket_distance_m: float = 0.8
    accept_basket_angle_rad: float = -65.0 * math.pi / 180.0
    reject_basket_angle_rad: float = 65.0 * math.pi / 180.0
    centre_distance_m: float = 0.8
    centre_angle_rad: float = 5.0 * math.pi / 360.0
    fruit_size_m: tuple[float, float] = (0.03, 0.10)
    gripper_limit_m: float = 0.085

    def __post_init__(self) -> None:
        for name in ("collection_x_m", "collection_y_m", "weighing_x_m", "weighing_y_m", "fruit_size_m"):
            check_pair(f"layout.{name}", getattr(self, name))
        for name in ("collection_y_m", "weighing_y_m"):
            if getattr(self, name)[0] <= 0.0:
                raise ConfigError(f"layout.{name}={getattr(self, name)!r}: forward range must be > 0")
        check_number("layout.basket_distance_m", self.basket_distance_m, 0.0)
        check_number("layout.centre_distance_m", self.centre_distance_m, 0.0)
        check_number("layout.accept_basket_angle_rad", self.accept_basket_angle_rad, -math.pi, math.pi)
        check_number("layout.reject_basket_angle_rad", self.reject_basket_angle_rad, -math.pi, math.pi)
        check_number("layout.centre_angle_rad", self.centre_angle_rad, 0.0, math.pi / 2)
        check_number("layout.gripper_limit_m", self.gripper_limit_m, 0.0)


@dataclass(frozen=True)
class ResetConfig:
    """Reset randomisation of the SIM (``reference-world.md`` section 1, "Reset").

    Attributes:
        max_initial_fruits: fruits drawn at reset are ``integers(0, max_initial_fruits + 1)``.
        extra_fruit_probability: chance of the extra fruit (on a basket, the scale or a centre spot).
        start_holding_probability: chance that the robot starts holding the closest fruit.
        button_on_probability: chance that the button light starts on.
        ask_nicely_max_fruits: ask_nicely adds ``integers(1, ask_nicely_max_fruits + 1)`` fruits.
        valid_fruit_probability: chance that the scale reads "valid" on a test.
    """

    max_initial_fruits: int = 3
    extra_fruit_probability: float = 0.5
    start_holding_probability: float = 0.5
    button_on_probability: float = 0.5
    ask_nicely_max_fruits: int = 3
    valid_fruit_probability: float = 0.5

    def __post_init__(self) -> None:
        check_int("reset.max_initial_fruits", self.max_initial_fruits, 0)
        check_int("reset.ask_nicely_max_fruits", self.ask_nicely_max_fruits, 1)
        for name in ("extra_fruit_probability", "start_holding_probability", "button_on_probability",
                     "valid_fruit_probability"):
            check_number(f"reset.{name}", getattr(self, name), 0.0, 1.0)


@dataclass(frozen=True)
class WorldConfig:
    """All constants of the fruit-shop task rules and the discrete-event world.

    Attributes:
        percept: normalisation bounds.
        stages: curriculum thresholds.
        layout: the reference geometry (used by the discrete world when ``layout_name`` is ``reference``).
        reset: reset and policy randomisation.
        layout_name: which geometry the discrete world uses, ``reference`` (the paper's) or ``twin``
            (``twin_layout``, with the twin's reset sampling, so its percepts match the PyBullet twin's); ""
            (default) is the world's native layout: ``reference`` for the discrete world, ``twin`` for the twin.
        twin_layout: the twin's layout (the PyBullet twin always uses it).
        redraw_scale_state_each_test: paper-era behaviour (True) draws a new verdict at every test; HEAD keeps
            the verdict until a correct classification.
        position_tolerance: tolerance used for "exactly on a centre spot" comparisons of stored coordinates.
    """

    percept: PerceptBounds = field(default_factory=PerceptBounds)
    stages: StageConfig = field(default_factory=StageConfig)
    layout: LayoutConfig = field(default_factory=LayoutConfig)
    reset: ResetConfig = field(default_factory=ResetConfig)
    layout_name: str = ""
    twin_layout: TwinLayout = field(default_factory=TwinLayout)
    redraw_scale_state_each_test: bool = True
    position_tolerance: float = 1e-9

    def __post_init__(self) -> None:
        for name, kind in (("percept", PerceptBounds), ("stages", StageConfig), ("layout", LayoutConfig),
                           ("reset", ResetConfig), ("twin_layout", TwinLayout)):
            if not isinstance(getattr(self, name), kind):
                raise ConfigError(f"world.{name}={getattr(self, name)!r}: expected {kind.__name__}")
        if self.layout_name not in LAYOUT_CHOICES:
            raise ConfigError(f"world.layout_name={self.layout_name!r}: allowed: {', '.join(LAYOUT_NAMES)} "
                              "(or \"\" for the world's own)")
        check_flag("world.redraw_scale_state_each_test", self.redraw_scale_state_each_test)
        check_number("world.position_tolerance", self.position_tolerance, 0.0)

    @staticmethod
    def from_dict(data: dict[str, Any]) -> WorldConfig:
        """Builds a config from a nested dict (e.g. a TOML table), rejecting unknown keys by name."""
        sections: dict[str, type] = {"percept": PerceptBounds, "stages": StageConfig, "layout": LayoutConfig,
                                     "reset": ResetConfig, "twin_layout": TwinLayout}
        kwargs: dict[str, Any] = {}
        allowed = {f.name for f in dataclasses.fields(WorldConfig)}
        for key, value in data.items():
            if key not in allowed:
                raise ConfigError(f"world.{key}: unknown field; allowed: {sorted(allowed)}")
            if key in sections:
                kind = sections[key]
                if not isinstance(value, dict):
                    raise ConfigError(f"world.{key}={value!r}: expected a table")
                names = {f.name for f in dataclasses.fields(kind)}
                for sub in value:
                    if sub not in names:
                        raise ConfigError(f"world.{key}.{sub}: unknown field; allowed: {sorted(names)}")
                converted = {k: tuple(v) if isinstance(v, list) else v for k, v in value.items()}
                kwargs[key] = kind(**converted)
            else:
                kwargs[key] = value
        return WorldConfig(**kwargs)

    def to_dict(self) -> dict[str, Any]:
        """Returns the config as a nested dict of plain values (TOML/JSON friendly)."""
        return dataclasses.asdict(self)
