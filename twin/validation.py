"""Typed checks of configuration values for the ``__post_init__`` of twin and logs configs.

The checks of :class:`architecture.validation.Validator` bound to :class:`twin.errors.ConfigError`; each raises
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
from twin.errors import ConfigError

CHECKS: Final[Validator] = Validator(ConfigError)

check_number = CHECKS.number
check_int = CHECKS.integer
check_flag = CHECKS.flag
check_pair = CHECKS.pair
