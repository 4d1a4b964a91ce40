"""The eight task policies, in the paper's Table I order (the Gymnasium action order)."""

from __future__ import annotations

from typing import Final

from twin.errors import PolicyError

POLICY_NAMES: Final[tuple[str, ...]] = (
    "pick_fruit",
    "test_fruit",
    "accept_fruit",
    "discard_fruit",
    "change_hands",
    "place_fruit",
    "ask_nicely",
    "press_button",
)


def check_policy(name: str) -> str:
    """Returns ``name`` if it is one of :data:`POLICY_NAMES`, else raises :class:`PolicyError` naming it."""
    if name not in POLICY_NAMES:
        raise PolicyError(f"unknown policy {name!r}; allowed: {', '.join(POLICY_NAMES)}")
    return name
