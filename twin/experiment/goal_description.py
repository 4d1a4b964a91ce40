"""What a perceptual class means, read off its points: the percept fields it fixes, and a short human label.

The description of a goal (paper Tables II/III) is derived from data, not written by hand: the class's positive
points (or, when it has none stored, random percepts the class accepts) are scanned for fields that take one
value; a fixed list of rules then turns those fixed fields into a label such as "fruit grasped with left gripper".
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from twin.errors import check_int, check_number
from twin.world.config import WorldConfig
from twin.world.percept import BINARY_FIELDS, PERCEPT_FIELDS, PERCEPT_SIZE

FloatArray = npt.NDArray[np.float64]

SCALE_STATE = "scale_state"
LEFT_HAND = "fruit_in_left_hand"
RIGHT_HAND = "fruit_in_right_hand"
#: Derived facts reported beside the fixed fields (not percept fields).
HOLDING_ANY = "holding_any_hand"
HELD_ON_SCALE_SIDE = "held_on_scale_side"
#: Percept distance within which a fixed fruit position counts as a table-centre spot.
CENTRE_TOLERANCE = 0.05


class ClassSource(Protocol):
    """The part of the perceptual-class store a description needs."""

    def prob_batch(self, cid: int, points: FloatArray) -> FloatArray:
        """Membership probability of each row of ``points`` (shape (n, 10)) in class ``cid``."""
        ...

    def positive_points(self, cid: int) -> FloatArray:
        """The stored positive points of class ``cid``, shape (n, 10)."""
        ...


@dataclass(frozen=True)
class DescriptionConfig:
    """How fixed fields are detected.

    Attributes:
        agreement: a discrete field (binary channel or scale state) is fixed when at least this fraction of the
            points take its most common value.
        continuous_spread: a continuous field is fixed when its 5th–95th percentile range is at most this.
        min_points: fewer points than this give no fixed fields (the class is too young to describe).
        sample_count: random percepts drawn when a class has no stored positive points.
        sample_threshold: a drawn percept counts as a member when the class gives it more than this.
    """

    agreement: float = 0.95
    continuous_spread: float = 0.05
    min_points: int = 5
    sample_count: int = 4000
    sample_threshold: float = 0.5

    def __post_init__(self) -> None:
        for name in ("agreement", "continuous_spread", "sample_threshold"):
            check_number(f"description.{name}", getattr(self, name), 0, 1)
        for name in ("min_points", "sample_count"):
            check_int(f"description.{name}", getattr(self, name), 1)


@dataclass(frozen=True)
class FixedField:
    """One percept field (or derived fact) that a class holds at one value.

    Attributes:
        name: percept field name, or a derived fact (:data:`HOLDING_ANY`, :data:`HELD_ON_SCALE_SIDE`).
        value: the value it is held at (1 for a fact that holds).
        share: fraction of the points at that value.
    """

    name: str
    value: float
    share: float

    def text(self) -> str:
        """``name = value`` with binary values as integers and others to two decimals."""
        if self.name in BINARY_FIELDS or self.name in (HOLDING_ANY, HELD_ON_SCALE_SIDE):
            return f"{self.name} = {round(self.value)}"
        return f"{self.name} = {self.value:.2f}"


@dataclass(frozen=True)
class ClassDescription:
    """A class's fixed fields, the points they were read from, and the label the rules chose.

    Attributes:
        fixed: the fixed fields and facts, percept fields in percept order, facts last.
        point_count: number of points the description was read from.
        sampled: True when the points were drawn at random and filtered by the class (no stored positives).
        label: short human label, or "" when no rule matched.
    """

    fixed: tuple[FixedField, ...]
    point_count: int
    sampled: bool
    label: str

    def fixed_values(self) -> dict[str, float]:
        """The fixed fields as a name → value mapping."""
        return {field.name: field.value for field in self.fixed}

    def fields_text(self) -> str:
        """The fixed fields joined by ", ", or "(no field fixed)"."""
        return ", ".join(field.text() for field in self.fixed) or "(no field fixed)"


@dataclass(frozen=True)
class PerceptLandmarks:
    """Normalised percept values of the task's landmarks, computed from the world config.

    Attributes:
        scale_state_valid: percept value of a valid verdict.
        scale_state_invalid: percept value of an invalid verdict.
        centre_distance: percept fruit distance of a table-centre spot.
        centre_angle_half_width: percept half-width of fruit angle around 0.5 covering both centre spots.
        side_split: percept angle that separates the robot's left from its right (angle 0 rad).
    """

    scale_state_valid: float
    scale_state_invalid: float
    centre_distance: float
    centre_angle_half_width: float
    side_split: float

    @staticmethod
    def from_world(world: WorldConfig) -> PerceptLandmarks:
        """Normalises the world's centre spots, verdict levels and the zero angle with its percept bounds."""
        bounds = world.percept
        angle_span = bounds.angle_max_rad - bounds.angle_min_rad
        return PerceptLandmarks(
            scale_state_valid=bounds.scale_state_valid,
            scale_state_invalid=bounds.scale_state_invalid,
            centre_distance=(world.layout.centre_distance_m - bounds.distance_min_m)
            / (bounds.distance_max_m - bounds.distance_min_m),
            centre_angle_half_width=world.layout.centre_angle_rad / angle_span,
            side_split=(0.0 - bounds.angle_min_rad) / angle_span,
        )


def _scale_state_levels(landmarks: PerceptLandmarks) -> FloatArray:
    return np.array([0.0, landmarks.scale_state_valid, landmarks.scale_state_invalid], dtype=np.float64)


def _discrete_fixed(name: str, values: FloatArray, levels: FloatArray, agreement: float) -> FixedField | None:
    nearest = levels[np.argmin(np.abs(values[:, None] - levels[None, :]), axis=1)]
    candidates, counts = np.unique(nearest, return_counts=True)
    best = int(np.argmax(counts))
    share = float(counts[best]) / len(values)
    return FixedField(name, float(candidates[best]), share) if share >= agreement else None


def fixed_fields(points: FloatArray, landmarks: PerceptLandmarks,
                 config: DescriptionConfig = DescriptionConfig()) -> tuple[FixedField, ...]:
    """The fields ``points`` (shape (n, 10)) hold at one value, then the derived facts that hold.

    Binary channels are rounded to 0/1 and the scale state to its nearest level (0, valid, invalid); they are
    fixed when ``config.agreement`` of the points agree. A continuous field is fixed when its 5th–95th
    percentile range is at most ``config.continuous_spread`` (value: its median). Facts: "holding_any_hand"
    (exactly one hand holds) and "held_on_scale_side" (the holding hand is on the scale's side), each reported
    only when it holds for the agreement share and the hands themselves are not fixed at one hand.
    """
    array = np.asarray(points, dtype=np.float64).reshape(-1, PERCEPT_SIZE)
    if len(array) < config.min_points:
        return ()
    found: list[FixedField] = []
    binary_levels = np.array([0.0, 1.0])
    for index, name in enumerate(PERCEPT_FIELDS):
        values = array[:, index]
        if name in BINARY_FIELDS:
            fixed = _discrete_fixed(name, values, binary_levels, config.agreement)
        elif name == SCALE_STATE:
            fixed = _discrete_fixed(name, values, _scale_state_levels(landmarks), config.agreement)
        else:
            low, high = np.percentile(values, [5.0, 95.0])
            fixed = FixedField(name, float(np.median(values)), 1.0) \
                if high - low <= config.continuous_spread else None
        if fixed is not None:
            found.append(fixed)
    hands = {f.name: f.value for f in found if f.name in (LEFT_HAND, RIGHT_HAND)}
    one_hand_fixed = hands.get(LEFT_HAND) == 1.0 or hands.get(RIGHT_HAND) == 1.0
    if not one_hand_fixed:
        left = np.round(array[:, PERCEPT_FIELDS.index(LEFT_HAND)])
        right = np.round(array[:, PERCEPT_FIELDS.index(RIGHT_HAND)])
        holding = (left + right) == 1.0
        share_holding = float(np.mean(holding))
        if share_holding >= config.agreement:
            found.append(FixedField(HOLDING_ANY, 1.0, share_holding))
            scale_left = array[:, PERCEPT_FIELDS.index("scale_angle")] < landmarks.side_split
            same_side = np.where(left == 1.0, scale_left, ~scale_left) & holding
            share_side = float(np.mean(same_side))
            if share_side >= config.agreement:
                found.append(FixedField(HELD_ON_SCALE_SIDE, 1.0, share_side))
    return tuple(found)


Rule = Callable[[Mapping[str, float], PerceptLandmarks], bool]


def _is(name: str, value: float) -> Rule:
    return lambda fixed, _landmarks: name in fixed and math.isclose(fixed[name], value)


def _scale_state(valid: bool) -> Rule:
    def rule(fixed: Mapping[str, float], landmarks: PerceptLandmarks) -> bool:
        level = landmarks.scale_state_valid if valid else landmarks.scale_state_invalid
        return SCALE_STATE in fixed and math.isclose(fixed[SCALE_STATE], level)
    return rule


def _on_centre_spot(fixed: Mapping[str, float], landmarks: PerceptLandmarks) -> bool:
    hands_empty = fixed.get(LEFT_HAND) == 0.0 and fixed.get(RIGHT_HAND) == 0.0
    distance, angle = fixed.get("fruit_distance"), fixed.get("fruit_angle")
    if not hands_empty or distance is None or angle is None:
        return False
    near_centre_angle = abs(angle - 0.5) <= landmarks.centre_angle_half_width + CENTRE_TOLERANCE
    return abs(distance - landmarks.centre_distance) <= CENTRE_TOLERANCE and near_centre_angle


def _all(*rules: Rule) -> Rule:
    return lambda fixed, landmarks: all(rule(fixed, landmarks) for rule in rules)


#: Label rules, first match wins. Each reads only fixed fields and the world's landmarks.
LABEL_RULES: tuple[tuple[str, Rule], ...] = (
    ("good fruit tested", _all(_is("scale_active", 1.0), _scale_state(valid=True))),
    ("bad fruit tested", _all(_is("scale_active", 1.0), _scale_state(valid=False))),
    ("weighing scale activated", _is("scale_active", 1.0)),
    ("fruit grasped on the same side as the scale", _is(HELD_ON_SCALE_SIDE, 1.0)),
    ("fruit grasped with left gripper", _all(_is(LEFT_HAND, 1.0), _is(RIGHT_HAND, 0.0))),
    ("fruit grasped with right gripper", _all(_is(RIGHT_HAND, 1.0), _is(LEFT_HAND, 0.0))),
    ("fruit grasped with left gripper", _is(LEFT_HAND, 1.0)),
    ("fruit grasped with right gripper", _is(RIGHT_HAND, 1.0)),
    ("fruit grasped on any gripper", _is(HOLDING_ANY, 1.0)),
    ("fruit placed on table", _on_centre_spot),
    ("button light turned on", _is("button_light", 1.0)),
)

#: Labels of goals rewarded by a drive, used when no field rule matches (the drive defines the goal).
DRIVE_LABELS: Mapping[str, str] = {
    "classify": "fruit classified properly",
    "place": "fruit placed on table",
    "progress": "progress towards a classification",
}


def label_for(fixed: tuple[FixedField, ...], landmarks: PerceptLandmarks, drive: str = "") -> str:
    """The first :data:`LABEL_RULES` label whose rule holds; else the drive's label; else ""."""
    values = {field.name: field.value for field in fixed}
    for label, rule in LABEL_RULES:
        if rule(values, landmarks):
            return label
    for key, label in DRIVE_LABELS.items():
        if key in drive:
            return label
    return ""


def member_points(source: ClassSource, cid: int, rng: np.random.Generator,
                  config: DescriptionConfig = DescriptionConfig()) -> tuple[FloatArray, bool]:
    """The points a description reads: the class's positive points, or accepted random percepts if none.

    Random percepts have binary channels drawn from {0, 1} and every other field uniform in [0, 1] (the
    fixed-field test snaps the scale state to its nearest level).

    Returns:
        The points and whether they were sampled.
    """
    points = np.asarray(source.positive_points(cid), dtype=np.float64).reshape(-1, PERCEPT_SIZE)
    if len(points) > 0:
        return points, False
    samples = rng.uniform(0.0, 1.0, size=(config.sample_count, PERCEPT_SIZE))
    for name in BINARY_FIELDS:
        index = PERCEPT_FIELDS.index(name)
        samples[:, index] = rng.integers(0, 2, size=config.sample_count)
    accepted = np.asarray(source.prob_batch(cid, samples), dtype=np.float64).reshape(-1) > config.sample_threshold
    return samples[accepted], True


def describe_class(source: ClassSource, cid: int, landmarks: PerceptLandmarks, rng: np.random.Generator,
                   drive: str = "", config: DescriptionConfig = DescriptionConfig()) -> ClassDescription:
    """Describes class ``cid``: its fixed fields and the label the rules give them (see :func:`label_for`)."""
    points, sampled = member_points(source, cid, rng, config)
    fixed = fixed_fields(points, landmarks, config)
    return ClassDescription(fixed=fixed, point_count=len(points), sampled=sampled,
                            label=label_for(fixed, landmarks, drive))


def describe_points(points: FloatArray, landmarks: PerceptLandmarks, drive: str = "",
                    config: DescriptionConfig = DescriptionConfig()) -> ClassDescription:
    """Describes a class given directly by its points."""
    fixed = fixed_fields(points, landmarks, config)
    return ClassDescription(fixed=fixed, point_count=len(points), sampled=False,
                            label=label_for(fixed, landmarks, drive))
