"""``emdb reproduce``: the paper's experiment (3 conditions × N seeds), Fig. 4-7, goal tables and the report."""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
from pathlib import Path
from typing import Any

from architecture.interrupts import exit_code, ignore_stop_signals, signum_of
from twin.cli.failures import interrupted_line
from twin.cli.progress import Progress
from twin.cli.study import add_executor_arguments
from twin.experiment.executor import describe_runs
from twin.experiment.report import CONDITION_ORDER, AnalysisConfig
from twin.experiment.reproduce import ReproduceConfig, ReproduceOutcome, plan_runs, reproduce


def config_from_args(args: argparse.Namespace) -> ReproduceConfig:
    """Converts the parsed arguments into a :class:`ReproduceConfig`."""
    analysis = dataclasses.replace(AnalysisConfig(), smoothing_window_trials=args.smoothing)
    return ReproduceConfig(out_dir=Path(args.out), seeds=args.seeds, jobs=args.jobs, trials=args.trials,
                           conditions=tuple(args.conditions), ray_address=args.ray, analysis=analysis)


def show_figure(path: Path) -> None:
    """Opens the image at ``path`` in a matplotlib window (only called when a display exists)."""
    import matplotlib.image as mpimg
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(figsize=(10, 5.6))
    axes.imshow(mpimg.imread(path))
    axes.axis("off")
    figure.tight_layout()
    plt.show()


def reproduce_command(config: ReproduceConfig, progress: bool = True) -> ReproduceOutcome:
    """Runs the reproduction with a progress display of trials over all runs."""
    with Progress("reproduce", enabled=progress) as display:
        return reproduce(config, progress=lambda runs, all_runs, trials, all_trials: display.update(trials,
                                                                                                    all_trials))


def _main(args: argparse.Namespace) -> int:
    config = config_from_args(args)
    try:
        outcome = reproduce_command(config)
    except KeyboardInterrupt as error:
        ignore_stop_signals()
        state = describe_runs([spec.run_dir for spec in plan_runs(config)])
        print(f"emdb reproduce: {interrupted_line(signum_of(error), state)}", file=sys.stderr)
        return exit_code(signum_of(error))
    print(f"{outcome.completed_runs} of {outcome.planned_runs} runs complete; running took "
          f"{outcome.running_s:.1f} s")
    for check in outcome.outputs.checks:
        result = "n/a" if check.passed is None else ("PASS" if check.passed else "FAIL")
        print(f"  [{result}] {check.name}: {check.detail}")
    print(f"Report: {outcome.outputs.files['report']}")
    print(f"Fig. 4: {outcome.outputs.fig4}")
    if args.show and os.environ.get("DISPLAY"):
        show_figure(outcome.outputs.fig4)
    return 0


def register(subparsers: Any) -> None:
    """Adds the ``reproduce`` subcommand."""
    defaults = ReproduceConfig()
    parser = subparsers.add_parser(
        "reproduce", help="run the paper's experiment and write Fig. 4-7, goal tables, summary and report",
        description="Runs every condition x seed as a one-thread process (runs already DONE are skipped, "
                    "interrupted ones resumed), then writes fig4_iterations_per_trial.png, goal graphs, goal "
                    "tables, the activation-area figure, summary.json and report.md into --out.")
    parser.add_argument("--out", default=str(defaults.out_dir), help="output folder (default: %(default)s)")
    parser.add_argument("--seeds", type=int, default=defaults.seeds, help="seeds per condition (default: 10)")
    add_executor_arguments(parser)
    parser.add_argument("--trials", type=int, default=defaults.trials, help="trials per run (default: 750)")
    parser.add_argument("--conditions", nargs="+", choices=CONDITION_ORDER, default=list(defaults.conditions),
                        help="conditions to run (default: all three)")
    parser.add_argument("--smoothing", type=int, default=defaults.analysis.smoothing_window_trials,
                        help="Fig. 4 centred moving-average window in trials (default: %(default)s)")
    parser.add_argument("--no-show", dest="show", action="store_false",
                        help="do not open Fig. 4 at the end (it is never opened without a display)")
    parser.set_defaults(func=_main)
