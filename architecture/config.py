"""Typed configuration of the e-MDB mind: one frozen dataclass per concern, reference values as defaults.

A *condition* (``baseline``, ``no-subgoals``, ``top-down``, ``full``) is a :class:`ConditionConfig`; the TOML files
in ``configs/`` hold the four conditions of the experiment (``reference-architecture.md`` section 9). Validation
happens in ``__post_init__``: a bad value raises :class:`ArchitectureConfigError` naming the field, the value and
what is allowed.
"""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Final

from architecture.errors import ArchitectureConfigError
from architecture.validation import Validator

#: The eight task policies in the paper's Table I order: the one definition (``twin.world.policies`` uses it).
TASK_POLICIES: Final[tuple[str, ...]] = ("pick_fruit", "test_fruit", "accept_fruit", "discard_fruit",
                                         "change_hands", "place_fruit", "ask_nicely", "press_button")
#: The percept fields in the paper's order: the one definition (``twin.world.percept`` uses it).
PERCEPT_FIELDS: Final[tuple[str, ...]] = ("fruit_distance", "fruit_angle", "fruit_size", "scale_distance",
                                          "scale_angle", "scale_active", "scale_state", "fruit_in_left_hand",
                                          "fruit_in_right_hand", "button_light")
#: Binary channels whose rise by exactly 1 is an "effect" (one effect goal each).
EFFECT_CHANNELS: Final[tuple[str, ...]] = ("scale_active", "fruit_in_left_hand", "fruit_in_right_hand",
                                           "button_light")
#: Policy choice rules: ``softmax`` (the reference's, at ``softmax_temperature``) or ``argmax`` (the paper's text).
POLICY_CHOICES: Final[tuple[str, ...]] = ("softmax", "argmax")
#: Depth rules of the top-down limit: ``graph`` (goal depth in the graph) or ``name`` (the reference's name match).
DEPTH_RULES: Final[tuple[str, ...]] = ("graph", "name")


_check = Validator(ArchitectureConfigError)


def _check_choice(name: str, value: object, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise ArchitectureConfigError(f"{name}={value!r}: expected one of {', '.join(allowed)}")


@dataclass(frozen=True)
class MissionConfig:
    """A task need (mission) with its exponential drive fed by one reward sensor.

    Attributes:
        name: mission name; the need node is ``<name>_mission``, its drive ``<name>_drive``.
        sensor: the world's reward sensor that feeds the drive (``classify``, ``place``, ``progress``).
        weight: need weight (the drive's activation is weight x evaluation).
        terminal: satisfying it ends the trial (only the classify mission).
        min_eval: ``DriveExponential`` floor (e = (1 - min_eval) exp(-rate x) + min_eval; e = 0 at x = 1).
        rate: the exponent's rate (5 in the reference).
    """

    name: str
    sensor: str
    weight: float = 1.0
    terminal: bool = False
    min_eval: float = 0.8
    rate: float = 5.0

    def __post_init__(self) -> None:
        if not self.name or not isinstance(self.name, str):
            raise ArchitectureConfigError(f"mission.name={self.name!r}: expected a non-empty string")
        if not self.sensor or not isinstance(self.sensor, str):
            raise ArchitectureConfigError(f"mission.sensor={self.sensor!r}: expected a non-empty string")
        _check.number(f"mission[{self.name}].weight", self.weight, 0.0)
        _check.flag(f"mission[{self.name}].terminal", self.terminal)
        _check.number(f"mission[{self.name}].min_eval", self.min_eval, 0.0, 1.0)
        _check.number(f"mission[{self.name}].rate", self.rate, 0.0)


@dataclass(frozen=True)
class NoveltyConfig:
    """Novelty exploration: a constant drive whose policy runs a shuffled round-robin of task policies.

    Attributes:
        weight: need weight (0.1 in the sub-goal conditions, 0.2 in the baseline).
        exclude: policies the round-robin never runs (the reference lists the intrinsic policies).
    """

    weight: float = 0.1
    exclude: tuple[str, ...] = ("effectance_policy", "external_effect_policy", "prospection_policy")

    def __post_init__(self) -> None:
        _check.number("novelty.weight", self.weight, 0.0)


@dataclass(frozen=True)
class ExternalEffectanceConfig:
    """External effectance: a binary channel rising by exactly 1 creates one effect goal (once per run).

    Attributes:
        enabled: whether the need exists.
        weight: need weight (0.3).
        channels: percept fields watched.
        history_size: effect goal history (300).
        min_confidence: learned above this confidence (0.95).
    """

    enabled: bool = True
    weight: float = 0.3
    channels: tuple[str, ...] = EFFECT_CHANNELS
    history_size: int = 300
    min_confidence: float = 0.95

    def __post_init__(self) -> None:
        _check.flag("external_effectance.enabled", self.enabled)
        _check.number("external_effectance.weight", self.weight, 0.0)
        _check.integer("external_effectance.history_size", self.history_size, 1)
        _check.number("external_effectance.min_confidence", self.min_confidence, 0.0, 1.0)


@dataclass(frozen=True)
class InternalEffectanceConfig:
    """Internal effectance = top-down sub-goals from learned P-nodes (paper Eq. 2).

    Attributes:
        enabled: whether the need exists.
        weight: need weight (0.25).
        min_confidence: the drive fires when an eligible P-node's success rate reaches this (0.84).
        policy_confidence: the policy creates a sub-goal only for a P-node above this (0.5).
        threshold_delta: a sub-goal is rewarded when its P-node's activation rises by more than this (0.5).
        max_depth: P-nodes whose goal lies at this depth of the goal graph or deeper get no sub-goal (1 in the
            full condition: only P-nodes of root goals); None = no limit (top-down-only condition).
        depth_rule: how the limit is judged when ``max_depth`` is set: ``graph`` (this project: the goal's depth
            in the goal graph) or ``name`` (the reference's ``limit_depth``: only P-nodes of ``reach_pnode_*``
            sub-goals are excluded, whatever their depth; ``max_depth`` then only switches the limit on).
    """

    enabled: bool = True
    weight: float = 0.25
    min_confidence: float = 0.84
    policy_confidence: float = 0.5
    threshold_delta: float = 0.5
    max_depth: int | None = 1
    depth_rule: str = "graph"

    def __post_init__(self) -> None:
        _check.flag("internal_effectance.enabled", self.enabled)
        _check.number("internal_effectance.weight", self.weight, 0.0)
        _check.number("internal_effectance.min_confidence", self.min_confidence, 0.0, 1.0)
        _check.number("internal_effectance.policy_confidence", self.policy_confidence, 0.0, 1.0)
        _check.number("internal_effectance.threshold_delta", self.threshold_delta, 0.0, 1.0)
        _check.integer("internal_effectance.max_depth", self.max_depth, 1, none_allowed=True)
        _check_choice("internal_effectance.depth_rule", self.depth_rule, DEPTH_RULES)


@dataclass(frozen=True)
class ProspectionConfig:
    """Prospection = bottom-up links between learned goals and learned P-nodes.

    Attributes:
        enabled: whether the need exists.
        weight: need weight (1.0).
        min_pnode_rate: a P-node is "learned" above this success rate (0.85).
        min_goal_rate: a goal is "learned" above this confidence (0.95).
        record_every_discard: False keeps the reference's slip (a discard is recorded for a goal only while its
            discarded list is empty, so other discarded pairs are tested again on later passes).
        pass_on_fetch: also run a pass whenever the policy fetches the knowledge (HEAD behaviour; off).
    """

    enabled: bool = True
    weight: float = 1.0
    min_pnode_rate: float = 0.85
    min_goal_rate: float = 0.95
    record_every_discard: bool = False
    pass_on_fetch: bool = False

    def __post_init__(self) -> None:
        _check.flag("prospection.enabled", self.enabled)
        _check.number("prospection.weight", self.weight, 0.0)
        _check.number("prospection.min_pnode_rate", self.min_pnode_rate, 0.0, 1.0)
        _check.number("prospection.min_goal_rate", self.min_goal_rate, 0.0, 1.0)
        _check.flag("prospection.record_every_discard", self.record_every_discard)
        _check.flag("prospection.pass_on_fetch", self.pass_on_fetch)


@dataclass(frozen=True)
class LearningConfig:
    """Constants of the cycle and the node rules that are hard-coded in every reference experiment.

    Attributes:
        activity_threshold: "active", "rewarded" and "candidate" all mean > this (0.01).
        softmax_temperature: policy selection temperature (0.3).
        policy_choice: ``softmax`` (draw with probability softmax(activation / temperature), the reference) or
            ``argmax`` (the highest activation wins, ties to the first in policy order; the paper's text).
        attenuation: activation factor per goal-to-goal hop (0.7).
        iterations_per_trial: the world is reset after this many iterations (20).
        change_tolerance: two perceptions differ when some component differs by more than this (0.01).
        pnode_history: P-node success history length (100).
        goal_history: history length of goals created from drives (300).
        goal_min_confidence: learned threshold of goals created from drives (0.94).
        unlearn_factor: a learned goal is unlearned below this x min_confidence (0.75).
        expected_success: a rewarded goal counts a success when the expected value was above this (0.5).
        expected_failure: an unrewarded goal counts a failure when the expected value was above this (0.1).
        no_drive_reward: a goal without a drive is rewarded when the expected value exceeds this (0.75).
        effect_base_activation: an unlearned effect goal has activation >= base + (1 - base)(1 - C) (0.5).
        no_change_filter: drop a policy that changed nothing from the next selection (paper-era; True).
        world_model: name of the single world model.
    """

    activity_threshold: float = 0.01
    softmax_temperature: float = 0.3
    attenuation: float = 0.7
    iterations_per_trial: int = 20
    change_tolerance: float = 0.01
    pnode_history: int = 100
    goal_history: int = 300
    goal_min_confidence: float = 0.94
    unlearn_factor: float = 0.75
    expected_success: float = 0.5
    expected_failure: float = 0.1
    no_drive_reward: float = 0.75
    effect_base_activation: float = 0.5
    no_change_filter: bool = True
    world_model: str = "FRUIT_SHOP"
    policy_choice: str = "softmax"

    def __post_init__(self) -> None:
        for name in ("activity_threshold", "attenuation", "change_tolerance", "goal_min_confidence",
                     "unlearn_factor", "expected_success", "expected_failure", "no_drive_reward",
                     "effect_base_activation"):
            _check.number(f"learning.{name}", getattr(self, name), 0.0, 1.0)
        _check.number("learning.softmax_temperature", self.softmax_temperature, 1e-6)
        for name in ("iterations_per_trial", "pnode_history", "goal_history"):
            _check.integer(f"learning.{name}", getattr(self, name), 1)
        _check.flag("learning.no_change_filter", self.no_change_filter)
        _check_choice("learning.policy_choice", self.policy_choice, POLICY_CHOICES)


@dataclass(frozen=True)
class ConditionConfig:
    """One experimental condition: which needs exist and every constant of the cycle.

    Attributes:
        name: condition name (``baseline``, ``no-subgoals``, ``top-down``, ``full``).
        missions: the task needs.
        novelty: the exploration need.
        external_effectance: effect goals.
        internal_effectance: top-down sub-goals.
        prospection: bottom-up links.
        learning: cycle constants.
        task_policies: the world's policies (selection order = this order, then the intrinsic policies).
        percept_fields: the percept's field names (effect goals and descriptions use them).
    """

    name: str = "full"
    missions: tuple[MissionConfig, ...] = (
        MissionConfig("classify_fruit", "classify", terminal=True),
        MissionConfig("place_fruit", "place"),
    )
    novelty: NoveltyConfig = field(default_factory=NoveltyConfig)
    external_effectance: ExternalEffectanceConfig = field(default_factory=ExternalEffectanceConfig)
    internal_effectance: InternalEffectanceConfig = field(default_factory=InternalEffectanceConfig)
    prospection: ProspectionConfig = field(default_factory=ProspectionConfig)
    learning: LearningConfig = field(default_factory=LearningConfig)
    task_policies: tuple[str, ...] = TASK_POLICIES
    percept_fields: tuple[str, ...] = PERCEPT_FIELDS

    def __post_init__(self) -> None:
        if not self.name or not isinstance(self.name, str):
            raise ArchitectureConfigError(f"condition.name={self.name!r}: expected a non-empty string")
        if not self.missions:
            raise ArchitectureConfigError("condition.missions=(): at least one mission is needed")
        if not any(m.terminal for m in self.missions):
            raise ArchitectureConfigError("condition.missions: at least one mission must be terminal")
        names = [m.name for m in self.missions]
        if len(set(names)) != len(names):
            raise ArchitectureConfigError(f"condition.missions: duplicate names {names}")
        for channel in self.external_effectance.channels:
            if channel not in self.percept_fields:
                raise ArchitectureConfigError(
                    f"external_effectance.channels: {channel!r} is not a percept field; allowed: "
                    f"{', '.join(self.percept_fields)}")
        if not self.task_policies:
            raise ArchitectureConfigError("condition.task_policies=(): at least one policy is needed")

    # ------------------------------------------------------------------ (de)serialisation
    def to_dict(self) -> dict[str, Any]:
        """Returns the config as plain nested values (JSON/TOML friendly)."""
        return dataclasses.asdict(self)

    @staticmethod
    def from_dict(data: dict[str, Any]) -> ConditionConfig:
        """Builds a condition from nested plain values (a TOML document), rejecting unknown keys by name."""
        allowed = {f.name for f in dataclasses.fields(ConditionConfig)}
        unknown = set(data) - allowed
        if unknown:
            raise ArchitectureConfigError(f"condition: unknown fields {sorted(unknown)}; allowed: {sorted(allowed)}")
        kwargs: dict[str, Any] = {}
        sections: dict[str, type] = {"novelty": NoveltyConfig, "external_effectance": ExternalEffectanceConfig,
                                     "internal_effectance": InternalEffectanceConfig,
                                     "prospection": ProspectionConfig, "learning": LearningConfig}
        for key, value in data.items():
            if key in sections:
                kwargs[key] = _section(sections[key], key, value)
            elif key == "missions":
                kwargs[key] = tuple(_section(MissionConfig, "missions", m) for m in value)
            elif key in ("task_policies", "percept_fields"):
                kwargs[key] = tuple(value)
            else:
                kwargs[key] = value
        return ConditionConfig(**kwargs)


def _section(kind: type, key: str, value: object) -> Any:
    if not isinstance(value, dict):
        raise ArchitectureConfigError(f"{key}={value!r}: expected a table")
    names = {f.name for f in dataclasses.fields(kind)}
    unknown = set(value) - names
    if unknown:
        raise ArchitectureConfigError(f"{key}: unknown fields {sorted(unknown)}; allowed: {sorted(names)}")
    converted = {k: tuple(v) if isinstance(v, list) else v for k, v in value.items()}
    return kind(**converted)


CONDITION_NAMES: Final[tuple[str, ...]] = ("baseline", "no-subgoals", "top-down", "full")


def builtin_condition(name: str) -> ConditionConfig:
    """Returns one of the four experiment conditions with the paper-era parameters (section 9).

    Raises:
        ArchitectureConfigError: ``name`` is not one of :data:`CONDITION_NAMES`.
    """
    if name == "baseline":
        return ConditionConfig(
            name="baseline",
            missions=(MissionConfig("classify_fruit", "progress", terminal=True),),
            novelty=NoveltyConfig(weight=0.2, exclude=("effectance_policy",)),
            external_effectance=ExternalEffectanceConfig(enabled=False),
            internal_effectance=InternalEffectanceConfig(enabled=False),
            prospection=ProspectionConfig(enabled=False),
        )
    if name == "no-subgoals":
        return ConditionConfig(name="no-subgoals", internal_effectance=InternalEffectanceConfig(enabled=False),
                               prospection=ProspectionConfig(enabled=False))
    if name == "top-down":
        return ConditionConfig(name="top-down", internal_effectance=InternalEffectanceConfig(max_depth=None),
                               prospection=ProspectionConfig(enabled=False))
    if name == "full":
        return ConditionConfig(name="full")
    raise ArchitectureConfigError(f"condition={name!r}: unknown; allowed: {', '.join(CONDITION_NAMES)}")


def load_condition(path: str | Path) -> ConditionConfig:
    """Reads a condition from a TOML file (keys as :meth:`ConditionConfig.from_dict`; ``max_depth = -1`` = none)."""
    return load_condition_tables(path, ())[0]


def load_condition_tables(path: str | Path, extra: tuple[str, ...]) -> tuple[ConditionConfig, dict[str, Any]]:
    """Reads a condition TOML file that may also hold the top-level tables named in ``extra`` (e.g. ``world``,
    which the architecture does not interpret); returns the condition and those tables as plain values.

    Raises:
        ArchitectureConfigError: the file cannot be read, is not TOML, or has an unknown condition field.
    """
    source = Path(path)
    try:
        data = tomllib.loads(source.read_text())
    except tomllib.TOMLDecodeError as error:
        raise ArchitectureConfigError(f"condition={str(source)!r}: not valid TOML ({error})") from None
    except UnicodeDecodeError as error:
        raise ArchitectureConfigError(f"condition={str(source)!r}: not a text file (byte {error.start} is not "
                                      "UTF-8); give a condition TOML file") from None
    except OSError as error:
        raise ArchitectureConfigError(f"condition={str(source)!r}: cannot be read ({error.strerror})") from None
    tables = {name: data.pop(name) for name in extra if name in data}
    return condition_from_toml(data), tables


def condition_from_toml(data: dict[str, Any]) -> ConditionConfig:
    """Builds a condition from a TOML-style document, where ``internal_effectance.max_depth = -1`` means none."""
    internal = data.get("internal_effectance")
    if isinstance(internal, dict) and internal.get("max_depth") == -1:
        data = {**data, "internal_effectance": {**internal, "max_depth": None}}
    return ConditionConfig.from_dict(data)
