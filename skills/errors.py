"""The skills package's exception root: every error the skills and drivers raise on purpose is a ``SkillsError``."""

from __future__ import annotations


class SkillsError(Exception):
    """Base class of every error the skills package raises on purpose."""


class SkillsConfigError(SkillsError, ValueError):
    """A skills or driver configuration value is invalid (the message names the field, value and range)."""
