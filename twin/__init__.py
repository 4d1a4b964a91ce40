"""The fruit-shop worlds: task rules, the discrete-event world, the PyBullet twin, the Gymnasium env, the CLI."""

from architecture import runtime as _runtime  # noqa: F401  (thread variables before numpy/torch)
from twin.gym_env import register_env as _register_env

_register_env()
