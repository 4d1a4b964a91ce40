"""Records a synthetic run slowly, for the kill and signal tests (run as a subprocess).

Usage: ``python record_script.py BAG [--handle-signals]``. Prints ``closed <n>`` after each closed file and
``writing <i>`` once the staging folder of file ``i`` has been created on disk.
With ``--handle-signals`` it installs SIGINT/SIGTERM handlers as the runner does: call ``on_run_end`` and exit 0.
"""

from __future__ import annotations

import signal
import sys
import time
from pathlib import Path
from types import FrameType

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root, for ``tests.helpers``

from architecture.events import TrialRecord  # noqa: E402
from logs.bagfolder import file_stem  # noqa: E402
from logs.recorder import BagRecorder, RecorderConfig  # noqa: E402
from tests.helpers import STAND_IN_URDF, feed, run_events, run_start  # noqa: E402


def main() -> int:
    bag = Path(sys.argv[1])
    recorder = BagRecorder(bag, RecorderConfig(segment_trials=1, segment_seconds=0.0))
    if "--handle-signals" in sys.argv:
        def stop(signum: int, frame: FrameType | None) -> None:
            recorder.on_run_end()
            print("stopped", flush=True)
            sys.exit(0)
        signal.signal(signal.SIGTERM, stop)
        signal.signal(signal.SIGINT, stop)
    recorder.use_simulated_clock(STAND_IN_URDF)
    recorder.on_run_start(run_start("twin"))
    print("started", flush=True)
    closed = 0
    announced = -1
    for event in run_events(11, trials=1000, iterations_per_trial=5, frames_per_iteration=4):
        feed(recorder, event)
        time.sleep(0.001)
        if isinstance(event, TrialRecord):
            time.sleep(0.02)
        if len(recorder.closed_segments) > closed:
            closed = len(recorder.closed_segments)
            print(f"closed {closed}", flush=True)
        if announced < closed and (bag / file_stem(bag, closed)).exists():
            announced = closed
            print(f"writing {closed}", flush=True)
    recorder.on_run_end()
    return 0


if __name__ == "__main__":
    sys.exit(main())
