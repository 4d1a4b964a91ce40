"""The logs package's exception root and the typed checks of its configuration values.

Every error ``logs`` raises on purpose is a :class:`LogsError`; the checks are those of
:class:`architecture.validation.Validator` bound to :class:`LogsConfigError`.
"""

from __future__ import annotations

from typing import Final

from architecture.validation import Validator


class LogsError(Exception):
    """Base class of every error the logs package raises on purpose."""


class LogsConfigError(LogsError, ValueError):
    """A recorder, replay or plot configuration value is invalid (names the field, value and what is allowed)."""


CHECKS: Final[Validator] = Validator(LogsConfigError)

check_number = CHECKS.number
check_int = CHECKS.integer
check_flag = CHECKS.flag
check_pair = CHECKS.pair
