"""One exception hierarchy for the project's user-facing errors."""


class EmdbError(Exception):
    """Base class of every error this project raises on purpose."""


class ConfigError(EmdbError, ValueError):
    """A configuration value has the wrong type or lies outside its allowed range."""


class PolicyError(EmdbError, KeyError):
    """An unknown policy name was given to a world."""

    def __str__(self) -> str:  # KeyError quotes its message; show it plainly
        return str(self.args[0]) if self.args else ""


class PerceptError(EmdbError, ValueError):
    """A percept field is outside [0, 1] or the percept has the wrong shape."""
