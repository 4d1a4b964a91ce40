"""Typed checks of configuration values, for the ``__post_init__`` of config dataclasses.

One :class:`Validator` holds the error class its checks raise, so each package keeps its own error type
(``architecture`` binds :class:`~architecture.config.ArchitectureConfigError` and
:class:`~architecture.classifier.ClassifierConfigError`; :mod:`twin.errors` binds ``twin.errors.ConfigError``).
Every failure raises one message that names the field, the value and what is allowed::

    <field>=<value!r>: expected <what is allowed>[, got <type name>]

(the type name is added when the value has the wrong type). Bounds are compared so that NaN never passes a bound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TypeGuard


def _bounds_text(low: float | None, high: float | None, low_open: bool, high_open: bool) -> str:
    parts = []
    if low is not None:
        parts.append(f"{'>' if low_open else '>='} {low}")
    if high is not None:
        parts.append(f"{'<' if high_open else '<='} {high}")
    return f" {' and '.join(parts)}" if parts else ""


def _within(value: float, low: float | None, high: float | None, low_open: bool, high_open: bool) -> bool:
    above = low is None or (value > low if low_open else value >= low)
    below = high is None or (value < high if high_open else value <= high)
    return above and below


def _is_number(value: object) -> TypeGuard[int | float]:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


@dataclass(frozen=True)
class Validator:
    """The typed checks, raising ``error`` on a bad value.

    Attributes:
        error: the exception class every check raises (called with the message).
    """

    error: type[Exception]

    def number(self, name: str, value: object, low: float | None = None, high: float | None = None, *,
               low_open: bool = False, high_open: bool = False, finite: bool = True) -> None:
        """Checks that ``value`` is an int or float (not a bool) within the bounds.

        Args:
            name: the field's name in the message.
            value: the value to check.
            low: lower bound (None: none); ``low_open`` makes it strict (``>``).
            high: upper bound (None: none); ``high_open`` makes it strict (``<``).
            low_open: the lower bound is excluded.
            high_open: the upper bound is excluded.
            finite: also reject infinities and NaN (NaN is always rejected when a bound is given).

        Raises:
            error: the value has the wrong type, is not finite when ``finite``, or lies outside the bounds.
        """
        allowed = f"{'a finite number' if finite else 'a number'}{_bounds_text(low, high, low_open, high_open)}"
        if not _is_number(value):
            raise self.error(f"{name}={value!r}: expected {allowed}, got {type(value).__name__}")
        if (finite and not math.isfinite(value)) or not _within(value, low, high, low_open, high_open):
            raise self.error(f"{name}={value!r}: expected {allowed}")

    def integer(self, name: str, value: object, low: int | None = None, high: int | None = None, *,
                none_allowed: bool = False) -> None:
        """Checks that ``value`` is an int (not a bool) in ``[low, high]``, or None when ``none_allowed``.

        Raises:
            error: the value has the wrong type or lies outside the bounds.
        """
        if none_allowed and value is None:
            return
        allowed = f"an integer{_bounds_text(low, high, False, False)}{' or None' if none_allowed else ''}"
        if not isinstance(value, int) or isinstance(value, bool):
            raise self.error(f"{name}={value!r}: expected {allowed}, got {type(value).__name__}")
        if not _within(value, low, high, False, False):
            raise self.error(f"{name}={value!r}: expected {allowed}")

    def flag(self, name: str, value: object) -> None:
        """Checks that ``value`` is a bool.

        Raises:
            error: the value is not True or False.
        """
        if not isinstance(value, bool):
            raise self.error(f"{name}={value!r}: expected true or false, got {type(value).__name__}")

    def choice(self, name: str, value: object, allowed: tuple[str, ...]) -> None:
        """Checks that ``value`` is one of the strings ``allowed``.

        Raises:
            error: the value is not one of them.
        """
        if not isinstance(value, str) or value not in allowed:
            raise self.error(f"{name}={value!r}: expected one of {', '.join(repr(a) for a in allowed)}")

    def pair(self, name: str, value: object, low: float | None = None, high: float | None = None) -> None:
        """Checks that ``value`` is a ``(low, high)`` tuple of finite numbers with ``low <= high`` inside the bounds.

        Args:
            name: the field's name in the message.
            value: the value to check.
            low: the pair's first number must be at least this (None: no bound).
            high: the pair's second number must be at most this (None: no bound).

        Raises:
            error: the value is not a 2-tuple of finite numbers, is reversed, or leaves ``[low, high]``.
        """
        order = f"{'' if low is None else f'{low} <= '}low <= high{'' if high is None else f' <= {high}'}"
        if not (isinstance(value, tuple) and len(value) == 2 and all(_is_number(v) for v in value)
                and all(math.isfinite(v) for v in value) and value[0] <= value[1]
                and _within(value[0], low, None, False, False) and _within(value[1], None, high, False, False)):
            raise self.error(f"{name}={value!r}: expected a (low, high) pair of finite numbers with {order}")
