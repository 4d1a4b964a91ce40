"""The skills package's exception root: every error the skills and drivers raise on purpose is a ``SkillsError``."""

from __future__ import annotations


class SkillsError(Exception):
    """Base class of every error the skills package raises on purpose."""


class SkillsConfigError(SkillsError, ValueError):
    """A skills or driver configuration value is invalid (the message names the field, value and range)."""


class DriverError(SkillsError):
    """Base class of the errors a :class:`skills.driver.RobotDriver` raises on purpose."""


class DriverDisconnected(DriverError, ConnectionError):
    """The driver is not connected to its robot (never connected, closed, or the link was lost)."""


class DriverTimeout(DriverError, TimeoutError):
    """The robot did not answer within the given time (for example ``connect(timeout_s)``)."""


class LimitViolation(DriverError, ValueError):
    """A command exceeds a joint limit (position, velocity or acceleration); the message names joint and limit."""


class TrajectoryError(DriverError, ValueError):
    """A trajectory is malformed (lengths, times, tolerances); the message says which field and why."""


class UnknownName(DriverError, LookupError):
    """A joint, hand or object name the driver does not know."""


class DriverLoadError(DriverError):
    """A driver factory given as ``package.module:factory`` cannot be imported or does not return a driver."""
