"""PyBullet, imported once with its start-up banner silenced (import ``pb`` from here), and the silencer itself.

:func:`c_stdout_silenced` silences C-level output (pybullet's merge and build-time chatter), which
``redirect_stdout`` cannot catch.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
from collections.abc import Iterator

_LIBC = ctypes.CDLL(None)


@contextlib.contextmanager
def c_stdout_silenced(include_stderr: bool = False) -> Iterator[None]:
    """Redirects file descriptor 1 (and 2 when ``include_stderr``) to /dev/null for the duration of the block.

    Python's and C's buffered streams are flushed before and after, so nothing printed outside the block is lost
    and nothing printed inside it leaks out later.
    """
    fds = (1, 2) if include_stderr else (1,)
    sys.stdout.flush()
    sys.stderr.flush()
    _LIBC.fflush(None)
    saved = [os.dup(fd) for fd in fds]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        for fd in fds:
            os.dup2(devnull, fd)
        yield
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        _LIBC.fflush(None)
        for fd, copy in zip(fds, saved, strict=True):
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)


with c_stdout_silenced(include_stderr=True):
    import pybullet as pb  # noqa: E402

__all__ = ["c_stdout_silenced", "pb"]
