"""The signals that stop a job (Ctrl-C, ``kill``, a closed terminal) and how they are reported.

A stopped job exits with ``128 + signal number`` as a shell does (130 for SIGINT, 143 for SIGTERM, 129 for
SIGHUP), so a script can tell it from a finished one. Outside the run loop (which checkpoints and returns, see
``architecture.run``) each stop signal raises :class:`Interrupted` in the main thread once
:func:`raise_on_stop_signals` is installed; ``except KeyboardInterrupt`` catches it too.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable
from types import FrameType
from typing import Any, Final

#: The signals that ask a job to stop (SIGINT: Ctrl-C; SIGTERM: ``kill``; SIGHUP: the terminal closed).
STOP_SIGNALS: Final[tuple[signal.Signals, ...]] = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class Interrupted(KeyboardInterrupt):
    """A stop signal arrived; ``signum`` says which.

    Args:
        signum: the signal number.
    """

    def __init__(self, signum: int) -> None:
        super().__init__(signal_name(signum))
        self.signum = signum

    @property
    def exit_code(self) -> int:
        """The shell's exit code of a process stopped by this signal: 128 + the signal number."""
        return exit_code(self.signum)


def signal_name(signum: int) -> str:
    """``SIGINT``, ``SIGTERM``, ... for a signal number."""
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


def exit_code(signum: int) -> int:
    """128 + ``signum``: the exit code a shell reports for a process stopped by that signal."""
    return 128 + signum


def signum_of(error: BaseException) -> int:
    """The signal behind an :class:`Interrupted` or a plain ``KeyboardInterrupt`` (SIGINT)."""
    return error.signum if isinstance(error, Interrupted) else int(signal.SIGINT)


def _raise(signum: int, frame: FrameType | None) -> None:
    raise Interrupted(signum)


#: A signal disposition as ``signal.signal`` returns it.
Handler = Callable[[int, FrameType | None], Any] | int | None


def raise_on_stop_signals() -> dict[int, Handler]:
    """Makes every stop signal raise :class:`Interrupted` in the main thread (no-op in another thread).

    Returns:
        The handlers it replaced (for :func:`restore_handlers`).
    """
    if threading.current_thread() is not threading.main_thread():
        return {}
    return {int(signum): signal.signal(signum, _raise) for signum in STOP_SIGNALS}


def restore_handlers(previous: dict[int, Handler]) -> None:
    """Puts back handlers that :func:`raise_on_stop_signals` replaced."""
    for signum, handler in previous.items():
        signal.signal(signum, handler)


def ignore_stop_signals() -> None:
    """Ignores every stop signal from now on (while a stopped job reports and exits; main thread only)."""
    if threading.current_thread() is threading.main_thread():
        for signum in STOP_SIGNALS:
            signal.signal(signum, signal.SIG_IGN)
