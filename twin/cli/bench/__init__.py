"""``emdb bench``: the speed budgets of the issues, measured on this machine."""

from __future__ import annotations

import argparse
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from architecture.numeric_provenance import current_provenance
from twin.cli.bench.mind import bench_containment, bench_eval_one_point, bench_train_call
from twin.cli.bench.run import bench_iteration, bench_run


@dataclass(frozen=True)
class BenchConfig:
    """Which benchmarks to run.

    Attributes:
        mind: perceptual classes, one iteration, and a whole 750-trial baseline run.
        twin: the PyBullet twin (IK solvers, skills, a scripted classification trial).
        logs: bag-recording overhead (discrete and twin runs).
        twin_trials: scripted trials timed on the twin.
        wire: the Zenoh link against ``emdb serve`` in another process (``twin.cli.bench.wire``).
        out: optional JSON file for the results.
    """

    mind: bool = True
    twin: bool = False
    logs: bool = False
    twin_trials: int = 10
    wire: bool = False
    out: str = ""


def machine() -> dict[str, Any]:
    """Cores and this process's numeric setting (:func:`architecture.numeric_provenance.current_provenance`: CPU,
    AVX-512, numpy's BLAS kernel, library and Python versions): the budgets' figures depend on all of them."""
    return {"cores": os.cpu_count(), **current_provenance()}


def twin_summary_lines(twin: dict[str, Any]) -> list[str]:
    """Human-readable lines of :func:`twin.cli.bench.sim.run_twin_benchmarks` results."""
    lines = []
    for ik in twin["ik"]:
        solve = ik["solve_ms"]
        lines.append(f"IK {ik['solver']}: {100 * ik['success_rate']:.1f} % of {ik['targets']} targets solved, "
                     f"median {solve['median']:.2f} ms, p95 {solve['p95']:.2f} ms, "
                     f"{ik['table_collisions']} touching the table")
    trials = twin["classification"]
    wall = trials["trial_wall_s"]
    lines.append(f"twin scripted trials: {trials['classified']}/{trials['trials']} classified, real-time factor "
                 f"{trials['real_time_factor']:.1f} (budget >= 10), trial wall median {wall['median']:.2f} s, "
                 f"max {wall['max']:.2f} s (budget <= 3 s)")
    for name, skill in trials["skills"].items():
        lines.append(f"  {name}: wall median {skill['wall_s']['median']:.3f} s, simulated median "
                     f"{skill['sim_s']['median']:.2f} s, success {skill['success']}")
    return lines


def run_bench(config: BenchConfig) -> dict[str, Any]:
    """Runs the chosen benchmarks, printing each result as it comes; returns them as JSON-friendly values."""
    results: dict[str, Any] = {"machine": machine()}
    print(f"machine: {results['machine']}")
    if config.mind:
        timings = [bench_eval_one_point(), bench_train_call(), bench_containment(), bench_iteration()]
        for timing in timings:
            print(timing)
        runs = []
        for condition in ("baseline", "full"):  # full: the run of issue #14's profile (checkpoint share)
            runs.append(bench_run(condition, 750))
            print(runs[-1])
        results["mind"] = [vars(t) for t in timings] + [vars(r) for r in runs]
    if config.twin:
        from twin.cli.bench.sim import run_twin_benchmarks

        results["twin"] = run_twin_benchmarks(trials=config.twin_trials)
        for line in twin_summary_lines(results["twin"]):
            print(line)
    if config.logs:
        from logs.recorder import RecorderConfig
        from twin.cli.bench.recording import bench_discrete_recording, bench_twin_recording

        recordings = [bench_discrete_recording(), bench_twin_recording(config=RecorderConfig(camera_rate_hz=0.0)),
                      bench_twin_recording()]
        for recording in recordings:
            print(recording)
        results["logs"] = [vars(r) for r in recordings]
    if config.wire:
        from twin.cli.bench.wire import bench_wire, wire_summary_lines

        results["wire"] = bench_wire()
        for line in wire_summary_lines(results["wire"]):
            print(line)
    if config.out:
        Path(config.out).write_text(json.dumps(results, indent=1, default=str))
    return results


def _main(args: argparse.Namespace) -> int:
    run_bench(BenchConfig(mind=not args.no_mind, twin=args.twin or args.all, logs=args.logs or args.all,
                          twin_trials=args.twin_trials, wire=args.wire, out=args.out))
    return 0


def register(subparsers: Any) -> None:
    """Adds ``emdb bench``."""
    parser = subparsers.add_parser("bench", help="measure the speed budgets (mind; --twin, --logs, --all)")
    parser.add_argument("--twin", action="store_true", help="also benchmark the PyBullet twin")
    parser.add_argument("--logs", action="store_true", help="also benchmark bag recording")
    parser.add_argument("--wire", action="store_true",
                        help="also benchmark the Zenoh link against emdb serve (needs the wire extra)")
    parser.add_argument("--all", action="store_true", help="everything")
    parser.add_argument("--no-mind", action="store_true", help="skip the mind benchmarks")
    parser.add_argument("--twin-trials", type=int, default=10, help="scripted trials timed on the twin")
    parser.add_argument("--out", default="", help="write the results as JSON to this file")
    parser.set_defaults(func=_main)
