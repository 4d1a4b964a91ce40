"""The world as the architecture sees it: a structural Protocol (the architecture never imports ``twin``).

Any object with these members works: the discrete-event world, the PyBullet twin, a real-robot driver.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt


class ObservationLike(Protocol):
    """What a world returns after a reset or a policy.

    Attributes:
        percept: the 10-D normalised percept.
        sensors: reward sensors keyed by name (``place``, ``classify``, ``progress``).
        info: outcome of the last policy (``policy``, ``success``, ``reason``, ``stage``, ``state``).
    """

    @property
    def percept(self) -> npt.NDArray[np.float64]: ...

    @property
    def sensors(self) -> Mapping[str, float]: ...

    @property
    def info(self) -> Mapping[str, Any]: ...


@runtime_checkable
class WorldLike(Protocol):
    """A fruit-shop world driven by the runner: the discrete-event world, the PyBullet twin, a real robot."""

    def reset(self, seed: int | None = None) -> ObservationLike:
        """Starts a new trial."""
        ...

    def execute(self, policy: str) -> ObservationLike:
        """Runs one task policy; a failed precondition is a no-op reported in ``info``."""
        ...

    def set_iteration(self, iteration: int) -> None:
        """Sets the global iteration count (the curriculum stage follows from it)."""
        ...

    @property
    def stage(self) -> int:
        """The current curriculum stage (an int-like enum)."""
        ...

    def get_state(self) -> dict[str, Any]:
        """Returns the world state as JSON-friendly values."""
        ...

    def set_state(self, state: dict[str, Any]) -> None:
        """Restores a state produced by :meth:`get_state`."""
        ...

    def close(self) -> None:
        """Releases resources."""
        ...
