"""Runs each condition for a few trials into ``argv[1]/<condition>`` (one process, so one numba compile).

Called by ``test_cpu_independence.py`` under environments that switch the CPU's vector features off or lower them.
"""

from __future__ import annotations

import sys
from pathlib import Path

from architecture.runtime import configure_process

configure_process()

from twin.experiment.runs import run_one  # noqa: E402  (after the one-thread setup, as emdb does)


def main() -> None:
    out, trials = Path(sys.argv[1]), int(sys.argv[2])
    for condition in sys.argv[3:]:
        run_one(condition, 0, trials, out / condition)


if __name__ == "__main__":
    main()
