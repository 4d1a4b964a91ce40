"""Progress of long work, drawn only by the CLI: a tqdm bar on a terminal, sparse plain lines elsewhere.

Libraries report progress through callbacks (``(done, total)``); this module turns them into output. When the
stream is not a TTY (a log file, a pipe, CI) a line is written only when another 10 % is done or a minute has
passed since the last line, so a 750-trial run writes about ten lines instead of a carriage-return update per trial.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from typing import Any, TextIO

from tqdm import tqdm

#: Plain-line reporting: a line per this fraction of the total ...
LINE_FRACTION = 0.10
#: ... or per this many seconds, whichever comes first.
LINE_INTERVAL_S = 60.0


@dataclass
class Progress:
    """A progress display for one counter (``update(done, total)``), closed with :meth:`close`.

    Attributes:
        label: what is counted and for what (``"full seed 3"``).
        unit: the counted thing (``"trial"``).
        enabled: False shows nothing.
        stream: where to write (standard error by default).
    """

    label: str
    unit: str = "trial"
    enabled: bool = True
    stream: TextIO = field(default_factory=lambda: sys.stderr)
    _bar: Any = None
    _last_fraction: float = -1.0
    _last_line_s: float = 0.0
    _done: int = 0
    _total: int = 0

    def update(self, done: int, total: int) -> None:
        """Shows that ``done`` of ``total`` are done."""
        self._done, self._total = done, total
        if not self.enabled:
            return
        if self.stream.isatty():
            if self._bar is None:
                self._bar = tqdm(total=total, initial=done, desc=self.label, unit=self.unit, file=self.stream,
                                 leave=False)
            self._bar.total = total
            self._bar.update(done - self._bar.n)
            return
        fraction = done / total if total else 1.0
        now = time.monotonic()
        if (self._last_fraction < 0 or fraction - self._last_fraction >= LINE_FRACTION - 1e-12
                or now - self._last_line_s >= LINE_INTERVAL_S or done == total):
            if fraction == self._last_fraction:
                return
            self.stream.write(f"{self.label}: {done}/{total} {self.unit}s ({100 * fraction:.0f} %)\n")
            self.stream.flush()
            self._last_fraction, self._last_line_s = fraction, now

    def close(self) -> None:
        """Removes the bar (plain lines stay as written)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
