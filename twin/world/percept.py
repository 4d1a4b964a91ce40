"""The 10-D normalised percept shared by every world (``design.md`` contracts).

A world describes what its perception sees as a :class:`SceneView` (raw metres and radians, SIM angle
convention: positive = robot's right); :func:`encode_percept` turns it into the normalised vector.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

import numpy as np
import numpy.typing as npt

from architecture.config import PERCEPT_FIELDS as MIND_PERCEPT_FIELDS
from twin.errors import PerceptError
from twin.world.config import PerceptBounds

#: The one list of the percept fields, shared with the mind (:data:`architecture.config.PERCEPT_FIELDS`).
PERCEPT_FIELDS: Final[tuple[str, ...]] = MIND_PERCEPT_FIELDS
PERCEPT_SIZE: Final[int] = len(PERCEPT_FIELDS)
#: Indices of the binary channels whose rise by exactly 1 is an "effect" (external effectance).
BINARY_FIELDS: Final[tuple[str, ...]] = ("scale_active", "fruit_in_left_hand", "fruit_in_right_hand",
                                         "button_light")

Percept = npt.NDArray[np.float64]


@dataclass(frozen=True)
class FruitView:
    """The perceived (closest) fruit in polar coordinates.

    Attributes:
        distance_m: planar distance from the robot base.
        angle_rad: bearing, positive towards the robot's right (SIM convention).
        size_m: maximum dimension of the fruit.
    """

    distance_m: float
    angle_rad: float
    size_m: float


@dataclass(frozen=True)
class SceneView:
    """Everything the percept is computed from: detections plus grasp and bookkeeping state.

    Attributes:
        fruit: the closest fruit, or None when no fruit is perceived.
        scale_distance_m: planar distance of the scale.
        scale_angle_rad: bearing of the scale.
        scale_active: whether the scale holds a tested fruit (task bookkeeping).
        scale_state: 0 untested, 1 valid, 2 invalid (task bookkeeping).
        left_holding: a fruit is grasped by the left hand.
        right_holding: a fruit is grasped by the right hand.
        button_light: the button's light is on.
        fruit_on_centre_spot: the perceived fruit lies on a table-centre spot (world-specific predicate).
    """

    fruit: FruitView | None
    scale_distance_m: float
    scale_angle_rad: float
    scale_active: bool
    scale_state: int
    left_holding: bool
    right_holding: bool
    button_light: bool
    fruit_on_centre_spot: bool = False

    @property
    def holding(self) -> bool:
        """True when either hand holds a fruit."""
        return self.left_holding or self.right_holding

    @property
    def fruit_on_scale_side(self) -> bool:
        """True when the perceived fruit and the scale lie on the same side (angle product > 0)."""
        return self.fruit is not None and self.fruit.angle_rad * self.scale_angle_rad > 0.0


def _normalise(value: float, low: float, high: float) -> float:
    return (value - low) / (high - low)


def encode_percept(view: SceneView, bounds: PerceptBounds) -> Percept:
    """Returns the 10-D percept of ``view`` in :data:`PERCEPT_FIELDS` order.

    Distances, angles and sizes are mapped linearly with ``bounds``; no fruit reads as (1, 1, 1); the scale state
    maps 0 / 1 / 2 to 0 / ``scale_state_valid`` / ``scale_state_invalid``.

    Raises:
        PerceptError: a field falls outside [0, 1] (a detection outside the normalisation bounds) or the scale
            state is not 0, 1 or 2. The message names the field and the value.
    """
    if view.fruit is None:
        fruit = (1.0, 1.0, 1.0)
    else:
        fruit = (
            _normalise(view.fruit.distance_m, bounds.distance_min_m, bounds.distance_max_m),
            _normalise(view.fruit.angle_rad, bounds.angle_min_rad, bounds.angle_max_rad),
            _normalise(view.fruit.size_m, bounds.size_min_m, bounds.size_max_m),
        )
    states = {0: 0.0, 1: bounds.scale_state_valid, 2: bounds.scale_state_invalid}
    if view.scale_state not in states:
        raise PerceptError(f"scale_state={view.scale_state!r}: allowed 0 (untested), 1 (valid), 2 (invalid)")
    values = np.array(
        [
            *fruit,
            _normalise(view.scale_distance_m, bounds.distance_min_m, bounds.distance_max_m),
            _normalise(view.scale_angle_rad, bounds.angle_min_rad, bounds.angle_max_rad),
            float(view.scale_active),
            states[view.scale_state],
            float(view.left_holding),
            float(view.right_holding),
            float(view.button_light),
        ],
        dtype=np.float64,
    )
    check_percept(values)
    return values


def check_percept(values: npt.ArrayLike) -> Percept:
    """Returns ``values`` as a float64 vector after checking its shape and that every field is in [0, 1].

    Raises:
        PerceptError: naming the first offending field and its value.
    """
    array = np.asarray(values, dtype=np.float64)
    if array.shape != (PERCEPT_SIZE,):
        raise PerceptError(f"percept shape {array.shape}: expected ({PERCEPT_SIZE},)")
    for name, value in zip(PERCEPT_FIELDS, array.tolist(), strict=True):
        if not 0.0 - 1e-9 <= value <= 1.0 + 1e-9:
            raise PerceptError(f"percept field {name}={value:.6g}: outside the allowed range [0, 1]")
    return array
