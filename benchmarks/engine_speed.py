"""The engine's training call against an earlier checkout's, side by side in one process, and its share of peak.

    .venv/bin/python benchmarks/engine_speed.py [--old-tree DIR] [--rounds 7] [--calls 5]

``--old-tree`` names a checkout of the project from before the fixed-order engine (e.g. ``git worktree add
/tmp/old 10cbd47``): its ``architecture`` package is copied into a scratch folder under another name
(``old_architecture``, imports rewritten), so both engines load into this process and train the same window in
alternating rounds (warm-started, 400 points x 50 epochs, 1.338 GFLOP per call). Prints per engine the median
milliseconds per call and GFLOP/s, and the new engine's share of one core's float32 peak (``--peak-gflops``;
default: 2 FMA units x 8 lanes x 2 flops x the CPU's MHz from /proc/cpuinfo).
"""

from __future__ import annotations

import argparse
import importlib
import re
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from architecture.runtime import configure_process

configure_process()

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

#: Multiply-adds of one training step of the reference network on a batch of 50 (forward, weight and input
#: gradients), times 2 flops, times 400 steps (8 batches x 50 epochs).
CALL_GFLOP = 2 * 50 * (10 * 128 + 128 * 64 + 64 * 32 + 32 + 10 * 128 + 128 * 64 + 64 * 32 + 32
                       + 128 * 64 + 64 * 32 + 32) * 400 / 1e9


def _load_old(tree: Path, scratch: Path) -> Any:
    target = scratch / "old_architecture"
    shutil.copytree(tree / "architecture", target)
    for path in target.rglob("*.py"):
        text = path.read_text()
        path.write_text(re.sub(r"\barchitecture\b(?=[.\s])", "old_architecture", text))
    sys.path.insert(0, str(scratch))
    return importlib.import_module("old_architecture.classifier")


def _window(seed: int, n_points: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    x = rng.uniform(size=(n_points, 10))
    y = np.all((x[:, :3] > 0.3) & (x[:, :3] < 0.7), axis=1) | (rng.uniform(size=n_points) < 0.2)
    return x, y


def _peak_gflops() -> float:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("cpu MHz"):
            return 2 * 8 * 2 * float(line.split(":")[1]) / 1000.0
    return float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--old-tree", default="", help="a checkout from before the fixed-order engine")
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--calls", type=int, default=5, help="training calls per engine per round")
    parser.add_argument("--peak-gflops", type=float, default=0.0)
    parser.add_argument("--points", type=int, default=400, help="window size of the training call")
    args = parser.parse_args()
    from architecture.classifier import ClassifierBank

    engines: dict[str, Any] = {"fixed-order engine": ClassifierBank}
    with tempfile.TemporaryDirectory() as scratch:
        if args.old_tree:
            engines["earlier default (OpenBLAS bits)"] = _load_old(Path(args.old_tree), Path(scratch)).ClassifierBank
        x, y = _window(0, args.points)
        banks = {}
        for name, bank_class in engines.items():
            rng = np.random.default_rng(1)
            bank = bank_class()
            slot = bank.allocate(rng)
            for _ in range(3):
                bank.train(slot, x, y, rng)  # compile / warm up
            banks[name] = (bank, slot, rng)
        times: dict[str, list[float]] = {name: [] for name in engines}
        for _ in range(args.rounds):
            for name, (bank, slot, rng) in banks.items():
                started = time.process_time()
                for _ in range(args.calls):
                    bank.train(slot, x, y, rng)
                times[name].append((time.process_time() - started) / args.calls * 1e3)
    peak = args.peak_gflops or _peak_gflops()
    gflop = CALL_GFLOP * args.points / 400
    print(f"training call: {args.points} points x 50 epochs, {gflop:.3f} GFLOP; CPU time per call, median of "
          f"{args.rounds} rounds of {args.calls} calls (engines alternating)")
    for name, values in times.items():
        median = statistics.median(values)
        rate = gflop / (median / 1e3)
        print(f"  {name:34s} {median:7.2f} ms  (min {min(values):.2f}, max {max(values):.2f})  {rate:6.1f} GFLOP/s"
              f"  {100 * rate / peak:5.1f} % of {peak:.1f} GFLOP/s peak")


if __name__ == "__main__":
    main()
