"""The e-MDB cognitive architecture (the mind). Imports nothing from twin/, skills/ or logs/."""

from architecture import runtime as _runtime  # noqa: F401  (thread variables before numpy/torch)
