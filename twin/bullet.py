"""PyBullet, imported once with its start-up banner silenced; import ``pb`` from here."""

from twin.quiet import c_stdout_silenced

with c_stdout_silenced(include_stderr=True):
    import pybullet as pb

__all__ = ["pb"]
