"""The twin package's exception root and the typed checks of its configuration values.

Every error ``twin`` raises on purpose is a :class:`TwinError`. The checks below are those of
:class:`architecture.validation.Validator` bound to :class:`ConfigError`; each raises
``<field>=<value!r>: expected <what is allowed>`` (plus ``, got <type name>`` for a value of the wrong type).

* :func:`check_number`: an int or float (not a bool) with optional low/high bounds (``low_open``/``high_open``
  make them strict) and, unless ``finite=False``, finite.
* :func:`check_int`: an int (not a bool) with optional low/high bounds, or None when ``none_allowed``.
* :func:`check_flag`: True or False.
* :func:`check_pair`: a ``(low, high)`` tuple of finite numbers with ``low <= high``, optionally inside bounds.
"""

from __future__ import annotations

from typing import Final

from architecture.validation import Validator


class TwinError(Exception):
    """Base class of every error the twin package (worlds, simulation, experiment, CLI) raises on purpose."""


class ConfigError(TwinError, ValueError):
    """A configuration value has the wrong type or lies outside its allowed range."""


class PolicyError(TwinError, KeyError):
    """An unknown policy name was given to a world."""

    def __str__(self) -> str:  # KeyError quotes its message; show it plainly
        return str(self.args[0]) if self.args else ""


class PerceptError(TwinError, ValueError):
    """A percept field is outside [0, 1] or the percept has the wrong shape."""


CHECKS: Final[Validator] = Validator(ConfigError)

check_number = CHECKS.number
check_int = CHECKS.integer
check_flag = CHECKS.flag
check_pair = CHECKS.pair
