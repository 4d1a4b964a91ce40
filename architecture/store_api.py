"""The slice of the perceptual-class store the memory uses, as a structural Protocol.

Implemented by :class:`architecture.perceptual_class.PerceptualClassStore`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt


class ClassStore(Protocol):
    """Perceptual classes addressed by integer id; ``probs`` evaluates all of them on one percept."""

    def create(self) -> int: ...

    def add_point(self, cid: int, x: npt.NDArray[np.float64], positive: bool) -> bool: ...

    def probs(self, x: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]: ...

    def contains(self, container: int, contained: int) -> bool: ...

    def counts(self, cid: int) -> tuple[int, int]: ...

    def save(self, directory: str | Path) -> None: ...

    def load(self, directory: str | Path) -> None: ...

    def state_dict(self) -> dict[str, Any]: ...

    def load_state_dict(self, state: dict[str, Any]) -> None: ...
