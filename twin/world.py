"""The World contract seen by the architecture: ``reset`` and ``execute`` return an :class:`Observation`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

from twin.percept import Percept
from twin.task import Stage


@dataclass(frozen=True)
class Observation:
    """What a world reports after a reset or a policy.

    Attributes:
        percept: the 10-D normalised percept (``twin.percept.PERCEPT_FIELDS`` order).
        sensors: reward sensors keyed ``place``, ``classify``, ``progress``.
        info: raw world state and the outcome of the last policy (``policy``, ``success``, ``reason``).
    """

    percept: Percept
    sensors: dict[str, float]
    info: dict[str, Any] = field(default_factory=dict)


@runtime_checkable
class World(Protocol):
    """A fruit-shop world: discrete-event, embodied twin, or a real robot behind a driver.

    The curriculum stage is set by the runner through :meth:`set_iteration` from the global iteration count.
    """

    def reset(self, seed: int | None = None) -> Observation:
        """Starts a new trial; with ``seed`` the world's generator is re-made from it first."""
        ...

    def execute(self, policy: str) -> Observation:
        """Runs one of the eight task policies; a failed precondition is a no-op reported in ``info``."""
        ...

    def set_iteration(self, iteration: int) -> None:
        """Sets the global iteration count (selects the curriculum stage)."""
        ...

    @property
    def stage(self) -> Stage:
        """The current curriculum stage."""
        ...

    def get_state(self) -> dict[str, Any]:
        """Returns the world state as JSON-friendly values (for resumable runs)."""
        ...

    def set_state(self, state: dict[str, Any]) -> None:
        """Restores a state produced by :meth:`get_state`."""
        ...

    def close(self) -> None:
        """Releases resources (physics clients, drivers)."""
        ...
