"""The eight task policies, in the paper's Table I order (the Gymnasium action order)."""

from __future__ import annotations

from typing import Final

from architecture.config import TASK_POLICIES
from twin.errors import PolicyError

#: The one list of the task policies, shared with the mind (:data:`architecture.config.TASK_POLICIES`).
POLICY_NAMES: Final[tuple[str, ...]] = TASK_POLICIES


def check_policy(name: str) -> str:
    """Returns ``name`` if it is one of :data:`POLICY_NAMES`, else raises :class:`PolicyError` naming it."""
    if name not in POLICY_NAMES:
        raise PolicyError(f"unknown policy {name!r}; allowed: {', '.join(POLICY_NAMES)}")
    return name
