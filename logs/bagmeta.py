"""The run metadata an e-MDB bag carries in every segment: ``metadata.yaml`` ``custom_data`` and ``/emdb/run_metadata``.

The latched ``/emdb/run_metadata`` topic (a ``std_msgs/String`` holding the same map as JSON) survives conversions
that drop ``custom_data`` (``rosbags-convert`` to ROS 1 and back, to sqlite3); readers use it when ``custom_data``
has no e-MDB keys.

rosbag2 ``custom_data`` is a flat string-to-string map, so structured values are stored as JSON text under keys
prefixed ``emdb.``. The ``emdb.format`` key marks a bag as written by this package; a bag without it is foreign.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Final

import numpy as np

from logs.errors import LogsError

#: Value of ``emdb.format``: the layout version of the bag.
BAG_FORMAT: Final[str] = "emdb-bag-2"
#: Clock of a twin run: message stamps are the physics simulation time.
CLOCK_SIMULATED: Final[str] = "simulated"
#: Clock of a discrete-world run: iteration ``k`` is stamped ``k * iteration_period_s``.
CLOCK_SYNTHETIC: Final[str] = "synthetic"


class BagError(LogsError):
    """A bag is missing, unreadable, truncated, foreign, or cannot be written; the message names the file."""


def _json_default(value: object) -> object:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, (set, frozenset)):
        return sorted(value)
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


@dataclass(frozen=True)
class RunMetadata:
    """What a bag records about its run.

    Attributes:
        condition: experiment condition name.
        seed: the run's seed.
        world: world kind (``discrete`` or a twin world name).
        config: the full run config (JSON-friendly copy).
        policy_names: the task's policy names, Table I order.
        percept_fields: percept channel names, in order.
        clock: :data:`CLOCK_SIMULATED` or :data:`CLOCK_SYNTHETIC`.
        iteration_period_s: seconds per iteration of the synthetic clock (0 on the simulated clock).
        segment: index of this segment in the bag folder.
    """

    condition: str
    seed: int
    world: str
    config: dict[str, Any] = field(default_factory=dict)
    policy_names: tuple[str, ...] = ()
    percept_fields: tuple[str, ...] = ()
    clock: str = CLOCK_SYNTHETIC
    iteration_period_s: float = 1.0
    segment: int = 0

    def to_custom_data(self) -> dict[str, str]:
        """Returns the string map stored in ``custom_data``.

        Raises:
            BagError: the config holds a value JSON cannot represent (names the value's type).
        """
        try:
            config_text = json.dumps(self.config, sort_keys=True, default=_json_default)
        except (TypeError, ValueError) as err:
            raise BagError(f"run config cannot be stored in the bag metadata: {err}") from err
        return {
            "emdb.format": BAG_FORMAT,
            "emdb.condition": self.condition,
            "emdb.seed": str(self.seed),
            "emdb.world": self.world,
            "emdb.config": config_text,
            "emdb.policy_names": json.dumps(list(self.policy_names)),
            "emdb.percept_fields": json.dumps(list(self.percept_fields)),
            "emdb.clock": self.clock,
            "emdb.iteration_period_s": repr(float(self.iteration_period_s)),
            "emdb.segment": str(self.segment),
        }

    def to_json(self) -> str:
        """Returns :meth:`to_custom_data` as one JSON object (the ``/emdb/run_metadata`` message)."""
        return json.dumps(self.to_custom_data(), sort_keys=True)

    @classmethod
    def from_json(cls, text: str, source: Path) -> RunMetadata:
        """Parses the text of a ``/emdb/run_metadata`` message.

        Raises:
            BagError: the text is not a JSON object of strings, or :meth:`from_custom_data` rejects it.
        """
        try:
            data = json.loads(text)
        except ValueError as err:
            raise BagError(f"{source}: /emdb/run_metadata is not JSON: {err}") from err
        if not isinstance(data, dict) or not all(isinstance(v, str) for v in data.values()):
            raise BagError(f"{source}: /emdb/run_metadata is not a JSON object of strings")
        return cls.from_custom_data(data, source)

    @classmethod
    def from_custom_data(cls, data: dict[str, str] | None, source: Path) -> RunMetadata:
        """Parses the map written by :meth:`to_custom_data`.

        Args:
            data: the ``custom_data`` of one segment (None when the bag has none).
            source: the segment folder, named in errors.

        Raises:
            BagError: ``emdb.format`` is missing (a foreign bag), unknown, or a value does not parse.
        """
        if not data or "emdb.format" not in data:
            raise BagError(f"{source}: not an e-MDB bag (metadata.yaml custom_data has no 'emdb.format' key and there "
                           "is no /emdb/run_metadata topic)")
        if data["emdb.format"] != BAG_FORMAT:
            raise BagError(f"{source}: bag format {data['emdb.format']!r} is not supported (expected "
                           f"{BAG_FORMAT!r})")
        try:
            return cls(
                condition=data["emdb.condition"],
                seed=int(data["emdb.seed"]),
                world=data["emdb.world"],
                config=json.loads(data["emdb.config"]),
                policy_names=tuple(json.loads(data["emdb.policy_names"])),
                percept_fields=tuple(json.loads(data["emdb.percept_fields"])),
                clock=data["emdb.clock"],
                iteration_period_s=float(data["emdb.iteration_period_s"]),
                segment=int(data["emdb.segment"]),
            )
        except KeyError as err:
            raise BagError(f"{source}: metadata.yaml custom_data lacks the key {err.args[0]!r}") from err
        except ValueError as err:
            raise BagError(f"{source}: metadata.yaml custom_data holds a malformed value: {err}") from err
