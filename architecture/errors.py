"""The architecture's exception root: every error the mind raises on purpose is an :class:`ArchitectureError`."""

from __future__ import annotations


class ArchitectureError(Exception):
    """Base class of every error the architecture package raises on purpose."""


class ArchitectureConfigError(ArchitectureError, ValueError):
    """A configuration value of the architecture is invalid (the message names the field, value and range)."""


class ClassifierConfigError(ArchitectureConfigError):
    """A classifier or perceptual-class configuration value is invalid (names the field, value and range)."""


class RunFolderMissingError(ArchitectureError, FileNotFoundError):
    """A run folder (or the checkpoint inside it) that should exist does not."""


class RunFolderExistsError(ArchitectureError, FileExistsError):
    """A new run was asked into a folder that already holds a run (resume it, or start anew on purpose)."""


class RunFolderDamagedError(ArchitectureError, ValueError):
    """A file of a run folder cannot be read as what it should be (garbled JSON, say); names the file."""
